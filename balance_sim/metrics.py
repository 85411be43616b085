"""A run's figures and status, computed from its recorded series.

The runner records one row per control tick (the columns of
:mod:`balance_sim.recording`); this module turns the columns into the figures
of ``metrics.json`` (:func:`run_metrics`) and the run's final status
(:func:`final_status`). The figure functions take arrays, not the simulator,
so they are tested on synthetic signals.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from balance_sim.logging.series import RunSeries, state_sha256

if TYPE_CHECKING:
    from balance_sim.scenario import Scenario

FloatArray = NDArray[np.float64]

#: Run statuses, worst first: the run's status is the worst that happened.
STATUSES = (
    "diverged",
    "fell",
    "infeasible",
    "lost-contact",
    "force-not-reached",
    "sensor-fault",
    "ok",
)

#: The hand counts as having lost the wall when, with a target above twice the
#: contact threshold, the measured force stays under the threshold this long, s.
LOST_CONTACT_S = 0.5

#: A sole counts as flat while it tilts less than this, deg (the acceptance's bound).
FLAT_TILT_DEG = 1.0
#: How long a force must be held to count as sustained, s.
SUSTAIN_S = 0.5


def hold_mask(target: FloatArray, peak: float, tol: float = 1e-9) -> NDArray[np.bool_]:
    """Return the ticks of the hold phase: the target at its peak value."""
    return np.abs(target - peak) <= tol * max(1.0, abs(peak))


def force_tracking(
    measured: FloatArray, target: FloatArray, mask: NDArray[np.bool_]
) -> tuple[float, float]:
    """Return (mean measured force, RMS tracking error) over ``mask``, N."""
    if not np.any(mask):
        return float("nan"), float("nan")
    m = measured[mask]
    e = m - target[mask]
    return float(np.mean(m)), float(np.sqrt(np.mean(e * e)))


def max_sustained(
    t: FloatArray, force: FloatArray, flat: NDArray[np.bool_], window: float = SUSTAIN_S
) -> float:
    """Return the highest force held for ``window`` seconds with the feet flat, N.

    For every window of that length the held force is the window's minimum
    (NaN-free ticks only); windows with a non-flat tick do not count.

    Args:
        t: Tick times, s, increasing.
        force: Measured normal force, N.
        flat: Whether both soles were flat at each tick.
        window: Duration, s.
    """
    n = len(t)
    if n == 0:
        return 0.0
    dt = float(np.median(np.diff(t))) if n > 1 else window
    w = max(1, round(window / dt))
    if n < w:
        return 0.0
    f = np.where(flat & np.isfinite(force), force, -np.inf)
    # minimum over each window of w ticks, via a strided view
    windows = np.lib.stride_tricks.sliding_window_view(f, w)
    best = float(np.max(np.min(windows, axis=1)))
    return max(best, 0.0)


def pearson(x: FloatArray, y: FloatArray) -> float:
    """Return the Pearson correlation of two signals (NaN rows dropped)."""
    ok = np.isfinite(x) & np.isfinite(y)
    if np.count_nonzero(ok) < 3:
        return float("nan")
    xs, ys = x[ok] - np.mean(x[ok]), y[ok] - np.mean(y[ok])
    den = float(np.sqrt(np.sum(xs * xs) * np.sum(ys * ys)))
    return float(np.sum(xs * ys) / den) if den > 0 else float("nan")


def baseline_limit(mass: float, gravity: float, heel_distance: float, hand_height: float) -> float:
    """Return the wall force at which a fixed CoM tips the robot back, N: m g d / h.

    With the CoM held over the feet, a horizontal force F at height h moves the
    CoP back by h F / (m g); the soles stop being flat when it reaches the heel
    edge, at distance d behind the initial CoM.
    """
    return mass * gravity * heel_distance / hand_height


def predicted_com_shift(mass: float, gravity: float, force: float, hand_height: float) -> float:
    """Return the forward CoM shift that balances a wall force F at height h, m: h F / (m g)."""
    return hand_height * force / (mass * gravity)


@dataclass(frozen=True)
class PushFigures:
    """The push-wall figures computed from the series."""

    hold_force_mean_N: float
    hold_force_rmse_N: float
    max_sustained_force_N: float
    com_shift_at_target_m: float
    com_force_correlation: float
    max_foot_tilt_deg: float
    max_foot_slip_m: float
    observer_com_error_max_m: float
    tick_us_median: float
    qp_us_median: float


def push_figures(
    t: FloatArray,
    target: FloatArray,
    measured: FloatArray,
    com_gt: FloatArray,
    com_est: FloatArray,
    tilt_deg: FloatArray,
    slip_m: FloatArray,
    tick_us: FloatArray,
    qp_us: FloatArray,
    peak: float,
    settle_s: float = 0.5,
) -> PushFigures:
    """Compute the push-wall figures.

    Args:
        t: Tick times, s.
        target: Desired normal force, N.
        measured: Measured normal force, N.
        com_gt: Ground-truth CoM, (n, 3), m.
        com_est: Observer's CoM, (n, 3), m.
        tilt_deg: Larger sole tilt, deg.
        slip_m: Larger sole slip, m.
        tick_us: Controller tick time, us.
        qp_us: QP time, us (0 or NaN where no QP runs).
        peak: The force profile's peak, N.
        settle_s: Initial settling excluded from tilt/slip/observer figures, s.
    """
    hold = hold_mask(target, peak) if peak > 0 else np.zeros(len(t), dtype=bool)
    mean, rmse = force_tracking(measured, target, hold)
    flat = tilt_deg < FLAT_TILT_DEG
    sustained = max_sustained(t, measured, flat)
    # CoM shift: hold mean minus the mean over the last 0.5 s before the ramp starts
    started = np.nonzero(target > 0)[0]
    if len(started) and np.any(hold):
        k0 = started[0]
        rest = (t < t[k0]) & (t >= t[k0] - 0.5)
        rest_x = float(np.mean(com_gt[rest, 0])) if np.any(rest) else float(com_gt[0, 0])
        shift = float(np.mean(com_gt[hold, 0])) - rest_x
    else:
        shift = float("nan")
    after = t >= t[0] + settle_s
    err = np.linalg.norm(com_est - com_gt, axis=1)

    def _max(x: FloatArray) -> float:
        x = x[after & np.isfinite(x)]
        return float(np.max(x)) if len(x) else float("nan")

    def _median(x: FloatArray) -> float:
        x = x[np.isfinite(x) & (x > 0)]
        return float(np.median(x)) if len(x) else float("nan")

    return PushFigures(
        hold_force_mean_N=mean,
        hold_force_rmse_N=rmse,
        max_sustained_force_N=sustained,
        com_shift_at_target_m=shift,
        com_force_correlation=pearson(com_gt[:, 0] - com_gt[0, 0], measured),
        max_foot_tilt_deg=_max(tilt_deg),
        max_foot_slip_m=_max(slip_m),
        observer_com_error_max_m=_max(err),
        tick_us_median=_median(tick_us),
        qp_us_median=_median(qp_us),
    )


def check_success(
    metrics: dict[str, object], bounds: dict[str, tuple[float | None, float | None]]
) -> dict[str, str]:
    """Return the failed criteria: name -> human-readable reason (empty when all pass).

    A criterion on a missing or NaN metric fails.
    """
    failed: dict[str, str] = {}
    for name, (lo, hi) in bounds.items():
        value = metrics.get(name)
        if not isinstance(value, int | float) or not np.isfinite(value):
            failed[name] = f"{name} is {value!r}"
            continue
        if lo is not None and value < lo:
            failed[name] = f"{name} = {value:.4g} < {lo:.4g}"
        elif hi is not None and value > hi:
            failed[name] = f"{name} = {value:.4g} > {hi:.4g}"
    return failed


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
        friction_ratio_error: |measured - model| / model.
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
    friction_ratio_error: float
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
        return WipeFigures(0.0, *([nan] * 10))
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
        friction_ratio_error=abs(measured_ratio - model_ratio) / model_ratio
        if model_ratio > 0
        else nan,
        friction_estimate_final=float(np.asarray(friction_estimate)[idx[-1]]),
        com_y_range_m=float(np.ptp(np.asarray(com_y)[on])),
    )


def worst(a: str, b: str) -> str:
    """Return the worse of two :data:`STATUSES`."""
    return a if STATUSES.index(a) <= STATUSES.index(b) else b


def lost_contact(series: RunSeries, threshold: float) -> bool:
    """Return whether the hand lost the wall (see :data:`LOST_CONTACT_S`).

    Args:
        series: The run's series.
        threshold: The force that counts as contact, N.
    """
    if len(series) < 2:
        return False
    target = np.asarray(series["hand_force_target"])
    measured = np.asarray(series["hand_force_measured"])
    lost = (target > 2 * threshold) & (measured < threshold)
    need = max(1, round(LOST_CONTACT_S / _tick(series)))
    run = 0
    for flag in lost:
        run = run + 1 if flag else 0
        if run >= need:
            return True
    return False


def _tick(series: RunSeries) -> float:
    return float(np.median(np.diff(series.t)))


def run_metrics(
    scenario: Scenario,
    controller: str,
    series: RunSeries,
    *,
    status: str,
    duration: float,
    wall_s: float,
    phases: list[str],
    mass: float,
    gravity: float,
    soles: dict[str, FloatArray],
) -> dict[str, Any]:
    """Return a run's figures and final status: metrics.json without success and events.

    The final status is the loop's, made worse by "lost-contact" (see
    :func:`lost_contact`) and by "force-not-reached" (the hold's mean force
    further than the force profile's tolerance from its target).

    Args:
        scenario: The scenario run.
        controller: The controller kind.
        series: The run's series.
        status: The worst status of the loop (controller and plant).
        duration: Simulated time, s.
        wall_s: Wall-clock time of the loop, s.
        phases: The controller's phases in the order they came.
        mass: The robot's mass, kg.
        gravity: The magnitude of gravity, m/s^2.
        soles: Each sole site's position at the start, world, m.
    """
    s, sc = series, scenario
    feet = [c for c in sc.contact if c.site in soles]
    # d: initial CoM to the heel edge (the soles start flat, x forward)
    heel = min(float(soles[c.site][0]) - c.half_length for c in feet) if feet else math.nan
    d = float(s["com_gt"][0, 0] - heel)
    peak = sc.force.target
    fig = push_figures(
        s.t,
        s["hand_force_target"],
        s["hand_force_measured"],
        s["com_gt"],
        s["com_est"],
        s["foot_tilt_deg"],
        s["foot_slip_m"],
        s["tick_us"],
        s["qp_us"],
        peak=peak,
    )
    # h: the palm's height above the soles while it pushes (ground truth), or
    # the scenario's design value when the hand never pushed
    h = sc.scene.palm_height
    pushing = np.asarray(s["hand_force_target"]) > 0
    if np.any(pushing):
        sole_z = min(float(soles[c.site][2]) for c in feet) if feet else 0.0
        h = float(np.mean(s["palm_gt"][pushing, 2])) - sole_z
    predicted_shift = predicted_com_shift(mass, gravity, peak, h)
    if lost_contact(s, sc.force.contact_threshold):
        status = worst(status, "lost-contact")
    out: dict[str, Any] = {
        "scenario": sc.name,
        "controller": controller,
        "status": status,
        "duration_s": duration,
        "target_force_N": peak,
        "hand_height_m": h,
        "predicted_baseline_limit_N": baseline_limit(mass, gravity, d, h),
        "predicted_com_shift_m": predicted_shift,
        **dataclasses.asdict(fig),
        "com_shift_ratio": fig.com_shift_at_target_m / predicted_shift
        if predicted_shift > 0
        else float("nan"),
        "realtime_factor": duration / wall_s if wall_s > 0 else math.nan,
        "mass_kg": mass,
        "heel_distance_m": d,
        "phases": phases,
        "seed": sc.seed,
        "scenario_sha256": sc.digest(),
        "state_sha256": state_sha256(s),
        "versions": library_versions(),
    }
    if sc.wipe is not None:
        out.update(_wipe_metrics(s))
    if "ctl/force_limit_N" in s:  # an infeasible target: the force the controller fell back to
        limit = np.asarray(s["ctl/force_limit_N"], dtype=float)
        capped = np.isfinite(limit)
        out["force_limit_N"] = float(np.min(limit[capped])) if np.any(capped) else math.nan
        # the largest measured normal force held over SUSTAIN_S while the limit applied
        n = max(1, round(SUSTAIN_S / _tick(s))) if len(s) > 1 else 1
        held = np.convolve(np.asarray(s["hand_force_measured"]), np.ones(n) / n, mode="same")
        out["force_reached_N"] = float(np.max(held[capped])) if np.any(capped) else math.nan
    held_mean = fig.hold_force_mean_N
    if math.isfinite(held_mean) and abs(held_mean - peak) > sc.force.tolerance:
        out["status"] = worst(out["status"], "force-not-reached")
    return out


def library_versions() -> dict[str, str]:
    """Return the versions of balance-sim and of the libraries a run's figures depend on."""
    import mink
    import mujoco
    import pinocchio
    import proxsuite

    from balance_sim import __version__

    return {
        "balance_sim": __version__,
        "mujoco": mujoco.__version__,
        "mink": getattr(mink, "__version__", "unknown"),
        "proxsuite": getattr(proxsuite, "__version__", "unknown"),
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
    }


def _wipe_metrics(s: RunSeries) -> dict[str, Any]:
    """Return the wiping figures (:func:`wipe_figures`) of a run's series."""
    n = len(s)

    def col(name: str) -> FloatArray:
        return np.asarray(s[name]) if name in s else np.full(n, np.nan)

    fig = wipe_figures(
        s.t,
        s["hand_force_target"],
        s["hand_force_measured"],
        col("ctl/wipe_active"),
        col("ctl/wipe_sliding"),
        np.column_stack([col("ctl/path_y"), col("ctl/path_z")]),
        np.asarray(s["palm_gt"])[:, 1:],
        np.column_stack([col("ctl/hand_ft_x"), col("ctl/hand_ft_y")]),
        col("ctl/friction_qp"),
        col("ctl/friction_estimate"),
        np.asarray(s["com_gt"])[:, 1],
    )
    out = dataclasses.asdict(fig)
    # the CoM support area's extent in y when sliding starts (wider with the feet apart)
    active = np.flatnonzero(np.nan_to_num(col("ctl/wipe_active")) > 0.5)
    out["csa_width_y_m"] = float(col("ctl/csa_width_y")[active[0]]) if len(active) else math.nan
    return out
