"""ControllerSpec: every contact of a scenario is used or refused, with a message."""

from __future__ import annotations

import dataclasses

import pytest

from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR, controller_spec, load_scenario

PUSH_WALL = SCENARIO_DIR / "push_wall.toml"


def _spec():
    return controller_spec(load_scenario(PUSH_WALL))


def _palm(spec, site, name):
    hand = next(c for c in spec.contacts if c.site == "r_palm")
    return hand.model_copy(update={"site": site, "name": name})


def test_the_hand_contact_is_the_scenarios_palm_either_side():
    spec = _spec()
    assert spec.palm_site == "r_palm"
    feet = tuple(c for c in spec.contacts if c.site not in ("r_palm", "l_palm"))
    left = dataclasses.replace(spec, contacts=(*feet, _palm(spec, "l_palm", "left_hand")))
    assert left.palm_site == "l_palm"


def test_two_palms_at_one_press_point_are_refused_naming_both():
    spec = _spec()
    both = (*spec.contacts, _palm(spec, "l_palm", "left_hand"))
    with pytest.raises(InputError) as e:
        dataclasses.replace(spec, contacts=both)
    assert e.value.field == "contact"
    assert str(e.value).endswith(
        "contacts 'right_hand' and 'left_hand' press at overlapping wall points "
        "(y = -0.2 and -0.2 m, height 1.1 and 1.1 m): give each hand its own press_lateral "
        "(or press_height) so that their pads do not overlap"
    )


def test_two_palms_apart_are_two_hands_each_with_its_press_point_and_profile():
    spec = _spec()
    profile = spec.force.model_copy(update={"target": 25.0})
    left = _palm(spec, "l_palm", "left_hand").model_copy(
        update={"press_lateral": 0.2, "force": profile}
    )
    two = dataclasses.replace(spec, contacts=(*spec.contacts, left))
    assert [(h.name, h.site, h.press, h.force.target) for h in two.hands] == [
        ("right_hand", "r_palm", (-0.2, 1.1), 60.0),
        ("left_hand", "l_palm", (0.2, 1.1), 25.0),
    ]
    assert two.palm_site == "r_palm"  # the first hand


@pytest.mark.parametrize(
    ("site", "mode", "message"),
    [
        (
            "r_palm",
            "fixed",
            "contact 'right_hand' on r_palm has mode 'fixed': the push-wall controller "
            "regulates a hand's normal force; allowed: 'prescribed' or 'sliding'",
        ),
        (
            "r_sole",
            "prescribed",
            "contact 'right_foot' on r_sole has mode 'prescribed': the push-wall controller "
            "keeps the soles on the floor; allowed: 'fixed'",
        ),
    ],
)
def test_a_contact_the_controller_cannot_use_is_refused(site, mode, message):
    spec = _spec()
    changed = tuple(
        c.model_copy(update={"mode": mode}) if c.site == site else c for c in spec.contacts
    )
    with pytest.raises(InputError) as e:
        dataclasses.replace(spec, contacts=changed)
    assert e.value.field == "contact" and str(e.value).endswith(message)


def test_two_contacts_on_one_site_are_refused():
    spec = _spec()
    again = (*spec.contacts, _palm(spec, "r_palm", "second_right_hand"))
    with pytest.raises(
        InputError, match=r"'right_hand', 'second_right_hand' are both on site r_palm"
    ):
        dataclasses.replace(spec, contacts=again)
