"""Whole-body differential IK (mink) closed on the observed robot.

Tasks: both soles, the CoM, the waist's and the torso's orientations, each
working palm, the posture (half-sitting); one QP a tick
(:mod:`balance_sim.control.ik`).

The closed loop. A position-controlled robot sags under load: the servo needs
an error ``q_cmd - q`` to produce torque, so the real body is not where an IK
that integrates its own configuration believes it is. Here the IK's
configuration is, every tick, the *observed* robot (base pose from the
observer, joints from the encoders), and its displacement is integrated into
the joint *command*:

    configuration <- observed (base, q);   dq = IK(configuration, tasks)
    q_cmd <- q_cmd + dq   (joints; |dq| <= max_joint_speed dt,
                           |q_cmd - q| <= max_deflection, q_cmd in range).

The fixed point has dq = 0, i.e. every task met by the real robot, with
whatever servo deflection ``q_cmd - q`` the loads need: each position task is
an integral loop on the real error (rate = the task's stiffness), so the real
CoM converges to its target. An admittance axis must not be an integral loop
on position (the palm pressed on the wall cannot reach a target inside it):
those axes are velocity-fed (:mod:`balance_sim.control.tasks.local_frame`),
and the force then follows the servo stiffness, a first-order loop. The same
holds for the soles' vertical velocities of foot force difference control.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.control.config import ControllerConfig, task_gain
from balance_sim.control.finite import all_finite
from balance_sim.control.ik import IkBuilder, IkProblem, solve_ik
from balance_sim.control.tasks.local_frame import FrameCommand, LocalFrameTask
from balance_sim.jit import kernel
from balance_sim.robot import mjcf
from balance_sim.robot.description import PALMS, SOLES, RobotDescription

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class IkResult:
    """One IK tick.

    Attributes:
        q_target: Joint command, rad, JOINTS order.
        ok: False when the solver found no solution or it is not finite (the
            command is then held).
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
        robot: The robot's description (its names).
        config: The controller's configuration.
        dt: Control period, s.
        palm_sites: Logical sites of the working palms, one frame task each (an
            arm without one is a free arm).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        robot: RobotDescription,
        config: ControllerConfig,
        dt: float,
        palm_sites: Sequence[str],
    ):
        self.model = model
        self.config = config
        self.dt = float(dt)
        self.configuration = mink.Configuration(model)
        self.data = self.configuration.data
        c = config
        self.com_task = mink.ComTask(cost=c.com.weight, gain=task_gain(c.com.ik_rate, dt))
        posture_cost = np.full(model.nv, c.posture.weight)
        jidx = mjcf.joint_index(model, robot)
        for free_palm in (p for p in PALMS if p not in palm_sites):
            for j in robot.arms[free_palm]:
                posture_cost[jidx.dof[robot.joints.index(j)]] = c.posture.free_arm_weight
        # (a gain of 0 is not allowed by mink: 1e-6 removes nothing in a run)
        self.posture_task = mink.PostureTask(
            model, cost=posture_cost, gain=max(1e-6, task_gain(c.posture.stiffness, dt))
        )
        self.posture_task.set_target(mjcf.standing_qpos(model, robot))
        feet_gain = task_gain(c.feet.stiffness, dt)
        self.feet = {
            s: LocalFrameTask(
                model,
                "site",
                robot.site(s),
                c.feet.position_weight,
                c.feet.orientation_weight,
                feet_gain,
            )
            for s in SOLES
        }
        waist_gain = max(1e-6, task_gain(c.waist.stiffness, dt))
        self.waist = LocalFrameTask(model, "body", robot.base_body, 0.0, c.waist.weight, waist_gain)
        self.torso = LocalFrameTask(
            model, "body", robot.torso_body, 0.0, c.waist.torso_weight, waist_gain
        )
        self.palms = {
            site: LocalFrameTask(
                model,
                "site",
                robot.site(site),
                c.hand.position_weight,
                c.hand.orientation_weight,
                task_gain(c.hand.stiffness, dt),
            )
            for site in palm_sites
        }
        self.palm = next(iter(self.palms.values()))  # the first hand's
        frames = [*self.feet.values(), self.waist, self.torso, *self.palms.values()]
        self.tasks: list[mink.Task] = [*frames, self.com_task, self.posture_task]
        self._holds = {
            t.name: FrameCommand.hold(np.zeros(3), np.eye(3)) for t in (self.waist, self.torso)
        }
        self.limit = mink.ConfigurationLimit(model)
        self.builder = IkBuilder(
            model, frames, self.com_task, self.posture_task, self.limit, c.ik.damping
        )
        self._qpos_idx = np.asarray(jidx.qpos)
        self._dof_idx = np.asarray(jidx.dof, dtype=np.int64)
        jnt = model.dof_jntid[self._dof_idx]
        self._lo, self._hi = model.jnt_range[jnt, 0].copy(), model.jnt_range[jnt, 1].copy()
        self._qpos = np.zeros(model.nq)
        self._own_started = False
        self.q_cmd = mjcf.standing_targets(model, robot).copy()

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

    def build(
        self,
        com_target: Vec,
        com_velocity: Vec,
        feet: dict[str, FrameCommand],
        waist_rotation: NDArray[np.float64],
        palms: Mapping[str, FrameCommand],
        torso_rotation: NDArray[np.float64] | None = None,
    ) -> IkProblem:
        """Set every task's command and return the IK problem at the loaded configuration.

        Args:
            com_target: CoM target, world, m.
            com_velocity: Velocity of the CoM target, m/s: fed forward (the
                target shifted by ``v dt / gain``), so that a ramping target
                is tracked without the lag v / K of the integral loop.
            feet: Command of each sole site.
            waist_rotation: Target orientation of the waist (its position free).
            palms: Command of each palm site.
            torso_rotation: Target orientation of the torso (the waist's if None).
        """
        dt, d = self.dt, self.data
        self.com_task.target_com = com_target + com_velocity * (dt / self.com_task.gain)
        for site, task in self.feet.items():
            task.set_command(feet[site], dt)
        torso = waist_rotation if torso_rotation is None else torso_rotation
        for task, rot in ((self.waist, waist_rotation), (self.torso, torso)):
            hold = self._holds[task.name]  # its position is free (cost 0)
            hold.position[:] = d.xpos[task.id]
            hold.rotation[:] = rot
            task.set_command(hold, dt)
        for site, task in self.palms.items():
            task.set_command(palms[site], dt)
        return self.builder.build(self.configuration)

    def step(
        self,
        q_measured: Vec,
        com_target: Vec,
        com_velocity: Vec,
        feet: dict[str, FrameCommand],
        waist_rotation: NDArray[np.float64],
        palms: Mapping[str, FrameCommand],
        torso_rotation: NDArray[np.float64] | None = None,
    ) -> IkResult:
        """Solve one tick at the loaded configuration (call :meth:`load` first).

        Args:
            q_measured: Encoders, rad (to bound the command's deflection).
            com_target: See :meth:`build`; so are the other arguments.
            com_velocity: See :meth:`build`.
            feet: See :meth:`build`.
            waist_rotation: See :meth:`build`.
            palms: See :meth:`build`.
            torso_rotation: See :meth:`build`.

        Returns:
            The new joint command (held when the solver fails).
        """
        t0 = time.perf_counter()
        ik = self.config.ik
        problem = self.build(com_target, com_velocity, feet, waist_rotation, palms, torso_rotation)
        x = solve_ik(problem, ik.solver)
        if x is None:
            message = f"{ik.solver} found no solution"
            return IkResult(self.q_cmd.copy(), False, (time.perf_counter() - t0) * 1e6, message)
        step_max = ik.max_joint_speed * self.dt
        q = np.empty(len(self.q_cmd))
        if ik.closed_loop:
            ok = bound_command(
                x, self._dof_idx, step_max, self.q_cmd, q_measured, ik.max_deflection,
                self._lo, self._hi, q,
            )  # fmt: skip
        else:  # the IK's own configuration, base included, is the command
            ok = all_finite(x)
            if ok:
                x[self._dof_idx] = np.minimum(np.maximum(x[self._dof_idx], -step_max), step_max)
                mujoco.mj_integratePos(self.model, self._qpos, x, 1.0)
                q = np.minimum(np.maximum(self._qpos[self._qpos_idx], self._lo), self._hi)
                self._qpos[self._qpos_idx] = q
        if not ok:
            return IkResult(
                self.q_cmd.copy(), False, (time.perf_counter() - t0) * 1e6, "non-finite IK"
            )
        self.q_cmd = q
        return IkResult(q.copy(), True, (time.perf_counter() - t0) * 1e6)


@kernel
def bound_command(
    dq: Vec,
    dofs: NDArray[np.int64],
    step_max: float,
    q_cmd: Vec,
    q_measured: Vec,
    deflection: float,
    lo: Vec,
    hi: Vec,
    out: Vec,
) -> bool:
    """Write the closed loop's new joint command into ``out``; False if ``dq`` is not finite.

    ``q = q_cmd + clip(dq[dofs], +-step_max)``, clipped to ``deflection`` about
    the encoders, then to the joint range ``[lo, hi]`` (the range wins).
    ``out`` is not written when a ``dq`` is not finite.
    """
    for j in range(len(dofs)):
        if not math.isfinite(dq[dofs[j]]):
            return False
    for j in range(len(dofs)):
        step = min(max(dq[dofs[j]], -step_max), step_max)
        q = min(max(q_cmd[j] + step, q_measured[j] - deflection), q_measured[j] + deflection)
        out[j] = min(max(q, lo[j]), hi[j])
    return True
