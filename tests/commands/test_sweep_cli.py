"""``balance-sim sweep``: the flags, and bad input as one paragraph with exit 2."""

import pytest
from doubles import standing_scenario

from balance_sim.cli import main
from balance_sim.commands.sweep import parse_param
from balance_sim.exceptions import InputError


@pytest.fixture
def base(tmp_path):
    p = tmp_path / "sweepme.toml"
    p.write_text(standing_scenario("sweepme", 1.2))
    return p


@pytest.mark.parametrize(
    ("text", "sampled", "message"),
    [
        ("shove=1,2", False, "NAME is one of: push"),
        ("push", False, "expected NAME=V1,V2"),
        ("push=1,a", False, "'a' is not a number"),
        ("floor_friction=-0.1", False, "allowed [0, 5]"),
        ("push=0:100", False, "needs --samples N"),
        ("push=100:0", True, "reversed"),
        ("force=nan", False, "out of range"),
        ("noise=-1", False, "allowed [0, 100]"),
    ],
)
def test_bad_param_names_the_flag(text, sampled, message):
    with pytest.raises(InputError) as info:
        parse_param(text, sampled)
    assert "--param" in str(info.value) and message in str(info.value)


def test_cli_refuses_a_case_the_scenario_refuses(base, tmp_path, capsys):
    out = tmp_path / "sw"
    code = main(
        [
            "sweep",
            "push-wall",
            "--scenario",
            str(base),
            "--param",
            "push=10",
            "--push-time",
            "5.0",
            "--out",
            str(out),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and "fault[0].time" in err and "Traceback" not in err
    assert not out.exists()


def test_a_dotted_key_takes_numbers_and_words():
    assert parse_param("scene.wall_distance=0.4,0.5", False) == ("scene.wall_distance", [0.4, 0.5])
    assert parse_param("controller.kind=centroidal-qp,fixed-com", False) == (
        "controller.kind",
        ["centroidal-qp", "fixed-com"],
    )
    assert parse_param("scene.wall_friction=0.2:0.8", True) == ("scene.wall_friction", (0.2, 0.8))
    with pytest.raises(InputError, match="needs --samples"):
        parse_param("scene.wall_friction=0.2:0.8", False)


def test_cli_refuses_a_bad_set_before_writing(base, tmp_path, capsys):
    out = tmp_path / "sw"
    args = ["sweep", "push-wall", "--scenario", str(base), "--param", "push=0", "--out", str(out)]
    code = main([*args, "--set", "scene.wall_friction=-1"])
    err = capsys.readouterr().err
    assert code == 2 and "scene.wall_friction" in err and "Traceback" not in err
    assert not out.exists()
    code = main([*args, "--set", "nodots"])
    assert code == 2 and "expected KEY=VALUE" in capsys.readouterr().err


def test_a_sweep_started_again_with_its_out_resumes_from_its_stream(tmp_path, capsys):
    out = tmp_path / "sw"
    args = ["sweep", "push-wall", "--param", "force=60", "--duration", "0.2", "--jobs", "1"]
    assert main([*args, "--out", str(out)]) == 0
    first = (out / "cases.jsonl").read_text()
    capsys.readouterr()
    assert main([*args, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "0 runs on 1 local workers" in printed and "(1 cases done before" in printed
    assert (out / "cases.jsonl").read_text() == first  # nothing run again, nothing appended
