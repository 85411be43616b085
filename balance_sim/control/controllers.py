"""The push-wall controllers: the paper's centroidal-QP controller and the fixed-CoM baseline.

Both share everything but the CoM target and the feet split:

- every tick the observer turns the measurements into a robot state;
- the state machine (reach, approach, push, release, rest) and the force
  profile give the palm's desired normal force;
- the CoM target and the desired vertical force of each sole come from the
  centroidal QP (:class:`CentroidalQPController`) or are held (the initial
  CoM, an even split: :class:`FixedComController`);
- the CoM target is smoothed (slew-rate limit, then a first-order filter);
- foot force difference control turns the feet split into vertical offsets
  of the soles, the palm admittance turns the force error into the palm's
  velocity along the wall normal;
- the whole-body IK, run on the observed robot, integrates the joint command;
- in a wiping scenario (``[wipe]``), during the state ``slide`` the palm
  tracks the wiping path in the wall plane (position-controlled with the
  path's velocity fed forward) while the admittance (``admittance_wipe``)
  keeps the normal force, and the palm's contact is sliding, its friction
  against the path's planned velocity (:mod:`balance_sim.control.sliding`).

A fault never gives a NaN target:

- a hand force target that the robot cannot balance (the feet's friction,
  their CoP, the reachable CoM ``com_reach``) falls back to the largest force
  it can (:mod:`balance_sim.control.force_limit`: bisection once, then
  tracked), logged when it starts and ends, status ``infeasible``, the limit
  in the telemetry (``force_limit_N``); a QP still infeasible holds the last
  valid CoM target and feet split;
- a palm sensor that reads NaN, repeats itself bit for bit while pressing or
  disagrees with the feet's horizontal forces
  (:mod:`balance_sim.control.sensor_check`) latches a hand-sensor fault
  (status ``sensor-fault``, an event naming the sensor): the force target is
  frozen and ramped to 0, the admittance runs on the force the feet balance,
  and the palm is released;
- a rejected state estimate or an IK failure holds the last command (status
  ``sensor-fault``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.centroidal import CentroidalQP, QPStatus
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.support_area import SupportArea, support_area
from balance_sim.balance.wrench import Wrench
from balance_sim.control.admittance import SurfaceAdmittance
from balance_sim.control.config import ControllerConfig
from balance_sim.control.finite import all_finite
from balance_sim.control.foot_force import FootForceDifference
from balance_sim.control.force_limit import ForceLimit
from balance_sim.control.interface import ControllerStatus, ControlOutput, Telemetry
from balance_sim.control.references import ForceReference
from balance_sim.control.sensor_check import (
    GYRO_GAP_RAD_S,
    WEIGHT_GAP_N,
    ConsistencyCheck,
    StuckDetector,
    feet_normal_force_xy,
    gyro_gap,
    kinematic_gyro,
    weight_gap,
)
from balance_sim.control.sliding import FrictionEstimator
from balance_sim.control.sliding import palm_contact as sliding_palm_contact
from balance_sim.control.stance import stance_qpos
from balance_sim.control.state_machine import HandStateMachine, State
from balance_sim.control.whole_body import FrameCommand, WholeBodyIK, rotation_log
from balance_sim.control.wipe_path import PathSample, WipePath
from balance_sim.exceptions import AssumptionError, InputError
from balance_sim.robot import description, names
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.observer import GroundTruthSource, imu_in_base, make_observer
from balance_sim.robot.pinocchio_model import RobotModel
from balance_sim.robot.pose import rot_z, yaw_of
from balance_sim.robot.state import RobotState
from balance_sim.scenario import ContactSpec, Scenario

Vec = NDArray[np.float64]

#: Palm orientation on a wall whose normal into the robot is -x: palm z (normal
#: into the robot) = -x, palm x (the hand's length) = up, y = z x x = +y.
WALL_PALM_ROTATION = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])

_FOOT_SENSOR = {names.R_SOLE: names.RIGHT_FOOT_SENSOR, names.L_SOLE: names.LEFT_FOOT_SENSOR}
#: A sole contact is rebuilt when the observed sole moved by more than this
#: (m, rad) since it was built: 0.1 mm moves the QP's CoM by less than 0.1 mm,
#: far below the CoM tracking error, and the estimate's jitter is smaller.
FOOT_MOVE_TOL = (1e-4, 1e-3)

_L_SENSOR, _R_SENSOR = _FOOT_SENSOR[names.L_SOLE], _FOOT_SENSOR[names.R_SOLE]

_HAND_SENSOR = {names.R_PALM: names.RIGHT_HAND_SENSOR, names.L_PALM: names.LEFT_HAND_SENSOR}
#: Each state's name, for the telemetry (an enum's .value is a Python-level property).
_PHASE_NAME = {state: state.value for state in State}
#: Each QP status's name, for the telemetry (as _PHASE_NAME).
_QP_STATUS_NAME = {status: status.value for status in QPStatus}
#: The pressing palm's velocity-fed axes (vx, vy, vz, wx, wy, wz): all but the yaw.
_FEED_BUT_YAW = np.array([True, True, True, True, True, False])

#: Smallest palm force, N, that enters the centroidal QP as a contact. Below
#: it (the first ticks of the preload's ramp) the palm moves the CoM target by
#: h F / (m g) < 0.3 mm, and a prescribed contact pressing with ~1e-5 N has
#: friction rows that all but meet at one point: the QP's polish on the
#: active set could not certify them, proxsuite's raw answer went through and
#: wipe's trajectory took one of two last-bit branches run to run (3 of 6
#: runs each, measured; 6 of 6 identical with this floor).
MIN_PALM_QP_FORCE_N = 0.1

#: The palm-feet consistency check (balance_sim.control.sensor_check) runs once
#: the force target has been steady (within STEADY_FORCE_TOL, N) for
#: STEADY_TIME (s): while the CoM starts or stops moving, the body's m a is a
#: true gap between the palm's and the feet's forces (push_wall, measured: the
#: gap's 0.2 s mean peaks at 3.8 N as the ramp down starts, close to the
#: check's 5 N; under 1.5 N in the hold). (The
#: 6.3 N "lag" of the feet during the 20 N/s ramps, once seen here, was the
#: control-rate force ripple aliased by instantaneous sensor samples; the
#: plant's tick-mean F/T readings remove it: see balance_sim.sim.plant.)
STEADY_FORCE_TOL = 0.5
STEADY_TIME = 1.0


def _min_jerk(s: float) -> float:
    s = min(1.0, max(0.0, s))
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


_EYE3 = np.eye(3)


def _rot_exp(w: Vec) -> NDArray[np.float64]:
    """Rodrigues' formula: the rotation of rotation vector w (rad)."""
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.eye(3)
    x, y, z = (w / angle).tolist()
    kx = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return _EYE3 + math.sin(angle) * kx + (1.0 - math.cos(angle)) * kx @ kx


@dataclass
class ComSmoother:
    """Slew-rate limit then first-order filter of the CoM reference (x, y).

    Attributes:
        max_speed: m/s.
        filter_time: s (0: no filter).
        dt: s.
        slewed: Output of the slew limiter, m.
        value: Output, m.
    """

    max_speed: float
    filter_time: float
    dt: float
    slewed: Vec
    value: Vec

    def reset(self, xy: Vec) -> None:
        """Start at xy."""
        self.slewed = np.array(xy, dtype=float)
        self.value = np.array(xy, dtype=float)

    def update(self, target: Vec) -> Vec:
        """Move towards target; return the smoothed value."""
        # two floats: plain arithmetic (numpy's dispatch would cost more than the math)
        sx, sy = float(self.slewed[0]), float(self.slewed[1])
        dx, dy = float(target[0]) - sx, float(target[1]) - sy
        norm = math.sqrt(dx * dx + dy * dy)
        limit = self.max_speed * self.dt
        if norm > limit:
            scale = limit / norm
            dx, dy = dx * scale, dy * scale
        sx, sy = sx + dx, sy + dy
        self.slewed = np.array([sx, sy])
        if self.filter_time > 0.0:
            a = self.dt / (self.filter_time + self.dt)
            vx, vy = float(self.value[0]), float(self.value[1])
            self.value = np.array([vx + a * (sx - vx), vy + a * (sy - vy)])
        else:
            self.value = self.slewed.copy()
        return self.value


def _same_objects(a: tuple[Contact, ...], b: list[Contact]) -> bool:
    """Tell whether a and b hold the very same objects, in the same order."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        if x is not y:
            return False
    return True


def _contact_spec(scenario: Scenario, site: str) -> ContactSpec:
    for c in scenario.contact:
        if c.site == site:
            return c
    raise InputError(
        f"the scenario has no contact on site '{site}'; the push-wall controller needs "
        "contacts on r_sole, l_sole and r_palm",
        field="contact",
    )


class PushWallController:
    """Shared machinery of both controllers (see the module docstring).

    Args:
        scenario: The validated scenario.
        config: Its validated ``[controller]`` table.
        ground_truth: The plant's ground truth, required by the
            "ground-truth" observer only.
    """

    kind = ""

    def __init__(
        self,
        scenario: Scenario,
        config: ControllerConfig,
        *,
        ground_truth: Callable[[], GroundTruthSource] | None = None,
    ):
        self.scenario = scenario
        self.config = config
        self.dt = scenario.control_period
        self.model = description.load_model(names.ROBOT_XML)
        self.mass = description.robot_mass(self.model)
        self.gravity = float(np.linalg.norm(self.model.opt.gravity))
        self.robot = RobotModel(names.ROBOT_XML)
        self.observer = make_observer(
            scenario.robot.observer, self.robot, ground_truth=ground_truth
        )
        self.feet_specs = {s: _contact_spec(scenario, s) for s in (names.R_SOLE, names.L_SOLE)}
        self.palm_site = names.R_PALM
        self.palm_spec = _contact_spec(scenario, self.palm_site)
        self._feet_items = tuple(self.feet_specs.items())
        self._site_of_contact = {spec.name: site for site, spec in self._feet_items}
        self._feet_sensors = tuple(_FOOT_SENSOR[s] for s in self.feet_specs)
        # the pushing palm's contact, validated once: every tick moves it to the
        # observed palm (Contact.moved checks only the pose and the force)
        spec = self.palm_spec
        self._palm_template = Contact(
            name=spec.name,
            position=np.zeros(3),
            rotation=np.eye(3),
            half_length=spec.half_length,
            half_width=spec.half_width,
            friction=spec.friction,
            mode=ContactMode.PRESCRIBED,
            normal_force=0.0,
        )
        self.ik = WholeBodyIK(self.model, config, self.dt, self.palm_site)
        self.reference = ForceReference(scenario.force)
        h = config.hand
        self.sm = HandStateMachine(
            reach_time=h.reach_time,
            contact_threshold=scenario.force.contact_threshold,
            release_time=h.standoff / h.approach_speed if h.standoff > 0 else 0.5,
            t_rest=self.reference.t_rest,
        )
        self.admittance = SurfaceAdmittance(
            normal_gain=h.admittance_push,
            tangential_gain=h.tangential_admittance,
            rotational_gain=h.rotational_admittance,
            max_speed=h.max_speed,
        )
        # wiping: the path (its time origin: the hold's start plus wipe.start),
        # the sliding state's window and the admittance with the wiping gain
        self.wipe = scenario.wipe
        self.path = WipePath.from_scenario(scenario)
        self.wipe_admittance = SurfaceAdmittance(
            normal_gain=h.admittance_wipe,
            tangential_gain=0.0,
            rotational_gain=h.rotational_admittance,
            max_speed=h.max_speed,
        )
        if self.path is not None:
            self.sm.slide_start = self.path.t_start
            self.sm.slide_end = self.path.t_end
        self.friction = FrictionEstimator(
            self.palm_spec.friction, self.wipe.estimate_time if self.wipe else 0.5
        )
        self._sample: PathSample | None = None
        self._qp_sample: PathSample | None = None
        # the initial joint command and the posture target: half-sitting, or
        # half-sitting with the feet apart (the plant starts there too)
        self._initial_q = description.half_sitting_targets(self.model)
        if scenario.stance.feet_width is not None:
            qpos = stance_qpos(self.model, scenario.stance.feet_width)
            self._initial_q = qpos[description.joint_index(self.model).qpos]
            self.ik.posture_task.set_target(qpos)
        ff = config.foot_force
        self.foot_force = FootForceDifference(
            ff.admittance, ff.damping, ff.max_offset, ff.max_speed
        )
        self.com_smoother = ComSmoother(
            config.com.max_speed, config.com.filter_time, self.dt, np.zeros(2), np.zeros(2)
        )
        sc = scenario.scene
        self.precontact_position = np.array(
            [sc.wall_distance - h.standoff, sc.palm_lateral, sc.palm_height]
        )
        self.palm_rotation = WALL_PALM_ROTATION.copy()
        self.wall_x = float(sc.wall_distance)
        self._preload = float(h.preload)
        self._t0 = 0.0
        self._floor_z = 0.0
        self._com0 = np.zeros(3)
        self._com_raw = np.zeros(2)
        self._feet_des = {names.L_SOLE: 0.0, names.R_SOLE: 0.0}
        self._wrench_targets: dict[str, Wrench] = {}
        self._anchors: dict[str, tuple[Vec, NDArray[np.float64]]] = {}
        self._foot_cache: dict[str, tuple[float, float, float, Contact]] = {}
        self._feet_cmds: dict[str, FrameCommand] = {}
        self._reach_log = np.zeros(3)
        self._in_sensor_fault = False
        self._bad_sensors: set[str] = set()
        # hand-sensor plausibility (see balance_sim.control.sensor_check) and the
        # latched hand fault: (time s, force target frozen N, reason)
        self.stuck = StuckDetector()
        self.consistency = ConsistencyCheck(self.dt)
        # the body's sensors (see balance_sim.control.sensor_check): the gyro
        # against the stance soles, the feet against the weight, stuck feet;
        # each latches a fault message (the gyro: replaced by the soles' rate;
        # the feet: foot force difference control holds its offset)
        self.gyro_check = ConsistencyCheck(self.dt, threshold=GYRO_GAP_RAD_S)
        self.weight_check = ConsistencyCheck(self.dt, threshold=WEIGHT_GAP_N)
        self.feet_stuck = {sensor: StuckDetector() for sensor in _FOOT_SENSOR.values()}
        self._imu_in_base = imu_in_base(self.robot)
        self._imu_b9 = tuple(self._imu_in_base.ravel().tolist())
        self._gyro_fault: str | None = None
        self._feet_fault: str | None = None
        self._gyro_gap = math.nan
        self._weight_gap = math.nan
        # the sensors whose world wrench the controller uses (soles, the palm)
        self._world_sensors = (
            *((site, _FOOT_SENSOR[site]) for site in (names.R_SOLE, names.L_SOLE)),
            (self.palm_site, _HAND_SENSOR[self.palm_site]),
        )
        self._world: dict[str, Vec] = {}
        # the same forces as plain floats (x, y, z), for the checks' arithmetic
        self._world_xyz: dict[str, tuple[float, float, float]] = {}
        self._contact_threshold = float(scenario.force.contact_threshold)
        self._hand_sensor = _HAND_SENSOR[self.palm_site]
        self._weight_sensors = (*_FOOT_SENSOR.values(), self._hand_sensor)
        self._hand_fault: tuple[float, float, str] | None = None
        self._f_applied = 0.0
        self._f_filtered = 0.0
        self._steady_value = 0.0
        self._steady_since = 0.0
        self._waist_rot = np.eye(3)
        self._torso_rot = np.eye(3)
        self._palm_start = (np.zeros(3), np.eye(3))
        self._palm_ref = (self.precontact_position.copy(), self.palm_rotation.copy())
        self._palm_positional = True
        self._last_q = description.half_sitting_targets(self.model)
        self._state: RobotState | None = None
        self._support: NDArray[np.float64] | None = None

    # ------------------------------------------------------------ lifecycle
    def reset(self, measurements: Measurements) -> None:
        """Initialise from the first measurements (the robot standing still)."""
        state = self.observer.reset(measurements)
        self._state = state
        self._t0 = float(measurements.t)
        self._com0 = np.array(state.com, dtype=float)
        self._com_raw = self._com0[:2].copy()
        self.com_smoother.reset(self._com0[:2])
        self._anchors = {
            s: (np.array(state.frames[s].position), np.array(state.frames[s].rotation))
            for s in self.feet_specs
        }
        self._floor_z = float(np.mean([p for p, _ in self._anchors.values()], axis=0)[2])
        self._waist_rot = rot_z(yaw_of(state.base_rotation))
        # the torso keeps its half-sitting lean (CHEST_P 8 deg) relative to the waist
        self.ik.load(state.qpos())
        torso_rot = self.ik.frame_pose(self.ik.torso)[1]
        self._torso_rot = self._waist_rot @ (state.base_rotation.T @ torso_rot)
        palm = state.frames[self.palm_site]
        self._palm_start = (np.array(palm.position), np.array(palm.rotation))
        self._palm_ref = (self._palm_start[0].copy(), self._palm_start[1].copy())
        self._palm_positional = True
        # reach: the rotation from the start to the wall's palm orientation (constant)
        self._reach_log = rotation_log(self._palm_start[1].T @ self.palm_rotation)
        # the soles hold their anchors; only their vertical velocity (foot force
        # difference control) changes from tick to tick (the IK reads the
        # commands at each step and keeps no reference to them)
        self._feet_cmds = {}
        for site, (pos, rot) in self._anchors.items():
            cmd = FrameCommand.hold(pos, rot)
            cmd.feed[2] = True
            self._feet_cmds[site] = cmd
        world = self._world_forces(measurements, state)
        total = sum(self._sole_force(world, s) for s in self.feet_specs)
        self._feet_des = {s: 0.5 * total for s in self.feet_specs}
        self._wrench_targets = {}
        self._foot_cache = {}
        self._in_sensor_fault = False
        self._bad_sensors = set()
        self.stuck.reset()
        self.consistency.reset()
        self._hand_fault = None
        self.gyro_check.reset()
        self.weight_check.reset()
        for det in self.feet_stuck.values():
            det.reset()
        self._gyro_fault = None
        self._feet_fault = None
        self._gyro_gap = math.nan
        self._weight_gap = math.nan
        self._f_applied = 0.0
        self._f_filtered = 0.0
        self._steady_value = 0.0
        self._steady_since = 0.0
        self.sm.reset(0.0)
        self.foot_force.reset()
        # The servos start at the initial stance (the plant's reset sets ctrl so).
        self._last_q = self._initial_q.copy()
        self.friction = FrictionEstimator(self.palm_spec.friction, self.friction.time_constant)
        self._sample = None
        self._qp_sample = None
        self.ik.reset(self._last_q)
        self._reset_strategy(state)

    def _reset_strategy(self, state: RobotState) -> None:
        """Hook for the variant's own state."""

    # ---------------------------------------------------------------- helpers
    @staticmethod
    def _sole_force(forces: Mapping[str, Vec], site: str) -> float:
        """Return the vertical force of the floor on a sole, N (0 without its sensor)."""
        f = forces.get(_FOOT_SENSOR[site])
        return float(f[2]) if f is not None else 0.0

    def _world_forces(self, measurements: Measurements, state: RobotState) -> dict[str, Vec]:
        """Return the soles' and the palm's contact forces in world axes, N.

        A sensor reports its wrench in its own frame; the controller turns it
        to world axes with the frame's *estimated* orientation, as a real
        robot must. The same forces as plain floats go to ``self._world_xyz``.
        """
        out: dict[str, Vec] = {}
        xyz: dict[str, tuple[float, float, float]] = {}
        local = measurements.wrenches
        frames = state.frames
        for site, sensor in self._world_sensors:
            w = local.get(sensor)
            frame = frames.get(site)
            if w is None or frame is None:
                continue
            f = out[sensor] = frame.rotation @ w.force
            x, y, z = f.tolist()
            xyz[sensor] = (x, y, z)
        self._world_xyz = xyz
        return out

    def _palm_wrench(self, measurements: Measurements) -> Wrench:
        w = measurements.wrenches.get(_HAND_SENSOR[self.palm_site])
        return w if w is not None else Wrench.zero()

    def foot_contacts(self, state: RobotState) -> list[Contact]:
        """Return the fixed sole contacts at the observed sole frames, on the floor.

        The soles are fixed contacts on the floor: their position (x, y) and
        heading come from the observed frames, their height is the floor's
        (the soles' mean height at reset) and their normal is vertical. The
        estimate's micrometres and tenths of a degree must not take the
        stance out of the paper's CSA assumptions (flat feet at one height).

        A sole that moved less than ``FOOT_MOVE_TOL`` since its contact was
        built keeps the same Contact object: the centroidal QP then reuses
        that contact's rows (and the validation is not paid again).
        """
        out = []
        cache = self._foot_cache
        frames = state.frames
        tol_p, tol_r = FOOT_MOVE_TOL
        for site, spec in self._feet_items:
            frame = frames[site]
            x, y, _ = frame.position.tolist()
            yaw = yaw_of(frame.rotation)
            cached = cache.get(site)
            if cached is not None:
                c_x, c_y, c_yaw, contact = cached
                # (z is the floor's: it does not move)
                if abs(x - c_x) < tol_p and abs(y - c_y) < tol_p and abs(yaw - c_yaw) < tol_r:
                    out.append(contact)
                    continue
            contact = Contact(
                name=spec.name,
                position=np.array([x, y, self._floor_z]),
                rotation=rot_z(yaw),
                half_length=spec.half_length,
                half_width=spec.half_width,
                friction=spec.friction,
                mode=ContactMode.FIXED,
                min_normal_force=spec.min_normal_force,
                max_normal_force=spec.max_normal_force,
            )
            cache[site] = (x, y, yaw, contact)
            out.append(contact)
        return out

    @property
    def qp_friction(self) -> float:
        """Kinetic friction of the sliding palm in the QP: configured or estimated."""
        if self.wipe is not None and self.wipe.friction_source == "estimated":
            return self.friction.value
        return float(self.palm_spec.friction)

    def palm_contact(self, state: RobotState, normal_force: float) -> Contact:
        """Return the palm contact at the observed palm, its normal force ``normal_force``.

        Prescribed (friction free in the cone) when pushing; sliding against
        the path's planned velocity while wiping (see
        :mod:`balance_sim.control.sliding`).
        """
        spec = self.palm_spec
        frame = state.frames[self.palm_site]
        sample = self._qp_sample
        if self.sm.state is State.SLIDE and sample is not None and self.wipe is not None:
            return sliding_palm_contact(
                spec.name,
                np.array(frame.position),
                np.array(frame.rotation),
                spec.half_length,
                spec.half_width,
                self.qp_friction if sample.sliding else float(spec.friction),
                normal_force,
                np.array([0.0, sample.velocity[0], sample.velocity[1]]),
                self.wipe.min_speed,
            )
        # the validated template moved to the observed palm (copies of the frame's arrays)
        return self._palm_template.moved(frame.position, frame.rotation, float(normal_force))

    def _com_and_split(
        self, state: RobotState, f_des: float, telemetry: Telemetry
    ) -> ControllerStatus:
        """Set ``self._com_raw`` and ``self._feet_des``; return the status (variant)."""
        raise NotImplementedError

    def _palm_command(
        self,
        state: RobotState,
        wrench: Wrench,
        f_des: float,
        s: float,
        hand_ok: bool | None = None,
    ) -> FrameCommand:
        """Return the palm's task command for the current state-machine state.

        Pressing on the wall (normal force above the contact threshold) the
        palm is velocity-fed by the admittance: the force closes the loop.
        Everywhere else it is position-controlled towards a reference that
        the state moves (interpolated in ``reach``, advancing towards the
        wall in ``approach`` and in light contact, backing off in
        ``release``), re-initialised at the observed palm whenever position
        control resumes, so it never winds up. A velocity-fed palm off the
        wall would be carried into it by the body's own motion (the CoM
        loop's lag is not seen by the IK): 70 N impacts, measured.

        ``hand_ok`` is whether ``wrench`` is finite, when the caller knows
        (None: checked here).
        """
        h = self.config.hand
        st = self.sm.state
        palm = state.frames[self.palm_site]
        if st is State.REACH:
            p0, r0 = self._palm_start
            a = _min_jerk(s / h.reach_time)
            pos = p0 + a * (self.precontact_position - p0)
            rot = r0 @ _rot_exp(a * self._reach_log)
            self._palm_ref = (pos, rot)
            self._palm_positional = True
            return FrameCommand.hold(pos, rot)
        _, rot = self._palm_ref
        if hand_ok is None:
            hand_ok = all_finite(wrench.force, wrench.torque)
        pressing = (
            hand_ok
            and st in (State.PUSH, State.SLIDE)
            and float(wrench.force[2]) >= self.sm.contact_threshold
        )
        if pressing and st is State.SLIDE and self._sample is not None:
            # wiping: the normal axis and the tilts keep the admittance (with
            # the wiping gain); the wall-plane axes track the path, its
            # velocity fed forward, so the palm slides where it is told to
            # while friction drags on it
            v, w = self.wipe_admittance.twist(wrench, f_des)
            sample = self._sample
            target = np.array([float(palm.position[0]), *sample.position])
            cmd = FrameCommand.hold(target, rot)
            cmd.feed[2:5] = True
            cmd.twist[2] = v[2]
            cmd.twist[3:5] = w[:2]
            cmd.feedforward[:2] = (rot.T @ np.array([0.0, *sample.velocity]))[:2]
            self._palm_positional = False
            return cmd
        if pressing:
            self._palm_positional = False
            return FrameCommand(
                np.array(palm.position, dtype=float),
                np.array(rot, dtype=float),
                _FEED_BUT_YAW.copy(),  # all but the yaw about the normal
                self.admittance.twist_vector(wrench, f_des),
            )
        if not self._palm_positional:
            # resume position control where the palm is
            self._palm_ref = (np.array(palm.position), rot)
            self._palm_positional = True
        speed = 0.0
        if not hand_ok:
            pass  # no force reading: hold the palm where it is
        elif st is State.APPROACH:
            # fast until slowdown_distance from the expected wall, then slowing
            # down to contact_speed: the wall is stiff (10 ms contact time
            # constant), so the impact force grows with the contact speed
            gap = self.wall_x - float(palm.position[0])
            frac = min(1.0, max(0.0, gap / h.slowdown_distance)) if h.slowdown_distance else 1.0
            speed = h.contact_speed + frac * (h.approach_speed - h.contact_speed)
        elif st in (State.PUSH, State.SLIDE):
            speed = h.contact_speed  # light contact or off the wall: touch it again
        elif st is State.RELEASE:
            speed = -h.approach_speed  # back off
        into_wall = -rot[:, 2]  # the palm's z is the normal into the robot
        pos = self._palm_ref[0] + into_wall * speed * self.dt
        self._palm_ref = (pos, rot)
        cmd = FrameCommand.hold(pos, rot)
        # feed-forward of the reference's velocity (local -z is into the wall)
        cmd.feedforward[2] = -speed
        return cmd

    def _check_sensors(
        self,
        tel: Telemetry,
        wrench: Wrench,
        f_l: float,
        f_r: float,
        hand_ok: bool | None = None,
    ) -> bool:
        """Log force readings that turn non-finite (or finite again); return all finite.

        A NaN hand reading holds the palm where it is; a NaN sole reading
        stops foot force difference control (its law ignores it); balance
        goes on with the rest. ``hand_ok``: whether ``wrench`` is finite,
        when the caller knows (None: checked here).
        """
        if hand_ok is None:
            hand_ok = all_finite(wrench.force, wrench.torque)
        if hand_ok and not self._bad_sensors and math.isfinite(f_l) and math.isfinite(f_r):
            return True  # all finite, as at the last tick: nothing to log
        bad = set()
        if not hand_ok:
            bad.add(_HAND_SENSOR[self.palm_site])
        for site, f in ((names.L_SOLE, f_l), (names.R_SOLE, f_r)):
            if not math.isfinite(f):
                bad.add(_FOOT_SENSOR[site])
        for name in sorted(bad - self._bad_sensors):
            tel.events.append(f"{name} reads non-finite values: its law holds")
        for name in sorted(self._bad_sensors - bad):
            tel.events.append(f"{name} reads finite values again")
        self._bad_sensors = bad
        return not bad

    def _without_gyro(self, measurements: Measurements) -> Measurements:
        """Replace a faulty gyro's reading by the stance soles' rate (both soles loaded).

        The soles' rate relative to the base comes from the joint rates (one
        pinocchio pass, paid only under the fault); with a sole off the floor
        there is nothing to replace the gyro with, and its reading stays.
        """
        threshold = self.scenario.force.contact_threshold
        local = measurements.wrenches  # (no estimate yet: the soles' own normal)
        own = {n: w.force for n, w in local.items()}
        forces = [self._sole_force(own, s) for s in self.feet_specs]
        if not all(f > threshold for f in forces):
            return measurements
        soles = tuple(self.feet_specs)
        kin = self.robot.base_frame_kinematics(measurements.q, measurements.qdot, soles, soles)
        rates = []
        for s in soles:
            wx, wy, wz = kin.frame_motions[s].angular.tolist()
            rates.append((wx, wy, wz))
        gyro_base = np.array(kinematic_gyro(rates))
        imu = measurements.imu
        gyro = self._imu_in_base.T @ gyro_base  # base axes -> the IMU's
        return dataclasses.replace(
            measurements, imu=ImuReading(imu.orientation, gyro, imu.accelerometer)
        )

    def _check_body_sensors(
        self,
        measurements: Measurements,
        state: RobotState,
        world: Mapping[str, Vec],
        tel: Telemetry,
    ) -> bool:
        """Check the gyro against the stance soles and the feet against the weight.

        See :mod:`balance_sim.control.sensor_check`. A fault is latched and
        logged once; return whether the body's sensors are all trusted.
        """
        # the gyro: while both soles are in stance (flat on the floor)
        rates_of = getattr(self.observer, "sole_rates", None)
        if self._gyro_fault is None and rates_of is not None:
            rates = rates_of()
            gap = math.nan
            if len(rates) == 2:
                (s0, r0), (s1, r1) = rates.items()
                stance = state.stance
                both = s0 in stance and s1 in stance
            else:
                both = False
            if both:
                gx, gy, gz = np.asarray(measurements.imu.gyro, dtype=float).tolist()
                r = self._imu_b9  # base-from-IMU, row-major
                gyro_b = (
                    r[0] * gx + r[1] * gy + r[2] * gz,
                    r[3] * gx + r[4] * gy + r[5] * gz,
                    r[6] * gx + r[7] * gy + r[8] * gz,
                )
                gap = gyro_gap(gyro_b, [r0, r1])  # NaN for a NaN gyro
            self._gyro_gap = gap
            if self.gyro_check.update(gap, 0.0, math.isfinite(gap)):
                self._gyro_fault = (
                    f"IMU gyro inconsistent with the stance soles: it differs from their "
                    f"rate by {self.gyro_check.gap:.3f} rad/s over {self.gyro_check.window:.1f} s "
                    f"(allowed {GYRO_GAP_RAD_S} rad/s)"
                )
                tel.events.append(
                    f"sensor fault: {self._gyro_fault}; the soles' rate replaces the gyro, "
                    "balance kept"
                )
        # the feet: stuck readings, and the vertical forces against the weight
        if self._feet_fault is None:
            threshold = self._contact_threshold
            local = measurements.wrenches
            why = ""
            for sensor, det in self.feet_stuck.items():
                w = local.get(sensor)  # the sensor's raw reading
                if w is None:
                    continue
                loaded = float(w.force[2]) > threshold  # (False for NaN)
                if det.update((w.force, w.torque), loaded) and not why:
                    why = f"{sensor} stuck: {det.ticks} identical readings while loaded"
            # (the feet's, then the palm's: world is the same forces as arrays)
            xyz = self._world_xyz
            vertical = [xyz[n][2] for n in self._weight_sensors if n in xyz]
            gap = weight_gap(vertical, self.mass, self.gravity)
            active = (
                len(vertical) == len(_FOOT_SENSOR) + 1
                and math.isfinite(gap)
                and self._hand_fault is None  # a faulty palm sensor would blame the feet
            )
            self._weight_gap = gap if active else math.nan
            if self.weight_check.update(gap, 0.0, active) and not why:
                why = (
                    f"foot force sensors inconsistent with the robot's weight: the contacts "
                    f"carry {self.weight_check.gap:+.1f} N more than m g = "
                    f"{self.mass * self.gravity:.1f} N over {self.weight_check.window:.1f} s "
                    f"(allowed {WEIGHT_GAP_N:.0f} N)"
                )
            if why:
                self._feet_fault = why
                tel.events.append(
                    f"sensor fault: {why}; foot force difference control holds its offset, "
                    "balance kept"
                )
        return self._gyro_fault is None and self._feet_fault is None

    def _check_hand(
        self,
        measurements: Measurements,
        state: RobotState,
        wrench: Wrench,
        tr: float,
        f_profile: float,
        tel: Telemetry,
        hand_ok: bool | None = None,
    ) -> tuple[Wrench, float, float]:
        """Check the palm sensor; under a hand-sensor fault, go to the safe behaviour.

        The checks (:mod:`balance_sim.control.sensor_check`): non-finite,
        stuck (bit-identical while pressing) and inconsistent with the feet's
        horizontal forces (a bias). A fault is latched. The safe behaviour:
        the force target is frozen at its value at detection and ramped to 0
        at the profile's ramp-down rate (the CoM, which the QP moves with the
        target, can follow it), the palm's admittance runs on the normal
        force estimated from the feet instead of the faulty sensor, and once
        the target is 0 the palm backs off (``release``). Balance goes on
        with the feet.

        ``hand_ok``: whether ``wrench`` is finite, when the caller knows
        (None: checked here).

        Returns:
            The wrench and normal force the palm's law uses, and the force
            profile's value (frozen and ramping down under a fault).
        """
        name = _HAND_SENSOR[self.palm_site]
        pressing = self.sm.state in (State.PUSH, State.SLIDE)
        finite = all_finite(wrench.force, wrench.torque) if hand_ok is None else hand_ok
        xyz = self._world_xyz
        feet = [xyz[n][:2] for n in self._feet_sensors if n in xyz]
        rot = state.frames[self.palm_site].rotation
        f_feet = (
            feet_normal_force_xy(tuple(feet), float(rot[0, 2]), float(rot[1, 2]))
            if len(feet) == 2
            else math.nan
        )
        # the force target applied at the previous tick, steady for how long
        if abs(self._f_applied - self._steady_value) > STEADY_FORCE_TOL:
            self._steady_value = self._f_applied
            self._steady_since = tr
        steady = tr - self._steady_since >= STEADY_TIME
        if self._hand_fault is None:
            f_n = float(wrench.force[2])
            why = ""
            loaded = pressing and finite and f_n >= self.sm.contact_threshold
            if not finite:
                why = f"{name} reads non-finite values"
            elif self.stuck.update((wrench.force, wrench.torque), loaded):
                why = f"{name} stuck: {self.stuck.ticks} identical readings while pressing"
            elif self.consistency.update(
                f_n,
                f_feet,
                # (faulty feet cannot judge the palm)
                loaded and steady and math.isfinite(f_feet) and self._feet_fault is None,
            ):
                why = (
                    f"{name} inconsistent with the feet: it reads {f_n:.1f} N, the feet "
                    f"balance {f_feet:.1f} N (gap {self.consistency.gap:.1f} N over "
                    f"{self.consistency.window:.1f} s)"
                )
            if why and self.sm.state in (State.APPROACH, State.PUSH, State.SLIDE):
                frozen = self._f_applied if pressing else 0.0
                self._hand_fault = (tr, frozen, why)
                tel.events.append(
                    f"sensor fault: {why}; force target frozen at {frozen:.1f} N and ramped "
                    "to 0, palm released, balance kept"
                )
        if self._hand_fault is None:
            return wrench, float(wrench.force[2]), f_profile
        t_fault, frozen, _ = self._hand_fault
        profile = self.reference.profile
        rate = profile.target / max(profile.ramp_down, 1e-6)  # N/s, the profile's own
        f_safe = max(0.0, frozen - rate * (tr - t_fault))
        est = f_feet if math.isfinite(f_feet) else 0.0
        return Wrench(np.array([0.0, 0.0, est]), np.zeros(3)), est, min(f_profile, f_safe)

    def _sensor_fault(self, tel: Telemetry, why: str) -> ControlOutput:
        """Hold the last command; log the fault when it starts."""
        if not self._in_sensor_fault:
            tel.events.append(f"{why}; joint command held")
            self._in_sensor_fault = True
        return ControlOutput(self._last_q.copy(), ControllerStatus.SENSOR_FAULT, tel)

    # ------------------------------------------------------------------- tick
    def step(self, measurements: Measurements, t: float) -> ControlOutput:
        """Compute the joint targets for the next control period."""
        t_start = time.perf_counter()
        tel = Telemetry()
        if self._gyro_fault is not None:
            measurements = self._without_gyro(measurements)
        try:
            state = self.observer.update(measurements)
        except (ValueError, ArithmeticError) as exc:  # a broken estimate
            return self._sensor_fault(tel, f"observer failed ({exc})")
        if not state.is_finite():  # (is_valid also checks orthonormality: slower)
            return self._sensor_fault(tel, "state estimate not finite")
        if self._in_sensor_fault:
            tel.events.append("state estimate valid again")
            self._in_sensor_fault = False
        self._state = state
        tr = t - self._t0
        wrench = self._palm_wrench(measurements)
        f_n = float(wrench.force[2])
        self._world = world = self._world_forces(measurements, state)
        xyz = self._world_xyz  # (as _sole_force)
        f_l = xyz[_L_SENSOR][2] if _L_SENSOR in xyz else 0.0
        f_r = xyz[_R_SENSOR][2] if _R_SENSOR in xyz else 0.0
        hand_ok = all_finite(wrench.force, wrench.torque)
        sensors_ok = self._check_sensors(tel, wrench, f_l, f_r, hand_ok)
        body_ok = self._check_body_sensors(measurements, state, world, tel)
        f_profile = self.reference.force(tr)
        wrench, f_n, f_profile = self._check_hand(
            measurements, state, wrench, tr, f_profile, tel, hand_ok
        )
        # under a hand-sensor fault the palm's law runs on a finite estimate
        hand_ok = hand_ok or self._hand_fault is not None
        tel.events.extend(self.sm.update(tr, f_n, f_profile))
        if (
            self._hand_fault is not None
            and f_profile <= 0.0
            and self.sm.state in (State.PUSH, State.SLIDE)
        ):
            self.sm.state = State.RELEASE  # the frozen target is back to 0: back off
            self.sm.entered = tr
            tel.events.append("push -> release (hand sensor fault: force target ramped to 0)")
        sliding_now = False
        if self.path is not None:
            self._sample = self.path.sample(tr) if self.sm.state is State.SLIDE else None
            # the QP's sliding direction, previewed (see WipeSpec.preview)
            self._qp_sample = (
                self.path.sample(tr + self.path.spec.preview) if self._sample is not None else None
            )
            sliding_now = self._sample is not None and self._sample.sliding
            if sensors_ok:
                self.friction.update(np.asarray(wrench.force), sliding_now, self.dt)
        f_des = 0.0
        if self.sm.state in (State.PUSH, State.SLIDE):
            # keep the palm on the wall between contact and ramp (a palm that
            # hovers at 0 N bounces back onto the wall when the ramp starts);
            # the preload enters along a min-jerk ramp from the touch: stepped
            # in, it jumps the QP's CoM, and the body's reaction to the CoM's
            # start pulls the palm off the wall (see HandGains.preload_time)
            preload = self._preload
            t_in = self.config.hand.preload_time
            if t_in > 0.0:
                preload *= _min_jerk((tr - self.sm.touched) / t_in)
            f_des = f_profile if tr >= self.reference.t_rest else max(f_profile, preload)

        self._f_applied = f_des
        status = self._com_and_split(state, f_des, tel)
        f_des = self._f_applied  # the variant may lower an infeasible target
        if math.isfinite(f_n):  # the normal force reached, filtered over 0.5 s
            self._f_filtered += self.dt / (0.5 + self.dt) * (f_n - self._f_filtered)
        if (
            not sensors_ok or not body_ok or self._hand_fault is not None
        ) and status is ControllerStatus.OK:
            status = ControllerStatus.SENSOR_FAULT
        prev_x, prev_y = self.com_smoother.value.tolist()
        com_x, com_y = self.com_smoother.update(self._com_raw).tolist()
        com_target = np.array([com_x, com_y, self._com0[2]])
        com_velocity = np.array([(com_x - prev_x) / self.dt, (com_y - prev_y) / self.dt, 0.0])

        # a faulty foot sensor: the law holds its offset (it ignores NaN readings)
        held = self._feet_fault is not None
        z_dot = self.foot_force.update(
            math.nan if held else f_l,
            math.nan if held else f_r,
            self._feet_des[names.L_SOLE],
            self._feet_des[names.R_SOLE],
            self.dt,
        )
        feet = self._feet_cmds
        for site, cmd in feet.items():
            cmd.twist[2] = -z_dot if site == names.L_SOLE else z_dot
        palm_cmd = self._palm_command(state, wrench, f_des, tr - self.sm.entered, hand_ok)

        self.ik.load(state.qpos())
        res = self.ik.step(
            state.q, com_target, com_velocity, feet, self._waist_rot, palm_cmd, self._torso_rot
        )
        if res.ok:
            self._last_q = res.q_target
        else:
            tel.events.append(f"IK failed ({res.message}); command held")
            status = ControllerStatus.SENSOR_FAULT
        tel.phase = _PHASE_NAME[self.sm.state]
        tel.com_target = com_target
        tel.com_estimate = np.array(state.com)
        tel.hand_force_target = f_des
        tel.hand_force_measured = f_n
        tel.wrench_targets = dict(self._wrench_targets)
        tel.support_area = self._support
        tel.ik_time_us = res.time_us
        tel.scalars.update(
            {
                "com_raw_x": float(self._com_raw[0]),
                "com_raw_y": float(self._com_raw[1]),
                "foot_offset_z": self.foot_force.z,
                "left_sole_fz_target": self._feet_des[names.L_SOLE],
                "right_sole_fz_target": self._feet_des[names.R_SOLE],
                "left_sole_fz": f_l,
                "right_sole_fz": f_r,
                "hand_force_gap_N": self.consistency.gap,
                "force_reached_N": self._f_filtered,
                "hand_fault": float(self._hand_fault is not None),
                "gyro_gap_rad_s": self._gyro_gap,
                "weight_gap_N": self._weight_gap,
                "gyro_fault": float(self._gyro_fault is not None),
                "feet_fault": float(self._feet_fault is not None),
                "tick_us": (time.perf_counter() - t_start) * 1e6,
            }
        )
        if self.path is not None:
            sample = self._sample if self._sample is not None else self.path.sample(tr)
            tel.scalars.update(
                {
                    "wipe_active": float(self.sm.state is State.SLIDE),
                    "wipe_sliding": float(sliding_now),
                    "path_y": float(sample.position[0]),
                    "path_z": float(sample.position[1]),
                    "path_vy": float(sample.velocity[0]),
                    "path_vz": float(sample.velocity[1]),
                    "hand_ft_x": float(wrench.force[0]),
                    "hand_ft_y": float(wrench.force[1]),
                    "friction_estimate": self.friction.value,
                    "friction_configured": float(self.palm_spec.friction),
                    "friction_qp": self.qp_friction,
                    "csa_width_y": float(np.ptp(self._support[:, 1]))
                    if self._support is not None and len(self._support)
                    else math.nan,
                }
            )
        return ControlOutput(self._last_q.copy(), status, tel)


class CentroidalQPController(PushWallController):
    """The paper's controller: CoM target and feet split from the centroidal QP."""

    kind = "centroidal-qp"

    def _reset_strategy(self, state: RobotState) -> None:
        reach = self.config.com_reach
        c0 = np.asarray(state.com, dtype=float)
        self.com_bounds = np.array([[c0[0] - reach, c0[0] + reach], [c0[1] - reach, c0[1] + reach]])
        self.qp = CentroidalQP(
            self.mass,
            gravity=self.gravity,
            com_height=float(state.com[2]),
            com_bounds=self.com_bounds,
            com_weight=self.config.qp_com_weight,
        )
        self.limiter = ForceLimit(
            CentroidalQP(
                self.mass,
                gravity=self.gravity,
                com_height=float(state.com[2]),
                com_bounds=self.com_bounds,
            ),
            cop_margin=self.config.cop_margin,
        )
        self._last_ok = True
        self._limited = False
        # the last support area computed: (its contacts, the area, its CoM target)
        self._csa_memo: tuple[tuple[Contact, ...], SupportArea, Vec] | None = None

    def _fault(self, telemetry: Telemetry, message: str) -> ControllerStatus:
        """Hold the last targets; log the message when the fault starts."""
        if self._last_ok:
            telemetry.events.append(f"{message}; CoM target and feet split held")
        self._last_ok = False
        return ControllerStatus.INFEASIBLE

    def _com_and_split(
        self, state: RobotState, f_des: float, telemetry: Telemetry
    ) -> ControllerStatus:
        t0 = time.perf_counter()
        contacts = self.foot_contacts(state)
        if f_des > 0.0:
            palm = self.palm_contact(state, f_des)
            f_use = self.limiter.update(contacts, palm, f_des)
            self._log_limit(telemetry, f_des, f_use)
            if f_use < f_des:
                # the same contact pressing less (its pose, mode and sliding
                # direction do not depend on the force): only the force checked
                palm = palm.with_normal_force(f_use)
                self._f_applied = f_use
            if f_use >= MIN_PALM_QP_FORCE_N:
                contacts.append(palm)
        elif self._limited:
            self._log_limit(telemetry, f_des, f_des)
        memo = self._csa_memo
        if memo is not None and _same_objects(memo[0], contacts):
            # the very same (frozen) contacts as at the last tick, e.g. the feet
            # alone while the palm is off the wall: the same support area
            area, com_des = memo[1], memo[2].copy()
        else:
            cfg = self.config
            try:
                area = support_area(contacts, self.mass, self.gravity, method=cfg.csa_method)
            except AssumptionError as exc:  # the paper's CSA outside its assumptions
                telemetry.qp_status = "infeasible"
                telemetry.qp_time_us = (time.perf_counter() - t0) * 1e6
                return self._fault(telemetry, f"CoM support area: {exc}")
            if area.is_empty:
                telemetry.qp_status = "infeasible"
                telemetry.qp_time_us = (time.perf_counter() - t0) * 1e6
                return self._fault(telemetry, "CoM support area empty")
            com_des = area.centroid() if cfg.com_target == "centroid" else area.chebyshev_center()
            self._csa_memo = (tuple(contacts), area, com_des.copy())
        self._support = area.vertices
        result = self.qp.solve_contacts(contacts, com_des)
        telemetry.qp_status = _QP_STATUS_NAME[result.status]
        telemetry.qp_time_us = (time.perf_counter() - t0) * 1e6
        com_x, com_y = result.com.tolist()[:2]
        if not result.ok or not (math.isfinite(com_x) and math.isfinite(com_y)):
            return self._fault(telemetry, f"centroidal QP {result.status.value}: {result.message}")
        if not self._last_ok:
            telemetry.events.append("centroidal QP solved")
        self._last_ok = True
        self._com_raw = np.array([com_x, com_y])
        by_name = self._site_of_contact
        for name, w in result.wrenches.items():
            if name in by_name:
                self._feet_des[by_name[name]] = float(w.force[2])
        self._wrench_targets = dict(result.wrenches)
        if self._limited:
            return ControllerStatus.INFEASIBLE
        return ControllerStatus.OK

    def _log_limit(self, telemetry: Telemetry, f_des: float, f_use: float) -> None:
        """Log when the fallback to the force limit starts and ends; report the limit."""
        limited = f_use < f_des
        if limited and not self._limited:
            telemetry.events.append(
                f"hand force target {f_des:.1f} N infeasible (centroidal QP with "
                f"{self.limiter.cop_margin * 1000:.0f} mm CoP margin and the reachable CoM): "
                f"falling back to the largest force balanced, {f_use:.1f} N "
                f"({self.limiter.probes} probes)"
            )
        elif self._limited and not limited:
            telemetry.events.append(f"hand force target {f_des:.1f} N feasible again")
        self._limited = limited
        limit = self.limiter.limit
        telemetry.scalars["force_limit_N"] = limit if math.isfinite(limit) else math.nan
        telemetry.scalars["force_applied_N"] = f_use


class FixedComController(PushWallController):
    """The baseline: same tasks, CoM target held at its initial value, no QP, even split."""

    kind = "fixed-com"

    def _com_and_split(
        self, state: RobotState, f_des: float, telemetry: Telemetry
    ) -> ControllerStatus:
        self._com_raw = self._com0[:2].copy()
        total = sum(state.sole_forces.get(s, 0.0) for s in self.feet_specs)
        if not math.isfinite(total):
            total = 0.0
        self._feet_des = {s: 0.5 * total for s in self.feet_specs}
        return ControllerStatus.OK
