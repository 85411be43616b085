"""A boundary that the robustness sweep found (docs/robustness.md), on push_wall as shipped.

``balance-sim sweep push-wall --param floor_friction=...``: with the default
realistic sensing the 60 N push is balanced on a floor of friction 0.3 and
not on one of 0.2, where the soles slide (64 mm) and the hold misses its
target (force-not-reached).
"""

import pytest

from balance_sim import sweep
from balance_sim.scenario import find_scenario


@pytest.mark.slow
def test_push_wall_is_balanced_above_the_floor_friction_boundary_and_not_below():
    spec = sweep.SweepSpec(find_scenario("push_wall"), {"floor_friction": [0.2, 0.3]})
    below, above = sweep.run_sweep(spec, jobs=1).cases
    assert below["status"] != "ok" and not below["survived"]
    assert below["max_foot_slip_m"] > sweep.MAX_SLIP
    assert above["status"] == "ok" and above["holds"]
    assert above["max_foot_slip_m"] < sweep.MAX_SLIP
    assert above["hold_force_mean_N"] == pytest.approx(60.0, abs=2.0)  # push_wall's criterion
