"""The runner's loop and outputs, with a controller that only holds the posture."""

import json
import math

import numpy as np
import pytest
from doubles import HoldFactory, HoldPosture, standing_scenario

from balance_sim.runner import run_scenario
from balance_sim.scenario import load_scenario

SCENARIO = standing_scenario("hold", 1.0, "[success.max_foot_slip_m]\nmax = 0.0005\n")


@pytest.fixture
def loaded(tmp_path):
    p = tmp_path / "hold.toml"
    p.write_text(SCENARIO)
    return load_scenario(p)


def test_run_writes_every_output_and_standing_metrics(loaded, tmp_path):
    out = tmp_path / "runs" / "hold"
    result = run_scenario(
        loaded, out_dir=out, controller_factory=lambda loaded, ground_truth: HoldPosture()
    )
    assert result.status == "ok"
    for name in ("metrics.json", "run.rrd", "series.npz", "force.png", "com.png", "top.png"):
        assert (out / name).stat().st_size > 0, name
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "ok" and m["scenario"] == "hold"
    assert m["duration_s"] == pytest.approx(1.0)
    assert m["max_foot_slip_m"] < 5e-4
    assert m["success"]["passed"] is True
    assert m["versions"]["mujoco"].startswith("4.")
    # 200 Hz for 1 s
    assert len(result.series) == 200
    # feet carry the weight: sum of the soles' vertical forces within 1 % of m g
    fz = result.series["lf_fz"][-50:] + result.series["rf_fz"][-50:]
    assert np.mean(fz) == pytest.approx(m["mass_kg"] * 9.81, rel=0.01)
    # nothing left beside the output folder
    assert sorted(p.name for p in out.parent.iterdir()) == ["hold"]


def test_a_failing_run_leaves_no_folder(loaded, tmp_path):
    out = tmp_path / "runs" / "hold"
    with pytest.raises(RuntimeError, match="boom"):
        run_scenario(
            loaded,
            out_dir=out,
            controller_factory=lambda loaded, ground_truth: HoldPosture(fail_at=0.5),
        )
    assert list(out.parent.iterdir()) == []


def test_same_scenario_same_series(loaded):
    a = run_scenario(loaded, log=False, controller_factory=HoldFactory())
    b = run_scenario(loaded, log=False, controller_factory=HoldFactory())
    assert np.array_equal(a.series["com_gt"], b.series["com_gt"])
    assert np.array_equal(a.series["lf_fz"], b.series["lf_fz"])


class ShortOfForce(HoldPosture):
    """Reports a hand force that stays 5 N under a constant 20 N target."""

    def step(self, measurements, t):
        out = super().step(measurements, t)
        out.telemetry.hand_force_target = 20.0
        out.telemetry.hand_force_measured = 15.0
        return out


def test_a_force_short_of_the_target_is_the_runs_status(tmp_path):
    p = tmp_path / "short.toml"
    p.write_text(SCENARIO.replace("target = 0.0", "target = 20.0\ntolerance = 2.0"))
    result = run_scenario(
        load_scenario(p), log=False, controller_factory=lambda loaded, ground_truth: ShortOfForce()
    )
    assert result.status == "force-not-reached"
    assert result.metrics["hold_force_mean_N"] == pytest.approx(15.0)


class Chatty(HoldPosture):
    """Holds the posture, records the ground truth of each tick, and reports
    wrench targets and scalars, some of which start late."""

    def __init__(self, ground_truth):
        super().__init__()
        self.truth = ground_truth
        self.truths = []
        self.outs = []

    def step(self, measurements, t):
        from balance_sim.balance.wrench import Wrench

        out = super().step(measurements, t)
        self.truths.append(self.truth())  # the tick's snapshot, as the runner's
        tel = out.telemetry
        tel.phase = "stand" if t < 0.3 else "lean"
        tel.wrench_targets = {"left_foot": Wrench(np.array([0.0, 0.0, 100.0 + t]), np.zeros(3))}
        tel.scalars = {"a": 2.0 * t}
        if t >= 0.5:
            tel.wrench_targets["right_hand"] = Wrench(np.array([0.0, 0.0, -t]), np.zeros(3))
            tel.scalars = {"late": -t, "a": 2.0 * t}
        self.outs.append(out)
        return out


@pytest.fixture
def loaded_ideal(tmp_path):
    """The standing scenario with ideal sensing: the readings are the truth's, exactly."""
    p = tmp_path / "hold.toml"
    p.write_text(SCENARIO + "[robot.sensors]\nkind = 'ideal'\n")
    return load_scenario(p)


def test_series_rows_are_each_ticks_truth_readings_and_telemetry(loaded_ideal):
    from balance_sim.recording import COLUMNS

    loaded = loaded_ideal

    box = []

    def factory(loaded, ground_truth):
        box.append(Chatty(ground_truth))
        return box[-1]

    result = run_scenario(loaded, log=False, controller_factory=factory)
    s, ctl = result.series, box[0]
    n = len(s)
    assert n == 200 and len(ctl.truths) == n
    assert s.names == [
        *COLUMNS,
        "target_fz/left_foot",
        "ctl/a",
        "target_fz/right_hand",
        "ctl/late",
    ]
    t = s.t
    np.testing.assert_array_equal(t, [m.t for m in ctl.seen])
    late = t >= 0.5
    np.testing.assert_array_equal(s["target_fz/left_foot"], 100.0 + t)
    np.testing.assert_array_equal(s["ctl/a"], 2.0 * t)
    assert np.isnan(s["ctl/late"][~late]).all() and np.isnan(s["target_fz/right_hand"][~late]).all()
    np.testing.assert_array_equal(s["ctl/late"][late], -t[late])
    np.testing.assert_array_equal(s["phase"], np.where(t < 0.3, 0.0, 1.0))
    np.testing.assert_array_equal(s["faults_active"], np.zeros(n))
    assert result.metrics["phases"] == ["stand", "lean"]
    assert result.events == []
    # the ground truth the controller could ask for at each tick is the tick's row
    sole0 = {k: ctl.truths[0].sites[k] for k in ("r_sole", "l_sole")}
    for i, (gt, meas) in enumerate(zip(ctl.truths, ctl.seen, strict=True)):
        assert gt.t == meas.t == t[i]
        np.testing.assert_array_equal(s["com_gt"][i], gt.com)
        np.testing.assert_array_equal(s["palm_gt"][i], gt.sites["r_palm"])
        slip = max(np.hypot(*(gt.sites[k] - sole0[k])[:2]) for k in sole0)
        assert s["foot_slip_m"][i] == pytest.approx(slip, rel=1e-12, abs=1e-15)
        z_axes = [gt.site_rotations[k][:, 2] for k in sole0]
        tilt = max(math.degrees(math.atan2(math.hypot(z[0], z[1]), z[2])) for z in z_axes)
        assert s["foot_tilt_deg"][i] == pytest.approx(tilt, abs=1e-6)
        for side, site, sensor in (
            ("rf", "r_sole", "r_sole"),
            ("lf", "l_sole", "l_sole"),
        ):
            # the sensor's reading (sole frame) turned to world axes by the true rotation
            local, p, rot = meas.wrenches[sensor], gt.sites[site], gt.site_rotations[site]
            force, torque = rot @ local.force, rot @ local.torque
            fz = float(force[2])
            assert s[f"{side}_fz"][i] == pytest.approx(fz, rel=1e-12)
            # the CoP: where the sole's vertical force and torque balance, p + (-ty, tx) / fz
            cop = np.array([p[0] - torque[1] / fz, p[1] + torque[0] / fz])
            np.testing.assert_allclose(s[f"{side}_cop"][i], cop, rtol=0, atol=1e-12)


def test_a_fault_changes_what_the_controller_sees_not_the_recorded_truth(tmp_path):
    """A hand sensor reading NaN: the controller sees NaN, the series the true force."""
    fault = '[[fault]]\ntime = 0.2\nkind = "sensor-nan"\nsensor = "r_palm"\nduration = 0.3\n'
    p = tmp_path / "nan.toml"
    p.write_text(standing_scenario("nan", 1.0, fault))
    box = []

    def factory(loaded, ground_truth):
        box.append(HoldPosture())
        return box[-1]

    result = run_scenario(load_scenario(p), log=False, controller_factory=factory)
    s = result.series
    during = (s.t >= 0.2 - 1e-9) & (s.t < 0.5 - 1e-9)
    assert np.count_nonzero(during) == 60
    np.testing.assert_array_equal(s["faults_active"], during.astype(float))
    assert np.isnan(s["hand_force_seen"][during]).all()
    np.testing.assert_array_equal(s["hand_force_seen"][~during], s["hand_force_measured"][~during])
    true = s["hand_force_measured"][during]  # the sensor's own reading: the free palm's ~0
    assert np.isfinite(true).all() and np.abs(true).max() < 0.2
    assert [text.split(" ")[0] for _, text in result.events] == ["fault[0]", "fault[0]"]
