"""``balance-sim paper``: the report of short (incomplete) runs, and its refusals."""

from __future__ import annotations

import pytest

from balance_sim.cli import main


@pytest.mark.slow
def test_short_runs_give_a_report_whose_figures_are_not_measured(tmp_path, capsys):
    out = tmp_path / "paper"
    code = main(["paper", "--duration", "1.0", "--out", str(out), "--no-log", "--check"])
    assert code == 1  # --check: claims not reproduced
    text = (out / "paper.md").read_text()
    # the QP's time is measured from the first tick on; nothing else is
    assert "1 reproduced, 0 not reproduced, 8 not measured." in text
    assert {p.name for p in out.iterdir()} >= {"paper.md", "push", "baseline", "wipe"}
    assert (out / "push" / "metrics.json").is_file()
    assert "report: " in capsys.readouterr().out


def test_an_out_that_is_a_file_is_refused_and_nothing_runs(tmp_path, capsys):
    out = tmp_path / "taken"
    out.write_text("mine")
    assert main(["paper", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("balance-sim paper: error: ")
    assert "exists and is not a folder" in err
    assert out.read_text() == "mine"


def test_a_bad_override_is_refused_before_any_run(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--set", "force.tagret=40"]) == 2
    assert "force.tagret" in capsys.readouterr().err
    assert not out.exists()
