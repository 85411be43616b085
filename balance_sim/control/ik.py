"""The whole-body IK's quadratic program: built apart from its solve.

The problem is mink's (``mink.build_ik``) over the configuration's tangent
space, ``dq = v dt``:

    min_dq  1/2 dq^T H dq + c^T dq   s.t.  lower <= dq <= upper,

with ``H = W^T W + damping I`` and ``c = -(e W)``, where ``W`` stacks each
task's ``cost * J`` and ``e`` its ``cost * (-gain * error)`` (mink's
``Task.compute_qp_residual``; no task has Levenberg-Marquardt damping).
The posture task's Jacobian is the identity on the joints' dofs (zero on
the free base's), so its rows add ``diag(cost^2)`` to H and ``cost^2 gain
error`` to c, with mink's error ``q - q*`` (``mj_differentiatePos``) zero on
the dofs the Jacobian drops: :class:`IkBuilder` adds them so, and stacks the
frame tasks' and the CoM task's rows. mink's ``ConfigurationLimit``, ``G dq <= h`` with
``G = [P; -P]`` selecting the limited joints, is the same constraint as the
box ``gain (q_min - q) <= dq <= gain (q_max - q)`` on those dofs (the free
base unbounded), which daqp takes as simple bounds. :func:`solve_ik` solves
the problem with daqp (the solver of record) or, by name, any solver
qpsolvers knows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np
import qpsolvers
from mink.exceptions import TargetNotSet
from numpy.typing import NDArray

from balance_sim.control.tasks.local_frame import LocalFrameTask
from balance_sim.jit import kernel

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


class IkBuilder:
    """Builds the IK problem of fixed tasks at any configuration.

    The tasks' costs, gains and the limit are read here, once.

    Args:
        model: The robot's MjModel.
        frames: The frame tasks, their commands set before each :meth:`build`.
        com: The CoM task.
        posture: The posture task.
        limit: The joint limits (its public ``indices``, ``lower``,
            ``upper``, ``gain``).
        damping: Levenberg-Marquardt damping on every dof.

    Raises:
        ValueError: a task with ``lm_damping``, or a limited ball joint (its
            limit is not a box).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        frames: Sequence[LocalFrameTask],
        com: mink.ComTask,
        posture: mink.PostureTask,
        limit: mink.ConfigurationLimit,
        damping: float,
    ):
        if any(t.lm_damping != 0.0 for t in (*frames, com, posture)):
            raise ValueError("the IK problem assumes lm_damping = 0 for every task")
        if np.any((model.jnt_type == mujoco.mjtJoint.mjJNT_BALL) & (model.jnt_limited != 0)):
            raise ValueError("the IK's joint box does not handle limited ball joints")
        self.model = model
        self.frames = list(frames)
        self.com = com
        self.posture = posture
        rows = 6 * len(self.frames) + 3
        cost = np.concatenate([*(t.cost for t in self.frames), com.cost])
        gain = np.repeat([*(t.gain for t in self.frames), com.gain], [6] * len(self.frames) + [3])
        self._w = np.zeros((rows, model.nv))
        self._e = np.zeros(rows)
        #: each frame task's rows of W and e (views)
        self._rows = [
            (
                t,
                self._w[6 * i : 6 * i + 3],
                self._w[6 * i + 3 : 6 * i + 6],
                self._e[6 * i : 6 * i + 6],
            )
            for i, t in enumerate(self.frames)
        ]
        self._cost = cost[:, None]
        self._k = cost * gain
        # the posture's rows: its cost on the dofs its (diagonal) Jacobian keeps
        kept = np.diag(posture.compute_jacobian(mink.Configuration(model)))
        post = posture.cost * kept
        self._post_k = post * post * posture.gain
        self._diag = post * post + damping
        self._post_dropped = np.flatnonzero(kept == 0.0)  # the dofs its error ignores
        self._post_error = np.empty(model.nv)
        self._dofs = np.asarray(limit.indices, dtype=np.int64)
        self._qadr = np.asarray(model.jnt_qposadr[model.dof_jntid[self._dofs]], dtype=np.int64)
        self._q_min = np.asarray(limit.lower)[self._qadr].copy()
        self._q_max = np.asarray(limit.upper)[self._qadr].copy()
        self._limit_gain = float(limit.gain)

    def build(self, configuration: mink.Configuration) -> IkProblem:
        """Return the problem at ``configuration`` (kinematics up to date)."""
        model, data = self.model, configuration.data
        w, e = self._w, self._e
        for task, linear, angular, e_rows in self._rows:
            task.rows_into(model, data, linear, angular, e_rows)
        mujoco.mj_jacSubtreeCom(model, data, w[-3:], 1)
        e[-3:] = self.com.compute_error(configuration)
        w *= self._cost
        e *= self._k
        H = w.T @ w
        H.ravel()[:: model.nv + 1] += self._diag
        c = e @ w
        c += self._posture_term(model, data)
        lower, upper = joint_box(
            data.qpos, self._qadr, self._q_min, self._q_max, self._limit_gain, self._dofs, model.nv
        )
        return IkProblem(H, c, lower, upper)

    def _posture_term(self, model: mujoco.MjModel, data: mujoco.MjData) -> Vec:
        """Return ``cost^2 gain (q - q*)`` (the posture's part of c), in a buffer of the builder.

        Raises:
            TargetNotSet: the posture task has no target.
        """
        target = self.posture.target_q
        if target is None:
            raise TargetNotSet(type(self.posture).__name__)
        error = self._post_error
        mujoco.mj_differentiatePos(model, error, 1.0, target, data.qpos)
        error[self._post_dropped] = 0.0
        error *= self._post_k
        return error


@kernel
def joint_box(
    qpos: Vec,
    qadr: NDArray[np.int64],
    q_min: Vec,
    q_max: Vec,
    gain: float,
    dofs: NDArray[np.int64],
    nv: int,
) -> tuple[Vec, Vec]:
    """Return (lower, upper) of dq: ``gain (q_min - q) <= dq <= gain (q_max - q)`` on ``dofs``.

    Args:
        qpos: The configuration.
        qadr: Each limited dof's qpos address.
        q_min: Their lower limits.
        q_max: Their upper limits.
        gain: mink's ConfigurationLimit gain.
        dofs: The limited dofs.
        nv: Number of dofs (the others are unbounded).
    """
    lower = np.full(nv, -np.inf)
    upper = np.full(nv, np.inf)
    for k in range(len(dofs)):
        q = qpos[qadr[k]]
        lower[dofs[k]] = gain * (q_min[k] - q)
        upper[dofs[k]] = gain * (q_max[k] - q)
    return lower, upper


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
