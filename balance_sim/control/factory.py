"""Build the controller a specification asks for (``config.kind``)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from balance_sim.control.com_strategy import CentroidalQPStrategy, ComStrategy, FixedComStrategy
from balance_sim.control.config import ControllerConfig
from balance_sim.control.controller import PushWallController
from balance_sim.control.interface import Controller
from balance_sim.control.spec import ControllerSpec
from balance_sim.robot import mjcf
from balance_sim.robot.observer import GroundTruthSource

#: Controller kinds and their CoM strategies, built from (mass kg, gravity m/s^2, config).
STRATEGIES: dict[str, Callable[[float, float, ControllerConfig], ComStrategy]] = {
    "centroidal-qp": CentroidalQPStrategy,
    "fixed-com": lambda mass, gravity, config: FixedComStrategy(),
}


def make_controller(
    spec: ControllerSpec, *, ground_truth: Callable[[], GroundTruthSource] | None = None
) -> Controller:
    """Return the push-wall controller with the CoM strategy of ``spec.config.kind``.

    Args:
        spec: What the controller is built from.
        ground_truth: The plant's ground truth (``plant.ground_truth``); needed
            only by the "ground-truth" observer.

    Raises:
        InputError: a ``feet_width`` the legs cannot reach.
    """
    robot = spec.robot
    model = mjcf.load_model(robot.robot_mjcf())
    mass = mjcf.robot_mass(model, robot)
    gravity = float(np.linalg.norm(model.opt.gravity))
    strategy = STRATEGIES[spec.config.kind](mass, gravity, spec.config)
    return PushWallController(spec, strategy, model, ground_truth=ground_truth)
