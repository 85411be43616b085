"""com_lag and com_hysteresis on synthetic CoMs whose delay and gap are known."""

import math

import numpy as np
import pytest

from balance_sim.metrics.com import com_hysteresis, com_lag, ramp_mask

DT = 0.005
T = np.arange(0.0, 14.0, DT)
#: 0 -> 60 N over 3 s, hold 4 s, back to 0 over 3 s
FORCE = np.interp(T, [0, 2, 5, 9, 12, 14], [0, 0, 60, 60, 0, 0])
GAIN = 0.17 / 60.0  # m per N: the raw QP CoM's forward shift


def _raw():
    return 0.02 + GAIN * FORCE


def _delayed(x, tau):
    return np.interp(T - tau, T, x)


def test_ramp_mask_is_the_ticks_where_the_target_changes():
    m = ramp_mask(FORCE)
    assert not m[0] and not np.any(m[(T < 2.0) | ((T > 5.0) & (T < 9.0)) | (T > 12.0)])
    assert np.all(m[(T > 2.01) & (T < 4.99)]) and np.all(m[(T > 9.01) & (T < 11.99)])


@pytest.mark.parametrize("tau", [0.0, 0.1, 0.26, 0.475])
def test_the_lag_is_the_delay_of_the_com_behind_the_raw_target(tau):
    raw = _raw()
    com = _delayed(raw, tau)
    assert com_lag(T, com, raw, ramp_mask(FORCE)) == pytest.approx(tau, abs=1e-9)


def test_the_lag_reads_the_raw_target_not_a_smoothed_one():
    raw = _raw()
    smoothed = _delayed(raw, 0.3)
    com = _delayed(raw, 0.35)  # 0.05 s behind the smoothed target, 0.35 s behind the raw one
    assert com_lag(T, com, raw, ramp_mask(FORCE)) == pytest.approx(0.35, abs=1e-9)
    assert com_lag(T, com, smoothed, ramp_mask(FORCE)) == pytest.approx(0.05, abs=1e-9)


def test_the_lag_is_measured_over_the_ramps_only():
    raw = _raw()
    com = _delayed(raw, 0.2)
    com[(T > 5.5) & (T < 8.5)] += 0.01  # an offset in the hold moves nothing
    assert com_lag(T, com, raw, ramp_mask(FORCE)) == pytest.approx(0.2, abs=1e-9)


def test_the_lag_of_two_components_and_a_com_ahead_of_its_target():
    raw = np.column_stack([_raw(), -0.5 * _raw()])
    com = np.column_stack([_delayed(raw[:, 0], 0.15), _delayed(raw[:, 1], 0.15)])
    assert com_lag(T, com, raw, ramp_mask(FORCE)) == pytest.approx(0.15, abs=1e-9)
    ahead = _delayed(raw[:, 0], -0.2)  # leading: the least delay tried, 0
    assert com_lag(T, ahead, raw[:, 0], ramp_mask(FORCE)) == 0.0


def test_the_lag_is_nan_without_ramps_or_with_nan_data():
    raw = _raw()
    assert math.isnan(com_lag(T, raw, raw, np.zeros(len(T), dtype=bool)))
    bad = raw.copy()
    bad[500] = np.nan
    assert math.isnan(com_lag(T, raw, bad, ramp_mask(FORCE)))
    # a target that stays put (the fixed-CoM baseline) has no delay to find
    still = np.full(len(T), 0.02)
    assert math.isnan(com_lag(T, raw, still, ramp_mask(FORCE)))


def test_a_delayed_com_has_a_hysteresis_of_twice_its_delay_times_its_speed():
    tau = 0.4
    shift = _delayed(GAIN * FORCE, tau)
    speed = GAIN * 60.0 / 3.0
    got = com_hysteresis(FORCE, shift, 60.0)
    # away from the ramps' ends the up ramp sits v tau below, the down ramp v tau above
    assert got == pytest.approx(2 * speed * tau, rel=1e-6)


def test_a_com_on_the_force_has_no_hysteresis_and_the_gap_is_unsigned():
    assert com_hysteresis(FORCE, GAIN * FORCE, 60.0) == pytest.approx(0.0, abs=1e-12)
    # down ramp 5 mm lower than the up ramp at every force: 5 mm, whichever is lower
    shift = GAIN * FORCE - np.where(T > 9.0, 0.005, 0.0)
    assert com_hysteresis(FORCE, shift, 60.0) == pytest.approx(0.005, rel=1e-9)
    assert com_hysteresis(FORCE, -shift, 60.0) == pytest.approx(0.005, rel=1e-9)


def test_the_hysteresis_compares_the_same_force_not_the_same_time():
    # a down ramp twice as fast: the same forces come at other times
    t = np.arange(0.0, 12.0, DT)
    f = np.interp(t, [0, 2, 5, 9, 10.5, 12], [0, 0, 60, 60, 0, 0])
    assert com_hysteresis(f, GAIN * f, 60.0) == pytest.approx(0.0, abs=1e-12)


def test_the_hysteresis_is_nan_without_a_peak_or_a_down_ramp():
    assert math.isnan(com_hysteresis(FORCE, GAIN * FORCE, 70.0))
    up_only = np.clip(FORCE, 0, 60)
    up_only[T > 9.0] = 60.0
    assert math.isnan(com_hysteresis(up_only, GAIN * up_only, 60.0))
