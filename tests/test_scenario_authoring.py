"""Issue 15 item 4: extends by name, contacts by name, relative criteria, the resolved file."""

import math
import tomllib

import pytest

from balance_sim.exceptions import InputError
from balance_sim.metrics import check_success
from balance_sim.overrides import parse_set
from balance_sim.regress.baselines import load_baselines
from balance_sim.scenario import find_scenario, load_scenario, shipped_scenarios
from balance_sim.validation import dump_toml


def test_extends_takes_a_shipped_scenarios_name(tmp_path):
    child = tmp_path / "child.toml"
    child.write_text('name = "child"\nextends = "push_wall"\n[force]\ntarget = 45.0\n')
    sc = load_scenario(child).scenario
    base = load_scenario(find_scenario("push_wall")).scenario
    assert sc.force.target == 45.0 and sc.force.hold == base.force.hold
    assert sc.contact == base.contact and sc.scene == base.scene
    child.write_text('name = "child"\nextends = "push_walll"\n')
    with pytest.raises(InputError, match=r"field 'extends': no such file: .*push_walll', and no "):
        load_scenario(child)


def test_contacts_are_changed_one_by_one_by_name(tmp_path):
    child = tmp_path / "child.toml"
    child.write_text(
        'name = "child"\nextends = "wipe"\n'
        "[contact.right_hand]\nfriction = 0.2\n[contact.left_foot]\nhalf_width = 0.06\n"
    )
    sc = load_scenario(child).scenario
    base = load_scenario(find_scenario("wipe")).scenario
    got = {c.name: c for c in sc.contact}
    assert [c.name for c in sc.contact] == [c.name for c in base.contact]
    assert got["right_hand"].friction == 0.2 and got["right_hand"].mode == "sliding"
    assert got["left_foot"].half_width == 0.06 and got["right_foot"] == base.contact[0]
    child.write_text('name = "child"\nextends = "wipe"\n[contact.left_hand]\nfriction = 0.2\n')
    with pytest.raises(
        InputError, match=r"field 'contact.left_hand': no contact named 'left_hand'"
    ):
        load_scenario(child)


def test_a_criterion_relative_to_the_target_follows_an_override():
    path = find_scenario("push_wall")
    sc = load_scenario(path, parse_set(["force.target=40"])).scenario
    lo, hi = sc.success_bounds()["hold_force_mean_N"]
    assert (lo, hi) == (38.0, 42.0)
    # push-wall --force 40's hold in issue 15: 40.14 N, which the fixed bounds (58, 62) failed
    assert check_success({"hold_force_mean_N": 40.14}, {"hold_force_mean_N": (lo, hi)}) == {}
    failed = check_success({"hold_force_mean_N": 37.9}, {"hold_force_mean_N": (lo, hi)})
    assert failed == {"hold_force_mean_N": "hold_force_mean_N = 37.9 < 38"}


def test_a_criterion_relative_to_a_metric_and_one_turned_off():
    sc = load_scenario(find_scenario("faults/infeasible_300N")).scenario
    bounds = sc.success_bounds({"force_limit_N": 100.1})
    assert bounds["force_reached_N"] == pytest.approx((98.1, 102.1))  # the file's -2 .. +2 N
    assert bounds["force_limit_N"] == (None, 300.0)
    assert "hold_force_mean_N" not in bounds  # checked = false
    unknown = sc.success_bounds({})["force_reached_N"]  # no force_limit_N: NaN bounds
    assert all(math.isnan(b) for b in unknown)
    failed = check_success({"force_reached_N": 100.0}, {"force_reached_N": unknown})
    assert failed["force_reached_N"].endswith("relative to a metric that was not measured")


def test_relative_to_a_field_that_is_not_a_number_is_refused(tmp_path):
    child = tmp_path / "child.toml"
    child.write_text(
        'name = "c"\nextends = "push_wall"\n[success.x]\nrelative_to = "force.targt"\nmax = 1.0\n'
    )
    with pytest.raises(InputError, match=r"success.x.relative_to: 'force.targt' is not a number"):
        load_scenario(child)


def test_a_status_criterion_fails_any_other_status():
    failed = check_success({"status": "incomplete"}, {}, ["ok"])
    assert failed == {"status": "status is 'incomplete', expected ok"}
    assert check_success({"status": "sensor-fault"}, {}, ["sensor-fault"]) == {}


def test_dump_toml_reads_back_equal():
    data = {
        "name": "x",
        "small": 1.5e-05,
        "t": {"u": [1, 2], "v": {"w": 'caf\u00e9 "q"'}},
        "c": [{"name": "r", "m": {"torso": 1.0}}, {"name": "l", "ok": True}],
        "none": None,
    }
    back = tomllib.loads(dump_toml(data))
    assert back == {k: v for k, v in data.items() if v is not None}


@pytest.mark.parametrize("name", shipped_scenarios())
def test_every_shipped_scenario_resolves_to_a_file_that_loads_back_equal(tmp_path, name):
    sc = load_scenario(find_scenario(name)).scenario
    path = tmp_path / "scenario.toml"
    path.write_text(sc.to_toml())
    again = load_scenario(path).scenario
    assert again == sc and again.digest() == sc.digest()
    assert "extends" not in tomllib.loads(path.read_text())


def test_every_shipped_scenario_passes_its_check_in_the_regression_baselines():
    # `balance-sim regress` compares each case's success exactly with these values,
    # so the suite fails when a shipped scenario stops passing its own --check.
    cases = load_baselines().cases
    for name in shipped_scenarios():
        sc = load_scenario(find_scenario(name)).scenario
        case = cases.get(sc.name) or cases.get(f"{sc.name}:{sc.controller.kind}")
        assert case is not None, name
        assert case.success is True, name
        assert case.status in sc.expected_status, name
