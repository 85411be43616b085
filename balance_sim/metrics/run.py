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
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from balance_sim.logging.series import SOLE_PREFIX, RunSeries, state_sha256
from balance_sim.metrics.com import com_hysteresis, com_lag, ramp_mask
from balance_sim.metrics.force_loop import force_loop_figures
from balance_sim.metrics.hands import hands_table, predicted_com_shift_hands
from balance_sim.metrics.margin import margin_figures
from balance_sim.metrics.push import (
    SUSTAIN_S,
    baseline_limit,
    cop_inside,
    hold_mask,
    predicted_com_shift,
    push_figures,
)
from balance_sim.metrics.sensing import sensing_figures
from balance_sim.metrics.sliding_direction import (
    direction_error_p95_deg,
    direction_errors_deg,
    wrong_way_fraction,
)
from balance_sim.metrics.sole_slide import other_soles_slip, sole_figures
from balance_sim.metrics.switching import hand_switch_figures
from balance_sim.metrics.wipe import friction_estimate_error, wipe_figures
from balance_sim.robot.description import PALMS
from balance_sim.statuses import worst

if TYPE_CHECKING:
    from balance_sim.scenario import Scenario

FloatArray = NDArray[np.float64]

#: The wall's normal into the robot (the wall's face is x = const ahead).
WALL_NORMAL = np.array([-1.0, 0.0, 0.0])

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

    A dotted name reaches into a table (:func:`metric_value`). A criterion on
    a missing or NaN metric, or with a NaN bound (relative to
    a metric that was not measured), fails; with ``statuses``, a run
    status not among them fails (criterion "status").
    """
    failed: dict[str, str] = {}
    status = metrics.get("status")
    if statuses and status not in statuses:
        failed["status"] = f"status is '{status}', expected {' or '.join(statuses)}"
    for name, (lo, hi) in bounds.items():
        value = metric_value(metrics, name)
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


def metric_value(metrics: Mapping[str, object], name: str) -> object:
    """Return a metric by name, None when it is missing.

    A dotted name reaches into a table: "hands.left_hand.hold_force_mean_N".
    """
    if name in metrics:
        return metrics[name]
    node: object = metrics
    for part in name.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def lost_contact(series: RunSeries, threshold: float, columns: str = "hand_force_") -> bool:
    """Return whether the hand lost the wall (see :data:`LOST_CONTACT_S`).

    Args:
        series: The run's series.
        threshold: The force that counts as contact, N.
        columns: The hand's columns, ``<columns>target`` and
            ``<columns>measured``: the first hand's by default, another's
            ``"hand/<contact>/force_"``.
    """
    if len(series) < 2:
        return False
    target = np.asarray(series[f"{columns}target"])
    measured = np.asarray(series[f"{columns}measured"])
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
    cop_ok = _soles_flat(s, feet, soles)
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
        cop_ok=cop_ok,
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
    for other in sc.hands[1:]:  # every other hand on its own columns
        prefix = f"hand/{other.name}/force_"
        if f"{prefix}target" in s and lost_contact(s, other.force.contact_threshold, prefix):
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
        **_com_following(s, peak),
        "realtime_factor": duration / wall_s if wall_s > 0 else math.nan,
        "mass_kg": mass,
        "heel_distance_m": d,
        "phases": phases,
        "seed": sc.seed,
        "scenario_sha256": sc.digest(),
        "state_sha256": state_sha256(s),
        "versions": library_versions(),
    }
    # the palm's force loop on the ramp up (the wall's face is x = const, its
    # normal into the robot -x: the palm's x is its penetration)
    loop = force_loop_figures(
        s.t,
        s["hand_force_target"],
        s["hand_force_measured"],
        np.asarray(s["palm_gt"])[:, 0],
        sc.controller.hand.admittance_push,
    )
    out.update(dataclasses.asdict(loop))
    seed = sc.seed if sc.robot.sensors.seed is None else sc.robot.sensors.seed
    sensing = sensing_figures(sc.robot.sensors, seed, s)
    out["observer_tilt_error_max_deg"] = sensing["observer_tilt_error_max_deg"]
    out["sensing"] = sensing["sensing"]
    if sc.hands and sc.hands[0].contact.slides:
        out.update(_wipe_metrics(s, sc.scene.wall_friction))
    if "ctl/csa_margin_m" in s:  # the centroidal QP's CoM in the exact region
        out.update(dataclasses.asdict(margin_figures(s.t, s["ctl/csa_margin_m"])))
    out.update(_hands_metrics(sc, s, feet, soles, mass, gravity, fig.com_shift_at_target_m))
    out.update(_soles_metrics(sc, s))
    for i, hand in enumerate(sc.hands):  # a scheduled hand's switches: top level for the first
        if hand.contact.phase and f"hand/{hand.name}/force_target" in s:
            prefix = "" if i == 0 else f"{hand.name}/"
            switches = hand_switch_figures(s.t, s.__getitem__, hand.name, prefix, hand.force.target)
            out["hands"][hand.name].update(switches)
            if i == 0:
                out.update(switches)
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
    for other in sc.hands[1:]:  # every other hand's hold, against its own profile
        mean = out.get("hands", {}).get(other.name, {}).get("hold_force_mean_N", math.nan)
        if math.isfinite(mean) and abs(mean - other.force.target) > other.force.tolerance:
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


def _soles_flat(
    s: RunSeries, feet: list[Any], soles: dict[str, FloatArray]
) -> NDArray[np.bool_] | None:
    """Return whether every sole's CoP is inside its margin at each tick (None: no CoP columns)."""
    cols = [(c, f"{SOLE_PREFIX.get(c.site, '')}_cop") for c in feet]
    if not cols or any(name not in s for _, name in cols):
        return None
    ok = np.ones(len(s), dtype=bool)
    for c, name in cols:
        ok &= cop_inside(np.asarray(s[name]), soles[c.site], c.half_length, c.half_width)
    return ok


def _com_following(s: RunSeries, peak: float) -> dict[str, float]:
    """Return com_lag_s, com_tracking_lag_s and com_hysteresis_m, NaN without a QP.

    com_lag_s: the ground-truth CoM behind the QP's raw CoM; com_tracking_lag_s:
    behind the CoM task's reference (``com_target``), the body's own delay
    (:mod:`balance_sim.metrics.com`).
    """
    if "ctl/com_raw_x" not in s or len(s) < 2:
        return {"com_lag_s": math.nan, "com_tracking_lag_s": math.nan, "com_hysteresis_m": math.nan}
    t, target = s.t, np.asarray(s["hand_force_target"])
    com = np.asarray(s["com_gt"])
    raw = np.column_stack([s["ctl/com_raw_x"], s["ctl/com_raw_y"]])
    ramps = ramp_mask(target)
    lag = com_lag(t, com[:, :2], raw, ramps)
    tracking = com_lag(t, com[:, :2], np.asarray(s["com_target"])[:, :2], ramps)
    started = np.flatnonzero(target > 0)
    rest_x = float(com[0, 0])
    if len(started):
        rest = (t < t[started[0]]) & (t >= t[started[0]] - 0.5)
        rest_x = float(np.mean(com[rest, 0])) if np.any(rest) else rest_x
    return {
        "com_lag_s": lag,
        "com_tracking_lag_s": tracking,
        "com_hysteresis_m": com_hysteresis(target, com[:, 0] - rest_x, peak),
    }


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
    # the hand whose profile ends last (one hand: the scenario's [force], or its own)
    f = max((h.force for h in scenario.hands), key=lambda p: p.total, default=scenario.force)
    duration = scenario.sim_duration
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


def _soles_metrics(sc: Scenario, s: RunSeries) -> dict[str, Any]:
    """Return a scheduled sole's figures (:mod:`~balance_sim.metrics.sole_slide`).

    ``max_foot_slip_m`` is then the other sole's slip (the scheduled one moves on purpose).
    """
    soles = {c.name: SOLE_PREFIX[c.site] for c in sc.contact if c.site in SOLE_PREFIX}
    moved = {c.name for c in sc.contact if c.name in soles and c.phase}
    if not moved or f"ctl/{next(iter(moved))}/mode" not in s:
        return {}
    hold = hold_mask(s["hand_force_target"], sc.force.target)
    out: dict[str, Any] = {"sliding_sole": next(iter(moved))}
    for name in sorted(moved):
        out.update(sole_figures(s.t, s.__getitem__, name, soles[name], hold))
    positions = {name: np.asarray(s[f"{prefix}_pos"]) for name, prefix in soles.items()}
    out["max_foot_slip_m"] = other_soles_slip(positions, moved)
    return out


def _hands_metrics(
    sc: Scenario,
    s: RunSeries,
    feet: list[Any],
    soles: dict[str, FloatArray],
    mass: float,
    gravity: float,
    com_shift: float,
) -> dict[str, Any]:
    """Return the ``hands`` table and, with several hands, their statics' CoM shift.

    With several hands ``predicted_com_shift_m`` is sum_i h_i F_i / (m g) and
    ``com_shift_ratio`` the measured shift over it (one hand: h F / (m g), as
    :func:`run_metrics` computes it).
    """
    hands = sc.hands
    if not hands or f"hand/{hands[0].name}/force_target" not in s:
        return {}
    first = hands[0].name
    sole_z = min(float(soles[c.site][2]) for c in feet) if feet else 0.0

    def slide(name: str) -> dict[str, float]:
        h = next(h for h in hands if h.name == name)
        if not h.contact.slides:
            return {}
        prefix = "" if name == first else f"{name}/"
        out = _wipe_metrics(s, sc.scene.wall_friction, prefix, f"hand/{name}/")
        out.pop("csa_width_y_m", None)  # the robot's, not a hand's
        return out

    table = hands_table(
        lambda name: np.asarray(s[name]),
        [(h.name, h.force.target) for h in hands],
        sole_z,
        slide if any(h.contact.slides for h in hands) else None,
    )
    out: dict[str, Any] = {"hands": table}
    if len(hands) > 1:
        forces = [table[h.name]["target_force_N"] for h in hands]
        heights = [table[h.name]["hand_height_m"] for h in hands]
        heights = [sc.scene.palm_height if not math.isfinite(z) else z for z in heights]
        predicted = predicted_com_shift_hands(mass, gravity, forces, heights)
        out["predicted_com_shift_m"] = predicted
        out["com_shift_ratio"] = com_shift / predicted if predicted > 0 else math.nan
    return out


def _wipe_metrics(
    s: RunSeries, wall_friction: float, prefix: str = "", hand: str = ""
) -> dict[str, Any]:
    """Return the wiping figures (:func:`wipe_figures`) of a run's series.

    ``friction_estimate_error`` compares the online estimate at the end of
    sliding with the wall's friction in MuJoCo (``wall_friction``).

    Args:
        s: The series.
        wall_friction: The wall's friction coefficient in MuJoCo.
        prefix: The hand's telemetry prefix: "" for the first hand's
            ``ctl/<name>`` columns, ``"<contact>/"`` for another hand's.
        hand: "" for the top-level columns (``hand_force_target`` ...), or
            ``"hand/<contact>/"`` for a hand's own (``.../force_target`` ...).
    """
    n = len(s)

    def col(name: str) -> FloatArray:
        return np.asarray(s[name]) if name in s else np.full(n, np.nan)

    def ctl(name: str) -> FloatArray:
        return col(f"ctl/{prefix}{name}")

    target = s[f"{hand}force_target"] if hand else s["hand_force_target"]
    measured = s[f"{hand}force_measured"] if hand else s["hand_force_measured"]
    palm = s[f"{hand}palm_gt"] if hand else s["palm_gt"]
    fig = wipe_figures(
        s.t,
        target,
        measured,
        ctl("wipe_active"),
        ctl("wipe_sliding"),
        np.column_stack([ctl("path_y"), ctl("path_z")]),
        np.asarray(palm)[:, 1:],
        np.column_stack([ctl("hand_ft_x"), ctl("hand_ft_y")]),
        ctl("friction_qp"),
        ctl("friction_estimate"),
        np.asarray(s["com_gt"])[:, 1],
    )
    out = dataclasses.asdict(fig)
    out["friction_estimate_error"] = friction_estimate_error(
        fig.friction_estimate_final, wall_friction
    )
    # the QP's friction (against the velocity it was given) against the palm's
    # true velocity, in the wall's plane (its normal -x)
    qp_v = np.column_stack([np.zeros(n), ctl("qp_slide_vy"), ctl("qp_slide_vz")])
    errors = direction_errors_deg(s.t, -qp_v, np.asarray(palm), WALL_NORMAL, ctl("qp_sliding"))
    out["sliding_direction_error_p95_deg"] = direction_error_p95_deg(errors)
    out["sliding_direction_wrong_fraction"] = wrong_way_fraction(errors)
    # the CoM support area's extent in y when sliding starts (wider with the feet apart)
    active = np.flatnonzero(np.nan_to_num(col("ctl/wipe_active")) > 0.5)
    out["csa_width_y_m"] = float(col("ctl/csa_width_y")[active[0]]) if len(active) else math.nan
    return out
