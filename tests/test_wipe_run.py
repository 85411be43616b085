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


#: wipe.toml up to 0.5 s after its ramp up (4 s approach, 3 s ramp): the ramp the file's
#: identification is made on, tick for tick (the run stops there: "incomplete").
TO_THE_HOLD = {"duration": 7.5}


@pytest.fixture(scope="module")
def wipe_ramp():
    loaded = load_scenario(SCENARIO_DIR / "wipe.toml", TO_THE_HOLD)
    return run_scenario(loaded, out_dir=None, log=False, progress=False).metrics


@pytest.fixture(scope="module")
def wipe_ramp_simulator_orientation():
    overrides = {**TO_THE_HOLD, "robot.sensors.imu.orientation": "simulator"}
    loaded = load_scenario(SCENARIO_DIR / "wipe.toml", overrides)
    return run_scenario(loaded, out_dir=None, log=False, progress=False).metrics


def test_the_force_loop_identified_on_the_ramp_is_what_wipe_toml_says(wipe_ramp):
    """wipe.toml chooses admittance_wipe from K = 4.0 kN/m (default sensing); pad 11.7 kN/m."""
    k = wipe_ramp["force_loop_stiffness_N_per_m"]
    assert k == pytest.approx(4000.0, rel=0.05)
    assert wipe_ramp["palm_pad_stiffness_N_per_m"] == pytest.approx(11_700.0, rel=0.05)
    # the loop is the pad in series with a softer chain (arm servos, IK)
    assert k < 0.5 * wipe_ramp["palm_pad_stiffness_N_per_m"]
    assert wipe_ramp["force_loop_rate_per_s"] == pytest.approx(k * 0.003, rel=1e-9)


def test_the_force_loop_with_the_simulators_orientation(wipe_ramp_simulator_orientation):
    """wipe.toml: K = 3.5 kN/m with the simulator's orientation (noise, latency as by default)."""
    m = wipe_ramp_simulator_orientation
    assert m["force_loop_stiffness_N_per_m"] == pytest.approx(3500.0, rel=0.05)
    assert m["palm_pad_stiffness_N_per_m"] == pytest.approx(11_700.0, rel=0.05)
