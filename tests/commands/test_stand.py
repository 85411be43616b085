"""`balance-sim stand`: the robot holds half-sitting; metrics.json; bad arguments."""

import json

import numpy as np
import pytest

from balance_sim.cli import main
from balance_sim.stand import simulate_stand

REQUIRED = {
    "status",
    "duration_s",
    "mass_kg",
    "height_m",
    "weight_N",
    "foot_force_sum_N",
    "max_base_drift_m",
    "max_foot_slip_m",
    "realtime_factor",
}


@pytest.fixture(scope="module")
def ten_seconds():
    return simulate_stand(10.0)


def test_stands_ten_seconds(ten_seconds):
    m = ten_seconds
    assert m.status == "ok", m.fault
    assert m.fault is None
    assert m.duration_s == pytest.approx(10.0)
    assert all(count == 0 for count in m.mujoco_warnings.values())
    assert m.mujoco_warnings  # the counters were read
    # Issue 2: foot forces within 1 % of m g, base drift < 2 mm, foot slip < 0.5 mm.
    assert m.weight_N == pytest.approx(39.0 * 9.81, rel=0.015)
    assert m.foot_force_sum_N == pytest.approx(m.weight_N, rel=0.01)
    assert m.max_base_drift_m < 2e-3
    assert m.max_foot_slip_m < 0.5e-3
    # Still half-sitting at the end (waist 0.747 m at the start).
    assert m.waist_height_m == pytest.approx(0.747, abs=0.005)


def test_writes_metrics_json(tmp_path, capsys):
    out = tmp_path / "runs" / "stand"
    assert main(["stand", "--duration", "1", "--out", str(out)]) == 0
    data = json.loads((out / "metrics.json").read_text())
    assert REQUIRED <= set(data)
    assert data["status"] == "ok"
    assert data["duration_s"] == pytest.approx(1.0)
    assert data["mass_kg"] == pytest.approx(39.0, abs=0.5)
    assert data["height_m"] == pytest.approx(1.51, abs=0.02)
    assert data["foot_force_sum_N"] == pytest.approx(data["weight_N"], rel=0.01)
    assert np.isfinite(data["realtime_factor"]) and data["realtime_factor"] > 0
    # Nothing but the output folder is left next to it (no temp folders).
    assert [p.name for p in (tmp_path / "runs").iterdir()] == ["stand"]
    assert "stand: ok" in capsys.readouterr().out


def test_the_g1_stands_on_its_servos(tmp_path, capsys):
    out = tmp_path / "g1"
    assert main(["stand", "--robot", "g1", "--duration", "2", "--out", str(out)]) == 0
    data = json.loads((out / "metrics.json").read_text())
    assert data["status"] == "ok"
    assert data["mass_kg"] == pytest.approx(34.43, abs=0.01)  # Menagerie's 34.39 + 4 pads
    assert data["foot_force_sum_N"] == pytest.approx(data["weight_N"], rel=0.01)
    assert data["max_foot_slip_m"] < 0.5e-3
    assert data["mujoco_warnings"] == {k: 0 for k in data["mujoco_warnings"]}


def test_existing_folder_keeps_its_other_files(tmp_path):
    out = tmp_path / "stand"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "metrics.json").write_text("old")
    assert main(["stand", "--duration", "1", "--out", str(out)]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / "metrics.json").read_text())["status"] == "ok"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stand"]


@pytest.mark.parametrize("value", ["abc", "0.5", "nan", "inf", "-3", "4000"])
def test_bad_duration_exits_2_with_one_line(tmp_path, capsys, value):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_info:
        main(["stand", "--duration", value, "--out", str(out)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "argument --duration: must be a number of seconds in [1, 3600]" in err
    assert not out.exists()


def test_out_that_is_a_file_exits_2(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["stand", "--duration", "1", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "'--out': exists and is not a folder" in err
    assert target.read_text() == "x"
