"""Issue 7, item 1: every invalid input is refused through the CLI.

Each case goes through ``balance_sim.cli.main``: exit 2, one message on stderr
that names the file (when there is one), the field and what is allowed, no
traceback, and no output folder.
"""

import re

import pytest
from doubles import FEET, STANCE_FOOT, STANCE_SLIDING_HAND

from balance_sim.cli import main

SCENARIO = (
    """\
name = "matrix"
duration = 0.5
[scene]
wall_friction = 0.5
[force]
target = 60.0"""
    + FEET
    + """\
[[contact]]
name = "right_hand"
site = "r_palm"
half_length = 0.04
half_width = 0.03
friction = 0.5
mode = "prescribed"
"""
)

STANCE = (
    "mass = 39.0\ncom_height = 0.78"
    + STANCE_FOOT
    + STANCE_FOOT.replace("right_foot", "left_foot").replace("-0.1,", "0.1,")[1:]
    + STANCE_SLIDING_HAND[1:]
)

PUSH = "[[fault]]\ntime = 0.1\nkind = 'push'\nforce = [-40.0, 0, 0]\nduration = 0.2\n"


def sub(text, old, new, count=1):
    assert old in text, old
    return text.replace(old, new, count)


# (id, file text, field named in the message, what is allowed)
SCENARIO_CASES = [
    (
        "missing-field",
        sub(SCENARIO, "half_width = 0.069\nfriction = 0.5\n", "half_width = 0.069\n"),
        "contact[0].friction",
        "missing",
    ),
    ("unknown-field", "colour = 'red'\n" + SCENARIO, "colour", "unknown field"),
    (
        "wrong-type",
        sub(SCENARIO, "duration = 0.5", "duration = 'long'"),
        "duration",
        "valid number",
    ),
    (
        "nan",
        sub(SCENARIO, "wall_friction = 0.5", "wall_friction = nan"),
        "scene.wall_friction",
        "finite number",
    ),
    ("infinite", sub(SCENARIO, "target = 60.0", "target = inf"), "force.target", "finite"),
    (
        "negative-friction",
        sub(SCENARIO, "\nfriction = 0.5", "\nfriction = -0.5"),
        "contact[0].friction",
        "greater than or equal to 0",
    ),
    (
        "negative-size",
        sub(SCENARIO, "half_width = 0.069", "half_width = -0.069"),
        "contact[0].half_width",
        "greater than or equal to 0",
    ),
    (
        "negative-mass",
        SCENARIO + "[[fault]]\nkind = 'mass-error'\nadd_mass = { torso = -50.0 }\n",
        "fault[0].add_mass.torso",
        "must stay > 0",
    ),
    (
        "duplicate-contact-names",
        sub(SCENARIO, 'name = "left_foot"', 'name = "right_foot"'),
        "right_foot",
        "names must be unique",
    ),
    (
        "unknown-site",
        sub(SCENARIO, 'site = "r_sole"', 'site = "r_knee"'),
        "contact[0].site",
        "'r_sole', 'l_sole', 'r_palm' or 'l_palm'",
    ),
    ("unknown-body", SCENARIO + PUSH + "body = 'torsoo'\n", "fault[0].body", "torso"),
    (
        "unknown-sensor",
        SCENARIO + "[[fault]]\ntime = 0.1\nkind = 'sensor-nan'\nsensor = 'RightHandSensor'\n",
        "fault[0].sensor",
        "'r_palm'",
    ),
    (
        "unknown-fault-kind",
        SCENARIO + "[[fault]]\ntime = 0.1\nkind = 'earthquake'\n",
        "fault[0].kind",
        "push, sensor-nan",
    ),
    (
        "fault-nan",
        SCENARIO + PUSH + sub(PUSH, "[-40.0, 0, 0]", "[nan, 0, 0]"),
        "fault[1].force[0]",
        "finite number",
    ),
    (
        "fault-after-end",
        SCENARIO + sub(PUSH, "time = 0.1", "time = 5.0"),
        "fault[0].time",
        "0 <= time < duration",
    ),
    (
        "timestep-not-dividing",
        "timestep = 0.002\n" + SCENARIO,
        "timestep",
        "e.g. 0.001 or 0.0025",
    ),
    (
        "controller-gain",
        SCENARIO + "[controller.com]\nweight = -1.0\n",
        "controller.com.weight",
        "greater than 0",
    ),
    (
        "sliding-without-direction",
        sub(SCENARIO, 'mode = "prescribed"', 'mode = "sliding"'),
        "contact[2].mode",
        "add one, or use mode 'fixed' or 'prescribed'",
    ),
    ("bad-toml", SCENARIO + "oops = \n", "", "not valid TOML"),
]

STANCE_CASES = [
    ("negative-mass", sub(STANCE, "mass = 39.0", "mass = -39.0"), "mass", "greater than 0"),
    (
        "missing-field",
        sub(STANCE, "position = [0.0, -0.1, 0.0]\n", ""),
        "contact[0].position",
        "missing",
    ),
    ("unknown-field", "colour = 1\n" + STANCE, "colour", "unknown field"),
    ("wrong-type", sub(STANCE, "mass = 39.0", "mass = 'heavy'"), "mass", "valid number"),
    (
        "nan",
        sub(STANCE, "normal = [0, 0, 1]", "normal = [nan, 0, 1]"),
        "contact[0].normal[0]",
        "finite number",
    ),
    (
        "infinite",
        sub(STANCE, "com_height = 0.78", "com_height = inf"),
        "com_height",
        "finite number",
    ),
    (
        "negative-friction",
        sub(STANCE, "friction = 0.5", "friction = -0.5"),
        "contact[0].friction",
        "greater than or equal to 0",
    ),
    (
        "negative-size",
        sub(STANCE, "half_length = 0.12", "half_length = -0.12"),
        "contact[0].half_length",
        "greater than or equal to 0",
    ),
    (
        "zero-normal",
        sub(STANCE, "normal = [0, 0, 1]", "normal = [0, 0, 0]"),
        "contact[0].normal",
        "non-zero vector",
    ),
    (
        "x-axis-parallel",
        sub(STANCE, "x_axis = [1, 0, 0]", "x_axis = [0, 0, 2]"),
        "contact[0].x_axis",
        "must lie in the contact surface",
    ),
    (
        "sliding-without-direction",
        sub(STANCE, "sliding_direction = [0, 1, 0]\n", ""),
        "contact[2].sliding_direction",
        "required for mode 'sliding'",
    ),
    (
        "sliding-along-normal",
        sub(STANCE, "sliding_direction = [0, 1, 0]", "sliding_direction = [-2, 0, 0]"),
        "contact[2].sliding_direction",
        "component in the contact surface",
    ),
    (
        "duplicate-contact-names",
        sub(STANCE, 'name = "left_foot"', 'name = "right_foot"'),
        "contact",
        "names must be unique",
    ),
    (
        "unknown-mode",
        sub(STANCE, 'mode = "sliding"', 'mode = "glued"'),
        "contact[2].mode",
        "'fixed', 'prescribed' or 'sliding'",
    ),
]


def run_cli(argv, capsys):
    """Return (exit code, stderr) of the CLI, argparse's own exits included."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.err


def assert_refused(code, err, field, allowed, source=None):
    assert code == 2, err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err  # one paragraph
    if field:
        assert re.search(rf"field '[^']*{re.escape(field)}|{re.escape(field)}", err), err
    assert allowed in err, err
    if source is not None:
        assert str(source) in err, err


@pytest.mark.parametrize(
    ("text", "field", "allowed"),
    [c[1:] for c in SCENARIO_CASES],
    ids=[c[0] for c in SCENARIO_CASES],
)
def test_scenario_file_refused(tmp_path, capsys, text, field, allowed):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "runs" / "bad"
    code, err = run_cli(["run", str(path), "--out", str(out), "--no-log"], capsys)
    assert_refused(code, err, field, allowed, source=path)
    assert not out.exists()
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


@pytest.mark.parametrize("command", ["centroidal", "support-area"])
@pytest.mark.parametrize(
    ("text", "field", "allowed"),
    [c[1:] for c in STANCE_CASES],
    ids=[c[0] for c in STANCE_CASES],
)
def test_stance_file_refused(tmp_path, capsys, command, text, field, allowed):
    path = tmp_path / "bad_stance.toml"
    path.write_text(text)
    plot = tmp_path / "area.png"
    argv = [command, str(path)] + (["--plot", str(plot)] if command == "support-area" else [])
    code, err = run_cli(argv, capsys)
    assert_refused(code, err, field, allowed, source=path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad_stance.toml"]


FLAG_CASES = [
    ("run-duration-negative", ["run", "{scenario}", "--duration", "-1"], "--duration", "positive"),
    ("run-duration-nan", ["run", "{scenario}", "--duration", "nan"], "--duration", "positive"),
    (
        "run-seed-negative",
        ["run", "{scenario}", "--seed", "-1"],
        "seed",
        "greater than or equal to 0",
    ),
    ("run-missing-file", ["run", "{tmp}/nope.toml"], "nope.toml", "give a .toml file or one of"),
    ("run-unknown-scenario", ["run", "no_such_scenario"], "", "push_wall"),
    ("push-wall-force-negative", ["push-wall", "--force", "-5"], "--force", ">= 0 N"),
    ("push-wall-force-inf", ["push-wall", "--force", "inf"], "--force", "finite force"),
    (
        "push-wall-controller",
        ["push-wall", "--controller", "magic"],
        "--controller",
        "'centroidal-qp', 'fixed-com'",
    ),
    (
        "push-wall-duration-type",
        ["push-wall", "--duration", "long"],
        "--duration",
        "invalid float value",
    ),
    (
        "centroidal-com-des-nan",
        ["centroidal", "{stance}", "--com-des", "nan", "0"],
        "--com-des",
        "two finite numbers",
    ),
    (
        "centroidal-com-target",
        ["centroidal", "{stance}", "--com-target", "middle"],
        "--com-target",
        "'centroid', 'chebyshev'",
    ),
    ("unknown-command", ["teleport"], "", "invalid choice"),
    ("sweep-param-name", ["sweep", "push-wall", "--param", "shove=1"], "--param", "push"),
    (
        "sweep-param-value",
        ["sweep", "push-wall", "--param", "push=1,x"],
        "--param push",
        "not a number",
    ),
    (
        "sweep-param-range",
        ["sweep", "push-wall", "--param", "floor_friction=-1"],
        "--param floor_friction",
        "allowed [0, 5]",
    ),
    ("sweep-no-param", ["sweep", "push-wall"], "--param", "push=0,40,80"),
    ("sweep-jobs", ["sweep", "push-wall", "--param", "push=0", "--jobs", "0"], "--jobs", ">= 1"),
    (
        "sweep-samples",
        ["sweep", "push-wall", "--param", "push=0:9", "--samples", "0"],
        "--samples",
        "positive",
    ),
    ("sweep-experiment", ["sweep", "wipe"], "experiment", "'push-wall'"),
    ("soak-minutes", ["soak", "--minutes", "nan"], "--minutes", "positive number"),
]


@pytest.mark.parametrize(
    ("argv", "field", "allowed"),
    [c[1:] for c in FLAG_CASES],
    ids=[c[0] for c in FLAG_CASES],
)
def test_flag_refused(tmp_path, capsys, monkeypatch, argv, field, allowed):
    scenario = tmp_path / "ok.toml"
    scenario.write_text(SCENARIO)
    stance = tmp_path / "ok_stance.toml"
    stance.write_text(STANCE)
    monkeypatch.chdir(tmp_path)  # the default output folder would be ./runs
    argv = [a.format(scenario=scenario, stance=stance, tmp=tmp_path) for a in argv]
    code, err = run_cli(argv, capsys)
    assert_refused(code, err, field, allowed)
    assert not (tmp_path / "runs").exists()
