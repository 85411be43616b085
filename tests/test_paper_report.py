"""The paper's claims: each verdict follows its criterion; an unmeasured figure never passes."""

from __future__ import annotations

import copy

import pytest

from balance_sim.paper_report import Verdict, paper_claims, render_markdown

#: The three runs' figures as the shipped experiments measure them.
RUNS = {
    "push": {
        "status": "ok",
        "target_force_N": 60.0,
        "hold_force_mean_N": 60.23,
        "hold_force_rmse_N": 0.50,
        "com_shift_at_target_m": 0.1695,
        "predicted_com_shift_m": 0.1725,
        "com_force_correlation": 0.981,
        "qp_us_median": 311.0,
    },
    "baseline": {
        "status": "force-not-reached",
        "target_force_N": 60.0,
        "predicted_baseline_limit_N": 37.97,
        "max_flat_footed_force_N": 38.6,
    },
    "wipe": {
        "status": "ok",
        "target_force_N": 30.0,
        "sliding_force_mean_N": 29.83,
        "sliding_force_rmse_N": 0.91,
        "onset_force_error_max_N": 3.56,
        "friction_ratio_measured": 0.2946,
    },
}


def _verdicts(runs):
    claims = paper_claims(runs, push_tolerance=2.0, wall_friction=0.3)
    return {c.claim: c.verdict for c in claims}


def _with(run, **changes):
    runs = copy.deepcopy(RUNS)
    runs[run].update(changes)
    return runs


def test_the_shipped_figures_reproduce_every_claim():
    verdicts = _verdicts(RUNS)
    assert len(verdicts) == 7
    assert set(verdicts.values()) == {Verdict.REPRODUCED}


@pytest.mark.parametrize(
    ("run", "changes", "claim"),
    [
        ("baseline", {"status": "ok"}, "the fixed-CoM posture cannot reach the target force"),
        ("baseline", {"max_flat_footed_force_N": 40.8}, "the force at which it fails"),
        ("baseline", {"max_flat_footed_force_N": 35.9}, "the force at which it fails"),
        ("push", {"hold_force_mean_N": 57.9}, "the normal force is tracked to the target"),
        ("push", {"status": "sensor-fault"}, "the normal force is tracked to the target"),
        (
            "push",
            {"com_shift_at_target_m": 0.1450},
            "the CoM moves forward as the force rises and back as it falls",
        ),
        (
            "push",
            {"com_force_correlation": 0.85},
            "the CoM moves forward as the force rises and back as it falls",
        ),
        (
            "wipe",
            {"sliding_force_mean_N": 28.4},
            "an error when sliding starts, then the force converges to the target",
        ),
        (
            "wipe",
            {"onset_force_error_max_N": 0.8},
            "an error when sliding starts, then the force converges to the target",
        ),
        (
            "wipe",
            {"friction_ratio_measured": 0.26},
            "the sliding palm's friction is kinetic: f_t = mu N against the motion",
        ),
        ("push", {"qp_us_median": 650.0}, "the QP is fast enough for the control loop"),
    ],
)
def test_a_figure_past_its_criterion_is_not_reproduced(run, changes, claim):
    verdicts = _verdicts(_with(run, **changes))
    assert verdicts[claim] is Verdict.NOT_REPRODUCED
    others = {k: v for k, v in verdicts.items() if k != claim}
    assert set(others.values()) == {Verdict.REPRODUCED}


@pytest.mark.parametrize(
    ("run", "key", "claim"),
    [
        ("baseline", "max_flat_footed_force_N", "the force at which it fails"),
        ("push", "hold_force_mean_N", "the normal force is tracked to the target"),
        ("wipe", "sliding_force_rmse_N", "an error when sliding starts, then the force converges"),
    ],
)
def test_an_unmeasured_figure_is_not_measured_never_a_pass(run, key, claim):
    verdicts = _verdicts(_with(run, **{key: None}))
    (match,) = [v for k, v in verdicts.items() if k.startswith(claim)]
    assert match is Verdict.NOT_MEASURED


def test_an_incomplete_baseline_does_not_count_as_failing():
    verdicts = _verdicts(_with("baseline", status="incomplete", max_flat_footed_force_N=0.0))
    assert verdicts["the fixed-CoM posture cannot reach the target force"] is Verdict.NOT_MEASURED
    assert verdicts["the force at which it fails"] is Verdict.NOT_MEASURED


def test_the_com_lag_row_appears_with_its_metrics_and_judges_them():
    runs = _with("push", com_lag_s=0.25, com_hysteresis_m=0.02)
    claim = "the CoM follows the force without lag or hysteresis"
    assert _verdicts(runs)[claim] is Verdict.REPRODUCED
    assert _verdicts(_with("push", com_lag_s=0.44, com_hysteresis_m=0.02))[claim] is (
        Verdict.NOT_REPRODUCED
    )
    assert claim not in _verdicts(RUNS)


def test_the_markdown_has_one_row_per_claim_and_the_counts():
    claims = paper_claims(
        _with("baseline", max_flat_footed_force_N=40.8), push_tolerance=2.0, wall_friction=0.3
    )
    text = render_markdown(claims, RUNS, {"push": ["push/force.png"]}, "balance-sim paper")
    rows = [line for line in text.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) == 1 + len(claims)
    assert "6 reproduced, 1 not reproduced, 0 not measured." in text
    assert "\\|mean - 60\\| <= 2 N" in text  # a | inside a cell is escaped
    assert "![push push/force.png](push/force.png)" in text
