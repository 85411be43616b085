"""``balance-sim bench [--core] [--json]``: benchmarks measured in one run.

``--core`` (the default, and for now the only group): the centroidal QP's
build+solve per tick against daqp, quadprog and osqp on the same matrices
(:mod:`balance_sim.bench.qp`), and the exact CoM support area against
pypoman when :mod:`balance_sim.bench.csa` is present. The figures are
wall-clock medians on this machine: compare ratios, not absolute numbers,
across machines.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from typing import Any

from balance_sim.exceptions import InputError

NAME = "bench"
HELP = (
    "Benchmarks: centroidal QP build+solve per tick against daqp/quadprog/osqp on the same "
    "matrices, and the exact CoM support area (--core, the default)."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument(
        "--core",
        action="store_true",
        help="the balance core: centroidal QP and CoM support area (the default)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument(
        "--ticks",
        type=int,
        default=2000,
        help="control ticks per QP stance (default 2000)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the perturbations")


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
        if key not in skip:
            console.print(f"{key} = {_fmt(value)}")


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.1f}" if abs(value) >= 1 else f"{value:.3g}"
    return "" if value is None else str(value)


def run(args: argparse.Namespace) -> int:
    """Run the benchmarks and print their figures; return 0."""
    if args.ticks < 10:
        raise InputError(f"must be at least 10; got {args.ticks}", field="--ticks")
    from balance_sim.bench.qp import bench_qp

    figures: dict[str, Any] = bench_qp(n_ticks=args.ticks, seed=args.seed)
    figures.update(_csa())
    if args.json:
        json.dump(figures, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        _print_table(figures)
    return 0
