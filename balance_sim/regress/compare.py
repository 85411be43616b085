"""The regression table: each case's metrics against its baseline, row by row."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from balance_sim.regress.baselines import (
    TIMING_METRICS,
    Baselines,
    CaseBaseline,
    MetricBaseline,
    ToleranceSpec,
)
from balance_sim.regress.cases import Case, Outcome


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


def fmt(value: Any) -> str:
    """Format a table cell (4 significant digits; None as NaN/"-")."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
