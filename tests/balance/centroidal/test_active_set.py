"""The certified KKT point of an active set, and the polish of a backend's answer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from qp_reference import FEET, MASS, G, hand

from balance_sim.balance.centroidal import CentroidalSettings, backends, build_problem
from balance_sim.balance.centroidal.active_set import ActiveSet, polish, solve_on_active_set

SETTINGS = CentroidalSettings(MASS, G, 0.78, np.array([[-0.2, 0.12], [-0.3, 0.3]]))


def _problem(target=(0.3, 0.05), mode="prescribed"):
    return build_problem([*FEET, hand(mode, 40.0, s=(0, 0.6, -0.8))], target, SETTINGS)


def test_the_optimums_active_set_gives_the_optimum_back():
    problem = _problem()
    ref = backends.solve(problem, "daqp")
    active = ActiveSet.of(ref)
    assert active.rows.size > 0 and active.upper.dtype == bool
    point = solve_on_active_set(problem, active)
    assert point is not None and point.solver == "active-set"
    assert point.is_optimal(1e-8)
    np.testing.assert_allclose(point.x, ref.x, rtol=0, atol=1e-8)
    np.testing.assert_array_equal(np.flatnonzero(point.z), active.rows)


def test_a_wrong_active_set_is_not_certified():
    problem = _problem()
    active = ActiveSet.of(backends.solve(problem, "daqp"))
    # a binding row dropped: the point violates it
    fewer = ActiveSet(active.rows[1:], active.upper[1:])
    assert solve_on_active_set(problem, fewer) is None
    # a row that does not bind, held at its bound: its multiplier has the wrong sign
    free = next(i for i in range(problem.contact_rows) if i not in active.rows)
    more_rows = np.sort(np.append(active.rows, free))
    more = ActiveSet(more_rows, np.ones(more_rows.size, dtype=bool))
    assert solve_on_active_set(problem, more) is None
    # the same row twice: a singular system
    twice = ActiveSet(np.append(active.rows, active.rows[:1]), np.append(active.upper, True))
    assert solve_on_active_set(problem, twice) is None


def test_an_infinite_dual_tolerance_certifies_feasibility_only():
    # the feet alone, the desired CoM between them, the CoM box's x_max at 5 cm
    box = np.array([[-0.2, 0.05], [-0.3, 0.3]])
    problem = build_problem(FEET, (0.0, 0.0), CentroidalSettings(MASS, G, com_bounds=box))
    x_max = problem.C.shape[0] - 2  # the box's rows come last
    assert x_max not in ActiveSet.of(backends.solve(problem, "daqp")).rows
    # the CoM held at x_max: feasible, not optimal (its multiplier pulls it back)
    held = ActiveSet(np.array([x_max], dtype=np.int64), np.array([True]))
    assert solve_on_active_set(problem, held) is None
    point = solve_on_active_set(problem, held, dual_tol=math.inf)
    assert point is not None and point.primal_residual() <= 1e-8
    assert point.problem.com(point.x)[0] == pytest.approx(0.05, abs=1e-12) and point.z[x_max] < 0


@pytest.mark.parametrize("mode", ["prescribed", "sliding"])
def test_the_polish_of_proxsuites_answer_is_the_same_bits_whatever_its_start(mode):
    problem = _problem(mode=mode)
    starts = [None, backends.solve(problem, "daqp"), backends.solve(problem, "quadprog")]
    polished = []
    for start in starts:
        raw = backends.solve(problem, "proxsuite", start)
        out = polish(raw)
        assert out is not None
        point, active = out
        assert point.is_optimal(1e-8) and active.rows.size > 0
        polished.append(point.x)
    for x in polished[1:]:
        np.testing.assert_array_equal(x, polished[0])


def test_the_polish_falls_back_on_daqps_active_set(monkeypatch):
    """A backend whose multipliers mark no row active: daqp's set is certified instead."""
    problem = _problem()
    raw = backends.solve(problem, "proxsuite")
    raw.z = np.zeros_like(raw.z)  # multipliers that say nothing
    out = polish(raw)
    assert out is not None
    point, active = out
    np.testing.assert_array_equal(active.rows, ActiveSet.of(backends.solve(problem, "daqp")).rows)
    assert point.is_optimal(1e-8)
