"""The palm's normal-force loop identified from the force ramp.

The admittance moves the palm into the wall at ``A (f_des - f)``; with an
effective stiffness K between the commanded palm and the measured force (the
pad, the arm's servos and the IK in series, and the body's own motion) the
force obeys
``f_dot = K A (f_des - f)``: a first-order loop of rate ``K A``. On a ramp of
slope r it lags by ``e = r / (K A)`` once its transient has died out, so

    K A = r / e,    K = r / (A e).

A palm motion into the wall that the admittance did not command (speed
``v_d``, m/s: the body turned about the feet by an orientation estimate that
drifts, say) adds to the loop, ``f_dot = K (A (f_des - f) + v_d)``, and
takes ``v_d / A`` off the lag: the K identified then counts it as stiffness
(from ``v_d = r / K`` on the lag is zero or negative, and the rate and K NaN).

The window is the second half of the ramp up: the transient decays as
exp(-K A t), so after half of a 3 s ramp it is below 1e-3 of its start for
K A >= 5 /s. The pad's own stiffness is the slope of the measured force
against the palm's true displacement along the wall normal in that window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ForceLoopFigures:
    """The identified loop (NaN when the run has no ramp to identify it on).

    Attributes:
        force_loop_lag_N: Mean f_des - f over the window, N.
        force_loop_rate_per_s: K A, 1/s.
        force_loop_stiffness_N_per_m: K, N/m.
        palm_pad_stiffness_N_per_m: df / dx of the palm's true penetration, N/m.
    """

    force_loop_lag_N: float
    force_loop_rate_per_s: float
    force_loop_stiffness_N_per_m: float
    palm_pad_stiffness_N_per_m: float


def ramp_window(t: FloatArray, target: FloatArray) -> NDArray[np.bool_]:
    """Return the ticks of the second half of the ramp up of ``target``.

    The ramp is the longest run of ticks whose target rises at its median
    positive rate (within 5 %; the first such run of that length).
    """
    t = np.asarray(t, dtype=float)
    target = np.asarray(target, dtype=float)
    out = np.zeros(len(t), dtype=bool)
    if len(t) < 3:
        return out
    rate = np.gradient(target, t)
    rising = rate > 1e-9
    if not np.any(rising):
        return out
    r = float(np.median(rate[rising]))
    on = np.abs(rate - r) <= 0.05 * r
    idx = np.flatnonzero(on)
    if len(idx) < 4:
        return out
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    ramp = max(runs, key=len)
    out[ramp[len(ramp) // 2 :]] = True
    return out


def force_loop_figures(
    t: FloatArray,
    target: FloatArray,
    measured: FloatArray,
    penetration: FloatArray,
    gain: float,
) -> ForceLoopFigures:
    """Identify the loop on the ramp up (see the module docstring).

    Args:
        t: Tick times, s.
        target: Desired normal force f_des, N.
        measured: Measured normal force f, N.
        penetration: The palm's true position along the wall normal into the
            wall, m (any origin).
        gain: The admittance A during the ramp, m/s per N.
    """
    nan = ForceLoopFigures(math.nan, math.nan, math.nan, math.nan)
    window = ramp_window(t, target)
    if np.count_nonzero(window) < 4 or gain <= 0:
        return nan
    t_w = np.asarray(t, dtype=float)[window]
    f_des = np.asarray(target, dtype=float)[window]
    f = np.asarray(measured, dtype=float)[window]
    x = np.asarray(penetration, dtype=float)[window]
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(x))):
        return nan
    r = float(np.polyfit(t_w, f_des, 1)[0])
    lag = float(np.mean(f_des - f))
    rate = r / lag if lag > 0 else math.nan
    slope = float(np.polyfit(x, f, 1)[0]) if np.ptp(x) > 0 else math.nan
    return ForceLoopFigures(lag, rate, rate / gain, slope)
