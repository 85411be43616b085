"""The runner's loop and outputs, with a controller that only holds the posture."""

import json

import numpy as np
import pytest
from doubles import HoldPosture, standing_scenario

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
        loaded, out_dir=out, controller_factory=lambda s, p, ground_truth: HoldPosture()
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
            controller_factory=lambda s, p, ground_truth: HoldPosture(fail_at=0.5),
        )
    assert list(out.parent.iterdir()) == []


def test_same_scenario_same_series(loaded):
    a = run_scenario(loaded, log=False, controller_factory=lambda s, p, ground_truth: HoldPosture())
    b = run_scenario(loaded, log=False, controller_factory=lambda s, p, ground_truth: HoldPosture())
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
        load_scenario(p), log=False, controller_factory=lambda s, p, ground_truth: ShortOfForce()
    )
    assert result.status == "force-not-reached"
    assert result.metrics["hold_force_mean_N"] == pytest.approx(15.0)
