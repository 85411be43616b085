"""Both palms on the wall (scenarios/push_wall_two_hands.toml): each hand's force, the CoM shift."""

from __future__ import annotations

import numpy as np
import pytest

from balance_sim.runner import run_scenario
from balance_sim.scenario import SCENARIO_DIR, load_scenario


@pytest.mark.slow
def test_two_palms_hold_their_forces_and_the_com_shifts_by_the_sum_of_their_moments():
    loaded = load_scenario(SCENARIO_DIR / "push_wall_two_hands.toml")
    res = run_scenario(loaded, out_dir=None, log=False, progress=False)
    m, s = res.metrics, res.series
    assert m["status"] == "ok" and m["success"]["passed"]
    hands = m["hands"]
    assert list(hands) == ["right_hand", "left_hand"]
    for name in hands:
        h = hands[name]
        assert h["target_force_N"] == 30.0
        assert abs(h["hold_force_mean_N"] - 30.0) <= 2.0  # force.tolerance
        assert h["hold_force_rmse_N"] <= 3.0
        assert h["hand_height_m"] == pytest.approx(1.1, abs=0.005)  # the press point's
    # statics: h (F_r + F_l) / (m g), from each palm's measured height
    moment = sum(h["hand_height_m"] * h["target_force_N"] for h in hands.values())
    predicted = moment / (m["mass_kg"] * 9.81)
    assert m["predicted_com_shift_m"] == pytest.approx(predicted, rel=1e-9)
    assert 0.85 <= m["com_shift_at_target_m"] / predicted <= 1.15
    assert m["com_shift_ratio"] == pytest.approx(m["com_shift_at_target_m"] / predicted, rel=1e-9)
    # the top-level hand figures are the first hand's
    np.testing.assert_array_equal(s["hand/right_hand/force_target"], s["hand_force_target"])
    assert m["hold_force_mean_N"] == pytest.approx(hands["right_hand"]["hold_force_mean_N"])
    # the left palm pressed on the wall at its own point, 0.4 m left of the right one
    pushing = np.asarray(s["hand/left_hand/force_target"]) >= 30.0
    left_y = np.asarray(s["hand/left_hand/palm_gt"])[pushing, 1]
    right_y = np.asarray(s["hand/right_hand/palm_gt"])[pushing, 1]
    assert np.all(np.abs(left_y - 0.2) < 0.01) and np.all(np.abs(right_y + 0.2) < 0.01)
