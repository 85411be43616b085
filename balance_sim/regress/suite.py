"""The regression suite as one call: discover, run, compare, and update the baselines."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from balance_sim.regress.baselines import load_baselines, write_baselines
from balance_sim.regress.cases import Outcome, discover_cases, run_cases, select_cases
from balance_sim.regress.compare import compare, stale_cases, updated_baselines
from balance_sim.regress.report import Report


def run_suite(
    only: list[str] | None,
    jobs: int,
    baselines_path: Path,
    *,
    update: bool = False,
    on_done: Callable[[Outcome, int], None] | None = None,
) -> Report:
    """Discover, run and compare the cases; rewrite the baselines when ``update``.

    Args:
        only: Case or scenario names to run (all when None or empty).
        jobs: Worker processes.
        baselines_path: The baselines file.
        update: Rewrite the baselines file with this run's values.
        on_done: Called with each case's outcome as it finishes, and the
            number of cases (progress).

    Raises:
        InputError: bad baselines file, scenario file, ``only`` or ``jobs``.
    """
    baselines = load_baselines(baselines_path)
    every = discover_cases(baselines, source=baselines_path)
    cases = select_cases(every, only)
    stale = [] if only else stale_cases(baselines, every)
    expected = {name: b.wall_s for name, b in baselines.cases.items()}
    t0 = time.perf_counter()
    done = None if on_done is None else (lambda outcome: on_done(outcome, len(cases)))
    outcomes = run_cases(cases, jobs, done, expected)
    wall = time.perf_counter() - t0
    rows = compare(cases, outcomes, baselines, stale)
    report = Report(rows, outcomes, min(jobs, max(1, len(cases))), wall)
    if update:
        write_baselines(updated_baselines(baselines, outcomes, drop=stale), baselines_path)
        report.updated = True
    return report
