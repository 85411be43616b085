"""References of the controller: the CoM task's second-order reference, the min-jerk ramp.

The CoM task is the paper's (mc_rtc's CoMTask): a second-order behaviour
towards the centroidal QP's CoM ``u``,

    x'' = K (u - x) + D (u' - x'),   D = 2 zeta sqrt(K)   (zeta = 1: critically damped),

whose state ``(x, x')`` (:class:`ComReference`) is the CoM reference the
whole-body IK tracks with ``x'`` fed forward. ``u'`` is mc_rtc's reference
velocity (``refVel``): the finite difference of ``u``, each component
clipped to ``max_speed`` (a jump of ``u``, a new plan, is followed as a
step), low-passed with time constant ``feed_time``. With it the reference
follows a ramp of ``u`` without lag once the low-pass has settled; without
it (``max_speed = 0``, mc_rtc's task without ``refVel``) it lags by
``D / K`` in time. A step of
``u`` is followed without overshoot for zeta >= 1. References that enter do so along
a min-jerk ramp (:func:`min_jerk`), whose velocity and acceleration are
zero at both ends.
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
class ComReference:
    """The second-order CoM reference (x, y): ``x'' = K (u - x) + D (u' - x')``.

    Integrated by semi-implicit Euler at period ``dt``: ``v += dt (K (u - x)
    + D (u' - v))``, then ``x += dt v`` (stable and without overshoot for
    ``sqrt(K) dt`` well below 1 and zeta >= 1), with ``u' = clip((u -
    u_prev) / dt, +-max_speed)`` per component (``u_prev = u`` at the first
    update after a reset), low-passed as ``w += dt / (feed_time + dt) (u' -
    w)`` and fed as ``w``.

    Attributes:
        stiffness: K, 1/s^2.
        damping_ratio: zeta; D = 2 zeta sqrt(K), 1/s.
        max_speed: Limit of each component of the fed-forward u', m/s (0:
            no feed-forward).
        feed_time: Time constant of the feed-forward's low-pass, s (0: none).
        dt: Period, s.
        value: Position x, m.
        velocity: Velocity x', m/s.
    """

    stiffness: float
    damping_ratio: float
    max_speed: float
    feed_time: float
    dt: float
    value: Vec = field(default_factory=lambda: np.zeros(2))
    velocity: Vec = field(default_factory=lambda: np.zeros(2))
    feed: Vec = field(default_factory=lambda: np.zeros(2))
    _last: Vec | None = None

    @property
    def damping(self) -> float:
        """D = 2 zeta sqrt(K), 1/s."""
        return 2.0 * self.damping_ratio * math.sqrt(self.stiffness)

    def reset(self, xy: Vec) -> None:
        """Start at rest at ``xy`` (m)."""
        self.value = np.array(xy, dtype=float)
        self.velocity = np.zeros(2)
        self.feed = np.zeros(2)
        self._last = None

    def update(self, target: Vec) -> Vec:
        """Advance one period towards ``target`` (m); return the new position (m)."""
        k, d, dt, vmax = self.stiffness, self.damping, self.dt, self.max_speed
        u0, u1 = float(target[0]), float(target[1])
        last = self._last
        r0 = r1 = 0.0
        if last is not None:
            r0 = min(vmax, max(-vmax, (u0 - float(last[0])) / dt))
            r1 = min(vmax, max(-vmax, (u1 - float(last[1])) / dt))
        self._last = np.array([u0, u1])
        a = dt / (self.feed_time + dt)
        r0 = float(self.feed[0]) + a * (r0 - float(self.feed[0]))
        r1 = float(self.feed[1]) + a * (r1 - float(self.feed[1]))
        self.feed = np.array([r0, r1])
        x0, x1 = float(self.value[0]), float(self.value[1])
        v0, v1 = float(self.velocity[0]), float(self.velocity[1])
        v0 += dt * (k * (u0 - x0) + d * (r0 - v0))
        v1 += dt * (k * (u1 - x1) + d * (r1 - v1))
        self.velocity = np.array([v0, v1])
        self.value = np.array([x0 + dt * v0, x1 + dt * v1])
        return self.value
