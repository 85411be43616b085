"""``balance-sim regress``: every scenario headless, compared with the committed baselines.

Runs the suite of :mod:`balance_sim.regress` (every scenario file of
scenarios/ and scenarios/faults/, each variant of the baselines file, and
the stand experiment) over ``--jobs`` processes, prints the table (case,
metric, baseline, value, tolerance, pass/fail) and writes ``DIR/regress.json``,
``DIR/regress.md`` and each case's ``DIR/cases/<case>.json`` (its metrics).

Exit codes: 0 every case matches its baseline; 1 a regression (a metric out
of tolerance, a status change, a case without baseline or that crashed);
2 bad input (an unknown ``--only`` name lists the available ones). With
``--update`` the baselines file is rewritten with this run's values (the
tolerances are kept, new metrics and cases get the defaults) and the exit
code is 0 unless a case crashed.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from balance_sim import regress
from balance_sim.commands import EXIT_FAILED, EXIT_OK
from balance_sim.exceptions import InputError
from balance_sim.outputs import check_out_dir, staged_output, write_json
from balance_sim.validation import load_toml

NAME = "regress"
HELP = (
    "Run every scenario headless in parallel and compare its metrics with "
    "scenarios/baselines.toml; exit 1 on a regression (--update rewrites the values)."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's flags."""
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        help="run only these cases (a case name, or a scenario name for all its variants)",
    )
    parser.add_argument(
        "--update",
        action="store_true",
        help="rewrite the baselines with this run's values (tolerances kept)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("runs/regress"), metavar="DIR", help="(runs/regress)"
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        metavar="J",
        help="worker processes (default: the number of cores)",
    )
    parser.add_argument(
        "--baselines",
        type=Path,
        default=regress.BASELINES_FILE,
        metavar="FILE",
        help="baselines file (default scenarios/baselines.toml)",
    )


def _progress() -> Any:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    return Progress(
        TextColumn("[bold]regress"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[last]}"),
        console=Console(file=sys.stderr),
        transient=True,
    )


_EXACT = {"status": "exact", "success": "exact"}


def print_table(report: regress.Report) -> None:
    """Print the table and the verdict."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title="regression suite")
    for col, justify in (
        ("case", "left"),
        ("metric", "left"),
        ("baseline", "right"),
        ("value", "right"),
        ("tolerance", "right"),
        ("result", "left"),
    ):
        table.add_column(col, justify=justify)  # type: ignore[arg-type]
    for r in report.rows:
        if r.metric == "state_sha256":
            tol, result = "info", f"[dim]{r.note}[/]"
        else:
            tol = regress.fmt(r.tolerance) if r.tolerance is not None else _EXACT.get(r.metric, "-")
            result = "[green]pass[/]" if r.passed else f"[bold red]FAIL[/] {r.note}"
        table.add_row(r.case, r.metric, regress.fmt(r.baseline), regress.fmt(r.value), tol, result)
    # a log (CI) is not 80 columns wide: keep the notes on one line there
    console = Console(file=sys.stdout, width=None if sys.stdout.isatty() else 160)
    console.print(table)
    n = len(report.outcomes)
    if report.passed:
        console.print(f"[green]PASS[/]: {n} cases on {report.jobs} jobs in {report.wall_s:.1f} s")
    else:
        console.print(
            f"[bold red]FAIL[/]: {len(report.failures)} rows in {n} cases "
            f"({report.jobs} jobs, {report.wall_s:.1f} s)"
        )


def write_outputs(out: Path, report: regress.Report) -> None:
    """Write regress.json, regress.md and cases/<case>.json (staged, then moved in place)."""
    with staged_output(out) as stage:
        assert stage is not None
        write_json(stage / "regress.json", report.to_json(), indent=1)
        (stage / "regress.md").write_text(report.to_markdown())
        cases = stage / "cases"
        cases.mkdir()
        for o in report.outcomes:
            name = o.case.replace(":", "-")
            write_json(cases / f"{name}.json", o.metrics)


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim regress``; return 0, 1 (regression) or 2 (bad input)."""
    check_out_dir(args.out)
    if not args.update or args.baselines.exists() or args.baselines.is_symlink():
        # missing (without --update, which creates it), a folder, not TOML, another kind
        load_toml(args.baselines, kind="baselines")
    if args.jobs < 1:
        raise InputError(f"must be at least 1, got {args.jobs}", field="--jobs")
    if sys.stderr.isatty():
        with _progress() as bar:
            task = bar.add_task("regress", total=None, last="")
            report = regress.run_suite(
                args.only,
                args.jobs,
                args.baselines,
                update=args.update,
                on_done=lambda o, n: bar.update(task, total=n, advance=1, last=o.case),
            )
    else:
        report = regress.run_suite(args.only, args.jobs, args.baselines, update=args.update)
    print_table(report)
    write_outputs(args.out, report)
    print(f"outputs: {args.out}/ (regress.json, regress.md, cases/)")
    if args.update:
        print(f"baselines rewritten: {args.baselines}")
        return EXIT_FAILED if any(o.error for o in report.outcomes) else EXIT_OK
    return EXIT_OK if report.passed else EXIT_FAILED
