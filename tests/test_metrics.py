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
    hold = target == 60.0
    ramps = (target > 0) & ~hold
    # the error differs by phase: 3 N on the ramps, +-0.5 N (an even count) in the hold
    measured = target + np.where(ramps, 3.0, 0.0)
    idx = np.flatnonzero(hold)[: 2 * (np.count_nonzero(hold) // 2)]
    measured[idx] += np.where(np.arange(len(idx)) % 2 == 0, 0.5, -0.5)
    com_gt = np.zeros((len(t), 3))
    com_gt[:, 0] = 0.02 + measured / 60.0 * 0.15
    com_est = com_gt + np.array([0.003, 0.0, 0.0])
    fig = metrics.push_figures(
        t,
        target,
        measured,
        com_gt,
        com_est,
        tilt_deg=np.where(measured > 50.0, 2.0, 0.2),  # tilted above 50 N
        slip_m=np.full_like(t, 1e-4),
        tick_us=np.full_like(t, 500.0),
        qp_us=np.full_like(t, 80.0),
        peak=60.0,
    )
    n_odd = np.count_nonzero(hold) - len(idx)  # a hold tick left without error
    assert fig.hold_force_mean_N == pytest.approx(60.0, abs=1e-12)
    assert fig.hold_force_rmse_N == pytest.approx(
        0.5 * np.sqrt(len(idx) / (len(idx) + n_odd)), rel=1e-12
    )
    assert fig.com_shift_at_target_m == pytest.approx(0.15, abs=1e-12)
    assert fig.com_force_correlation == pytest.approx(1.0, abs=1e-12)
    assert fig.observer_com_error_max_m == pytest.approx(0.003)
    # flat below 50 N: the best window ends there on the 20 N/s ramp, 3 N above target
    assert fig.max_sustained_force_N == pytest.approx(50.0 - 10.0, abs=0.11)
    assert 50.0 - 0.1 - 1e-9 <= fig.max_flat_footed_force_N <= 50.0  # one tick: 0.1 N
    assert fig.tick_us_median == 500.0


def test_the_flat_foot_bound_is_one_degree():
    t = np.arange(0.0, 3.0, 0.005)
    force = np.full_like(t, 40.0)
    assert metrics.FLAT_TILT_DEG == 1.0
    tilt = np.full_like(t, 0.999)
    fig = _figures(t, force, tilt)
    assert fig.max_sustained_force_N == 40.0
    fig = _figures(t, force, np.full_like(t, 1.0))  # at the bound: not flat
    assert fig.max_sustained_force_N == 0.0 and fig.max_flat_footed_force_N == 0.0
    assert _figures(t, force, np.full_like(t, 3.0)).max_sustained_tilt_only_N == 0.0


def test_a_cop_counts_as_inside_only_its_margin_inside_the_sole():
    assert metrics.COP_MARGIN_M == 0.003
    centre = np.array([0.1, -0.2])
    # x: the heel edge at 0.1 - 0.12; y: the side at -0.2 + 0.069
    cop = np.array(
        [
            [0.1 - 0.12 + 0.0031, -0.2],  # 3.1 mm inside the heel edge
            [0.1 - 0.12 + 0.0029, -0.2],  # 2.9 mm
            [0.1 + 0.12 - 0.0029, -0.2],  # 2.9 mm inside the toe edge
            [0.1, -0.2 + 0.069 - 0.0031],  # 3.1 mm inside the side
            [0.1, -0.2 + 0.069 - 0.0029],
            [np.nan, np.nan],  # unloaded
        ]
    )
    got = metrics.cop_inside(cop, centre, 0.12, 0.069)
    assert got.tolist() == [True, False, False, True, False, False]


def _figures(t, force, tilt, cop_ok=None):
    return metrics.push_figures(
        t, force, force, np.zeros((len(t), 3)), np.zeros((len(t), 3)), tilt,
        np.zeros_like(t), np.zeros_like(t), np.zeros_like(t), peak=40.0, cop_ok=cop_ok,
    )  # fmt: skip


def test_the_cop_criterion_removes_ticks_from_the_flat_footed_figures():
    t = np.arange(0.0, 3.0, 0.005)
    force = np.full_like(t, 40.0)
    level = np.full_like(t, 0.1)
    on_edge = t >= 1.0  # the CoP on an edge from 1 s
    fig = _figures(t, force, level, cop_ok=~on_edge)
    assert fig.max_sustained_force_N == 40.0  # held flat-footed from 0 to 1 s
    fig = _figures(t, force, level, cop_ok=np.zeros(len(t), dtype=bool))
    assert fig.max_sustained_force_N == 0.0 and fig.max_sustained_tilt_only_N == 40.0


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


def test_a_force_held_after_the_soles_first_tipped_does_not_count_as_sustained():
    # flat at 40 N for 1 s, on the heel edges for 1 s, flat again at 50 N for
    # 1 s: a robot that has tipped and landed again sustained only the 40 N
    t = np.arange(0.0, 3.0, 0.005)
    force = np.where(t < 2.0, 40.0, 50.0)
    tipped = (t >= 1.0) & (t < 2.0)
    fig = _figures(t, force, np.full_like(t, 0.1), cop_ok=~tipped)
    assert fig.max_sustained_force_N == 40.0
    assert fig.max_flat_footed_force_N == 50.0  # the instantaneous figure keeps every tick
    # a loss of flat footing within the settle (the first 0.5 s) does not end the count
    early = t < 0.2
    fig = _figures(t, force, np.full_like(t, 0.1), cop_ok=~early)
    assert fig.max_sustained_force_N == 50.0
