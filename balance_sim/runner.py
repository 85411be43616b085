"""The closed loop of one scenario: plant, controller, log, metrics, outputs.

One control tick (DESIGN.md)::

    plant.read() -> Measurements
    controller.step(measurements, t) -> joint targets (+ telemetry)
    plant.apply(targets); plant.step(substeps)
    record the tick (series), log it (rerun), check faults

The controller sees only the measurements. Ground truth (CoM, sole poses) is
read here for the metrics and the log. Outputs are written to a temporary
folder beside the destination and moved into place at the end, so a run that
fails (or is interrupted) leaves no half-written folder.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from balance_sim import __version__, metrics
from balance_sim.control.interface import Controller, ControllerStatus, ControlOutput
from balance_sim.logging.rerun_log import RunLogger, open_logger
from balance_sim.logging.series import RunSeries, state_sha256
from balance_sim.robot import names
from balance_sim.robot.measurements import Measurements
from balance_sim.scenario import LoadedScenario, Scenario
from balance_sim.sim.faults import FaultInjector
from balance_sim.sim.plant import CONTACT_SITES, GroundTruth, Plant, Status
from balance_sim.sim.scene import SceneConfig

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


class ControllerFactory(Protocol):
    """Builds a scenario's controller (see balance_sim.control.factory.make_controller)."""

    def __call__(
        self, scenario: Scenario, source: Path, *, ground_truth: Callable[[], GroundTruth]
    ) -> Controller:
        """Return the controller; ``ground_truth`` is only for a ground-truth observer."""
        ...


@dataclass
class RunResult:
    """What a run produced.

    Attributes:
        scenario: Scenario name.
        controller: Controller kind.
        status: One of :data:`STATUSES`.
        metrics: The content of metrics.json.
        series: The recorded per-tick series.
        out_dir: Where the outputs were written, or None.
        failed_criteria: Success criteria that failed: name -> reason.
        events: (t, text) of the run's events.
        soles: Initial world position of each sole site, m.
        support_areas: CoM support areas worth drawing: "at rest" (the first
            one the controller reported) and "at peak force" (during the hold).
    """

    scenario: str
    controller: str
    status: str
    metrics: dict[str, Any]
    series: RunSeries
    out_dir: Path | None
    failed_criteria: dict[str, str] = field(default_factory=dict)
    events: list[tuple[float, str]] = field(default_factory=list)
    soles: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    support_areas: dict[str, NDArray[np.float64]] = field(default_factory=dict)


def _worst(a: str, b: str) -> str:
    return a if STATUSES.index(a) <= STATUSES.index(b) else b


def scene_config(scenario: Scenario) -> SceneConfig:
    """Return the plant's scene settings for a scenario."""
    return SceneConfig(
        wall_distance=scenario.scene.wall_distance,
        wall_friction=scenario.scene.wall_friction,
        floor_friction=scenario.scene.floor_friction,
        wall_timeconst=scenario.scene.wall_timeconst,
        timestep=scenario.timestep,
    )


#: The series' columns of every tick, in their order (the controller's
#: target_fz/* and ctl/* follow). The loop writes most of them row by row;
#: those it can compute from what it keeps (the soles' tilts and slips, the
#: CoM, the palm, the CoPs) it writes after the last tick, the same values.
ROW_NAMES = (
    "hand_force_target",
    "hand_force_measured",
    "hand_force_seen",
    "com_gt",
    "com_est",
    "com_target",
    "foot_tilt_deg",
    "foot_slip_m",
    "tick_us",
    "qp_us",
    "ik_us",
    "phase",
    "palm_gt",
    "faults_active",
    "rf_fz",
    "rf_cop",
    "lf_fz",
    "lf_cop",
)

#: The shape of each of :data:`ROW_NAMES`' values.
_VECTOR_SHAPES: dict[str, tuple[int, ...]] = {
    "com_gt": (3,),
    "com_est": (3,),
    "com_target": (3,),
    "palm_gt": (3,),
    "rf_cop": (2,),
    "lf_cop": (2,),
}
_ROW_SHAPES: dict[str, tuple[int, ...]] = {n: _VECTOR_SHAPES.get(n, ()) for n in ROW_NAMES}
#: The vector columns that the loop keeps in lists and writes after its last tick.
_AFTER_LOOP = ("com_gt", "palm_gt", "rf_cop", "lf_cop")
#: The columns that every tick's row writes, in :data:`ROW_NAMES`' order.
_TICK_NAMES = tuple(n for n in ROW_NAMES if n not in _AFTER_LOOP)

_NO_COP = (math.nan, math.nan)


def _tilt_deg(cos_z: float) -> float:
    """Angle, deg, between a site's z axis and the world's vertical, from its cosine.

    Args:
        cos_z: The z component of the site's z axis (its rotation's [2, 2]).
    """
    return math.degrees(math.acos(max(-1.0, min(1.0, cos_z))))


def _slips(xy: NDArray[np.float64], start: NDArray[np.float64]) -> NDArray[np.float64]:
    """The larger horizontal distance, m, of the two soles from their starts, per tick.

    Each is ``np.linalg.norm`` of the difference's x, y, computed as norm does
    (the dot product with itself, then the square root: the same bits)
    without its dispatch, tick by tick after the loop (the loop only gathers
    the x, y: a sixth of the cost with its caches cold).

    Args:
        xy: The soles' x, y per tick, world, m, shape (n, 2, 2) (right, left).
        start: Their starts, world, m, shape (2, 2).
    """
    sqrt = math.sqrt
    out = np.empty(len(xy))
    for i, (right, left) in enumerate(xy - start):  # the same differences as row by row
        out[i] = max(sqrt(right.dot(right)), sqrt(left.dot(left)))
    return out


def _cop(x: float, y: float, fz: float, torque: list[float]) -> tuple[float, float]:
    """Centre of pressure (x, y) on a horizontal sole, from a wrench about its centre, m.

    Args:
        x: The sole centre's x, world, m.
        y: Its y, world, m.
        fz: The wrench's vertical force, N (``float(force[2])``).
        torque: Its torque about the sole's centre, N m, (x, y, z) as floats.
    """
    if fz < 1.0:
        return _NO_COP
    tx, ty = torque[0], torque[1]
    return (x - ty / fz, y + tx / fz)


def _row_names(
    cache: dict[tuple[tuple[str, ...], tuple[str, ...]], tuple[str, ...]],
    targets: tuple[str, ...],
    scalars: tuple[str, ...],
) -> tuple[str, ...]:
    """Return a tick's column names: :data:`ROW_NAMES`, target_fz/*, ctl/* (cached)."""
    key = (targets, scalars)
    out = cache.get(key)
    if out is None:
        out = (
            _TICK_NAMES
            + tuple(f"target_fz/{n}" for n in targets)
            + tuple(f"ctl/{n}" for n in scalars)
        )
        cache[key] = out
    return out


def _versions() -> dict[str, str]:
    import mink
    import mujoco
    import pinocchio
    import proxsuite

    return {
        "balance_sim": __version__,
        "mujoco": mujoco.__version__,
        "mink": getattr(mink, "__version__", "unknown"),
        "proxsuite": getattr(proxsuite, "__version__", "unknown"),
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
    }


@contextlib.contextmanager
def staged_output(out_dir: Path | None) -> Iterator[Path | None]:
    """Yield a temporary folder that replaces ``out_dir`` only if the block succeeds."""
    if out_dir is None:
        yield None
        return
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if out_dir.exists():
        shutil.rmtree(out_dir)
    tmp.replace(out_dir)


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return contextlib.nullcontext(None)
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[simt]:6.2f} s sim"),
        TimeRemainingColumn(),
        transient=True,
    )


def run_scenario(
    loaded: LoadedScenario,
    *,
    out_dir: Path | None = None,
    log: bool = True,
    progress: bool | None = None,
    controller_factory: ControllerFactory | None = None,
    on_tick: Callable[[Plant, Measurements, ControlOutput], None] | None = None,
) -> RunResult:
    """Run a scenario in closed loop and write its outputs.

    Args:
        loaded: The validated scenario.
        out_dir: Folder for run.rrd, metrics.json, the plots and series.npz;
            nothing is written if None.
        log: Write the rerun recording (run.rrd).
        progress: Show a progress bar; default: when stderr is a terminal.
        controller_factory: Builds the controller; default
            :func:`balance_sim.control.factory.make_controller`.
        on_tick: Called after each tick (tests use it to check invariants).

    Returns:
        The run's result; its status says whether the robot stayed balanced.
    """
    sc = loaded.scenario
    kind = sc.controller.kind
    plant = Plant(scene=scene_config(sc), force_average=sc.robot.force_sensor_filter != "none")
    if sc.stance.feet_width is not None:  # start with the feet apart
        from balance_sim.control.stance import stance_qpos

        plant.reset(stance_qpos(plant.model, sc.stance.feet_width))
    faults = FaultInjector.from_scenario(sc, plant, loaded.source)  # mass errors: now
    truth = lambda: plant.ground_truth(with_contacts=False)  # noqa: E731
    if controller_factory is None:
        from balance_sim.scenario import build_controller

        controller = build_controller(loaded, ground_truth=truth)
    else:
        controller = controller_factory(sc, loaded.source, ground_truth=truth)
    if progress is None:
        progress = sys.stderr.isatty()

    with staged_output(out_dir) as stage:
        logger = open_logger(
            stage / "run.rrd" if (stage and log) else None,
            plant.model,
            data=plant.data,
            title=f"{sc.name} {kind}",
        )
        with logger:
            result = _loop(sc, kind, plant, controller, logger, progress, on_tick, faults)
        if stage is not None:
            _write_outputs(stage, sc, result)
    result.out_dir = Path(out_dir) if out_dir is not None else None
    return result


def _loop(
    sc: Scenario,
    kind: str,
    plant: Plant,
    controller: Controller,
    logger: RunLogger,
    progress: bool,
    on_tick: Callable[[Plant, Measurements, ControlOutput], None] | None,
    faults: FaultInjector,
) -> RunResult:
    n_ticks = round(sc.sim_duration / sc.control_period)
    series = RunSeries(capacity=n_ticks + 1, meta={"scenario": sc.name, "controller": kind})
    site_of: dict[str, str] = {c.name: str(c.site) for c in sc.contact}
    sole_sensor = {names.R_SOLE: names.RIGHT_FOOT_SENSOR, names.L_SOLE: names.LEFT_FOOT_SENSOR}
    gt0 = plant.ground_truth(with_contacts=False)
    sole0 = {s: gt0.sites[s].copy() for s in sole_sensor}
    events: list[tuple[float, str]] = []
    status = "ok"
    phases: list[str] = []
    phase_index: dict[str, float] = {}  # phase -> index of its first appearance
    areas: dict[str, NDArray[np.float64]] = {}
    names_cache: dict[tuple[tuple[str, ...], tuple[str, ...]], tuple[str, ...]] = {}
    r_sole0, l_sole0 = sole0[names.R_SOLE], sole0[names.L_SOLE]
    i_rs, i_ls, i_palm = (
        CONTACT_SITES.index(s) for s in (names.R_SOLE, names.L_SOLE, names.R_PALM)
    )
    # the feet's rows in Plant.read_rows' wrench array: forces, then torques
    n_sensors = len(names.FORCE_SENSORS)
    j_rf = names.FORCE_SENSORS.index(names.RIGHT_FOOT_SENSOR)
    j_lf = names.FORCE_SENSORS.index(names.LEFT_FOOT_SENSOR)
    hand_sensor = names.RIGHT_HAND_SENSOR
    force_target = sc.force.target
    substeps = sc.substeps
    clock = time.perf_counter
    ok = ControllerStatus.OK
    log_ticks = type(logger) is not RunLogger  # --no-log: no per-tick logging at all
    has_faults = bool(faults.faults)
    cop = _cop  # a local: one lookup less each
    # each tick's site positions and rotations' [2, 2] (fresh objects from
    # loop_truth, kept as they are): the soles' slips and tilts are computed
    # after the loop, where the caches are warm
    site_log: list[NDArray[np.float64]] = []
    cos_log: list[list[float]] = []
    # the same for the CoM (a fresh copy each tick) and the CoPs (tuples):
    # their columns are written after the loop, in their places of ROW_NAMES
    com_log: list[NDArray[np.float64]] = []
    rf_cop_log: list[tuple[float, float]] = []
    lf_cop_log: list[tuple[float, float]] = []
    if n_ticks > 0:
        series.declare(_ROW_SHAPES)
    last_keys: tuple[tuple[str, ...], tuple[str, ...]] | None = None
    row_names: tuple[str, ...] = ()
    controller.reset(faults.filter(plant.read(), 0.0))
    wipe_path = _wipe_path(sc)
    if wipe_path is not None:
        logger.log_wall_path(wipe_path.points_3d(sc.scene.wall_distance))
    wall0 = time.perf_counter()
    with _progress(n_ticks, progress) as bar:
        task = bar.add_task(sc.name, total=n_ticks, simt=0.0) if bar is not None else None
        for k in range(n_ticks):
            meas, wrench_rows = plant.read_rows()
            # ground truth of the same instant as the measurements (before stepping)
            com, site_pos, cos_z = plant.loop_truth()
            gt = plant.ground_truth(with_contacts=False) if log_ticks else None
            # pushes and friction changes; the controller sees the faulty readings
            t = meas.t
            if has_faults:
                faults.before_step(plant, t)
                seen = faults.filter(meas, t)
            else:  # what before_step and filter do without faults: nothing
                seen = meas
            tic = clock()
            out = controller.step(seen, t)
            tick_us = 1e6 * (clock() - tic)
            plant.apply(out.q_target)
            plant_status = plant.step(substeps)
            tel = out.telemetry
            if out.status is not ok:
                status = _worst(status, out.status.value)
            for text in tel.events:
                events.append((t, text))
            if has_faults:  # no faults, no fault events
                for t_fault, text in faults.pop_events():
                    events.append((t_fault, text))
                    logger.log_event(text, "WARN")
            if tel.support_area is not None and len(tel.support_area):
                if not areas:
                    areas["CSA at rest"] = np.array(tel.support_area)
                if tel.hand_force_target >= force_target > 0:
                    areas["CSA at peak force"] = np.array(tel.support_area)
            phase = tel.phase
            if phase and (not phases or phases[-1] != phase):
                phases.append(phase)
                phase_index.setdefault(phase, float(len(phases) - 1))
            site_log.append(site_pos)
            cos_log.append(cos_z)
            com_log.append(com)
            pos = site_pos.tolist()
            r_x, r_y = pos[i_rs][0], pos[i_rs][1]
            l_x, l_y = pos[i_ls][0], pos[i_ls][1]
            # meas.wrenches' values as floats, read where the loop always read
            # them (after the controller's step), in one call
            ev = wrench_rows.tolist()
            rf_fz, lf_fz = ev[j_rf][2], ev[j_lf][2]
            row: list[Any] = [
                tel.hand_force_target,
                tel.hand_force_measured
                if seen is meas  # under a sensor fault the metrics keep the true reading
                else float(meas.wrenches[hand_sensor].force[2]),
                tel.hand_force_measured,
                tel.com_estimate,
                tel.com_target,
                math.nan,  # foot_tilt_deg: see below
                math.nan,  # foot_slip_m: see below
                tick_us,
                tel.qp_time_us,
                tel.ik_time_us,
                phase_index.get(phase, -1.0),
                float(faults.count_active(t)) if has_faults else 0.0,
                rf_fz,
                lf_fz,
            ]
            rf_cop_log.append(cop(r_x, r_y, rf_fz, ev[n_sensors + j_rf]))
            lf_cop_log.append(cop(l_x, l_y, lf_fz, ev[n_sensors + j_lf]))
            targets = tel.wrench_targets
            for w in targets.values():  # item(2): float(force[2]) without the numpy scalar
                row.append(w.force.item(2))
            scalars = tel.scalars
            row += scalars.values()
            # the same names as the last tick's (the usual case): the same tuple
            # object, which the series recognises without hashing it
            keys = (tuple(targets), tuple(scalars))
            if keys != last_keys:
                last_keys, row_names = keys, _row_names(names_cache, *keys)
            series.append_row(t, row_names, row)
            if gt is not None:
                _log_tick(logger, plant, meas, wrench_rows, gt, out, site_of)
            if on_tick is not None:
                on_tick(plant, meas, out)
            if bar is not None and task is not None and k % 20 == 0:
                bar.update(task, completed=k + 1, simt=t)
            if plant_status is not Status.OK:
                status = _worst(status, plant_status.value)
                events.append((plant.time, f"plant: {plant_status.value}: {plant.fault}"))
                logger.log_event(f"plant {plant_status.value}: {plant.fault}", "ERROR")
                break
    if len(series):
        start_xy = np.array([r_sole0[:2], l_sole0[:2]])
        sites = np.array(site_log)
        series.overwrite("com_gt", np.array(com_log))
        series.overwrite("palm_gt", sites[:, i_palm])
        series.overwrite("rf_cop", np.array(rf_cop_log))
        series.overwrite("lf_cop", np.array(lf_cop_log))
        soles_xy = sites[:, [i_rs, i_ls], :2]
        series.overwrite("foot_slip_m", _slips(soles_xy, start_xy))
        tilt = [max(_tilt_deg(c[i_rs]), _tilt_deg(c[i_ls])) for c in cos_log]
        series.overwrite("foot_tilt_deg", tilt)
    wall = time.perf_counter() - wall0
    if _lost_contact(series, sc.force.contact_threshold):
        status = _worst(status, "lost-contact")
    result = RunResult(
        sc.name, kind, status, {}, series, None, events=events, soles=sole0, support_areas=areas
    )
    result.metrics = _metrics(sc, kind, plant, series, status, wall, phases, sole0)
    held = result.metrics["hold_force_mean_N"]
    if math.isfinite(held) and abs(held - sc.force.target) > sc.force.tolerance:
        result.status = _worst(result.status, "force-not-reached")
        result.metrics["status"] = result.status
    bounds = {n: (b.min, b.max) for n, b in sc.success.items()}
    result.failed_criteria = metrics.check_success(result.metrics, bounds)
    result.metrics["success"] = {"passed": not result.failed_criteria, **result.failed_criteria}
    result.metrics["events"] = [f"t={t:.3f} s: {e}" for t, e in events]
    return result


def _log_tick(
    logger: RunLogger,
    plant: Plant,
    meas: Measurements,
    world_wrenches: NDArray[np.float64],
    gt: GroundTruth,
    out: ControlOutput,
    site_of: dict[str, str],
) -> None:
    if type(logger) is RunLogger:  # --no-log: skip the argument building too
        return
    tel = out.telemetry
    world_force = dict(zip(names.FORCE_SENSORS, world_wrenches, strict=False))
    logger.set_time(meas.t)
    logger.log_bodies(plant.data)
    for sensor, site in (
        (names.RIGHT_FOOT_SENSOR, names.R_SOLE),
        (names.LEFT_FOOT_SENSOR, names.L_SOLE),
        (names.RIGHT_HAND_SENSOR, names.R_PALM),
    ):
        logger.log_wrench(site, gt.sites[site], world_force[sensor], "measured")
    for name, w in tel.wrench_targets.items():
        target_site = site_of.get(name)
        if target_site is not None:
            logger.log_wrench(target_site, gt.sites[target_site], w.force, "target")
    logger.log_com(measured=tel.com_estimate, ground_truth=gt.com, target=tel.com_target)
    if tel.support_area is not None and len(tel.support_area):
        logger.log_support_area(tel.support_area)
    logger.log_scalars(
        {
            "force/target": tel.hand_force_target,
            "force/measured": tel.hand_force_measured,
            "com_x/ground_truth": float(gt.com[0]),
            "com_x/estimate": float(tel.com_estimate[0]),
            "com_x/target": float(tel.com_target[0]),
            "feet_fz/left": float(world_force[names.LEFT_FOOT_SENSOR][2]),
            "feet_fz/right": float(world_force[names.RIGHT_FOOT_SENSOR][2]),
            "timing/qp_us": tel.qp_time_us,
        }
    )
    if "friction_estimate" in tel.scalars:  # wiping: the friction beside the model's
        logger.log_scalars(
            {
                "friction/estimate": tel.scalars["friction_estimate"],
                "friction/configured": tel.scalars["friction_configured"],
                "com_y/ground_truth": float(gt.com[1]),
                "com_y/target": float(tel.com_target[1]),
            }
        )
    logger.log_hand(gt.sites[names.R_PALM])
    for text in tel.events:
        logger.log_event(text, "WARN" if "fault" in text or "infeasible" in text else "INFO")


def _lost_contact(series: RunSeries, threshold: float) -> bool:
    if len(series) < 2:
        return False
    target = np.asarray(series["hand_force_target"])
    measured = np.asarray(series["hand_force_measured"])
    lost = (target > 2 * threshold) & (measured < threshold)
    dt = float(np.median(np.diff(series.t)))
    need = max(1, round(LOST_CONTACT_S / dt))
    run = 0
    for flag in lost:
        run = run + 1 if flag else 0
        if run >= need:
            return True
    return False


def _metrics(
    sc: Scenario,
    kind: str,
    plant: Plant,
    s: RunSeries,
    status: str,
    wall_s: float,
    phases: list[str],
    sole0: dict[str, NDArray[np.float64]],
) -> dict[str, Any]:
    g = float(np.linalg.norm(plant.model.opt.gravity))
    mass = plant.mass
    duration = plant.time
    feet = [c for c in sc.contact if c.site in sole0]
    # d: initial CoM to the heel edge (the soles start flat, x forward)
    heel = min(float(sole0[c.site][0]) - c.half_length for c in feet) if feet else math.nan
    d = float(s["com_gt"][0, 0] - heel)
    h = sc.scene.palm_height
    peak = sc.force.target
    fig = metrics.push_figures(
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
    pushing = np.asarray(s["hand_force_target"]) > 0
    if np.any(pushing):
        sole_z = min(float(sole0[c.site][2]) for c in feet) if feet else 0.0
        h = float(np.mean(s["palm_gt"][pushing, 2])) - sole_z
    predicted_shift = metrics.predicted_com_shift(mass, g, peak, h)
    out: dict[str, Any] = {
        "scenario": sc.name,
        "controller": kind,
        "status": status,
        "duration_s": duration,
        "target_force_N": peak,
        "hand_height_m": h,
        "predicted_baseline_limit_N": metrics.baseline_limit(mass, g, d, h),
        "predicted_com_shift_m": predicted_shift,
        **dataclasses.asdict(fig),
        "com_shift_ratio": fig.com_shift_at_target_m / predicted_shift
        if predicted_shift > 0
        else float("nan"),
        "realtime_factor": duration / wall_s if wall_s > 0 else float("nan"),
        "mass_kg": mass,
        "heel_distance_m": d,
        "phases": phases,
        "seed": sc.seed,
        "scenario_sha256": sc.digest(),
        "state_sha256": state_sha256(s),  # ground-truth trajectory (determinism)
        "versions": _versions(),
    }
    if sc.wipe is not None:
        out.update(_wipe_metrics(s))
    if "ctl/force_limit_N" in s:  # an infeasible target: the force the controller fell back to
        limit = np.asarray(s["ctl/force_limit_N"], dtype=float)
        capped = np.isfinite(limit)
        out["force_limit_N"] = float(np.min(limit[capped])) if np.any(capped) else math.nan
        # the largest measured normal force held over 0.5 s while the limit applied
        n = max(1, round(0.5 / float(np.median(np.diff(s.t))))) if len(s) > 1 else 1
        held = np.convolve(np.asarray(s["hand_force_measured"]), np.ones(n) / n, mode="same")
        out["force_reached_N"] = float(np.max(held[capped])) if np.any(capped) else math.nan
    return out


def _wipe_path(sc: Scenario) -> Any:
    from balance_sim.control.wipe_path import WipePath

    return WipePath.for_hold(sc.wipe, sc.force, (sc.scene.palm_lateral, sc.scene.palm_height))


def _wipe_metrics(s: RunSeries) -> dict[str, Any]:
    """Return the wiping figures (balance_sim.metrics.wipe_figures) of a run."""
    n = len(s)

    def col(name: str) -> NDArray[np.float64]:
        return np.asarray(s[name]) if name in s else np.full(n, np.nan)

    fig = metrics.wipe_figures(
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


def _json_default(value: object) -> object:
    if isinstance(value, np.floating | np.integer):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _clean(value: Any) -> Any:
    """Replace NaN/inf by None so metrics.json is strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def _write_outputs(stage: Path, sc: Scenario, result: RunResult) -> None:
    (stage / "metrics.json").write_text(
        json.dumps(_clean(result.metrics), indent=2, default=_json_default) + "\n"
    )
    result.series.to_npz(stage / "series.npz")
    from balance_sim.logging import plots

    s = result.series
    phase_names = result.metrics.get("phases", [])
    labels = [phase_names[int(i)] if i >= 0 else "" for i in s["phase"]]
    phases = plots.phases_from_labels(s.t, labels)
    common = {"scenario": sc.name, "controller": result.controller}
    plots.plot_force(
        stage / "force.png",
        s.t,
        s["hand_force_target"],
        s["hand_force_measured"],
        phases=phases,
        **common,
    )
    plots.plot_com(
        stage / "com.png",
        s.t,
        measured=s["com_est"][:, 0],
        ground_truth=s["com_gt"][:, 0],
        target=s["com_target"][:, 0],
        force=s["hand_force_measured"],
        phases=phases,
        **common,
    )
    feet = [
        plots.rectangle(result.soles[c.site][:2], [1.0, 0.0], 2 * c.half_length, 2 * c.half_width)
        for c in sc.contact
        if c.site in result.soles
    ]
    plots.plot_top(
        stage / "top.png",
        feet=feet,
        support_areas=result.support_areas or None,
        com=s["com_gt"][:, :2],
        cops={"left sole": s["lf_cop"], "right sole": s["rf_cop"]},
        **common,
    )
    wipe_path = _wipe_path(sc)
    if wipe_path is not None:
        # sideways friction moves the CoM in y: its own plot
        plots.plot_com(
            stage / "com_y.png",
            s.t,
            measured=s["com_est"][:, 1],
            ground_truth=s["com_gt"][:, 1],
            target=s["com_target"][:, 1],
            force=s["hand_force_measured"],
            phases=phases,
            axis="y",
            **common,
        )
        # the hand's trace while it presses on the wall (not the reach)
        pressing = np.asarray(s["hand_force_measured"]) >= sc.force.contact_threshold
        plots.plot_path(
            stage / "path.png",
            wipe_path.points(),
            np.asarray(s["palm_gt"])[pressing, 1:],
            scenario=sc.name,
            controller=result.controller,
        )
