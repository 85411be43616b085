"""A motion from rest to rest: the speed profile of every palm path and contact slide.

Along a motion of length L the speed follows a quarter sine up to the cruise
speed v in T_a, stays there, and falls back the same way (no jump of
velocity, so no jump of the kinetic friction's direction other than at the
onset of sliding):

    s_dot(tau) = v sin(pi tau / (2 T_a))   for tau in [0, T_a],
    s(T_a) = 2 v T_a / pi,   duration L / v + 2 T_a (1 - 2 / pi).

A motion needs L >= 4 v T_a / pi to reach v and stop again.
"""

from __future__ import annotations

import math


def duration(length: float, speed: float, accel_time: float) -> float:
    """Return the time, s, of a motion of ``length`` m at ``speed`` m/s: L/v + 2 T_a (1 - 2/pi)."""
    return length / speed + 2.0 * accel_time * (1.0 - 2.0 / math.pi)


def min_length(speed: float, accel_time: float) -> float:
    """Return the shortest motion that reaches ``speed`` and stops again, m: 4 v T_a / pi."""
    return 4.0 * accel_time * speed / math.pi


def rest_to_rest(tau: float, length: float, speed: float, accel_time: float) -> tuple[float, float]:
    """Return (s, s_dot) of one rest-to-rest motion at time tau (m, m/s)."""
    ta = accel_time
    ramp = 2.0 * speed * ta / math.pi  # distance covered while accelerating
    total = duration(length, speed, ta)
    tau = min(max(tau, 0.0), total)
    if tau <= ta:
        a = math.pi * tau / (2.0 * ta)
        return ramp * (1.0 - math.cos(a)), speed * math.sin(a)
    rest = total - tau
    if rest <= ta:
        a = math.pi * rest / (2.0 * ta)
        return length - ramp * (1.0 - math.cos(a)), speed * math.sin(a)
    return ramp + speed * (tau - ta), speed
