"""A run's metrics.json figures and final status, from its recorded series.

The runner records one row per control tick (the columns of
:mod:`balance_sim.recording`); :func:`run_metrics` turns them into the figures
of ``metrics.json`` (:mod:`~balance_sim.metrics.push`,
:mod:`~balance_sim.metrics.wipe`) and the run's final status;
:func:`check_success` checks a scenario's success criteria against them.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from balance_sim.logging.series import RunSeries, state_sha256
from balance_sim.metrics.push import (
    SUSTAIN_S,
    baseline_limit,
    predicted_com_shift,
    push_figures,
)
from balance_sim.metrics.sensing import sensing_figures
from balance_sim.metrics.wipe import wipe_figures
from balance_sim.robot.description import PALMS
from balance_sim.statuses import worst

if TYPE_CHECKING:
    from balance_sim.scenario import Scenario

FloatArray = NDArray[np.float64]

#: The palm counts as having hit the wall when, before the force ramp starts,
#: its true normal force exceeds this many times the contact threshold.
IMPACT_FACTOR = 10.0

#: The hand counts as having lost the wall when, with a target above twice the
#: contact threshold, the measured force stays under the threshold this long, s.
LOST_CONTACT_S = 0.5


def check_success(
    metrics: dict[str, object],
    bounds: dict[str, tuple[float | None, float | None]],
    statuses: tuple[str, ...] | list[str] = (),
) -> dict[str, str]:
    """Return the failed criteria: name -> human-readable reason (empty when all pass).

    A criterion on a missing or NaN metric, or with a NaN bound (relative to
    a metric that was not measured), fails; with ``statuses``, a run
    status not among them fails (criterion "status").
    """
    failed: dict[str, str] = {}
    status = metrics.get("status")
    if statuses and status not in statuses:
        failed["status"] = f"status is '{status}', expected {' or '.join(statuses)}"
    for name, (lo, hi) in bounds.items():
        value = metrics.get(name)
        if not isinstance(value, int | float) or not np.isfinite(value):
            failed[name] = f"{name} is {value!r}"
            continue
        if any(b is not None and not math.isfinite(b) for b in (lo, hi)):
            failed[name] = f"{name}: its bound is relative to a metric that was not measured"
            continue
        if lo is not None and value < lo:
            failed[name] = f"{name} = {value:.4g} < {lo:.4g}"
        elif hi is not None and value > hi:
            failed[name] = f"{name} = {value:.4g} > {hi:.4g}"
    return failed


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
        "variant": sc.variant(),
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
    seed = sc.seed if sc.robot.sensors.seed is None else sc.robot.sensors.seed
    sensing = sensing_figures(sc.robot.sensors, seed, s)
    out["observer_tilt_error_max_deg"] = sensing["observer_tilt_error_max_deg"]
    out["sensing"] = sensing["sensing"]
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
    note = incomplete_note(sc)
    if note is not None:  # its duration ends it before its phases do
        out["status"] = worst(out["status"], "incomplete")
        out["notes"] = [note]
        out["unmeasured"] = {
            k: f"not measured: {note}"
            for k, v in out.items()
            if isinstance(v, float) and not math.isfinite(v)
        }
    return out


#: metrics.json key -> the distribution whose installed version it records.
LIBRARIES = {
    "balance_sim": "balance-sim",
    "mujoco": "mujoco",
    "mink": "mink",
    "proxsuite": "proxsuite",
    "pinocchio": "pin",
    "numpy": "numpy",
    "rerun": "rerun-sdk",
}


def incomplete_note(scenario: Scenario) -> str | None:
    """Return why a scenario's run ends before its phases do, or None when it does not.

    The run ends at ``scenario.sim_duration`` (its ``duration``, e.g. ``--duration 4``).

    The phases are the force profile's: approach, ramp up, hold, ramp down,
    rest (``force.total``); a scenario without a palm contact has none.
    """
    if not any(c.site in PALMS for c in scenario.contact):
        return None  # no hand, no force profile to follow
    f, duration = scenario.force, scenario.sim_duration
    hold_start = f.approach + f.ramp_up
    if duration >= f.total - 0.5 * scenario.control_period:
        return None
    if duration < hold_start:
        where = f"the hold would start at t = {hold_start:g} s (force.approach + force.ramp_up)"
    else:
        where = f"the hold started at t = {hold_start:g} s"
    return (
        f"incomplete: the run ends at t = {duration:.3g} s, before its phases end at "
        f"t = {f.total:g} s; {where}"
    )


def library_versions() -> dict[str, str]:
    """Return the installed versions (importlib.metadata) of balance-sim and its libraries.

    A distribution that is not installed reads "not installed".
    """
    from importlib import metadata

    out = {}
    for key, dist in LIBRARIES.items():
        try:
            out[key] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[key] = "not installed"
    return out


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
