"""How the CoM follows the centroidal QP: its delay and its hysteresis (arrays in, numbers out).

- :func:`ramp_mask`: the ticks where the force target changes (the ramps);
- :func:`com_lag`: the delay ``tau`` that best aligns the CoM with the QP's
  raw target over the ramps, ``argmin_tau sum |c(t) - r(t - tau)|^2``
  (horizontal components, ``r`` linearly interpolated between ticks);
- :func:`com_hysteresis`: the largest difference, at the same force target,
  between the CoM's forward shift on the way up and on the way down,
  ``max_F |s_up(F) - s_down(F)|``.

A CoM that follows its target without delay has ``tau = 0``; one that
follows it through a first-order lag of time constant T on a ramp has
``tau = T`` and a hysteresis of about ``2 T v`` (v: the target's speed).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: The largest delay :func:`com_lag` looks for, s.
MAX_LAG_S = 2.0
#: The force targets at which :func:`com_hysteresis` compares the two ramps.
HYSTERESIS_POINTS = 101


def ramp_mask(target: FloatArray, tol: float = 1e-9) -> NDArray[np.bool_]:
    """Return the ticks where the force target changes from the tick before (N)."""
    out = np.zeros(len(target), dtype=bool)
    if len(target) > 1:
        out[1:] = np.abs(np.diff(target)) > tol
    return out


def com_lag(
    t: FloatArray,
    com: FloatArray,
    com_target: FloatArray,
    mask: NDArray[np.bool_],
    max_lag: float = MAX_LAG_S,
) -> float:
    """Return the delay of ``com`` behind ``com_target`` over ``mask``, s.

    Args:
        t: Tick times, s, increasing, evenly spaced.
        com: The CoM, (n, k) (k horizontal components) or (n,), m.
        com_target: The target it follows, the same shape, m.
        mask: The ticks compared (the ramps).
        max_lag: The largest delay tried, s; the delays tried are every tick
            from 0 to it.

    Returns:
        The delay of least squared distance (NaN with fewer than 3 ticks in
        ``mask``, non-finite data there, or a target that does not move
        over ``mask``: every delay fits it alike).
    """
    c = np.asarray(com, dtype=float).reshape(len(t), -1)
    r = np.asarray(com_target, dtype=float).reshape(len(t), -1)
    if np.count_nonzero(mask) < 3 or len(t) < 2:
        return math.nan
    if not (np.all(np.isfinite(c[mask])) and np.all(np.isfinite(r))):
        return math.nan
    if float(np.max(np.ptp(r[mask], axis=0))) <= 1e-9:
        return math.nan
    dt = float(np.median(np.diff(t)))
    tm = t[mask]
    best, best_cost = math.nan, math.inf
    for k in range(round(max_lag / dt) + 1):
        tau = k * dt
        shifted = np.column_stack([np.interp(tm - tau, t, r[:, j]) for j in range(r.shape[1])])
        d = c[mask] - shifted
        cost = float(np.sum(d * d))
        if cost < best_cost:
            best, best_cost = tau, cost
    return best


def com_hysteresis(
    target: FloatArray, shift: FloatArray, peak: float, points: int = HYSTERESIS_POINTS
) -> float:
    """Return the largest gap between the up and the down ramp's CoM shift at one force, m.

    The up ramp is every tick before the target first reaches ``peak`` where
    the target rises; the down ramp every tick after it last leaves ``peak``
    where the target falls. Each ramp's shift is interpolated at ``points``
    force targets spread over the force range both ramps cover.

    Args:
        target: Force target, N.
        shift: The CoM's forward shift, m (e.g. x minus its value at rest).
        peak: The force profile's peak, N.
        points: Number of forces compared.

    Returns:
        ``max_F |s_up(F) - s_down(F)|``, m (NaN without both ramps).
    """
    at_peak = np.flatnonzero(np.abs(target - peak) <= 1e-9 * max(1.0, abs(peak)))
    if peak <= 0 or len(at_peak) == 0:
        return math.nan
    ramp = ramp_mask(target)
    up = ramp.copy()
    up[at_peak[0] :] = False
    down = ramp.copy()
    down[: at_peak[-1] + 1] = False
    rising = np.zeros(len(target), dtype=bool)
    rising[1:] = np.diff(target) > 0
    up &= rising
    down &= ~rising
    if np.count_nonzero(up) < 2 or np.count_nonzero(down) < 2:
        return math.nan
    f_up, s_up = target[up], shift[up]
    f_dn, s_dn = target[down][::-1], shift[down][::-1]
    lo = max(float(f_up.min()), float(f_dn.min()))
    hi = min(float(f_up.max()), float(f_dn.max()))
    if not hi > lo:
        return math.nan
    forces = np.linspace(lo, hi, points)
    gap = np.interp(forces, f_up, s_up) - np.interp(forces, f_dn, s_dn)
    return float(np.max(np.abs(gap)))
