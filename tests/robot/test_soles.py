"""The soles' readings: the CoP is where the resultant force acts on the sole plane."""

from __future__ import annotations

import numpy as np
import pytest

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import InputError
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.robot.soles import contact_threshold, read_soles


def measurements(wrenches: dict[str, Wrench]) -> Measurements:
    imu = ImuReading(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), np.zeros(3))
    n = len(HRP4.joints)
    return Measurements(0.0, np.zeros(n), np.zeros(n), imu, wrenches)


def at_point(force, point, free_torque_z=0.0) -> Wrench:
    """The wrench about the sole centre of ``force`` applied at ``point`` (sole frame)."""
    f = np.asarray(force, dtype=float)
    return Wrench(f, np.cross(point, f) + np.array([0.0, 0.0, free_torque_z]))


def test_the_cop_is_the_point_where_the_force_acts():
    rng = np.random.default_rng(0)
    for _ in range(50):
        right = np.array([*rng.uniform(-0.1, 0.1, 2), 0.0])
        left = np.array([*rng.uniform(-0.1, 0.1, 2), 0.0])
        f_r = [*rng.normal(scale=20.0, size=2), rng.uniform(2.0, 400.0)]
        f_l = [*rng.normal(scale=20.0, size=2), rng.uniform(2.0, 400.0)]
        soles = read_soles(
            measurements(
                {
                    "r_sole": at_point(f_r, right, rng.normal()),
                    "l_sole": at_point(f_l, left, rng.normal()),
                }
            )
        )
        np.testing.assert_allclose(soles.normal_forces, [f_r[2], f_l[2]], rtol=0, atol=0)
        np.testing.assert_allclose(soles.cops, [right[:2], left[:2]], rtol=0, atol=1e-12)


def test_a_missing_sensor_or_a_light_touch_gives_the_sole_centre():
    light = at_point([0.0, 0.0, 0.9], [0.05, 0.02, 0.0])
    soles = read_soles(measurements({"l_sole": light}))
    np.testing.assert_array_equal(soles.normal_forces, [0.0, 0.9])
    np.testing.assert_array_equal(soles.cops, np.zeros((2, 2)))


def test_stance_is_the_soles_above_the_threshold_sorted():
    soles = read_soles(
        measurements(
            {
                "r_sole": at_point([0.0, 0.0, 150.0], np.zeros(3)),
                "l_sole": at_point([0.0, 0.0, 20.0], np.zeros(3)),
            }
        )
    )
    assert soles.stance(20.0) == ("r_sole",)  # strictly above
    assert soles.stance(19.9) == ("l_sole", "r_sole")
    assert soles.loaded(19.9).tolist() == [True, True]
    assert soles.forces() == {"r_sole": 150.0, "l_sole": 20.0}


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan")])
def test_the_contact_threshold_must_be_a_positive_force(bad):
    with pytest.raises(InputError, match=r"'contact_threshold_N': .* positive force in N; got"):
        contact_threshold(bad)
    assert contact_threshold(12) == 12.0
