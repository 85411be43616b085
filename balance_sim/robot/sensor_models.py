"""What the sensors add to the simulator's exact values: noise, bias, quantisation.

One :class:`SensorModel` per run, seeded; the plant applies it once per
snapshot, vectorised over the sensors (:mod:`balance_sim.robot.sensor_config`
gives the laws and the values):

- gyro ``g + b_g + n_g`` and accelerometer ``a + b_a + n_a`` (IMU axes), the
  biases drawn once, the noises each reading;
- each force/torque sensor's wrench (contact frame, torque about the contact
  site) plus white noise, the feet's and the hands' standard deviations;
- every white noise's standard deviation is the table's times the
  configuration's ``noise_scale`` (biases and quantisation are not scaled);
- each encoder's angle rounded to the nearest multiple of its resolution,
  ``s round(q / s)`` (a resolution 0: the exact angle).

The draws come from ``numpy.random.default_rng((seed, STREAM))``: the biases
first, then one block per reading in a fixed order (gyro, accelerometer,
wrenches), so that a seed gives one sequence.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from balance_sim.robot.description import PALMS
from balance_sim.robot.sensor_config import SensorsConfig

Array = NDArray[np.float64]

#: The sensors' stream of the scenario's seed (other draws of the run use others).
STREAM = 0x5E45


class SensorModel:
    """Noise, bias and quantisation of one run's sensors (module doc).

    Args:
        config: The sensors' settings (realistic).
        joints: The robot's joints, in the encoders' order.
        sensors: The contact site of each force/torque sensor, in the order
            of the wrench arrays (a palm site: a hand sensor).
        seed: The seed of the draws.

    Attributes:
        gyro_bias: The gyro's bias, rad/s, (3,).
        accel_bias: The accelerometer's bias, m/s^2, (3,).
        imu_std: The gyro's (rad/s) and the accelerometer's (m/s^2) noise
            standard deviations, (6,), ``noise_scale`` applied.
        wrench_std: Each sensor's noise standard deviation, (2, n, 3): [0]
            force, N; [1] torque, N m; ``noise_scale`` applied.
        resolution: Each joint's encoder step, rad, (n_joints,).
    """

    def __init__(
        self,
        config: SensorsConfig,
        joints: Sequence[str],
        sensors: Sequence[str],
        seed: int,
    ):
        self.rng = np.random.default_rng((seed, STREAM))
        imu, ft = config.imu, config.force_torque
        self.gyro_bias = self.rng.normal(0.0, imu.gyro_bias, 3)
        self.accel_bias = self.rng.normal(0.0, imu.accel_bias, 3)
        scale = config.noise_scale
        self.imu_std = scale * np.r_[np.full(3, imu.gyro_noise), np.full(3, imu.accel_noise)]
        hand = np.array([s in PALMS for s in sensors])
        force = scale * np.where(hand, ft.hand_force_noise, ft.foot_force_noise)
        torque = scale * np.where(hand, ft.hand_torque_noise, ft.foot_torque_noise)
        self.wrench_std = np.stack(
            [np.repeat(force[:, None], 3, 1), np.repeat(torque[:, None], 3, 1)]
        )
        self.resolution = np.array([config.encoders.step_of(j) for j in joints], dtype=float)
        self._quantised = self.resolution > 0.0
        self._step = np.where(self._quantised, self.resolution, 1.0)

    def imu(self, gyro: Array, accelerometer: Array) -> tuple[Array, Array]:
        """Return the gyro's and the accelerometer's readings of their exact values."""
        noise = self.rng.standard_normal(6) * self.imu_std
        return gyro + self.gyro_bias + noise[:3], accelerometer + self.accel_bias + noise[3:]

    def wrenches(self, exact: Array) -> Array:
        """Return the force/torque sensors' readings, (2, n, 3), of their exact values."""
        return exact + self.rng.standard_normal(exact.shape) * self.wrench_std

    def encoders(self, q: Array) -> Array:
        """Return the encoders' angles, rad, of the exact joint angles."""
        return np.where(self._quantised, self._step * np.rint(q / self._step), q)
