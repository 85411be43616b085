"""The simulator's ground truth: what the metrics and the log may know, the controller not.

Conventions: world frame, SI units; a contact force is the one the world
exerts on the robot (DESIGN.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench

Vec3 = NDArray[np.float64]


@dataclass(frozen=True)
class Contact:
    """One MuJoCo contact between a robot geom and a world geom.

    Attributes:
        robot_geom: Name of the robot's geom (a sole or a palm pad).
        world_geom: Name of the world geom (floor, wall).
        position: Contact point, world frame, m.
        normal: Unit normal into the robot, world frame.
        force: Force that the world exerts on the robot, world frame, N.
        penetration: Depth of penetration, m (positive when penetrating).
    """

    robot_geom: str
    world_geom: str
    position: Vec3
    normal: Vec3
    force: Vec3
    penetration: float


@dataclass(frozen=True)
class GroundTruth:
    """The simulator's truth at time ``t``: for metrics and logs only.

    The per-site and per-sensor values are arrays, one row per name (what a
    loop records); :attr:`sites`, :attr:`site_rotations` and :attr:`wrenches`
    give them by name.

    Attributes:
        t: Simulation time, s.
        base_position: Waist position, world, m.
        base_quat: Waist orientation (w, x, y, z).
        base_linear_velocity: Waist linear velocity, world, m/s.
        com: Centre of mass of the robot, world, m.
        site_names: The contact sites (soles, palms), in the order of the rows below.
        site_positions: Their positions, world, m, (k, 3).
        site_matrices: Their rotation matrices (site to world), (k, 3, 3).
        sensor_names: The force sensors, in the order of the rows below.
        sensor_wrenches: Each force sensor's reading in world axes, (2, n, 3):
            [0] the forces, N, [1] the torques about the sensor's contact
            site, N m (what the measurements hold in the site's frame,
            rotated by the simulator's true rotation).
        contacts: Every robot-world contact (empty unless asked for).
    """

    t: float
    base_position: Vec3
    base_quat: NDArray[np.float64]
    base_linear_velocity: Vec3
    com: Vec3
    site_names: tuple[str, ...] = ()
    site_positions: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    site_matrices: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3, 3)))
    sensor_names: tuple[str, ...] = ()
    sensor_wrenches: NDArray[np.float64] = field(default_factory=lambda: np.zeros((2, 0, 3)))
    contacts: tuple[Contact, ...] = ()

    @cached_property
    def sites(self) -> dict[str, Vec3]:
        """Each contact site's position, world, m, by name."""
        return dict(zip(self.site_names, self.site_positions, strict=True))

    @cached_property
    def site_rotations(self) -> dict[str, NDArray[np.float64]]:
        """Each contact site's rotation matrix (site to world), by name."""
        return dict(zip(self.site_names, self.site_matrices, strict=True))

    @cached_property
    def wrenches(self) -> dict[str, Wrench]:
        """Each force sensor's reading in world axes (see :attr:`sensor_wrenches`), by name."""
        forces, torques = self.sensor_wrenches
        return {n: Wrench(forces[i], torques[i]) for i, n in enumerate(self.sensor_names)}

    def contact_force(self, robot_geom: str) -> Vec3:
        """Return the total force, N, world, that the world exerts on one robot geom."""
        total = np.zeros(3)
        for c in self.contacts:
            if c.robot_geom == robot_geom:
                total += c.force
        return total


def robot_contacts(
    model: mujoco.MjModel, data: mujoco.MjData, is_robot_geom: NDArray[np.bool_]
) -> tuple[Contact, ...]:
    """Return every contact between a robot geom and a world geom in ``data``.

    ``mj_contactForce`` gives the force in the contact frame (rows: normal,
    tangent 1, tangent 2) acting on geom2; the sign makes it the force on the
    robot's geom.

    Args:
        model: The model.
        data: The state (after a step or ``mj_forward``).
        is_robot_geom: Per geom, whether it belongs to the robot.
    """
    contacts = []
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        g1, g2 = int(con.geom1), int(con.geom2)
        if is_robot_geom[g1] == is_robot_geom[g2]:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        frame = con.frame.reshape(3, 3)
        robot, world, sign = (g2, g1, 1.0) if is_robot_geom[g2] else (g1, g2, -1.0)
        contacts.append(
            Contact(
                robot_geom=_geom_name(model, robot),
                world_geom=_geom_name(model, world),
                position=np.array(con.pos),
                normal=sign * frame[0],
                force=sign * (frame.T @ f6[:3]),
                penetration=float(-con.dist),
            )
        )
    return tuple(contacts)


def _geom_name(model: mujoco.MjModel, geom: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or str(geom)
