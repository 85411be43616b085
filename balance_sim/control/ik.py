"""The whole-body IK's quadratic program: built apart from its solve.

The problem is mink's (``mink.build_ik``) over the configuration's tangent
space, ``dq = v dt``:

    min_dq  1/2 dq^T H dq + c^T dq   s.t.  lower <= dq <= upper,

with ``H = W^T W + damping I`` and ``c = -(e W)``, where ``W`` stacks each
task's ``cost * J`` and ``e`` its ``cost * (-gain * error)`` (mink's
``Task.compute_qp_residual``). mink's ``ConfigurationLimit``, ``G dq <= h``
with ``G = [P; -P]`` selecting the limited joints, is the same constraint
as the box ``gain (q_min - q) <= dq <= gain (q_max - q)`` on those dofs
(the free base unbounded): :func:`build_ik` writes it so, which lets daqp
treat it as simple bounds. :func:`solve_ik` solves the problem with daqp
(the solver of record) or, by name, any solver qpsolvers knows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np
import qpsolvers
from numpy.typing import NDArray

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class IkProblem:
    """One tick's IK problem (see the module docstring).

    Attributes:
        H: (nv, nv) Hessian.
        c: (nv,) linear term.
        lower: (nv,) lower bound of dq (-inf where unbounded).
        upper: (nv,) upper bound of dq (+inf where unbounded).
    """

    H: NDArray[np.float64]
    c: Vec
    lower: Vec
    upper: Vec

    def objective(self, dq: Vec) -> float:
        """Return ``1/2 dq^T H dq + c^T dq``."""
        return float(0.5 * dq @ self.H @ dq + self.c @ dq)


class JointBox:
    """The joint-limit box of a ``mink.ConfigurationLimit``, read from its public fields.

    Args:
        model: The robot's MjModel.
        limit: The configuration limit (its ``indices``, ``lower``, ``upper``, ``gain``).

    Raises:
        ValueError: a limited ball joint (its limit is not a box).
    """

    def __init__(self, model: mujoco.MjModel, limit: mink.ConfigurationLimit):
        ball = (model.jnt_type == mujoco.mjtJoint.mjJNT_BALL) & (model.jnt_limited != 0)
        if np.any(ball):
            raise ValueError("the IK's joint box does not handle limited ball joints")
        self.dofs = np.asarray(limit.indices, dtype=np.intp)
        self.qpos = np.asarray(model.jnt_qposadr[model.dof_jntid[self.dofs]], dtype=np.intp)
        self.q_min = np.asarray(limit.lower)[self.qpos].copy()
        self.q_max = np.asarray(limit.upper)[self.qpos].copy()
        self.gain = float(limit.gain)
        self.nv = model.nv

    def bounds(self, qpos: Vec) -> tuple[Vec, Vec]:
        """Return (lower, upper) of dq at the configuration ``qpos``."""
        lower, upper = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        q = qpos[self.qpos]
        lower[self.dofs] = self.gain * (self.q_min - q)
        upper[self.dofs] = self.gain * (self.q_max - q)
        return lower, upper


def build_ik(
    configuration: mink.Configuration,
    tasks: Sequence[mink.Task],
    box: JointBox,
    dt: float,
    damping: float,
) -> IkProblem:
    """Return the IK problem of ``tasks`` at ``configuration`` (see the module docstring).

    Args:
        configuration: The robot's configuration (kinematics up to date).
        tasks: The tasks, their targets set.
        box: The joint limits.
        dt: Period, s.
        damping: Levenberg-Marquardt damping on every dof.
    """
    objective = mink.build_ik(configuration, tasks, dt, damping, limits=[])
    lower, upper = box.bounds(configuration.q)
    return IkProblem(objective.P, objective.q, lower, upper)


def solve_ik(problem: IkProblem, solver: str = "daqp") -> Vec | None:
    """Return the minimiser ``dq`` of ``problem``, or None when the solver finds none.

    Args:
        problem: The problem.
        solver: "daqp" (simple bounds), or another solver name of qpsolvers.
    """
    if solver == "daqp":
        nv = len(problem.c)
        x, _, exitflag, _ = daqp.solve(
            problem.H,
            problem.c,
            np.zeros((0, nv)),
            problem.upper,
            problem.lower,
            np.zeros(nv, dtype=np.intc),
        )
        return np.asarray(x, dtype=float) if exitflag > 0 else None
    qp = qpsolvers.Problem(problem.H, problem.c, lb=problem.lower, ub=problem.upper)
    result = qpsolvers.solve_problem(qp, solver=solver)
    return np.asarray(result.x, dtype=float) if result.found and result.x is not None else None
