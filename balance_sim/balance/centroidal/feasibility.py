"""Whether a centroidal QP's constraints have a solution at all: an LP (scipy's HiGHS).

A QP solver that stops without an answer does not say whether none exists:
proxsuite, for one, returns a "closest" point of an infeasible problem. The
LP min 0 s.t. Ax = b, l <= Cx <= u decides.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from balance_sim.balance.centroidal.problem import CentroidalProblem

#: Largest violation of the LP's point that still counts as feasible, N or N m
#: (the result's RESIDUAL_TOL).
LP_TOL = 1e-6


def lp_feasible(problem: CentroidalProblem) -> bool:
    """Return whether Ax = b, l <= Cx <= u has a solution (True when HiGHS cannot tell)."""
    G, h = problem.one_sided()
    res = linprog(
        np.zeros(problem.n),
        A_ub=G if G.size else None,
        b_ub=h if G.size else None,
        A_eq=problem.A,
        b_eq=problem.b,
        bounds=[(None, None)] * problem.n,
        method="highs",
    )
    if res.status == 2:  # infeasible
        return False
    if res.status != 0:
        return True  # undecided: the caller reports a solver failure, not infeasibility
    return max(problem.violation(res.x)) <= LP_TOL
