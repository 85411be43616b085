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

Cost per tick: the tasks are built once; per tick only their errors and
Jacobians are refreshed in preallocated arrays, then one mink QP is solved.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import daqp
import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.control.config import ControllerConfig, task_gain
from balance_sim.robot import description, names

Vec = NDArray[np.float64]


def rotation_log(rot: NDArray[np.float64]) -> Vec:
    """Return the rotation vector (axis * angle, rad) of a rotation matrix."""
    # on Python floats: the same operations, in the same order, as numpy's
    # trace and element-wise products (bit-identical), at a fraction of the
    # cost of numpy calls on a 3x3 matrix
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rot.tolist()
    cos = max(-1.0, min(1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    angle = math.acos(cos)
    w0, w1, w2 = r21 - r12, r02 - r20, r10 - r01
    if angle < 1e-6:
        return np.array([0.5 * w0, 0.5 * w1, 0.5 * w2])
    w = np.array([w0, w1, w2])
    if math.pi - angle < 1e-3:
        # near pi the antisymmetric part vanishes: the symmetric part gives
        # a a^T = ((R + R^T) / 2 - cos I) / (1 - cos); w gives the sign
        aat = (0.5 * (rot + rot.T) - cos * np.eye(3)) / (1.0 - cos)
        k = int(np.argmax(np.diag(aat)))
        axis = aat[:, k] / math.sqrt(max(aat[k, k], 1e-300))
        axis /= np.linalg.norm(axis)
        if float(axis @ w) < 0.0:
            axis = -axis
        return angle * axis
    scale = angle / (2.0 * math.sin(angle))
    return np.array([scale * w0, scale * w1, scale * w2])


@dataclass
class FrameCommand:
    """What one frame task does this tick.

    Attributes:
        position: Reference position, world, m (for position-controlled axes).
        rotation: Reference orientation, world from frame (for position-
            controlled axes).
        feed: (6,) bool, local axes (vx, vy, vz, wx, wy, wz) that are
            velocity-fed instead of position-controlled.
        twist: (6,) velocity of the fed axes, frame's local axes, m/s and rad/s.
        feedforward: (6,) velocity of the reference along the position-
            controlled axes, local axes, m/s and rad/s: added to the position
            error as ``feedforward * dt / gain`` so that a moving reference is
            tracked without the lag v / K.
    """

    position: Vec
    rotation: NDArray[np.float64]
    feed: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(6, dtype=bool))
    twist: Vec = field(default_factory=lambda: np.zeros(6))
    feedforward: Vec = field(default_factory=lambda: np.zeros(6))

    @staticmethod
    def hold(position: Vec, rotation: NDArray[np.float64]) -> FrameCommand:
        """Return a command that holds a pose (every axis position-controlled)."""
        return FrameCommand(np.array(position, float), np.array(rotation, float))


class LocalFrameTask(mink.Task):
    """A frame task whose error is set per tick, axis by axis (see :class:`FrameCommand`).

    The error is the local twist towards the reference (linear first), as in
    mink's FrameTask near its target; the Jacobian is minus the frame's body
    Jacobian. Fed axes get ``twist * dt / gain``, so that the IK moves them at
    that velocity.

    Args:
        model: The robot's MjModel.
        kind: "site" or "body".
        name: Frame name.
        position_cost: mink cost of the linear axes, 1/m.
        orientation_cost: mink cost of the angular axes, 1/rad.
        gain: mink task gain in (0, 1].
    """

    k = 6

    def __init__(
        self,
        model: mujoco.MjModel,
        kind: str,
        name: str,
        position_cost: float,
        orientation_cost: float,
        gain: float,
    ):
        cost = np.array([position_cost] * 3 + [orientation_cost] * 3, dtype=float)
        super().__init__(cost=cost, gain=gain)
        self.kind = kind
        self.name = name
        if kind == "site":
            self.id = description.site_id(model, name)
        else:
            self.id = description.body_id(model, name)
        self._jw = np.zeros((6, model.nv))
        self._jac = np.zeros((6, model.nv))
        self._err = np.zeros(6)

    def pose(self, data: mujoco.MjData) -> tuple[Vec, NDArray[np.float64]]:
        """Return the frame's (position, rotation) in ``data``."""
        if self.kind == "site":
            return data.site_xpos[self.id], data.site_xmat[self.id].reshape(3, 3)
        return data.xpos[self.id], data.xmat[self.id].reshape(3, 3)

    def set_command(
        self, model: mujoco.MjModel, data: mujoco.MjData, cmd: FrameCommand, dt: float
    ) -> None:
        """Refresh the error and the Jacobian at the configuration in ``data``."""
        p, rot = self.pose(data)
        err = self._err
        err[:3] = rot.T @ (cmd.position - p)
        err[3:] = rotation_log(rot.T @ cmd.rotation)
        if cmd.feedforward.any():
            err += cmd.feedforward * dt / self.gain
        feed = cmd.feed
        if feed.any():
            err[feed] = cmd.twist[feed] * dt / self.gain
        # the IK solves J dq = -gain * e: with e the twist towards the reference,
        # J = -(body Jacobian)
        if self.kind == "site":
            mujoco.mj_jacSite(model, data, self._jw[:3], self._jw[3:], self.id)
        else:
            mujoco.mj_jacBody(model, data, self._jw[:3], self._jw[3:], self.id)
        np.matmul(rot.T, self._jw[:3], out=self._jac[:3])
        np.matmul(rot.T, self._jw[3:], out=self._jac[3:])
        np.negative(self._jac, out=self._jac)

    def compute_error(self, configuration: mink.Configuration) -> Vec:
        """Return the error set by :meth:`set_command`."""
        return self._err

    def compute_jacobian(self, configuration: mink.Configuration) -> NDArray[np.float64]:
        """Return the Jacobian set by :meth:`set_command`."""
        return self._jac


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


class WholeBodyIK:
    """The tasks and the joint command.

    Args:
        model: The robot's MjModel (robot alone, body 1 = the waist).
        config: The controller's configuration.
        dt: Control period, s.
        palm_site: Site of the working palm.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: ControllerConfig,
        dt: float,
        palm_site: str = names.R_PALM,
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
        self._init_direct_qp(model)
        # the waist's and torso's hold command, refilled every tick
        self._hold = FrameCommand.hold(np.zeros(3), np.eye(3))
        self._qpos_idx = np.asarray(jidx.qpos)
        self._dof_idx = np.asarray(jidx.dof)
        self._lo = model.jnt_range[[model.dof_jntid[d] for d in self._dof_idx], 0].copy()
        self._hi = model.jnt_range[[model.dof_jntid[d] for d in self._dof_idx], 1].copy()
        self.posture_task.set_target(description.half_sitting_qpos(model))
        self._qpos = np.zeros(model.nq)
        self._own_started = False
        self.q_cmd = description.half_sitting_targets(model).copy()

    def _init_direct_qp(self, model: mujoco.MjModel) -> None:
        """Preallocate the stacked QP of :meth:`_solve_direct` (mink's, without its objects).

        The rows of the weighted Jacobian ``W`` follow ``self.tasks``; the
        posture task's weighted Jacobian (cost times the identity, free-joint
        columns zeroed) and the joint-limit matrix do not depend on the
        configuration and are built once.
        """
        nv = model.nv
        rows = [int(getattr(t, "k")) for t in self.tasks]  # noqa: B009
        self._rows = np.cumsum([0, *rows])
        self._w = np.zeros((int(self._rows[-1]), nv))
        self._we = np.zeros(int(self._rows[-1]))
        self._com_jac = np.zeros((3, nv))
        self._post_err = np.zeros(nv)
        post = self.posture_task
        post_jac = np.eye(nv)
        if post._v_ids is not None:
            post_jac[:, post._v_ids] = 0.0
        r0 = int(self._rows[len(self.tasks) - 1])
        self._w[r0:] = post.cost[:, None] * post_jac
        for t in self.tasks:
            if t.lm_damping != 0.0:
                raise ValueError("the direct IK QP assumes lm_damping = 0 for every task")
        lim = self.limits[0]
        proj = lim.projection_matrix
        assert proj is not None  # the robot has limited joints
        self._lim = lim
        self._lim_g = np.vstack([proj, -proj])
        self._lim_lo = np.full(self._lim_g.shape[0], -1e30)
        self._lim_sense = np.zeros(self._lim_g.shape[0], dtype=np.intc)
        self._dq_max = np.empty(nv)
        self._dq_min = np.empty(nv)

    def _solve_direct(self) -> Vec | None:
        """Solve mink's IK QP with one daqp call; return v (rad/s) or None.

        Same problem, same arithmetic and same daqp arguments as
        ``mink.solve_ik(..., "daqp")`` through qpsolvers: ``W`` stacks
        ``cost * J`` of every task, ``e`` stacks ``cost * (-gain * error)``,
        ``H = W^T W + damping I``, ``c = -e W``, and the configuration limit
        ``[P; -P] dq <= gain [q_max - q; q - q_min]``; only the per-task
        objects and the Problem/Solution wrappers are gone.
        """
        m, d = self.model, self.data
        w, we, rows = self._w, self._we, self._rows
        for i, task in enumerate(self.tasks[:-1]):
            r0, r1 = int(rows[i]), int(rows[i + 1])
            if task is self.com_task:
                mujoco.mj_jacSubtreeCom(m, d, self._com_jac, 1)
                err = d.subtree_com[1] - task.target_com
                jac = self._com_jac
            else:
                assert isinstance(task, LocalFrameTask)
                err, jac = task._err, task._jac
            we[r0:r1] = task.cost * (-task.gain * err)
            np.multiply(task.cost[:, None], jac, out=w[r0:r1])
        post = self.posture_task
        r0 = int(rows[-2])
        mujoco.mj_differentiatePos(m, self._post_err, 1.0, post.target_q, d.qpos)
        if post._v_ids is not None:
            self._post_err[post._v_ids] = 0.0
        we[r0:] = post.cost * (-post.gain * self._post_err)
        h_mat = w.T @ w
        c = -(we @ w)
        h_mat.flat[:: m.nv + 1] += self.config.ik.damping + 0.0
        lim = self._lim
        mujoco.mj_differentiatePos(m, self._dq_max, 1.0, d.qpos, lim.upper)
        mujoco.mj_differentiatePos(m, self._dq_min, 1.0, lim.lower, d.qpos)
        h = np.hstack([lim.gain * self._dq_max[lim.indices], lim.gain * self._dq_min[lim.indices]])
        x, _, exitflag, _ = daqp.solve(
            h_mat, c, self._lim_g, h, self._lim_lo, self._lim_sense, primal_start=None
        )
        if exitflag <= 0:
            return None
        v: Vec = x / self.dt
        return v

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
        self.configuration.update(self._qpos)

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
        m, d, dt = self.model, self.data, self.dt
        # the IK moves the CoM by gain * (target - com): a target shifted by
        # v dt / gain adds the feed-forward v dt
        self.com_task.set_target(com_target + com_velocity * (dt / self.com_task.gain))
        for site, task in self.feet.items():
            task.set_command(m, d, feet[site], dt)
        hold = self._hold
        hold.position[:] = d.xpos[self.waist.id]
        hold.rotation[:] = waist_rotation
        self.waist.set_command(m, d, hold, dt)
        hold.position[:] = d.xpos[self.torso.id]
        hold.rotation[:] = waist_rotation if torso_rotation is None else torso_rotation
        self.torso.set_command(m, d, hold, dt)
        self.palm.set_command(m, d, palm, dt)
        if self.config.ik.solver == "daqp":
            v_direct = self._solve_direct()
        else:
            try:
                v_direct = mink.solve_ik(
                    self.configuration,
                    self.tasks,
                    dt,
                    self.config.ik.solver,
                    damping=self.config.ik.damping,
                    limits=self.limits,
                )
            except mink.NoSolutionFound:
                v_direct = None
        if v_direct is None:
            msg = str(mink.NoSolutionFound(self.config.ik.solver))
            return IkResult(self.q_cmd.copy(), False, (time.perf_counter() - t0) * 1e6, msg)
        v = v_direct
        dq = v[self._dof_idx] * dt
        if not np.isfinite(dq).all():
            return IkResult(
                self.q_cmd.copy(), False, (time.perf_counter() - t0) * 1e6, "non-finite IK"
            )
        step_max = self.config.ik.max_joint_speed * dt
        np.clip(dq, -step_max, step_max, out=dq)
        if not self.config.ik.closed_loop:
            # open loop: the IK's own configuration, base included, is the command
            v[self._dof_idx] = dq / dt
            mujoco.mj_integratePos(m, self._qpos, v, dt)
            q = np.clip(self._qpos[self._qpos_idx], self._lo, self._hi)
            self._qpos[self._qpos_idx] = q
            self.q_cmd = q
            return IkResult(q.copy(), True, (time.perf_counter() - t0) * 1e6)
        q = self.q_cmd + dq
        defl = self.config.ik.max_deflection
        q = np.clip(q, q_measured - defl, q_measured + defl)
        q = np.clip(q, self._lo, self._hi)
        self.q_cmd = q
        return IkResult(q.copy(), True, (time.perf_counter() - t0) * 1e6)
