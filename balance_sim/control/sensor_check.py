"""Force-sensor plausibility checks a real controller can run: stuck readings, biased ones.

- :class:`StuckDetector`: a six-axis reading that stays bit-identical for
  ``ticks`` consecutive control ticks while it is loaded is stuck. A real
  strain-gauge sensor's noise (and MuJoCo's contact forces, which change at
  every physics step) does not repeat all six 64-bit values; ``ticks`` = 5
  (25 ms at 200 Hz) leaves margin for a quantised sensor that repeats a
  value now and then, and is short against the time the body needs to react
  to a wrong force.
- :class:`ConsistencyCheck`: the palm's normal force against the feet's
  horizontal forces. In statics the feet's horizontal ground reaction balances
  the wall's force on the palm (the only other horizontal force, with no
  push, is the body's inertia m a), so the hand's normal force estimated from
  the feet, ``f_feet = -(F_left + F_right) . n`` (n the palm normal into the
  robot, horizontal part, :func:`feet_normal_force`), must match the palm
  sensor's. The gap, averaged over ``window`` (0.2 s, which averages the
  body's sway and the sensors' noise), must stay under ``threshold`` (5 N; a
  5 N error at 1.1 m moves the balancing CoM by h dF / (m g) = 1.4 cm, a
  tenth of the sole's half length) for ``persist`` (0.5 s): a short external
  push breaks the same balance while it lasts, and is a disturbance for
  balance to reject, not a sensor fault (the regression case faults/push
  ends without a sensor fault).

The same windowed check, on other pairs that physics ties together:

- the feet's weight (:func:`weight_gap`): the vertical forces of the floor on
  both soles plus the wall's on the palm carry the robot's weight, ``f_l +
  f_r + f_palm,z = m (g + z''_com)``, and the CoM barely moves vertically.
  A foot sensor off by more than :data:`WEIGHT_GAP_N` (10 N, 2.6 % of
  HRP-4's 383 N) for 0.5 s is biased (in push_wall the averaged gap stays
  under 3 N: tests/control/test_fault_handling.py);
- the gyro against the stance soles (:func:`gyro_gap`): a sole flat on the
  floor does not turn, so the base turns at minus the sole's rate relative to
  the base, which the joint rates give; the gyro must agree. A gap about
  any base axis, averaged signed (the gyro's white noise averages out; its
  norm would not), above :data:`GYRO_GAP_RAD_S` (0.01 rad/s; through the
  lever of about 0.8 m from the soles to the waist it would be an 8 mm/s
  velocity error) for 0.5 s is
  a gyro fault (in push_wall the averaged gap stays under 0.005 rad/s:
  tests/control/test_fault_handling.py).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Vec = NDArray[np.float64]


@dataclass
class StuckDetector:
    """Flags a reading that repeats bit for bit.

    Attributes:
        ticks: Consecutive identical readings that make it stuck.
        repeats: Current count of identical readings.
    """

    ticks: int = 5
    repeats: int = 0
    _last: bytes | None = field(default=None, repr=False)

    def reset(self) -> None:
        """Forget the history."""
        self.repeats = 0
        self._last = None

    def update(self, reading: Vec | tuple[Vec, ...], loaded: bool) -> bool:
        """Return True once the reading has been identical for ``ticks`` ticks while loaded.

        Args:
            reading: The six values, one array or several (force, torque):
                compared bit for bit.
            loaded: Whether the sensor is loaded (a stuck check applies).
        """
        parts = reading if isinstance(reading, tuple) else (reading,)
        raw = b"".join(np.asarray(r, dtype=np.float64).tobytes() for r in parts)
        if loaded and raw == self._last:
            self.repeats += 1
        else:
            self.repeats = 0
        self._last = raw
        return self.repeats + 1 >= self.ticks


@dataclass
class ConsistencyCheck:
    """Flags a palm normal force that the feet's horizontal forces do not confirm.

    Attributes:
        dt: Control period, s.
        threshold: Largest averaged gap, N.
        window: Averaging window, s (``window`` and ``dt`` are read at
            construction and at :meth:`reset`: the window's tick count).
        persist: Time the averaged gap must stay above the threshold, s.
        gap: The averaged gap (sensor minus feet estimate), N.
    """

    dt: float
    threshold: float = 5.0
    window: float = 0.2
    persist: float = 0.5
    gap: float = math.nan
    _values: deque[float] = field(default_factory=deque, repr=False)
    _sum: float = 0.0
    _above: float = 0.0
    _n: int = field(default=1, repr=False)

    def __post_init__(self) -> None:
        """Count the window's ticks."""
        self._n = max(1, round(self.window / self.dt))

    def reset(self) -> None:
        """Forget the history."""
        self._n = max(1, round(self.window / self.dt))
        self._values.clear()
        self._sum = 0.0
        self._above = 0.0
        self.gap = math.nan

    def update(self, f_sensor: float, f_feet: float, active: bool) -> bool:
        """Add one tick; return True when the gap has been too large for ``persist``.

        Args:
            f_sensor: Palm sensor's normal force, N.
            f_feet: The same force estimated from the feet, N.
            active: Whether the check applies (the palm pressing, readings finite).
        """
        if not active:
            if self._values or self._sum or self._above:
                self.reset()
            else:  # already reset (the usual case off the wall): only the gap to clear
                self.gap = math.nan
            return False
        n = self._n
        value = f_sensor - f_feet
        values = self._values
        values.append(value)
        self._sum += value
        if len(values) > n:
            self._sum -= values.popleft()
        if len(values) < n:
            return False
        self.gap = self._sum / n
        self._above = self._above + self.dt if abs(self.gap) > self.threshold else 0.0
        return self._above >= self.persist - 1e-9


def feet_normal_force(feet_xy: tuple[tuple[float, float], ...], nx: float, ny: float) -> float:
    """The palm's normal force that balances the feet's horizontal forces, N.

    ``-(sum of the feet's (x, y) forces) . n / |n|`` with n the palm normal's
    horizontal part; NaN for a horizontal palm (|n| < 1e-6).

    Args:
        feet_xy: Each sole's ground reaction force (x, y), world, N.
        nx: The palm normal's world x (into the robot).
        ny: Its world y.
    """
    norm = math.sqrt(nx * nx + ny * ny)
    if norm < 1e-6:
        return math.nan
    fx = fy = 0.0
    for x, y in feet_xy:
        fx += x
        fy += y
    return -(fx * nx + fy * ny) / norm


#: Largest averaged gap between the vertical contact forces and the weight, N
#: (see the module docstring).
WEIGHT_GAP_N = 10.0

#: Largest averaged gap between the gyro and the stance soles' rate, rad/s
#: (see the module docstring).
GYRO_GAP_RAD_S = 0.01


def weight_gap(vertical_forces: list[float], mass: float, gravity: float) -> float:
    """The vertical contact forces minus the robot's weight, N.

    Args:
        vertical_forces: World z force of each contact on the robot (the
            soles, the palm), N.
        mass: Robot mass, kg.
        gravity: Gravity's magnitude, m/s^2.
    """
    return sum(vertical_forces) - mass * gravity


def gyro_gap(
    gyro_base: tuple[float, float, float] | Vec,
    sole_rates: list[tuple[float, float, float]],
) -> float:
    """How far the gyro is from the rate the stance soles give the base, rad/s.

    Args:
        gyro_base: The gyro's reading in base axes, rad/s.
        sole_rates: Each stance sole's angular velocity relative to the base,
            base axes, rad/s (the base turns at minus it while the sole is
            flat on the floor).

    Returns:
        The norm of ``gyro + mean(sole rates)``; NaN without a stance sole.
    """
    if not sole_rates:
        return math.nan
    n = len(sole_rates)
    ex = float(gyro_base[0]) + sum(r[0] for r in sole_rates) / n
    ey = float(gyro_base[1]) + sum(r[1] for r in sole_rates) / n
    ez = float(gyro_base[2]) + sum(r[2] for r in sole_rates) / n
    return math.sqrt(ex * ex + ey * ey + ez * ez)


def kinematic_gyro(sole_rates: list[tuple[float, float, float]]) -> tuple[float, float, float]:
    """The base's angular velocity in base axes from the stance soles, rad/s.

    What a gyro would read (in base axes) if the soles are flat on the floor:
    minus their mean rate relative to the base. The controller feeds it to
    the observer in place of a gyro found faulty.
    """
    n = len(sole_rates)
    return (
        -sum(r[0] for r in sole_rates) / n,
        -sum(r[1] for r in sole_rates) / n,
        -sum(r[2] for r in sole_rates) / n,
    )
