"""The regression suite: every scenario, headless, against committed baselines.

A *case* is one run: a scenario file of ``scenarios/`` (top level) or
``scenarios/faults/``, under the scenario's ``name``; a scenario with
*variants* (``[variants.<name>]`` in the baselines file, e.g. push-wall with
each controller) gives one case per variant, ``push_wall:fixed-com``; and the
``stand`` command (half-sitting under position control, 10 s). New scenario
files are picked up without any registration: a case without a baseline
fails until ``--update`` records one.

Each case runs headless (no rerun recording, no plots) in its own spawned
process (``maxtasksperchild=1``, one BLAS thread), so its figures depend only
on the scenario and its seed, never on ``--jobs`` or on which case ran before
in the same worker.

Baselines and tolerances live in one committed file,
``scenarios/baselines.toml``. A metric passes when
``|value - baseline| <= tol + rel * |baseline|`` (NaN matches NaN only); the
run's status and whether it met its scenario's success criteria must match
exactly. ``state_sha256`` (:func:`balance_sim.logging.series.state_sha256`, a hash of the run's
ground-truth trajectory) is reported, not compared: it tells whether a run is
bit-identical to its baseline, which only holds on the same machine and
library builds.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR, load_scenario
from balance_sim.validation import load_toml, validate

if TYPE_CHECKING:
    pass

#: The committed baselines file.
BASELINES_FILE = SCENARIO_DIR / "baselines.toml"
#: Sub-folder of the fault scenarios (issue 7), also part of the suite.
FAULTS_SUBDIR = "faults"
#: The stand command's case name and duration, s (the command's default).
STAND_CASE = "stand"
STAND_DURATION_S = 10.0

#: Wall-clock figures: measured, never compared (they depend on the machine's load).
TIMING_METRICS = frozenset({"realtime_factor", "tick_us_median", "qp_us_median"})

#: Tolerances given to a metric the first time ``--update`` records it (the
#: file's ``[defaults]`` overrides them). Absolute ``tol`` in the metric's unit
#: plus ``rel`` times the baseline: wide enough for another CPU's rounding
#: (the closed loop amplifies the last bits over 17 s), narrow enough to
#: catch a change a user would see in the paper's figures.
DEFAULT_TOLERANCES: dict[str, tuple[float, float]] = {
    "duration_s": (0.005, 0.0),  # one control tick: a run that ends early
    "hold_force_mean_N": (0.5, 0.0),
    "hold_force_rmse_N": (0.3, 0.0),
    "max_sustained_force_N": (1.0, 0.0),
    "com_shift_at_target_m": (0.005, 0.0),
    "com_force_correlation": (0.01, 0.0),
    "max_foot_tilt_deg": (0.05, 0.1),
    "max_foot_slip_m": (0.0005, 0.1),
    "observer_com_error_max_m": (0.001, 0.1),
    # the stand command's figures
    "foot_force_error": (0.002, 0.0),
    "max_base_drift_m": (0.0005, 0.1),
    "com_height_m": (0.001, 0.0),
}


# --------------------------------------------------------- baselines file
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]


class ToleranceSpec(_Strict):
    """Allowed deviation: ``tol + rel * |baseline|``.

    Attributes:
        tol: Absolute, in the metric's unit.
        rel: Relative to the baseline's magnitude.
    """

    tol: NonNegative = 0.0
    rel: NonNegative = 0.0

    def allowed(self, baseline: float) -> float:
        """Return the allowed |value - baseline| for a finite baseline."""
        return self.tol + self.rel * abs(baseline)


class MetricBaseline(ToleranceSpec):
    """A metric's baseline value (NaN allowed: the metric is undefined) and tolerance."""

    value: float


class CaseBaseline(_Strict):
    """What a case produced when its baseline was recorded.

    Attributes:
        status: The run's status (compared exactly).
        success: Whether the run met its scenario's success criteria (exactly).
        state_sha256: Hash of its state trajectory (reported, not compared).
        wall_s: Wall-clock time of the case when recorded, s: never compared,
            only used to start the longest cases first.
        metrics: Metric name -> baseline and tolerance.
    """

    status: Annotated[str, Field(min_length=1)]
    success: bool | None = None
    state_sha256: str | None = None
    wall_s: NonNegative | None = None
    metrics: dict[str, MetricBaseline] = Field(default_factory=dict)


class Baselines(_Strict):
    """The whole baselines file.

    Attributes:
        defaults: Tolerances of metrics recorded for the first time.
        variants: Scenario name -> variant name -> scenario overrides
            (dotted keys, as ``load_scenario`` takes them).
        cases: Case name -> its baseline.
    """

    defaults: dict[str, ToleranceSpec] = Field(default_factory=dict)
    variants: dict[str, dict[str, dict[str, Any]]] = Field(default_factory=dict)
    cases: dict[str, CaseBaseline] = Field(default_factory=dict)

    def tolerance(self, metric: str) -> ToleranceSpec:
        """Return the default tolerance of a metric (file first, then built-in)."""
        if metric in self.defaults:
            return self.defaults[metric]
        tol, rel = DEFAULT_TOLERANCES.get(metric, (0.0, 0.0))
        return ToleranceSpec(tol=tol, rel=rel)

    def tracked(self) -> list[str]:
        """Return the metrics a new case's baseline records, in order."""
        return list(dict.fromkeys([*DEFAULT_TOLERANCES, *self.defaults]))


def load_baselines(path: str | Path = BASELINES_FILE) -> Baselines:
    """Read and validate a baselines file; a missing file is an empty one.

    Raises:
        InputError: naming the file and the field.
    """
    p = Path(path)
    if not p.exists():
        return Baselines()
    baselines = validate(Baselines, load_toml(p), p)
    from balance_sim.metrics import STATUSES

    for name, case in baselines.cases.items():
        if case.status not in STATUSES:
            raise InputError(
                f"'{case.status}' is not a run status; allowed: {', '.join(STATUSES)}",
                field=f"cases.{name}.status",
                source=str(p),
            )
    return baselines


def _toml_key(key: str) -> str:
    bare = key.replace("_", "").replace("-", "").isalnum() and key.isascii()
    return key if bare else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, Mapping):
        inner = ", ".join(f"{_toml_key(str(k))} = {_toml_value(v)}" for k, v in value.items())
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise InputError(f"cannot write {type(value).__name__} to the baselines file")


HEADER = """\
# Baselines of the regression suite (`balance-sim regress`, see docs/ci.md).
#
# [defaults]: the tolerance a metric gets when `--update` records it for the
#   first time: |value - baseline| <= tol + rel * |baseline|.
# [variants.<scenario>]: one case per variant, with scenario overrides
#   (dotted keys, as on the command line of `run`).
# [cases.<case>]: status and success (compared exactly), state_sha256
#   (reported only: bit-identical on the same machine and builds) and the
#   metrics with their value and tolerance.
#
# `balance-sim regress --update` rewrites the values and keeps the tolerances;
# edit the tolerances by hand. This file is rewritten whole (comments other
# than this header are not kept).
"""


def dump_baselines(baselines: Baselines) -> str:
    """Return the TOML text of a baselines file (the header, then the tables)."""
    lines = [HEADER]
    if baselines.defaults:
        lines.append("[defaults]")
        for name, spec in baselines.defaults.items():
            lines.append(f"{_toml_key(name)} = {_toml_value(spec.model_dump())}")
        lines.append("")
    for scenario, variants in baselines.variants.items():
        lines.append(f"[variants.{_toml_key(scenario)}]")
        for variant, overrides in variants.items():
            lines.append(f"{_toml_key(variant)} = {_toml_value(overrides)}")
        lines.append("")
    for name in sorted(baselines.cases):
        case = baselines.cases[name]
        lines.append(f"[cases.{_toml_key(name)}]")
        lines.append(f"status = {_toml_value(case.status)}")
        if case.success is not None:
            lines.append(f"success = {_toml_value(case.success)}")
        if case.state_sha256 is not None:
            lines.append(f"state_sha256 = {_toml_value(case.state_sha256)}")
        if case.wall_s is not None:
            lines.append(f"wall_s = {_toml_value(case.wall_s)}")
        if case.metrics:
            lines.append(f"[cases.{_toml_key(name)}.metrics]")
            for metric, b in case.metrics.items():
                entry = {"value": b.value, "tol": b.tol, "rel": b.rel}
                lines.append(f"{_toml_key(metric)} = {_toml_value(entry)}")
        lines.append("")
    return "\n".join(lines)


def write_baselines(baselines: Baselines, path: str | Path = BASELINES_FILE) -> Path:
    """Write a baselines file atomically (a temporary file renamed into place)."""
    p = Path(path)
    tmp = p.with_name(f".{p.name}.tmp")
    tmp.write_text(dump_baselines(baselines))
    os.replace(tmp, p)
    return p


# ------------------------------------------------------------------ cases
@dataclass(frozen=True)
class Case:
    """One run of the suite.

    Attributes:
        name: ``scenario``, ``scenario:variant`` or ``stand``.
        path: The scenario file; None for the stand command.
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


# ------------------------------------------------------------------- runs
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


def json_ready(value: Any) -> Any:
    """Return a JSON-ready copy: numpy scalars to Python, NaN/inf to None."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


def run_case(case: Case) -> Outcome:
    """Run one case headless in this process and return its outcome (never raises)."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    try:
        if case.path is None:
            from balance_sim.commands.stand import simulate_stand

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


def _run_indexed(job: tuple[int, Case]) -> tuple[int, Outcome]:
    return job[0], run_case(job[1])


#: Environment of the workers: one BLAS/OpenMP thread each (the pool is the
#: parallelism; a BLAS pool per worker would oversubscribe the cores).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_cases(
    cases: Sequence[Case],
    jobs: int,
    on_done: Callable[[Outcome], None] | None = None,
    expected_s: Mapping[str, float | None] | None = None,
) -> list[Outcome]:
    """Run the cases over ``jobs`` spawned worker processes; return outcomes in case order.

    Every case gets a fresh process, so the outcomes do not depend on
    ``jobs`` or on the order the cases finish in.

    Args:
        cases: The cases.
        jobs: Worker processes (at least 1).
        on_done: Called in this process as each case finishes (progress).
        expected_s: Expected wall time of each case, s: the longest start
            first (unknown ones before all), which shortens the suite.
    """
    if jobs < 1:
        raise InputError(f"must be at least 1, got {jobs}", field="--jobs")
    if not cases:
        return []
    saved = {k: os.environ.get(k) for k in WORKER_ENV}
    os.environ.update(WORKER_ENV)  # inherited by the spawned workers
    try:
        ctx = multiprocessing.get_context("spawn")
        out: dict[int, Outcome] = {}
        expected = expected_s or {}
        order = sorted(
            enumerate(cases),
            key=lambda ic: -(expected.get(ic[1].name) or math.inf),
        )
        with ctx.Pool(min(jobs, len(cases)), maxtasksperchild=1) as pool:
            for i, outcome in pool.imap_unordered(_run_indexed, order):
                out[i] = outcome
                if on_done is not None:
                    on_done(outcome)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return [out[i] for i in range(len(cases))]


# ------------------------------------------------------------- comparison
@dataclass(frozen=True)
class Row:
    """One line of the regression table.

    Attributes:
        case: Case name.
        metric: Metric name, or "status", "success", "state_sha256", "run".
        baseline: Baseline value (None: none recorded / NaN).
        value: This run's value (None: missing / NaN).
        tolerance: Allowed |value - baseline|; None for exact or informative rows.
        passed: Whether the row passes.
        note: Why it failed, or what it tells.
    """

    case: str
    metric: str
    baseline: float | str | bool | None
    value: float | str | bool | None
    tolerance: float | None
    passed: bool
    note: str = ""


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value)


def compare_metric(
    case: str, metric: str, baseline: MetricBaseline, value: Any, present: bool
) -> Row:
    """Compare one metric with its baseline (NaN, stored as None, matches NaN only)."""
    b = baseline.value
    b_out = None if math.isnan(b) else b
    if not present:
        return Row(case, metric, b_out, None, None, False, "missing from the run's metrics")
    v = _number(value) if value is not None else math.nan
    if v is None:
        return Row(case, metric, b_out, str(value), None, False, "not a number")
    v_out = v if math.isfinite(v) else None
    if math.isnan(b) or math.isnan(v):
        same = math.isnan(b) and math.isnan(v)
        return Row(case, metric, b_out, v_out, None, same, "" if same else "NaN on one side")
    allowed = baseline.allowed(b)
    ok = abs(v - b) <= allowed
    note = "" if ok else f"moved by {v - b:+.4g} (allowed {allowed:.4g})"
    return Row(case, metric, b_out, v_out, allowed, ok, note)


def _exact(case: str, metric: str, baseline: str | bool, value: Any) -> Row:
    ok = value == baseline and type(value) is type(baseline)
    note = "" if ok else f"was {fmt(baseline)}, now {fmt(value)}"
    return Row(case, metric, baseline, value, None, ok, note)


def compare_case(name: str, outcome: Outcome, baseline: CaseBaseline | None) -> list[Row]:
    """Return the rows of one case."""
    if outcome.error is not None:
        return [Row(name, "run", None, None, None, False, outcome.error)]
    m = outcome.metrics
    if baseline is None:
        return [
            Row(
                name,
                "baseline",
                None,
                None,
                None,
                False,
                f"no baseline: run 'balance-sim regress --update --only {name}'",
            )
        ]
    rows = [_exact(name, "status", baseline.status, m.get("status"))]
    if baseline.success is not None:
        rows.append(
            _exact(name, "success", baseline.success, (m.get("success") or {}).get("passed"))
        )
    for metric, b in baseline.metrics.items():
        rows.append(compare_metric(name, metric, b, m.get(metric), metric in m))
    digest = m.get("state_sha256")
    if baseline.state_sha256 is not None and digest is not None:
        same = digest == baseline.state_sha256
        note = "bit-identical trajectory" if same else "trajectory differs in its last bits or more"
        rows.append(
            Row(name, "state_sha256", baseline.state_sha256[:12], digest[:12], None, True, note)
        )
    return rows


@dataclass
class Report:
    """The suite's result.

    Attributes:
        rows: The table.
        outcomes: Each case's outcome.
        jobs: Worker processes used.
        wall_s: Wall-clock time of the whole suite, s.
        updated: Whether the baselines file was rewritten.
    """

    rows: list[Row]
    outcomes: list[Outcome]
    jobs: int
    wall_s: float
    updated: bool = False

    @property
    def failures(self) -> list[Row]:
        """The rows that fail."""
        return [r for r in self.rows if not r.passed]

    @property
    def passed(self) -> bool:
        """Whether every row passes."""
        return not self.failures

    def to_json(self) -> dict[str, Any]:
        """Return regress.json's content."""
        return {
            "passed": self.passed,
            "failures": len(self.failures),
            "cases": len(self.outcomes),
            "jobs": self.jobs,
            "wall_s": self.wall_s,
            "cpu_s": sum(o.cpu_s for o in self.outcomes),
            "updated_baselines": self.updated,
            "rows": [json_ready(r.__dict__) for r in self.rows],
            "outcomes": {
                o.case: {
                    "wall_s": o.wall_s,
                    "cpu_s": o.cpu_s,
                    "error": o.error,
                    "metrics": o.metrics,
                }
                for o in self.outcomes
            },
        }

    def to_markdown(self) -> str:
        """Return regress.md: the verdict, the failures, then the whole table."""
        verdict = "PASS" if self.passed else f"FAIL ({len(self.failures)} rows)"
        lines = [
            "# Regression suite",
            "",
            f"{verdict}: {len(self.outcomes)} cases on {self.jobs} jobs in {self.wall_s:.1f} s.",
            "",
        ]
        if self.failures:
            lines += ["## Regressions", ""]
            lines += [f"- `{r.case}` {r.metric}: {r.note}" for r in self.failures]
            lines.append("")
        lines += [
            "## Table",
            "",
            "| case | metric | baseline | value | tolerance | result |",
            "|---|---|---:|---:|---:|---|",
        ]
        for r in self.rows:
            result = "pass" if r.passed else f"**FAIL** {r.note}"
            exact = r.metric in ("status", "success")
            tol = fmt(r.tolerance) if r.tolerance is not None else ("exact" if exact else "-")
            if r.metric == "state_sha256":
                tol, result = "info", r.note
            lines.append(
                f"| {r.case} | {r.metric} | {fmt(r.baseline)} | {fmt(r.value)} | {tol} | {result} |"
            )
        return "\n".join(lines) + "\n"


def fmt(value: Any) -> str:
    """Format a table cell (4 significant digits; None as NaN/"-")."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def compare(
    cases: Sequence[Case],
    outcomes: Sequence[Outcome],
    baselines: Baselines,
    stale: Iterable[str] = (),
) -> list[Row]:
    """Return the whole table: each case's rows, then baselines that no case has."""
    rows: list[Row] = []
    for case, outcome in zip(cases, outcomes, strict=True):
        rows += compare_case(case.name, outcome, baselines.cases.get(case.name))
    for name in stale:
        rows.append(
            Row(
                name,
                "baseline",
                None,
                None,
                None,
                False,
                "baseline of no scenario: remove it, or run 'balance-sim regress --update'",
            )
        )
    return rows


def stale_cases(baselines: Baselines, cases: Sequence[Case]) -> list[str]:
    """Return the baselines' case names that no discovered case has."""
    names = {c.name for c in cases}
    return sorted(n for n in baselines.cases if n not in names)


def updated_baselines(
    baselines: Baselines,
    outcomes: Sequence[Outcome],
    drop: Iterable[str] = (),
) -> Baselines:
    """Return the baselines with the values of these outcomes.

    Tolerances of existing entries are kept; metrics recorded for the first
    time get :meth:`Baselines.tolerance`. A case that failed to run keeps its
    old entry. Cases in ``drop`` (stale) are removed.
    """
    cases = {k: v for k, v in baselines.cases.items() if k not in set(drop)}
    tracked = baselines.tracked()
    for o in outcomes:
        if o.error is not None:
            continue
        old = cases.get(o.case)
        names = list(dict.fromkeys([*(old.metrics if old else {}), *tracked]))
        metrics: dict[str, MetricBaseline] = {}
        for name in names:
            if name in TIMING_METRICS or name not in o.metrics:
                continue
            value = o.metrics[name]
            number = math.nan if value is None else _number(value)
            if number is None:
                continue
            spec: ToleranceSpec = (
                old.metrics[name] if old and name in old.metrics else baselines.tolerance(name)
            )
            metrics[name] = MetricBaseline(value=number, tol=spec.tol, rel=spec.rel)
        success = (o.metrics.get("success") or {}).get("passed")
        cases[o.case] = CaseBaseline(
            status=str(o.metrics.get("status")),
            success=success if isinstance(success, bool) else None,
            state_sha256=o.metrics.get("state_sha256"),
            wall_s=round(o.wall_s, 1),
            metrics=metrics,
        )
    return Baselines(defaults=baselines.defaults, variants=baselines.variants, cases=cases)
