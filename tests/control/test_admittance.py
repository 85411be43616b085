import math

import numpy as np
import pytest

from balance_sim.balance.wrench import Wrench
from balance_sim.control.admittance import SurfaceAdmittance, admittance_speed


def test_speed_is_gain_times_force_error_into_the_surface():
    # too little force: move in; too much: move out
    assert admittance_speed(60.0, 50.0, 0.003, 1.0) == pytest.approx(0.03)
    assert admittance_speed(60.0, 70.0, 0.003, 1.0) == pytest.approx(-0.03)
    assert admittance_speed(60.0, 60.0, 0.003, 1.0) == 0.0


def test_speed_is_rate_limited_and_never_nan():
    assert admittance_speed(60.0, 0.0, 0.003, 0.05) == pytest.approx(0.05)
    assert admittance_speed(0.0, 500.0, 0.003, 0.05) == pytest.approx(-0.05)
    assert admittance_speed(60.0, math.nan, 0.003, 0.05) == 0.0


def test_closed_loop_on_a_spring_wall_converges_at_rate_k_a():
    """A palm on a wall of stiffness K: f = K max(0, x - x_wall); the law gives
    f_dot = K A (f_des - f), a first-order loop of rate K A."""
    K, A, dt, f_des = 3000.0, 0.003, 0.005, 60.0
    adm = SurfaceAdmittance(A, 0.0, 0.0, max_speed=1.0)
    x = 0.0  # palm just touching, x into the wall
    forces = []
    for _ in range(400):
        f = K * max(0.0, x)
        v, _ = adm.twist(Wrench(np.array([0.0, 0.0, f]), np.zeros(3)), f_des)
        x += -v[2] * dt  # local -z is into the wall
        forces.append(K * max(0.0, x))
    forces = np.array(forces)
    assert forces[-1] == pytest.approx(f_des, rel=1e-6)
    # discrete first-order loop: error shrinks by (1 - K A dt) per tick
    rate = K * A
    k = 40
    expected = f_des * (1.0 - (1.0 - rate * dt) ** (k + 1))
    assert forces[k] == pytest.approx(expected, rel=1e-9)


def test_tangential_compliance_yields_to_friction_and_tilt_to_torque():
    adm = SurfaceAdmittance(0.003, 0.002, 0.05, max_speed=0.1)
    w = Wrench(np.array([10.0, -5.0, 60.0]), np.array([0.4, -0.2, 1.0]))
    v, om = adm.twist(w, 60.0)
    # moves along the tangential force (yields), no normal motion at f = f_des
    np.testing.assert_allclose(v, [0.02, -0.01, 0.0])
    # rotates along the tilt torque; the yaw about the normal is left alone
    np.testing.assert_allclose(om, [0.02, -0.01, 0.0])
    # a desired tangential force (kinetic friction when sliding) is not yielded to
    v2, _ = adm.twist(w, 60.0, np.array([10.0, -5.0]))
    np.testing.assert_allclose(v2, 0.0, atol=1e-15)


def _numpy_twist(adm, force, torque, f_des, ft_des):
    """The law written with numpy arrays (the reference the float code must equal)."""
    v = np.zeros(3)
    v[2] = -admittance_speed(f_des, float(force[2]), adm.normal_gain, adm.max_speed)
    v[:2] = np.clip(adm.tangential_gain * (force[:2] - ft_des), -adm.max_speed, adm.max_speed)
    w = np.zeros(3)
    w[:2] = np.clip(adm.rotational_gain * torque[:2], -adm.max_angular_speed, adm.max_angular_speed)
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(w))):
        return np.zeros(3), np.zeros(3)
    return v, w


def test_the_twist_equals_the_numpy_law_bit_for_bit_nan_and_inf_included():
    rng = np.random.default_rng(3)
    adm = SurfaceAdmittance(0.003, 0.002, 0.05, max_speed=0.1)
    specials = [math.nan, math.inf, -math.inf, 0.0, -0.0]
    for k in range(400):
        force = rng.normal(0.0, 80.0, 3)
        torque = rng.normal(0.0, 5.0, 3)
        if k % 4 == 0:  # a special value somewhere
            (force if k % 8 == 0 else torque)[rng.integers(3)] = specials[k % 5]
        ft_des = rng.normal(0.0, 10.0, 2) if k % 2 else None
        v, w = adm.twist(Wrench(force, torque), 60.0, ft_des)
        ref_v, ref_w = _numpy_twist(
            adm, force, torque, 60.0, np.zeros(2) if ft_des is None else ft_des
        )
        np.testing.assert_array_equal(v, ref_v)
        np.testing.assert_array_equal(w, ref_w)
        # the IK's (6,) twist: (v, w), the yaw rate 0
        vec = adm.twist_vector(Wrench(force, torque), 60.0, ft_des)
        np.testing.assert_array_equal(vec, np.concatenate([ref_v, ref_w]))
        assert vec.shape == (6,) and vec[5] == 0.0
        assert np.all(np.isfinite(v)) and np.all(np.isfinite(w))
    # an infinite torque saturates the tilt rate (as np.clip does), a NaN one zeroes the twist
    _, w = adm.twist(Wrench(np.array([0.0, 0.0, 60.0]), np.array([math.inf, 0.0, 0.0])), 60.0)
    assert w[0] == adm.max_angular_speed
    v, w = adm.twist(Wrench(np.array([0.0, 0.0, 50.0]), np.array([math.nan, 0.0, 0.0])), 60.0)
    np.testing.assert_array_equal(np.concatenate([v, w]), 0.0)
