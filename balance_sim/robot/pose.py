"""A rigid transform as a position and a rotation matrix, and rotation helpers."""

from __future__ import annotations

import math
from collections.abc import Sequence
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
    def make(position: Vec3, rotation: Mat3) -> Pose:
        """Return ``Pose(position, rotation)``, built at half the cost (hot paths).

        The generated ``__init__`` of a frozen dataclass sets each field
        through ``object.__setattr__``; this fills the instance's dict
        directly. The same object: same fields, equality and repr.
        """
        pose = _new_object(Pose)
        fields = pose.__dict__
        fields["position"] = position
        fields["rotation"] = rotation
        return pose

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


_new_object = object.__new__


def cross(a: Vec3, b: Vec3) -> Vec3:
    """Return a x b for two 3-vectors (about 10 times cheaper than np.cross)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


# --- plain-float versions -----------------------------------------------------
# The observer's hot path works on Python floats: for 3-vectors and 3x3
# matrices, numpy's per-call overhead (~0.5-2 us) dwarfs the arithmetic. A
# rotation is then a flat row-major 9-tuple ``(r00, r01, r02, r10, ..., r22)``
# and a vector a 3-tuple.

#: A 3x3 matrix as a flat row-major tuple of 9 floats.
Rot9 = tuple[float, float, float, float, float, float, float, float, float]
#: A 3-vector as a tuple of floats.
Vec3f = tuple[float, float, float]


def quat_to_rot9(w: float, x: float, y: float, z: float) -> Rot9:
    """Return the rotation (row-major 9-tuple) of a quaternion (w, x, y, z); normalised here."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return (
        1 - 2 * (y * y + z * z),
        2 * (x * y - w * z),
        2 * (x * z + w * y),
        2 * (x * y + w * z),
        1 - 2 * (x * x + z * z),
        2 * (y * z - w * x),
        2 * (x * z - w * y),
        2 * (y * z + w * x),
        1 - 2 * (x * x + y * y),
    )


def rot9_to_quat(r: Sequence[float]) -> tuple[float, float, float, float]:
    """Return the unit quaternion (w, x, y, z), w >= 0, of a row-major rotation 9-tuple.

    Shepperd's method (see :func:`matrix_to_quat_wxyz`), on floats.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    tr = r00 + r11 + r22
    # the largest of the four (ties: the first, as numpy's argmax)
    k, best = 0, tr
    if r00 > best:
        k, best = 1, r00
    if r11 > best:
        k, best = 2, r11
    if r22 > best:
        k = 3
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        n = -n
    return w / n, x / n, y / n, z / n


def mat_mul9(a: Sequence[float], b: Sequence[float]) -> Rot9:
    """Return the product a @ b of two row-major 3x3 9-tuples."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = b
    return (
        a0 * b0 + a1 * b3 + a2 * b6,
        a0 * b1 + a1 * b4 + a2 * b7,
        a0 * b2 + a1 * b5 + a2 * b8,
        a3 * b0 + a4 * b3 + a5 * b6,
        a3 * b1 + a4 * b4 + a5 * b7,
        a3 * b2 + a4 * b5 + a5 * b8,
        a6 * b0 + a7 * b3 + a8 * b6,
        a6 * b1 + a7 * b4 + a8 * b7,
        a6 * b2 + a7 * b5 + a8 * b8,
    )


def mat_vec9(a: Sequence[float], v: Sequence[float]) -> Vec3f:
    """Return a @ v for a row-major 3x3 9-tuple and a 3-vector."""
    x, y, z = v
    return (
        a[0] * x + a[1] * y + a[2] * z,
        a[3] * x + a[4] * y + a[5] * z,
        a[6] * x + a[7] * y + a[8] * z,
    )


def cross3(a: Sequence[float], b: Sequence[float]) -> Vec3f:
    """Return a x b for two 3-vectors of floats."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rot_z9(angle: float) -> Rot9:
    """Return the rotation by ``angle`` rad about z as a row-major 9-tuple."""
    c, s = math.cos(angle), math.sin(angle)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


def quat_wxyz_to_matrix(quat: NDArray[np.float64]) -> Mat3:
    """Return the rotation matrix of a quaternion (w, x, y, z); normalised here."""
    w, x, y, z = (float(c) for c in quat)
    return np.array(quat_to_rot9(w, x, y, z)).reshape(3, 3)


def matrix_to_quat_wxyz(rot: Mat3) -> NDArray[np.float64]:
    """Return the unit quaternion (w, x, y, z), w >= 0, of a rotation matrix.

    Shepperd's method: divide by the largest of the four squared components,
    which keeps the result accurate for every rotation.
    """
    r = np.asarray(rot, dtype=float).ravel().tolist()
    return np.array(rot9_to_quat(r))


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
    return math.atan2(float(rot[1, 0]), float(rot[0, 0]))


def rot_z(angle: float) -> Mat3:
    """Return the rotation by ``angle`` rad about the world z axis."""
    return np.array(rot_z9(angle)).reshape(3, 3)


def with_yaw(rot: Mat3, yaw: float) -> Mat3:
    """Return ``rot`` with its yaw replaced by ``yaw``, its tilt kept.

    The result is Rz(yaw) Rz(yaw_of(rot))^T rot: a rotation about the world
    vertical leaves the tilt (the world vertical seen in the rotated frame,
    ``R^T e_z``) unchanged. This is mc_rtc's "merge roll and pitch of one
    rotation with the yaw of another".
    """
    return rot_z(yaw - yaw_of(rot)) @ rot
