"""Run statuses: their order and the incomplete run's note."""

from balance_sim import metrics
from balance_sim.scenario import find_scenario, load_scenario
from balance_sim.statuses import STATUSES, worst


def test_incomplete_sits_between_the_faults_and_ok_and_impact_after_a_fall():
    assert STATUSES.index("force-not-reached") < STATUSES.index("incomplete") < STATUSES.index("ok")
    assert STATUSES.index("fell") < STATUSES.index("impact") < STATUSES.index("sensor-fault")
    assert worst("incomplete", "sensor-fault") == "sensor-fault"
    assert worst("ok", "incomplete") == "incomplete"
    assert metrics.STATUSES is STATUSES


def test_the_incomplete_note_says_when_the_hold_would_start():
    path = find_scenario("push_wall")
    short = load_scenario(path, {"duration": 4.0}).scenario
    assert metrics.incomplete_note(short) == (
        "incomplete: the run ends at t = 4 s, before its phases end at t = 17 s; "
        "the hold would start at t = 7 s (force.approach + force.ramp_up)"
    )
    mid = load_scenario(path, {"duration": 9.0}).scenario
    assert metrics.incomplete_note(mid).endswith("the hold started at t = 7 s")
    assert metrics.incomplete_note(load_scenario(path).scenario) is None
