import json

import numpy as np
import pytest

from balance_sim.balance import polygon
from balance_sim.cli import main
from balance_sim.scenario import SCENARIO_DIR

STANCES = SCENARIO_DIR / "stances"

TILTED_FOOT = """
mass = 39.0
[[contact]]
name = "right_foot"
position = [0.0, -0.1, 0.0]
normal = [0, 0, 1]
x_axis = [1, 0, 0]
half_length = 0.12
half_width = 0.065
friction = 0.5
mode = "fixed"

[[contact]]
name = "left_foot"
position = [0.0, 0.1, 0.05]
normal = [0.2, 0, 1]
x_axis = [1, 0, 0]
half_length = 0.12
half_width = 0.065
friction = 0.5
mode = "fixed"
"""


def run_json(capsys, argv):
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    return code, json.loads(out), err


@pytest.mark.parametrize("method", ["exact", "paper"])
def test_json_output(capsys, method):
    code, data, _ = run_json(
        capsys, ["support-area", str(STANCES / "push_wall.toml"), "--method", method]
    )
    assert code == 0
    assert set(data) == {"method", "vertices", "area_m2", "time_us"}
    assert data["method"] == method
    v = np.array(data["vertices"])
    assert v.shape[1] == 2 and len(v) >= 4
    # counter-clockwise: positive signed area equal to the reported one
    assert polygon.area(v) == pytest.approx(data["area_m2"], rel=1e-12)
    assert data["area_m2"] > 0.05
    assert data["time_us"] > 0
    # the 60 N wall push moves the region forward by about h F / (m g) = 0.157 m
    assert polygon.centroid(v)[0] == pytest.approx(1.0 * 60.0 / (39.0 * 9.81), abs=0.03)


def test_infeasible_stance_exits_3_with_no_vertices(capsys):
    code, data, _ = run_json(capsys, ["support-area", str(STANCES / "push_wall_infeasible.toml")])
    assert code == 3
    assert data["vertices"] == []
    assert data["area_m2"] == 0.0


def test_paper_outside_its_assumptions_exits_2_naming_it(capsys, tmp_path):
    stance = tmp_path / "tilted.toml"
    stance.write_text(TILTED_FOOT)
    code = main(["support-area", str(stance), "--method", "paper"])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert "contact 'left_foot' is fixed but not a flat foot on the floor" in err
    assert "use --method exact" in err
    assert str(stance) in err
    # the exact method handles it
    code, data, _ = run_json(capsys, ["support-area", str(stance)])
    assert code == 0
    assert data["area_m2"] > 0.05


def test_bad_input_exits_2(capsys, tmp_path):
    assert main(["support-area", str(tmp_path / "missing.toml")]) == 2
    assert "Traceback" not in capsys.readouterr().err
    out = tmp_path / "plot.jpg"
    code = main(["support-area", str(STANCES / "wipe.toml"), "--plot", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert "--plot" in err and ".png" in err
    assert not out.exists()
    code = main(
        ["support-area", str(STANCES / "wipe.toml"), "--plot", str(tmp_path / "no" / "a.png")]
    )
    assert code == 2
    assert "does not exist" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["support-area", str(STANCES / "wipe.toml"), "--method", "bretl"])
    assert exc.value.code == 2


def test_table_and_plot(capsys, tmp_path):
    out = tmp_path / "wipe.png"
    code = main(["support-area", str(STANCES / "wipe.toml"), "--plot", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    assert "exact CSA" in text and "vertices" in text and "centroid" in text
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 10_000
    assert list(tmp_path.iterdir()) == [out]  # no temporary file left behind
