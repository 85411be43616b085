import numpy as np
import pytest

from balance_sim import metrics


def test_max_sustained_counts_only_flat_windows_of_half_a_second():
    t = np.arange(0.0, 4.0, 0.005)
    force = np.clip(20.0 * t, 0.0, 50.0)  # ramps to 50 N at 2.5 s, then holds
    flat = t < 1.5  # the feet tip at 1.5 s (force 30 N)
    got = metrics.max_sustained(t, force, flat)
    # the best flat window of 0.5 s ends just before 1.5 s: its minimum is at 1.0 s
    assert got == pytest.approx(20.0 * 1.0, abs=0.11)


def test_max_sustained_is_zero_when_never_flat():
    t = np.arange(0.0, 2.0, 0.005)
    assert metrics.max_sustained(t, np.full_like(t, 40.0), np.zeros_like(t, dtype=bool)) == 0.0


def test_force_tracking_on_a_known_error():
    target = np.full(100, 60.0)
    measured = target + np.where(np.arange(100) % 2 == 0, 1.0, -1.0)
    mean, rmse = metrics.force_tracking(measured, target, np.ones(100, dtype=bool))
    assert mean == pytest.approx(60.0)
    assert rmse == pytest.approx(1.0)


def test_pearson_sign_and_nan_rows():
    x = np.linspace(0.0, 1.0, 50)
    y = -3.0 * x + 1.0
    y[3] = np.nan
    assert metrics.pearson(x, y) == pytest.approx(-1.0)


def test_statics_predictions():
    # m g d / h and h F / (m g): the two are the same lever law
    assert metrics.baseline_limit(39.0, 9.81, 0.08, 1.0) == pytest.approx(30.6072)
    # at the baseline's limit force, the CoM shift that balances it is the heel distance
    limit = metrics.baseline_limit(39.0, 9.81, 0.08, 0.9)
    assert metrics.predicted_com_shift(39.0, 9.81, limit, 0.9) == pytest.approx(0.08, rel=1e-12)


def test_push_figures_on_a_synthetic_run():
    t = np.arange(0.0, 10.0, 0.005)
    target = np.interp(t, [0, 2, 5, 8, 9, 10], [0, 0, 60, 60, 0, 0])
    measured = target + 0.5
    com_gt = np.zeros((len(t), 3))
    com_gt[:, 0] = 0.02 + target / 60.0 * 0.15
    com_est = com_gt + np.array([0.003, 0.0, 0.0])
    fig = metrics.push_figures(
        t,
        target,
        measured,
        com_gt,
        com_est,
        tilt_deg=np.full_like(t, 0.2),
        slip_m=np.full_like(t, 1e-4),
        tick_us=np.full_like(t, 500.0),
        qp_us=np.full_like(t, 80.0),
        peak=60.0,
    )
    assert fig.hold_force_mean_N == pytest.approx(60.5)
    assert fig.hold_force_rmse_N == pytest.approx(0.5)
    assert fig.com_shift_at_target_m == pytest.approx(0.15)
    assert fig.com_force_correlation == pytest.approx(1.0)
    assert fig.observer_com_error_max_m == pytest.approx(0.003)
    assert fig.max_sustained_force_N == pytest.approx(60.5)
    assert fig.tick_us_median == 500.0


def test_check_success_reports_each_failure():
    failed = metrics.check_success(
        {"a": 1.0, "b": 5.0, "c": float("nan")},
        {"a": (0.0, 2.0), "b": (None, 4.0), "c": (0.0, None), "d": (None, 1.0)},
    )
    assert failed == {"b": "b = 5 > 4", "c": "c is nan", "d": "d is None"}


def test_library_versions_are_the_installed_distributions_versions():
    import re

    from balance_sim.metrics import library_versions

    versions = library_versions()
    assert set(versions) >= {"balance_sim", "mujoco", "mink", "proxsuite", "pinocchio", "numpy"}
    for name, version in versions.items():
        assert re.fullmatch(r"\d+\.\d+(\.\d+)?\S*", version), (name, version)
    assert versions["mink"].startswith("1.3.")  # pinned mink~=1.3.0
