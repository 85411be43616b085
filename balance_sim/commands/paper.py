"""``balance-sim paper``: run the paper's experiments and write paper.md.

The three runs of :data:`balance_sim.paper_report.PAPER_RUNS` (the push with
the centroidal QP, the fixed-CoM baseline, the wiping) go to ``DIR/<name>/``
with their plots and recordings; ``DIR/paper.md`` holds, for each claim of
the paper, the paper's value, statics' prediction, ours and the verdict
(:mod:`balance_sim.paper_report`). DIR is replaced whole only when every run
ended, so nothing is half-written.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path
from typing import Any

from balance_sim.batch import run_batch
from balance_sim.commands import EXIT_FAILED, EXIT_OK
from balance_sim.commands.run import add_set_argument, common_overrides
from balance_sim.outputs import check_out_dir, staged_output
from balance_sim.overrides import Override
from balance_sim.paper_report import PAPER_RUNS, Verdict, paper_claims, render_markdown
from balance_sim.robot.robots import ROBOT_NAMES
from balance_sim.scenario import LoadedScenario, find_scenario, load_scenario, shipped_scenarios

NAME = "paper"
HELP = "Run the paper's experiments; write paper.md: each claim, statics, ours, the verdict."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add paper's arguments."""
    parser.add_argument(
        "--out", type=Path, default=Path("runs/paper"), metavar="DIR", help="(runs/paper)"
    )
    parser.add_argument(
        "--robot",
        choices=ROBOT_NAMES,
        help="the robot (default: the scenarios'); its shipped versions of the "
        "experiments (e.g. push_wall_g1) when there are",
    )
    parser.add_argument("--jobs", type=int, default=1, metavar="N", help="runs at once (1)")
    parser.add_argument("--duration", type=float, metavar="S", help="override every duration, s")
    parser.add_argument("--seed", type=int, metavar="K", help="override every seed")
    parser.add_argument("--no-log", action="store_true", help="do not write the runs' run.rrd")
    parser.add_argument(
        "--check", action="store_true", help="exit 1 unless every claim is reproduced"
    )
    add_set_argument(parser)


def _scenario_name(base: str, robot: str | None) -> str:
    variant = f"{base}_{robot}"
    return variant if robot is not None and variant in set(shipped_scenarios()) else base


def load_runs(args: argparse.Namespace) -> dict[str, LoadedScenario]:
    """Load and validate the three scenarios (before anything runs)."""
    common = common_overrides(args)
    loaded = {}
    for name, (base, fixed) in PAPER_RUNS.items():
        overrides = {k: Override(k, v, f"paper's {name} run") for k, v in fixed.items()}
        if args.robot is not None:
            overrides["robot.model"] = Override("robot.model", args.robot, "--robot")
        overrides.update(common)
        loaded[name] = load_scenario(find_scenario(_scenario_name(base, args.robot)), overrides)
    return loaded


def _run_job(job: tuple[LoadedScenario, Path, bool]) -> dict[str, Any]:
    """Run one experiment into its folder; return its metrics (a batch job)."""
    from balance_sim.runner import run_scenario

    loaded, out, log = job
    return run_scenario(loaded, out_dir=out, log=log, progress=False).metrics


def _command_line(args: argparse.Namespace) -> str:
    words = ["balance-sim", "paper", "--out", str(args.out)]
    for flag in ("robot", "duration", "seed"):
        if getattr(args, flag) is not None:
            words += [f"--{flag}", str(getattr(args, flag))]
    for item in args.set_fields:
        words += ["--set", item]
    return shlex.join(words)


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim paper``."""
    check_out_dir(args.out)
    loaded = load_runs(args)
    names = list(loaded)
    with staged_output(args.out) as stage:
        assert stage is not None
        jobs = [(loaded[n], stage / n, not args.no_log) for n in names]
        metrics = dict(zip(names, run_batch(_run_job, jobs, args.jobs), strict=True))
        claims = paper_claims(
            metrics,
            push_tolerance=loaded["push"].scenario.force.tolerance,
            wall_friction=loaded["wipe"].scenario.scene.wall_friction,
        )
        figures = {n: sorted(f"{n}/{p.name}" for p in (stage / n).glob("*.png")) for n in names}
        command = _command_line(args)
        (stage / "paper.md").write_text(render_markdown(claims, metrics, figures, command))
    width = max(len(c.claim) for c in claims)
    for c in claims:
        print(f"{c.claim:<{width}}  {c.ours}  [{c.verdict.value}]")
    print(f"report: {args.out / 'paper.md'}")
    if args.check and any(c.verdict is not Verdict.REPRODUCED for c in claims):
        return EXIT_FAILED
    return EXIT_OK
