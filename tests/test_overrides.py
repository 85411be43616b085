"""Dotted overrides (``--set``): typed like the file, checked when given, blamed by name."""

import pytest

from balance_sim.exceptions import InputError
from balance_sim.overrides import Override, parse_set
from balance_sim.scenario import find_scenario, load_scenario

PUSH = find_scenario("push_wall")


def test_values_are_read_as_toml_and_plain_words_as_strings():
    got = parse_set(
        ["force.target=40", "seed=3", "fault=[]", "x.y=[0.1, 2]", "controller.kind=fixed-com"]
    )
    assert got["force.target"].value == 40 and got["seed"].value == 3
    assert got["x.y"].value == [0.1, 2] and got["fault"].value == []
    assert got["controller.kind"].value == "fixed-com"
    assert got["force.target"].label == "--set force.target=40"
    assert parse_set(["seed=1", "seed=2"])["seed"].value == 2  # the last one wins


@pytest.mark.parametrize("item", ["force", "=3", "force..target=3", ".x=1"])
def test_an_item_without_a_dotted_key_is_refused(item):
    with pytest.raises(InputError, match=rf"'--set': '{item}': expected KEY=VALUE"):
        parse_set([item])


def test_overrides_set_fields_tables_contacts_by_name_and_lists_by_index():
    sets = parse_set(
        [
            "force.target=40",
            "controller.hand.standoff=0.05",
            "contact.right_hand.friction=0.3",
            "contact.0.half_width=0.06",
            "success.hold_force_rmse_N.max=4.0",
        ]
    )
    sc = load_scenario(PUSH, sets).scenario
    assert sc.force.target == 40.0
    assert sc.controller.hand.standoff == 0.05
    hand = {c.name: c for c in sc.contact}
    assert hand["right_hand"].friction == 0.3 and hand["left_foot"].friction == 0.5
    assert sc.contact[0].half_width == 0.06
    assert sc.success["hold_force_rmse_N"].max == 4.0
    assert sc.success_bounds()["hold_force_mean_N"] == (38.0, 42.0)


@pytest.mark.parametrize(
    ("item", "message"),
    [
        (
            "force.tagret=40",
            "'--set force.tagret=40': no field 'tagret' in force; the fields there: target,",
        ),
        ("colour=1", "'--set colour=1': no field 'colour' in the top level;"),
        (
            "contact.left_hand.friction=1",
            "'--set contact.left_hand.friction=1': contact has no element 'left_hand'; "
            "its elements: right_foot, left_foot, right_hand",
        ),
        ("seed.x=1", "'--set seed.x=1': 'seed' is a value, not a table: it has no field 'x'"),
        (
            "force.target=abc",
            "--set force.target=abc: field 'force.target': input should be a valid number",
        ),
        (
            "contact.right_hand.friction=-1",
            "--set contact.right_hand.friction=-1: field 'contact[2].friction': "
            "input should be greater than or equal to 0",
        ),
    ],
)
def test_a_bad_override_is_blamed_not_the_file(item, message):
    with pytest.raises(InputError) as exc:
        load_scenario(PUSH, parse_set([item]))
    assert message in str(exc.value)
    assert not str(exc.value).startswith(str(PUSH))


def test_a_flag_override_carries_its_flag():
    bad = {"seed": Override("seed", -1, "--seed")}
    with pytest.raises(InputError, match=r"^--seed: field 'seed': input should be greater"):
        load_scenario(PUSH, bad)
