"""Whole-body differential IK (mink) closed on the observed robot.

Tasks: both soles (fixed contacts), CoM, waist orientation, right palm,
posture towards half-sitting; mink solves one QP per tick (solver ``daqp``).

The closed loop. A position-controlled robot sags under load: the servo needs
an error ``q_cmd - q`` to produce torque, so the real body is not where an IK
that integrates its own configuration believes it is (centimetres of CoM under
a 60 N push). Here the IK's configuration is, every tick, the *observed*
robot (base pose from the observer, joints from the encoders), and its
velocity is integrated into the joint *command*:

    configuration <- observed (base, q);   v = IK(configuration, tasks)
    q_cmd <- q_cmd + v_joints dt.

The fixed point has v = 0, i.e. every task met by the real robot, with
whatever servo deflection ``q_cmd - q`` the loads need: each position task is
an integral loop on the real error (rate = the task's stiffness), so the real
CoM converges to its target.

An admittance axis must not be an integral loop on position: the palm pressed
on the wall cannot reach a target inside the wall, so an integral on that
error would wind up and, with the admittance integrating the force error,
make an undamped oscillator. Those axes are *velocity-fed*: their error is set
to ``u dt / gain`` so that the IK moves the frame at the velocity ``u`` that
the admittance asks for, and the command integrates u; the force then follows
the servo stiffness, a first-order loop. The same holds for the soles'
vertical offsets of foot force difference control. Each frame command says,
per local axis, whether it is position-controlled or velocity-fed
(:class:`FrameCommand`).

Cost per tick (solver ``daqp``): mink's QP is assembled directly, without
its task objects, in preallocated arrays: the frames' errors in Python floats,
their world Jacobians written by MuJoCo into one weighted matrix ``W`` (``H =
W^T W`` is one product), the posture task as a diagonal, and the joint limits
as daqp's simple bounds on ``dq``. The other solvers go through
``mink.solve_ik`` with the same tasks. With numba installed, the frames'
errors and the command's bounds run as compiled calls
(:mod:`balance_sim.control.ik_kernel`; ~33 us a tick against ~55 us): the
same operations, the same floats.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.control import ik_kernel
from balance_sim.control.config import ControllerConfig, task_gain
from balance_sim.control.tasks.local_frame import FrameCommand, LocalFrameTask
from balance_sim.robot import description, names

Vec = NDArray[np.float64]


def _rotation_vector(
    trace: float, w0: float, w1: float, w2: float
) -> tuple[float, float, float] | None:
    """Return the rotation vector of a rotation from its trace and ``R - R^T``.

    Args:
        trace: Trace of the rotation matrix R.
        w0: ``R[2, 1] - R[1, 2]``.
        w1: ``R[0, 2] - R[2, 0]``.
        w2: ``R[1, 0] - R[0, 1]``.

    Returns:
        axis * angle (rad), or None within 1e-3 rad of pi, where the
        antisymmetric part vanishes and the symmetric part is needed (see
        :func:`rotation_log`).
    """
    cos = max(-1.0, min(1.0, 0.5 * (trace - 1.0)))
    angle = math.acos(cos)
    if angle < 1e-6:
        return 0.5 * w0, 0.5 * w1, 0.5 * w2
    if math.pi - angle < 1e-3:
        return None
    scale = angle / (2.0 * math.sin(angle))
    return scale * w0, scale * w1, scale * w2


def rotation_log(rot: NDArray[np.float64]) -> Vec:
    """Return the rotation vector (axis * angle, rad) of a rotation matrix."""
    # on Python floats: the same operations, in the same order, as numpy's
    # trace and element-wise products (bit-identical), at a fraction of the
    # cost of numpy calls on a 3x3 matrix
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rot.tolist()
    w0, w1, w2 = r21 - r12, r02 - r20, r10 - r01
    res = _rotation_vector(r00 + r11 + r22, w0, w1, w2)
    if res is not None:
        return np.array(res)
    # near pi the antisymmetric part vanishes: the symmetric part gives
    # a a^T = ((R + R^T) / 2 - cos I) / (1 - cos); w gives the sign
    cos = max(-1.0, min(1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    angle = math.acos(cos)
    aat = (0.5 * (rot + rot.T) - cos * np.eye(3)) / (1.0 - cos)
    k = int(np.argmax(np.diag(aat)))
    axis = aat[:, k] / math.sqrt(max(aat[k, k], 1e-300))
    axis /= np.linalg.norm(axis)
    if float(axis @ np.array([w0, w1, w2])) < 0.0:
        axis = -axis
    return angle * axis


@dataclass(frozen=True)
class IkResult:
    """One IK tick.

    Attributes:
        q_target: Joint command, rad, JOINTS order.
        ok: False when mink found no solution (the command is then held).
        time_us: Wall-clock time of the tick, us.
        message: Why not ok.
    """

    q_target: Vec
    ok: bool
    time_us: float
    message: str = ""


class _Frame:
    """One frame task's rows in the direct QP (see :meth:`WholeBodyIK._velocity_daqp`).

    Args:
        task: The task.
        data: The IK's MjData (the pose views point into it).
        w: The weighted Jacobian ``W`` of the QP (rows written by MuJoCo).
        row: First row of the task in ``W``.
    """

    __slots__ = ("ang", "cost", "gain", "jac", "lin", "pos", "rot", "rows", "task")

    def __init__(self, task: LocalFrameTask, data: mujoco.MjData, w: NDArray[np.float64], row: int):
        self.task = task
        self.gain = float(task.gain)
        cost = np.asarray(task.cost, dtype=float)
        # an axis group of zero cost adds nothing to the QP: no rows
        self.lin = bool(np.any(cost[:3] != 0.0))
        self.ang = bool(np.any(cost[3:] != 0.0))
        if task.kind == "site":
            self.pos, self.rot = data.site_xpos[task.id], data.site_xmat[task.id]
            fn = mujoco.mj_jacSite
        else:
            self.pos, self.rot = data.xpos[task.id], data.xmat[task.id]
            fn = mujoco.mj_jacBody
        r = row
        jacp = jacr = None
        weights: list[float] = []
        if self.lin:
            jacp, r = w[r : r + 3], r + 3
            weights += list(cost[:3])
        if self.ang:
            jacr, r = w[r : r + 3], r + 3
            weights += list(cost[3:])
        self.rows = slice(row, r)
        self.jac = (fn, jacp, jacr, task.id)
        self.cost = weights


class WholeBodyIK:
    """The tasks and the joint command.

    Args:
        model: The robot's MjModel (robot alone, body 1 = the waist).
        config: The controller's configuration.
        dt: Control period, s.
        palm_site: Site of the working palm.
        compiled: With the solver ``daqp``, run the task errors and the
            command's bounds compiled by numba when it is installed (the
            first IK built loads them, ~0.5 s of CPU, or compiles them, ~4 s,
            once per installation); False: the Python path, same results.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: ControllerConfig,
        dt: float,
        palm_site: str = names.R_PALM,
        *,
        compiled: bool = True,
    ):
        self.model = model
        self.config = config
        self.dt = float(dt)
        self.configuration = mink.Configuration(model)
        self.data = self.configuration.data
        c = config
        self.com_task = mink.ComTask(cost=c.com.weight, gain=task_gain(c.com.stiffness, dt))
        posture_cost = np.full(model.nv, c.posture.weight)
        jidx = description.joint_index(model)
        free_arm = names.LEFT_ARM if palm_site == names.R_PALM else names.RIGHT_ARM
        for j in free_arm:
            posture_cost[jidx.dof[names.JOINTS.index(j)]] = c.posture.free_arm_weight
        self.posture_task = mink.PostureTask(
            model, cost=posture_cost, gain=max(1e-6, task_gain(c.posture.stiffness, dt))
        )
        feet_gain = task_gain(c.feet.stiffness, dt)
        self.feet = {
            s: LocalFrameTask(
                model,
                "site",
                s,
                c.feet.position_weight,
                c.feet.orientation_weight,
                feet_gain,
            )
            for s in (names.R_SOLE, names.L_SOLE)
        }
        self.waist = LocalFrameTask(
            model,
            "body",
            names.BASE_BODY,
            0.0,
            c.waist.weight,
            max(1e-6, task_gain(c.waist.stiffness, dt)),
        )
        self.torso = LocalFrameTask(
            model,
            "body",
            names.TORSO_BODY,
            0.0,
            c.waist.torso_weight,
            max(1e-6, task_gain(c.waist.stiffness, dt)),
        )
        self.palm = LocalFrameTask(
            model,
            "site",
            palm_site,
            c.hand.position_weight,
            c.hand.orientation_weight,
            task_gain(c.hand.stiffness, dt),
        )
        self.tasks: list[mink.Task] = [
            *self.feet.values(),
            self.com_task,
            self.waist,
            self.torso,
            self.palm,
            self.posture_task,
        ]
        self.limits = [mink.ConfigurationLimit(model)]
        # the waist's and torso's hold command (mink path), refilled every tick
        self._hold = FrameCommand.hold(np.zeros(3), np.eye(3))
        self._qpos_idx = np.asarray(jidx.qpos)
        self._dof_idx = _as_index(np.asarray(jidx.dof))
        self._lo = model.jnt_range[[model.dof_jntid[d] for d in jidx.dof], 0].copy()
        self._hi = model.jnt_range[[model.dof_jntid[d] for d in jidx.dof], 1].copy()
        self.posture_task.set_target(description.half_sitting_qpos(model))
        self._qpos = np.zeros(model.nq)
        self._own_started = False
        self.q_cmd = description.half_sitting_targets(model).copy()
        self._init_direct_qp(model, compiled)

    def _init_direct_qp(self, model: mujoco.MjModel, compiled: bool = True) -> None:
        """Preallocate the QP of :meth:`_velocity_daqp` (mink's, without its objects).

        Rows of ``W``: the frame tasks (feet, waist, torso, palm; an axis
        group of zero cost has no rows), then the CoM. Costs and gains are
        read here, once: the tasks' ``cost`` and ``gain`` are fixed after
        construction. The posture task's ``W^T W`` block is diagonal (cost
        squared, zero on the free joint) and goes straight onto ``H``'s
        diagonal with the damping.

        Raises:
            ValueError: a task with Levenberg-Marquardt damping, or a limit
                the simple bounds cannot express (ball joints).
        """
        nv = model.nv
        for t in self.tasks:
            if t.lm_damping != 0.0:
                raise ValueError("the direct IK QP assumes lm_damping = 0 for every task")
        d = self.data
        rows = 6 * 4 + 3  # upper bound; trimmed below
        w = np.zeros((rows, nv))
        frame_tasks = [*self.feet.values(), self.waist, self.torso, self.palm]
        self._frames: list[_Frame] = []
        r = 0
        cost: list[float] = []
        gain: list[float] = []
        for task in frame_tasks:
            fr = _Frame(task, d, w, r)
            self._frames.append(fr)
            r = fr.rows.stop
            cost += fr.cost
            gain += [fr.gain] * len(fr.cost)
        self._jac_calls = [fr.jac for fr in self._frames]
        self._f_feet = self._frames[:2]
        self._f_waist, self._f_torso, self._f_palm = self._frames[2:]
        self._com_rows = slice(r, r + 3)
        self._com_jac = w[r : r + 3]
        self._com_view = d.subtree_com[1]
        com_cost = np.broadcast_to(np.asarray(self.com_task.cost, dtype=float), (3,))
        cost += list(com_cost)
        gain += [float(self.com_task.gain)] * 3
        r += 3
        self._w = w[:r]
        if not self._w.flags.c_contiguous:  # pragma: no cover - a row slice is contiguous
            raise AssertionError("W must be C-contiguous for MuJoCo's Jacobians")
        self._w_cost = np.array(cost)[:, None]
        self._w_cost_rows = np.array(cost)
        # e = cost * gain * (error towards the target); c = -(e W)
        self._k = np.array(cost) * np.array(gain)
        self._e = np.zeros(r)
        self._h = np.zeros((nv, nv))
        self._h_diag = self._h.reshape(-1)[:: nv + 1]  # a view of H's diagonal
        self._c = np.zeros(nv)
        self._tmp = np.zeros(nv)
        post = self.posture_task
        post_cost = np.broadcast_to(np.asarray(post.cost, dtype=float), (nv,)).copy()
        if post._v_ids is not None:
            post_cost[post._v_ids] = 0.0
        # mink: W_post = cost I (free columns zeroed), e_post = cost (-gain err)
        self._post_k = post_cost * post_cost * float(post.gain)
        self._post_err = np.zeros(nv)
        self._diag_add = post_cost * post_cost + (self.config.ik.damping + 0.0)
        # mink's ConfigurationLimit: [P; -P] dq <= gain [q_max - q; q - q_min] with
        # P selecting the limited dofs, i.e. a box on those dofs of dq: daqp's
        # simple bounds (bupper/blower longer than A's rows), +-1e30 elsewhere
        # (the free base)
        lim = self.limits[0]
        if len(lim._ball_qposadr) > 0:
            raise ValueError("the direct IK QP does not handle limited ball joints")
        self._lim_gain = float(lim.gain)
        dofs = np.asarray(lim.indices, dtype=np.intp)
        qadr = np.array([model.jnt_qposadr[model.dof_jntid[v]] for v in dofs], dtype=np.intp)
        self._lim_v = _as_index(dofs)
        self._lim_q = _as_index(qadr)
        self._lim_upper = lim.upper[qadr].copy()
        self._lim_lower = lim.lower[qadr].copy()
        self._lim_tmp = np.zeros(len(dofs))
        self._bu = np.full(nv, 1e30)
        self._bl = np.full(nv, -1e30)
        # with the limited dofs in one run, the bounds are written in place
        lim_v = self._lim_v
        self._bu_lim = self._bu[lim_v] if isinstance(lim_v, slice) else None
        self._bl_lim = self._bl[lim_v] if isinstance(lim_v, slice) else None
        self._a0 = np.zeros((0, nv))
        self._sense = np.zeros(nv, dtype=np.intc)
        # the compiled arithmetic (ik_kernel): the frames' kinds, ids and row groups,
        # in the QP's order (feet, waist, torso, palm), and the joints' first dof
        self._kernels = ik_kernel.load() if compiled else None
        self._foot_sites = tuple(self.feet)
        self._k_frames = np.array(
            [[int(f.task.kind != "site"), f.task.id, f.lin, f.ang] for f in self._frames],
            dtype=np.int64,
        )
        self._k_gains = np.array([f.gain for f in self._frames])
        dof = self._dof_idx
        self._dof_start = dof.start if isinstance(dof, slice) and dof.step in (None, 1) else None

    def _frame_error(
        self, fr: _Frame, out: list[float], rotation: NDArray[np.float64], cmd: FrameCommand | None
    ) -> None:
        """Append a frame's error towards its reference, world axes, to ``out``.

        The same error as :meth:`LocalFrameTask.set_command` (local twist,
        fed axes and feed-forward in local axes), rotated to world axes: with
        the world Jacobian it gives the same ``W^T W`` and ``e W`` (R is
        orthonormal). ``cmd`` None: hold the current position, reach
        ``rotation``, nothing fed.
        """
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = fr.rot.tolist()
        (c00, c01, c02), (c10, c11, c12), (c20, c21, c22) = rotation.tolist()
        if cmd is None:
            dx = dy = dz = 0.0
            feed: list[bool] | None = None
            ff: list[float] | None = None
        else:
            px, py, pz = fr.pos.tolist()
            cx, cy, cz = cmd.position.tolist()
            dx, dy, dz = cx - px, cy - py, cz - pz
            feed = cmd.feed.tolist()
            ff = cmd.feedforward.tolist()
            if True not in feed:
                feed = None
            if not any(ff):
                ff = None
        # trace of R^T Rc (= trace of Rc R^T)
        trace = (
            r00 * c00 + r01 * c01 + r02 * c02
            + r10 * c10 + r11 * c11 + r12 * c12
            + r20 * c20 + r21 * c21 + r22 * c22
        )  # fmt: skip
        if feed is None and ff is None:
            # world axes directly: the rotation vector of Rc R^T
            a = _rotation_vector(
                trace,
                (c20 * r10 + c21 * r11 + c22 * r12) - (c10 * r20 + c11 * r21 + c12 * r22),
                (c00 * r20 + c01 * r21 + c02 * r22) - (c20 * r00 + c21 * r01 + c22 * r02),
                (c10 * r00 + c11 * r01 + c12 * r02) - (c00 * r10 + c01 * r11 + c02 * r12),
            )
            if a is None:
                a = tuple(rotation_log(rotation @ fr.rot.reshape(3, 3).T).tolist())
            if fr.lin:
                out += (dx, dy, dz)
            if fr.ang:
                out += a
            return
        # local axes: R^T (pc - p) and the rotation vector of R^T Rc
        a = _rotation_vector(
            trace,
            (r02 * c01 + r12 * c11 + r22 * c21) - (r01 * c02 + r11 * c12 + r21 * c22),
            (r00 * c02 + r10 * c12 + r20 * c22) - (r02 * c00 + r12 * c10 + r22 * c20),
            (r01 * c00 + r11 * c10 + r21 * c20) - (r00 * c01 + r10 * c11 + r20 * c21),
        )
        if a is None:
            a = tuple(rotation_log(fr.rot.reshape(3, 3).T @ rotation).tolist())
        loc = [
            r00 * dx + r10 * dy + r20 * dz,
            r01 * dx + r11 * dy + r21 * dz,
            r02 * dx + r12 * dy + r22 * dz,
            *a,
        ]
        dt, g = self.dt, fr.gain
        if ff is not None:
            loc = [e + f * dt / g for e, f in zip(loc, ff, strict=True)]
        if feed is not None:
            assert cmd is not None
            tw = cmd.twist.tolist()
            for i in range(6):
                if feed[i]:
                    loc[i] = tw[i] * dt / g
        l0, l1, l2, a0, a1, a2 = loc
        if fr.lin:
            out += (
                r00 * l0 + r01 * l1 + r02 * l2,
                r10 * l0 + r11 * l1 + r12 * l2,
                r20 * l0 + r21 * l1 + r22 * l2,
            )
        if fr.ang:
            out += (
                r00 * a0 + r01 * a1 + r02 * a2,
                r10 * a0 + r11 * a1 + r12 * a2,
                r20 * a0 + r21 * a1 + r22 * a2,
            )

    def _velocity_daqp(
        self,
        com_target: Vec,
        com_velocity: Vec,
        feet: dict[str, FrameCommand],
        waist_rotation: NDArray[np.float64],
        palm: FrameCommand,
        torso_rotation: NDArray[np.float64],
    ) -> Vec | None:
        """Solve mink's IK QP with one daqp call; return v (rad/s) or None.

        The problem of ``mink.solve_ik(..., "daqp")`` with the tasks as
        :meth:`_set_task_commands` sets them (see :meth:`step` for the
        arguments): ``H = W^T W + diag(posture cost^2) + damping I``, ``c =
        -(e W) + posture cost^2 gain (q - q_posture)``, where ``W`` stacks
        ``cost * J`` of the frames (world Jacobians) and the CoM, and ``e``
        stacks ``cost * gain * error``; the configuration limit is daqp's
        simple bounds ``gain (q_min - q) <= dq <= gain (q_max - q)`` on the
        limited dofs. Same QP, so the same answer to round-off and daqp's
        tolerance; it costs a third of mink's assembly.
        """
        x = self._solve_daqp(com_target, com_velocity, feet, waist_rotation, palm, torso_rotation)
        if x is None:
            return None
        v: Vec = x / self.dt
        return v

    def _solve_daqp(
        self,
        com_target: Vec,
        com_velocity: Vec,
        feet: dict[str, FrameCommand],
        waist_rotation: NDArray[np.float64],
        palm: FrameCommand,
        torso_rotation: NDArray[np.float64],
    ) -> Vec | None:
        """Return daqp's solution ``dq = v dt`` of :meth:`_velocity_daqp`'s QP, or None."""
        kernels = self._kernels
        if kernels is not None and self._errors_compiled(
            kernels[0], com_target, com_velocity, feet, waist_rotation, palm, torso_rotation
        ):
            return self._solve_assembled()
        err: list[float] = []
        for fr, site in zip(self._f_feet, self.feet, strict=True):
            cmd = feet[site]
            self._frame_error(fr, err, cmd.rotation, cmd)
        self._frame_error(self._f_waist, err, waist_rotation, None)
        self._frame_error(self._f_torso, err, torso_rotation, None)
        self._frame_error(self._f_palm, err, palm.rotation, palm)
        com = self.com_task
        # the IK moves the CoM by gain * (target - com): a target shifted by
        # v dt / gain adds the feed-forward v dt
        # on floats: numpy's element-wise operations, bit for bit
        k = self.dt / com.gain
        g0, g1, g2 = np.asarray(com_target, dtype=float).tolist()
        v0, v1, v2 = np.asarray(com_velocity, dtype=float).tolist()
        t0, t1, t2 = g0 + v0 * k, g1 + v1 * k, g2 + v2 * k
        com.target_com = np.array((t0, t1, t2))
        c0, c1, c2 = self._com_view.tolist()
        err += (t0 - c0, t1 - c1, t2 - c2)
        e = self._e
        e[:] = err
        np.multiply(e, self._k, out=e)
        return self._solve_assembled()

    def _errors_compiled(
        self,
        kernel: Callable[..., bool],
        com_target: Vec,
        com_velocity: Vec,
        feet: dict[str, FrameCommand],
        waist_rotation: NDArray[np.float64],
        palm: FrameCommand,
        torso_rotation: NDArray[np.float64],
    ) -> bool:
        """Write ``e`` with the compiled kernel; False near pi (then the Python path)."""
        d = self.data
        f0, f1 = feet[self._foot_sites[0]], feet[self._foot_sites[1]]
        com = self.com_task
        target = np.empty(3)
        ok = kernel(
            self._e,
            self._k,
            d.site_xpos,
            d.site_xmat,
            d.xpos,
            d.xmat,
            self._k_frames,
            self._k_gains,
            self.dt,
            (f0.position, f0.rotation, f0.feed, f0.twist, f0.feedforward),
            (f1.position, f1.rotation, f1.feed, f1.twist, f1.feedforward),
            waist_rotation,
            torso_rotation,
            (palm.position, palm.rotation, palm.feed, palm.twist, palm.feedforward),
            np.asarray(com_target, dtype=float),
            np.asarray(com_velocity, dtype=float),
            self.dt / com.gain,
            self._com_view,
            target,
        )
        if ok:
            com.target_com = target
        return bool(ok)

    def _solve_assembled(self) -> Vec | None:
        """Assemble the QP around ``e`` (already written) and solve it: dq, or None."""
        m, d = self.model, self.data
        e = self._e
        w = self._w
        for fn, jacp, jacr, i in self._jac_calls:
            fn(m, d, jacp, jacr, i)
        mujoco.mj_jacSubtreeCom(m, d, self._com_jac, 1)
        h, c = self._h, self._c
        kernels = self._kernels
        bu, bl = self._bu_lim, self._bl_lim  # views of the bounds' limited dofs
        lim_q = self._lim_q
        if kernels is not None and bu is not None and bl is not None and isinstance(lim_q, slice):
            # the element-wise steps below, compiled (the same floats)
            kernels[2](w, self._w_cost_rows)
            np.matmul(w.T, w, out=h)
            np.matmul(e, w, out=c)
            mujoco.mj_differentiatePos(m, self._post_err, 1.0, self.posture_task.target_q, d.qpos)
            kernels[3](
                h,
                self._diag_add,
                c,
                self._post_k,
                self._post_err,
                bu,
                bl,
                self._lim_upper,
                self._lim_lower,
                d.qpos,
                lim_q.start,
                self._lim_gain,
            )
            x, _, exitflag, _ = daqp.solve(h, c, self._a0, self._bu, self._bl, self._sense)
            if exitflag <= 0:
                return None
            dq_fast: Vec = x
            return dq_fast
        np.multiply(w, self._w_cost, out=w)
        np.matmul(w.T, w, out=h)
        np.add(self._h_diag, self._diag_add, out=self._h_diag)
        np.matmul(e, w, out=c)
        mujoco.mj_differentiatePos(m, self._post_err, 1.0, self.posture_task.target_q, d.qpos)
        np.multiply(self._post_k, self._post_err, out=self._tmp)
        np.subtract(self._tmp, c, out=c)
        q = d.qpos[self._lim_q]
        g = self._lim_gain
        if bu is not None and bl is not None:
            np.subtract(self._lim_upper, q, out=bu)
            np.multiply(bu, g, out=bu)
            np.subtract(self._lim_lower, q, out=bl)
            np.multiply(bl, g, out=bl)
        else:
            tmp = self._lim_tmp
            np.subtract(self._lim_upper, q, out=tmp)
            np.multiply(tmp, g, out=tmp)
            self._bu[self._lim_v] = tmp
            np.subtract(self._lim_lower, q, out=tmp)
            np.multiply(tmp, g, out=tmp)
            self._bl[self._lim_v] = tmp
        x, _, exitflag, _ = daqp.solve(h, c, self._a0, self._bu, self._bl, self._sense)
        if exitflag <= 0:
            return None
        dq: Vec = x
        return dq

    def _set_task_commands(
        self,
        com_target: Vec,
        com_velocity: Vec,
        feet: dict[str, FrameCommand],
        waist_rotation: NDArray[np.float64],
        palm: FrameCommand,
        torso_rotation: NDArray[np.float64],
    ) -> None:
        """Set every task's target, error and Jacobian for ``mink.solve_ik``."""
        m, d, dt = self.model, self.data, self.dt
        self.com_task.set_target(com_target + com_velocity * (dt / self.com_task.gain))
        for site, task in self.feet.items():
            task.set_command(m, d, feet[site], dt)
        hold = self._hold
        hold.position[:] = d.xpos[self.waist.id]
        hold.rotation[:] = waist_rotation
        self.waist.set_command(m, d, hold, dt)
        hold.position[:] = d.xpos[self.torso.id]
        hold.rotation[:] = torso_rotation
        self.torso.set_command(m, d, hold, dt)
        self.palm.set_command(m, d, palm, dt)

    def reset(self, q_cmd: Vec) -> None:
        """Set the joint command (the targets the servos have at the start), rad."""
        self.q_cmd = np.array(q_cmd, dtype=float)
        self._own_started = False

    def load(self, qpos: Vec) -> None:
        """Put the observed configuration (MuJoCo qpos: base, quat wxyz, joints) in the IK.

        With ``ik.closed_loop = false`` (for comparison only) the observed
        configuration is used once, at the first call; afterwards the IK runs
        on its own integrated configuration, as an open-loop IK would.
        """
        if self.config.ik.closed_loop or not self._own_started:
            self._qpos[:] = qpos
            self._own_started = True
        m = self.model
        if m.neq > 0:
            self.configuration.update(self._qpos)
            return
        # mink's Configuration.update without equality constraints: frames
        # (mj_kinematics), subtree CoMs and cdof for the Jacobians (mj_comPos)
        d = self.data
        d.qpos[:] = self._qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)

    def com(self) -> Vec:
        """Return the CoM of the loaded configuration, m."""
        return np.array(self.data.subtree_com[1])

    def frame_pose(self, task: LocalFrameTask) -> tuple[Vec, NDArray[np.float64]]:
        """Return (position, rotation) of a task's frame in the loaded configuration."""
        p, r = task.pose(self.data)
        return np.array(p), np.array(r)

    def step(
        self,
        q_measured: Vec,
        com_target: Vec,
        com_velocity: Vec,
        feet: dict[str, FrameCommand],
        waist_rotation: NDArray[np.float64],
        palm: FrameCommand,
        torso_rotation: NDArray[np.float64] | None = None,
    ) -> IkResult:
        """Solve one tick at the loaded configuration (call :meth:`load` first).

        With the solver ``daqp`` the QP is assembled directly
        (:meth:`_velocity_daqp`): the tasks' ``compute_error`` and
        ``compute_jacobian`` (and the waist's hold command) are then not
        refreshed; with another solver they are, and mink solves.

        Args:
            q_measured: Encoders, rad (to bound the command's deflection).
            com_target: CoM target, world, m.
            com_velocity: Velocity of the CoM target, m/s: fed forward, so
                that a ramping target is tracked without the lag v / K of
                the integral loop.
            feet: Command of each sole site.
            waist_rotation: Target orientation of the waist.
            palm: Command of the palm.
            torso_rotation: Target orientation of the torso (the waist's if
                None).

        Returns:
            The new joint command (held when mink fails).
        """
        t0 = time.perf_counter()
        m, dt = self.model, self.dt
        torso = waist_rotation if torso_rotation is None else torso_rotation
        ik = self.config.ik
        if ik.solver == "daqp":
            x = self._solve_daqp(com_target, com_velocity, feet, waist_rotation, palm, torso)
            kernels, start = self._kernels, self._dof_start
            if x is not None and ik.closed_loop and kernels is not None and start is not None:
                # the bounds below, compiled (ik_kernel.bound_command): the same floats
                q = np.empty(len(self.q_cmd))
                if not kernels[1](
                    x,
                    start,
                    dt,
                    ik.max_joint_speed * dt,
                    self.q_cmd,
                    np.asarray(q_measured, dtype=float),
                    ik.max_deflection,
                    self._lo,
                    self._hi,
                    q,
                ):
                    return IkResult(
                        self.q_cmd.copy(), False, (time.perf_counter() - t0) * 1e6, "non-finite IK"
                    )
                self.q_cmd = q
                return IkResult(q.copy(), True, (time.perf_counter() - t0) * 1e6)
            v_direct = None if x is None else x / self.dt
        else:
            self._set_task_commands(com_target, com_velocity, feet, waist_rotation, palm, torso)
            try:
                v_direct = mink.solve_ik(
                    self.configuration,
                    self.tasks,
                    dt,
                    ik.solver,
                    damping=ik.damping,
                    limits=self.limits,
                )
            except mink.NoSolutionFound:
                v_direct = None
        if v_direct is None:
            msg = str(mink.NoSolutionFound(ik.solver))
            return IkResult(self.q_cmd.copy(), False, (time.perf_counter() - t0) * 1e6, msg)
        v = v_direct
        dq = v[self._dof_idx] * dt
        if not np.isfinite(dq).all():
            return IkResult(
                self.q_cmd.copy(), False, (time.perf_counter() - t0) * 1e6, "non-finite IK"
            )
        step_max = ik.max_joint_speed * dt
        # np.maximum/np.minimum: np.clip's result (NaN included), a third of its cost
        np.minimum(np.maximum(dq, -step_max, out=dq), step_max, out=dq)
        if not ik.closed_loop:
            # open loop: the IK's own configuration, base included, is the command
            v[self._dof_idx] = dq / dt
            mujoco.mj_integratePos(m, self._qpos, v, dt)
            q = np.clip(self._qpos[self._qpos_idx], self._lo, self._hi)
            self._qpos[self._qpos_idx] = q
            self.q_cmd = q
            return IkResult(q.copy(), True, (time.perf_counter() - t0) * 1e6)
        q = self.q_cmd + dq
        defl = ik.max_deflection
        np.minimum(np.maximum(q, q_measured - defl, out=q), q_measured + defl, out=q)
        np.minimum(np.maximum(q, self._lo, out=q), self._hi, out=q)
        self.q_cmd = q
        return IkResult(q.copy(), True, (time.perf_counter() - t0) * 1e6)


def _as_index(idx: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    """Return a slice when ``idx`` is a contiguous ascending run (views, no copies)."""
    if len(idx) > 0 and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx
