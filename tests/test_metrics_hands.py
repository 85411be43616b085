"""The hands table of metrics.json on a synthetic series whose figures are known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_sim.logging.series import RunSeries
from balance_sim.metrics.hands import hands_table, predicted_com_shift_hands
from balance_sim.metrics.run import check_success

DT = 0.005


def _series() -> RunSeries:
    """Two hands: right 30 N peak, measured +0.5 N and +-1 N alternating in the hold;
    left 20 N peak, measured -1 N in the hold; the right palm at 1.1 m, the left at 0.9 m."""
    s = RunSeries(capacity=16)
    t = np.arange(0.0, 4.0, DT)
    for k, tk in enumerate(t):
        ramp = min(1.0, max(0.0, tk - 1.0))  # 0 before 1 s, 1 from 2 s
        right, left = 30.0 * ramp, 20.0 * ramp
        hold = ramp == 1.0
        wobble = 1.0 if k % 2 == 0 else -1.0
        s.append(
            float(tk),
            {
                "hand/right_hand/force_target": right,
                "hand/right_hand/force_measured": right + (0.5 + wobble if hold else 0.0),
                "hand/right_hand/palm_gt": (0.5, -0.2, 1.1 + 0.1),
                "hand/left_hand/force_target": left,
                "hand/left_hand/force_measured": left - (1.0 if hold else 0.0),
                "hand/left_hand/palm_gt": (0.5, 0.2, 0.9 + 0.1),
            },
        )
    return s


def test_each_hand_has_its_own_hold_figures():
    s = _series()
    table = hands_table(
        lambda n: np.asarray(s[n]), [("right_hand", 30.0), ("left_hand", 20.0)], 0.1
    )
    right, left = table["right_hand"], table["left_hand"]
    assert right["target_force_N"] == 30.0 and left["target_force_N"] == 20.0
    # the hold: 2 s to 4 s, an even number of ticks, so the +-1 N wobble averages out
    assert right["hold_force_mean_N"] == pytest.approx(30.5, abs=1e-9)
    assert right["hold_force_rmse_N"] == pytest.approx(math.sqrt((1.5**2 + 0.5**2) / 2), abs=1e-9)
    assert left["hold_force_mean_N"] == pytest.approx(19.0, abs=1e-9)
    assert left["hold_force_rmse_N"] == pytest.approx(1.0, abs=1e-9)
    # the palm height above the soles (at 0.1 m) while its target is above 0
    assert right["hand_height_m"] == pytest.approx(1.1, abs=1e-12)
    assert left["hand_height_m"] == pytest.approx(0.9, abs=1e-12)


def test_the_statics_com_shift_sums_the_hands_moments():
    # 39 kg: (1.1 m * 30 N + 0.9 m * 20 N) / (39 kg * 9.81 m/s^2)
    shift = predicted_com_shift_hands(39.0, 9.81, [30.0, 20.0], [1.1, 0.9])
    assert shift == pytest.approx((33.0 + 18.0) / (39.0 * 9.81), rel=1e-12)


def test_a_criterion_reaches_into_the_hands_table():
    metrics = {"status": "ok", "hands": {"left_hand": {"hold_force_mean_N": 27.5}}}
    bounds = {"hands.left_hand.hold_force_mean_N": (28.0, 32.0)}
    assert check_success(metrics, bounds) == {
        "hands.left_hand.hold_force_mean_N": "hands.left_hand.hold_force_mean_N = 27.5 < 28"
    }
    missing = {"hands.right_hand.hold_force_mean_N": (28.0, 32.0)}
    assert check_success(metrics, missing) == {
        "hands.right_hand.hold_force_mean_N": "hands.right_hand.hold_force_mean_N is None"
    }
