"""A sweep's runs and summary: each case a headless run in its own process.

A case *survives* when the robot neither fell nor diverged and no sole slid
more than :data:`MAX_SLIP` (a run on a slippery floor can end "ok" with the
feet far away); it is *balanced* when it survives with status "ok"; it
*holds* the target when it is balanced and its mean hold force is within
:data:`HOLD_TOLERANCE` of the target. The summary gives the largest push
survived (overall and for each combination of the other parameters) and, for
each friction swept, the lowest value that still holds a target of at least
:data:`HOLD_FORCE`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from balance_sim.batch import run_batch
from balance_sim.runner import ControllerFactory, run_scenario
from balance_sim.scenario import LoadedScenario
from balance_sim.sweep.spec import SweepSpec, case_scenario, cases_of

#: Largest sole slip of a surviving case, m.
MAX_SLIP = 0.005
#: A case holds its target when its mean hold force is within this fraction of it.
HOLD_TOLERANCE = 0.05
#: The summary's friction question: the lowest friction that holds this force, N.
HOLD_FORCE = 60.0
#: Metrics kept per case.
FIGURES = (
    "hold_force_mean_N",
    "max_sustained_force_N",
    "max_foot_slip_m",
    "max_foot_tilt_deg",
    "duration_s",
)


@dataclass
class SweepResult:
    """Every case and the summary.

    Attributes:
        cases: One dict per case: "params", "status", "survived", "balanced", "holds" and
            the :data:`FIGURES`.
        summary: "largest_recovered_push_N" (survived), "smallest_failed_push_N",
            "largest_push_with_status_ok_N" (balanced),
            "largest_recovered_push_N_by" (per combination of the other
            parameters) and "lowest_friction_holding_60N" (per friction).
    """

    cases: list[dict[str, Any]]
    summary: dict[str, Any] = field(default_factory=dict)


def _run_case(
    job: tuple[int, LoadedScenario, dict[str, float], ControllerFactory | None],
) -> dict[str, Any]:
    """Run one case (in a worker process): its status and figures."""
    index, loaded, case, factory = job
    result = run_scenario(loaded, log=False, progress=False, controller_factory=factory)
    m = result.metrics
    target = loaded.scenario.force.target
    hold = m.get("hold_force_mean_N")
    slip = m.get("max_foot_slip_m")
    survived = result.status not in ("fell", "diverged") and slip is not None and slip <= MAX_SLIP
    balanced = survived and result.status == "ok"
    holds = (
        balanced
        and hold is not None
        and math.isfinite(hold)
        and abs(hold - target) <= HOLD_TOLERANCE * max(target, 1.0)
    )
    out: dict[str, Any] = {
        "case": index,
        "params": case,
        "status": result.status,
        "survived": survived,
        "balanced": balanced,
        "holds": bool(holds),
        "target_force_N": target,
    }
    for key in FIGURES:
        v = m.get(key)
        out[key] = float(v) if isinstance(v, int | float) and math.isfinite(v) else None
    out["events"] = [e for e in m.get("events", []) if "fault" in e or "plant" in e][:5]
    return out


def run_sweep(
    spec: SweepSpec, *, jobs: int = 1, controller_factory: ControllerFactory | None = None
) -> SweepResult:
    """Run every case over ``jobs`` spawned processes (:func:`balance_sim.batch.run_batch`).

    Args:
        spec: What to sweep.
        jobs: Worker processes.
        controller_factory: The controller (default: the scenario's); must be
            picklable (a module-level class or function).

    Raises:
        InputError: a case the scenario refuses, before anything runs.
    """
    cases = cases_of(spec)
    jobs_list = [
        (i, case_scenario(spec, case), case, controller_factory) for i, case in enumerate(cases)
    ]
    rows = run_batch(_run_case, jobs_list, jobs)
    return SweepResult(rows, summarise(rows))


def summarise(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Return the largest recovered push and the lowest friction holding 60 N."""
    summary: dict[str, Any] = {
        "cases": len(rows),
        "survived": sum(r["survived"] for r in rows),
        "balanced": sum(r["balanced"] for r in rows),
    }
    pushes = [r for r in rows if "push" in r["params"]]
    if pushes:
        ok = [abs(r["params"]["push"]) for r in pushes if r["survived"]]
        bad = [abs(r["params"]["push"]) for r in pushes if not r["survived"]]
        summary["largest_recovered_push_N"] = max(ok) if ok else None
        summary["smallest_failed_push_N"] = min(bad) if bad else None
        ok_status = [abs(r["params"]["push"]) for r in pushes if r["balanced"]]
        summary["largest_push_with_status_ok_N"] = max(ok_status) if ok_status else None
        groups: dict[str, list[float]] = {}
        for r in pushes:
            others = {k: v for k, v in r["params"].items() if k != "push"}
            if others:
                key = ", ".join(f"{k}={v:g}" for k, v in sorted(others.items()))
                groups.setdefault(key, [])
                if r["survived"]:
                    groups[key].append(abs(r["params"]["push"]))
        if groups:
            summary["largest_recovered_push_N_by"] = {
                k: (max(v) if v else None) for k, v in groups.items()
            }
    lowest: dict[str, float | None] = {}
    for name in ("floor_friction", "wall_friction"):
        swept = [r for r in rows if name in r["params"] and r["target_force_N"] >= HOLD_FORCE]
        if swept:
            holding = [r["params"][name] for r in swept if r["holds"]]
            lowest[name] = min(holding) if holding else None
    if lowest:
        summary["lowest_friction_holding_60N"] = lowest
    return summary
