"""The regression suite: baselines file, discovery, comparison, update, CLI, and CI's run."""

import json
import math
import shutil
import tomllib

import pytest

from balance_sim import regress
from balance_sim.cli import main
from balance_sim.exceptions import InputError
from balance_sim.regress import (
    Baselines,
    Case,
    CaseBaseline,
    MetricBaseline,
    Outcome,
    ToleranceSpec,
)
from balance_sim.scenario import SCENARIO_DIR


def _baselines(**metrics):
    return Baselines(
        cases={"c": CaseBaseline(status="ok", success=True, metrics=dict(metrics))},
    )


# ------------------------------------------------------------- comparison
def test_metric_inside_and_outside_its_tolerance():
    b = MetricBaseline(value=60.0, tol=0.5, rel=0.01)  # allowed 0.5 + 0.6 = 1.1 N
    inside = regress.compare_metric("c", "f", b, 61.09, True)
    outside = regress.compare_metric("c", "f", b, 58.8, True)
    assert inside.passed and inside.tolerance == pytest.approx(1.1)
    assert not outside.passed
    assert outside.note == "moved by -1.2 (allowed 1.1)"


def test_nan_matches_nan_only_and_missing_fails():
    nan = MetricBaseline(value=math.nan, tol=1.0)
    assert regress.compare_metric("c", "f", nan, None, True).passed  # NaN is null in JSON
    assert not regress.compare_metric("c", "f", nan, 1.0, True).passed
    one = MetricBaseline(value=1.0, tol=1.0)
    assert not regress.compare_metric("c", "f", one, None, True).passed
    missing = regress.compare_metric("c", "f", one, None, False)
    assert not missing.passed and missing.note == "missing from the run's metrics"


def test_status_and_success_are_exact():
    base = _baselines(x=MetricBaseline(value=1.0, tol=0.1))
    good = Outcome("c", {"status": "ok", "success": {"passed": True}, "x": 1.05}, 1.0)
    rows = regress.compare_case("c", good, base.cases["c"])
    assert [r.metric for r in rows] == ["status", "success", "x"]
    assert all(r.passed for r in rows)
    bad = Outcome("c", {"status": "fell", "success": {"passed": False}, "x": 1.05}, 1.0)
    rows = regress.compare_case("c", bad, base.cases["c"])
    assert [r.passed for r in rows] == [False, False, True]
    assert rows[0].note == "was ok, now fell"


def test_a_case_without_baseline_or_that_crashed_fails():
    no_base = regress.compare_case("new", Outcome("new", {"status": "ok"}, 1.0), None)
    assert len(no_base) == 1 and not no_base[0].passed
    assert "regress --update --only new" in no_base[0].note
    crashed = regress.compare_case("c", Outcome("c", {}, 1.0, "ValueError: x"), None)
    assert not crashed[0].passed and crashed[0].note == "ValueError: x"


def test_state_hash_is_reported_not_compared():
    base = CaseBaseline(status="ok", state_sha256="a" * 64)
    rows = regress.compare_case(
        "c", Outcome("c", {"status": "ok", "state_sha256": "b" * 64}, 1), base
    )
    assert rows[-1].metric == "state_sha256" and rows[-1].passed
    assert rows[-1].note.startswith("trajectory differs")


def test_report_json_and_markdown_say_what_moved():
    base = _baselines(x=MetricBaseline(value=1.0, tol=0.1))
    case = Case("c", None)
    outcome = Outcome("c", {"status": "ok", "success": {"passed": True}, "x": 2.0}, 1.0)
    rows = regress.compare([case], [outcome], base, stale=["gone"])
    report = regress.Report(rows, [outcome], jobs=2, wall_s=3.0)
    assert not report.passed
    assert [(r.case, r.metric) for r in report.failures] == [("c", "x"), ("gone", "baseline")]
    data = json.loads(json.dumps(report.to_json()))
    assert data["passed"] is False and data["failures"] == 2
    md = report.to_markdown()
    assert "FAIL (2 rows)" in md and "- `c` x: moved by +1 (allowed 0.1)" in md
    assert "| c | x | 1 | 2 | 0.1 | **FAIL** moved by +1 (allowed 0.1) |" in md


# ------------------------------------------------------------ baselines file
def test_baselines_file_round_trip(tmp_path):
    b = Baselines(
        defaults={"x": ToleranceSpec(tol=0.5, rel=0.1)},
        variants={
            "push_wall": {"fixed-com": {"controller.kind": "fixed-com", "force.target": 40.0}}
        },
        cases={
            "push_wall:fixed-com": CaseBaseline(
                status="force-not-reached",
                success=False,
                state_sha256="ab" * 32,
                wall_s=12.5,
                metrics={
                    "x": MetricBaseline(value=1e-5, tol=0.5, rel=0.1),
                    "y": MetricBaseline(value=math.nan, tol=0.0),
                },
            )
        },
    )
    path = regress.write_baselines(b, tmp_path / "b.toml")
    text = path.read_text()
    assert text.startswith("# Baselines of the regression suite")
    tomllib.loads(text)  # valid TOML
    back = regress.load_baselines(path)
    assert back.variants == b.variants and back.defaults == b.defaults
    case = back.cases["push_wall:fixed-com"]
    assert case.status == "force-not-reached" and case.success is False and case.wall_s == 12.5
    assert case.metrics["x"].value == 1e-5 and math.isnan(case.metrics["y"].value)
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_bad_baselines_file_names_the_field(tmp_path):
    path = tmp_path / "b.toml"
    path.write_text('[cases.c]\nstatus = "ok"\n[cases.c.metrics]\nx = { value = 1.0, tl = 1 }\n')
    with pytest.raises(InputError, match=r"field 'cases.c.metrics.x.tl': unknown field"):
        regress.load_baselines(path)
    path.write_text('[cases.c]\nstatus = "great"\n')
    with pytest.raises(InputError, match=r"field 'cases.c.status': 'great' is not a run status"):
        regress.load_baselines(path)


def test_update_keeps_tolerances_adds_defaults_and_skips_timings():
    old = Baselines(
        cases={
            "c": CaseBaseline(
                status="ok", metrics={"hold_force_mean_N": MetricBaseline(value=50.0, tol=7.0)}
            ),
            "crashed": CaseBaseline(status="ok", metrics={"x": MetricBaseline(value=1.0)}),
            "gone": CaseBaseline(status="ok"),
        }
    )
    metrics = {
        "status": "ok",
        "success": {"passed": True},
        "hold_force_mean_N": 60.0,
        "max_foot_slip_m": 1e-4,
        "com_shift_at_target_m": None,  # NaN
        "tick_us_median": 900.0,
        "realtime_factor": 3.0,
        "state_sha256": "f" * 64,
    }
    new = regress.updated_baselines(
        old,
        [Outcome("c", metrics, 6.04), Outcome("crashed", {}, 1.0, "boom")],
        drop=["gone"],
    )
    c = new.cases["c"]
    assert c.metrics["hold_force_mean_N"] == MetricBaseline(value=60.0, tol=7.0)
    tol, rel = regress.DEFAULT_TOLERANCES["max_foot_slip_m"]
    assert c.metrics["max_foot_slip_m"] == MetricBaseline(value=1e-4, tol=tol, rel=rel)
    assert math.isnan(c.metrics["com_shift_at_target_m"].value)
    assert "tick_us_median" not in c.metrics and "realtime_factor" not in c.metrics
    assert c.success is True and c.state_sha256 == "f" * 64 and c.wall_s == 6.0
    assert new.cases["crashed"] == old.cases["crashed"]
    assert "gone" not in new.cases


# --------------------------------------------------------------- discovery
def test_every_scenario_file_is_a_case():
    cases = regress.discover_cases(regress.load_baselines())
    names = [c.name for c in cases]
    assert "push_wall:centroidal-qp" in names and "push_wall:fixed-com" in names
    assert "push_wall" not in names  # replaced by its variants
    assert names[-1] == regress.STAND_CASE
    faults = sorted((SCENARIO_DIR / "faults").glob("*.toml"))
    from_faults = [c for c in cases if c.path is not None and c.path.parent.name == "faults"]
    assert len(from_faults) == len(faults) > 0
    fixed = next(c for c in cases if c.name == "push_wall:fixed-com")
    assert fixed.overrides == {"controller.kind": "fixed-com"}


def test_a_new_scenario_file_is_picked_up(tmp_path):
    shutil.copy(SCENARIO_DIR / "push_wall.toml", tmp_path / "push_wall.toml")
    text = (SCENARIO_DIR / "push_wall.toml").read_text()
    (tmp_path / "wipe.toml").write_text(text.replace('name = "push_wall"', 'name = "wipe"'))
    (tmp_path / "baselines.toml").write_text("")  # never a scenario
    cases = regress.discover_cases(Baselines(), tmp_path)
    assert [c.name for c in cases] == ["push_wall", "wipe", "stand"]
    (tmp_path / "copy.toml").write_text(text)
    with pytest.raises(InputError, match="scenario name 'push_wall' is also the name of"):
        regress.discover_cases(Baselines(), tmp_path)


def test_variants_of_unknown_scenarios_are_bad_input(tmp_path):
    shutil.copy(SCENARIO_DIR / "push_wall.toml", tmp_path / "push_wall.toml")
    b = Baselines(variants={"wipe": {"a": {}}})
    with pytest.raises(
        InputError, match="variants of unknown scenarios: wipe; scenarios: push_wall"
    ):
        regress.discover_cases(b, tmp_path)


def test_only_selects_cases_or_all_variants_of_a_scenario():
    cases = regress.discover_cases(regress.load_baselines())
    picked = regress.select_cases(cases, ["push_wall", "stand"])
    assert [c.name for c in picked] == ["push_wall:centroidal-qp", "push_wall:fixed-com", "stand"]
    with pytest.raises(
        InputError, match="no case named 'nope'; available: co_wipe, push_wall:centroidal-qp"
    ):
        regress.select_cases(cases, ["nope"])


# ---------------------------------------------------------------------- CLI
def test_unknown_only_name_exits_2_listing_the_cases(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["regress", "--only", "nope", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "'--only': no case named 'nope'; available:" in err and "stand" in err
    assert "Traceback" not in err and not out.exists()


def test_bad_jobs_exits_2(tmp_path, capsys):
    assert main(["regress", "--jobs", "0", "--out", str(tmp_path / "o")]) == 2
    assert "'--jobs': must be at least 1, got 0" in capsys.readouterr().err


def test_a_regression_exits_1_and_update_restores_it(tmp_path, capsys):
    """The stand case (1 s of CPU) against a baseline moved by hand."""
    path = tmp_path / "baselines.toml"
    committed = regress.load_baselines()
    stand = committed.cases["stand"]
    moved = dict(stand.metrics)
    true_height = moved["com_height_m"].value
    moved["com_height_m"] = MetricBaseline(value=true_height + 0.01, tol=0.002)
    cases = {"stand": stand.model_copy(update={"metrics": moved})}
    regress.write_baselines(committed.model_copy(update={"cases": cases}), path)
    out = tmp_path / "out"
    argv = [
        "regress",
        "--only",
        "stand",
        "--jobs",
        "1",
        "--out",
        str(out),
        "--baselines",
        str(path),
    ]
    assert main(argv) == 1
    table = capsys.readouterr().out
    assert "com_height_m" in table and "FAIL" in table and "moved by -0.01" in table
    report = json.loads((out / "regress.json").read_text())
    assert report["passed"] is False
    assert [(r["case"], r["metric"]) for r in report["rows"] if not r["passed"]] == [
        ("stand", "com_height_m")
    ]
    assert json.loads((out / "cases" / "stand.json").read_text())["status"] == "ok"
    assert report["outcomes"]["stand"]["cpu_s"] > 0.0
    assert "## Regressions" in (out / "regress.md").read_text()

    assert main([*argv, "--update"]) == 0
    updated = regress.load_baselines(path).cases["stand"].metrics["com_height_m"]
    assert updated.value == pytest.approx(true_height, abs=1e-9)
    assert updated.tol == 0.002  # the hand-set tolerance is kept
    assert main(argv) == 0


@pytest.mark.slow
def test_the_whole_suite_matches_the_committed_baselines(tmp_path, capsys):
    """CI: every case on two workers against scenarios/baselines.toml (see docs/ci.md)."""
    out = tmp_path / "regress"
    code = main(["regress", "--jobs", "2", "--out", str(out)])
    report = json.loads((out / "regress.json").read_text())
    failures = [
        f"{r['case']} {r['metric']}: {r['note']}" for r in report["rows"] if not r["passed"]
    ]
    assert code == 0, "\n".join(failures)
    every = regress.discover_cases(regress.load_baselines())
    assert sorted(report["outcomes"]) == sorted(c.name for c in every)
