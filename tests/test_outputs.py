"""A run's output folder: staged, strict JSON, checked before a run."""

import json
import math

import numpy as np
import pytest

from balance_sim.exceptions import InputError
from balance_sim.outputs import (
    MARKER,
    check_out_dir,
    json_ready,
    link_latest,
    new_run_dir,
    staged_output,
    variant_label,
    variant_name,
    write_json,
)


def test_strict_json_has_no_nan_and_no_numpy():
    value = {"a": np.float64(1.5), "b": [math.nan, np.inf, 2], "c": np.array([1.0, np.nan]), 3: ()}
    assert json_ready(value) == {"a": 1.5, "b": [None, None, 2], "c": [1.0, None], "3": []}
    assert type(json_ready(value)["a"]) is float


def test_write_json_is_strict_and_leaves_no_temporary_file(tmp_path):
    path = write_json(tmp_path / "sub" / "m.json", {"x": math.nan})
    assert json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(c)) == {"x": None}
    assert [p.name for p in path.parent.iterdir()] == ["m.json"]


def test_staged_output_replaces_the_folder_only_on_success(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(RuntimeError), staged_output(out) as stage:
        (stage / "new.txt").write_text("new")
        raise RuntimeError("interrupted")
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
    assert [p.name for p in out.iterdir()] == ["old.txt"]
    with staged_output(out) as stage:
        (stage / "new.txt").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "new.txt"]
    with staged_output(None) as nothing:
        assert nothing is None


def test_an_out_that_is_a_file_is_bad_input(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match=r"field '--out': exists and is not a folder"):
        check_out_dir(f)
    with pytest.raises(InputError, match="cannot write into"):
        check_out_dir(f / "below")  # its parent is a file
    check_out_dir(tmp_path / "new" / "folder")  # may be created


def test_an_out_holding_foreign_files_is_refused_and_one_written_by_a_run_is_not(tmp_path):
    mine = tmp_path / "notes"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    with pytest.raises(InputError, match=r"field '--out': holds files balance-sim did not write"):
        check_out_dir(mine)
    assert (mine / "thesis.tex").read_text() == "years of work"
    run = tmp_path / "run"
    with staged_output(run) as stage:
        (stage / "metrics.json").write_text("{}")
    assert (run / MARKER).is_file()
    (run / "extra.txt").write_text("x")  # a folder balance-sim wrote may be replaced
    check_out_dir(run)
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    for name in ("metrics.json", "run.rrd", "force.png"):
        (legacy / name).write_text("")
    check_out_dir(legacy)  # a run folder from before the marker
    check_out_dir(tmp_path / "empty")


def test_each_default_run_gets_a_new_folder_and_latest_follows(tmp_path):
    root = tmp_path / "runs"
    first = new_run_dir(root, "push_wall-hrp4-centroidal-qp-60N")
    second = new_run_dir(root, "push_wall-hrp4-centroidal-qp-60N")
    other = new_run_dir(root, "push_wall-hrp4-centroidal-qp-40N")
    assert [first.name, second.name, other.name] == [
        "push_wall-hrp4-centroidal-qp-60N-001",
        "push_wall-hrp4-centroidal-qp-60N-002",
        "push_wall-hrp4-centroidal-qp-40N-001",
    ]
    link = link_latest(first)
    assert link is not None and link.resolve() == first.resolve()
    link_latest(second)
    assert (root / "latest").resolve() == second.resolve()
    assert sorted(p.name for p in root.iterdir() if p.name.startswith(".")) == []


def test_the_variant_names_robot_controller_pattern_and_force():
    from balance_sim.scenario import find_scenario, load_scenario

    wipe = load_scenario(find_scenario("wipe"), {"wipe.pattern": "circle"}).scenario
    push = load_scenario(find_scenario("push_wall"), {"force.target": 40.0}).scenario
    assert variant_name(wipe) == "wipe-hrp4-centroidal-qp-circle-30N"
    assert variant_name(push) == "push_wall-hrp4-centroidal-qp-40N"
    assert variant_label(wipe) == "wipe (hrp4, circle, 30 N)"
