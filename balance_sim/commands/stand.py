"""``balance-sim stand``: hold half-sitting under position control (:mod:`balance_sim.stand`).

Writes ``DIR/metrics.json`` (the fields of :class:`~balance_sim.stand.StandMetrics`)
into the folder, keeping its other files; exit 1 when the robot fell or the
simulation diverged.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from balance_sim.commands import EXIT_FAILED, EXIT_OK
from balance_sim.outputs import check_out_dir, write_json
from balance_sim.robot.robots import DEFAULT_ROBOT, ROBOT_NAMES
from balance_sim.stand import MAX_DURATION_S, MIN_DURATION_S, StandMetrics, simulate_stand

NAME = "stand"
HELP = "Hold half-sitting under position control and write DIR/metrics.json."


def _duration(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and MIN_DURATION_S <= value <= MAX_DURATION_S):
        raise argparse.ArgumentTypeError(
            f"must be a number of seconds in [{MIN_DURATION_S:g}, {MAX_DURATION_S:g}], got {text!r}"
        )
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's flags."""
    parser.add_argument(
        "--duration",
        type=_duration,
        default=10.0,
        metavar="S",
        help="simulated time in seconds, 1 to 3600 (default 10)",
    )
    parser.add_argument(
        "--robot",
        choices=ROBOT_NAMES,
        default=DEFAULT_ROBOT,
        help=f"the robot (default {DEFAULT_ROBOT})",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("runs/stand"),
        metavar="DIR",
        help="output folder for metrics.json (default runs/stand)",
    )


def write_metrics(metrics: StandMetrics, out: Path) -> Path:
    """Write ``out/metrics.json`` (renamed into place: never half-written); return its path."""
    check_out_dir(out, replaces=False)  # it writes its files, other files stay
    return write_json(out / "metrics.json", metrics.to_json())


def run(args: argparse.Namespace) -> int:
    """Run the command; 0 if the robot stood, 1 if it fell or diverged."""
    out: Path = args.out
    check_out_dir(out, replaces=False)  # it writes its files, other files stay
    metrics = simulate_stand(float(args.duration), robot=args.robot)
    path = write_metrics(metrics, out)
    print(
        f"stand: {metrics.status} after {metrics.duration_s:.2f} s; foot force sum "
        f"{metrics.foot_force_sum_N:.2f} N for a weight of {metrics.weight_N:.2f} N; "
        f"base drift {metrics.max_base_drift_m * 1e3:.3f} mm, "
        f"foot slip {metrics.max_foot_slip_m * 1e3:.4f} mm; "
        f"{metrics.realtime_factor:.1f}x real time -> {path}"
    )
    if metrics.status != "ok":
        print(f"stand: {metrics.fault}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
