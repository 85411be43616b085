import math

import numpy as np
import pytest

from balance_sim.control.filters import ComReference, min_jerk

DT = 0.005


def _ref(max_speed=0.0, feed_time=0.0, stiffness=60.0, zeta=1.0):
    ref = ComReference(stiffness, zeta, max_speed, feed_time, DT)
    ref.reset(np.zeros(2))
    return ref


def test_without_feed_forward_a_ramp_is_followed_d_over_k_behind():
    speed = 0.05
    ref = _ref()
    for k in range(1, 2001):  # 10 s: the transient (sqrt(60) = 7.7 /s) long gone
        ref.update(np.array([speed * DT * k, -speed * DT * k]))
    lag_time = 2.0 / math.sqrt(60.0)  # D / K = 2 zeta sqrt(K) / K
    u = speed * DT * 2000
    # semi-implicit Euler: the lag of the discrete system, to a tick's share
    assert u - ref.value[0] == pytest.approx(speed * lag_time, rel=0.02)
    assert ref.value[1] == pytest.approx(-ref.value[0], rel=1e-12)
    np.testing.assert_allclose(ref.velocity, [speed, -speed], rtol=1e-6)


def test_the_fed_forward_velocity_removes_the_ramp_s_lag():
    speed = 0.05
    for feed_time in (0.0, 0.3):
        ref = _ref(max_speed=0.1, feed_time=feed_time)
        for k in range(1, 2001):
            ref.update(np.array([speed * DT * k, 0.0]))
        # to one tick's travel (the semi-implicit step puts x one tick ahead)
        assert abs(speed * DT * 2000 - ref.value[0]) <= speed * DT + 1e-9


def test_a_step_is_followed_without_overshoot_and_settles():
    for zeta in (1.0, 2.0):
        ref = _ref(max_speed=0.1, feed_time=0.3, zeta=zeta)
        xs = [ref.update(np.array([0.02, 0.0]))[0] for _ in range(1000)]
        assert max(xs) <= 0.02 + 1e-12  # the fed-forward jump is capped, no overshoot
        assert xs[-1] == pytest.approx(0.02, abs=1e-6)
    # critically damped, K = 60: 63 % of the step after about 2.15 / sqrt(K) = 0.28 s
    ref = _ref()
    xs = np.array([ref.update(np.array([1.0, 0.0]))[0] for _ in range(400)])
    t63 = (np.argmax(xs >= 1 - math.exp(-1)) + 1) * DT
    assert t63 == pytest.approx(2.146 / math.sqrt(60.0), rel=0.05)


def test_a_jump_of_the_target_is_fed_forward_at_most_max_speed():
    ref = _ref(max_speed=0.1, feed_time=0.0)
    ref.update(np.zeros(2))
    ref.update(np.array([0.5, 0.0]))  # a jump of 0.5 m in one tick
    d = 2.0 * math.sqrt(60.0)
    # v = dt (K (u - x) + D (clip(u') - v)) from rest
    assert ref.velocity[0] == pytest.approx(DT * (60.0 * 0.5 + d * 0.1), rel=1e-12)


def test_reset_starts_at_rest_without_a_previous_target():
    ref = _ref(max_speed=0.1, feed_time=0.3)
    for k in range(100):
        ref.update(np.array([0.001 * k, 0.0]))
    ref.reset(np.array([0.3, 0.1]))
    np.testing.assert_array_equal(ref.velocity, [0.0, 0.0])
    np.testing.assert_array_equal(ref.feed, [0.0, 0.0])
    out = ref.update(np.array([0.3, 0.1]))  # no u' from before the reset
    np.testing.assert_array_equal(out, [0.3, 0.1])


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
