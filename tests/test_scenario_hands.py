"""Hand contacts in a scenario file: [contact.force], the press point, the refusals' messages."""

from __future__ import annotations

import pytest

from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR, controller_spec, load_scenario

TWO_HANDS = SCENARIO_DIR / "push_wall_two_hands.toml"

LEFT_HAND = """
[[contact]]
name = "left_hand"
site = "l_palm"
half_length = 0.04
half_width = 0.03
friction = 0.5
mode = "prescribed"
press_lateral = 0.2
"""


def _write(tmp_path, text):
    p = tmp_path / "user.toml"
    p.write_text(text)
    return p


def _right_only():
    text = TWO_HANDS.read_text()
    return text[: text.index("# The left palm")]


def test_a_hand_may_carry_its_own_force_profile(tmp_path):
    text = _right_only() + LEFT_HAND + "[contact.force]\ntarget = 20.0\nhold = 6.0\n"
    spec = controller_spec(load_scenario(_write(tmp_path, text)))
    right, left = spec.hands
    assert (right.force.target, right.force.hold) == (30.0, 5.0)  # the scenario's [force]
    assert (left.force.target, left.force.hold) == (20.0, 6.0)
    assert left.force.approach == 4.0  # a field it does not set: the scenario's [force]
    assert left.press == (0.2, 1.1)


def test_the_run_lasts_the_longest_hands_profile(tmp_path):
    text = _right_only() + LEFT_HAND + "[contact.force]\ntarget = 20.0\nrest = 4.0\n"
    sc = load_scenario(_write(tmp_path, text)).scenario
    # right: 4 + 3 + 5 + 3 + 2 = 17 s; left: 4 + 3 + 5 + 3 + 4 = 19 s
    assert sc.sim_duration == pytest.approx(19.0)


def test_a_bad_hand_profile_is_named(tmp_path):
    text = _right_only() + LEFT_HAND + "[contact.force]\ntarget = -5.0\n"
    with pytest.raises(InputError) as e:
        load_scenario(_write(tmp_path, text))
    assert str(e.value).endswith(
        "user.toml: field 'contact[3].force.target': input should be greater than or equal to 0"
    )


def test_a_force_profile_on_a_sole_is_refused(tmp_path):
    text = _right_only().replace(
        'name = "left_foot"', 'name = "left_foot"\nforce = { target = 10.0 }', 1
    )
    with pytest.raises(InputError) as e:
        load_scenario(_write(tmp_path, text))
    assert (
        "force: only a hand contact (site r_palm or l_palm) has a force profile and a press "
        "point; contact 'left_foot' is on l_sole"
    ) in str(e.value)


def test_two_contacts_on_one_site_are_refused_by_name(tmp_path):
    text = _right_only() + LEFT_HAND.replace("l_palm", "r_palm").replace("left_hand", "spare")
    with pytest.raises(InputError) as e:
        load_scenario(_write(tmp_path, text))
    assert "contacts 'right_hand', 'spare' are both on site r_palm; one contact per site" in str(
        e.value
    )


def test_two_palms_at_one_point_are_refused_when_the_controller_is_built(tmp_path):
    from balance_sim.scenario import build_controller

    text = _right_only() + LEFT_HAND.replace("press_lateral = 0.2\n", "")
    loaded = load_scenario(_write(tmp_path, text))
    with pytest.raises(InputError) as e:
        build_controller(loaded)
    assert str(e.value) == (
        f"{loaded.source}: field 'contact': contacts 'right_hand' and 'left_hand' press at "
        "overlapping wall points (y = -0.2 and -0.2 m, height 1.1 and 1.1 m): give each hand "
        "its own press_lateral (or press_height) so that their pads do not overlap"
    )


def test_a_wipe_without_a_sliding_hand_is_refused(tmp_path):
    text = (
        (SCENARIO_DIR / "wipe.toml").read_text().replace('mode = "sliding"', 'mode = "prescribed"')
    )
    with pytest.raises(InputError) as e:
        load_scenario(_write(tmp_path, text))
    assert str(e.value).endswith(
        "the [wipe] path is for a sliding hand, and no contact has mode 'sliding' (hand "
        "contacts: 'right_hand' (prescribed)): set a hand's mode to 'sliding', or remove [wipe]"
    )
