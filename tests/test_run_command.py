"""Issue 16 items 3-5 and issue 15 item 4 through ``balance-sim run/push-wall/wipe``."""

import json
import math

import pytest

from balance_sim.cli import main
from balance_sim.outputs import MARKER


def _strict_json(path):
    return json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in {path}"))


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    return code, out


@pytest.mark.slow
def test_a_run_cut_short_is_incomplete_with_null_figures_and_says_when_the_hold_starts(
    tmp_path, capsys
):
    out = tmp_path / "short"
    code, text = _run(["push-wall", "--duration", "0.5", "--no-log", "--out", str(out)], capsys)
    assert code == 0
    m = _strict_json(out / "metrics.json")
    assert m["status"] == "incomplete"
    assert m["hold_force_mean_N"] is None and m["hold_force_rmse_N"] is None
    note = (
        "incomplete: the run ends at t = 0.5 s, before its phases end at t = 17 s; "
        "the hold would start at t = 7 s (force.approach + force.ramp_up)"
    )
    assert m["notes"] == [note]
    assert m["unmeasured"]["hold_force_mean_N"] == f"not measured: {note}"
    assert note in " ".join(text.split())  # printed (rich may wrap it)
    # --no-log: the outputs line lists what is there, and no run.rrd
    outputs = " ".join(text.split()).split("outputs: ")[1]
    assert "run.rrd" not in outputs and "metrics.json" in outputs and "scenario.toml" in outputs
    assert not (out / "run.rrd").exists()
    code, _ = _run(
        ["push-wall", "--duration", "0.5", "--no-log", "--out", str(out), "--check"], capsys
    )
    assert code == 1  # incomplete is not the expected "ok"


@pytest.mark.slow
def test_the_resolved_scenario_reruns_to_the_same_state(tmp_path, capsys):
    first = tmp_path / "first"
    argv = ["wipe", "--duration", "0.4", "--no-log", "--set", "contact.right_hand.friction=0.25"]
    assert _run([*argv, "--set", "force.target=25", "--out", str(first)], capsys)[0] == 0
    again = tmp_path / "again"
    assert (
        _run(["run", str(first / "scenario.toml"), "--no-log", "--out", str(again)], capsys)[0] == 0
    )
    a, b = _strict_json(first / "metrics.json"), _strict_json(again / "metrics.json")
    assert a["state_sha256"] == b["state_sha256"]
    assert a["scenario_sha256"] == b["scenario_sha256"]
    assert a["target_force_N"] == 25.0


@pytest.mark.slow
def test_default_folders_never_overwrite_and_latest_follows(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    short = ["--duration", "0.05", "--no-log"]
    for _ in range(2):
        assert _run(["push-wall", *short], capsys)[0] == 0
    assert _run(["push-wall", "--force", "40", *short], capsys)[0] == 0
    assert _run(["wipe", "--pattern", "circle", *short], capsys)[0] == 0
    runs = tmp_path / "runs"
    assert sorted(p.name for p in runs.iterdir()) == [
        "latest",
        "push_wall-hrp4-centroidal-qp-40N-001",
        "push_wall-hrp4-centroidal-qp-60N-001",
        "push_wall-hrp4-centroidal-qp-60N-002",
        "wipe-hrp4-centroidal-qp-circle-30N-001",
    ]
    assert (runs / "latest").resolve().name == "wipe-hrp4-centroidal-qp-circle-30N-001"
    assert (runs / "latest" / MARKER).is_file()
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "data.csv").write_text("1,2\n")
    code = main(["push-wall", *short, "--out", str(mine)])
    assert code == 2 and (mine / "data.csv").read_text() == "1,2\n"
    assert "holds files balance-sim did not write (data.csv)" in capsys.readouterr().err


@pytest.mark.slow
def test_a_palm_that_hits_the_wall_ends_the_run_as_an_impact(tmp_path, capsys):
    out = tmp_path / "impact"
    fast = ["approach_speed=0.5", "contact_speed=0.5", "max_speed=1.0", "slowdown_distance=0"]
    sets = [a for s in fast for a in ("--set", f"controller.hand.{s}")]
    code, _ = _run(["push-wall", "--duration", "4", "--no-log", "--out", str(out), *sets], capsys)
    assert code == 0
    m = _strict_json(out / "metrics.json")
    assert m["status"] == "impact"
    assert m["duration_s"] < 2.0  # the run stopped at the touch
    impact = [e for e in m["events"] if "impact: the palm hit the wall at" in e]
    assert len(impact) == 1 and "(over 10 x force.contact_threshold = 30 N)" in impact[0]
    force = float(impact[0].split("wall at ")[1].split(" N")[0])
    assert force > 30.0 and math.isfinite(force)


@pytest.mark.slow
def test_a_good_run_at_another_target_passes_its_check(tmp_path, capsys):
    out = tmp_path / "forty"
    argv = ["push-wall", "--set", "force.target=40", "--check", "--no-log", "--out", str(out)]
    code, text = _run(argv, capsys)
    m = _strict_json(out / "metrics.json")
    assert code == 0, text
    assert m["status"] == "ok" and m["success"] == {"passed": True}
    assert abs(m["hold_force_mean_N"] - 40.0) <= 2.0
