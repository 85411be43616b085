"""The ground-truth observer: the RobotState from the simulator's base pose, for debugging.

Selected explicitly (scenario ``robot.observer = "ground-truth"``); the
controller's code never holds the simulator's data: the observer is handed a
callable that returns the plant's ground truth for the snapshot the
measurements come from.

The base pose and linear velocity are the simulator's; the joints are the
encoders (exact in the simulation); the base angular velocity is the gyro
(noise-free in the simulation) rotated by the true orientation, ``w = R B
g``; CoM and frames come from the robot model at that configuration (equal
to MuJoCo's to rounding error, tests/robot/test_pinocchio_model.py).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from balance_sim.robot import observer_kernel
from balance_sim.robot.measurements import Measurements
from balance_sim.robot.pinocchio_model import RobotModel, imu_in_base
from balance_sim.robot.soles import DEFAULT_CONTACT_THRESHOLD_N, contact_threshold, read_soles
from balance_sim.robot.state import SOLES, STATE_FRAMES, RobotState

Vec3 = NDArray[np.float64]


class GroundTruthSource(Protocol):
    """What the ground-truth observer reads (the plant's ``GroundTruth`` has it)."""

    @property
    def base_position(self) -> Vec3:
        """Waist position, world, m."""
        ...

    @property
    def base_quat(self) -> NDArray[np.float64]:
        """Waist orientation (w, x, y, z)."""
        ...

    @property
    def base_linear_velocity(self) -> Vec3:
        """Waist origin velocity, world, m/s."""
        ...


class GroundTruthObserver:
    """The RobotState from the simulator's ground truth (module doc).

    Args:
        model: The controller's robot model.
        ground_truth: Returns the plant's ground truth for the snapshot that
            the measurements come from (the runner passes ``plant.ground_truth``).
        contact_threshold_N: Normal force above which a sole is reported in
            stance, N (from the force sensors, as the kinematic-inertial observer).

    Raises:
        ModelError: if the model lacks a sole, palm or IMU frame.
        InputError: if the contact threshold is not positive.
    """

    def __init__(
        self,
        model: RobotModel,
        ground_truth: Callable[[], GroundTruthSource],
        *,
        contact_threshold_N: float = DEFAULT_CONTACT_THRESHOLD_N,
    ):
        self.model = model
        self.contact_threshold_N = contact_threshold(contact_threshold_N)
        self._ground_truth = ground_truth
        self._imu_in_base = imu_in_base(model)
        self._sole_motions = np.zeros((0, 6))

    def sole_rates(self) -> dict[str, tuple[float, float, float]]:
        """Return each sole's angular velocity relative to the base, base axes, rad/s.

        As :meth:`KinematicInertialObserver.sole_rates
        <balance_sim.robot.kinematic_inertial.KinematicInertialObserver.sole_rates>`.
        """
        return {
            s: (float(m[3]), float(m[4]), float(m[5]))
            for s, m in zip(SOLES, self._sole_motions, strict=False)
        }

    def reset(self, measurements: Measurements) -> RobotState:
        """Return the true state (there is nothing to initialise)."""
        return self.update(measurements)

    def update(self, measurements: Measurements) -> RobotState:
        """Return the true state at this tick."""
        truth = self._ground_truth()
        kin = self.model.base_frame_kinematics(
            measurements.q, measurements.qdot, STATE_FRAMES, SOLES
        )
        self._sole_motions = kin.motions
        values = np.empty(observer_kernel.VALUES_SIZE)
        observer_kernel.ground_truth(
            np.asarray(truth.base_quat, dtype=float),
            np.asarray(truth.base_position, dtype=float),
            np.asarray(truth.base_linear_velocity, dtype=float),
            np.asarray(measurements.imu.gyro, dtype=float),
            self._imu_in_base,
            kin.placements,
            kin.com,
            kin.com_velocity,
            values,
        )
        soles = read_soles(measurements)
        return observer_kernel.state_from_values(
            measurements.t,
            values,
            measurements.q,
            measurements.qdot,
            soles.stance(self.contact_threshold_N),
            soles.forces(),
        )
