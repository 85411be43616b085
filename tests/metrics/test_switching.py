"""The switching figures of a scheduled contact, on a synthetic run whose errors are placed."""

from __future__ import annotations

import numpy as np
import pytest

from balance_sim.metrics.switching import switch_figures

DT = 0.005


def _run():
    """A run: prescribed, sliding from 2 s, fixed from 4 s, sliding from 6 s, fixed from 8 s."""
    t = np.arange(0.0, 10.0, DT)
    mode = np.select([t < 2, t < 4, t < 6, t < 8], [1.0, 2.0, 0.0, 2.0], 0.0)
    force = np.full(len(t), 30.0)
    force[np.abs(t - 4.05) < DT / 2] += 2.0  # 50 ms after the switch at 4 s: counts
    force[np.abs(t - 5.0) < DT / 2] += 5.0  # 1 s from any switch: does not
    com = np.zeros((len(t), 2))
    com[t >= 6.02, 1] += 0.003  # a 3 mm step 20 ms after the switch at 6 s: counts
    com[t >= 5.0, 0] += 0.010  # a 10 mm step far from a switch: does not
    palm = np.zeros((len(t), 2))
    palm[:, 0] = np.where(t < 2, 0.01 * t, 0.02)  # drifts 20 mm before the first move: not fixed
    fixed = (t >= 4) & (t < 6)
    palm[fixed, 1] = 0.0005 * (t[fixed] - 4.0)  # 1 mm over the fixed phase after the move
    palm[t >= 9.5, 1] = 0.05  # off the wall after the hold: not counted
    hold = t < 9.5
    return t, mode, force, com, palm, hold


def test_each_figure_sees_its_own_error_and_nothing_else():
    fig = switch_figures(*_run())
    assert fig.mode_switches == 4
    assert fig.switch_force_jump_max_N == pytest.approx(2.0, abs=1e-12)
    assert fig.switch_com_step_max_m == pytest.approx(0.003, abs=1e-12)
    assert fig.fixed_drift_max_m == pytest.approx(0.0005 * (6.0 - DT - 4.0), abs=1e-9)


def test_a_wider_window_catches_the_far_errors():
    fig = switch_figures(*_run(), window=1.0)
    assert fig.switch_force_jump_max_N == pytest.approx(5.0, abs=1e-12)
    assert fig.switch_com_step_max_m == pytest.approx(0.010, abs=1e-12)


def test_a_run_without_a_switch_has_no_switch_figures():
    t, _, force, com, palm, hold = _run()
    fig = switch_figures(t, np.ones(len(t)), force, com, palm, hold)
    assert fig.mode_switches == 0
    assert np.isnan(fig.switch_force_jump_max_N) and np.isnan(fig.fixed_drift_max_m)
