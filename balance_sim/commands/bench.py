"""``balance-sim bench [--core] [--json] [--profile] [--set KEY=VALUE ...]``: benchmarks in one run.

Without ``--core``: everything, in one run: the closed loop
(:mod:`balance_sim.bench.closed_loop`: the controller's tick times, the loop
and the physics alone per simulated second and their ratio, the real-time
factor, and the loop's tick split into the physics, the controller and the
runner's bookkeeping as timed in the loop) and then the balance core, with
the targets and whether they are met. ``--core``: only the balance core: the centroidal QP's
build+solve per tick against daqp, quadprog and osqp on the same matrices
(:mod:`balance_sim.bench.qp`), and the exact CoM support area against
pypoman when :mod:`balance_sim.bench.csa` is present. ``--profile`` adds a
cProfile of the controller's tick (where its time goes, per function).
``--set`` changes the closed loop's scenario fields (e.g.
``robot.sensors.kind=ideal``), as ``balance-sim run`` does. The
figures are wall-clock medians on this machine: compare ratios, not absolute
numbers, across machines.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from typing import Any

from balance_sim.commands import EXIT_OK
from balance_sim.commands.run import add_set_argument
from balance_sim.exceptions import InputError
from balance_sim.outputs import json_ready
from balance_sim.overrides import parse_set

NAME = "bench"
HELP = (
    "Benchmarks: the closed loop (controller tick, loop vs physics alone) and the balance "
    "core (--core only: centroidal QP against daqp/quadprog/osqp, exact CoM support area)."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument(
        "--core",
        action="store_true",
        help="only the balance core: centroidal QP and CoM support area",
    )
    parser.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="simulated time of the closed-loop run, s (default: the whole push-wall scenario)",
    )
    parser.add_argument(
        "--profile",
        action="store_true",
        help="also profile the controller's tick (cProfile) and print where the time goes",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument(
        "--ticks",
        type=int,
        default=2000,
        help="control ticks per QP stance (default 2000)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the perturbations")
    add_set_argument(parser)


def _csa() -> dict[str, Any]:
    try:
        module = importlib.import_module("balance_sim.bench.csa")
    except ModuleNotFoundError as exc:
        if exc.name != "balance_sim.bench.csa":
            raise
        return {}
    result: dict[str, Any] = module.bench_csa()
    return result


def _print_table(figures: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    table = Table(title="centroidal QP: median us per tick (ours: build+solve; others: solve)")
    table.add_column("stance")
    table.add_column("n x rows", justify="right")
    table.add_column("ours", justify="right")
    table.add_column("build", justify="right")
    table.add_column("solve", justify="right")
    alts = list(next(iter(figures["qp"].values()))["alternatives_solve_us"])
    for a in alts:
        table.add_column(a, justify="right")
    table.add_column("ratio", justify="right")
    for name, f in figures["qp"].items():
        table.add_row(
            name,
            f"{f['variables']} x {f['inequality_rows']}",
            f"{f['ours_build_solve_us']:.1f}",
            f"{f['ours_build_us']:.1f}",
            f"{f['ours_solve_us']:.1f}",
            *(f"{f['alternatives_solve_us'][a]:.1f}" for a in alts),
            f"{f['ratio_vs_best_alternative']:.2f}",
        )
    console.print(table)
    console.print(f"qp_ratio_vs_best_alternative = {figures['qp_ratio_vs_best_alternative']:.2f}")
    csa = figures.get("csa")
    if isinstance(csa, dict) and csa:
        t2 = Table(title="exact CoM support area: median us (pypoman's Bretl projection)")
        present = {k for f in csa.values() if isinstance(f, dict) for k in f}
        preferred = ("exact_us", "pypoman_us", "speedup", "vertices", "pypoman_hausdorff_mm")
        keys = [k for k in preferred if k in present]
        t2.add_column("stance")
        for k in keys:
            t2.add_column(k, justify="right")
        for name, f in csa.items():
            if isinstance(f, dict):
                t2.add_row(name, *(_fmt(f.get(k)) for k in keys))
        console.print(t2)
    skip = ("qp", "qp_ratio_vs_best_alternative", "csa")
    for key, value in figures.items():
        if key not in skip:  # plain text: rich would read "[bench]" as markup
            console.print(f"{key} = {_fmt(value)}", markup=False)


def _fmt(value: object) -> str:
    """Return a figure as table text: None (not measured) as "not measured"."""
    if isinstance(value, float):
        return f"{value:.1f}" if abs(value) >= 1 else f"{value:.3g}"
    return "not measured" if value is None else str(value)


def _core(args: argparse.Namespace) -> dict[str, Any]:
    from balance_sim.bench.qp import bench_qp

    figures: dict[str, Any] = bench_qp(n_ticks=args.ticks, seed=args.seed)
    figures.update(_csa())
    return figures


#: The headline figures of the full benchmark, in order.
HEADLINE = (
    "tick_us_median",
    "tick_us_p99",
    "physics_only_s_per_sim_s",
    "closed_loop_s_per_sim_s",
    "closed_loop_vs_physics_ratio",
    "closed_loop_vs_physics_ratio_cpu",
    "physics_in_loop_us_per_tick",
    "runner_bookkeeping_us_per_tick",
    "realtime_factor",
    "qp_ratio_vs_best_alternative",
    "csa_speedup_vs_pypoman",
)


def _everything(args: argparse.Namespace) -> dict[str, Any]:
    from balance_sim.bench import closed_loop

    overrides = parse_set(args.set_fields)
    loop = closed_loop.bench_closed_loop(duration=args.duration, overrides=overrides)
    core = _core(args)
    merged = {**loop, **core}
    figures: dict[str, Any] = {k: merged.get(k) for k in HEADLINE}
    figures["targets"] = closed_loop.check_targets(figures)
    figures["closed_loop"] = loop
    figures["core"] = core
    if args.profile:
        figures["profile"] = closed_loop.profile_tick(duration=args.duration, overrides=overrides)
    return figures


def _print_everything(figures: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    _print_table(figures["core"])
    loop = figures["closed_loop"]
    t = Table(
        title=f"closed loop: {loop['scenario']} / {loop['controller']}, {loop['sim_s']:.1f} s"
    )
    t.add_column("figure")
    t.add_column("value", justify="right")
    for key, value in loop.items():
        if key not in ("scenario", "controller", "sim_s"):
            t.add_row(key, _fmt(value))
    console.print(t)
    t = Table(title="targets")
    for col in ("figure", "value", "bound", "met"):
        t.add_column(col)
    for name, entry in figures["targets"].items():
        met = {True: "[green]yes[/]", False: "[red]no[/]", None: "not measured"}[entry["met"]]
        t.add_row(name, _fmt(entry["value"]), entry["bound"], met)
    console.print(t)
    profile = figures.get("profile")
    if profile:
        t = Table(
            title=f"profile of the tick (cProfile, {profile['profiled_tick_us']:.0f} us/tick)"
        )
        for col in ("function", "calls/tick", "self us/tick", "cum us/tick"):
            t.add_column(col, justify="left" if col == "function" else "right")
        for row in profile["functions"]:
            t.add_row(
                row["function"],
                f"{row['calls_per_tick']:.1f}",
                f"{row['self_us_per_tick']:.1f}",
                f"{row['cum_us_per_tick']:.1f}",
            )
        console.print(t)


def run(args: argparse.Namespace) -> int:
    """Run the benchmarks and print their figures; return 0."""
    if args.ticks < 10:
        raise InputError(f"must be at least 10; got {args.ticks}", field="--ticks")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise InputError(
            f"must be a positive number of seconds, got {args.duration}", field="--duration"
        )
    if args.core and args.set_fields:
        raise InputError(
            "sets the closed loop's scenario fields; --core runs the balance core only",
            field="--set",
        )
    if not args.core:
        everything = _everything(args)
        if args.json:
            json.dump(json_ready(everything), sys.stdout, indent=1)
            sys.stdout.write("\n")
        else:
            _print_everything(everything)
        return EXIT_OK
    figures = _core(args)
    if args.json:
        json.dump(json_ready(figures), sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        _print_table(figures)
    return EXIT_OK
