from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from doubles import STANCE_FOOT, STANCE_SLIDING_HAND

from balance_sim.balance.contact import ContactMode
from balance_sim.balance.stance import ContactSpec, load_stance
from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR

STANCES = SCENARIO_DIR / "stances"

HEAD = "mass = 39.0\n"
FOOT = STANCE_FOOT
HAND = STANCE_SLIDING_HAND


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "stance.toml"
    p.write_text(text)
    return p


def error_of(tmp_path: Path, text: str) -> str:
    p = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_stance(p)
    message = str(info.value)
    assert str(p) in message  # every message names the file
    return message


def test_shipped_stances_load():
    push = load_stance(STANCES / "push_wall.toml")
    assert push.mass == 39.0 and push.gravity == 9.81 and push.com_height == 0.78
    assert [c.name for c in push.contacts] == ["right_foot", "left_foot", "right_hand"]
    hand = push.contacts[2]
    assert hand.mode is ContactMode.PRESCRIBED and hand.normal_force == 60.0
    np.testing.assert_allclose(hand.normal, [-1, 0, 0])
    np.testing.assert_allclose(hand.rotation[:, 0], [0, 0, 1])
    wipe = load_stance(STANCES / "wipe.toml")
    assert wipe.contacts[2].mode is ContactMode.SLIDING
    np.testing.assert_allclose(wipe.contacts[2].sliding_direction, [0, 1, 0])
    far = load_stance(STANCES / "wipe_far_feet.toml")
    gap = far.contacts[1].position[1] - far.contacts[0].position[1]
    assert gap == pytest.approx(0.45)
    assert load_stance(STANCES / "push_wall_infeasible.toml").contacts[2].normal_force == 300.0


def test_optional_fields(tmp_path):
    text = (
        "mass = 30.0\ngravity = 9.8\ncom_height = 0.7\n"
        "com_bounds = [[-0.2, 0.4], [-0.3, 0.3]]\n"
        + FOOT.replace("friction = 0.5", "friction = 0.5\nmax_normal_force = 500.0")
        + HAND.replace("normal_force = 30.0", "normal_force = 30.0\nmin_normal_force = 5.0")
    )
    s = load_stance(write(tmp_path, text))
    assert (s.mass, s.gravity, s.com_height) == (30.0, 9.8, 0.7)
    np.testing.assert_allclose(s.com_bounds, [[-0.2, 0.4], [-0.3, 0.3]])
    assert s.contacts[0].max_normal_force == 500.0
    assert s.contacts[1].min_normal_force == 5.0
    assert s.source == tmp_path / "stance.toml"


@pytest.mark.parametrize(
    ("text", "field", "detail"),
    [
        (HEAD.replace("39.0", "-39.0") + FOOT, "mass", "greater than 0"),
        (HEAD.replace("39.0", "nan") + FOOT, "mass", "finite"),
        (HEAD + FOOT.replace("friction = 0.5", "friction = -0.5"), "contact[0].friction",
         "greater than or equal to 0"),
        (HEAD + FOOT.replace("0.12", "inf"), "contact[0].half_length", "finite"),
        (HEAD + FOOT.replace("half_width = 0.065", "half_width = -1"), "contact[0].half_width",
         "greater than or equal to 0"),
        (HEAD + FOOT.replace("normal = [0, 0, 1]", "normal = [0, 0, 0]"), "contact[0].normal",
         "non-zero"),
        (HEAD + FOOT.replace("x_axis = [1, 0, 0]", "x_axis = [0, 0, 2]"), "contact[0].x_axis",
         "parallel"),
        (HEAD + FOOT.replace("normal = [0, 0, 1]", "normal = [0, 1]"), "contact[0].normal[2]",
         "missing"),
        (HEAD + FOOT + HAND.replace("sliding_direction = [0, 1, 0]\n", ""),
         "contact[1].sliding_direction", "required for mode 'sliding'"),
        (HEAD + FOOT + HAND.replace("[0, 1, 0]", "[-2, 0, 0]"),
         "contact[1].sliding_direction", "along the normal"),
        (HEAD + FOOT.replace("friction = 0.5", "friction = 0.5\nnormal_force = 10.0"),
         "contact[0].normal_force", "absent for mode 'fixed'"),
        (HEAD + FOOT + HAND.replace('"sliding"', '"prescribed"'),
         "contact[1].sliding_direction", "only for mode 'sliding'"),
        (HEAD + FOOT + HAND.replace("normal_force = 30.0\n", ""),
         "contact[1].normal_force", "required for mode 'sliding'"),
        (HEAD + FOOT + HAND.replace('"sliding"', '"rolling"'),
         "contact[1].mode", "'fixed', 'prescribed' or 'sliding'"),
        (HEAD + FOOT + FOOT, "contact", "duplicate contact names: right_foot"),
        (HEAD + FOOT.replace("friction = 0.5", "friction = 0.5\nfriction_coef = 1"),
         "contact[0].friction_coef", "unknown field"),
        (HEAD + "masse = 3\n" + FOOT, "masse", "unknown field"),
        (FOOT, "mass", "missing"),
        (HEAD, "contact", "missing"),
        (HEAD + "com_bounds = [[0.4, -0.2], [-0.3, 0.3]]\n" + FOOT, "com_bounds", "reversed"),
        (HEAD + FOOT.replace("friction = 0.5", "friction = 0.5\nmin_normal_force = 50\n"
                             "max_normal_force = 10"),
         "contact[0].max_normal_force", ">= min_normal_force"),
    ],
)  # fmt: skip
def test_every_error_names_the_field(tmp_path, text, field, detail):
    message = error_of(tmp_path, text)
    assert f"'{field}'" in message
    assert detail in message


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_stance(tmp_path / "absent.toml")
    with pytest.raises(InputError, match="not valid TOML"):
        load_stance(write(tmp_path, "mass = = 3"))


def test_contact_spec_is_reusable():
    spec = ContactSpec(
        name="palm",
        position=(0.4, 0.0, 1.0),
        normal=(-1.0, 0.0, 0.0),
        x_axis=(0.0, 0.0, 1.0),
        half_length=0.03,
        half_width=0.04,
        friction=0.3,
        mode="prescribed",
        normal_force=20.0,
    )
    c = spec.to_contact()
    assert c.mode is ContactMode.PRESCRIBED and c.normal_force == 20.0
    np.testing.assert_allclose(c.rotation.T @ c.rotation, np.eye(3), atol=1e-12)
