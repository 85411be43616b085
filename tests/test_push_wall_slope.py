"""push_wall_slope: on a 10 deg slope the robot pushes the wall at 40 N with the Chebyshev CoM."""

import math

import numpy as np
import pytest

from balance_sim.runner import build_plant, run_scenario
from balance_sim.scenario import SCENARIO_DIR, build_controller, load_scenario

SLOPE = SCENARIO_DIR / "push_wall_slope.toml"


def test_the_first_tick_sees_tilted_soles_and_a_margin_inside_the_exact_region():
    loaded = load_scenario(SLOPE)
    plant = build_plant(loaded.scenario)
    ctl = build_controller(loaded)
    ctl.reset(plant.read())
    out = ctl.step(plant.read(), 0.0)
    a = math.radians(loaded.scenario.scene.floor_slope_deg)
    n = np.array([-math.sin(a), 0.0, math.cos(a)])
    feet = [out.telemetry.wrench_targets[name] for name in ("right_foot", "left_foot")]
    assert sum(w.force[2] for w in feet) == pytest.approx(ctl.mass * ctl.gravity, rel=1e-6)
    for w in feet:  # each foot's force within its 0.5 cone about the sloped normal
        f = w.force
        tangential = np.linalg.norm(f - (f @ n) * n)
        assert f @ n > 0.0 and tangential <= 0.5 * (f @ n) + 1e-9
    assert out.telemetry.scalars["csa_margin_m"] > 0.05
    assert out.telemetry.scalars["com_radius_m"] > 0.0


@pytest.mark.slow
def test_it_holds_40_n_on_the_slope_without_slipping_or_tilting():
    loaded = load_scenario(SLOPE)
    res = run_scenario(loaded, out_dir=None, log=False, progress=False)
    m = res.metrics
    assert res.status == "ok"
    assert abs(m["hold_force_mean_N"] - 40.0) <= loaded.scenario.force.tolerance
    assert m["max_foot_slip_m"] < 0.005
    assert abs(m["max_foot_tilt_deg"] - 10.0) < 1.0
    assert m["csa_margin_min_m"] > 0.0
    assert res.failed_criteria == {}
