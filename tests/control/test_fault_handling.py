"""The controller's answer to issue 7's faults, in closed loop on shortened push-wall runs.

- an infeasible target (300 N): status "infeasible", the largest force the
  robot balances reported and held, no NaN command at any tick, the robot
  standing;
- a stuck or biased palm sensor: detected (status "sensor-fault", an event
  naming the sensor) within a stated time, the force target ramped down, the
  robot standing;
- a biased gyro, a stuck or biased foot sensor: detected within a stated time
  (the gyro against the stance soles, the feet against the weight), the push
  held, the robot standing.
"""

import numpy as np
import pytest

from balance_sim.robot import mjcf
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.runner import run_scenario
from balance_sim.scenario import SCENARIO_DIR, load_scenario

FAULTS = SCENARIO_DIR / "faults"
DT = 0.005
#: Reach in 1 s, the ramp from 3 s (the palm touches the wall at about 2.4 s).
SHORT = {"controller.hand.reach_time": 1.0, "force.approach": 3.0, "force.ramp_up": 3.0}
#: Half-sitting waist height is 0.73 m; a fallen robot's is far below.
STANDING_WAIST_M = 0.7


def run(stem, duration, **overrides):
    loaded = load_scenario(FAULTS / f"{stem}.toml", {**SHORT, "duration": duration, **overrides})
    ticks = []

    def record(plant, meas, out):
        waist = float(plant.data.xpos[mjcf.body_id(plant.model, HRP4.base_body), 2])
        ticks.append((meas.t, out.status.value, bool(np.all(np.isfinite(out.q_target))), waist))

    result = run_scenario(loaded, log=False, progress=False, on_tick=record)
    return result, ticks


@pytest.fixture(scope="module")
def infeasible():
    return run("infeasible_300N", 7.5)  # 300 N asked from 4 s on (100 N/s from 3 s)


def test_300N_is_reported_infeasible_with_the_force_reached(infeasible):
    result, ticks = infeasible
    m = result.metrics
    assert result.status == "infeasible"
    assert m["status"] == "infeasible"
    # the limit: statics with the CoM at its reachable bound and a 3 cm CoP margin
    # (m g (0.189 + 0.09) / 1.06 = 100.7 N, see test_force_limit); the robot holds it
    assert 90.0 <= m["force_limit_N"] <= 105.0
    # held within the file's 2 N (101.04 N for a 100.61 N limit)
    assert m["force_reached_N"] == pytest.approx(m["force_limit_N"], abs=2.0)
    events = [e for _, e in result.events]
    assert any("hand force target" in e and "falling back" in e for e in events)
    assert all(status != "ok" for t, status, _, _ in ticks if t > 5.0)


def test_300N_sends_no_nan_and_the_robot_stands(infeasible):
    result, ticks = infeasible
    assert len(ticks) == round(7.5 / DT)  # no early end (fell, diverged)
    assert all(finite for _, _, finite, _ in ticks)
    assert min(w for *_, w in ticks) > STANDING_WAIST_M
    m = result.metrics
    assert m["max_foot_slip_m"] < 0.005 and m["max_foot_tilt_deg"] < 1.0


def test_a_stuck_palm_sensor_is_detected_within_five_ticks():
    fault = {"time": 7.0, "kind": "sensor-stuck", "sensor": "r_palm"}
    result, ticks = run("sensor_stuck", 7.6, fault=[{**fault, "duration": 1.0}])
    t_fault = next(t for t, e in result.events if e.startswith("fault[0] sensor-stuck"))
    first = next(t for t, status, _, _ in ticks if status == "sensor-fault")
    # the stuck value and 4 repeats: 5 identical readings, 4 ticks after the onset
    assert first - t_fault == pytest.approx(4 * DT, abs=1e-9)
    assert any("r_palm force sensor stuck" in e for _, e in result.events)
    assert result.status == "sensor-fault"
    assert all(finite for _, _, finite, _ in ticks)
    assert min(w for *_, w in ticks) > STANDING_WAIST_M
    # safe behaviour: the target ramps down from 60 N at 20 N/s after detection
    s = result.series
    assert s["hand_force_target"][-1] == pytest.approx(60.0 - 20.0 * (s.t[-1] - first), abs=1.0)


def test_a_biased_palm_sensor_is_detected_within_a_second():
    fault = {
        "time": 7.5,
        "kind": "sensor-bias",
        "sensor": "r_palm",
        "force": [0.0, 0.0, 10.0],
    }
    result, ticks = run("sensor_bias", 8.8, fault=[fault])
    t_fault = next(t for t, e in result.events if e.startswith("fault[0] sensor-bias"))
    first = next(t for t, status, _, _ in ticks if status == "sensor-fault")
    # the 0.2 s mean of the gap crosses 5 N, then stays above it for 0.5 s
    assert 0.5 <= first - t_fault <= 1.0
    assert any("r_palm force sensor inconsistent with the feet" in e for _, e in result.events)
    # the palm pushes 10 N short until the detection: this short hold's mean
    # is 58.11 N with the default sensing (58.18 N ideal), within the 2 N
    # tolerance, so the run ends sensor-fault
    assert result.status == "sensor-fault"
    assert 58.0 <= result.metrics["hold_force_mean_N"] < 58.5
    assert all(finite for _, _, finite, _ in ticks)
    assert min(w for *_, w in ticks) > STANDING_WAIST_M
    # no false alarm before the fault: the nominal hold agrees with the feet
    assert all(status == "ok" for t, status, _, _ in ticks if t < t_fault)


def _detected(result, ticks, label):
    """(fault onset, first sensor-fault tick) of a run; no false alarm before the onset."""
    t_fault = next(t for t, e in result.events if e.startswith("fault[0]"))
    first = next(t for t, status, _, _ in ticks if status == "sensor-fault")
    assert all(status == "ok" for t, status, _, _ in ticks if t < t_fault), label
    assert result.status == "sensor-fault"
    assert all(finite for _, _, finite, _ in ticks)
    assert min(w for *_, w in ticks) > STANDING_WAIST_M
    return t_fault, first


def test_a_biased_gyro_is_detected_and_replaced_by_the_soles_rate():
    fault = {"time": 7.5, "kind": "sensor-bias", "sensor": "imu", "gyro": [0.05, 0.0, 0.0]}
    result, ticks = run("imu_bias", 9.0, fault=[fault])
    t_fault, first = _detected(result, ticks, "gyro")
    # the 0.2 s mean of the 0.05 rad/s gap crosses 0.01 rad/s within 0.04 s, then 0.5 s
    assert 0.5 <= first - t_fault <= 0.6
    assert any("IMU gyro inconsistent with the stance soles" in e for _, e in result.events)
    s = result.series
    after = s.t > first + 0.1
    # the estimate runs on the soles' rate: the CoM estimate stays on the truth
    err = np.linalg.norm(s["com_est"][after] - s["com_gt"][after], axis=1)
    assert err.max() < 0.002
    nominal = s["ctl/gyro_gap_rad_s"][(s.t > 0.5) & (s.t < t_fault)]
    # nominal: 5.05 mrad/s at most with the default sensing's gyro noise and
    # bias (0.005, 0.002 rad/s), about half the 0.01 rad/s threshold
    assert np.nanmax(nominal) < 0.006


def test_a_stuck_foot_sensor_is_detected_and_the_push_goes_on():
    fault = {"time": 7.5, "kind": "sensor-stuck", "sensor": "l_sole"}
    result, ticks = run("foot_stuck", 9.0, fault=[fault])
    t_fault, first = _detected(result, ticks, "stuck foot")
    assert first - t_fault == pytest.approx(4 * DT, abs=1e-9)
    assert any("l_sole force sensor stuck" in e for _, e in result.events)
    s = result.series
    after = s.t > first
    # foot force difference control holds its offset; the palm is not blamed
    assert np.ptp(s["ctl/foot_offset_z"][after]) == 0.0
    assert s["ctl/hand_fault"][-1] == 0.0
    assert s["hand_force_measured"][-1] == pytest.approx(60.0, abs=2.0)


def test_a_biased_foot_sensor_breaks_the_weight_balance():
    fault = {
        "time": 7.5,
        "kind": "sensor-bias",
        "sensor": "l_sole",
        "force": [0.0, 0.0, 30.0],
    }
    result, ticks = run("foot_bias", 9.0, fault=[fault])
    t_fault, first = _detected(result, ticks, "biased foot")
    assert 0.5 <= first - t_fault <= 0.6
    assert any("inconsistent with the robot's weight" in e for _, e in result.events)
    s = result.series
    nominal = np.abs(s["ctl/weight_gap_N"][(s.t > 0.5) & (s.t < t_fault)])
    assert np.nanmax(nominal) < 3.0  # the weight balance holds to 3 N before the fault
    assert s["hand_force_measured"][-1] == pytest.approx(60.0, abs=2.0)
