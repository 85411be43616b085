"""Smoothing of the controller's references: the CoM target's filter, the min-jerk ramp.

A CoM target that jumps (a new contact, an infeasible tick, the preload's
onset) would ask the body for an acceleration it answers by pitching on its
servos; the controller therefore slew-limits and low-passes the QP's CoM
(:class:`ComSmoother`) and brings references in along a min-jerk ramp
(:func:`min_jerk`), whose velocity and acceleration are zero at both ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Vec = NDArray[np.float64]


def min_jerk(s: float) -> float:
    """Return the min-jerk ramp ``10 s^3 - 15 s^4 + 6 s^5`` at ``s`` clipped to [0, 1]."""
    s = min(1.0, max(0.0, s))
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass
class ComSmoother:
    """Slew-rate limit, then a first-order filter, of the CoM target (x, y).

    ``slewed`` moves towards the target by at most ``max_speed * dt`` per
    tick; ``value`` follows ``slewed`` as ``value += dt / (filter_time + dt)
    (slewed - value)`` (the backward-Euler first-order filter of time
    constant ``filter_time``).

    Attributes:
        max_speed: m/s.
        filter_time: s (0: no filter).
        dt: Period, s.
        slewed: Output of the slew limiter, m.
        value: Output, m.
    """

    max_speed: float
    filter_time: float
    dt: float
    slewed: Vec = field(default_factory=lambda: np.zeros(2))
    value: Vec = field(default_factory=lambda: np.zeros(2))

    def reset(self, xy: Vec) -> None:
        """Start at rest at ``xy`` (m)."""
        self.slewed = np.array(xy, dtype=float)
        self.value = np.array(xy, dtype=float)

    def update(self, target: Vec) -> Vec:
        """Move towards ``target`` (m) by one period; return the smoothed value (m)."""
        sx, sy = float(self.slewed[0]), float(self.slewed[1])
        dx, dy = float(target[0]) - sx, float(target[1]) - sy
        norm = math.sqrt(dx * dx + dy * dy)
        limit = self.max_speed * self.dt
        if norm > limit:
            scale = limit / norm
            dx, dy = dx * scale, dy * scale
        sx, sy = sx + dx, sy + dy
        self.slewed = np.array([sx, sy])
        if self.filter_time > 0.0:
            a = self.dt / (self.filter_time + self.dt)
            vx, vy = float(self.value[0]), float(self.value[1])
            self.value = np.array([vx + a * (sx - vx), vy + a * (sy - vy)])
        else:
            self.value = self.slewed.copy()
        return self.value
