"""What the robot's sensors report at one control tick.

This is all a controller may see of the robot: joint encoders, the IMU and the
force/torque sensors, as on a real humanoid. Ground truth (base pose, CoM,
world-frame contact wrenches) belongs to the simulator and goes to the
metrics and the log only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench

Vec3 = NDArray[np.float64]


@dataclass(frozen=True)
class ImuReading:
    """The waist IMU.

    Attributes:
        orientation: Unit quaternion (w, x, y, z) of the IMU frame in the world
            frame, as an attitude estimator on the robot reports it.
        gyro: Angular velocity in the IMU frame, rad/s, shape (3,).
        accelerometer: Specific force in the IMU frame, m/s^2, shape (3,)
            (reads +g upwards when still).
    """

    orientation: NDArray[np.float64]
    gyro: Vec3
    accelerometer: Vec3


@dataclass(frozen=True)
class Measurements:
    """Sensor readings at time ``t``.

    Attributes:
        t: Time of the readings, s.
        q: Joint encoder angles, rad, in the robot description's joint order.
        qdot: Joint velocities, rad/s, same order.
        imu: The waist IMU.
        wrenches: Each force/torque sensor's reading, keyed by sensor name:
            the wrench that the environment exerts on the robot at the
            sensor's contact site (sole centre, palm), in that site's frame
            (z: the contact normal into the robot), torque about the site,
            the mass between sensor and contact compensated.
    """

    t: float
    q: NDArray[np.float64]
    qdot: NDArray[np.float64]
    imu: ImuReading
    wrenches: dict[str, Wrench] = field(default_factory=dict)
