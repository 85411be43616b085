"""Build the MuJoCo scene (robot, floor, wall) for one scenario.

A robot description's scene (:attr:`RobotDescription.scene_spec`) holds the
robot, a floor and a vertical wall as world geoms. A scenario places the wall
and sets the contact settings through :class:`SceneConfig`; :func:`build_model`
applies them with ``mujoco.MjSpec``, so no file is edited and the robot stays
body 1.

Frames: the world origin is the midpoint of the soles' centres in the
standing keyframe (the keyframe puts it there), x forward, z up. The wall is a box
whose face towards the robot is the plane ``x = wall_distance``; its normal
into the robot is ``-x``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from balance_sim.exceptions import InputError
from balance_sim.robot.description import RobotDescription

FLOOR_GEOM = "floor"
WALL_GEOM = "wall"

#: Torsional and rolling friction coefficients (MuJoCo's 2nd and 3rd friction
#: numbers); with condim 3 they are unused, kept at MuJoCo's defaults.
_SPIN_ROLL = (0.005, 0.0001)


@dataclass(frozen=True)
class SceneConfig:
    """Scenario settings of the scene.

    Attributes:
        wall_distance: x of the wall's face, m, from the soles' midpoint
            (positive: ahead of the robot). None removes the wall.
        wall_friction: Friction coefficient of the hand on the wall.
        floor_friction: Friction coefficient of the soles on the floor.
        floor_timeconst: Time constant of the floor contact (MuJoCo solref),
            s; 5 ms (stiffer than MuJoCo's 20 ms) keeps the soles from
            creeping under a sustained push. At least twice the time step.
        wall_timeconst: Time constant of the wall contact, s (10 ms: a stiff
            wall that a hand admittance loop at 200 Hz can still press on).
        timestep: Physics time step, s.
        floor_slope_deg: The floor plane turned about the world y axis
            through the origin, deg: it rises towards +x when positive, its
            normal (-sin a, 0, cos a).
    """

    wall_distance: float | None = 0.8
    wall_friction: float = 0.5
    floor_friction: float = 1.0
    floor_timeconst: float = 0.005
    wall_timeconst: float = 0.01
    timestep: float = 0.002
    floor_slope_deg: float = 0.0

    def validate(self) -> None:
        """Raise InputError naming the first field out of range."""
        checks: list[tuple[str, float | None, float, float]] = [
            ("wall_distance", self.wall_distance, 0.05, 5.0),
            ("wall_friction", self.wall_friction, 0.0, 5.0),
            ("floor_friction", self.floor_friction, 0.0, 5.0),
            ("timestep", self.timestep, 1e-4, 0.01),
            ("floor_timeconst", self.floor_timeconst, 2 * self.timestep, 1.0),
            ("wall_timeconst", self.wall_timeconst, 2 * self.timestep, 1.0),
            ("floor_slope_deg", self.floor_slope_deg, -15.0, 15.0),
        ]
        for field, value, lo, hi in checks:
            if value is None:
                continue
            if not (math.isfinite(value) and lo <= value <= hi):
                raise InputError(
                    f"must be a number in [{lo:g}, {hi:g}], got {value!r}", field=f"scene.{field}"
                )


def build_spec(robot: RobotDescription, config: SceneConfig | None = None) -> mujoco.MjSpec:
    """Return the scene's MjSpec with the configuration applied (not compiled).

    Args:
        robot: The robot, whose scene defines the world geoms ``floor`` and ``wall``.
        config: Scene settings; the defaults if None.

    Raises:
        InputError: A setting is out of range, or the scene lacks the floor or
            the wall.
    """
    config = config or SceneConfig()
    config.validate()
    spec = robot.scene_spec()
    floor = spec.geom(FLOOR_GEOM)
    wall = spec.geom(WALL_GEOM)
    if floor is None or wall is None:
        raise InputError(
            f"the scene needs world geoms '{FLOOR_GEOM}' and '{WALL_GEOM}'",
            field=f"robot {robot.name}",
        )

    spec.option.timestep = config.timestep
    # A bad acceleration must show up in data.warning, never as a silent reset.
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)

    floor.friction = [config.floor_friction, *_SPIN_ROLL]
    floor.solref = [config.floor_timeconst, 1.0]
    if config.floor_slope_deg != 0.0:  # about y by -a: z goes to (-sin a, 0, cos a)
        half = -0.5 * math.radians(config.floor_slope_deg)
        floor.quat = [math.cos(half), 0.0, math.sin(half), 0.0]
    if config.wall_distance is None:
        spec.delete(wall)
    else:
        half_thickness = float(wall.size[0])
        wall.pos = [config.wall_distance + half_thickness, float(wall.pos[1]), float(wall.pos[2])]
        wall.friction = [config.wall_friction, *_SPIN_ROLL]
        wall.solref = [config.wall_timeconst, 1.0]
    return spec


def build_model(robot: RobotDescription, config: SceneConfig | None = None) -> mujoco.MjModel:
    """Compile the scene with the configuration applied.

    Args:
        robot: The robot (see :func:`build_spec`).
        config: Scene settings; the defaults if None.

    Returns:
        The compiled model; the robot is body 1.
    """
    return build_spec(robot, config).compile()
