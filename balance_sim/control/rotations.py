"""Rotation vectors: the logarithm and the exponential of SO(3).

A rotation vector is axis * angle (rad), the angle in [0, pi]. The frame
tasks' orientation errors (:mod:`balance_sim.control.tasks.local_frame`) are
:func:`rotation_log` of the rotation from the frame to its reference (a
numba kernel, so that the task's compiled error can call it); the palm's
reach interpolates its orientation with :func:`rotation_exp`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import kernel

Vec = NDArray[np.float64]

_EYE3 = np.eye(3)


@kernel
def rotation_log(rot: NDArray[np.float64]) -> Vec:
    """Return the rotation vector (axis * angle, rad) of a rotation matrix.

    Away from pi, ``angle / (2 sin angle) * (R - R^T)^vee``; within 1e-3 rad of
    pi the antisymmetric part vanishes and the axis comes from the symmetric
    part, ``a a^T = ((R + R^T) / 2 - cos I) / (1 - cos)``, its sign from
    ``R - R^T``.
    """
    w0 = rot[2, 1] - rot[1, 2]
    w1 = rot[0, 2] - rot[2, 0]
    w2 = rot[1, 0] - rot[0, 1]
    cos = max(-1.0, min(1.0, 0.5 * (rot[0, 0] + rot[1, 1] + rot[2, 2] - 1.0)))
    angle = math.acos(cos)
    out = np.empty(3)
    if angle < 1e-6:
        out[0], out[1], out[2] = 0.5 * w0, 0.5 * w1, 0.5 * w2
        return out
    if math.pi - angle >= 1e-3:
        scale = angle / (2.0 * math.sin(angle))
        out[0], out[1], out[2] = scale * w0, scale * w1, scale * w2
        return out
    aat = (0.5 * (rot + rot.T) - cos * np.eye(3)) / (1.0 - cos)
    k = int(np.argmax(np.diag(aat)))
    axis = aat[:, k] / math.sqrt(max(aat[k, k], 1e-300))
    axis = axis / np.linalg.norm(axis)
    if axis[0] * w0 + axis[1] * w1 + axis[2] * w2 < 0.0:
        axis = -axis
    return angle * axis


def rotation_exp(w: Vec) -> NDArray[np.float64]:
    """Return the rotation matrix of rotation vector ``w`` (rad): Rodrigues' formula."""
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.eye(3)
    x, y, z = (w / angle).tolist()
    kx = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return _EYE3 + math.sin(angle) * kx + (1.0 - math.cos(angle)) * kx @ kx
