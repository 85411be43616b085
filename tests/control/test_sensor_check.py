"""Force-sensor plausibility checks: stuck readings, palm force against the feet's."""

import math

import numpy as np
import pytest

from balance_sim.control.sensor_check import (
    ConsistencyCheck,
    StuckDetector,
    gyro_gap,
)
from balance_sim.control.sensor_check import feet_normal_force as _feet_normal_force


def feet_normal_force(feet, normal):
    """The estimate from 3-vectors (world forces, the palm normal)."""
    return _feet_normal_force(tuple((f[0], f[1]) for f in feet), normal[0], normal[1])


DT = 0.005


def test_stuck_after_n_identical_loaded_readings():
    det = StuckDetector(ticks=5)
    rng = np.random.default_rng(0)
    for _ in range(50):  # a noisy live reading never repeats
        assert not det.update(rng.normal(size=6), loaded=True)
    frozen = rng.normal(size=6)
    flags = [det.update(frozen.copy(), loaded=True) for _ in range(6)]
    assert flags == [False, False, False, False, True, True]  # the 5th identical reading


def test_an_unloaded_sensor_may_repeat():
    det = StuckDetector(ticks=5)
    assert not any(det.update(np.zeros(6), loaded=False) for _ in range(20))
    # one ulp of change is a live sensor
    x = np.ones(6)
    det.reset()
    for _ in range(20):
        x = np.nextafter(x, 2.0)
        assert not det.update(x, loaded=True)


def test_feet_normal_force_balances_the_palm():
    # the wall pushes the robot along -x (palm normal into the robot): the feet push +x
    normal = np.array([-1.0, 0.0, 0.0])
    feet = [np.array([25.0, 1.0, 200.0]), np.array([35.0, -1.0, 180.0])]
    assert feet_normal_force(feet, normal) == pytest.approx(60.0)
    assert math.isnan(feet_normal_force(feet, np.array([0.0, 0.0, 1.0])))


def test_feet_normal_force_is_the_vector_formula():
    rng = np.random.default_rng(3)
    for _ in range(200):
        feet = [rng.normal(scale=50.0, size=3) for _ in range(2)]
        normal = rng.normal(size=3)
        total = np.sum(feet, axis=0)
        n = np.array([normal[0], normal[1], 0.0])
        expected = float(-(total @ n) / np.linalg.norm(n))
        # to round-off: numpy's dot may fuse the multiply-adds
        assert feet_normal_force(feet, normal) == pytest.approx(expected, rel=1e-14, abs=1e-12)


def test_stuck_reading_as_force_and_torque_parts_is_the_six_vector():
    rng = np.random.default_rng(4)
    whole, parts = StuckDetector(ticks=3), StuckDetector(ticks=3)
    readings = [rng.normal(size=6) for _ in range(5)] + [np.ones(6)] * 4
    for r in readings:
        assert whole.update(r, loaded=True) == parts.update((r[:3], r[3:]), loaded=True)
    assert parts.repeats == 3


def test_consistency_flags_a_persistent_gap_only():
    check = ConsistencyCheck(DT, threshold=5.0, window=0.2, persist=0.5)
    n = 0
    # 2 N of disagreement for 3 s: never
    for _ in range(600):
        assert not check.update(62.0, 60.0, active=True)
    assert check.gap == pytest.approx(2.0)
    # a 40 N disagreement for 0.2 s (a push on the torso): not a sensor fault
    for _ in range(40):
        assert not check.update(100.0, 60.0, active=True)
    for _ in range(200):
        assert not check.update(60.0, 60.0, active=True)
    # a 10 N bias: flagged once the 0.2 s mean has been above 5 N for 0.5 s
    while not check.update(70.0, 60.0, active=True):
        n += 1
        assert n < 1000
    # the mean crosses 5 N half-way through the window, then 0.5 s
    assert (n + 1) * DT == pytest.approx(0.1 + 0.5, abs=2 * DT)


def test_consistency_restarts_when_inactive():
    check = ConsistencyCheck(DT)
    for _ in range(100):
        check.update(70.0, 60.0, active=True)
    assert not check.update(70.0, 60.0, active=False)
    assert math.isnan(check.gap)


def test_stuck_compares_the_values_whatever_the_arrays_layout():
    rng = np.random.default_rng(6)
    rows = rng.normal(size=(2, 6))
    strided, packed = StuckDetector(ticks=2), StuckDetector(ticks=2)
    # a column of a matrix (strided) and its contiguous copy: the same bytes
    assert not strided.update((rows[:, 0], rows[:, 1]), loaded=True)
    assert not packed.update((rows[:, 0].copy(), rows[:, 1].copy()), loaded=True)
    assert strided.update((rows[:, 0].copy(), rows[:, 1].copy()), loaded=True)
    assert packed.update((rows[:, 0], rows[:, 1]), loaded=True)
    # one bit of difference is a new reading
    nudged = rows[:, 1].copy()
    nudged[0] = np.nextafter(nudged[0], np.inf)
    assert not strided.update((rows[:, 0], nudged), loaded=True)
    assert strided.repeats == 0


def test_consistency_inactive_again_and_again_stays_reset_then_restarts_from_scratch():
    check, fresh = ConsistencyCheck(DT, persist=0.1), ConsistencyCheck(DT, persist=0.1)
    for _ in range(100):
        check.update(70.0, 60.0, active=True)
    for _ in range(3):  # the first inactive tick resets, the next ones find it reset
        assert not check.update(70.0, 60.0, active=False)
        assert math.isnan(check.gap) and not check._values
        assert check._sum == 0.0 and check._above == 0.0
    # the history is gone: it behaves as a new check, tick for tick
    for _ in range(100):
        assert check.update(70.0, 60.0, active=True) == fresh.update(70.0, 60.0, active=True)
        assert check.gap == fresh.gap or (math.isnan(check.gap) and math.isnan(fresh.gap))
    assert check.update(70.0, 60.0, active=True)  # 10 N for longer than persist


def test_gyro_gap_is_zero_when_the_base_turns_against_the_fixed_soles():
    from balance_sim.control.sensor_check import gyro_gap, kinematic_gyro

    rates = [(0.01, -0.02, 0.003), (0.011, -0.019, 0.002)]
    gyro = kinematic_gyro(rates)  # the base turns at minus the soles' mean rate
    assert gyro == pytest.approx((-0.0105, 0.0195, -0.0025), abs=1e-15)
    assert gyro_gap(gyro, rates) == pytest.approx(0.0, abs=1e-15)
    biased = (gyro[0] + 0.05, gyro[1], gyro[2])
    assert gyro_gap(biased, rates) == pytest.approx(0.05, abs=1e-12)
    assert math.isnan(gyro_gap(gyro, []))


def test_weight_gap():
    from balance_sim.control.sensor_check import weight_gap

    assert weight_gap([200.0, 182.59, 0.0], 39.0, 9.81) == pytest.approx(0.0, abs=1e-9)
    assert weight_gap([230.0, 182.59, -1.0], 39.0, 9.81) == pytest.approx(29.0, abs=1e-9)


def test_two_sole_gyro_gap_matches_the_mean_formula():
    rng = np.random.default_rng(4)
    for _ in range(200):
        gyro = rng.normal(size=3)
        rates = [tuple(rng.normal(size=3).tolist()) for _ in range(2)]
        mean = np.mean(np.array(rates), axis=0)
        assert gyro_gap(gyro, rates) == pytest.approx(float(np.linalg.norm(gyro + mean)), 1e-14)
    # a NaN gyro gives NaN
    assert math.isnan(gyro_gap((math.nan, 0.0, 0.0), [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0)]))


def test_stuck_detector_compares_float32_and_views_as_float64():
    det = StuckDetector(ticks=2)
    base = np.arange(6.0)
    assert not det.update((base[:3], base[3:]), loaded=True)
    # the same values through a float32 array and a strided view: the same bytes
    assert det.update((base[:3].astype(np.float32), base[::-1][::-1][3:]), loaded=True)
