"""Issue 16, items 1, 4 and 7: every file the program reads, and every override, refused cleanly.

Each case goes through ``balance_sim.cli.main``: exit 2, one paragraph on
stderr naming the file (or the override) and what was expected, no
traceback, and nothing written.
"""

import pytest
from test_validation_matrix import SCENARIO, STANCE, assert_refused, run_cli

from balance_sim.scenario import find_scenario

#: How each kind of file is read: (argv before the file, argv after it).
READERS = {
    "scenario": (["run"], ["--out", "{tmp}/out", "--no-log"]),
    "stance": (["support-area"], ["--plot", "{tmp}/out.png"]),
    "stance-centroidal": (["centroidal"], []),
    "baselines": (["regress", "--only", "stand", "--out", "{tmp}/out", "--baselines"], []),
}

BASELINES = "[variants.push_wall]\ncentroidal-qp = {}\n"


def _bad_file(tmp_path, kind):
    """Return the bad files of every class for one reader: (class, path, expected text)."""
    good = {"scenario": SCENARIO, "baselines": BASELINES}.get(kind, STANCE)
    other = STANCE if kind == "scenario" else SCENARIO
    cases = []
    missing = tmp_path / "missing.toml"
    cases.append(("missing", missing, "no such file"))
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    cases.append(("folder", folder, "is a folder, not a file"))
    loop = tmp_path / "loop.toml"
    loop.symlink_to(loop.name)
    cases.append(("unreadable", loop, "cannot be read: Too many levels of symbolic links"))
    latin = tmp_path / "latin1.toml"
    latin.write_bytes(("# caf\xe9\n" + good).encode("latin-1"))
    cases.append(("not-utf8", latin, "not UTF-8 text (byte 0xe9 at offset"))
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\x00\x01\x02rrd" * 10)
    cases.append(("binary", binary, "a binary file (it holds NUL bytes), not TOML"))
    broken = tmp_path / "broken.toml"
    broken.write_text(good + "\noops = \n")
    cases.append(("not-toml", broken, "not valid TOML"))
    wrong = tmp_path / "wrong_kind.toml"
    wrong.write_text(other)
    found = "a stance" if kind == "scenario" else "a scenario"
    cases.append(("wrong-kind", wrong, f"this is {found} ("))
    return cases


@pytest.mark.parametrize("reader", list(READERS))
def test_every_bad_file_class_is_refused(tmp_path, capsys, monkeypatch, reader):
    monkeypatch.chdir(tmp_path)
    kind = reader.split("-")[0]
    before, after = READERS[reader]
    for name, path, expected in _bad_file(tmp_path, kind):
        argv = [a.format(tmp=tmp_path) for a in [*before, str(path), *after]]
        code, err = run_cli(argv, capsys)
        assert_refused(code, err, "", expected, source=path if name != "missing" else None)
        assert str(path) in err, (name, err)
        assert not (tmp_path / "out").exists() and not (tmp_path / "out.png").exists(), name
        assert not (tmp_path / "runs").exists(), name


def test_a_scenario_given_as_a_stance_says_so(tmp_path, capsys):
    path = find_scenario("push_wall")
    code, err = run_cli(["support-area", str(path)], capsys)
    assert_refused(code, err, "", "this is a scenario (for 'balance-sim run'), not a stance")


FLAG_CASES = [
    ("abbreviated-flag", ["push-wall", "--forc", "40"], "", "unrecognized arguments: --forc"),
    ("abbreviated-set", ["run", "{scenario}", "--se", "seed=1"], "", "unrecognized arguments"),
    (
        "set-typo",
        ["push-wall", "--set", "force.tagret=40"],
        "--set force.tagret=40",
        "no field 'tagret' in force",
    ),
    (
        "set-bad-value",
        ["wipe", "--set", "wipe.pattern=spiral"],
        "--set wipe.pattern=spiral",
        "input should be 'strokes' or 'circle'",
    ),
    (
        "set-unknown-contact",
        ["run", "{scenario}", "--set", "contact.left_hand.friction=0.2"],
        "--set contact.left_hand.friction=0.2",
        "its elements: right_foot, left_foot, right_hand",
    ),
    ("set-no-equals", ["push-wall", "--set", "force.target"], "--set", "expected KEY=VALUE"),
    (
        "duration-below-a-tick",
        ["push-wall", "--duration", "0.001"],
        "--duration: field 'duration'",
        "must be at least one control period (control_period = 0.005 s), got 0.001 s",
    ),
    (
        "unreachable-wall",
        ["push-wall", "--set", "scene.wall_distance=0.9"],
        "",
        "cannot reach the wall point scene.wall_distance = 0.9 m, scene.palm_lateral = -0.2 m, "
        "scene.palm_height = 1.1 m",
    ),
    ("replay-port", ["replay", "{rrd}", "--port", "0"], "--port", "from 1 to 65535"),
]


@pytest.mark.parametrize(
    ("argv", "field", "allowed"), [c[1:] for c in FLAG_CASES], ids=[c[0] for c in FLAG_CASES]
)
def test_flag_and_override_refused(tmp_path, capsys, monkeypatch, argv, field, allowed):
    from balance_sim.logging.rerun_log import RerunLogger

    scenario = tmp_path / "ok.toml"
    scenario.write_text(SCENARIO)
    rrd = tmp_path / "run.rrd"
    with RerunLogger(rrd) as log:
        log.set_time(0.0)
        log.log_scalar("force/measured", 1.0)
    monkeypatch.chdir(tmp_path)
    argv = [a.format(scenario=scenario, rrd=rrd) for a in argv]
    code, err = run_cli(argv, capsys)
    assert_refused(code, err, field, allowed)
    assert not (tmp_path / "runs").exists()
