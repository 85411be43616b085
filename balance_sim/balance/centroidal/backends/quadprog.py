"""quadprog (Goldfarb-Idnani), an alternative and a reference (qpsolvers' dev extra)."""

from __future__ import annotations

import numpy as np

from balance_sim.balance.centroidal.backends.solution import Solution
from balance_sim.balance.centroidal.problem import CentroidalProblem
from balance_sim.exceptions import SolverError


def solve(problem: CentroidalProblem, warm_start: Solution | None = None) -> Solution:
    """Solve with quadprog (``warm_start`` is not used).

    quadprog takes C' x >= b with the equalities first; its multipliers are
    >= 0 and are mapped back to this package's convention.

    Raises:
        SolverError: quadprog is not installed, or raised an error other than
            "no solution".
    """
    try:
        import quadprog
    except ImportError as exc:
        raise SolverError(
            "the quadprog backend needs the quadprog package (pip install quadprog)", problem
        ) from exc
    p = problem
    ne = p.A.shape[0]
    upper = np.flatnonzero(np.isfinite(p.u))
    lower = np.flatnonzero(np.isfinite(p.l))
    G = np.vstack([p.A, -p.C[upper], p.C[lower]])
    h = np.concatenate([p.b, -p.u[upper], p.l[lower]])
    try:
        x, _, _, iterations, lam, _ = quadprog.solve_qp(p.P, -p.q, G.T, h, ne)
    except ValueError as exc:
        if "no solution" not in str(exc):
            raise SolverError(f"quadprog failed on the centroidal QP: {exc}", problem) from exc
        nan = np.full(p.n, np.nan)
        return Solution(
            p, nan, np.zeros(ne), np.zeros(p.C.shape[0]), False, "quadprog", 0, str(exc)
        )
    z = np.zeros(p.C.shape[0])
    z[upper] += lam[ne : ne + upper.size]
    z[lower] -= lam[ne + upper.size :]
    return Solution(p, np.asarray(x), -lam[:ne], z, True, "quadprog", int(iterations[0]))
