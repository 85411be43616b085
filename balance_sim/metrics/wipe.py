"""The wiping figures, from a run's columns (arrays in, numbers out)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.metrics.push import force_tracking

FloatArray = NDArray[np.float64]

#: The wiping figures skip the first second of sliding (the onset transient,
#: reported separately), s.
WIPE_SETTLE_S = 1.0


@dataclass(frozen=True)
class WipeFigures:
    """The wiping figures computed from the series (NaN when there was no sliding).

    Attributes:
        sliding_time_s: Time spent in the sliding state, s.
        sliding_force_mean_N: Mean measured normal force, from 1 s after
            sliding starts to its end, N.
        sliding_force_rmse_N: RMS of measured minus target normal force, same window, N.
        onset_force_error_max_N: Largest |measured - target| normal force
            during the first second of sliding (the paper's transient), N.
        path_rmse_m: RMS distance in the wall plane between the palm and the
            planned path, same window as the force, m.
        path_error_max_m: Largest such distance, same window, m.
        friction_ratio_measured: Mean of |f_t| / f_n of the palm's measured
            wrench over the window's ticks where the palm is meant to slide.
        friction_ratio_model: Mean kinetic friction coefficient the
            controller's QP used over the same ticks.
        friction_estimate_final: The online estimate at the end of sliding.
        com_y_range_m: Range (max - min) of the ground-truth CoM y while
            sliding, m.
    """

    sliding_time_s: float
    sliding_force_mean_N: float
    sliding_force_rmse_N: float
    onset_force_error_max_N: float
    path_rmse_m: float
    path_error_max_m: float
    friction_ratio_measured: float
    friction_ratio_model: float
    friction_estimate_final: float
    com_y_range_m: float


def wipe_figures(
    t: FloatArray,
    target: FloatArray,
    measured: FloatArray,
    active: FloatArray,
    sliding: FloatArray,
    path_yz: FloatArray,
    palm_yz: FloatArray,
    tangential: FloatArray,
    friction_model: FloatArray,
    friction_estimate: FloatArray,
    com_y: FloatArray,
    settle_s: float = WIPE_SETTLE_S,
) -> WipeFigures:
    """Compute the wiping figures.

    Args:
        t: Tick times, s.
        target: Desired normal force, N.
        measured: Measured normal force, N.
        active: 1 while the controller is in its sliding state, else 0 (or NaN).
        sliding: 1 where the palm is meant to slide (planned speed above the
            sticking threshold), else 0.
        path_yz: Planned palm position in the wall plane, (n, 2), m.
        palm_yz: Ground-truth palm position in the wall plane, (n, 2), m.
        tangential: Measured tangential force on the palm, contact frame, (n, 2), N.
        friction_model: Friction coefficient the QP used, per tick.
        friction_estimate: Online estimate, per tick.
        com_y: Ground-truth CoM y, m.
        settle_s: Time after the start of sliding excluded from the window, s.
    """
    nan = float("nan")
    on = np.nan_to_num(active) > 0.5
    if not np.any(on):
        return WipeFigures(0.0, *([nan] * (len(dataclasses.fields(WipeFigures)) - 1)))
    idx = np.flatnonzero(on)
    t0, t1 = float(t[idx[0]]), float(t[idx[-1]])
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    window = on & (t >= t0 + settle_s)
    onset = on & (t < t0 + settle_s)
    mean, rmse = force_tracking(measured, target, window)
    err = np.abs(measured - target)
    onset_max = float(np.max(err[onset])) if np.any(onset) else nan
    dist = np.linalg.norm(np.asarray(palm_yz) - np.asarray(path_yz), axis=1)
    ok = window & np.isfinite(dist)
    path_rmse = float(np.sqrt(np.mean(dist[ok] ** 2))) if np.any(ok) else nan
    path_max = float(np.max(dist[ok])) if np.any(ok) else nan
    slide = window & (np.nan_to_num(sliding) > 0.5) & (measured > 1.0)
    if np.any(slide):
        ratio = np.linalg.norm(np.asarray(tangential)[slide], axis=1) / measured[slide]
        measured_ratio = float(np.mean(ratio))
        model_ratio = float(np.mean(np.asarray(friction_model)[slide]))
    else:
        measured_ratio = model_ratio = nan
    return WipeFigures(
        sliding_time_s=t1 - t0 + dt,
        sliding_force_mean_N=mean,
        sliding_force_rmse_N=rmse,
        onset_force_error_max_N=onset_max,
        path_rmse_m=path_rmse,
        path_error_max_m=path_max,
        friction_ratio_measured=measured_ratio,
        friction_ratio_model=model_ratio,
        friction_estimate_final=float(np.asarray(friction_estimate)[idx[-1]]),
        com_y_range_m=float(np.ptp(np.asarray(com_y)[on])),
    )


def friction_estimate_error(estimate: float, wall_friction: float) -> float:
    """Return |estimate - mu_wall| / mu_wall (0.1 = 10 %); NaN without a positive mu_wall."""
    if not wall_friction > 0:
        return float("nan")
    return abs(float(estimate) - wall_friction) / wall_friction
