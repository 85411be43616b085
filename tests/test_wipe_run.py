"""A shortened wipe in closed loop: one stroke at 30 N (scenarios/wipe.toml)."""

import numpy as np
import pytest

from balance_sim.runner import run_scenario
from balance_sim.scenario import SCENARIO_DIR, load_scenario

#: One stroke: reach 1 s, touch, ramp 2 s, 0.5 s pressing, 3.4 s sliding, 0.5 s, release.
SHORT = {
    "controller.hand.reach_time": 1.0,
    "force.approach": 3.5,
    "force.ramp_up": 2.0,
    "force.hold": 4.4,
    "force.ramp_down": 0.5,
    "force.rest": 0.5,
    "wipe.start": 0.5,
    "wipe.strokes": 1,
}


@pytest.fixture(scope="module")
def wipe_run():
    loaded = load_scenario(SCENARIO_DIR / "wipe.toml", SHORT)
    return loaded.scenario, run_scenario(loaded, out_dir=None, log=False, progress=False)


def test_it_slides_the_whole_stroke_and_stays_balanced(wipe_run):
    sc, res = wipe_run
    m = res.metrics
    assert res.status == "ok"
    assert "slide" in m["phases"]
    assert m["sliding_time_s"] == pytest.approx(sc.wipe.duration, abs=0.01)
    assert m["max_foot_tilt_deg"] < 1.0
    assert m["max_foot_slip_m"] < 0.005


def test_measured_friction_opposes_the_planned_velocity(wipe_run):
    """Wiping towards +y the wall drags the palm towards -y (palm frame y = world y)."""
    _, res = wipe_run
    s = res.series
    cruise = np.nan_to_num(s["ctl/wipe_sliding"]) > 0.5
    cruise &= np.abs(s["ctl/path_vy"]) > 0.09
    assert np.count_nonzero(cruise) > 100
    ft = s["ctl/hand_ft_y"][cruise]
    assert np.median(ft * np.sign(s["ctl/path_vy"][cruise])) < -0.5 * 0.3 * 30.0


def test_com_moves_against_the_friction(wipe_run):
    """The QP's CoM target moves to +y, by h mu N / (m g), while the palm slides to +y.

    mu is the QP's: the online estimate, once it is within 10 % of the wall's 0.3.
    """
    sc, res = wipe_run
    s = res.series
    active = np.nan_to_num(s["ctl/wipe_active"]) > 0.5
    sliding = np.nan_to_num(s["ctl/wipe_sliding"]) > 0.5
    converged = sliding & (np.abs(s["ctl/friction_qp"] - 0.3) < 0.03)
    assert np.count_nonzero(converged) > 100
    before = s.t < s.t[active][0]
    com_y = s["ctl/com_raw_y"]
    shift = np.median(com_y[converged]) - np.mean(com_y[before][-50:])
    mu = np.median(s["ctl/friction_qp"][converged])
    predicted = sc.scene.palm_height * mu * 30.0 / (res.metrics["mass_kg"] * 9.81)
    assert shift == pytest.approx(predicted, rel=0.25)


def test_force_and_path_meet_the_acceptance(wipe_run):
    m = wipe_run[1].metrics
    assert abs(m["sliding_force_mean_N"] - 30.0) <= 1.5
    assert m["sliding_force_rmse_N"] <= 3.0
    assert m["path_rmse_m"] <= 0.01
    # the QP's friction against the palm's true velocity (the bound)
    assert m["sliding_direction_error_p95_deg"] <= 20.0
    # the QP starts from 0.5 (wipe.toml) and estimates the wall's 0.3 online
    assert m["friction_estimate_error"] <= 0.1
    assert m["friction_ratio_model"] < 0.5 - 0.1


@pytest.fixture(scope="module")
def wipe_run_ideal():
    loaded = load_scenario(SCENARIO_DIR / "wipe.toml", {**SHORT, "robot.sensors.kind": "ideal"})
    return loaded.scenario, run_scenario(loaded, out_dir=None, log=False, progress=False)


def test_the_force_loop_identified_on_the_ramp_is_what_wipe_toml_says(wipe_run_ideal):
    """wipe.toml chooses admittance_wipe from K = 3.51 kN/m; its pad is 11 to 14 kN/m.

    Identified there on a 3 s ramp, here on a 2 s one (SHORT): the loop is not
    exactly linear, and the two ramps give K within 5 % of each other. Both
    with the simulator's readings (ideal sensing), as wipe.toml's
    identification was: with the default realistic sensing this ramp gives
    K = 7.28 kN/m.
    """
    m = wipe_run_ideal[1].metrics
    k = m["force_loop_stiffness_N_per_m"]
    assert k == pytest.approx(3510.0, rel=0.05)
    assert 11_000.0 <= m["palm_pad_stiffness_N_per_m"] <= 14_000.0
    # the loop is the pad in series with a softer chain (arm servos, IK)
    assert k < 0.5 * m["palm_pad_stiffness_N_per_m"]
    assert m["force_loop_rate_per_s"] == pytest.approx(k * 0.003, rel=1e-9)
