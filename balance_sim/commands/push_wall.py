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

from balance_sim.commands.run import (
    add_experiment_arguments,
    execute,
    experiment_overrides,
    experiment_scenario,
)

NAME = "push-wall"
HELP = "Push a wall with the right palm (scenarios/push_wall.toml with overrides)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add push-wall's arguments."""
    add_experiment_arguments(parser, "push_wall", "peak normal force, N")


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim push-wall``."""
    overrides = experiment_overrides(args)
    return execute(experiment_scenario(args, "push_wall"), overrides, args)
