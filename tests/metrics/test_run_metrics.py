"""metrics.json of a synthetic push_wall run whose errors differ by phase.

The series is what the runner records (balance_sim.recording's columns), made
by hand so that every figure has a known value that a wrong definition misses:

- the force error is 2 N behind the target on both ramps (below it on the
  way up, above it on the way down) and +-0.2 N in the hold;
- the CoM follows the *measured* force at 0.9 h F / (m g), lags the QP's
  raw CoM by 0.25 s and the CoM task's reference by 0.01 s;
- the soles tilt 3 deg above 35 N measured, and their CoPs sit on the heel
  edge above 45 N.
"""

import math

import numpy as np
import pytest

from balance_sim.logging.series import RunSeries
from balance_sim.metrics import run_metrics
from balance_sim.scenario import SCENARIO_DIR, load_scenario

DT = 0.005
MASS, G, H = 39.0, 9.81, 1.1
SOLES = {"r_sole": np.array([0.0, -0.1, 0.0]), "l_sole": np.array([0.0, 0.1, 0.0])}
COM0 = -0.011  # the half-sitting CoM, 0.011 m behind the soles' centre
LAG = 0.25
TRACKING_LAG = 0.01
RAMP = 55.0 / 3.0  # N/s of push_wall's ramps (5 N preload -> 60 N in 3 s)


def _profile(t):
    """push_wall's force target: 5 N preload from 3.5 s, 60 N at 7 s, hold to 12 s, 0 at 15 s."""
    return np.interp(t, [0, 3.499, 3.5, 4.0, 7.0, 12.0, 15.0, 15.001, 17.0],
                     [0, 0, 5, 5, 60, 60, 5, 0, 0])  # fmt: skip


def _series():
    t = np.arange(0.0, 17.0, DT)
    target = _profile(t)
    up = (t > 4.0) & (t < 7.0)
    down = (t > 12.0) & (t < 15.0)
    hold = target == 60.0
    error = np.where(up, -2.0, 0.0) + np.where(down, 2.0, 0.0)
    error[hold] = np.where(np.arange(np.count_nonzero(hold)) % 2 == 0, 0.2, -0.2)
    measured = target + error
    gain = 0.9 * H / (MASS * G)
    com_x = COM0 + gain * measured
    raw_x = np.interp(t + LAG, t, com_x)  # the CoM lags the raw target by LAG
    ref_x = np.interp(t + TRACKING_LAG, t, com_x)  # and the reference by TRACKING_LAG
    tilt = np.where(measured > 35.0, 3.0, 0.2)
    heel = measured > 45.0
    s = RunSeries(capacity=len(t))
    for k in range(len(t)):
        cop = {}
        for prefix, site in (("rf", "r_sole"), ("lf", "l_sole")):
            x = -0.12 if heel[k] else -0.05  # on the heel edge, or well inside
            cop[prefix] = (SOLES[site][0] + x, SOLES[site][1] + 0.01)
        s.append(
            float(t[k]),
            {
                "hand_force_target": float(target[k]),
                "hand_force_measured": float(measured[k]),
                "hand_force_seen": float(measured[k]),
                "com_gt": (float(com_x[k]), 0.0, 0.8),
                "com_est": (float(com_x[k]) + 0.001, 0.0, 0.8),
                "com_target": (float(ref_x[k]), 0.0, 0.8),
                "foot_tilt_deg": float(tilt[k]),
                "foot_slip_m": 1e-4,
                "tick_us": 1000.0,
                "qp_us": 300.0,
                "ik_us": 500.0,
                "phase": 2.0,
                "palm_gt": (0.5, -0.2, H),
                "faults_active": 0.0,
                "rf_fz": 190.0,
                "rf_cop": cop["rf"],
                "lf_fz": 190.0,
                "lf_cop": cop["lf"],
                "ctl/com_raw_x": float(raw_x[k]),
                "ctl/com_raw_y": 0.0,
            },
        )
    return s, t, target, measured, com_x


@pytest.fixture(scope="module")
def metrics():
    sc = load_scenario(SCENARIO_DIR / "push_wall.toml").scenario
    s, *_ = _series()
    return run_metrics(
        sc, "centroidal-qp", s, status="ok", duration=17.0, wall_s=10.0, phases=["push"],
        mass=MASS, gravity=G, soles=SOLES,
    )  # fmt: skip


def test_the_hold_figures_are_the_hold_s_alone(metrics):
    # the ramps' 2 N errors do not count: the hold's error is +-0.2 N
    assert metrics["hold_force_mean_N"] == pytest.approx(60.0, abs=1e-3)  # an odd tick count
    assert metrics["hold_force_rmse_N"] == pytest.approx(0.2, rel=1e-12)


def test_the_com_shift_ratio_is_the_measured_shift_over_statics(metrics):
    predicted = H * 60.0 / (MASS * G)
    assert metrics["predicted_com_shift_m"] == pytest.approx(predicted, rel=1e-12)
    assert metrics["com_shift_at_target_m"] == pytest.approx(0.9 * predicted, rel=1e-5)
    assert metrics["com_shift_ratio"] == pytest.approx(0.9, rel=1e-5)  # 1.11 if inverted


def test_the_com_force_correlation_is_against_the_measured_force(metrics):
    # the CoM is an affine function of the measured force: exactly 1; against
    # the target (which differs by phase) it would be below 1 - 1e-4
    t = np.arange(0.0, 17.0, DT)
    target = _profile(t)
    _, _, _, _, com_x = _series()
    against_target = np.corrcoef(com_x - com_x[0], target)[0, 1]
    assert against_target < 1.0 - 1e-4
    assert metrics["com_force_correlation"] == pytest.approx(1.0, abs=1e-12)


def test_a_force_counts_as_sustained_only_flat_footed(metrics):
    # the soles tilt past 1 deg above 35 N: the best 0.5 s window below that
    # ends at 35 N on a ramp of 55 / 3 N/s (2 N behind the target), its
    # minimum 0.5 s earlier
    flat = 35.0 - RAMP * 0.5
    assert metrics["max_sustained_force_N"] == pytest.approx(flat, abs=RAMP * DT + 1e-9)
    assert metrics["max_sustained_tilt_only_N"] == pytest.approx(flat, abs=RAMP * DT + 1e-9)
    # the largest force at a flat-footed tick: the last tick at or below 35 N
    assert 35.0 - RAMP * DT <= metrics["max_flat_footed_force_N"] <= 35.0


def test_a_sole_on_its_heel_edge_is_not_flat_footed():
    # soles level (0.2 deg) throughout, CoPs on the heel edge above 45 N: the
    # flat-footed figures stop at 45 N, the tilt alone counts up to the peak
    sc = load_scenario(SCENARIO_DIR / "push_wall.toml").scenario
    s, t, *_ = _series()
    level = RunSeries(capacity=len(s))
    tilt = s["foot_tilt_deg"]
    names = list(s.names)
    for k in range(len(s)):
        row = {n: (float(s[n][k]) if s[n].ndim == 1 else tuple(s[n][k])) for n in names}
        row["foot_tilt_deg"] = 0.2 if tilt[k] > 1.0 else float(tilt[k])
        level.append(float(t[k]), row)
    m = run_metrics(
        sc, "centroidal-qp", level, status="ok", duration=17.0, wall_s=10.0, phases=["push"],
        mass=MASS, gravity=G, soles=SOLES,
    )  # fmt: skip
    assert 45.0 - RAMP * DT <= m["max_flat_footed_force_N"] <= 45.0
    assert m["max_sustained_force_N"] == pytest.approx(45.0 - RAMP * 0.5, abs=RAMP * DT + 1e-9)
    # on the heel edges the hold's 60 +- 0.2 N counts with the tilt bound alone
    assert m["max_sustained_tilt_only_N"] == pytest.approx(59.8, abs=1e-9)


def test_the_baseline_limit_is_statics_from_the_run_s_geometry(metrics):
    d = COM0 - (0.0 - 0.12)  # the CoM to the heel edge
    assert metrics["heel_distance_m"] == pytest.approx(d, rel=1e-12)
    assert metrics["hand_height_m"] == pytest.approx(H, rel=1e-12)
    assert metrics["predicted_baseline_limit_N"] == pytest.approx(MASS * G * d / H, rel=1e-12)


def test_the_com_lag_and_hysteresis(metrics):
    assert metrics["com_lag_s"] == pytest.approx(LAG, abs=1e-9)
    assert metrics["com_tracking_lag_s"] == pytest.approx(TRACKING_LAG, abs=1e-9)
    # at one target force the measured force differs by 4 N between the ramps
    assert metrics["com_hysteresis_m"] == pytest.approx(0.9 * H * 4.0 / (MASS * G), rel=1e-6)


def test_the_observer_error_and_the_status(metrics):
    assert metrics["observer_com_error_max_m"] == pytest.approx(0.001, rel=1e-6)
    assert metrics["status"] == "ok"
    assert not math.isnan(metrics["max_foot_tilt_deg"]) and metrics["max_foot_tilt_deg"] == 3.0
