"""The IMU's acceleration from the stance soles' kinematics, to take out of the accelerometer.

The accelerometer reads the specific force ``B^T (R^T xddot - g R^T e_z)``
... in base axes ``a = R^T xddot + g u`` with ``u = R^T e_z`` the up direction
the attitude filter wants, ``R`` world from base, ``xddot`` the IMU's world
acceleration. A balancing body accelerates: a horizontal ``xddot`` of
0.5 m/s^2 tilts ``a`` by 3 deg, and a filter that reads ``a`` as gravity
feeds that error back into the balance. A sole that stands still on the floor
gives ``R^T xddot`` from the encoders alone, without the orientation: with
``d = p_imu - p_s`` (the IMU from the sole's origin, base frame) and the
sole's motion relative to the base ``(pdot_s, w_s)`` (base axes), the base
turns at ``w = -w_s`` and the IMU moves at

    v = w x d - pdot_s                 (base axes, the world's velocity)
    R^T xddot = vdot + w x v           (vdot: the backward difference of v)

averaged over the loaded soles with the weights ``f_i - threshold``
(normal forces, N). Without a loaded sole it is zero (the accelerometer is
read as gravity alone).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from balance_sim.robot.attitude import cross
from balance_sim.robot.description import IMU_FRAME
from balance_sim.robot.pinocchio_model import BaseFrameKinematics, RobotModel

Array = NDArray[np.float64]


class StanceAcceleration:
    """The module doc's ``R^T xddot`` of the IMU, tick by tick.

    Args:
        model: The controller's robot model.
        threshold: Normal force above which a sole stands, N.
    """

    def __init__(self, model: RobotModel, threshold: float):
        zeros = np.zeros(len(model.joint_names))
        kin = model.base_frame_kinematics(zeros, zeros, (IMU_FRAME,), ())
        self.imu_position = kin.placements[0, :3, 3].copy()  # rigid on the base
        self.threshold = float(threshold)
        self._velocity: Array | None = None

    def velocity(self, kin: BaseFrameKinematics, forces: Array) -> Array | None:
        """Return the IMU's velocity ``v`` (base axes), or None without a loaded sole.

        Args:
            kin: The kinematics with the soles as its motion frames (their
                placements the first rows, in the same order).
            forces: The soles' normal forces, N, in ``kin.motion_names`` order.
        """
        weights = np.maximum(np.asarray(forces, dtype=float) - self.threshold, 0.0)
        total = float(weights.sum())
        if not total > 0.0:
            return None
        n = len(weights)
        d = self.imu_position - kin.placements[:n, :3, 3]
        w = -kin.motions[:, 3:]
        v = cross(w, d) - kin.motions[:, :3]
        return np.asarray((weights / total) @ v)

    def reset(self, kin: BaseFrameKinematics, forces: Array) -> None:
        """Start from the robot standing (its velocity now)."""
        self._velocity = self.velocity(kin, forces)

    def update(self, kin: BaseFrameKinematics, forces: Array, dt: float) -> Array:
        """Return ``R^T xddot`` (base axes, m/s^2) for this tick; zero without a stance."""
        v = self.velocity(kin, forces)
        prev, self._velocity = self._velocity, v
        if v is None or prev is None or not dt > 0.0:
            return np.zeros(3)
        n = len(forces)
        weights = np.maximum(np.asarray(forces, dtype=float) - self.threshold, 0.0)
        w = (weights / weights.sum()) @ (-kin.motions[:n, 3:])
        return np.asarray((v - prev) / dt + cross(w, v))
