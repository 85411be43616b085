"""Benchmark of the closed loop: the controller's cost against the physics it drives.

One run of a scenario (push-wall by default) in the runner's loop, headless
(no recording), gives the controller's tick times (observer + centroidal QP
+ IK + admittance: ``controller.step``) and the loop's wall time per simulated
second. The joint targets the plant received at every tick are recorded,
then the same scenario's plant is stepped again from the same initial state
with those targets replayed and no controller: the physics alone. MuJoCo is
deterministic, so the replay passes through the very same states
(``replay_max_abs_qpos_diff`` is 0 when it does).

Figures (wall-clock, this machine; compare ratios across machines):

- ``tick_us_median``, ``tick_us_p99``: ``controller.step``, us; with the
  medians of its parts: ``observer_us_median`` (``observer.update``),
  ``qp_us_median`` (support area + centroidal QP), ``ik_us_median`` (mink),
  ``rest_us_median`` (the tick minus those three: references, admittance,
  foot force control, contacts, telemetry);
- ``physics_only_s_per_sim_s``: the replay's wall time per simulated second
  (median of ``physics_repeats`` replays);
- ``closed_loop_s_per_sim_s``: the runner's loop per simulated second
  (plant, controller, ground truth, series, fault injection);
- ``closed_loop_vs_physics_ratio``: their ratio (1.0 is the limit: a free
  controller);
- ``runner_us_per_tick``: the closed loop per tick minus the physics
  replay's per tick minus the mean ``controller.step``: what the loop costs
  beyond the physics *as the replay runs it* and the controller's step. It
  counts MuJoCo's step running slower in the loop than in the replay (the
  controller's tick evicts its data from the caches) as the runner's;
- the in-loop split of a tick, all us per tick, means over the ticks after
  the first (the loop's steady state, each tick timed whole):
  ``loop_in_loop_us_per_tick`` (from the end of one tick to the end of the
  next), ``physics_in_loop_us_per_tick`` (``Plant.step``, timed in the loop),
  ``controller_in_loop_us_per_tick`` (``controller.step``),
  ``runner_bookkeeping_us_per_tick`` (the rest: reading the sensors, ground
  truth, faults, the series row, the log's and progress bar's disabled
  paths) and ``bench_overhead_us_per_tick`` (the benchmark's own per-tick
  callback, left out of the bookkeeping): the bookkeeping is what remains
  of the loop once the three others are taken out;
  ``physics_in_loop_vs_replay_ratio``: the in-loop step over the replay's
  (above 1 when the other parts of the tick evict the physics' data from
  the caches); ``in_loop_ticks``: how many ticks that split averages
  (``ticks - 1``);
- ``realtime_factor``: simulated time over the loop's wall time;
- ``*_cpu_s_per_sim_s`` and ``closed_loop_vs_physics_ratio_cpu``: the same
  with the process's CPU time (``time.process_time``) instead of the wall
  clock: on a machine shared with other processes these are the figures to
  trust (they agree with the wall-clock ones on an idle machine);
- ``load_average_1min``: the machine's 1-minute load average (the larger of
  before and after): wall-clock figures taken with a load above the number
  of cores are inflated by other processes (the physics replay is short, so
  it suffers more than the loop: the ratio moves either way).

:func:`profile_tick` runs the loop with cProfile around ``controller.step``
only and returns where the tick's time goes, per function.
"""

from __future__ import annotations

import cProfile
import math
import os
import pstats
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from balance_sim.control.interface import Controller
from balance_sim.exceptions import InputError
from balance_sim.scenario import LoadedScenario, build_controller, find_scenario, load_scenario

#: The benchmark's scenario: the paper's first experiment.
SCENARIO = "push_wall"

#: The benchmark's targets: figure -> (comparison, bound); and the moonshot.
TARGETS: dict[str, tuple[str, float]] = {
    "closed_loop_vs_physics_ratio": ("<=", 3.0),
    "qp_ratio_vs_best_alternative": ("<=", 1.0),
    "csa_speedup_vs_pypoman": (">=", 10.0),
}
MOONSHOT: dict[str, tuple[str, float]] = {"closed_loop_vs_physics_ratio": ("<=", 2.0)}


def load(scenario: str | Path = SCENARIO, duration: float | None = None) -> LoadedScenario:
    """Load the benchmark's scenario, optionally shortened.

    Raises:
        InputError: the scenario has faults (a replay would need them too), or
            a bad duration.
    """
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(
            f"must be a positive number of seconds, got {duration}", field="--duration"
        )
    overrides = {"duration": duration} if duration is not None else {}
    loaded = load_scenario(find_scenario(str(scenario)), overrides)
    if loaded.scenario.fault:
        raise InputError(
            "the closed-loop benchmark replays a scenario without faults; this one has "
            f"{len(loaded.scenario.fault)} [[fault]] tables",
            source=str(loaded.source),
        )
    return loaded


def _wrap_observer(controller: Controller, samples: list[float]) -> None:
    """Time ``controller.observer.update`` into ``samples`` (us), when there is one."""
    observer = getattr(controller, "observer", None)
    update = getattr(observer, "update", None)
    if update is None:
        return

    def timed(measurements: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return update(measurements)
        finally:
            samples.append((time.perf_counter() - t0) * 1e6)

    observer.update = timed  # type: ignore[union-attr]


def _wrap_step(plant: Any, samples: list[float]) -> None:
    """Time ``plant.step`` into ``samples`` (us) from now on (an instance attribute)."""
    step = plant.step
    clock = time.perf_counter

    def timed(n: int = 1) -> Any:
        t0 = clock()
        try:
            return step(n)
        finally:
            samples.append((clock() - t0) * 1e6)

    plant.step = timed


def _factory(wrap: Callable[[Controller], None]) -> Any:
    def factory(loaded: LoadedScenario, *, ground_truth: Any) -> Controller:
        controller = build_controller(loaded, ground_truth=ground_truth)
        wrap(controller)
        return controller

    return factory


def replay_physics(loaded: LoadedScenario, targets: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Step the scenario's plant with recorded joint targets, no controller.

    Args:
        loaded: The scenario (its scene and timing).
        targets: (ticks, joints) joint targets, rad, one row per control tick.

    Returns:
        (wall time per simulated second, final qpos, CPU time per simulated second).
    """
    from balance_sim.runner import build_plant

    plant = build_plant(loaded.scenario)
    n = loaded.scenario.substeps
    t0, c0 = time.perf_counter(), time.process_time()
    for q in targets:
        plant.apply(q)
        plant.step(n)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall / plant.time, np.array(plant.data.qpos), cpu / plant.time


def _median(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.median(x)) if len(x) else math.nan


def bench_closed_loop(
    scenario: str | Path = SCENARIO, duration: float | None = None, physics_repeats: int = 3
) -> dict[str, Any]:
    """Run the closed-loop benchmark; return its figures (see the module docstring)."""
    from balance_sim.runner import run_scenario

    if physics_repeats < 1:
        raise InputError(f"must be at least 1, got {physics_repeats}", field="physics_repeats")
    loaded = load(scenario, duration)
    load_before = _load_average()
    observer_us: list[float] = []
    targets: list[np.ndarray] = []
    plants: list[Any] = []
    clock: dict[str, float] = {}
    step_us: list[float] = []  # Plant.step in the loop, from the second tick on
    # s spent in on_tick past its first clock reading: all calls, and the last
    # one's (outside the window that ends at the last call's first reading)
    overhead = [0.0, 0.0]
    wall = time.perf_counter

    def on_tick(plant: Any, measurements: Any, output: Any) -> None:
        t_in = wall()
        if not plants:
            plants.append(plant)
            _wrap_step(plant, step_us)
            clock["cpu0"] = time.process_time()
            clock["wall0"] = t_in
        clock["cpu1"] = time.process_time()
        clock["wall1"] = t_in
        targets.append(plant.joint_targets)  # what the servos got (held if non-finite)
        spent = wall() - t_in
        overhead[0] += spent
        overhead[1] = spent

    result = run_scenario(
        loaded,
        log=False,
        progress=False,
        controller_factory=_factory(lambda c: _wrap_observer(c, observer_us)),
        on_tick=on_tick,
    )
    s = result.series
    sim_s = float(result.metrics["duration_s"])
    realtime = float(result.metrics["realtime_factor"])
    closed = 1.0 / realtime
    q_final = np.array(plants[0].data.qpos)
    replays = [replay_physics(loaded, np.array(targets)) for _ in range(physics_repeats)]
    physics = statistics.median(r[0] for r in replays)
    physics_cpu = statistics.median(r[2] for r in replays)
    # CPU of the loop between the first and the last tick's end: ticks - 1 periods
    period = loaded.scenario.control_period
    spans = max(1, len(targets) - 1)
    closed_cpu = (clock["cpu1"] - clock["cpu0"]) / (spans * period)
    diff = max(float(np.max(np.abs(r[1] - q_final))) for r in replays)

    tick = np.asarray(s["tick_us"], dtype=float)
    qp = np.asarray(s["qp_us"], dtype=float)
    ik = np.asarray(s["ik_us"], dtype=float)
    obs = np.asarray(observer_us[-len(tick) :], dtype=float)  # the loop's (a warm-up's first)
    rest = tick - np.nan_to_num(qp) - np.nan_to_num(ik) - obs if len(obs) == len(tick) else None
    ticks = len(s)
    closed_us = closed * period * 1e6
    physics_us = physics * period * 1e6
    # the in-loop split: the window from the first tick's on_tick to the last
    # one's holds ticks 2..n whole, each with its step timed
    steady = max(1, ticks - 1)
    loop_in_us = (clock["wall1"] - clock["wall0"]) / steady * 1e6 if ticks > 1 else math.nan
    step_in_us = float(np.mean(step_us)) if step_us else math.nan
    tick_in_us = float(np.mean(tick[1:])) if ticks > 1 else math.nan
    overhead_us = (overhead[0] - overhead[1]) / steady * 1e6
    return {
        "scenario": loaded.scenario.name,
        "controller": result.controller,
        "status": result.status,
        "sim_s": sim_s,
        "ticks": ticks,
        "tick_us_median": _median(tick),
        "tick_us_p99": float(np.percentile(tick[np.isfinite(tick)], 99)),
        "tick_us_mean": float(np.mean(tick)),
        "observer_us_median": _median(obs) if len(obs) else math.nan,
        "qp_us_median": _median(qp),
        "ik_us_median": _median(ik),
        "rest_us_median": _median(rest) if rest is not None else math.nan,
        "physics_only_s_per_sim_s": physics,
        "physics_us_per_tick": physics_us,
        "closed_loop_s_per_sim_s": closed,
        "closed_loop_us_per_tick": closed_us,
        "runner_us_per_tick": closed_us - physics_us - float(np.mean(tick)),
        "closed_loop_vs_physics_ratio": closed / physics,
        "in_loop_ticks": len(step_us),
        "loop_in_loop_us_per_tick": loop_in_us,
        "physics_in_loop_us_per_tick": step_in_us,
        "controller_in_loop_us_per_tick": tick_in_us,
        "runner_bookkeeping_us_per_tick": loop_in_us - step_in_us - tick_in_us - overhead_us,
        "bench_overhead_us_per_tick": overhead_us,
        "physics_in_loop_vs_replay_ratio": step_in_us / physics_us,
        "realtime_factor": realtime,
        "physics_only_cpu_s_per_sim_s": physics_cpu,
        "closed_loop_cpu_s_per_sim_s": closed_cpu,
        "closed_loop_vs_physics_ratio_cpu": closed_cpu / physics_cpu,
        "replay_max_abs_qpos_diff": diff,
        "load_average_1min": max(load_before, _load_average()),
        "cores": os.cpu_count(),
    }


def _load_average() -> float:
    try:
        return float(os.getloadavg()[0])
    except (AttributeError, OSError):  # not on every platform
        return math.nan


def _where(filename: str) -> str:
    """Shorten a source path to its package-relative part."""
    parts = Path(filename).parts
    for anchor in ("site-packages", "dist-packages"):
        if anchor in parts:
            return "/".join(parts[parts.index(anchor) + 1 :])
    if "balance_sim" in parts:
        return "/".join(parts[parts.index("balance_sim") :])
    return filename


def profile_tick(
    scenario: str | Path = SCENARIO, duration: float | None = None, top: int = 30
) -> dict[str, Any]:
    """Profile ``controller.step`` over one run with cProfile.

    cProfile's own overhead inflates Python-heavy functions (roughly x1.5-2
    on the tick): read the shares, not the absolute times.

    Returns:
        ``ticks``, ``profiled_tick_us`` (mean) and ``functions``: the ``top``
        functions by cumulative time, each with its ``calls_per_tick``,
        ``self_us_per_tick`` and ``cum_us_per_tick``; and ``by_self``: the same
        sorted by self time.
    """
    from balance_sim.runner import run_scenario

    loaded = load(scenario, duration)
    profiler = cProfile.Profile()

    def wrap(controller: Controller) -> None:
        step = controller.step

        def profiled(measurements: Any, t: float) -> Any:
            profiler.enable()
            try:
                return step(measurements, t)
            finally:
                profiler.disable()

        controller.step = profiled  # type: ignore[method-assign]
        warm_up = getattr(controller, "warm_up", None)
        if warm_up is not None:  # its dry tick runs the plain step, unprofiled

            def plain_warm_up(measurements: Any) -> None:
                controller.step = step  # type: ignore[method-assign]
                try:
                    warm_up(measurements)
                finally:
                    controller.step = profiled  # type: ignore[method-assign]

            controller.warm_up = plain_warm_up  # type: ignore[attr-defined]

    result = run_scenario(loaded, log=False, progress=False, controller_factory=_factory(wrap))
    ticks = len(result.series)
    stats = pstats.Stats(profiler)
    raw: dict[Any, Any] = stats.stats  # type: ignore[attr-defined]
    rows = []
    for (filename, line, func), (_cc, nc, tt, ct, _callers) in raw.items():
        if func == "profiled" or func == "<method 'disable' of '_lsprof.Profiler' objects>":
            continue
        rows.append(
            {
                "function": f"{_where(filename)}:{line}({func})",
                "calls_per_tick": nc / ticks,
                "self_us_per_tick": tt / ticks * 1e6,
                "cum_us_per_tick": ct / ticks * 1e6,
            }
        )
    by_cum = sorted(rows, key=lambda r: -r["cum_us_per_tick"])
    by_self = sorted(rows, key=lambda r: -r["self_us_per_tick"])
    total = sum(r["self_us_per_tick"] for r in rows)
    return {
        "scenario": loaded.scenario.name,
        "ticks": ticks,
        "profiled_tick_us": total,
        "functions": by_cum[:top],
        "by_self": by_self[:top],
    }


def check_targets(figures: dict[str, Any]) -> dict[str, Any]:
    """Return, per target figure, its value, bound and whether it is met (None: not measured)."""
    out: dict[str, Any] = {}
    for table, label in ((TARGETS, "target"), (MOONSHOT, "moonshot")):
        for name, (op, bound) in table.items():
            value = figures.get(name)
            met = None
            if isinstance(value, int | float) and math.isfinite(value):
                met = value <= bound if op == "<=" else value >= bound
            out[f"{name} ({label})"] = {"value": value, "bound": f"{op} {bound:g}", "met": met}
    return out
