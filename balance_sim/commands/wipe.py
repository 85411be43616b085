"""``balance-sim wipe``: the paper's third experiment.

The robot reaches the wall with its right palm, presses to the target force
(30 N by default) as a prescribed contact, then wipes the wall along a path
while pressing: the palm's contact is sliding, its kinetic friction against
the planned velocity, and the centroidal QP moves the CoM to balance both the
normal force and the friction. Then it stops sliding and releases. It is
``scenarios/wipe.toml`` with the flags as overrides (``--scenario
wipe_far_feet`` for the feet 0.45 m apart).
"""

from __future__ import annotations

import argparse
import math

from balance_sim.commands.run import add_common_arguments, common_overrides, execute
from balance_sim.exceptions import InputError
from balance_sim.scenario import find_scenario

NAME = "wipe"
HELP = "Press a wall with the right palm and wipe it (scenarios/wipe.toml with overrides)."

CONTROLLERS = ("centroidal-qp", "fixed-com")
PATTERNS = ("strokes", "circle")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add wipe's arguments."""
    parser.add_argument(
        "--controller", choices=CONTROLLERS, help="controller variant (default: the scenario's)"
    )
    parser.add_argument("--force", type=float, metavar="N", help="normal force while wiping, N")
    parser.add_argument(
        "--pattern", choices=PATTERNS, help="wiping path (default: the scenario's, strokes)"
    )
    parser.add_argument("--scenario", default="wipe", metavar="FILE", help="scenario file (wipe)")
    add_common_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim wipe``."""
    overrides = common_overrides(args)
    if args.controller is not None:
        overrides["controller.kind"] = args.controller
    if args.force is not None:
        if not math.isfinite(args.force) or args.force < 0:
            raise InputError(f"must be a finite force >= 0 N, got {args.force}", field="--force")
        overrides["force.target"] = args.force
    if args.pattern is not None:
        overrides["wipe.pattern"] = args.pattern
    return execute(find_scenario(args.scenario), overrides, args)
