"""The controller's attitude filter: the IMU's orientation from its gyro and accelerometer.

A complementary filter on SO(3) (Mahony's explicit filter with its bias
estimate): with ``R`` the estimate (world from IMU), ``g`` the gyro (IMU
axes, rad/s), ``a`` the accelerometer's specific force (IMU axes, m/s^2; it
reads +g upwards when still), the measured up direction ``u = a / |a|`` and
the estimated one ``v = R^T e_z``, ``e = u x v``, each step of ``dt``::

    w = g - b + 2 e / T             (T: the time constant, s)
    b <- b - e dt / T^2             (the gyro's bias)
    R <- R exp([w] dt)              (Rodrigues' formula)

For a small tilt error the loop is critically damped, a double pole at
-1 / T: an initial error (the bias estimate zero) goes as ``(1 - t / T)
exp(-t / T)``, through zero at T, back within e^-2 of it at 2 T; the
integral term learns the gyro's bias about the horizontal axes
(the tilt error of a constant bias goes to zero within a few T, where the
proportional part alone would leave ``|b| T``), and the body's own
accelerations tilt ``u`` by ``|a_lin| / g`` before the filter averages
them. The accelerometer does not see the yaw: the yaw is the gyro's
integral (the kinematic-inertial observer replaces it with the stance
soles' heading). While ``|a|`` is far from g (below half or above
twice) the correction is skipped; a reading that is not finite leaves the
estimate as it is (a faulty gyro never poisons it).

At reset the estimate is given an up direction in the base's axes (the
caller's: :mod:`balance_sim.robot.sensing` takes the standing soles'
normal, since the accelerometer is not still while the robot settles on
its feet) with the base's yaw zero (the standing robot faces the world's x
axis).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from balance_sim.robot.sensing_kernel import attitude_step

Array = NDArray[np.float64]

#: Standard gravity, m/s^2: the accelerometer's norm is trusted within [0.5, 2] g of it.
GRAVITY = 9.81


def level_rotation(up: Array) -> Array:
    """Return the rotation ``R = Ry(pitch) Rx(roll)`` (yaw zero) with ``R^T e_z`` along ``up``.

    Args:
        up: The world's up direction in the rotated frame's axes (any norm).
    """
    ux, uy, uz = (up / np.linalg.norm(up)).tolist()
    pitch = math.atan2(-ux, math.hypot(uy, uz))
    roll = math.atan2(uy, uz)
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return ry @ rx


class AttitudeFilter:
    """The complementary filter of the module doc.

    Args:
        time_constant: The crossover time constant T, s.
        imu_in_base: The rotation base from IMU (fixed on the base).

    Attributes:
        rotation: The estimate, world from IMU, (3, 3).
    """

    def __init__(self, time_constant: float, imu_in_base: Array):
        if not time_constant > 0.0:
            raise ValueError(
                f"the attitude filter's time constant must be > 0, got {time_constant}"
            )
        self.gain = 2.0 / time_constant
        self.bias_gain = 1.0 / time_constant**2
        self.imu_in_base = np.array(imu_in_base, dtype=float)
        self.rotation = np.eye(3)
        self.bias = np.zeros(3)

    @property
    def base_rotation(self) -> Array:
        """Return the estimate of the base's orientation, world from base."""
        return self.rotation @ self.imu_in_base.T

    def reset(self, up_in_base: Array) -> Array:
        """Start with the world's up along ``up_in_base`` (base axes), the base's yaw zero.

        Returns:
            The estimate, world from IMU.
        """
        self.rotation = level_rotation(np.asarray(up_in_base, dtype=float)) @ self.imu_in_base
        self.bias = np.zeros(3)
        return self.rotation

    def update(
        self, gyro: Array, accelerometer: Array | tuple[float, float, float], dt: float
    ) -> Array:
        """Advance the estimate by ``dt`` s with one reading; return it (world from IMU).

        The module doc's equations (:func:`~balance_sim.robot.sensing_kernel.attitude_step`).
        """
        rotation = self.rotation.copy()
        attitude_step(
            rotation,
            self.bias,
            np.asarray(gyro, dtype=float),
            np.asarray(accelerometer, dtype=float),
            self.gain,
            self.bias_gain,
            GRAVITY,
            dt,
        )
        self.rotation = rotation
        return self.rotation
