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


def test_two_palms_are_refused_naming_both():
    spec = _spec()
    both = (*spec.contacts, _palm(spec, "l_palm", "left_hand"))
    with pytest.raises(InputError) as e:
        dataclasses.replace(spec, contacts=both)
    assert e.value.field == "contact"
    assert "takes exactly one hand contact, on r_palm or l_palm; the scenario has " in str(e.value)
    assert "'right_hand' on r_palm, 'left_hand' on l_palm" in str(e.value)


def test_two_contacts_on_one_site_are_refused():
    spec = _spec()
    again = (*spec.contacts, _palm(spec, "r_palm", "second_right_hand"))
    with pytest.raises(
        InputError, match=r"'right_hand', 'second_right_hand' are both on site r_palm"
    ):
        dataclasses.replace(spec, contacts=again)
