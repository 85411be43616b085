"""State observers: what the controller believes the robot's state is.

The controller never reads the simulator. An observer turns
:class:`~balance_sim.robot.measurements.Measurements` (encoders, IMU, force
sensors) into a :class:`~balance_sim.robot.state.RobotState`, as on the real
robot:

- ``"kinematic-inertial"`` (the default,
  :class:`~balance_sim.robot.kinematic_inertial.KinematicInertialObserver`):
  mc_rtc's KinematicInertial estimator, base tilt from the IMU, yaw and
  position from the anchored stance soles through their centres of pressure;
- ``"ground-truth"``
  (:class:`~balance_sim.robot.ground_truth_observer.GroundTruthObserver`):
  the simulator's base pose, for debugging only.

Use :func:`make_observer` to build either from a scenario's setting::

    robot = RobotModel()                       # pinocchio over models/hrp4_mjcf
    observer = make_observer(scenario.robot.observer, robot,
                             ground_truth=plant.ground_truth)  # GT kind only
    state = observer.reset(plant.read())      # robot standing: anchors the soles
    state = observer.update(measurements)     # every tick
    state.com, state.frames["r_palm"], state.qpos()  # qpos: mink's convention
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from balance_sim.exceptions import InputError
from balance_sim.robot.ground_truth_observer import GroundTruthObserver, GroundTruthSource
from balance_sim.robot.kinematic_inertial import KinematicInertialObserver
from balance_sim.robot.measurements import Measurements
from balance_sim.robot.pinocchio_model import RobotModel, imu_in_base
from balance_sim.robot.soles import DEFAULT_CONTACT_THRESHOLD_N
from balance_sim.robot.state import RobotState

__all__ = [
    "OBSERVER_KINDS",
    "GroundTruthObserver",
    "GroundTruthSource",
    "KinematicInertialObserver",
    "Observer",
    "imu_in_base",
    "make_observer",
]

#: The observers :func:`make_observer` builds (scenario ``robot.observer``).
OBSERVER_KINDS: tuple[str, ...] = ("kinematic-inertial", "ground-truth")


class Observer(Protocol):
    """What the controller calls each tick."""

    model: RobotModel

    def reset(self, measurements: Measurements) -> RobotState:
        """Initialise from the first measurements and return the state."""
        ...

    def update(self, measurements: Measurements) -> RobotState:
        """Return the state estimated from this tick's measurements."""
        ...

    def sole_rates(self) -> dict[str, tuple[float, float, float]]:
        """Return each sole's angular velocity relative to the base at the last update.

        Base axes, rad/s, from the joint rates (empty before the first update).
        """
        ...


def make_observer(
    kind: str,
    model: RobotModel,
    *,
    ground_truth: Callable[[], GroundTruthSource] | None = None,
    contact_threshold_N: float = DEFAULT_CONTACT_THRESHOLD_N,
) -> KinematicInertialObserver | GroundTruthObserver:
    """Build the observer a scenario asks for.

    Args:
        kind: One of :data:`OBSERVER_KINDS` (scenario ``robot.observer``).
        model: The controller's robot model.
        ground_truth: Required for "ground-truth": returns the plant's ground
            truth (``plant.ground_truth``).
        contact_threshold_N: Normal force above which a sole is in contact, N.

    Raises:
        InputError: unknown kind, or "ground-truth" without a ground-truth source.
    """
    if kind == "kinematic-inertial":
        return KinematicInertialObserver(model, contact_threshold_N=contact_threshold_N)
    if kind == "ground-truth":
        if ground_truth is None:
            raise InputError(
                "the ground-truth observer needs the plant's ground truth; the runner must "
                "pass ground_truth=plant.ground_truth",
                field="robot.observer",
            )
        return GroundTruthObserver(model, ground_truth, contact_threshold_N=contact_threshold_N)
    raise InputError(
        f"unknown observer '{kind}'; allowed values: " + ", ".join(OBSERVER_KINDS),
        field="robot.observer",
    )
