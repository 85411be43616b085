"""The IMU's acceleration from the stance soles' kinematics, to take out of the accelerometer.

The accelerometer reads the specific force ``B^T (R^T xddot - g R^T e_z)``
... in base axes ``a = R^T xddot + g u`` with ``u = R^T e_z`` the up direction
the attitude filter wants, ``R`` world from base, ``xddot`` the IMU's world
acceleration. A balancing body accelerates: a horizontal ``xddot`` of
0.5 m/s^2 tilts ``a`` by 3 deg, and a filter that reads ``a`` as gravity
feeds that error back into the balance. A loaded sole has a point that does
not move, which gives ``R^T xddot`` without the orientation:

- a sole flat on the floor (:mod:`balance_sim.robot.sensing` says which):
  every point of it is still and the base turns at ``w = -w_s``, minus the
  sole's angular velocity relative to the base (the encoders alone);
- a sole on an edge (its centre of pressure on the edge): the CoP is the
  point that does not move (the observer's anchor,
  :mod:`balance_sim.robot.kinematic_inertial`) and the sole turns with the
  body, so the base's rate ``w`` is the gyro's.

With ``c`` the still point (base frame), ``d = p_imu - c`` and ``u`` the
velocity of the sole's point at ``c`` relative to the base (base axes, from
the encoders: ``pdot_s + w_s x (c - p_s)``), the IMU moves at

    v = w x d - u                      (base axes, the world's velocity)
    R^T xddot = vdot + w x v           (vdot: the backward difference of v)

sole by sole, each of the two rates (``-w_s`` and the gyro's) differentiated
on its own, so that a sole going from flat to an edge does not put the
step between the two rates (gyro noise and bias, 0.005 rad/s over the IMU's
metre to the sole: 1 m/s^2 in one 5 ms tick) into ``vdot``; then averaged
over the loaded soles with the weights ``f_i - threshold`` (normal forces,
N). Without a loaded sole it is zero (the accelerometer is read as gravity
alone).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from balance_sim.robot import sensing_kernel
from balance_sim.robot.description import IMU_FRAME
from balance_sim.robot.pinocchio_model import BaseFrameKinematics, RobotModel

Array = NDArray[np.float64]

_NO_GYRO = np.zeros(3)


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
        # each sole's IMU velocity at the last update, with the kinematic and the gyro's rate
        self._previous: Array | None = None
        self._has_previous = False

    def reset(self, kin: BaseFrameKinematics, forces: Array) -> None:
        """Start from the robot standing (its velocity now: the next update differentiates)."""
        self._has_previous = False
        self.update(kin, forces, 0.0)

    def update(
        self,
        kin: BaseFrameKinematics,
        forces: Array,
        dt: float,
        cops: Array | None = None,
        flat: NDArray[np.bool_] | None = None,
        gyro: Array | None = None,
    ) -> Array:
        """Return ``R^T xddot`` (base axes, m/s^2) for this tick; zero without a stance.

        Args:
            kin: The kinematics with the soles as its motion frames (their
                placements the first rows, in the same order).
            forces: The soles' normal forces, N, in ``kin.motion_names`` order.
            dt: Time since the previous update, s.
            cops: Each sole's CoP in its own frame, m, (n, 2) (x, y on the
                sole plane); the soles' origins if None.
            flat: Which soles stand flat, (n,); all if None.
            gyro: The base's rate from the gyro (bias removed), base axes,
                rad/s; for the soles that are not flat (those count as flat
                without it).
        """
        n = len(forces)
        if self._previous is None or self._previous.shape[1] != n:
            self._previous, has_previous = np.zeros((2, n, 3)), False
        else:
            has_previous = self._has_previous
        self._has_previous = True
        return np.array(
            sensing_kernel.stance_step(
                kin.placements[:n],
                kin.motions[:n],
                np.zeros((n, 2)) if cops is None else np.ascontiguousarray(cops, dtype=float),
                np.ones(n, dtype=bool) if flat is None else np.asarray(flat, dtype=bool),
                _NO_GYRO if gyro is None else np.asarray(gyro, dtype=float),
                gyro is not None,
                self.imu_position,
                np.asarray(forces, dtype=float),
                self.threshold,
                float(dt),
                self._previous,
                has_previous,
            )
        )
