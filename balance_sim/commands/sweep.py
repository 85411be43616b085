"""``balance-sim sweep push-wall``: a robustness table over pushes, friction, mass error, force.

Each ``--param NAME=SPEC`` adds an axis. ``SPEC`` is a list ``V1,V2,...``
(a grid over every combination) or, with ``--samples N``, a range ``LO:HI``
sampled uniformly (a list is then sampled from its values), seeded by
``--seed``. The parameters (what they change in scenarios/push_wall.toml):

- ``push``: N, a push on the torso along -x (backwards, adding to the wall's
  reaction; negative: forwards) for ``push_duration`` s, at ``--push-time``
  (default: the middle of the hold);
- ``push_duration``: s (default 0.2);
- ``wall_friction`` / ``floor_friction``: MuJoCo's coefficient of the wall /
  floor (the controller's assumed contact friction is left as the file says);
- ``mass_error``: the plant's links are off by a seeded +/- fraction
  (a ``mass-error`` fault with that scale, seed ``--seed``);
- ``mass_seed``: the seed of that draw instead (whole numbers), to sweep draws;
- ``force``: the hand's normal-force target, N.

The runs go over ``--jobs`` processes (spawned, so safe everywhere). A case
*survives* when the robot neither fell nor diverged and no sole slid more
than 5 mm (a run on a slippery floor can end "ok" with the feet 0.4 m away);
it is *balanced* when it survives with status "ok"; it *holds* the target
when it is balanced and its mean hold force is within 5 % of the target. Outputs, in
``--out`` (written to a temporary folder and moved into place at the end):
``sweep.json`` (every case, its status and figures, and the summary),
``sweep.md`` (the same as a table) and ``sweep.png`` (balanced cases over the
first two parameters). The summary gives the largest push survived (overall
and for each combination of the other parameters) and, for each friction
swept, the lowest value that still holds a target >= 60 N.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import multiprocessing
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from balance_sim.exceptions import InputError
from balance_sim.scenario import (
    LoadedScenario,
    find_scenario,
    load_scenario,
    read_scenario_tables,
)

NAME = "sweep"
HELP = (
    "Robustness table: push-wall over a grid or seeded sample of push, friction, mass error "
    "and force, in parallel; writes sweep.json, sweep.md and sweep.png."
)

EXPERIMENTS = ("push-wall",)


@dataclass(frozen=True)
class Param:
    """A sweepable parameter: unit, allowed range, meaning."""

    unit: str
    lo: float
    hi: float
    doc: str


PARAMS: dict[str, Param] = {
    "push": Param("N", -1000.0, 1000.0, "push on the torso along -x"),
    "push_duration": Param("s", 1e-3, 5.0, "duration of the push"),
    "wall_friction": Param("", 0.0, 5.0, "wall friction coefficient"),
    "floor_friction": Param("", 0.0, 5.0, "floor friction coefficient"),
    "mass_error": Param("", 0.0, 0.9, "+/- fraction of each link's mass"),
    "mass_seed": Param("", 0.0, 2.0**31, "seed of the mass-error draw (default --seed)"),
    "force": Param("N", 0.0, 1000.0, "hand normal-force target"),
}

#: Default push duration, s (issue 7's 40 N, 0.2 s push).
PUSH_DURATION = 0.2
#: Largest sole slip of a balanced case, m (issue 4's acceptance: 5 mm).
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
class SweepSpec:
    """What to sweep.

    Attributes:
        scenario: The base scenario file.
        axes: Parameter name -> its values (grid) or (lo, hi) range (sample).
        samples: Number of random cases; None for the full grid.
        seed: Seed of the sample and of the mass-error draws.
        duration: Override of the scenario's duration, s.
        push_time: When the push starts, s; None: the middle of the hold.
    """

    scenario: Path
    axes: dict[str, list[float] | tuple[float, float]]
    samples: int | None = None
    seed: int = 0
    duration: float | None = None
    push_time: float | None = None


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


# ------------------------------------------------------------------ parsing
def parse_param(text: str, sampled: bool) -> tuple[str, list[float] | tuple[float, float]]:
    """Parse ``NAME=V1,V2`` or ``NAME=LO:HI``.

    Raises:
        InputError: naming ``--param`` and what is allowed.
    """
    allowed = ", ".join(
        f"{n} ({p.doc}{', ' + p.unit if p.unit else ''})" for n, p in PARAMS.items()
    )
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or name not in PARAMS:
        raise InputError(
            f"expected NAME=V1,V2,... (or NAME=LO:HI with --samples), got '{text}'; "
            f"NAME is one of: {allowed}",
            field="--param",
        )
    p = PARAMS[name]
    where = f"--param {name}"

    def number(s: str) -> float:
        try:
            v = float(s)
        except ValueError:
            raise InputError(f"'{s}' is not a number", field=where) from None
        if not (math.isfinite(v) and p.lo <= v <= p.hi):
            raise InputError(
                f"{v} is out of range: allowed [{p.lo:g}, {p.hi:g}] {p.unit}".rstrip(), field=where
            )
        return v

    if ":" in spec:
        if not sampled:
            raise InputError(
                f"a range '{spec}' needs --samples N; give a list V1,V2,... for a grid",
                field=where,
            )
        parts = spec.split(":")
        if len(parts) != 2:
            raise InputError(f"a range is LO:HI, got '{spec}'", field=where)
        lo, hi = number(parts[0]), number(parts[1])
        if lo > hi:
            raise InputError(f"the range {lo}:{hi} is reversed (LO <= HI)", field=where)
        return name, (lo, hi)
    values = [number(s) for s in spec.split(",") if s.strip()]
    if not values:
        raise InputError("no values: give V1,V2,...", field=where)
    return name, values


def cases_of(spec: SweepSpec) -> list[dict[str, float]]:
    """Return the cases (parameter name -> value): the grid, or the seeded sample."""
    names = list(spec.axes)
    if spec.samples is None:
        grids = [spec.axes[n] for n in names]
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*grids)]
    rng = np.random.default_rng(spec.seed)
    out = []
    for _ in range(spec.samples):
        case = {}
        for n in names:
            axis = spec.axes[n]
            if isinstance(axis, tuple):
                case[n] = float(rng.uniform(axis[0], axis[1]))
            else:
                case[n] = float(axis[int(rng.integers(len(axis)))])
        out.append(case)
    return out


def case_scenario(spec: SweepSpec, case: dict[str, float]) -> LoadedScenario:
    """Return the validated scenario of one case.

    Raises:
        InputError: a case the scenario refuses (e.g. a push after the end).
    """
    raw = read_scenario_tables(spec.scenario)
    faults = list(raw.get("fault", []))
    overrides: dict[str, Any] = {}
    if spec.duration is not None:
        overrides["duration"] = spec.duration
    if "force" in case:
        overrides["force.target"] = case["force"]
    for name in ("wall_friction", "floor_friction"):
        if name in case:
            overrides[f"scene.{name}"] = case[name]
    if case.get("mass_error", 0.0) > 0.0:
        seed = case.get("mass_seed", spec.seed)
        if seed != int(seed):
            raise InputError(f"must be whole numbers, got {seed}", field="--param mass_seed")
        faults.append({"kind": "mass-error", "scale": case["mass_error"], "seed": int(seed)})
    if case.get("push", 0.0) != 0.0:
        if spec.push_time is not None:
            t_push = spec.push_time
        else:
            f = raw.get("force", {})
            from balance_sim.scenario import ForceProfile

            prof = ForceProfile.model_validate(f) if isinstance(f, dict) else ForceProfile()
            t_push = prof.approach + prof.ramp_up + 0.5 * prof.hold
        faults.append(
            {
                "time": t_push,
                "kind": "push",
                "force": [-case["push"], 0.0, 0.0],
                "duration": case.get("push_duration", PUSH_DURATION),
                "body": "torso",
            }
        )
    if faults:
        overrides["fault"] = faults
    return load_scenario(spec.scenario, overrides)


# ------------------------------------------------------------------ running
ControllerFactory = Callable[..., Any]


def _run_case(job: tuple[int, LoadedScenario, dict[str, float], Any]) -> dict[str, Any]:
    """Run one case (in a worker process): its status and figures."""
    index, loaded, case, factory = job
    from balance_sim.runner import run_scenario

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
    """Run every case (``jobs`` processes; 1: in this process) and summarise.

    Args:
        spec: What to sweep.
        jobs: Worker processes (spawned).
        controller_factory: The controller (default: the scenario's); must be
            picklable when ``jobs > 1``.

    Raises:
        InputError: a case the scenario refuses, before anything runs.
    """
    cases = cases_of(spec)
    jobs_list = [
        (i, case_scenario(spec, case), case, controller_factory) for i, case in enumerate(cases)
    ]
    if jobs <= 1 or len(jobs_list) == 1:
        rows = [_run_case(j) for j in jobs_list]
    else:
        # An executor, not a Pool: a worker that dies (e.g. cannot unpickle its
        # job) raises BrokenProcessPool here instead of hanging the sweep.
        ctx = multiprocessing.get_context("spawn")
        workers = min(jobs, len(jobs_list))
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            rows = list(pool.map(_run_case, jobs_list))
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


# ------------------------------------------------------------------ outputs
def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write_markdown(path: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Write the table of cases and the summary."""
    names = list(spec.axes)
    head = [*(f"{n} ({PARAMS[n].unit})" if PARAMS[n].unit else n for n in names)]
    head += ["status", "survived", "holds", "hold force (N)", "max slip (m)", "max tilt (deg)"]
    lines = [
        f"# Sweep of {spec.scenario.name}",
        "",
        f"{len(result.cases)} cases ({'grid' if spec.samples is None else 'seeded sample'}, "
        f"seed {spec.seed}); survived = not fell/diverged and sole slip <= "
        f"{MAX_SLIP * 1e3:g} mm; holds = survived, status ok and hold force within "
        f"{HOLD_TOLERANCE:.0%} of the target.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for r in result.cases:
        cells = [_fmt(r["params"][n]) for n in names]
        cells += [
            r["status"],
            _fmt(r["survived"]),
            _fmt(r["holds"]),
            _fmt(r["hold_force_mean_N"]),
            _fmt(r["max_foot_slip_m"]),
            _fmt(r["max_foot_tilt_deg"]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## Summary", ""]
    for key, value in result.summary.items():
        lines.append(f"- {key}: {_fmt(value) if not isinstance(value, dict) else value}")
    path.write_text("\n".join(lines) + "\n")


def write_plot(path: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Plot the balanced share of the cases over the first one or two parameters."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = list(spec.axes)
    fig = Figure(figsize=(6.4, 4.8))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x_name = names[0]
    y_name = names[1] if len(names) > 1 else None
    groups: dict[tuple[float, float], list[float]] = {}
    for r in result.cases:
        x = r["params"][x_name]
        y = r["params"][y_name] if y_name else 0.0
        score = 1.0 if r["holds"] else 0.5 if r["survived"] else 0.0
        groups.setdefault((x, y), []).append(score)
    xs = np.array([k[0] for k in groups])
    ys = np.array([k[1] for k in groups])
    share = np.array([np.mean(v) for v in groups.values()])
    sc = ax.scatter(xs, ys, c=share, cmap="RdYlGn", vmin=0.0, vmax=1.0, s=120, edgecolors="k")
    fig.colorbar(sc, ax=ax, label="1: holds the target, 0.5: survives, 0: falls or slides")
    ax.set_xlabel(f"{x_name} ({PARAMS[x_name].unit})" if PARAMS[x_name].unit else x_name)
    if y_name:
        ax.set_ylabel(f"{y_name} ({PARAMS[y_name].unit})" if PARAMS[y_name].unit else y_name)
    else:
        ax.set_yticks([])
    ax.set_title(f"where the robot stays balanced: {spec.scenario.stem}")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def write_outputs(out: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Write sweep.json, sweep.md and sweep.png into ``out`` (all or nothing)."""
    from balance_sim.outputs import staged_output

    with staged_output(out) as stage:
        assert stage is not None
        doc = {
            "experiment": "push-wall",
            "scenario": str(spec.scenario),
            "mode": "grid" if spec.samples is None else "sample",
            "samples": spec.samples,
            "seed": spec.seed,
            "duration_s": spec.duration,
            "axes": {k: list(v) for k, v in spec.axes.items()},
            "summary": result.summary,
            "cases": result.cases,
        }
        (stage / "sweep.json").write_text(json.dumps(doc, indent=2) + "\n")
        write_markdown(stage / "sweep.md", spec, result)
        write_plot(stage / "sweep.png", spec, result)


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the sweep's arguments."""
    parser.add_argument("experiment", choices=EXPERIMENTS, help="what to sweep")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=V1,V2",
        help="an axis: " + ", ".join(PARAMS) + " (LO:HI with --samples)",
    )
    parser.add_argument("--samples", type=int, metavar="N", help="N seeded random cases")
    parser.add_argument("--seed", type=int, default=0, metavar="K", help="seed (default 0)")
    parser.add_argument(
        "--jobs", type=int, metavar="J", help="worker processes (default: the CPU count)"
    )
    parser.add_argument("--out", type=Path, metavar="DIR", help="default runs/sweep-push-wall")
    parser.add_argument("--duration", type=float, metavar="S", help="override each run's duration")
    parser.add_argument("--push-time", type=float, metavar="S", help="push start (mid-hold)")
    parser.add_argument(
        "--scenario", default="push_wall", metavar="FILE", help="base scenario (push_wall)"
    )


def spec_from_args(args: argparse.Namespace) -> SweepSpec:
    """Validate the flags into a :class:`SweepSpec`.

    Raises:
        InputError: naming the flag and what is allowed.
    """
    if args.samples is not None and args.samples < 1:
        raise InputError(
            f"must be a positive number of cases, got {args.samples}", field="--samples"
        )
    if args.seed < 0:
        raise InputError(f"must be >= 0, got {args.seed}", field="--seed")
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"must be >= 1 process, got {args.jobs}", field="--jobs")
    for flag, value in (("--duration", args.duration), ("--push-time", args.push_time)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"must be a positive number of seconds, got {value}", field=flag)
    if not args.param:
        raise InputError(
            "give at least one axis, e.g. --param push=0,40,80; NAME is one of: "
            + ", ".join(PARAMS),
            field="--param",
        )
    axes: dict[str, list[float] | tuple[float, float]] = {}
    for text in args.param:
        name, axis = parse_param(text, sampled=args.samples is not None)
        if name in axes:
            raise InputError(f"'{name}' is given twice", field="--param")
        axes[name] = axis
    return SweepSpec(
        scenario=find_scenario(args.scenario),
        axes=axes,
        samples=args.samples,
        seed=args.seed,
        duration=args.duration,
        push_time=args.push_time,
    )


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim sweep``."""
    spec = spec_from_args(args)
    out = args.out if args.out is not None else Path("runs") / f"sweep-{args.experiment}"
    jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
    result = run_sweep(spec, jobs=jobs)
    write_outputs(out, spec, result)
    from rich.console import Console

    console = Console(file=sys.stdout)
    n = len(result.cases)
    console.print(
        f"{result.summary['survived']}/{n} cases survived, {result.summary['balanced']}/{n} "
        "balanced with status ok"
    )
    for key, value in result.summary.items():
        if key not in ("cases", "survived", "balanced"):
            console.print(f"{key}: {value}")
    console.print(f"outputs: {out}/ (sweep.json, sweep.md, sweep.png)")
    return 0
