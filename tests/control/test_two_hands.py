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


def test_an_infeasible_pair_of_targets_is_scaled_down_together():
    from balance_sim.control.interface import ControllerStatus, Telemetry
    from balance_sim.runner import scene_config
    from balance_sim.scenario import build_controller
    from balance_sim.sim.plant import Plant

    loaded = load_scenario(SCENARIO_DIR / "push_wall_two_hands.toml")
    plant = Plant(_robot(loaded), scene=scene_config(loaded.scenario))
    ctrl = build_controller(loaded, ground_truth=lambda: plant.ground_truth(False))
    meas = plant.read()
    ctrl.reset(meas)
    state = ctrl.observer.update(meas)
    tel = Telemetry()
    plan = ctrl._plan(state, {"r_palm": 400.0, "l_palm": 200.0}, tel)
    applied = ctrl._applied
    assert plan.status is ControllerStatus.INFEASIBLE
    assert applied["r_palm"] == pytest.approx(2.0 * applied["l_palm"], rel=1e-12)  # the shares kept
    assert applied["r_palm"] + applied["l_palm"] == pytest.approx(plan.hand_force, rel=1e-12)
    assert plan.hand_force < 600.0
    # the QP balanced both palms at those forces: their wrenches along each palm's normal
    for name, site in (("right_hand", "r_palm"), ("left_hand", "l_palm")):
        normal = np.asarray(state.frames[site].rotation)[:, 2]  # into the robot
        assert plan.wrenches[name].force @ normal == pytest.approx(applied[site], rel=1e-6)


def _robot(loaded):
    from balance_sim.robot.robots import get_robot

    return get_robot(loaded.scenario.robot.model)
