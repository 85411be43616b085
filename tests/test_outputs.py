"""A run's output folder: staged, strict JSON, checked before a run."""

import json
import math

import numpy as np
import pytest

from balance_sim.exceptions import InputError
from balance_sim.outputs import check_out_dir, json_ready, staged_output, write_json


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
    assert [p.name for p in out.iterdir()] == ["new.txt"]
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
