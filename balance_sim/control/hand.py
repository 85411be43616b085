"""One hand: its state machine, its normal-force target and its palm command.

The hand reaches the pre-contact pose (a standoff in front of the press
point, the palm flat towards the wall), approaches the wall along its normal
until the force crosses the contact threshold, presses with the force
profile (:mod:`balance_sim.control.references`), slides along the wiping
path during ``slide`` (:mod:`balance_sim.control.wipe_path`), and backs off
once the profile is back to 0 (:mod:`balance_sim.control.state_machine`).

- The force target: the profile, and between the touch and the ramp the
  preload ``hand.preload``, brought in along a min-jerk ramp of
  ``hand.preload_time`` from the touch (a palm that hovers at 0 N loses the
  wall and hits it again when the ramp starts; a preload stepped in jumps
  the QP's CoM). Under a latched palm-sensor fault the target is ramped to
  0 at the profile's ramp-down rate from the force applied then, and the
  palm backs off once it is 0.
- The palm command (:class:`~balance_sim.control.tasks.local_frame.FrameCommand`):
  pressing (normal force above the threshold), the admittance
  (:mod:`balance_sim.control.admittance`) feeds the palm's velocity along
  the normal and about its tilt axes; sliding, the wall-plane axes track the
  path with its velocity fed forward. Everywhere else the palm is
  position-controlled towards a reference that the state moves (min-jerk
  in ``reach``, towards the wall in ``approach`` and in light contact, back
  in ``release``), re-initialised at the observed palm whenever position
  control resumes, so that it never winds up. A velocity-fed palm off the
  wall would be carried into it by the body's own motion.
- The hand's path (:mod:`balance_sim.control.palm_path`): the ``[wipe]``
  pattern, or the sliding phases of its contact's schedule; in a fixed or
  prescribed phase between two moves the palm holds still, pressing.
- The hand's contact for the centroidal QP: prescribed, or while sliding
  the kinetic friction against the palm's observed velocity (or the path's
  planned one, ``wipe.sliding_direction``, :class:`~balance_sim.control.spec.WipeSpec`;
  a scheduled move's planned one, its friction ramped with its speed).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.control.admittance import SurfaceAdmittance
from balance_sim.control.contact_set import ContactSet, Slide
from balance_sim.control.filters import min_jerk
from balance_sim.control.palm_path import palm_path
from balance_sim.control.references import ForceReference
from balance_sim.control.rotations import rotation_exp, rotation_log
from balance_sim.control.schedule import MODE_CODES
from balance_sim.control.sensor_monitor import SensorVerdict
from balance_sim.control.sliding import FrictionEstimator
from balance_sim.control.spec import ControllerSpec, HandSpec
from balance_sim.control.state_machine import HandStateMachine, State
from balance_sim.control.tasks.local_frame import FrameCommand
from balance_sim.control.wipe_path import PathSample
from balance_sim.robot.state import RobotState

Vec = NDArray[np.float64]

#: Palm orientation on a wall whose normal into the robot is -x: palm z (normal
#: into the robot) = -x, palm x (the hand's length) = up, y = z x x = +y.
WALL_PALM_ROTATION = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])

#: The pressing palm's velocity-fed axes (vx, vy, vz, wx, wy, wz): all but the yaw.
_FEED_BUT_YAW = np.array([True, True, True, True, True, False])
_PRESSING = (State.PUSH, State.SLIDE)


class Hand:
    """One hand pressing on, or sliding along, the wall (see the module docstring).

    Each hand has its own state machine, force reference and admittance: two
    hands touch the wall at different ticks, and a hand may carry its own
    profile (``[contact.force]``).

    Args:
        spec: The controller's specification (the wall, the wipe, the gains).
        hand: The hand's contact, force profile and press point.
        contacts: The contact set that builds the hand's contact.
    """

    def __init__(self, spec: ControllerSpec, hand: HandSpec, contacts: ContactSet):
        h = spec.config.hand
        self.gains = h
        self.site = hand.site
        self.name = hand.name
        self.contact_spec = hand.contact
        self.contacts = contacts
        #: what the hand's events start with: "" (one hand), or its name when there are several
        self.prefix = "" if len(spec.hands) == 1 else f"{hand.name}: "
        self.dt = spec.control_period
        profile = hand.force
        self.profile = profile
        self.reference = ForceReference(profile)
        #: the safe ramp's rate under a sensor fault: the profile's own ramp down, N/s
        self.fault_rate = profile.target / max(profile.ramp_down, 1e-6)
        self.sm = HandStateMachine(
            reach_time=h.reach_time,
            contact_threshold=profile.contact_threshold,
            release_time=h.standoff / h.approach_speed if h.standoff > 0 else 0.5,
            t_rest=self.reference.t_rest,
        )
        self.admittance = SurfaceAdmittance(
            normal_gain=h.admittance_push,
            tangential_gain=h.tangential_admittance,
            rotational_gain=h.rotational_admittance,
            max_speed=h.max_speed,
        )
        self.wipe_admittance = SurfaceAdmittance(
            normal_gain=h.admittance_wipe,
            tangential_gain=0.0,
            rotational_gain=h.rotational_admittance,
            max_speed=h.max_speed,
        )
        #: stopped between two scheduled moves: the wiping normal gain, the tangential one too
        self.stop_admittance = SurfaceAdmittance(
            normal_gain=h.admittance_wipe,
            tangential_gain=h.tangential_admittance,
            rotational_gain=h.rotational_admittance,
            max_speed=h.max_speed,
        )
        wall = spec.wall
        # a hand slides along a path only when its contact (or a phase of it) says so
        self.path = palm_path(hand, spec.wipe)
        self.wipe = self.path.spec if self.path is not None else None
        self.schedule = hand.contact.schedule if hand.contact.phase else None
        if self.path is not None:
            self.sm.slide_start = self.path.t_start
            self.sm.slide_end = self.path.t_end
        self.friction = FrictionEstimator(
            self.contact_spec.friction, self.wipe.estimate_time if self.wipe else 0.5
        )
        self.wall_x = float(wall.distance)
        self.precontact_position = np.array([wall.distance - h.standoff, *hand.press])
        self.palm_rotation = WALL_PALM_ROTATION.copy()
        self.sample: PathSample | None = None
        self._qp_sample: PathSample | None = None
        self._anchor = np.zeros(2)
        self._anchor_phase = -1
        self._blend = 1.0
        self._last_pos: Vec | None = None
        self._vel_t = -math.inf
        self._palm_vel = np.zeros(3)
        self._qp_velocity = np.zeros(3)
        self._qp_sliding = False
        self._start = (np.zeros(3), np.eye(3))
        self._ref = (self.precontact_position.copy(), self.palm_rotation.copy())
        self._positional = True
        self._reach_log = np.zeros(3)

    def reset(self, state: RobotState) -> None:
        """Start in ``reach`` from the palm's pose in ``state`` (time 0)."""
        palm = state.frames[self.site]
        self._start = (np.array(palm.position), np.array(palm.rotation))
        self._ref = (self._start[0].copy(), self._start[1].copy())
        self._positional = True
        # reach: the rotation from the start to the wall's palm orientation (constant)
        self._reach_log = rotation_log(self._start[1].T @ self.palm_rotation)
        self.sm.reset(0.0)
        self.friction = FrictionEstimator(self.contact_spec.friction, self.friction.time_constant)
        self.sample = None
        self._qp_sample = None
        self._anchor = np.zeros(2)
        self._anchor_phase = -1
        self._blend = 1.0
        self._last_pos = None
        self._vel_t = -math.inf
        self._palm_vel = np.zeros(3)
        self._qp_velocity = np.zeros(3)
        self._qp_sliding = False

    def _named(self, text: str) -> str:
        return self.prefix + text

    @property
    def state(self) -> State:
        """The state machine's state."""
        return self.sm.state

    def _planned_speed(self) -> float:
        """The path's planned speed this tick, m/s (0 outside the slide)."""
        if self.sample is None:
            return 0.0
        vy, vz = self.sample.velocity.tolist()
        return math.hypot(vy, vz)

    @property
    def sliding(self) -> bool:
        """Whether the palm is meant to slide this tick (in ``slide``, above ``min_speed``)."""
        return self.sample is not None and self.sample.sliding

    @property
    def qp_friction(self) -> float:
        """Kinetic friction of the sliding palm in the QP: configured or estimated."""
        if self.wipe is not None and self.wipe.friction_source == "estimated":
            return self.friction.value
        return float(self.contact_spec.friction)

    def update(
        self, t: float, state: RobotState, verdict: SensorVerdict, events: list[str]
    ) -> float:
        """Advance the state machine to time ``t`` (s); return the hand's force target, N.

        A scheduled move starts where the observed palm is when its phase starts.
        """
        f_profile = self.reference.force(t)
        palm = verdict.palms[self.site]
        fault = palm.fault
        if fault is not None:
            f_profile = min(f_profile, fault.force_at(t, self.fault_rate))
        sm = self.sm
        events.extend(self._named(e) for e in sm.update(t, palm.force, f_profile))
        if fault is not None and f_profile <= 0.0 and sm.state in _PRESSING:
            sm.state = State.RELEASE  # the frozen target is back to 0: back off
            sm.entered = t
            events.append(
                self._named("push -> release (hand sensor fault: force target ramped to 0)")
            )
        if self.path is not None:
            self.sample = self._anchored(t, state) if sm.state is State.SLIDE else None
            # a scheduled move's kinetic friction ramps with its speed (continuous switches)
            self._blend = (
                self.schedule.friction_share(t, self.path.spec.min_speed)
                if self.schedule is not None
                else 1.0
            )
            self._qp_sample = (
                self._shifted(self.path.sample(t + self.path.spec.preview))
                if self.sample is not None
                else None
            )
            if verdict.readings_finite:
                fast = self.sliding and self._planned_speed() >= self.path.spec.estimate_min_speed
                self.friction.update(np.asarray(palm.wrench.force), fast, self.dt)
        if sm.state not in _PRESSING:
            return 0.0
        preload = float(self.gains.preload)
        t_in = self.gains.preload_time
        if t_in > 0.0:
            preload *= min_jerk((t - sm.touched) / t_in)
        return f_profile if t >= self.reference.t_rest else max(f_profile, preload)

    def _anchored(self, t: float, state: RobotState) -> PathSample:
        """Return the path at ``t``, a scheduled move shifted to where the palm was at its start.

        The pattern path (``[wipe]``) is not shifted. A schedule's move is
        ``displacement`` from where the palm is when its phase starts
        (:class:`~balance_sim.control.schedule.ContactPhase`): a stop lets the
        palm settle a few millimetres off the planned end of the move before.
        """
        assert self.path is not None
        sample = self.path.sample(t)
        if self.schedule is not None:
            now = self.schedule.sample(t)
            if now.mode == "sliding" and now.phase != self._anchor_phase:
                palm = np.asarray(state.frames[self.site].position, dtype=float)
                self._anchor = palm[1:] - sample.position
                self._anchor_phase = now.phase
        return self._shifted(sample)

    def _shifted(self, sample: PathSample) -> PathSample:
        """Return ``sample`` moved by the current move's anchor (zero for the pattern path)."""
        return PathSample(sample.position + self._anchor, sample.velocity, sample.sliding)

    def _palm_velocity(self, state: RobotState) -> Vec:
        """The observed palm's velocity, world, m/s: its last two positions' difference."""
        if state.t != self._vel_t:
            p = np.array(state.frames[self.site].position, dtype=float)
            if self._last_pos is not None and state.t > self._vel_t:
                self._palm_vel = (p - self._last_pos) / (state.t - self._vel_t)
            self._last_pos, self._vel_t = p, float(state.t)
        return self._palm_vel

    def contact(self, state: RobotState, normal_force: float) -> Contact:
        """Return the hand's contact at the observed palm, pressing with ``normal_force`` (N).

        Sliding, its friction opposes the palm's observed velocity
        (``wipe.sliding_direction = "measured"``) or the path's planned one;
        on a scheduled move always the planned one (a straight move).
        """
        sample = self._qp_sample
        slide = None
        measured = self._palm_velocity(state) if self.path is not None else None
        if sample is not None and self.wipe is not None:
            friction = self.qp_friction if sample.sliding else float(self.contact_spec.friction)
            velocity = np.array([0.0, sample.velocity[0], sample.velocity[1]])
            min_speed = self.wipe.min_speed
            if self.schedule is not None and sample.sliding:
                # a scheduled move is straight and never reverses: its plan
                # says when the palm slides (its friction ramps from 0 with
                # the plan's speed) and which way; the measured velocity is
                # noise while the palm sticks at the start, and its sideways
                # noise under realistic sensing swung the friction's
                # direction (co_wipe: the QP CoM stepped 7 mm in one tick)
                min_speed = 0.0
            elif self.wipe.sliding_direction == "measured" and sample.sliding:
                assert measured is not None
                velocity = measured.copy()
            if sample.sliding:
                friction *= self._blend
            slide = Slide(velocity, friction, min_speed)
        contact = self.contacts.hand(self.site, state, normal_force, slide)
        self._qp_velocity = slide.velocity if slide is not None else np.zeros(3)
        self._qp_sliding = contact.mode is ContactMode.SLIDING
        return contact

    def command(
        self, state: RobotState, t: float, f_des: float, verdict: SensorVerdict
    ) -> FrameCommand:
        """Return the palm's task command at time ``t`` (s) for the force target ``f_des`` (N)."""
        h = self.gains
        st = self.sm.state
        palm = state.frames[self.site]
        if st is State.REACH:
            p0, r0 = self._start
            a = min_jerk((t - self.sm.entered) / h.reach_time)
            pos = p0 + a * (self.precontact_position - p0)
            rot = r0 @ rotation_exp(a * self._reach_log)
            self._ref = (pos, rot)
            self._positional = True
            return FrameCommand.hold(pos, rot)
        _, rot = self._ref
        reading = verdict.palms[self.site]
        wrench = reading.wrench
        pressing = reading.ok and st in _PRESSING and reading.force >= self.sm.contact_threshold
        stopped = self.schedule is not None and self.schedule.sample(t).mode != "sliding"
        if pressing and st is State.SLIDE and self.sample is not None and not stopped:
            # the normal axis and the tilts keep the admittance (the wiping
            # gain); the wall-plane axes track the path, its velocity fed forward
            v, w = self.wipe_admittance.twist(wrench, f_des)
            sample = self.sample
            cmd = FrameCommand.hold(np.array([float(palm.position[0]), *sample.position]), rot)
            cmd.feed[2:5] = True
            cmd.twist[2] = v[2]
            cmd.twist[3:5] = w[:2]
            cmd.feedforward[:2] = (rot.T @ np.array([0.0, *sample.velocity]))[:2]
            self._positional = False
            return cmd
        if pressing:
            # pushing, or stopped between two scheduled moves (a fixed contact:
            # static friction holds the palm, the admittance brings its
            # tangential force to 0 instead of loading the arm against the wall)
            self._positional = False
            gains = self.stop_admittance if stopped else self.admittance
            return FrameCommand(
                np.array(palm.position, dtype=float),
                np.array(rot, dtype=float),
                _FEED_BUT_YAW.copy(),
                gains.twist_vector(wrench, f_des),
            )
        if not self._positional:  # resume position control where the palm is
            self._ref = (np.array(palm.position), rot)
            self._positional = True
        speed = 0.0
        if not reading.ok:
            pass  # no force reading: hold the palm where it is
        elif st is State.APPROACH:
            # fast until slowdown_distance from the expected wall, then down to
            # contact_speed: the impact force grows with the contact speed
            gap = self.wall_x - float(palm.position[0])
            frac = min(1.0, max(0.0, gap / h.slowdown_distance)) if h.slowdown_distance else 1.0
            speed = h.contact_speed + frac * (h.approach_speed - h.contact_speed)
        elif st in _PRESSING:
            speed = h.contact_speed  # light contact or off the wall: touch it again
        elif st is State.RELEASE:
            speed = -h.approach_speed  # back off
        into_wall = -rot[:, 2]  # the palm's z is the normal into the robot
        pos = self._ref[0] + into_wall * speed * self.dt
        self._ref = (pos, rot)
        cmd = FrameCommand.hold(pos, rot)
        cmd.feedforward[2] = -speed  # the reference's velocity (local -z is into the wall)
        return cmd

    def scalars(self, t: float, verdict: SensorVerdict) -> dict[str, float]:
        """Return the wiping figures and the scheduled mode for the telemetry.

        Empty for a hand that neither slides nor has a schedule; ``mode`` is
        the schedule's (:data:`~balance_sim.control.schedule.MODE_CODES`).
        """
        out = {}
        if self.schedule is not None:
            out["mode"] = float(MODE_CODES[self.schedule.sample(t).mode])
        if self.path is None:
            return out
        sample = self.sample if self.sample is not None else self.path.sample(t)
        force = verdict.palms[self.site].wrench.force
        return out | {
            "wipe_active": float(self.sm.state is State.SLIDE),
            "wipe_sliding": float(self.sliding),
            "path_y": float(sample.position[0]),
            "path_z": float(sample.position[1]),
            "path_vy": float(sample.velocity[0]),
            "path_vz": float(sample.velocity[1]),
            "hand_ft_x": float(force[0]),
            "hand_ft_y": float(force[1]),
            "friction_estimate": self.friction.value,
            "friction_configured": float(self.contact_spec.friction),
            "friction_qp": self.qp_friction,
            # the sliding velocity the QP's contact was given (its friction opposes it)
            "qp_sliding": float(self._qp_sliding),
            "qp_slide_vy": float(self._qp_velocity[1]),
            "qp_slide_vz": float(self._qp_velocity[2]),
        }
