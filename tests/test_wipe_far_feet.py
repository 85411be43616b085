"""wipe_far_feet: the robot starts with its soles 0.45 m apart, stands, and its CSA is wider."""

import numpy as np
import pytest

from balance_sim.runner import build_plant, run_scenario
from balance_sim.scenario import SCENARIO_DIR, build_controller, load_scenario


def _csa_width(name):
    loaded = load_scenario(SCENARIO_DIR / f"{name}.toml")
    plant = build_plant(loaded.scenario)
    ctl = build_controller(loaded)
    ctl.reset(plant.read())
    out = ctl.step(plant.read(), 0.0)
    area = out.telemetry.support_area
    assert area is not None
    return float(np.ptp(area[:, 1]))


def test_csa_is_wider_in_y_with_the_feet_apart():
    near, far = _csa_width("wipe"), _csa_width("wipe_far_feet")
    # the feet hull's width: 0.157 + 2 * 0.069 vs 0.45 + 2 * 0.069 (m), scaled alike
    assert far / near == pytest.approx((0.45 + 0.138) / (0.157 + 0.138), rel=0.02)


def test_it_stands_still_on_the_wide_stance():
    loaded = load_scenario(SCENARIO_DIR / "wipe_far_feet.toml", {"duration": 1.0})
    res = run_scenario(loaded, out_dir=None, log=False, progress=False)
    assert res.status == "incomplete"  # 1 s of the wiping profile
    gap = res.soles["l_sole"][1] - res.soles["r_sole"][1]
    assert gap == pytest.approx(0.45, abs=1e-4)
    assert res.metrics["max_foot_slip_m"] < 1e-3
    assert res.metrics["max_foot_tilt_deg"] < 1.0
    com = res.series["com_gt"]
    assert np.max(np.abs(com[:, 1])) < 0.005  # centred between the feet
