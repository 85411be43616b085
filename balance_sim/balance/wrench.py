"""A contact wrench: a force and a torque about a point the owner states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vec3 = NDArray[np.float64]


@dataclass(frozen=True)
class Wrench:
    """A force and a torque.

    Attributes:
        force: Force, N, shape (3,).
        torque: Torque, N m, shape (3,), about the point the owner states.
    """

    force: Vec3
    torque: Vec3

    def as_vector(self) -> NDArray[np.float64]:
        """Return the 6-vector (force, torque), force first as in the paper."""
        return np.concatenate([self.force, self.torque])

    @staticmethod
    def zero() -> Wrench:
        """Return the zero wrench."""
        return Wrench(np.zeros(3), np.zeros(3))
