"""The one interface every controller variant implements.

A controller sees only :class:`~balance_sim.robot.measurements.Measurements`
(encoders, IMU, force sensors), as on a real HRP-4, and returns joint position
targets for the robot's position servos. What it wants to show (targets, QP
status, support area, state-machine events) goes in :class:`ControlOutput`'s
telemetry, which the runner logs and turns into metrics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench
from balance_sim.robot.measurements import Measurements


class ControllerStatus(StrEnum):
    """Health of the controller at a tick.

    Attributes:
        OK: nominal.
        INFEASIBLE: the centroidal QP had no solution; the controller holds or
            falls back (see the event log).
        SENSOR_FAULT: a sensor reading was rejected (NaN, stuck, out of range)
            and the controller went to its safe behaviour.
    """

    OK = "ok"
    INFEASIBLE = "infeasible"
    SENSOR_FAULT = "sensor-fault"


#: The default CoM target and estimate: unknown.
_NAN3 = np.full(3, np.nan)


@dataclass
class Telemetry:
    """What a controller reports at one tick, for the log and the metrics.

    Attributes:
        phase: State-machine phase ("approach", "push", "release", ...).
        com_target: CoM target sent to the whole-body IK, world, m.
        com_estimate: CoM estimated by the observer, world, m.
        hand_force_target: Desired normal force at the hand, N.
        hand_force_measured: Measured normal force at the hand, N.
        wrench_targets: Contact wrench targets from the centroidal QP (or the
            baseline's split), world, torque about the contact point.
        support_area: CoM support area polygon (N, 2) in use, or None.
        qp_status: Centroidal QP status string, or "" when no QP runs.
        qp_time_us: Centroidal QP build+solve time, us.
        ik_time_us: Whole-body IK time, us.
        events: Messages of this tick (state transitions, faults).
        scalars: Any other named scalar worth plotting.
        hands: Each hand contact's (desired, measured) normal force, by
            contact name, N (the first hand's are ``hand_force_*``).
    """

    phase: str = ""
    com_target: NDArray[np.float64] = field(default_factory=_NAN3.copy)
    com_estimate: NDArray[np.float64] = field(default_factory=_NAN3.copy)
    hand_force_target: float = 0.0
    hand_force_measured: float = 0.0
    wrench_targets: dict[str, Wrench] = field(default_factory=dict)
    support_area: NDArray[np.float64] | None = None
    qp_status: str = ""
    qp_time_us: float = 0.0
    ik_time_us: float = 0.0
    events: list[str] = field(default_factory=list)
    scalars: dict[str, float] = field(default_factory=dict)
    hands: dict[str, tuple[float, float]] = field(default_factory=dict)


@dataclass
class ControlOutput:
    """A controller's answer at one tick.

    Attributes:
        q_target: Joint position targets, rad, in
            :attr:`RobotDescription.joints` order. Never NaN: a
            controller that cannot compute a target holds its last valid one.
        status: Controller health.
        telemetry: See :class:`Telemetry`.
    """

    q_target: NDArray[np.float64]
    status: ControllerStatus = ControllerStatus.OK
    telemetry: Telemetry = field(default_factory=Telemetry)


class Controller(Protocol):
    """A whole-body controller variant (centroidal QP, fixed-CoM baseline, ...).

    A controller may also have ``warm_up(measurements)``: the runner calls
    it once after :meth:`reset`, before the loop, so that what a first tick
    loads (compiled kernels) is not timed in the loop; it must leave the
    controller as :meth:`reset` left it
    (:meth:`~balance_sim.control.controller.PushWallController.warm_up`).
    """

    def reset(self, measurements: Measurements) -> None:
        """Initialise from the first measurements (the robot standing still)."""
        ...

    def step(self, measurements: Measurements, t: float) -> ControlOutput:
        """Compute joint targets for the next control period.

        Args:
            measurements: Sensor readings of this tick.
            t: Time, s (the same clock as ``measurements.t``).
        """
        ...
