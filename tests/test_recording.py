"""What a tick records: the centre of pressure and the tilt, against their definitions."""

import math

import numpy as np
import pytest

from balance_sim.balance.wrench import Wrench
from balance_sim.recording import COP_MIN_FZ_N, cop, tilt_deg


def test_cop_of_a_point_force_is_its_point():
    sole = np.array([0.1, -0.1, 0.0])
    point = np.array([0.13, -0.08, 0.0])  # 3 cm ahead, 2 cm to the left of the centre
    force = np.array([4.0, -2.0, 190.0])
    w = Wrench(force, np.cross(point - sole, force))  # torque about the sole's centre
    assert cop(sole, w) == pytest.approx((0.13, -0.08), abs=1e-12)


def test_no_cop_below_the_minimum_force():
    w = Wrench(np.array([0.0, 0.0, 0.5 * COP_MIN_FZ_N]), np.ones(3))
    assert all(math.isnan(c) for c in cop(np.zeros(3), w))


@pytest.mark.parametrize("angle_deg", [0.0, 0.5, 10.0, 90.0, 180.0])
def test_tilt_is_the_angle_from_vertical(angle_deg):
    a = math.radians(angle_deg)
    about_y = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    assert tilt_deg(about_y) == pytest.approx(angle_deg, abs=1e-6)
