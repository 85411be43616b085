"""daqp (a dual active-set solver in C), an alternative and the polish's tie-breaker.

Started cold, its answer and its active set are a function of the problem's
data only; its working set stays linearly independent.
"""

from __future__ import annotations

import daqp
import numpy as np

from balance_sim.balance.centroidal.backends.solution import Solution
from balance_sim.balance.centroidal.problem import CentroidalProblem
from balance_sim.exceptions import SolverError

#: daqp's infinite bound.
_INF = 1e30
#: daqp's constraint sense for an equality row.
_EQUALITY = 5


def solve(problem: CentroidalProblem, warm_start: Solution | None = None) -> Solution:
    """Solve with daqp (``warm_start`` is not used: daqp starts cold).

    Raises:
        SolverError: daqp raised an error.
    """
    p = problem
    ne = p.A.shape[0]
    sense = np.zeros(ne + p.C.shape[0], dtype=np.int32)
    sense[:ne] = _EQUALITY
    try:
        x, _, flag, info = daqp.solve(
            p.P,
            p.q,
            np.vstack([p.A, p.C]),
            np.concatenate([p.b, np.minimum(p.u, _INF)]),
            np.concatenate([p.b, np.maximum(p.l, -_INF)]),
            sense,
        )
    except (RuntimeError, ValueError, TypeError) as exc:
        raise SolverError(f"daqp failed on the centroidal QP: {exc}", problem) from exc
    lam = np.asarray(info["lam"], dtype=float)
    return Solution(
        problem=p,
        x=np.asarray(x, dtype=float),
        y=lam[:ne].copy(),
        z=lam[ne:].copy(),
        found=flag == 1,  # 1: optimal (2: soft constraints violated; < 0: failed)
        solver="daqp",
        iterations=int(info.get("iterations", 0)),
        message=f"exit flag {flag}",
    )
