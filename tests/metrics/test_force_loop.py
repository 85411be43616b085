"""The force loop's identification recovers the stiffness of a simulated first-order loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_sim.metrics.force_loop import force_loop_figures, ramp_window

DT = 0.005


def _loop(
    k_eff: float,
    k_pad: float,
    gain: float,
    ramp: float = 3.0,
    peak: float = 30.0,
    drift: float = 0.0,
):
    """A palm on a wall: x_cmd integrates A (f_des - f) + drift; f = K_eff x_cmd; x_pad = f / K_pad.

    ``drift``: a palm speed into the wall that the admittance did not command, m/s.
    """
    t = np.arange(0.0, 1.0 + ramp + 2.0, DT)
    target = np.clip((t - 1.0) / ramp, 0.0, 1.0) * peak
    f = np.zeros_like(t)
    x_cmd = 0.0
    for i in range(1, len(t)):
        x_cmd += DT * (gain * (target[i - 1] - f[i - 1]) + drift)
        f[i] = k_eff * x_cmd
    return t, target, f, 0.3 + f / k_pad


@pytest.mark.parametrize(("k_eff", "gain"), [(2841.0, 0.003), (1500.0, 0.004), (6000.0, 0.002)])
def test_the_stiffness_and_rate_of_a_first_order_loop_are_recovered(k_eff, gain):
    t, target, f, x = _loop(k_eff, 12_000.0, gain)
    fig = force_loop_figures(t, target, f, x, gain)
    # the simulated loop is discrete (Euler, K A dt <= 0.06): it differs from the
    # continuous one the identification assumes by under 2 %
    assert fig.force_loop_stiffness_N_per_m == pytest.approx(k_eff, rel=0.02)
    assert fig.force_loop_rate_per_s == pytest.approx(k_eff * gain, rel=0.02)
    assert fig.force_loop_lag_N == pytest.approx(10.0 / (k_eff * gain), rel=0.02)
    assert fig.palm_pad_stiffness_N_per_m == pytest.approx(12_000.0, rel=1e-9)


def test_a_stiffer_loop_lags_less():
    soft = force_loop_figures(*_loop(2000.0, 1e4, 0.003), 0.003)
    stiff = force_loop_figures(*_loop(4000.0, 1e4, 0.003), 0.003)
    assert stiff.force_loop_lag_N == pytest.approx(soft.force_loop_lag_N / 2, rel=0.03)


def test_a_palm_drift_into_the_wall_takes_drift_over_gain_off_the_lag():
    """v_d = 1 mm/s at A = 0.003 m/s per N: the lag 10 / (K A) = 1.17 N loses 0.33 N."""
    k_eff, gain, drift = 2841.0, 0.003, 0.001
    still = force_loop_figures(*_loop(k_eff, 12_000.0, gain), gain)
    drifting = force_loop_figures(*_loop(k_eff, 12_000.0, gain, drift=drift), gain)
    shift = still.force_loop_lag_N - drifting.force_loop_lag_N
    assert shift == pytest.approx(drift / gain, rel=0.02)
    # counted as stiffness: K identified = r / (A (e - v_d / A))
    assert drifting.force_loop_stiffness_N_per_m > 1.3 * k_eff


def test_the_window_is_the_second_half_of_the_longest_ramp():
    t = np.arange(0.0, 10.0, DT)
    # a short rise at the ramp's rate first (a preload), the ramp, a shorter one
    target = np.interp(t, [0, 0.2, 0.4, 1, 4, 6, 7, 8, 10], [0, 0, 2, 2, 32, 32, 42, 42, 0])
    w = ramp_window(t, target)
    assert t[w].min() == pytest.approx(2.5, abs=2 * DT)
    assert t[w].max() == pytest.approx(4.0, abs=2 * DT)


def test_without_a_ramp_every_figure_is_nan():
    t = np.arange(0.0, 2.0, DT)
    fig = force_loop_figures(t, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t), 0.003)
    assert all(math.isnan(v) for v in vars(fig).values())
