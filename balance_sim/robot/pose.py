"""A rigid transform as a position and a rotation matrix (numpy only)."""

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

    @staticmethod
    def identity() -> Pose:
        """Return the identity transform."""
        return Pose(np.zeros(3), np.eye(3))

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


def cross(a: Vec3, b: Vec3) -> Vec3:
    """Return a x b for two 3-vectors (about 10 times cheaper than np.cross)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def quat_wxyz_to_matrix(quat: NDArray[np.float64]) -> Mat3:
    """Return the rotation matrix of a quaternion (w, x, y, z); normalised here."""
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat_wxyz(rot: Mat3) -> NDArray[np.float64]:
    """Return the unit quaternion (w, x, y, z), w >= 0, of a rotation matrix.

    Shepperd's method: divide by the largest of the four squared components,
    which keeps the result accurate for every rotation.
    """
    r = np.asarray(rot, dtype=float)
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    candidates = (tr, r[0, 0], r[1, 1], r[2, 2])
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = np.array(
            [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
        )
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = np.array(
            [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
        )
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = np.array(
            [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
        )
    else:
        s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = np.array(
            [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
        )
    q /= np.linalg.norm(q)
    return q if q[0] >= 0.0 else -q


def rotation_angle(rot_a: Mat3, rot_b: Mat3) -> float:
    """Return the angle, rad, of the rotation between two orientations.

    atan2(sin, cos) of the relative rotation, accurate near zero (arccos of
    the trace alone loses half the digits there).
    """
    r = rot_a.T @ rot_b
    s = 0.5 * math.hypot(r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
    c = 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)
    return math.atan2(s, c)


def yaw_of(rot: Mat3) -> float:
    """Return the heading, rad: the yaw of a Z-Y-X (yaw-pitch-roll) decomposition."""
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def rot_z(angle: float) -> Mat3:
    """Return the rotation by ``angle`` rad about the world z axis."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def with_yaw(rot: Mat3, yaw: float) -> Mat3:
    """Return ``rot`` with its yaw replaced by ``yaw``, its tilt kept.

    The result is Rz(yaw) Rz(yaw_of(rot))^T rot: a rotation about the world
    vertical leaves the tilt (the world vertical seen in the rotated frame,
    ``R^T e_z``) unchanged. This is mc_rtc's "merge roll and pitch of one
    rotation with the yaw of another".
    """
    return rot_z(yaw - yaw_of(rot)) @ rot
