"""The centroidal QP's solvers behind one signature: ``solve(problem, warm_start=None)``.

Each backend (one module each, as in qpsolvers) takes a
:class:`~balance_sim.balance.centroidal.problem.CentroidalProblem` and
returns a :class:`~balance_sim.balance.centroidal.backends.solution.Solution`;
a backend's own errors are re-raised as
:class:`~balance_sim.exceptions.SolverError`. proxsuite is the solver of
record; daqp and quadprog are alternatives and references.
"""

from __future__ import annotations

from collections.abc import Callable

from balance_sim.balance.centroidal.backends import daqp, proxsuite, quadprog
from balance_sim.balance.centroidal.backends.solution import Solution
from balance_sim.balance.centroidal.problem import CentroidalProblem
from balance_sim.exceptions import InputError

BACKENDS: dict[str, Callable[..., Solution]] = {
    "proxsuite": proxsuite.solve,
    "daqp": daqp.solve,
    "quadprog": quadprog.solve,
}


def solve(
    problem: CentroidalProblem,
    solver: str = "proxsuite",
    warm_start: Solution | None = None,
    **options: object,
) -> Solution:
    """Solve ``problem`` with one backend (its options by keyword).

    Raises:
        InputError: an unknown solver name.
        SolverError: the backend failed.
    """
    backend = BACKENDS.get(solver)
    if backend is None:
        raise InputError(
            f"unknown QP solver '{solver}'; allowed: {', '.join(BACKENDS)}", field="solver"
        )
    return backend(problem, warm_start, **options)


__all__ = ["BACKENDS", "Solution", "solve"]
