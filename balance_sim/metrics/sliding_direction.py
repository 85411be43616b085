"""Whether the QP's friction on a sliding palm opposes the palm's real motion.

A sliding contact's friction is ``-mu N s`` with s the unit sliding velocity
the controller gives the QP. The figure compares the QP's friction direction
(its tangential force target) with the opposite of the palm's measured
velocity, both in the wall's plane: 0 deg when the QP's friction opposes the
real motion, 180 deg when it pushes along it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: The palm counts as moving above this measured speed in the wall's plane, m/s.
MOVING_SPEED = 0.01


def direction_errors_deg(
    t: FloatArray,
    friction_target: FloatArray,
    palm_position: FloatArray,
    normal: FloatArray,
    sliding: FloatArray,
) -> FloatArray:
    """Return, per tick, the angle between the QP's friction and -(palm velocity), deg.

    NaN at the ticks that do not count: the QP's contact not sliding, the palm
    slower than :data:`MOVING_SPEED`, or no tangential direction.

    Args:
        t: Tick times, s, (n,).
        friction_target: The QP's friction on the palm, world, (n, 3): its
            force target, or any vector along it (e.g. minus the sliding
            velocity it was given).
        palm_position: The palm's true position, world, (n, 3), m.
        normal: The wall's unit normal, world, (3,).
        sliding: Whether the QP's palm contact slides, per tick (n,).
    """
    n_hat = np.asarray(normal, dtype=float)
    n_hat = n_hat / np.linalg.norm(n_hat)
    f = np.asarray(friction_target, dtype=float)
    p = np.asarray(palm_position, dtype=float)
    out = np.full(len(t), math.nan)
    if len(t) < 3:
        return out
    v = np.gradient(p, np.asarray(t, dtype=float), axis=0)
    f_t = f - np.outer(f @ n_hat, n_hat)
    v_t = v - np.outer(v @ n_hat, n_hat)
    speed = np.linalg.norm(v_t, axis=1)
    f_norm = np.linalg.norm(f_t, axis=1)
    ok = (np.nan_to_num(sliding) > 0.5) & (speed > MOVING_SPEED) & (f_norm > 1e-12)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = -np.einsum("ij,ij->i", f_t, v_t) / (f_norm * speed)
    out[ok] = np.degrees(np.arccos(np.clip(cos[ok], -1.0, 1.0)))
    return out


def direction_error_p95_deg(errors: FloatArray) -> float:
    """Return the 95th percentile of the counted ticks' errors, deg (NaN without any)."""
    e = np.asarray(errors, dtype=float)
    e = e[np.isfinite(e)]
    return float(np.percentile(e, 95)) if len(e) else math.nan


def wrong_way_fraction(errors: FloatArray) -> float:
    """Return the fraction of the counted ticks whose friction is along the motion (> 90 deg)."""
    e = np.asarray(errors, dtype=float)
    e = e[np.isfinite(e)]
    return float(np.mean(e > 90.0)) if len(e) else math.nan
