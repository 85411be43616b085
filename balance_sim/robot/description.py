"""A robot description: everything the testbed needs to know about one humanoid.

A :class:`RobotDescription` maps the testbed's *logical* names to a model's own
names, so that nothing outside the description names a model's joint, body,
site or sensor:

- contact sites ``r_sole``, ``l_sole``, ``r_palm``, ``l_palm``: each site
  frame is the paper's contact frame (z the contact normal into the robot,
  x the pad's length direction; sole x forward), on the pad's contact face;
- one six-axis force/torque sensor per contact site (MuJoCo sensors
  ``PREFIX_force`` and ``PREFIX_torque``, measured at a site of the sensor's
  own, in that site's frame);
- the IMU (a site with gyro, accelerometer and frame-orientation sensors);
- the floating base body and the torso body;
- the actuated joints in ``qpos[7:]`` / ``ctrl`` order, and each palm's arm;
- the standing keyframe: feet flat on the floor (z = 0), the midpoint of the
  sole sites at the world origin, x forward.

The scene (robot, floor, wall and the simulation options) comes from
:attr:`RobotDescription.scene_spec`; the robot alone, for the controller's
pinocchio model, from :attr:`RobotDescription.robot_mjcf`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import mujoco

#: The logical contact sites a description maps; feet first, then palms.
SOLES: Final[tuple[str, str]] = ("r_sole", "l_sole")
PALMS: Final[tuple[str, str]] = ("r_palm", "l_palm")
CONTACT_SITES: Final[tuple[str, ...]] = SOLES + PALMS
#: The logical name of the IMU's frame (in the pinocchio model's frame table).
IMU_FRAME: Final = "imu"


@dataclass(frozen=True)
class ImuNames:
    """The IMU's site and its MuJoCo sensors (gyro, accelerometer, frame quaternion)."""

    site: str
    gyro: str
    accel: str
    quat: str


@dataclass(frozen=True)
class RobotDescription:
    """One humanoid, as the plant, the controller and the observer see it.

    Attributes:
        name: The name a scenario's ``[robot] model`` and ``--robot`` use.
        joints: Actuated joints, in ``qpos[7:]`` and ``ctrl`` order.
        base_body: The floating base body (carries the free joint and the IMU).
        torso_body: The torso body (kept upright by the IK).
        sites: Logical contact site -> the model's site name.
        force_sensors: Logical contact site -> force/torque sensor prefix.
        arms: Logical palm site -> the joints of that arm, shoulder to wrist.
        imu: The IMU's names.
        standing_key: Keyframe of the standing posture.
        scene_spec: Returns a fresh MjSpec of the scene: the robot as body 1,
            a world plane geom ``floor`` and a world box geom ``wall`` (see
            :mod:`balance_sim.sim.scene`), and the simulation options.
        robot_mjcf: Returns the path of an MJCF file of the robot alone (no
            floor), as the controller's pinocchio model reads it; its
            kinematics and inertias equal the scene's robot.
        credit: Where the model comes from and its licence.
    """

    name: str
    joints: tuple[str, ...]
    base_body: str
    torso_body: str
    sites: Mapping[str, str]
    force_sensors: Mapping[str, str]
    arms: Mapping[str, tuple[str, ...]]
    imu: ImuNames
    standing_key: str
    scene_spec: Callable[[], mujoco.MjSpec] = field(repr=False)
    robot_mjcf: Callable[[], Path] = field(repr=False)
    credit: str = ""

    def __post_init__(self) -> None:
        for table in ("sites", "force_sensors"):
            missing = set(CONTACT_SITES) - set(getattr(self, table))
            if missing:
                raise ValueError(f"{self.name}: {table} lacks {sorted(missing)}")
        if set(self.arms) != set(PALMS):
            raise ValueError(f"{self.name}: arms must map exactly {list(PALMS)}")

    def site(self, logical: str) -> str:
        """Return the model's site name for a logical contact site."""
        return self.sites[logical]

    def frames(self) -> dict[str, str]:
        """Return logical frame -> model site: the contact sites, then the IMU."""
        return {**{s: self.sites[s] for s in CONTACT_SITES}, IMU_FRAME: self.imu.site}
