"""The robots the testbed ships, by the name a scenario's ``[robot] model`` uses."""

from __future__ import annotations

from importlib import import_module
from typing import Final

from balance_sim.exceptions import InputError
from balance_sim.robot.description import RobotDescription

#: Robot name -> (module, attribute) of its description; imported on demand.
_ROBOTS: Final[dict[str, tuple[str, str]]] = {
    "hrp4": ("balance_sim.robot.robots.hrp4", "HRP4"),
    "g1": ("balance_sim.robot.robots.g1", "G1"),
}

ROBOT_NAMES: Final[tuple[str, ...]] = tuple(_ROBOTS)
#: The robot of a scenario that names none.
DEFAULT_ROBOT: Final = "hrp4"


def get_robot(name: str) -> RobotDescription:
    """Return the description of a shipped robot.

    Raises:
        InputError: no robot has that name (the message lists the names).
    """
    if name not in _ROBOTS:
        raise InputError(
            f"unknown robot {name!r}; the robots are {', '.join(ROBOT_NAMES)}", field="robot.model"
        )
    module, attribute = _ROBOTS[name]
    robot = getattr(import_module(module), attribute)
    assert isinstance(robot, RobotDescription)
    return robot
