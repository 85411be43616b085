import numpy as np
import pytest

from balance_sim.control.filters import ComSmoother, min_jerk

DT = 0.005


def test_the_slew_limit_moves_straight_at_max_speed():
    sm = ComSmoother(max_speed=0.1, filter_time=0.0, dt=DT)
    start, target = np.array([0.01, -0.02]), np.array([0.11, 0.08])
    sm.reset(start)
    direction = (target - start) / np.linalg.norm(target - start)
    for k in range(1, 200):  # 0.141 m at 0.1 m/s: 1.41 s = 282 ticks, still on the way
        out = sm.update(target)
        np.testing.assert_allclose(out, start + direction * 0.1 * DT * k, atol=1e-14)
    for _ in range(100):
        out = sm.update(target)
    np.testing.assert_array_equal(out, target)  # arrived, and stays there


def test_the_filter_lags_a_ramp_by_speed_times_its_time_constant():
    tau, speed = 0.5, 0.05
    sm = ComSmoother(max_speed=1.0, filter_time=tau, dt=DT)
    sm.reset(np.zeros(2))
    for k in range(1, 2001):  # 10 s: twenty time constants
        sm.update(np.array([speed * DT * k, 0.0]))
    assert sm.slewed[0] - sm.value[0] == pytest.approx(speed * tau, rel=1e-6)
    # and settles on a held target
    for _ in range(4000):
        sm.update(sm.slewed.copy())
    np.testing.assert_allclose(sm.value, sm.slewed, atol=1e-12)


def test_min_jerk_starts_and_ends_at_rest():
    s = np.linspace(0.0, 1.0, 2001)
    y = np.array([min_jerk(x) for x in s])
    assert y[0] == 0.0 and y[-1] == 1.0 and min_jerk(-1.0) == 0.0 and min_jerk(2.0) == 1.0
    v = np.gradient(y, s)
    a = np.gradient(v, s)
    assert abs(v[0]) < 1e-5 and abs(v[-1]) < 1e-5
    assert abs(a[1]) < 0.1 and abs(a[-2]) < 0.1  # the peak is 10 / sqrt(3) = 5.8
    assert np.all(np.diff(y) >= 0.0)  # monotone
    assert min_jerk(0.5) == pytest.approx(0.5)  # symmetric about the middle
