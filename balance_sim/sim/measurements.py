"""What the robot's sensors report at one control tick.

This is all a controller may see of the plant: joint encoders, the IMU and the
force/torque sensors, as on a real HRP-4. Ground truth (base pose, CoM,
contact points) lives in :class:`balance_sim.sim.plant.GroundTruth` and goes
to the metrics and the log only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Vec3 = NDArray[np.float64]


@dataclass(frozen=True)
class Wrench:
    """A force and a torque.

    Attributes:
        force: Force, N, shape (3,).
        torque: Torque, N m, shape (3,), about the point the owner states.
    """

    force: Vec3
    torque: Vec3

    def as_vector(self) -> NDArray[np.float64]:
        """Return the 6-vector (force, torque), force first as in the paper."""
        return np.concatenate([self.force, self.torque])

    @staticmethod
    def zero() -> Wrench:
        """Return the zero wrench."""
        return Wrench(np.zeros(3), np.zeros(3))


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
        t: Simulation time, s.
        q: Joint encoder angles, rad, in :data:`balance_sim.robot.names.JOINTS` order.
        qdot: Joint velocities, rad/s, same order.
        imu: The waist IMU.
        wrenches: Contact wrench at each force sensor's contact site, keyed by
            sensor name: what the environment exerts on the robot, world
            coordinates, torque about the site (sole centre or palm), with the
            mass between sensor and contact compensated.
        wrenches_local: The same wrenches in their site frames (what the
            sensor itself provides, before the observer's orientation is used).
    """

    t: float
    q: NDArray[np.float64]
    qdot: NDArray[np.float64]
    imu: ImuReading
    wrenches: dict[str, Wrench] = field(default_factory=dict)
    wrenches_local: dict[str, Wrench] = field(default_factory=dict)


# Frozen dataclasses set each field through object.__setattr__ in __init__:
# about 0.5 us per instance, and the plant makes eleven a tick. These fill the
# instance's __dict__ in one go instead: the same frozen instance, equal field
# by field, without __init__'s (absent) checks. The caller passes the arrays
# it means the instance to hold (no copy).
_new = object.__new__


def make_wrench(force: Vec3, torque: Vec3) -> Wrench:
    """Return ``Wrench(force, torque)``, built without the dataclass __init__."""
    out = _new(Wrench)
    d = out.__dict__  # item by item: no keyword dict to build (0.27 -> 0.18 us)
    d["force"] = force
    d["torque"] = torque
    return out


def make_wrenches(
    names: tuple[str, ...], forces: Sequence[Vec3], torques: Sequence[Vec3]
) -> dict[str, Wrench]:
    """Return ``{name: Wrench(force, torque)}`` over the three sequences, in order.

    The same dictionary as ``dict(zip(names, map(make_wrench, forces, torques)))``.
    """
    out: dict[str, Wrench] = {}
    new, cls = _new, Wrench
    for name, force, torque in zip(names, forces, torques, strict=True):
        w = new(cls)
        d = w.__dict__
        d["force"] = force
        d["torque"] = torque
        out[name] = w
    return out


def make_wrench_frames(
    names: tuple[str, ...], world: NDArray[np.float64], local: NDArray[np.float64]
) -> tuple[dict[str, Wrench], dict[str, Wrench]]:
    """Return the ``wrenches`` and ``wrenches_local`` dictionaries of n sensors at once.

    The same dictionaries as ``make_wrenches(names, rows[:n], rows[n:])`` with
    ``rows = list(world)``, then ``list(local)``: each wrench holds rows of
    the arrays (views, no copy).

    Args:
        names: The n sensors' names.
        world: Their forces (rows [:n]) and torques (rows [n:]), shape (2n, 3).
        local: The same in the sensors' frames.
    """
    n = len(names)
    if len(world) != 2 * n or len(local) != 2 * n:
        raise ValueError(f"{n} sensors need 2 x {n} rows, got {len(world)} and {len(local)}")
    w_rows, l_rows = list(world), list(local)
    out_w: dict[str, Wrench] = {}
    out_l: dict[str, Wrench] = {}
    new, cls = _new, Wrench
    for i, name in enumerate(names):
        w = new(cls)
        d = w.__dict__
        d["force"] = w_rows[i]
        d["torque"] = w_rows[n + i]
        out_w[name] = w
        w = new(cls)
        d = w.__dict__
        d["force"] = l_rows[i]
        d["torque"] = l_rows[n + i]
        out_l[name] = w
    return out_w, out_l


def make_imu(orientation: NDArray[np.float64], gyro: Vec3, accelerometer: Vec3) -> ImuReading:
    """Return ``ImuReading(orientation, gyro, accelerometer)``, built the same way."""
    out = _new(ImuReading)
    d = out.__dict__
    d["orientation"] = orientation
    d["gyro"] = gyro
    d["accelerometer"] = accelerometer
    return out


def make_measurements(
    t: float,
    q: NDArray[np.float64],
    qdot: NDArray[np.float64],
    imu: ImuReading,
    wrenches: dict[str, Wrench],
    wrenches_local: dict[str, Wrench],
) -> Measurements:
    """Return ``Measurements(t, q, qdot, imu, wrenches, wrenches_local)``, built the same way."""
    out = _new(Measurements)
    d = out.__dict__
    d["t"] = t
    d["q"] = q
    d["qdot"] = qdot
    d["imu"] = imu
    d["wrenches"] = wrenches
    d["wrenches_local"] = wrenches_local
    return out
