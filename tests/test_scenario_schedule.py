"""Contact schedules in a scenario file ([[contact.phase]]): each refusal names its field."""

from __future__ import annotations

import pytest
from test_validation_matrix import assert_refused, run_cli

from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR, load_scenario

MOVE = "mode = 'sliding'\ndisplacement = [0.0, 0.3, 0.0]\nspeed = 0.1\n"


def _user(tmp_path, text):
    """Write a scenario extending wipe_stop_go (hold 7 to 23.5 s) with ``text`` on top."""
    p = tmp_path / "user.toml"
    p.write_text("extends = 'wipe_stop_go'\nname = 'user'\n" + text)
    return p


def _phases(*tables: str, contact: str = "right_hand") -> str:
    return "".join(f"[[contact.{contact}.phase]]\n{t}\n" for t in tables)


@pytest.mark.parametrize(
    ("text", "field", "message"),
    [
        (
            _phases("start = 5.0\n" + MOVE),
            "contact.right_hand.phase.0.start",
            "is 5 s, outside the hand's force hold (7 to 23.5 s",
        ),
        (
            _phases("start = 22.0\n" + MOVE),
            "contact.right_hand.phase.0",
            "its move ends at 25.4 s, after the hand's force hold ends (23.5 s)",
        ),
        (
            _phases("start = 8.0\n" + MOVE, "start = 9.0\nmode = 'fixed'"),
            "contact.right_hand.phase.0",
            "ends at 11.4 s, after phase 1 starts (9 s)",
        ),
        (
            _phases("start = 9.0\nmode = 'fixed'", "start = 8.0\nmode = 'fixed'"),
            "contact.right_hand.phase.1.start",
            "not after phase 0 (9 s): list the phases in time order",
        ),
        (
            _phases("start = 8.0\n" + MOVE.replace("[0.0, 0.3", "[0.05, 0.3")),
            "contact.right_hand.phase.0.displacement",
            "a palm slides in the wall's plane; allowed (0, y, z)",
        ),
        (
            _phases("start = 8.0\n" + MOVE.replace("speed = 0.1", "speed = 0.005")),
            "contact.right_hand.phase.0.speed",
            "not above the sticking speed wipe.min_speed (0.01 m/s)",
        ),
        (
            "[contact.right_hand]\nmode = 'sliding'\n",
            "contact.right_hand.mode",
            "a scheduled hand starts 'prescribed'",
        ),
        (
            _phases("start = 8.0\nnormal_force = 30.0\n" + MOVE, contact="right_foot"),
            "contact.right_foot.phase.0.mode",
            "unload the sole first with a 'prescribed' phase",
        ),
        (
            _phases("start = 8.0\nmode = 'prescribed'\nnormal_force = 30.0", contact="right_foot")
            + _phases("start = 9.0\nmode = 'prescribed'\nnormal_force = 30.0", contact="left_foot"),
            "contact.left_foot.phase.0",
            "starts at 9 s while right_foot is unloaded or sliding (to the end of the run)",
        ),
    ],
    ids=[
        "before-hold",
        "after-hold",
        "overrun",
        "order",
        "off-wall",
        "too-slow",
        "sliding",
        "sole",
        "both-soles",
    ],
)
def test_a_bad_schedule_is_refused_with_its_field_named(tmp_path, capsys, text, field, message):
    path = _user(tmp_path, text)
    with pytest.raises(InputError) as e:
        load_scenario(path)
    assert f"field '{field}': " in str(e.value) and message in str(e.value), str(e.value)
    out = tmp_path / "out"
    code, err = run_cli(["run", str(path), "--out", str(out), "--no-log"], capsys)
    assert_refused(code, err, field, message, source=path)
    assert not out.exists()


def test_the_shipped_schedule_loads_as_written():
    sc = load_scenario(SCENARIO_DIR / "wipe_stop_go.toml").scenario
    hand = sc.hands[0].contact
    assert [p.mode for p in hand.phase] == ["sliding", "fixed"] * 3
    assert hand.schedule.switch_times() == [8.0, 11.4, 12.4, 15.8, 16.8, 20.2]
    assert sc.variant() == "wipe_stop_go-hrp4-centroidal-qp-30N"  # its own moves, no pattern
