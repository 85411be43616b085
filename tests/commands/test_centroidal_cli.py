"""`balance-sim centroidal` and `balance-sim bench`: JSON, exit codes, bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from balance_sim.bench.qp import bench_qp
from balance_sim.cli import main
from balance_sim.scenario import SCENARIO_DIR

STANCES = SCENARIO_DIR / "stances"
MG = 39.0 * 9.81


def run_json(capsys, *argv):
    code = main(["centroidal", *argv, "--json"])
    out = capsys.readouterr()
    return code, (json.loads(out.out) if out.out.strip() else None), out.err


def test_push_wall_json(capsys):
    code, data, _ = run_json(capsys, str(STANCES / "push_wall.toml"))
    assert code == 0
    assert data["status"] == "solved"
    assert set(data) == {"status", "com", "wrenches", "solve_time_us"}
    assert set(data["wrenches"]) == {"right_foot", "left_foot", "right_hand"}
    forces = np.array([w["force"] for w in data["wrenches"].values()])
    np.testing.assert_allclose(forces.sum(axis=0), [0, 0, MG], atol=1e-6)
    # the CoM moves forward by about h F / (m g) (paper's statics, 60 N at 1 m)
    assert data["com"][0] == pytest.approx(1.0 * 60.0 / MG, abs=0.01)
    assert data["com"][2] == pytest.approx(0.78)
    assert data["solve_time_us"] > 0


def test_com_des_and_target_flags(capsys):
    code, data, _ = run_json(capsys, str(STANCES / "wipe.toml"), "--com-des", "0.05", "0.01")
    assert code == 0
    np.testing.assert_allclose(data["com"][:2], [0.05, 0.01], atol=1e-3)
    code, data, _ = run_json(capsys, str(STANCES / "wipe.toml"), "--com-target", "chebyshev")
    assert code == 0 and data["status"] == "solved"


def test_infeasible_stance_exits_3_with_status(capsys):
    code, data, err = run_json(capsys, str(STANCES / "push_wall_infeasible.toml"))
    assert code == 3
    assert data["status"] == "infeasible"
    assert data["com"] == [] and data["wrenches"] == {}
    assert "Traceback" not in err


def test_table_output(capsys):
    code = main(["centroidal", str(STANCES / "push_wall.toml")])
    out = capsys.readouterr().out
    assert code == 0
    assert "right_hand" in out and "solved" in out and "Newton-Euler" in out


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (("normal = [-1, 0, 0]", "normal = [0, 0, 0]"), "contact[2].normal"),
        (("mass = 39.0", "mass = -1.0"), "mass"),
        (('mode = "prescribed"', 'mode = "pushing"'), "contact[2].mode"),
        (("friction = 0.1", "friction = nan"), "contact[2].friction"),
    ],
)
def test_bad_stance_exits_2_naming_the_field(capsys, tmp_path, edit, field):
    text = (STANCES / "push_wall.toml").read_text()
    assert edit[0] in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(edit[0], edit[1]))
    code = main(["centroidal", str(path), "--json"])
    out = capsys.readouterr()
    assert code == 2
    assert f"field '{field}'" in out.err
    assert str(path) in out.err
    assert "Traceback" not in out.err
    assert out.out == ""


def test_bad_arguments_exit_2(capsys, tmp_path):
    assert main(["centroidal", str(tmp_path / "missing.toml")]) == 2
    assert "no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["centroidal", str(STANCES / "push_wall.toml"), "--com-target", "middle"])
    assert info.value.code == 2
    assert main(["centroidal", str(STANCES / "push_wall.toml"), "--com-des", "nan", "0"]) == 2
    assert "--com-des" in capsys.readouterr().err


def test_centroidal_as_a_subprocess_has_no_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("mass = 39.0\n")
    proc = subprocess.run(
        [sys.executable, "-m", "balance_sim.cli", "centroidal", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "field 'contact': missing required field" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bench_figures_are_consistent():
    """The benchmark's solvers agree on the optimum; times are reported, not asserted."""
    figures = bench_qp(n_ticks=40)
    assert set(figures["qp"]) == {"push_wall", "wipe", "push_wall_force_only"}
    for f in figures["qp"].values():
        assert f["failures"] == 0
        assert f["alternatives_max_abs_diff"]["daqp"] < 1e-6
        assert f["alternatives_max_abs_diff"]["quadprog"] < 1e-6
        assert f["ratio_vs_best_alternative"] > 0
    assert figures["qp_ratio_vs_best_alternative"] == max(
        figures["qp"][k]["ratio_vs_best_alternative"] for k in ("push_wall", "wipe")
    )


def test_bench_command_json(capsys):
    assert main(["bench", "--core", "--json", "--ticks", "12"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["qp_ratio_vs_best_alternative"] > 0
    for f in data["qp"].values():
        assert set(f["alternatives_solve_us"]) == {"daqp", "quadprog", "osqp"}
        assert f["failures"] == 0
    assert main(["bench", "--ticks", "3"]) == 2
    assert "--ticks" in capsys.readouterr().err
