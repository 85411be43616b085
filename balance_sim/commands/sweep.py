"""``balance-sim sweep push-wall``: a robustness table over pushes, friction, mass error, force.

Each ``--param NAME=SPEC`` adds an axis (:mod:`balance_sim.sweep.spec`).
``SPEC`` is a list ``V1,V2,...`` (a grid over every combination) or, with
``--samples N``, a range ``LO:HI`` sampled uniformly, seeded by ``--seed``.
The runs go over ``--jobs`` processes. Outputs, in ``--out`` (written to a
temporary folder and moved into place at the end): ``sweep.json``,
``sweep.md`` and ``sweep.png`` (:mod:`balance_sim.sweep.report`).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from balance_sim import sweep
from balance_sim.commands import EXIT_OK
from balance_sim.exceptions import InputError
from balance_sim.outputs import check_out_dir
from balance_sim.scenario import find_scenario

NAME = "sweep"
HELP = (
    "Robustness table: push-wall over a grid or seeded sample of push, friction, mass error "
    "and force, in parallel; writes sweep.json, sweep.md and sweep.png."
)

EXPERIMENTS = ("push-wall",)


def parse_param(text: str, sampled: bool) -> tuple[str, list[float] | tuple[float, float]]:
    """Parse ``NAME=V1,V2`` or ``NAME=LO:HI``.

    Raises:
        InputError: naming ``--param`` and what is allowed.
    """
    allowed = ", ".join(
        f"{n} ({p.doc}{', ' + p.unit if p.unit else ''})" for n, p in sweep.PARAMS.items()
    )
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or name not in sweep.PARAMS:
        raise InputError(
            f"expected NAME=V1,V2,... (or NAME=LO:HI with --samples), got '{text}'; "
            f"NAME is one of: {allowed}",
            field="--param",
        )
    p = sweep.PARAMS[name]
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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the sweep's arguments."""
    parser.add_argument("experiment", choices=EXPERIMENTS, help="what to sweep")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=V1,V2",
        help="an axis: " + ", ".join(sweep.PARAMS) + " (LO:HI with --samples)",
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
    axes: dict[str, list[float] | tuple[float, float]] = {}
    for text in args.param:
        name, axis = parse_param(text, sampled=args.samples is not None)
        if name in axes:
            raise InputError(f"'{name}' is given twice", field="--param")
        axes[name] = axis
    return sweep.SweepSpec(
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
    check_out_dir(out)
    result = sweep.run_sweep(spec, jobs=jobs)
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
            console.print(f"{key}: {value}")
    console.print(f"outputs: {out}/ (sweep.json, sweep.md, sweep.png)")
    return EXIT_OK
