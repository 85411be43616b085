"""``balance-sim regress``'s files are strict JSON (issue 16 item 3: no NaN in any JSON file)."""

import json
import math

from balance_sim.commands.regress import write_outputs
from balance_sim.regress.cases import Outcome
from balance_sim.regress.compare import Row
from balance_sim.regress.report import Report


def test_regress_outputs_hold_no_nan(tmp_path):
    metrics = {"status": "infeasible", "hold_force_mean_N": math.nan, "x": [math.inf, 1.0]}
    row = Row("c", "hold_force_mean_N", math.nan, math.nan, 0.5, True)
    report = Report(rows=[row], outcomes=[Outcome("c:1", metrics, math.nan)], jobs=1, wall_s=1.0)
    out = tmp_path / "regress"
    write_outputs(out, report)
    for path in [out / "regress.json", out / "cases" / "c-1.json"]:
        text = path.read_text()
        assert "NaN" not in text and "Infinity" not in text, path.name
        json.loads(text)
    case = json.loads((out / "cases" / "c-1.json").read_text())
    assert case == {"status": "infeasible", "hold_force_mean_N": None, "x": [None, 1.0]}
