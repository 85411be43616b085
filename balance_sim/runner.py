"""The closed loop of one scenario: plant, controller, recording, log, outputs.

Before the loop the controller is reset on the first readings, then warmed
up when it has ``warm_up`` (one dry tick and a reset: what a first tick loads
is not timed in the loop). One control tick (DESIGN.md)::

    measured = plant.read(); truth = plant.ground_truth()    # one instant
    faults: pushes and friction on the plant; seen = the faulty readings
    out = controller.step(seen, t)
    record the tick (series), log it (rerun)
    plant.apply(the command of tick k - latency); plant.step(substeps)

With ``robot.sensors.latency_ticks = 1`` (realistic sensing) the command
computed from the measurements of tick k reaches the servos at tick k + 1;
until the first arrives the servos keep their initial targets.

The controller sees only the (possibly faulty) readings; the ground truth
goes to the series, the metrics and the log. The run's status is the worst
of the controller's, the plant's and the figures' (:mod:`balance_sim.metrics`).
"""

from __future__ import annotations

import collections
import contextlib
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from balance_sim import metrics
from balance_sim.control.interface import Controller, ControllerStatus, ControlOutput
from balance_sim.logging.rerun_log import open_logger
from balance_sim.logging.run_logger import RunLogger
from balance_sim.outputs import RunResult, staged_output, write_run_outputs
from balance_sim.recording import TickRecorder
from balance_sim.robot.description import SOLES
from balance_sim.robot.measurements import Measurements
from balance_sim.robot.observer import GroundTruthSource
from balance_sim.robot.robots import get_robot
from balance_sim.scenario import LoadedScenario, Scenario, build_controller
from balance_sim.sim.faults import FaultInjector
from balance_sim.sim.plant import Plant, Status
from balance_sim.sim.scene import SceneConfig
from balance_sim.sim.truth import GroundTruth

#: Called after each tick with the plant, the tick's readings and the controller's output.
TickHook = Callable[[Plant, Measurements, ControlOutput], None]


class ControllerFactory(Protocol):
    """Builds a scenario's controller (default :func:`balance_sim.scenario.build_controller`)."""

    def __call__(
        self, loaded: LoadedScenario, *, ground_truth: Callable[[], GroundTruthSource]
    ) -> Controller:
        """Return the controller; ``ground_truth`` is only for a ground-truth observer."""
        ...


def scene_config(scenario: Scenario) -> SceneConfig:
    """Return the plant's scene settings for a scenario."""
    return SceneConfig(
        wall_distance=scenario.scene.wall_distance,
        wall_friction=scenario.scene.wall_friction,
        floor_friction=scenario.scene.floor_friction,
        wall_timeconst=scenario.scene.wall_timeconst,
        timestep=scenario.timestep,
        floor_slope_deg=scenario.scene.floor_slope_deg,
    )


def sensor_seed(scenario: Scenario) -> int:
    """Return the seed of the sensors' draws: ``robot.sensors.seed``, or the scenario's."""
    seed = scenario.robot.sensors.seed
    return scenario.seed if seed is None else seed


def build_plant(scenario: Scenario) -> Plant:
    """Return the scenario's plant in its initial state (its stance, when it sets one)."""
    plant = Plant(
        get_robot(scenario.robot.model),
        scene=scene_config(scenario),
        force_average=scenario.robot.force_sensor_filter != "none",
        sensing=scenario.robot.sensors,
        seed=sensor_seed(scenario),
    )
    slope = scenario.scene.floor_slope_deg
    if scenario.stance.feet_width is not None or slope != 0.0:
        from balance_sim.control.stance import stance_qpos

        plant.reset(stance_qpos(plant.model, plant.robot, scenario.stance.feet_width, slope))
    return plant


def run_scenario(
    loaded: LoadedScenario,
    *,
    out_dir: Path | None = None,
    log: bool = True,
    progress: bool | None = None,
    controller_factory: ControllerFactory | None = None,
    on_tick: TickHook | None = None,
) -> RunResult:
    """Run a scenario in closed loop and write its outputs.

    Args:
        loaded: The validated scenario.
        out_dir: Folder for run.rrd, metrics.json, the plots and series.npz
            (see :mod:`balance_sim.outputs`); nothing is written if None.
        log: Write the rerun recording (run.rrd).
        progress: Show a progress bar; default: when stderr is a terminal.
        controller_factory: Builds the controller; default
            :func:`balance_sim.scenario.build_controller`.
        on_tick: Called after each tick (tests use it to check invariants).

    Returns:
        The run's result; its status says whether the robot stayed balanced.
    """
    sc = loaded.scenario
    factory: ControllerFactory = controller_factory or build_controller
    plant = build_plant(sc)
    faults = FaultInjector.from_scenario(sc, plant, loaded.source)  # mass errors: now
    controller = factory(loaded, ground_truth=lambda: plant.ground_truth(with_contacts=False))
    kind = sc.controller.kind
    show = sys.stderr.isatty() if progress is None else progress
    with staged_output(out_dir) as stage:
        rrd = stage / "run.rrd" if (stage is not None and log) else None
        title = f"{sc.name} {kind}"
        with open_logger(rrd, plant.model, data=plant.data, title=title) as logger:
            result = _run_loop(sc, kind, plant, controller, faults, logger, show, on_tick)
        if stage is not None:
            write_run_outputs(stage, sc, result)
    result.out_dir = Path(out_dir) if out_dir is not None else None
    return result


def _run_loop(
    sc: Scenario,
    kind: str,
    plant: Plant,
    controller: Controller,
    faults: FaultInjector,
    logger: RunLogger,
    progress: bool,
    on_tick: TickHook | None,
) -> RunResult:
    n_ticks = round(sc.sim_duration / sc.control_period)
    start = plant.ground_truth(with_contacts=False)
    contact_sites = {c.name: str(c.site) for c in sc.contact}
    hands = sc.hands  # the hand rule's one source (control.spec.hand_specs)
    named = [(h.name, h.site) for h in hands]
    recorder = TickRecorder(
        n_ticks, {"scenario": sc.name, "controller": kind}, start, sc.force.target, named
    )
    paths = _wipe_paths(sc)
    for i, (name, path) in enumerate(paths.items()):
        logger.log_wall_path(path.points_3d(sc.scene.wall_distance), name if i else "")
    for c in sc.contact:  # a scheduled sole's planned path, from where it stands
        if c.phase and c.site in SOLES:
            end = max(p.start + p.duration for p in c.phase)  # its whole plan
            ts = np.linspace(0.0, end, 400)
            moves = np.array([c.schedule.sample(float(x)).offset for x in ts])
            logger.log_floor_path(start.sites[c.site] + moves, c.name)
    wipe_path = next(iter(paths.values()), None)
    status = "ok"
    touches = [
        _ImpactCheck(h.force.contact_threshold, h.site, h.name if len(hands) > 1 else "")
        for h in hands
    ]
    events: list[tuple[float, str]] = []
    first = faults.filter(plant.read(), 0.0)
    controller.reset(first)
    warm_up = getattr(controller, "warm_up", None)  # optional: a dry-run tick before the loop
    if warm_up is not None:
        warm_up(first)
    # the commands on their way to the servos: the one computed at tick k is
    # applied at tick k + latency (robot.sensors.latency_ticks)
    latency = sc.robot.sensors.latency
    substeps = sc.substeps
    checks = [(touch, h.name) for touch, h in zip(touches, hands, strict=True)]
    pending: collections.deque[np.ndarray] = collections.deque()
    wall0 = time.perf_counter()
    with _progress(sc.name, n_ticks, progress) as advance:
        for k in range(n_ticks):
            measured = plant.read()
            truth = plant.ground_truth(with_contacts=False)  # the readings' instant
            t = measured.t
            seen = measured
            if faults.faults:  # pushes and friction on the plant; the faulty readings
                faults.before_step(plant, t)
                seen = faults.filter(measured, t)
            tic = time.perf_counter()
            out = controller.step(seen, t)
            tick_us = 1e6 * (time.perf_counter() - tic)
            if out.status is not ControllerStatus.OK:
                status = metrics.worst(status, out.status.value)
            events += [(t, text) for text in out.telemetry.events]
            active = 0
            if faults.faults:
                active = len(faults.active(t))
                for t_fault, text in faults.pop_events():
                    events.append((t_fault, text))
                    logger.log_event(text, "WARN")
            recorder.record(measured, seen, out, truth, active, tick_us)
            impact = None
            for touch, name in checks:
                target = out.telemetry.hands.get(name, (out.telemetry.hand_force_target,))[0]
                found = touch.check(target, measured)  # every check sees every tick
                impact = impact or found
            if logger.enabled:
                _log_tick(logger, plant, truth, out, contact_sites)
            pending.append(out.q_target)
            if len(pending) > latency:
                plant.apply(pending.popleft())
            plant_status = plant.step(substeps)
            if on_tick is not None:
                on_tick(plant, measured, out)
            advance(k, t)
            if impact is not None:
                status = metrics.worst(status, "impact")
                events.append((t, impact))
                logger.log_event(impact, "ERROR")
                break
            if plant_status is not Status.OK:
                status = metrics.worst(status, plant_status.value)
                events.append((plant.time, f"plant: {plant_status.value}: {plant.fault}"))
                logger.log_event(f"plant {plant_status.value}: {plant.fault}", "ERROR")
                break
    wall = time.perf_counter() - wall0
    g = float(np.linalg.norm(plant.model.opt.gravity))
    figures = metrics.run_metrics(
        sc,
        kind,
        recorder.series,
        status=status,
        duration=plant.time,
        wall_s=wall,
        phases=recorder.phases,
        mass=plant.mass,
        gravity=g,
        soles=recorder.soles,
    )
    failed = metrics.check_success(figures, sc.success_bounds(figures), sc.expected_status)
    figures["success"] = {"passed": not failed, **failed}
    figures["events"] = [f"t={t:.3f} s: {e}" for t, e in events]
    return RunResult(
        scenario=sc.name,
        controller=kind,
        status=figures["status"],
        metrics=figures,
        series=recorder.series,
        failed_criteria=failed,
        events=events,
        soles=recorder.soles,
        support_areas=recorder.support_areas,
        wipe_path=wipe_path.points() if wipe_path is not None else None,
    )


class _ImpactCheck:
    """Whether the palm hits the wall, which ends the run with status "impact".

    An impact: before the force ramp, a true normal force over
    :data:`balance_sim.metrics.IMPACT_FACTOR` times the contact threshold. It
    reads the plant's own palm sensor (``measured``, before any sensor fault)
    and the controller's force target (its telemetry).
    """

    def __init__(self, threshold: float, palm_site: str, name: str = "") -> None:
        self.threshold = threshold
        self.palm_site = palm_site
        self.palm = f"the palm of '{name}'" if name else "the palm"
        self.limit = metrics.IMPACT_FACTOR * threshold
        self.ramped = False

    def check(self, target: float, measured: Measurements) -> str | None:
        """Return the impact's event text, or None."""
        if target >= self.threshold:
            self.ramped = True
        if self.ramped:
            return None
        normal = float(measured.wrenches[self.palm_site].force[2])
        if not normal > self.limit:
            return None
        return (
            f"impact: {self.palm} hit the wall at {normal:.1f} N before the force ramp "
            f"(over {metrics.IMPACT_FACTOR:g} x force.contact_threshold = {self.limit:g} N); "
            "the run stops"
        )


def _wipe_paths(sc: Scenario) -> dict[str, Any]:
    """Return each sliding hand's planned palm path (:func:`palm_path`), by contact name."""
    from balance_sim.control.palm_path import palm_path

    paths = {h.name: palm_path(h, sc.wipe) for h in sc.hands}
    return {name: p for name, p in paths.items() if p is not None}


def _log_tick(
    logger: RunLogger,
    plant: Plant,
    truth: GroundTruth,
    out: ControlOutput,
    contact_sites: dict[str, str],
) -> None:
    """Log one tick: bodies, measured and target wrenches, CoMs, scalars, hand, events."""
    tel = out.telemetry
    logger.set_time(truth.t)
    hand_scalars: dict[str, float] = {}
    if len(tel.hands) > 1:  # every hand's force beside the first one's
        for name, (target, measured) in tel.hands.items():
            hand_scalars[f"force/{name}/target"] = target
            hand_scalars[f"force/{name}/measured"] = measured
    logger.log_bodies(plant.data)
    for site in dict.fromkeys(contact_sites.values()):  # every contact's site, once
        logger.log_wrench(site, truth.sites[site], truth.wrenches[site].force, "measured")
    for name, w in tel.wrench_targets.items():
        target_site = contact_sites.get(name)
        if target_site is not None:
            logger.log_wrench(target_site, truth.sites[target_site], w.force, "target")
    logger.log_com(measured=tel.com_estimate, ground_truth=truth.com, target=tel.com_target)
    if tel.support_area is not None and len(tel.support_area):
        logger.log_support_area(tel.support_area)
    feet_fz = {
        "feet_fz/left": float(truth.wrenches[SOLES[1]].force[2]),
        "feet_fz/right": float(truth.wrenches[SOLES[0]].force[2]),
    }
    logger.log_scalars(
        {
            "force/target": tel.hand_force_target,
            "force/measured": tel.hand_force_measured,
            "com_x/ground_truth": float(truth.com[0]),
            "com_x/estimate": float(tel.com_estimate[0]),
            "com_x/target": float(tel.com_target[0]),
            **feet_fz,
            **hand_scalars,
            "timing/qp_us": tel.qp_time_us,
        }
    )
    if "friction_estimate" in tel.scalars:  # wiping: the friction beside the model's
        logger.log_scalars(
            {
                "friction/estimate": tel.scalars["friction_estimate"],
                "friction/configured": tel.scalars["friction_configured"],
                "com_y/ground_truth": float(truth.com[1]),
                "com_y/target": float(tel.com_target[1]),
            }
        )
    # each scheduled contact's mode (the first hand's is "mode", any other's "<name>/mode")
    names = [*tel.hands, *(n for n in contact_sites if n not in tel.hands)]
    keys = {n: "mode" if i == 0 else f"{n}/mode" for i, n in enumerate(names)}
    modes = {f"mode/{n}": tel.scalars[k] for n, k in keys.items() if k in tel.scalars}
    if modes:
        logger.log_scalars(modes)
    hand_sites = [site for site in contact_sites.values() if site not in SOLES]
    for i, site in enumerate(hand_sites):  # the first hand's trace, then the others' by site
        logger.log_hand(truth.sites[site], site if i else "")
    for text in tel.events:
        logger.log_event(text, "WARN" if "fault" in text or "infeasible" in text else "INFO")


@contextlib.contextmanager
def _progress(name: str, total: int, enabled: bool) -> Any:
    """Yield ``advance(k, t)``: a rich progress bar's update, or nothing when disabled."""
    if not enabled:
        yield lambda k, t: None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[simt]:6.2f} s sim"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, transient=True) as bar:
        task = bar.add_task(name, total=total, simt=0.0)

        def advance(k: int, t: float) -> None:
            if k % 20 == 0 or k == total - 1:
                bar.update(task, completed=k + 1, simt=t)

        yield advance
