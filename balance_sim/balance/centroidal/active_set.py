"""The KKT point of an active set and its certificate, and the polish built on it.

For an active set W (inequality rows held at one of their bounds, r_W), the
KKT system of the centroidal QP

    [P   A'  C_W'] [x  ]   [-q ]
    [A   0   0   ] [y  ] = [ b ]
    [C_W 0   0   ] [z_W]   [r_W]

has one solution when [A; C_W] has full row rank (P is positive definite).
That point is the QP's unique optimum when it is also primal feasible
(every row within :data:`FEASIBILITY_TOL` of its bounds) and dual feasible
(each active multiplier has the sign of its bound, within
:data:`DUAL_TOL`): with the solved stationarity and equality rows these are
the KKT conditions of a convex QP, so they certify the point
(:func:`solve_on_active_set`). A controller's active set rarely changes
between ticks, so the previous tick's set answers most ticks.

The polish (:func:`polish`, as OSQP's) replaces a backend's answer by the
certified KKT point of the active set read from its multipliers. proxsuite's
last bits depend on where its buffers sit in memory (SIMD alignment); the
polished point depends on the data and the active set only, so runs are
bit-identical across processes. Where those multipliers do not give a
certified set (a degenerate vertex, where the rows that bind are dependent
and the multipliers one choice of many), the active set of daqp (cold, a
function of the data, its working set independent) is used. See
docs/centroidal-qp.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.centroidal import backends
from balance_sim.balance.centroidal.backends.solution import Solution
from balance_sim.balance.centroidal.problem import CentroidalProblem
from balance_sim.balance.kkt_kernel import solve_kkt

#: A row holds when it is within this of its bounds, N or N m: 100 times
#: under the result's :data:`~balance_sim.balance.centroidal.result.RESIDUAL_TOL`,
#: and above what rounding leaves on the solved rows of an ill-conditioned
#: system (1.2e-9 N at an unreachable desired CoM,
#: tests/balance/centroidal/test_qp.py::test_rows_active_at_an_unreachable_target_...).
FEASIBILITY_TOL = 1e-8
#: An active multiplier may have the wrong sign by this much, N.
DUAL_TOL = 1e-9
#: Largest stationarity residual accepted, relative to the largest entry of
#: q (at least 1): a nearly singular KKT system, whose solution cannot be
#: trusted, misses it.
STATIONARITY_TOL = 1e-12
#: A multiplier larger than this fraction of the largest of its group marks
#: its row active. The groups are the contacts' rows and the CoM box: the
#: box's multiplier grows with w_c times how far beyond the box the desired
#: CoM lies, many orders of magnitude above a weakly binding friction row's.
ACTIVE_DUAL = 1e-9


@dataclass(frozen=True)
class ActiveSet:
    """Inequality rows held at a bound.

    Attributes:
        rows: Row indices into C, increasing.
        upper: For each row, True at its upper bound, False at its lower one.
    """

    rows: NDArray[np.int64]
    upper: NDArray[np.bool_]

    @staticmethod
    def of(solution: Solution) -> ActiveSet:
        """Return the rows whose multipliers mark them active (:data:`ACTIVE_DUAL`)."""
        z = solution.z
        a = np.abs(z)
        nc = solution.problem.contact_rows
        threshold = np.empty_like(a)
        for group in (slice(0, nc), slice(nc, a.size)):
            if a[group].size:
                threshold[group] = ACTIVE_DUAL * max(1.0, float(a[group].max()))
        rows = np.flatnonzero(a > threshold).astype(np.int64)
        return ActiveSet(rows, z[rows] > 0.0)


def solve_on_active_set(
    problem: CentroidalProblem, active: ActiveSet, *, dual_tol: float = DUAL_TOL
) -> Solution | None:
    """Return the certified KKT point of ``active``, or None when it is not certified.

    ``dual_tol`` = inf checks primal feasibility only: a point that passes
    proves the problem feasible, not optimal.
    """
    x = np.empty(problem.n)
    y = np.empty(problem.A.shape[0])
    z = np.empty(problem.C.shape[0])
    certified = solve_kkt(
        problem.P,
        problem.q,
        problem.A,
        problem.b,
        problem.C,
        problem.l,
        problem.u,
        active.rows,
        active.upper,
        STATIONARITY_TOL,
        dual_tol,
        FEASIBILITY_TOL,
        x,
        y,
        z,
    )
    return Solution(problem, x, y, z, True, "active-set") if certified else None


def polish(solution: Solution) -> tuple[Solution, ActiveSet] | None:
    """Return a backend's answer replaced by a certified KKT point, and its active set.

    The active set is read from the solution's multipliers; when that one is
    not certified, from daqp's (cold). None when neither certifies.
    """
    problem = solution.problem
    active = ActiveSet.of(solution)
    point = solve_on_active_set(problem, active)
    if point is None:
        reference = backends.solve(problem, "daqp")
        if not reference.found:
            return None
        active = ActiveSet.of(reference)
        point = solve_on_active_set(problem, active)
        if point is None:
            return None
    return point, active
