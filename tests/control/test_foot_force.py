import math

import pytest

from balance_sim.control.foot_force import FootForceDifference


def _law(**kw):
    base = dict(admittance=1e-4, damping=0.0, max_offset=0.01, max_speed=0.05)
    base.update(kw)
    return FootForceDifference(**base)


def test_underloaded_left_foot_goes_down():
    law = _law()
    # left carries 150 N, right 230 N, both should carry 190 N
    z_dot = law.update(150.0, 230.0, 190.0, 190.0, 0.005)
    assert z_dot == pytest.approx(1e-4 * 80.0)
    # left sole velocity -z_dot (down: presses harder), right +z_dot
    assert -z_dot < 0.0


def test_converges_on_two_springs():
    """Soles on springs of stiffness k: lowering the left sole by z (and raising
    the right by z) moves k z from right to left."""
    k, total, dt = 2.0e5, 380.0, 0.005
    law = _law(admittance=1e-4)
    bias = 60.0  # the body leans right: f_l - f_r = -60 N at z = 0
    for _ in range(2000):
        f_l = total / 2 - bias / 2 + k * law.z
        f_r = total / 2 + bias / 2 - k * law.z
        law.update(f_l, f_r, 200.0, 180.0, dt)
    f_l = total / 2 - bias / 2 + k * law.z
    f_r = total / 2 + bias / 2 - k * law.z
    assert f_l - f_r == pytest.approx(20.0, abs=1e-6)
    assert law.z == pytest.approx(80.0 / (2 * k), rel=1e-6)


def test_limits_and_damping():
    law = _law(admittance=5e-4, max_speed=0.01, max_offset=0.002)
    for _ in range(200):
        law.update(0.0, 400.0, 200.0, 200.0, 0.005)
    assert law.z == pytest.approx(0.002)  # offset limit
    law2 = _law(admittance=5e-4, max_speed=0.01)
    assert law2.update(0.0, 400.0, 200.0, 200.0, 0.005) == pytest.approx(0.01)  # speed limit
    # with no force error the damping brings z back to 0 at rate D
    law3 = _law(damping=2.0)
    law3.z = 0.004
    for _ in range(100):  # 0.5 s
        law3.update(190.0, 190.0, 190.0, 190.0, 0.005)
    assert law3.z == pytest.approx(0.004 * (1 - 2.0 * 0.005) ** 100, rel=1e-9)
    z = law3.z
    assert law3.update(math.nan, 0.0, 0.0, 0.0, 0.005) == 0.0  # a NaN reading never moves the feet
    assert law3.z == z
