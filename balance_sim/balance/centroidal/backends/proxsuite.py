"""proxsuite (dense ProxQP), the centroidal QP's solver of record."""

from __future__ import annotations

import numpy as np
import proxsuite

from balance_sim.balance.centroidal.backends.solution import Solution
from balance_sim.balance.centroidal.problem import CentroidalProblem
from balance_sim.exceptions import SolverError

#: Absolute accuracy asked of proxsuite, N or N m.
EPS_ABS = 1e-9
#: proxsuite's stand-in for an infinite bound (it takes finite bounds).
_INF = 1e20
#: Proximal parameters (rho, mu_eq, mu_in) for a warm start: a start near the
#: optimum needs little regularisation. From the defaults of a cold start
#: (1e-6, 1e-3, 1e-1), proxsuite called a feasible problem infeasible from a
#: far warm start (tests/balance/centroidal/test_backends.py).
WARM_PROXIMAL = (1e-9, 1e-7, 1e-6)


def solve(problem: CentroidalProblem, warm_start: Solution | None = None) -> Solution:
    """Solve with proxsuite, from ``warm_start`` (a point of a problem of the same shape) if given.

    Raises:
        SolverError: proxsuite raised an error.
    """
    p = problem
    try:
        qp = proxsuite.proxqp.dense.QP(p.n, p.A.shape[0], p.C.shape[0])
        s = qp.settings
        s.eps_abs = EPS_ABS
        s.eps_rel = 0.0
        s.verbose = False
        s.max_iter = 1000
        guess = proxsuite.proxqp.InitialGuess
        s.initial_guess = (
            guess.EQUALITY_CONSTRAINED_INITIAL_GUESS if warm_start is None else guess.WARM_START
        )
        l, u = np.clip(p.l, -_INF, _INF), np.clip(p.u, -_INF, _INF)  # noqa: E741
        if warm_start is None:
            qp.init(p.P, p.q, p.A, p.b, p.C, l, u)
            qp.solve()
        else:
            rho, mu_eq, mu_in = WARM_PROXIMAL
            qp.init(p.P, p.q, p.A, p.b, p.C, l, u, rho=rho, mu_eq=mu_eq, mu_in=mu_in)
            qp.solve(warm_start.x, warm_start.y, warm_start.z)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise SolverError(f"proxsuite failed on the centroidal QP: {exc}", problem) from exc
    res = qp.results
    return Solution(
        problem=p,
        x=np.array(res.x),
        y=np.array(res.y),
        z=np.array(res.z),
        found=res.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED,
        solver="proxsuite",
        iterations=int(res.info.iter),
        message=res.info.status.name,
    )
