"""A sweep's runs and summary: each case a headless run in a worker process.

A case *survives* when the robot neither fell nor diverged and no sole slid
more than :data:`MAX_SLIP` (a run on a slippery floor can end "ok" with the
feet far away); it is *balanced* when it survives with status "ok"; it
*holds* the target when it is balanced and its mean hold force is within
:data:`HOLD_TOLERANCE` of the target. The summary gives the largest push
survived (overall and for each combination of the other parameters) and, for
each friction swept, the lowest value that still holds a target of at least
:data:`HOLD_FORCE`. A row keeps the run's first :data:`MAX_EVENTS` events other
than the hand's state-machine transitions ("push -> release (...)"): the
faults, the plant's warnings and what the controller reported (a contact
lost, an infeasible target, a sensor fault), which say why a status is not ok.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from balance_sim.batch import run_batch
from balance_sim.outputs import json_ready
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
    "hold_force_rmse_N",
    "max_sustained_force_N",
    "max_foot_slip_m",
    "max_foot_tilt_deg",
    "force_limit_N",
    "observer_tilt_error_max_deg",
    "observer_com_error_max_m",
    "duration_s",
)
#: Events kept per case.
MAX_EVENTS = 5
#: A hand's state-machine transition, "t=2.619 s: approach -> push (...)": not kept.
_TRANSITION = re.compile(r"^t=[^:]*: [\w-]+ -> [\w-]+ \(")


@dataclass
class SweepResult:
    """Every case, the summary and the sweep's throughput.

    Attributes:
        cases: One dict per case, in the order of the cases: "case", "key",
            "params", "status", "survived", "balanced", "holds",
            "target_force_N", the :data:`FIGURES`, "state_sha256", "events"
            and "wall_s" (the run's wall-clock time in its worker).
        summary: "largest_recovered_push_N" (survived), "smallest_failed_push_N",
            "largest_push_with_status_ok_N" (balanced),
            "largest_recovered_push_N_by" (per combination of the other
            parameters) and "lowest_friction_holding_60N" (per friction).
        throughput: How this invocation ran (see :func:`throughput`).
    """

    cases: list[dict[str, Any]]
    summary: dict[str, Any] = field(default_factory=dict)
    throughput: dict[str, Any] = field(default_factory=dict)


def case_key(loaded: LoadedScenario, factory: ControllerFactory | None) -> str:
    """Return a case's identity: the SHA-256 of its resolved scenario and controller factory.

    Two cases with the same key run the same simulation, so a resumed sweep
    may take a finished case's row instead of running it again.
    """
    h = hashlib.sha256(loaded.scenario.model_dump_json().encode())
    h.update(repr(type(factory).__qualname__ if factory is not None else None).encode())
    return h.hexdigest()


def _run_case(
    job: tuple[int, LoadedScenario, dict[str, Any], ControllerFactory | None, str],
) -> dict[str, Any]:
    """Run one case (in a worker process): its status and figures."""
    index, loaded, case, factory, key = job
    tic = time.perf_counter()
    result = run_scenario(loaded, log=False, progress=False, controller_factory=factory)
    wall = time.perf_counter() - tic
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
        "key": key,
        "params": case,
        "status": result.status,
        "survived": survived,
        "balanced": balanced,
        "holds": bool(holds),
        "target_force_N": target,
    }
    for name in FIGURES:
        v = m.get(name)
        out[name] = float(v) if isinstance(v, int | float) and math.isfinite(v) else None
    out["state_sha256"] = m.get("state_sha256")
    out["events"] = status_events(m.get("events", []))
    out["wall_s"] = wall
    return out


def status_events(events: Sequence[str]) -> list[str]:
    """Return a run's first :data:`MAX_EVENTS` events that are not state-machine transitions."""
    return [e for e in events if not _TRANSITION.match(e)][:MAX_EVENTS]


def run_sweep(
    spec: SweepSpec,
    *,
    jobs: int = 1,
    backend: str = "local",
    controller_factory: ControllerFactory | None = None,
    stream: Path | None = None,
) -> SweepResult:
    """Run every case over ``jobs`` workers (:func:`balance_sim.batch.run_batch`).

    The workers stay alive across cases (a local pool, or Ray actors).

    Args:
        spec: What to sweep.
        jobs: Worker processes.
        backend: "local" (a process pool) or "ray".
        controller_factory: The controller (default: the scenario's); must be
            picklable (a module-level class or function).
        stream: A JSON-lines file: each case's row is appended to it as the
            case ends, and a case whose key (:func:`case_key`) it already holds
            is not run again (a sweep stopped and started again resumes).

    Raises:
        InputError: a case the scenario refuses, before anything runs.
    """
    cases = cases_of(spec)
    loaded = [case_scenario(spec, case) for case in cases]
    keys = [case_key(sc, controller_factory) for sc in loaded]
    done = read_stream(stream) if stream is not None else {}
    rows: dict[int, dict[str, Any]] = {}
    for i, key in enumerate(keys):
        if key in done:
            rows[i] = {**done[key], "case": i, "params": cases[i]}
    todo = [i for i in range(len(cases)) if i not in rows]
    jobs_list = [(i, loaded[i], cases[i], controller_factory, keys[i]) for i in todo]
    writer = stream.open("a") if stream is not None else None
    if writer is not None and stream is not None and _torn(stream):
        writer.write("\n")  # a row cut short by a stop: the next one starts on its own line

    def finished(_: int, row: dict[str, Any]) -> None:
        if writer is not None:
            writer.write(json.dumps(json_ready(row)) + "\n")
            writer.flush()

    tic = time.perf_counter()
    try:
        new = run_batch(
            _run_case, jobs_list, jobs, on_done=finished, backend=backend, reuse_workers=True
        )
    finally:
        if writer is not None:
            writer.close()
    wall = time.perf_counter() - tic
    for row in new:
        rows[row["case"]] = row
    ordered = [rows[i] for i in range(len(cases))]
    return SweepResult(ordered, summarise(ordered), throughput(new, wall, jobs, backend))


def read_stream(path: Path) -> dict[str, dict[str, Any]]:
    """Return the rows of a sweep's JSON-lines file by case key (a torn last line is skipped)."""
    if not path.is_file():
        return {}
    rows: dict[str, dict[str, Any]] = {}
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and isinstance(row.get("key"), str):
            rows[row["key"]] = row
    return rows


def _torn(path: Path) -> bool:
    """Return whether a file is non-empty and does not end with a newline."""
    with path.open("rb") as f:
        f.seek(0, 2)
        if f.tell() == 0:
            return False
        f.seek(-1, 2)
        return f.read(1) != b"\n"


def throughput(
    rows: Sequence[dict[str, Any]], wall_s: float, jobs: int, backend: str
) -> dict[str, Any]:
    """Return the runs of this invocation per minute and how busy its workers were.

    ``worker_busy`` is the runs' summed wall-clock time in their workers over
    ``workers * wall_s``: the share of the workers' time spent running cases
    (the rest: starting workers, sending jobs, idle at the end of the batch).
    """
    n = len(rows)
    workers = max(1, min(jobs, n))
    busy = sum(float(r.get("wall_s") or 0.0) for r in rows)
    return {
        "backend": backend,
        "workers": workers,
        "runs": n,
        "wall_s": wall_s,
        "runs_per_min": 60.0 * n / wall_s if n and wall_s > 0 else None,
        "worker_busy": busy / (workers * wall_s) if n and wall_s > 0 else None,
    }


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
                key = ", ".join(f"{k}={_text(v)}" for k, v in sorted(others.items()))
                groups.setdefault(key, [])
                if r["survived"]:
                    groups[key].append(abs(r["params"]["push"]))
        if groups:
            summary["largest_recovered_push_N_by"] = {
                k: (max(v) if v else None) for k, v in groups.items()
            }
    lowest: dict[str, float | None] = {}
    for name in ("floor_friction", "wall_friction", "scene.floor_friction", "scene.wall_friction"):
        swept = [r for r in rows if name in r["params"] and r["target_force_N"] >= HOLD_FORCE]
        if swept:
            holding = [r["params"][name] for r in swept if r["holds"]]
            lowest[name] = min(holding) if holding else None
    if lowest:
        summary["lowest_friction_holding_60N"] = lowest
    return summary


def _text(value: Any) -> str:
    """Return an axis value as text: numbers in ``g`` format."""
    return f"{value:g}" if isinstance(value, float) else str(value)
