"""A rigid transform as a position and a rotation matrix, and the heading of a rotation.

Conventions: a :class:`Pose` of a frame B in a frame A maps B's coordinates
to A's, ``p_A = rotation @ p_B + position``; ``rotation`` is A from B (its
columns are B's axes in A). The world's z axis is vertical (up), so the
heading (yaw) of a rotation is the angle of its x axis seen from above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vec3 = NDArray[np.float64]
Mat3 = NDArray[np.float64]


@dataclass(frozen=True)
class Pose:
    """Pose of a frame B in a frame A: ``p_A = rotation @ p_B + position``.

    Attributes:
        position: Origin of B in A, m, shape (3,).
        rotation: Rotation matrix A from B (columns: B's axes in A), shape (3, 3).
    """

    position: Vec3
    rotation: Mat3

    def __matmul__(self, other: Pose) -> Pose:
        """Compose: (A from B) @ (B from C) = A from C."""
        return Pose(self.rotation @ other.position + self.position, self.rotation @ other.rotation)

    def inverse(self) -> Pose:
        """Return B from A."""
        rt = self.rotation.T
        return Pose(-rt @ self.position, rt)

    def apply(self, point: Vec3) -> Vec3:
        """Map a point from B coordinates to A coordinates."""
        return self.rotation @ point + self.position

    def is_valid(self, tol: float = 1e-9) -> bool:
        """Return whether the values are finite and the rotation is orthonormal, det +1."""
        r = self.rotation
        return bool(
            np.all(np.isfinite(self.position))
            and np.all(np.isfinite(r))
            and np.allclose(r.T @ r, np.eye(3), atol=tol)
            and abs(np.linalg.det(r) - 1.0) < tol
        )


def yaw_of(rot: Mat3) -> float:
    """Return the heading, rad: the yaw of a Z-Y-X (yaw-pitch-roll) decomposition.

    ``atan2(R[1, 0], R[0, 0])``: the angle, about the world z axis, of the
    frame's x axis projected on the horizontal plane.
    """
    return math.atan2(float(rot[1, 0]), float(rot[0, 0]))


def rot_z(angle: float) -> Mat3:
    """Return the rotation by ``angle`` rad about the z axis."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
