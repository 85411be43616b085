"""The regression suite's cases: discovered from scenarios/, run one per spawned process.

A *case* is one run: a scenario file of ``scenarios/`` (top level) or
``scenarios/faults/``, under the scenario's ``name``; a scenario with
variants in the baselines file gives one case per variant
(``push_wall:fixed-com``); and the stand experiment (:mod:`balance_sim.stand`,
10 s). New scenario files are picked up without any registration: a case
without a baseline fails until ``--update`` records one. Each case runs
headless (no recording, no plots) through :func:`balance_sim.batch.run_batch`,
so its figures depend only on the scenario and its seed.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from balance_sim.batch import run_batch
from balance_sim.exceptions import InputError
from balance_sim.outputs import json_ready
from balance_sim.regress.baselines import BASELINES_FILE, Baselines
from balance_sim.scenario import SCENARIO_DIR, load_scenario

#: Sub-folder of the fault scenarios, also part of the suite.
FAULTS_SUBDIR = "faults"
#: The stand experiment's case name and duration, s.
STAND_CASE = "stand"
STAND_DURATION_S = 10.0


@dataclass(frozen=True)
class Case:
    """One run of the suite.

    Attributes:
        name: ``scenario``, ``scenario:variant`` or ``stand``.
        path: The scenario file; None for the stand experiment.
        overrides: Scenario overrides (the variant's, plus the caller's).
    """

    name: str
    path: Path | None
    overrides: Mapping[str, Any] = field(default_factory=dict)

    @property
    def scenario(self) -> str:
        """The scenario part of the name (before the variant)."""
        return self.name.split(":", 1)[0]


def scenario_files(scenario_dir: Path = SCENARIO_DIR) -> list[Path]:
    """Return the suite's scenario files: top-level ``*.toml`` then ``faults/*.toml``."""
    top = [p for p in sorted(scenario_dir.glob("*.toml")) if p.name != BASELINES_FILE.name]
    return top + sorted((scenario_dir / FAULTS_SUBDIR).glob("*.toml"))


def discover_cases(
    baselines: Baselines,
    scenario_dir: Path = SCENARIO_DIR,
    source: str | Path = BASELINES_FILE,
) -> list[Case]:
    """Return every case of the suite, in a fixed order.

    Args:
        baselines: The baselines (for the variants).
        scenario_dir: Folder of the scenario files.
        source: The baselines file, for messages.

    Raises:
        InputError: A scenario file is invalid, two files share a name, or a
            variant names no scenario.
    """
    cases: list[Case] = []
    seen: dict[str, Path] = {}
    for path in scenario_files(scenario_dir):
        name = load_scenario(path).scenario.name
        if name in seen:
            raise InputError(
                f"scenario name '{name}' is also the name of {seen[name]}; the suite needs "
                "unique names",
                field="name",
                source=str(path),
            )
        seen[name] = path
        variants = baselines.variants.get(name)
        if variants:
            for variant, overrides in variants.items():
                load_scenario(path, overrides)  # a bad override is bad input
                cases.append(Case(f"{name}:{variant}", path, dict(overrides)))
        else:
            cases.append(Case(name, path))
    unknown = sorted(set(baselines.variants) - set(seen))
    if unknown:
        raise InputError(
            f"variants of unknown scenarios: {', '.join(unknown)}; scenarios: "
            + ", ".join(sorted(seen)),
            field="variants",
            source=str(source),
        )
    if STAND_CASE not in seen:
        cases.append(Case(STAND_CASE, None))
    return cases


def select_cases(cases: Sequence[Case], only: Iterable[str] | None) -> list[Case]:
    """Keep the cases named in ``only`` (a case name, or a scenario for all its variants).

    Raises:
        InputError: A name matches no case; the message lists the available ones.
    """
    wanted = list(only or [])
    if not wanted:
        return list(cases)
    unknown = [w for w in wanted if not any(w in (c.name, c.scenario) for c in cases)]
    if unknown:
        available = ", ".join(c.name for c in cases)
        raise InputError(
            f"no case named {', '.join(repr(u) for u in unknown)}; available: {available}",
            field="--only",
        )
    return [c for c in cases if c.name in wanted or c.scenario in wanted]


@dataclass
class Outcome:
    """What one case produced.

    Attributes:
        case: The case name.
        metrics: Its metrics.json content (NaN as None), empty on error.
        wall_s: Wall-clock time of the case in its worker, s.
        error: The exception that stopped the case, or None.
        cpu_s: CPU time of the case in its worker, s (less sensitive than
            ``wall_s`` to other processes sharing the cores).
    """

    case: str
    metrics: dict[str, Any]
    wall_s: float
    error: str | None = None
    cpu_s: float = math.nan


def run_case(case: Case) -> Outcome:
    """Run one case headless in this process and return its outcome (never raises)."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    try:
        if case.path is None:
            from balance_sim.stand import simulate_stand

            stand = simulate_stand(STAND_DURATION_S)
            metrics = {"scenario": STAND_CASE, **stand.to_json()}
            metrics["success"] = {"passed": stand.status == "ok"}
        else:
            from balance_sim.runner import run_scenario

            loaded = load_scenario(case.path, dict(case.overrides))
            result = run_scenario(loaded, out_dir=None, log=False, progress=False)
            metrics = result.metrics
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return Outcome(case.name, json_ready(metrics), wall, cpu_s=cpu)
    except Exception as exc:  # a crash is a failed case, reported with the rest
        where = traceback.extract_tb(exc.__traceback__)[-1]
        text = f"{type(exc).__name__}: {exc} (at {Path(where.filename).name}:{where.lineno})"
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return Outcome(case.name, {}, wall, text, cpu)


def run_cases(
    cases: Sequence[Case],
    jobs: int,
    on_done: Callable[[Outcome], None] | None = None,
    expected_s: Mapping[str, float | None] | None = None,
) -> list[Outcome]:
    """Run the cases over ``jobs`` worker processes; return the outcomes in case order.

    Args:
        cases: The cases.
        jobs: Worker processes (at least 1).
        on_done: Called in this process as each case finishes (progress).
        expected_s: Expected wall time of each case, s: the longest start
            first (unknown ones before all), which shortens the suite.
    """
    expected = expected_s or {}
    first = sorted(range(len(cases)), key=lambda i: -(expected.get(cases[i].name) or math.inf))
    done = None if on_done is None else (lambda _i, outcome: on_done(outcome))
    return run_batch(run_case, list(cases), jobs, first=first, on_done=done)
