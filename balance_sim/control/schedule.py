"""Contact schedules: a contact's mode changes during a run (fixed, prescribed, sliding).

A ``[[contact]]`` may list its phases (``[[contact.phase]]``), each from its
``start`` time (s, the run's clock) to the next phase's start:

- ``fixed``: the contact holds (static friction; its wrench free in its cone);
- ``prescribed``: its normal force follows the contact's force profile, its
  tangential force free in the cone;
- ``sliding``: it moves by ``displacement`` (world, m, in the contact's plane)
  from where the phase starts, rest to rest at ``speed`` (m/s, a quarter-sine
  rise and fall over ``accel_time``, :mod:`~balance_sim.control.rest_to_rest`),
  with the kinetic friction against its velocity.

A hand's normal force is always its profile's (its admittance regulates it):
for a hand, ``fixed`` and ``prescribed`` both hold the palm still on the
wall with that normal force given to the centroidal QP and its friction free
in the static cone.

Before its first phase a contact is in its own ``mode``. A sliding phase ends
at rest before the next phase starts; the motion's duration is
``L / v + 2 T_a (1 - 2 / pi)``. :func:`check_schedule` refuses what cannot
run: phases out of order, a sliding phase without a displacement or whose
motion overruns the next phase; a hand's or a sole's own rules are
:func:`check_hand` and :func:`balance_sim.control.sole_schedule.check_sole`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, model_validator

from balance_sim.control import rest_to_rest as motion
from balance_sim.control.config import StrictModel
from balance_sim.exceptions import InputError

Vec = NDArray[np.float64]

#: Modes a phase may give its contact.
Mode = Literal["fixed", "prescribed", "sliding"]
#: Each mode's number in the telemetry (``ctl/<contact>/mode``).
MODE_CODES = {"fixed": 0, "prescribed": 1, "sliding": 2}


class ContactPhase(StrictModel):
    """One phase of a contact's schedule (see the module docstring).

    Attributes:
        start: Time the phase starts, s.
        mode: fixed | prescribed | sliding.
        displacement: Sliding only: the move from where the phase starts,
            world (x, y, z), m.
        speed: Sliding only: cruise speed, m/s.
        accel_time: Sliding only: rest to ``speed``, s.
        normal_force: A sole's prescribed or sliding phase: its normal
            force, N (a hand's is its force profile's: none here).
        ramp_time: A sole: the time over which its normal force goes from
            its previous phase's to this one's, s
            (:mod:`~balance_sim.control.sole_schedule`).
    """

    start: Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
    mode: Mode
    displacement: tuple[float, float, float] | None = None
    speed: Annotated[float, Field(gt=0.0, le=0.5, allow_inf_nan=False)] = 0.05
    accel_time: Annotated[float, Field(gt=0.0, le=5.0, allow_inf_nan=False)] = 0.5
    normal_force: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] | None = None
    ramp_time: Annotated[float, Field(gt=0.0, le=10.0, allow_inf_nan=False)] = 1.0

    @model_validator(mode="after")
    def _sliding_has_a_move(self) -> ContactPhase:
        if self.mode == "sliding":
            if self.displacement is None:
                raise ValueError("a sliding phase needs a displacement (world x, y, z, m)")
            length = self.length
            if not math.isfinite(length) or length <= 0.0:
                raise ValueError("a sliding phase's displacement must be a finite, non-zero move")
            need = motion.min_length(self.speed, self.accel_time)
            if length < need:
                raise ValueError(
                    f"a move of {length:.3g} m is too short to reach {self.speed:g} m/s and stop "
                    f"within accel_time {self.accel_time:g} s (needs >= {need:.3g} m)"
                )
        elif self.displacement is not None:
            raise ValueError(f"a {self.mode} phase does not move: remove its displacement")
        return self

    @property
    def length(self) -> float:
        """Length of the move, m (0 when it does not slide)."""
        return float(np.linalg.norm(self.displacement)) if self.displacement else 0.0

    @property
    def duration(self) -> float:
        """Time of the move, s: L / v + 2 T_a (1 - 2 / pi) (0 when it does not slide)."""
        if self.mode != "sliding":
            return 0.0
        return motion.duration(self.length, self.speed, self.accel_time)


@dataclass(frozen=True)
class ScheduleSample:
    """A contact's schedule at one instant.

    Attributes:
        mode: The mode in force.
        phase: Index of the phase in force, -1 before the first.
        offset: Displacement since the run started: the sliding phases'
            moves so far, the current one's part included, world, m.
        velocity: Its planned velocity, world, m/s (zero when not sliding).
    """

    mode: str
    phase: int
    offset: Vec
    velocity: Vec


@dataclass(frozen=True)
class ContactSchedule:
    """A contact's phases, validated (see :func:`check_schedule`).

    Attributes:
        initial_mode: The contact's mode before its first phase.
        phases: The phases, by start time.
    """

    initial_mode: str
    phases: tuple[ContactPhase, ...]

    def sample(self, t: float) -> ScheduleSample:
        """Return the mode, phase and planned motion at time ``t`` (s)."""
        k = -1
        for i, p in enumerate(self.phases):
            if p.start <= t:
                k = i
        if k < 0:
            return ScheduleSample(self.initial_mode, -1, np.zeros(3), np.zeros(3))
        done = sum(
            (np.asarray(q.displacement, dtype=float) for q in self.phases[:k] if q.displacement),
            np.zeros(3),
        )
        p = self.phases[k]
        if p.mode != "sliding" or p.displacement is None:
            return ScheduleSample(p.mode, k, done, np.zeros(3))
        axis = np.asarray(p.displacement, dtype=float) / p.length
        s, s_dot = motion.rest_to_rest(t - p.start, p.length, p.speed, p.accel_time)
        return ScheduleSample(p.mode, k, done + s * axis, s_dot * axis)

    def friction_share(self, t: float, min_speed: float) -> float:
        """Return the share of the kinetic friction the centroidal QP gets at ``t`` (0 to 1).

        A move switches its contact between fixed and sliding: its friction
        in the QP follows the move's planned speed v from the sticking speed
        v_0 = ``min_speed`` (where the contact switches) to the cruise speed
        v_c, (v - v_0) / (v_c - v_0) clipped to [0, 1], so that the QP's
        wrench targets are continuous across the switch. 0 outside a move.
        """
        now = self.sample(t)
        if now.mode != "sliding" or now.phase < 0:
            return 0.0
        cruise = self.phases[now.phase].speed
        speed = float(np.linalg.norm(now.velocity))
        return min(1.0, max(0.0, (speed - min_speed) / (cruise - min_speed)))

    @property
    def sliding_phases(self) -> tuple[ContactPhase, ...]:
        """The phases that slide."""
        return tuple(p for p in self.phases if p.mode == "sliding")

    @property
    def slide_window(self) -> tuple[float, float] | None:
        """(start of the first sliding phase, end of the last one's move), s; None: never slides."""
        moves = self.sliding_phases
        if not moves:
            return None
        return moves[0].start, moves[-1].start + moves[-1].duration

    def switch_times(self) -> list[float]:
        """Return the times at which the mode changes, s."""
        out, mode = [], self.initial_mode
        for p in self.phases:
            if p.mode != mode:
                out.append(p.start)
            mode = p.mode
        return out


def check_schedule(name: str, initial_mode: str, phases: Sequence[ContactPhase]) -> ContactSchedule:
    """Return a contact's schedule, or refuse it.

    Raises:
        InputError: phases not in increasing start order, or a sliding
            phase's move that does not end before the next phase starts
            (naming ``contact.<name>.phase.<i>``).
    """
    for i in range(1, len(phases)):
        if phases[i].start <= phases[i - 1].start:
            raise InputError(
                f"starts at {phases[i].start:g} s, not after phase {i - 1} "
                f"({phases[i - 1].start:g} s): list the phases in time order",
                field=f"contact.{name}.phase.{i}.start",
            )
    for i, p in enumerate(phases[:-1]):
        end = p.start + p.duration
        if p.mode == "sliding" and end > phases[i + 1].start + 1e-9:
            raise InputError(
                f"its move of {p.length:.3g} m at {p.speed:g} m/s lasts {p.duration:.3g} s and "
                f"ends at {end:.3g} s, after phase {i + 1} starts ({phases[i + 1].start:g} s): "
                "start the next phase later, or move less or faster",
                field=f"contact.{name}.phase.{i}",
            )
    return ContactSchedule(initial_mode, tuple(phases))


def check_hand(
    name: str, schedule: ContactSchedule, hold: tuple[float, float], min_speed: float
) -> None:
    """Refuse a hand's schedule that does not fit its force profile's hold or leaves the wall.

    A hand presses while its profile holds: its phases start inside the hold
    ``(t0, t1)`` (s) and its moves end by ``t1``; it slides in the wall's
    plane (world y, z), so a move has no x (the wall's normal); a move is
    faster than the sticking speed ``min_speed`` (m/s, ``wipe.min_speed``).

    Raises:
        InputError: naming ``contact.<name>.phase.<i>`` (or its ``start``).
    """
    t0, t1 = hold
    if schedule.initial_mode == "sliding":
        raise InputError(
            "is 'sliding' and the contact has phases: a scheduled hand starts 'prescribed' "
            "(pressing still) and its sliding phases give its moves",
            field=f"contact.{name}.mode",
        )
    for i, p in enumerate(schedule.phases):
        if not t0 <= p.start < t1:
            raise InputError(
                f"is {p.start:g} s, outside the hand's force hold ({t0:g} to {t1:g} s: "
                "approach + ramp_up, then hold): a hand changes mode while it presses",
                field=f"contact.{name}.phase.{i}.start",
            )
        if p.normal_force is not None:
            raise InputError(
                "is set: a hand's normal force is its force profile's ([force] or its "
                "[contact.force]); normal_force is for a sole's phases",
                field=f"contact.{name}.phase.{i}.normal_force",
            )
        if p.mode == "sliding" and p.speed <= min_speed:
            raise InputError(
                f"is {p.speed:g} m/s, not above the sticking speed wipe.min_speed "
                f"({min_speed:g} m/s): the palm would never slide; allowed > {min_speed:g}",
                field=f"contact.{name}.phase.{i}.speed",
            )
        end = p.start + p.duration
        if p.mode == "sliding" and end > t1 + 1e-9:
            raise InputError(
                f"its move ends at {end:.3g} s, after the hand's force hold ends ({t1:g} s): "
                "start it earlier, move less or faster, or lengthen the hold",
                field=f"contact.{name}.phase.{i}",
            )
        check_in_plane(name, i, p, 0, "a palm slides in the wall's plane; allowed (0, y, z)")


def check_in_plane(name: str, i: int, phase: ContactPhase, axis: int, rule: str) -> None:
    """Refuse a phase's move with a component along ``axis`` (its surface's normal, world).

    Raises:
        InputError: naming ``contact.<name>.phase.<i>.displacement``; ``rule``
            says which plane is allowed.
    """
    if phase.displacement is not None and phase.displacement[axis] != 0.0:
        raise InputError(
            f"displacement has {'xyz'[axis]} = {phase.displacement[axis]:g} m: {rule}",
            field=f"contact.{name}.phase.{i}.displacement",
        )
