"""Admittance of a contact surface: force error in, velocity out.

The paper's end-effector admittance task (Sec. III-E): along an admittance
axis, ``p_dot = A (f_des - f)``. Here the force is the normal force that the
surface exerts on the robot (positive when pressing, our wrench convention),
and the velocity is the hand's speed *into* the surface: too little force
moves the hand in, too much moves it out. The contact frame has z along the
normal into the robot, so "into the surface" is local -z.

In the surface's plane and about its tilt axes the law is a compliance: the
hand yields to the tangential force and to the torque (``v_t = A_t (f_t -
f_t_des)``, ``w = A_r tau``), so that friction does not drag the hand and the
palm lies flat. The speed is limited (``max_speed``), so a force spike never
becomes a jump of the hand.

On a position-controlled robot the velocity is integrated into the joint
command; the force then follows the stiffness K between the commanded palm
and the force (the pad, the arm's servos and the IK in series, and the
body's motion): f_dot = K A (f_des - f), a first-order loop of rate K A,
identified on each run's force ramp (:mod:`balance_sim.metrics.force_loop`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench


def admittance_speed(f_des: float, f_measured: float, gain: float, max_speed: float) -> float:
    """Return the speed into the surface, m/s: ``clip(A (f_des - f), -vmax, vmax)``.

    Args:
        f_des: Desired normal force, N.
        f_measured: Measured normal force (surface on robot, positive pressing), N.
        gain: A, m/s per N (>= 0).
        max_speed: Speed limit, m/s (> 0).
    """
    v = gain * (f_des - f_measured)
    if not math.isfinite(v):
        return 0.0
    return min(max_speed, max(-max_speed, v))


def _clip(x: float, limit: float) -> float:
    """Return x clipped to [-limit, limit] as ``np.clip`` does (NaN stays NaN, +-inf clips)."""
    if x > limit:
        return limit
    if x < -limit:
        return -limit
    return x


@dataclass
class SurfaceAdmittance:
    """Admittance along the normal, compliance in the plane and about the tilt axes.

    Attributes:
        normal_gain: A along the normal, m/s per N.
        tangential_gain: A_t in the plane, m/s per N.
        rotational_gain: A_r about the contact x and y axes, rad/s per N m.
        max_speed: Limit of the linear speed (each axis), m/s.
        max_angular_speed: Limit of the angular speed (each axis), rad/s.
    """

    normal_gain: float
    tangential_gain: float
    rotational_gain: float
    max_speed: float
    max_angular_speed: float = 0.5

    def twist(
        self,
        wrench_local: Wrench,
        f_des: float,
        f_tangent_des: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the hand's (linear, angular) velocity in the contact frame.

        Args:
            wrench_local: Measured wrench of the surface on the robot, contact
                frame (z = normal into the robot), torque about the contact point.
            f_des: Desired normal force, N.
            f_tangent_des: Desired tangential force (x, y), contact frame, N
                (zero when None; the kinetic friction when sliding).

        Returns:
            (v, w): v in m/s, w in rad/s, both in the contact frame.
        """
        vx, vy, vz, wx, wy = self._rates(wrench_local, f_des, f_tangent_des)
        return np.array([vx, vy, vz]), np.array([wx, wy, 0.0])

    def twist_vector(
        self,
        wrench_local: Wrench,
        f_des: float,
        f_tangent_des: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """Return :meth:`twist`'s (v, w) as one (6,) array (linear first): an IK command's twist."""
        vx, vy, vz, wx, wy = self._rates(wrench_local, f_des, f_tangent_des)
        return np.array([vx, vy, vz, wx, wy, 0.0])

    def _rates(
        self,
        wrench_local: Wrench,
        f_des: float,
        f_tangent_des: NDArray[np.float64] | None,
    ) -> tuple[float, float, float, float, float]:
        """Return (vx, vy, vz, wx, wy) of the law; all 0 when one of them is not finite."""
        fx, fy, fz = np.asarray(wrench_local.force, dtype=float).tolist()
        tx, ty, _ = np.asarray(wrench_local.torque, dtype=float).tolist()
        if f_tangent_des is not None:
            ftx, fty = np.asarray(f_tangent_des, dtype=float).tolist()
            fx, fy = fx - ftx, fy - fty
        # into the surface is -z
        vz = -admittance_speed(f_des, fz, self.normal_gain, self.max_speed)
        vmax, wmax = self.max_speed, self.max_angular_speed
        vx = _clip(self.tangential_gain * fx, vmax)
        vy = _clip(self.tangential_gain * fy, vmax)
        wx = _clip(self.rotational_gain * tx, wmax)
        wy = _clip(self.rotational_gain * ty, wmax)
        isfinite = math.isfinite
        if not (isfinite(vx) and isfinite(vy) and isfinite(vz) and isfinite(wx) and isfinite(wy)):
            return 0.0, 0.0, 0.0, 0.0, 0.0
        return vx, vy, vz, wx, wy
