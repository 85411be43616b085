"""The push-wall controller: its parts composed into one tick.

Every tick (``dt`` = the control period):

1. the sensor processing estimates the base orientation and removes the
   force sensors' link weight (:mod:`balance_sim.robot.sensing`); the
   observer turns the measurements into a robot state (with the soles' rate
   in place of a gyro found faulty);
2. the sensor monitor checks the readings (:mod:`balance_sim.control.sensor_monitor`);
3. each hand advances its own state machine and gives its normal-force
   target (:mod:`balance_sim.control.hand`; one hand per hand contact, each
   with its own profile, admittance and frame task: the hands touch the
   wall at different ticks, so they cannot share one phase clock);
4. the CoM strategy gives the CoM target and the soles' vertical split for
   those forces (:mod:`balance_sim.control.com_strategy`: the centroidal QP,
   or the fixed-CoM baseline), possibly lowering an infeasible force (with
   several hands pressing, their total along the ray of their targets:
   :class:`~balance_sim.control.contact_set.HandGroup`);
5. the QP's CoM drives the CoM task's second-order reference
   (:class:`~balance_sim.control.filters.ComReference`), which the IK
   aims at ``lead`` seconds ahead (:class:`~balance_sim.control.config.ComGains`);
   foot force difference control turns the split into the soles' vertical
   velocities (:mod:`balance_sim.control.foot_force`); each hand gives its
   palm's command;
6. the whole-body IK, run on the observed robot, integrates the joint
   command (:mod:`balance_sim.control.whole_body`).

A fault never gives a NaN target: a rejected state estimate or an IK
failure holds the last command (status ``sensor-fault``); an infeasible CoM
plan holds the last one (status ``infeasible``); a sensor at fault gives
status ``sensor-fault`` while balance goes on.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import mujoco
import numpy as np

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.control.com_strategy import ComPlan, ComStrategy
from balance_sim.control.contact_set import ContactSet, HandGroup
from balance_sim.control.filters import ComReference
from balance_sim.control.foot_force import FootForceDifference
from balance_sim.control.hand import Hand
from balance_sim.control.interface import ControllerStatus, ControlOutput, Telemetry
from balance_sim.control.schedule import MODE_CODES
from balance_sim.control.sensor_monitor import SensorMonitor
from balance_sim.control.sole_schedule import ScheduledSole
from balance_sim.control.spec import ControllerSpec, WipeSpec
from balance_sim.control.stance import stance_qpos
from balance_sim.control.tasks.local_frame import FrameCommand
from balance_sim.control.whole_body import WholeBodyIK
from balance_sim.robot import mjcf
from balance_sim.robot.description import SOLES
from balance_sim.robot.measurements import Measurements
from balance_sim.robot.observer import GroundTruthSource, make_observer
from balance_sim.robot.pinocchio_model import RobotModel
from balance_sim.robot.pose import rot_z, yaw_of
from balance_sim.robot.sensing import SensorProcessing
from balance_sim.robot.state import RobotState

#: Time constant of the reached normal force's filter (telemetry ``force_reached_N``), s.
FORCE_REACHED_TIME = 0.5


_RIGHT, _LEFT = SOLES
#: A contact's mode in the QP, as the telemetry's ``ctl/<contact>/qp_mode`` numbers it.
_QP_MODE_CODES = {ContactMode.FIXED: 0.0, ContactMode.PRESCRIBED: 1.0, ContactMode.SLIDING: 2.0}


class PushWallController:
    """The soles on the floor, one palm or more on the wall, the CoM placed by a strategy.

    Args:
        spec: What the controller is built from.
        strategy: Where the CoM goes (see :mod:`balance_sim.control.com_strategy`).
        model: The robot's MjModel (the robot alone).
        ground_truth: The plant's ground truth, for the "ground-truth"
            observer only.

    Raises:
        InputError: a ``feet_width`` the legs cannot reach.
    """

    def __init__(
        self,
        spec: ControllerSpec,
        strategy: ComStrategy,
        model: mujoco.MjModel,
        *,
        ground_truth: Callable[[], GroundTruthSource] | None = None,
    ):
        self.spec = spec
        self.config = spec.config
        self.dt = spec.control_period
        self.model = model
        robot = spec.robot
        self.mass = mjcf.robot_mass(model, robot)
        self.gravity = float(np.linalg.norm(model.opt.gravity))
        self.robot = RobotModel.of(robot)
        self.observer = make_observer(spec.observer, self.robot, ground_truth=ground_truth)
        feet = {s: spec.contact_on(s) for s in SOLES}
        sole_sizes = {s: (c.half_length, c.half_width) for s, c in feet.items()}
        self.sensing = SensorProcessing.of(
            spec.sensors, self.robot, model, robot, sole_sizes, spec.floor_slope_deg
        )
        self.strategy = strategy
        self.contacts = ContactSet(feet, {h.site: h.contact for h in spec.hands})
        # the soles with a schedule (foot shuffling): their QP load and target each tick
        sticking = (spec.wipe or WipeSpec()).min_speed
        self.soles = {
            site: ScheduledSole(c.schedule, self.mass * self.gravity, sticking)
            for site, c in feet.items()
            if c.phase
        }
        self._planned_fz = {site: math.nan for site in SOLES}
        self._feet_start: dict[str, np.ndarray] = {}
        self.hands = [Hand(spec, h, self.contacts) for h in spec.hands]
        self.hand = self.hands[0]  # the first hand: the telemetry's hand_force_*
        sites = [h.site for h in self.hands]
        self.monitor = SensorMonitor(
            self.robot, sites, self.dt, self.mass, self.gravity, spec.force.contact_threshold
        )
        self.ik = WholeBodyIK(model, robot, self.config, self.dt, sites)
        # the initial joint command and the posture target: the standing
        # keyframe, or it with the feet apart (the plant starts there too)
        self._initial_q = mjcf.standing_targets(model, robot)
        if spec.feet_width is not None or spec.floor_slope_deg != 0.0:
            qpos = stance_qpos(model, robot, spec.feet_width, spec.floor_slope_deg)
            self._initial_q = qpos[mjcf.joint_index(model, robot).qpos]
            self.ik.posture_task.set_target(qpos)
        ff = self.config.foot_force
        self.foot_force = FootForceDifference(
            ff.admittance, ff.damping, ff.max_offset, ff.max_speed
        )
        com = self.config.com
        self.com_reference = ComReference(
            com.stiffness, com.damping_ratio, com.max_speed, com.feed_time, self.dt
        )
        self._last_q = self._initial_q.copy()
        self._t0 = 0.0
        self._com_z = 0.0
        self._feet_cmds: dict[str, FrameCommand] = {}
        self._waist_rot = np.eye(3)
        self._torso_rot = np.eye(3)
        self._applied = {site: 0.0 for site in sites}
        self._f_reached = 0.0
        self._holding = False

    def reset(self, measurements: Measurements) -> None:
        """Initialise from the first measurements (the robot standing still)."""
        measurements = self.sensing.reset(measurements)
        state = self.observer.reset(measurements)
        self._t0 = float(measurements.t)
        com0 = np.array(state.com, dtype=float)
        self._com_z = com0[2]
        self.com_reference.reset(com0[:2])
        # the soles hold their poses; foot force difference control sets
        # their vertical velocity each tick
        self._feet_cmds = {}
        for site in self.contacts.feet_specs:
            frame = state.frames[site]
            cmd = FrameCommand.hold(np.array(frame.position), np.array(frame.rotation))
            cmd.feed[2] = True
            self._feet_cmds[site] = cmd
        self._feet_start = {site: cmd.position.copy() for site, cmd in self._feet_cmds.items()}
        for sole in self.soles.values():
            sole.reset()
        self._planned_fz = {site: math.nan for site in SOLES}
        self.contacts.sole_loads = {}
        self._waist_rot = rot_z(yaw_of(state.base_rotation))
        # the torso keeps its lean relative to the waist (the standing key's)
        self.ik.load(state.qpos())
        torso_rot = self.ik.frame_pose(self.ik.torso)[1]
        self._torso_rot = self._waist_rot @ (state.base_rotation.T @ torso_rot)
        for hand in self.hands:
            hand.reset(state)
        self.contacts.reset(state)
        self.monitor.reset()
        world = self.monitor.world_forces(measurements, state)
        total = sum(self._sole_fz(world, s) for s in self.contacts.feet_specs)
        self._applied = {h.site: 0.0 for h in self.hands}
        self._f_reached = 0.0
        self._holding = False
        self.foot_force.reset()
        # the servos start at the initial stance (the plant's reset sets ctrl so)
        self._last_q = self._initial_q.copy()
        self.ik.reset(self._last_q)
        self.strategy.reset(state, {s: 0.5 * total for s in self.contacts.feet_specs})

    def warm_up(self, measurements: Measurements) -> None:
        """Run one tick on the first measurements, then :meth:`reset` again.

        The tick's numba kernels load from their disk cache at their first
        call (push_wall: its first tick took 116 ms, against a 5 ms period);
        this dry run takes that before the loop. :meth:`reset` starts every
        part afresh, so the run that follows is the same bit for bit
        (tests/control/test_controllers.py).
        """
        self.step(measurements, float(measurements.t))
        self.reset(measurements)

    def _load_soles(self, t: float, tel: Telemetry) -> None:
        """Set each scheduled sole's QP load and task target for time ``t`` (s).

        A sliding sole is no anchor of the observer (it is anchored again,
        where the estimate puts it, when it stops).
        """
        if not self.soles:
            return
        loads = {site: sole.load(t, self._planned_fz[site]) for site, sole in self.soles.items()}
        self.contacts.sole_loads = loads
        sliding = [site for site, load in loads.items() if load.mode is ContactMode.SLIDING]
        set_sliding = getattr(self.observer, "set_sliding", None)
        if set_sliding is not None:
            set_sliding(sliding)
        self.sensing.set_sliding(sliding)  # from the next tick's readings on
        for site, sole in self.soles.items():
            offset, velocity = sole.offset(t)
            cmd = self._feet_cmds[site]
            cmd.position[:2] = self._feet_start[site][:2] + offset[:2]
            cmd.feedforward[:2] = (cmd.rotation.T @ velocity)[:2]
            name = self.contacts.feet_specs[site].name
            load = loads[site]
            tel.scalars[f"{name}/mode"] = float(MODE_CODES[sole.mode_at(t)])
            tel.scalars[f"{name}/qp_mode"] = float(_QP_MODE_CODES[load.mode])
            tel.scalars[f"{name}/path_x"] = float(cmd.position[0])
            tel.scalars[f"{name}/path_y"] = float(cmd.position[1])
            tel.scalars[f"{name}/fz_given"] = (
                math.nan if load.normal_force is None else float(load.normal_force)
            )

    @staticmethod
    def _sole_fz(world: dict[str, np.ndarray], site: str) -> float:
        f = world.get(site)
        return float(f[2]) if f is not None else 0.0

    def _hold(self, tel: Telemetry, why: str) -> ControlOutput:
        """Hold the last command; log the fault when it starts."""
        if not self._holding:
            tel.events.append(f"{why}; joint command held")
            self._holding = True
        return ControlOutput(self._last_q.copy(), ControllerStatus.SENSOR_FAULT, tel)

    def step(self, measurements: Measurements, t: float) -> ControlOutput:
        """Compute the joint targets for the next control period."""
        t_start = time.perf_counter()
        tel = Telemetry()
        measurements = self.sensing.process(self.monitor.substitute_gyro(measurements))
        try:
            state = self.observer.update(measurements)
        except (ValueError, ArithmeticError) as exc:  # a broken estimate
            return self._hold(tel, f"observer failed ({exc})")
        if not state.is_finite():
            return self._hold(tel, "state estimate not finite")
        if self._holding:
            tel.events.append("state estimate valid again")
            self._holding = False
        tr = t - self._t0
        rates_of = getattr(self.observer, "sole_rates", None)
        hand = self.hand
        phases = {h.site: h.state for h in self.hands}
        verdict = self.monitor.check(
            measurements, state, rates_of() if rates_of else None, tr, phases, self._applied
        )
        tel.events.extend(verdict.events)
        wanted = {h.site: h.update(tr, state, verdict, tel.events) for h in self.hands}
        self._load_soles(tr, tel)
        plan = self._plan(state, wanted, tel)
        self._planned_fz = {site: plan.sole_forces.get(site, math.nan) for site in SOLES}
        applied = self._applied
        status = plan.status
        f_des = applied[hand.site]
        f_n = verdict.palm_force
        if math.isfinite(f_n):
            self._f_reached += self.dt / (FORCE_REACHED_TIME + self.dt) * (f_n - self._f_reached)
        if not verdict.trusted and status is ControllerStatus.OK:
            status = ControllerStatus.SENSOR_FAULT
        com_x, com_y = self.com_reference.update(plan.com).tolist()
        com_target = np.array([com_x, com_y, self._com_z])
        com_velocity = np.array([*self.com_reference.velocity.tolist(), 0.0])
        ik_com = com_target + self.config.com.lead * com_velocity  # the body's delay made up
        f_l, f_r = verdict.sole_fz[_LEFT], verdict.sole_fz[_RIGHT]
        held = not verdict.feet_trusted  # a faulty foot sensor: the law holds its offset
        des_l, des_r = plan.sole_forces[_LEFT], plan.sole_forces[_RIGHT]
        unloading = any(
            load.mode is not ContactMode.FIXED for load in self.contacts.sole_loads.values()
        )
        z_dot = self.foot_force.update(
            math.nan if held else f_l,
            math.nan if held else f_r,
            des_l,
            des_r,
            self.dt,
            leak=not unloading,
        )
        for site, cmd in self._feet_cmds.items():
            cmd.twist[2] = -z_dot if site == _LEFT else z_dot
        palm_cmds = {h.site: h.command(state, tr, applied[h.site], verdict) for h in self.hands}
        self.ik.load(state.qpos())
        res = self.ik.step(
            state.q,
            ik_com,
            com_velocity,
            self._feet_cmds,
            self._waist_rot,
            palm_cmds,
            self._torso_rot,
        )
        if res.ok:
            self._last_q = res.q_target
        else:
            tel.events.append(f"IK failed ({res.message}); command held")
            status = ControllerStatus.SENSOR_FAULT
        tel.phase = hand.state.value
        tel.com_target = com_target
        tel.com_estimate = np.array(state.com)
        tel.hand_force_target = f_des
        tel.hand_force_measured = f_n
        tel.hands = {h.name: (applied[h.site], verdict.palms[h.site].force) for h in self.hands}
        tel.wrench_targets = dict(plan.wrenches)
        tel.support_area = plan.support
        tel.ik_time_us = res.time_us
        tel.scalars.update(
            {
                "com_raw_x": float(plan.com[0]),
                "com_raw_y": float(plan.com[1]),
                "foot_offset_z": self.foot_force.z,
                "left_sole_fz_target": des_l,
                "right_sole_fz_target": des_r,
                "left_sole_fz": f_l,
                "right_sole_fz": f_r,
                "force_reached_N": self._f_reached,
                # the observer's up direction in the base's axes (R^T e_z): its tilt
                "base_up_x": float(state.base_rotation[2, 0]),
                "base_up_y": float(state.base_rotation[2, 1]),
                "base_up_z": float(state.base_rotation[2, 2]),
                **verdict.scalars,
                "tick_us": (time.perf_counter() - t_start) * 1e6,
            }
        )
        for other in self.hands[1:]:  # the other hands' wiping figures, under their names
            named = other.scalars(tr, verdict)
            tel.scalars.update({f"{other.name}/{k}": v for k, v in named.items()})
        if any(h.path is not None or h.schedule is not None for h in self.hands):
            tel.scalars.update(hand.scalars(tr, verdict))
            area = plan.support
            width = float(np.ptp(area[:, 1])) if area is not None and len(area) else math.nan
            tel.scalars["csa_width_y"] = width
        return ControlOutput(self._last_q.copy(), status, tel)

    def _plan(self, state: RobotState, wanted: dict[str, float], tel: Telemetry) -> ComPlan:
        """Return the strategy's plan for the hands' desired forces (N, by palm site).

        Sets ``self._applied``: each hand's force planned for, N (its desired
        one, or its share of the total the strategy fell back to).
        """
        if len(self.hands) == 1:
            hand = self.hand
            plan = self.strategy.plan(
                state, self.contacts, lambda f: hand.contact(state, f), wanted[hand.site], tel
            )
            self._applied = {hand.site: plan.hand_force}
            return plan
        pressing = [h for h in self.hands if wanted[h.site] > 0.0]
        total = float(sum(wanted[h.site] for h in pressing))

        def palms(f: float) -> Contact | HandGroup:
            if len(pressing) == 1:
                return pressing[0].contact(state, f)
            group = HandGroup(tuple(h.contact(state, wanted[h.site]) for h in pressing))
            return group if f == group.total else group.with_normal_force(f)

        plan = self.strategy.plan(state, self.contacts, palms, total, tel)
        scale = 1.0 if plan.hand_force >= total or total <= 0.0 else plan.hand_force / total
        self._applied = {h.site: wanted[h.site] * scale for h in self.hands}
        return plan
