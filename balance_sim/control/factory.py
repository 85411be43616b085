"""Build the controller a scenario asks for."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from balance_sim.control.config import controller_config
from balance_sim.control.controllers import (
    CentroidalQPController,
    FixedComController,
    PushWallController,
)
from balance_sim.control.interface import Controller
from balance_sim.robot.observer import GroundTruthSource
from balance_sim.scenario import Scenario

#: Controller kinds and their classes.
CONTROLLERS: dict[str, type[PushWallController]] = {
    "centroidal-qp": CentroidalQPController,
    "fixed-com": FixedComController,
}


def make_controller(
    scenario: Scenario,
    source: Path,
    *,
    ground_truth: Callable[[], GroundTruthSource] | None = None,
) -> Controller:
    """Validate the scenario's ``[controller]`` table and build that controller.

    Args:
        scenario: The validated scenario.
        source: Its file, for error messages.
        ground_truth: The plant's ground truth (``plant.ground_truth``); needed
            only when ``robot.observer = "ground-truth"``.

    Raises:
        InputError: a bad controller field (named with the file), or a
            scenario that lacks a contact the controller needs.
    """
    config = controller_config(scenario.controller, source)
    return CONTROLLERS[config.kind](scenario, config, ground_truth=ground_truth)
