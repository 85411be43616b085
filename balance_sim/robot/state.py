"""The robot's state as the controller believes it: what an observer returns.

World frame, z up, SI units. The floating base is the waist body; its
orientation is given both as a unit quaternion (w, x, y, z) and as the
rotation matrix world-from-base; its angular velocity is in world axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import literal_unroll
from numpy.typing import NDArray

from balance_sim.jit import kernel
from balance_sim.robot.description import CONTACT_SITES
from balance_sim.robot.description import SOLES as _SOLES
from balance_sim.robot.pose import Pose

Vec3 = NDArray[np.float64]

#: The soles, in the order the observers list their per-sole values.
SOLES: tuple[str, ...] = _SOLES
#: Frames reported in :attr:`RobotState.frames`: the soles first, then the palms.
STATE_FRAMES: tuple[str, ...] = CONTACT_SITES


@kernel
def _all_finite(arrays: tuple[NDArray[np.float64], ...]) -> bool:
    """Return whether every value of every array is finite (no NaN, no +-inf)."""
    for a in literal_unroll(arrays):
        for x in a.flat:
            if not np.isfinite(x):
                return False
    return True


@dataclass(frozen=True)
class RobotState:
    """The robot's state as an observer estimates it, world frame.

    Attributes:
        t: Time of the measurements, s.
        base_position: Origin of the floating base (waist), m.
        base_quat: Base orientation, unit quaternion (w, x, y, z), w >= 0.
        base_rotation: Base orientation, world from base, 3x3.
        base_linear_velocity: Velocity of the base origin, world axes, m/s.
        base_angular_velocity: Angular velocity of the base, world axes, rad/s.
        q: Joint angles, rad, :attr:`RobotDescription.joints` order.
        qdot: Joint velocities, rad/s, same order.
        com: Centre of mass, m.
        com_velocity: CoM velocity, m/s.
        frames: World pose of each sole and palm site (:data:`STATE_FRAMES`).
        stance: Soles in contact (normal force above the threshold), sorted.
        sole_forces: Normal force on each sole, N (positive: pressed).
    """

    t: float
    base_position: Vec3
    base_quat: NDArray[np.float64]
    base_rotation: NDArray[np.float64]
    base_linear_velocity: Vec3
    base_angular_velocity: Vec3
    q: NDArray[np.float64]
    qdot: NDArray[np.float64]
    com: Vec3
    com_velocity: Vec3
    frames: dict[str, Pose] = field(default_factory=dict)
    stance: tuple[str, ...] = ()
    sole_forces: dict[str, float] = field(default_factory=dict)

    @property
    def base(self) -> Pose:
        """Return the base pose (world from base)."""
        return Pose(self.base_position, self.base_rotation)

    def qpos(self) -> NDArray[np.float64]:
        """Return the configuration in MuJoCo's convention (mink's Configuration.q)."""
        return np.concatenate([self.base_position, self.base_quat, self.q])

    def qvel(self) -> NDArray[np.float64]:
        """Return the velocity in MuJoCo's convention (base angular velocity in base axes)."""
        return np.concatenate(
            [
                self.base_linear_velocity,
                self.base_rotation.T @ self.base_angular_velocity,
                self.qdot,
            ]
        )

    def is_finite(self) -> bool:
        """Return whether every array of the state, frames included, is free of NaN and inf.

        :meth:`is_valid` without the orthonormality checks.
        """
        arrays = list(self._arrays())
        for p in self.frames.values():
            arrays.append(p.position)
            arrays.append(p.rotation)
        return bool(_all_finite(tuple(arrays)))

    def is_valid(self) -> bool:
        """Return whether every value is finite and every rotation is a rotation."""
        return (
            all(bool(np.all(np.isfinite(a))) for a in self._arrays())
            and self.base.is_valid(1e-6)
            and all(p.is_valid(1e-6) for p in self.frames.values())
        )

    def _arrays(self) -> tuple[NDArray[np.float64], ...]:
        return (
            self.base_position,
            self.base_quat,
            self.base_rotation,
            self.base_linear_velocity,
            self.base_angular_velocity,
            self.q,
            self.qdot,
            self.com,
            self.com_velocity,
        )
