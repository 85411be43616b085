"""Benchmark of the closed loop: the controller's cost against the physics it drives.

One run of a scenario (push-wall by default) in the runner's loop, headless
(no recording), gives the controller's tick times (observer + centroidal QP
+ IK + admittance: ``controller.step``) and the loop's wall time per
simulated second. Every :data:`REPLAY_BLOCK` ticks the loop pauses and a
second plant of the scenario, started from the same initial state, steps
through those ticks with the joint targets the servos got and no
controller: the physics alone, timed block by block beside the loop it
follows, so that both figures see the machine at the same speed. MuJoCo is
deterministic, so the replay passes through the very same states
(``replay_max_abs_qpos_diff`` is 0 when it does). The replays' time is
left out of the loop's.

Figures (wall-clock, this machine; compare ratios across machines), after
the run's ``scenario``, ``controller``, ``sensing`` (its sensors' kind) and
``status``:

- ``tick_us_median``, ``tick_us_p99``: ``controller.step``, us; with the
  medians of its parts: ``observer_us_median`` (``observer.update``),
  ``qp_us_median`` (support area + centroidal QP), ``ik_us_median`` (mink),
  ``rest_us_median`` (the tick minus those three: references, admittance,
  foot force control, contacts, telemetry);
- ``physics_only_s_per_sim_s``, ``physics_us_per_tick``: the replays' wall
  time per simulated second and per tick (the ticks after the first);
- ``closed_loop_s_per_sim_s``, ``closed_loop_us_per_tick``: the runner's
  loop (plant, controller, ground truth, series, fault injection) from the
  end of the first tick to the end of the last, per simulated second and per
  tick;
- ``closed_loop_vs_physics_ratio``: their ratio (1.0 is the limit: a free
  controller); ``block_ratio_min``, ``block_ratio_median``,
  ``block_ratio_max``: the same ratio block by block, over the
  ``replay_blocks`` blocks (its spread within one run; the whole run's
  ratio lies between the smallest and the largest);
- ``runner_us_per_tick``: the closed loop per tick minus the physics
  replay's per tick minus the mean ``controller.step``: what the loop costs
  beyond the physics *as the replay runs it* and the controller's step. It
  counts MuJoCo's step running slower in the loop than in the replay (the
  controller's tick evicts its data from the caches) as the runner's;
- the in-loop split of ``closed_loop_us_per_tick``, all us per tick, means
  over the ticks after the first (the loop's steady state):
  ``physics_in_loop_us_per_tick`` (``Plant.step``, timed in the loop),
  ``controller_in_loop_us_per_tick`` (``controller.step``),
  ``bench_overhead_us_per_tick`` (the benchmark's own per-tick callback,
  its replays left out) and ``runner_bookkeeping_us_per_tick``, what remains
  (reading the sensors, ground truth, faults, the series row, the log's and
  progress bar's disabled paths);
  ``physics_in_loop_vs_replay_ratio``: the in-loop step over the replay's
  (above 1 when the other parts of the tick evict the physics' data from
  the caches); ``in_loop_ticks``: how many ticks that split averages
  (``ticks - 1``);
- ``realtime_factor``: simulated time over the loop's wall time (the
  replays left out);
- ``*_cpu_s_per_sim_s`` and ``closed_loop_vs_physics_ratio_cpu``: the same
  with the process's CPU time (``time.process_time``) instead of the wall
  clock: on a machine shared with other processes these are the figures to
  trust (they agree with the wall-clock ones on an idle machine);
- ``load_average_1min``: the machine's 1-minute load average (the larger of
  before and after): wall-clock figures taken with a load above the number
  of cores are inflated by other processes.

:func:`profile_tick` runs the loop with cProfile around ``controller.step``
only and returns where the tick's time goes, per function.
"""

from __future__ import annotations

import cProfile
import math
import os
import pstats
import time
from collections.abc import Callable, Mapping, Sequence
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

#: Control ticks per block of the interleaved replay: 0.5 s of push-wall, a
#: fraction of a second of wall time, so that the loop and the physics alone
#: are timed within a second of each other and a drift of the machine's speed
#: (a shared VM's moves by tens of percent within minutes, docs/ci.md) falls
#: on both alike.
REPLAY_BLOCK = 100


def load(
    scenario: str | Path = SCENARIO,
    duration: float | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> LoadedScenario:
    """Load the benchmark's scenario, optionally shortened, with optional field overrides.

    ``overrides`` are dotted keys as :func:`~balance_sim.scenario.load_scenario`
    takes them (``{"robot.sensors.kind": "ideal"}``); ``duration`` is applied last.

    Raises:
        InputError: the scenario has faults (a replay would need them too), or
            a bad duration.
    """
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(
            f"must be a positive number of seconds, got {duration}", field="--duration"
        )
    fields = dict(overrides or {})
    if duration is not None:
        fields["duration"] = duration
    loaded = load_scenario(find_scenario(str(scenario)), fields)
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


class PhysicsReplay:
    """The scenario's plant stepped with recorded joint targets, no controller.

    It starts in the scenario's initial state and each :meth:`play` goes on
    from where the last one stopped: blocks of the targets the servos got,
    played in order, pass through the closed loop's states (MuJoCo is
    deterministic).

    Args:
        loaded: The scenario (its scene and timing).
    """

    def __init__(self, loaded: LoadedScenario):
        from balance_sim.runner import build_plant

        self.plant = build_plant(loaded.scenario)
        self.substeps = loaded.scenario.substeps

    def play(self, targets: Sequence[np.ndarray]) -> tuple[float, float]:
        """Step one control period per row of ``targets`` (joint targets, rad).

        Returns:
            The wall time and the CPU time it took, s.
        """
        plant, n = self.plant, self.substeps
        t0, c0 = time.perf_counter(), time.process_time()
        for q in targets:
            plant.apply(q)
            plant.step(n)
        return time.perf_counter() - t0, time.process_time() - c0

    @property
    def qpos(self) -> np.ndarray:
        """The replayed plant's configuration (a copy)."""
        return np.array(self.plant.data.qpos)


def _median(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.median(x)) if len(x) else math.nan


class _Blocks:
    """The loop's time and the interleaved replay's, block by block (s, per block).

    The first tick is replayed at once, untimed (the loop's window starts at
    its end); then each block's loop time runs from the end of the previous
    block's replay to the end of its last tick, and its replay steps through
    the same ticks: both count the same ticks, and the replay's time is left
    out of the loop's.
    """

    def __init__(self, replay: PhysicsReplay, size: int):
        self.replay, self.size = replay, size
        self.pending: list[np.ndarray] = []  # targets of the block not replayed yet
        self.ticks: list[int] = []
        self.loop_wall: list[float] = []
        self.loop_cpu: list[float] = []
        self.replay_wall: list[float] = []
        self.replay_cpu: list[float] = []
        self._start: tuple[float, float] | None = None  # wall, CPU

    def tick(self, targets: np.ndarray, now: tuple[float, float]) -> float:
        """Take one tick's targets at its end (``now``: wall, CPU); replay a full block.

        Returns:
            The wall time spent replaying, s (0 when nothing was replayed).
        """
        if self._start is None:
            wall, _ = self.replay.play([targets])
            self._start = (time.perf_counter(), time.process_time())
            return wall
        self.pending.append(targets)
        return self.close(now) if len(self.pending) == self.size else 0.0

    def close(self, now: tuple[float, float]) -> float:
        """End the block at ``now`` and replay its targets; return the replay's wall time, s."""
        if not self.pending or self._start is None:
            return 0.0
        self.ticks.append(len(self.pending))
        self.loop_wall.append(now[0] - self._start[0])
        self.loop_cpu.append(now[1] - self._start[1])
        wall, cpu = self.replay.play(self.pending)
        self.replay_wall.append(wall)
        self.replay_cpu.append(cpu)
        self.pending = []
        self._start = (time.perf_counter(), time.process_time())
        return wall

    def ratios(self) -> np.ndarray:
        """Each block's loop time over its replay's (the same ticks)."""
        return np.array(self.loop_wall) / np.array(self.replay_wall)


def bench_closed_loop(
    scenario: str | Path = SCENARIO,
    duration: float | None = None,
    block: int = REPLAY_BLOCK,
    overrides: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Run the closed-loop benchmark; return its figures (see the module docstring).

    Args:
        scenario: The scenario's name or file (no faults).
        duration: Its simulated time, s; the scenario's own if None.
        block: Control ticks per block of the interleaved replay.
        overrides: Scenario fields by dotted key (:func:`load`).
    """
    from balance_sim.runner import run_scenario

    if block < 1:
        raise InputError(f"must be at least 1, got {block}", field="block")
    loaded = load(scenario, duration, overrides)
    load_before = _load_average()
    blocks = _Blocks(PhysicsReplay(loaded), block)
    observer_us: list[float] = []
    plants: list[Any] = []
    step_us: list[float] = []  # Plant.step in the loop, from the second tick on
    spent_s: list[float] = []  # each on_tick call's time beyond its replay, s
    wall, cpu = time.perf_counter, time.process_time
    last = [(0.0, 0.0)]  # the last tick's end (wall, CPU)

    def on_tick(plant: Any, measurements: Any, output: Any) -> None:
        now = last[0] = (wall(), cpu())
        if not plants:
            plants.append(plant)
            _wrap_step(plant, step_us)
        # the targets the servos got (held if non-finite)
        replaying = blocks.tick(plant.joint_targets, now)
        spent_s.append(wall() - now[0] - replaying)

    result = run_scenario(
        loaded,
        log=False,
        progress=False,
        controller_factory=_factory(lambda c: _wrap_observer(c, observer_us)),
        on_tick=on_tick,
    )
    blocks.close(last[0])  # the last, short block
    s = result.series
    sim_s = float(result.metrics["duration_s"])
    period = loaded.scenario.control_period
    # per tick after the first, us (NaN for a run of one tick: nothing timed)
    timed = sum(blocks.ticks) or math.nan
    closed_us = sum(blocks.loop_wall) / timed * 1e6
    physics_us = sum(blocks.replay_wall) / timed * 1e6
    closed_cpu_us = sum(blocks.loop_cpu) / timed * 1e6
    physics_cpu_us = sum(blocks.replay_cpu) / timed * 1e6
    ratios = blocks.ratios()
    diff = float(np.max(np.abs(blocks.replay.qpos - np.array(plants[0].data.qpos))))

    tick = np.asarray(s["tick_us"], dtype=float)
    qp = np.asarray(s["qp_us"], dtype=float)
    ik = np.asarray(s["ik_us"], dtype=float)
    obs = np.asarray(observer_us[-len(tick) :], dtype=float)  # the loop's (a warm-up's first)
    rest = tick - np.nan_to_num(qp) - np.nan_to_num(ik) - obs if len(obs) == len(tick) else None
    ticks = len(s)
    step_in_us = float(np.mean(step_us)) if step_us else math.nan
    tick_in_us = float(np.mean(tick[1:])) if ticks > 1 else math.nan
    # the calls inside the window (the first one and the last one are outside)
    inside = spent_s[1:-1]
    overhead_us = float(np.mean(inside)) * 1e6 if inside else 0.0
    return {
        "scenario": loaded.scenario.name,
        "controller": result.controller,
        "sensing": loaded.scenario.robot.sensors.kind,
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
        "physics_only_s_per_sim_s": physics_us * 1e-6 / period,
        "physics_us_per_tick": physics_us,
        "closed_loop_s_per_sim_s": closed_us * 1e-6 / period,
        "closed_loop_us_per_tick": closed_us,
        "runner_us_per_tick": closed_us - physics_us - float(np.mean(tick)),
        "closed_loop_vs_physics_ratio": closed_us / physics_us,
        "replay_blocks": len(ratios),
        "block_ratio_min": float(np.min(ratios)) if len(ratios) else math.nan,
        "block_ratio_median": _median(ratios),
        "block_ratio_max": float(np.max(ratios)) if len(ratios) else math.nan,
        "in_loop_ticks": len(step_us),
        "physics_in_loop_us_per_tick": step_in_us,
        "controller_in_loop_us_per_tick": tick_in_us,
        "runner_bookkeeping_us_per_tick": closed_us - step_in_us - tick_in_us - overhead_us,
        "bench_overhead_us_per_tick": overhead_us,
        "physics_in_loop_vs_replay_ratio": step_in_us / physics_us,
        "realtime_factor": period * 1e6 / closed_us,
        "physics_only_cpu_s_per_sim_s": physics_cpu_us * 1e-6 / period,
        "closed_loop_cpu_s_per_sim_s": closed_cpu_us * 1e-6 / period,
        "closed_loop_vs_physics_ratio_cpu": closed_cpu_us / physics_cpu_us,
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
    scenario: str | Path = SCENARIO,
    duration: float | None = None,
    top: int = 30,
    overrides: Mapping[str, Any] | None = None,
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

    loaded = load(scenario, duration, overrides)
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
