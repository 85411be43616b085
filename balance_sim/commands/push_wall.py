"""``balance-sim push-wall``: the paper's first experiment.

The robot stands in half-sitting, reaches the wall with its right palm and
pushes with a normal force that ramps up to the target, holds and ramps down,
while the centroidal QP moves its CoM forward to keep it balanced. With
``--controller fixed-com`` the CoM is held still, and the robot fails the way
statics predicts (at about m g d / h). It is ``scenarios/push_wall.toml`` with
the flags as overrides.
"""

from __future__ import annotations

import argparse
import math

from balance_sim.commands.run import add_common_arguments, common_overrides, execute
from balance_sim.exceptions import InputError
from balance_sim.scenario import find_scenario

NAME = "push-wall"
HELP = "Push a wall with the right palm (scenarios/push_wall.toml with overrides)."

CONTROLLERS = ("centroidal-qp", "fixed-com")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add push-wall's arguments."""
    parser.add_argument(
        "--controller", choices=CONTROLLERS, help="controller variant (default: the scenario's)"
    )
    parser.add_argument("--force", type=float, metavar="N", help="peak normal force, N")
    parser.add_argument(
        "--scenario", default="push_wall", metavar="FILE", help="scenario file (push_wall)"
    )
    add_common_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim push-wall``."""
    overrides = common_overrides(args)
    if args.controller is not None:
        overrides["controller.kind"] = args.controller
    if args.force is not None:
        if not math.isfinite(args.force) or args.force < 0:
            raise InputError(f"must be a finite force >= 0 N, got {args.force}", field="--force")
        overrides["force.target"] = args.force
    return execute(find_scenario(args.scenario), overrides, args)
