"""What a tick records: the centre of pressure and the tilt, against their definitions."""

import math

import numpy as np
import pytest

from balance_sim.recording import COP_MIN_FZ_N, cop, horizontal_distance, tilt_deg


def test_cop_of_a_point_force_is_its_point():
    sole = np.array([0.1, -0.1, 0.0])
    point = np.array([0.13, -0.08, 0.0])  # 3 cm ahead, 2 cm to the left of the centre
    force = np.array([4.0, -2.0, 190.0])
    tx, ty, _ = np.cross(point - sole, force)  # torque about the sole's centre
    assert cop(sole[0], sole[1], force[2], tx, ty) == pytest.approx((0.13, -0.08), abs=1e-12)


def test_no_cop_below_the_minimum_force():
    assert all(math.isnan(c) for c in cop(0.0, 0.0, 0.5 * COP_MIN_FZ_N, 1.0, 1.0))


@pytest.mark.parametrize("angle_deg", [0.0, 0.5, 10.0, 90.0, 180.0])
def test_tilt_is_the_angle_from_vertical(angle_deg):
    a = math.radians(angle_deg)
    about_y = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    z_axis = about_y[:, 2]
    assert tilt_deg(float(z_axis[2])) == pytest.approx(angle_deg, abs=1e-6)


def test_horizontal_distance_ignores_height():
    assert horizontal_distance([0.3, 0.4, 5.0], [0.0, 0.0, -1.0]) == pytest.approx(0.5, rel=1e-15)
