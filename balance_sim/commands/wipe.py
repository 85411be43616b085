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

from balance_sim.commands.run import (
    add_experiment_arguments,
    execute,
    experiment_overrides,
    experiment_scenario,
)
from balance_sim.overrides import Override

NAME = "wipe"
HELP = "Press a wall with the right palm and wipe it (scenarios/wipe.toml with overrides)."

PATTERNS = ("strokes", "circle")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add wipe's arguments."""
    parser.add_argument(
        "--pattern", choices=PATTERNS, help="wiping path (default: the scenario's, strokes)"
    )
    add_experiment_arguments(parser, "wipe", "normal force while wiping, N")


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim wipe``."""
    own = {}
    if args.pattern is not None:
        own["wipe.pattern"] = Override("wipe.pattern", args.pattern, "--pattern")
    overrides = experiment_overrides(args, own)
    return execute(experiment_scenario(args, "wipe"), overrides, args)
