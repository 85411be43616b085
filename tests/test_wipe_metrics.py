"""The wiping figures on synthetic signals."""

import numpy as np
import pytest

from balance_sim.cli import main
from balance_sim.metrics import wipe_figures


def _signals():
    t = np.arange(0.0, 10.0, 0.005)
    active = ((t >= 2.0) & (t < 8.0)).astype(float)
    sliding = active.copy()
    target = np.full_like(t, 30.0)
    measured = 30.0 + np.where(t < 3.0, 5.0, 1.0) * np.sin(2 * np.pi * 3 * t)
    path = np.column_stack([0.1 * t, np.full_like(t, 1.1)])
    palm = path + np.column_stack([np.full_like(t, 0.003), np.full_like(t, 0.004)])
    tangential = np.column_stack([np.zeros_like(t), -0.3 * measured])
    com_y = 0.01 * np.sin(t)
    return t, target, measured, active, sliding, path, palm, tangential, com_y


def test_wipe_figures_on_known_signals():
    t, target, measured, active, sliding, path, palm, tangential, com_y = _signals()
    fig = wipe_figures(
        t, target, measured, active, sliding, path, palm, tangential,
        np.full_like(t, 0.3), np.full_like(t, 0.28), com_y,
    )  # fmt: skip
    assert fig.sliding_time_s == pytest.approx(6.0, abs=1e-9)
    # window from 3 s: amplitude 1 sine -> rmse 1/sqrt(2), mean 30
    assert fig.sliding_force_mean_N == pytest.approx(30.0, abs=0.01)
    assert fig.sliding_force_rmse_N == pytest.approx(1 / np.sqrt(2), rel=0.01)
    assert fig.onset_force_error_max_N == pytest.approx(5.0, rel=0.01)
    assert fig.path_rmse_m == pytest.approx(0.005, abs=1e-12)
    assert fig.friction_ratio_measured == pytest.approx(0.3, rel=1e-9)
    assert fig.friction_estimate_final == pytest.approx(0.28)
    on = active > 0.5
    assert fig.com_y_range_m == pytest.approx(np.ptp(com_y[on]))


def test_no_sliding_gives_nan():
    t, target, measured, _active, _sliding, path, palm, tangential, com_y = _signals()
    zero = np.zeros_like(t)
    fig = wipe_figures(t, target, measured, zero, zero, path, palm, tangential, zero, zero, com_y)
    assert fig.sliding_time_s == 0.0
    assert np.isnan(fig.sliding_force_mean_N) and np.isnan(fig.path_rmse_m)


def test_cli_rejects_a_negative_force(capsys):
    assert main(["wipe", "--force", "-1", "--no-log"]) == 2
    assert "--force" in capsys.readouterr().err


def test_the_friction_estimate_error_is_relative_to_the_wall():
    from balance_sim.metrics.wipe import friction_estimate_error

    assert friction_estimate_error(0.33, 0.3) == pytest.approx(0.1)
    assert friction_estimate_error(0.27, 0.3) == pytest.approx(0.1)
    assert friction_estimate_error(0.5, 0.3) == pytest.approx(2.0 / 3.0)
    assert np.isnan(friction_estimate_error(0.3, 0.0))
