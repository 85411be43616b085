"""``balance-sim soak``: push-wall cycles for a long simulated time; memory and tick-time drift.

Each cycle is one whole run of the scenario (a new plant and controller, no
outputs), back to back in this process, until ``--minutes`` of simulated time
have passed. After each cycle the process's resident memory (RSS, from
/proc/self/statm; the peak RSS where /proc is absent) and the cycle's median
controller tick time are recorded. The report compares the end with the state
after the warm-up cycles (imports, caches and allocator pools settle in the
first cycle): memory growth (fraction) and tick-time drift (fraction). A leak
of a few kB per cycle shows up as steady growth over the cycles.
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import resource
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from balance_sim.commands import EXIT_FAILED, EXIT_OK
from balance_sim.exceptions import InputError
from balance_sim.outputs import write_json
from balance_sim.scenario import LoadedScenario, find_scenario, load_scenario

NAME = "soak"
HELP = (
    "Run push-wall cycles for --minutes of simulated time; report memory growth (RSS after "
    "warm-up vs end) and tick-time drift."
)

#: A soak passes when the memory grows by less than this fraction after the warm-up.
MAX_GROWTH = 0.05


def rss_bytes() -> int:
    """Return the resident memory of this process, bytes (peak RSS without /proc)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return int(peak if sys.platform == "darwin" else peak * 1024)


@dataclass
class SoakResult:
    """What a soak measured.

    Attributes:
        cycles: Cycles run.
        warmup_cycles: Cycles before the reference point.
        simulated_s: Simulated time in all, s.
        wall_s: Wall-clock time in all, s.
        rss_mb: RSS after each cycle, MB.
        tick_us_median: Median controller tick time of each cycle, us.
        statuses: Status of each cycle.
        memory_growth: (RSS at the end - RSS after warm-up) / RSS after warm-up.
        tick_drift: Median tick time of the last cycle / that of the first
            cycle after warm-up, minus 1.
    """

    cycles: int
    warmup_cycles: int
    simulated_s: float
    wall_s: float
    rss_mb: list[float] = field(default_factory=list)
    tick_us_median: list[float] = field(default_factory=list)
    statuses: list[str] = field(default_factory=list)
    memory_growth: float = math.nan
    tick_drift: float = math.nan

    @property
    def passed(self) -> bool:
        """Whether the memory growth is below :data:`MAX_GROWTH`."""
        return self.memory_growth < MAX_GROWTH


def run_soak(
    loaded: LoadedScenario,
    minutes: float,
    *,
    warmup_cycles: int = 1,
    controller_factory: Callable[..., Any] | None = None,
) -> SoakResult:
    """Run cycles of ``loaded`` until ``minutes`` of simulated time have passed.

    Args:
        loaded: The scenario of one cycle.
        minutes: Simulated time in all, min.
        warmup_cycles: Cycles run before the reference RSS (at least 1; the
            soak runs at least warmup_cycles + 1 cycles).
        controller_factory: The controller (default: the scenario's).
    """
    from balance_sim.runner import run_scenario

    cycle_s = loaded.scenario.sim_duration
    cycles = max(warmup_cycles + 1, math.ceil(minutes * 60.0 / cycle_s - 1e-9))
    result = SoakResult(cycles=cycles, warmup_cycles=warmup_cycles, simulated_s=0.0, wall_s=0.0)
    wall0 = time.perf_counter()
    for _ in range(cycles):
        run = run_scenario(loaded, log=False, progress=False, controller_factory=controller_factory)
        result.simulated_s += float(run.metrics["duration_s"])
        result.statuses.append(run.status)
        result.tick_us_median.append(float(np.median(run.series["tick_us"])))
        del run
        gc.collect()
        result.rss_mb.append(rss_bytes() / 1e6)
    result.wall_s = time.perf_counter() - wall0
    ref = result.rss_mb[warmup_cycles - 1]
    result.memory_growth = (result.rss_mb[-1] - ref) / ref
    result.tick_drift = result.tick_us_median[-1] / result.tick_us_median[warmup_cycles] - 1.0
    return result


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the soak's arguments."""
    parser.add_argument(
        "--minutes", type=float, default=10.0, metavar="M", help="simulated minutes (10)"
    )
    parser.add_argument("--warmup", type=int, default=1, metavar="N", help="warm-up cycles (1)")
    parser.add_argument(
        "--scenario", default="push_wall", metavar="FILE", help="scenario of a cycle (push_wall)"
    )
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the report here")


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim soak``: exit 1 when memory grows by 5 % or more."""
    if not (math.isfinite(args.minutes) and args.minutes > 0):
        raise InputError(
            f"must be a positive number of simulated minutes, got {args.minutes}",
            field="--minutes",
        )
    if args.warmup < 1:
        raise InputError(f"must be >= 1 cycle, got {args.warmup}", field="--warmup")
    loaded = load_scenario(find_scenario(args.scenario))
    result = run_soak(loaded, args.minutes, warmup_cycles=args.warmup)
    report = {**asdict(result), "passed": result.passed, "max_growth": MAX_GROWTH}
    if args.json is not None:
        write_json(args.json, report)
    ref = result.rss_mb[result.warmup_cycles - 1]
    print(
        f"soak: {result.cycles} cycles of {loaded.scenario.name}, "
        f"{result.simulated_s / 60:.2f} simulated min in {result.wall_s:.0f} s; "
        f"statuses: {', '.join(sorted(set(result.statuses)))}"
    )
    print(
        f"memory: RSS {ref:.1f} MB after {result.warmup_cycles} warm-up cycle(s) -> "
        f"{result.rss_mb[-1]:.1f} MB at the end: growth {result.memory_growth:+.2%} "
        f"({'ok' if result.passed else 'FAILED'}: < {MAX_GROWTH:.0%})"
    )
    print(
        f"tick time: median {result.tick_us_median[result.warmup_cycles]:.0f} us after "
        f"warm-up -> {result.tick_us_median[-1]:.0f} us in the last cycle: drift "
        f"{result.tick_drift:+.1%}"
    )
    return EXIT_OK if result.passed else EXIT_FAILED
