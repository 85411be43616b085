"""The three backends behind one signature: optimal points, multiplier signs, errors."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers
from qp_reference import FEET, MASS, G, hand

from balance_sim.balance.centroidal import CentroidalQP, CentroidalSettings, backends, build_problem
from balance_sim.exceptions import InputError, SolverError

SETTINGS = CentroidalSettings(MASS, G, 0.78, np.array([[-0.2, 0.12], [-0.3, 0.3]]))
PROBLEMS = {
    f"{mode}-{target}": build_problem([*FEET, hand(mode, 40.0, s=(0, 0.6, -0.8))], target, SETTINGS)
    for mode in ("prescribed", "sliding", "fixed")
    for target in ((0.05, 0.0), (0.3, 0.1))  # inside the region; beyond the CoM box
}


@pytest.mark.parametrize("solver", list(backends.BACKENDS))
@pytest.mark.parametrize("name", PROBLEMS)
def test_every_backend_returns_the_optimum_with_multipliers_that_prove_it(solver, name):
    problem = PROBLEMS[name]
    sol = backends.solve(problem, solver)
    assert sol.found and sol.solver == solver
    # the KKT conditions in the package's sign convention: these check each
    # backend's mapping of its multipliers
    assert sol.is_optimal(1e-7), (sol.primal_residual(), sol.dual_residual(), sol.duality_gap())
    at_upper = sol.z > 1e-9
    at_lower = sol.z < -1e-9
    cx = problem.C @ sol.x
    np.testing.assert_allclose(cx[at_upper], problem.u[at_upper], atol=1e-6)
    np.testing.assert_allclose(cx[at_lower], problem.l[at_lower], atol=1e-6)
    # the same point as qpsolvers' own interface to another solver
    G_, h = problem.one_sided()
    ref = qpsolvers.solve_qp(problem.P, problem.q, G_, h, problem.A, problem.b, solver="quadprog")
    np.testing.assert_allclose(sol.x, ref, rtol=0, atol=1e-6)


def test_proxsuite_from_a_warm_start_finds_the_same_optimum():
    problem = PROBLEMS["prescribed-(0.3, 0.1)"]
    cold = backends.solve(problem, "proxsuite")
    again = backends.solve(problem, "proxsuite", backends.solve(problem, "daqp"))
    assert cold.found and again.found and again.iterations <= cold.iterations
    np.testing.assert_allclose(again.x, cold.x, rtol=0, atol=1e-7)


def test_proxsuite_from_a_far_warm_start_still_finds_the_optimum():
    """The optimum of an unreachable desired CoM as the start of a reachable one."""
    settings = CentroidalSettings(MASS, G)
    contacts = [*FEET, hand(force=60.0)]
    far = CentroidalQP(MASS).solve_contacts(contacts, (0.6, 0.0)).solution  # polished
    problem = build_problem(contacts, (0.15, 0.0), settings)
    sol = backends.solve(problem, "proxsuite", far)
    assert sol.found and sol.is_optimal(1e-7)
    np.testing.assert_allclose(sol.x, backends.solve(problem, "daqp").x, rtol=0, atol=1e-7)


def test_an_infeasible_problem_is_not_found():
    feet = [f.with_changes(friction=0.0) for f in FEET]  # a push on frictionless feet
    problem = build_problem([*feet, hand("prescribed", 60.0)], (0.0, 0.0), SETTINGS)
    for solver in backends.BACKENDS:
        sol = backends.solve(problem, solver)
        assert not sol.found or sol.primal_residual() > 1e-3, solver


def test_backend_errors_are_solver_errors_and_unknown_names_input_errors(monkeypatch):
    problem = PROBLEMS["sliding-(0.05, 0.0)"]

    def broken(*args, **kwargs):
        raise ValueError("bad sizes")

    monkeypatch.setattr(backends.daqp.daqp, "solve", broken)
    with pytest.raises(SolverError, match="daqp failed on the centroidal QP: bad sizes") as info:
        backends.solve(problem, "daqp")
    assert info.value.problem is problem
    with pytest.raises(InputError, match="unknown QP solver 'osqp'; allowed: proxsuite, daqp"):
        backends.solve(problem, "osqp")
