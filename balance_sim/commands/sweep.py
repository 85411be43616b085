"""``balance-sim sweep push-wall``: robustness over pushes, friction, mass error, force, noise.

Each ``--param NAME=SPEC`` adds an axis (:mod:`balance_sim.sweep.spec`):
NAME is one of the sweep's parameters or any scenario field by its dotted
key (``scene.wall_distance``). ``SPEC`` is a list ``V1,V2,...`` (a grid over
every combination) or, with ``--samples N``, a range ``LO:HI`` sampled
uniformly, seeded by ``--seed``. ``--set KEY=VALUE`` overrides a field in
every case. The runs go over ``--jobs`` workers that stay alive across runs:
a local process pool, or Ray actors with ``--backend ray``. Each case's row
is appended to ``--out``/cases.jsonl as it ends; started again with the same
``--out``, a sweep skips the cases that file holds (``--fresh``: run them
all). At the end: ``sweep.json``, ``sweep.md`` and ``sweep.png``
(:mod:`balance_sim.sweep.report`), and the throughput (runs per minute).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Any

from balance_sim import sweep
from balance_sim.batch import BACKENDS
from balance_sim.commands import EXIT_OK
from balance_sim.exceptions import InputError
from balance_sim.outputs import MARKER, check_out_dir
from balance_sim.scenario import find_scenario

NAME = "sweep"
HELP = (
    "Robustness table: push-wall over a grid or seeded sample of push, friction, mass error, "
    "force and sensor noise, in parallel; writes sweep.json, sweep.md and sweep.png."
)

EXPERIMENTS = ("push-wall",)
#: The sweep's stream of finished cases, in its --out folder.
STREAM = "cases.jsonl"


def scalar(text: str) -> Any:
    """Return a command-line value as TOML would read it: int, float, bool or string."""
    s = text.strip()
    if s in ("true", "false"):
        return s == "true"
    for kind in (int, float):
        try:
            return kind(s)
        except ValueError:
            pass
    return s.strip("'\"")


def parse_set(text: str) -> tuple[str, Any]:
    """Parse ``--set KEY=VALUE`` (a dotted scenario key; validated with the file).

    Raises:
        InputError: naming ``--set``.
    """
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key or not value.strip():
        raise InputError(
            f"expected KEY=VALUE with a dotted scenario key (scene.wall_friction=0.5), "
            f"got '{text}'",
            field="--set",
        )
    return key, scalar(value)


def parse_param(text: str, sampled: bool) -> tuple[str, list[Any] | tuple[float, float]]:
    """Parse ``NAME=V1,V2`` or ``NAME=LO:HI``; NAME a sweep parameter or a dotted key.

    Raises:
        InputError: naming ``--param`` and what is allowed.
    """
    allowed = ", ".join(
        f"{n} ({p.doc}{', ' + p.unit if p.unit else ''})" for n, p in sweep.PARAMS.items()
    )
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not (name in sweep.PARAMS or "." in name):
        raise InputError(
            f"expected NAME=V1,V2,... (or NAME=LO:HI with --samples), got '{text}'; "
            f"NAME is one of: {allowed}, or a scenario field's dotted key "
            "(scene.wall_distance)",
            field="--param",
        )
    where = f"--param {name}"
    if name not in sweep.PARAMS:
        return name, _field_axis(spec, sampled, where)
    p = sweep.PARAMS[name]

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


def _field_axis(spec: str, sampled: bool, where: str) -> list[Any] | tuple[float, float]:
    """Parse a dotted key's values (the scenario validates them, case by case)."""
    if ":" in spec:
        if not sampled:
            raise InputError(
                f"a range '{spec}' needs --samples N; give a list V1,V2,... for a grid",
                field=where,
            )
        parts = [scalar(p) for p in spec.split(":")]
        if len(parts) != 2 or not all(isinstance(p, int | float) for p in parts):
            raise InputError(f"a range is LO:HI with two numbers, got '{spec}'", field=where)
        lo, hi = float(parts[0]), float(parts[1])
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise InputError(f"the range {lo}:{hi} is not LO <= HI", field=where)
        return (lo, hi)
    values = [scalar(s) for s in spec.split(",") if s.strip()]
    if not values:
        raise InputError("no values: give V1,V2,...", field=where)
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the sweep's arguments."""
    parser.add_argument("experiment", choices=EXPERIMENTS, help="what to sweep")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=V1,V2",
        help="an axis: " + ", ".join(sweep.PARAMS) + " or a scenario field's dotted key "
        "(LO:HI with --samples)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field in every case (dotted key, repeatable)",
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local: a process pool; ray: Ray actors (RAY_ADDRESS, or a local cluster)",
    )
    parser.add_argument(
        "--fresh", action="store_true", help="run every case again (ignore --out/cases.jsonl)"
    )
    parser.add_argument("--samples", type=int, metavar="N", help="N seeded random cases")
    parser.add_argument("--seed", type=int, default=0, metavar="K", help="seed (default 0)")
    parser.add_argument("--jobs", type=int, metavar="J", help="workers (default: the CPU count)")
    parser.add_argument("--out", type=Path, metavar="DIR", help="default runs/sweep-push-wall")
    parser.add_argument("--duration", type=float, metavar="S", help="override each run's duration")
    parser.add_argument("--push-time", type=float, metavar="S", help="push start (mid-hold)")
    parser.add_argument(
        "--scenario", default="push_wall", metavar="FILE", help="base scenario (push_wall)"
    )


def spec_from_args(args: argparse.Namespace) -> sweep.SweepSpec:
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
            + ", ".join(sweep.PARAMS),
            field="--param",
        )
    axes: dict[str, list[Any] | tuple[float, float]] = {}
    for text in args.param:
        name, axis = parse_param(text, sampled=args.samples is not None)
        if name in axes:
            raise InputError(f"'{name}' is given twice", field="--param")
        axes[name] = axis
    overrides: dict[str, Any] = {}
    for text in args.set:
        key, value = parse_set(text)
        overrides[key] = value
    return sweep.SweepSpec(
        scenario=find_scenario(args.scenario),
        axes=axes,
        samples=args.samples,
        seed=args.seed,
        duration=args.duration,
        push_time=args.push_time,
        overrides=overrides,
    )


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim sweep``."""
    spec = spec_from_args(args)
    out = args.out if args.out is not None else Path("runs") / f"sweep-{args.experiment}"
    jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
    check_out_dir(out)
    for case in sweep.cases_of(spec):  # every case valid before anything is written
        sweep.case_scenario(spec, case)
    out.mkdir(parents=True, exist_ok=True)
    # marked as balance-sim's: a sweep started again with this --out resumes from its stream
    (out / MARKER).write_text("written by balance-sim sweep; it may write into this folder again\n")
    stream = out / STREAM
    if args.fresh:
        stream.unlink(missing_ok=True)
    result = sweep.run_sweep(spec, jobs=jobs, backend=args.backend, stream=stream)
    sweep.write_outputs(out, spec, result)
    from rich.console import Console

    console = Console(file=sys.stdout)
    n = len(result.cases)
    console.print(
        f"{result.summary['survived']}/{n} cases survived, {result.summary['balanced']}/{n} "
        "balanced with status ok"
    )
    for key, value in result.summary.items():
        if key not in ("cases", "survived", "balanced"):
            console.print(f"{key}: {value}", markup=False)
    t = result.throughput
    resumed = n - t["runs"]
    console.print(
        f"{t['runs']} runs on {t['workers']} {t['backend']} workers in {t['wall_s']:.1f} s"
        + (f": {t['runs_per_min']:.1f} runs/min" if t["runs_per_min"] else "")
        + (f" ({resumed} cases done before, from {STREAM})" if resumed else "")
    )
    console.print(f"outputs: {out}/ (sweep.json, sweep.md, sweep.png, {STREAM})")
    return EXIT_OK
