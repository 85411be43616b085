"""Contact schedules: a contact's mode changes during a run (fixed, prescribed, sliding).

A ``[[contact]]`` may list its phases (``[[contact.phase]]``), each from its
``start`` time (s, the run's clock) to the next phase's start:

- ``fixed``: the contact holds (static friction; its wrench free in its cone);
- ``prescribed``: its normal force follows the contact's force profile, its
  tangential force free in the cone;
- ``sliding``: it moves by ``displacement`` (world, m, in the contact's plane)
  from where the phase starts, rest to rest at ``speed`` (m/s, a quarter-sine
  rise and fall over ``accel_time``, as :mod:`~balance_sim.control.wipe_path`),
  with the kinetic friction against its velocity.

Before its first phase a contact is in its own ``mode``. A sliding phase ends
at rest before the next phase starts; the motion's duration is
``L / v + 2 T_a (1 - 2 / pi)``. :func:`check_schedules` refuses what cannot
run: phases out of order, a sliding phase without a displacement or whose
motion overruns the next phase, both feet sliding at once.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, model_validator

from balance_sim.control.config import StrictModel
from balance_sim.control.wipe_path import rest_to_rest
from balance_sim.exceptions import InputError

Vec = NDArray[np.float64]

#: Modes a phase may give its contact.
Mode = Literal["fixed", "prescribed", "sliding"]


class ContactPhase(StrictModel):
    """One phase of a contact's schedule (see the module docstring).

    Attributes:
        start: Time the phase starts, s.
        mode: fixed | prescribed | sliding.
        displacement: Sliding only: the move from where the phase starts,
            world (x, y, z), m.
        speed: Sliding only: cruise speed, m/s.
        accel_time: Sliding only: rest to ``speed``, s.
    """

    start: Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
    mode: Mode
    displacement: tuple[float, float, float] | None = None
    speed: Annotated[float, Field(gt=0.0, le=0.5, allow_inf_nan=False)] = 0.05
    accel_time: Annotated[float, Field(gt=0.0, le=5.0, allow_inf_nan=False)] = 0.5

    @model_validator(mode="after")
    def _sliding_has_a_move(self) -> ContactPhase:
        if self.mode == "sliding":
            if self.displacement is None:
                raise ValueError("a sliding phase needs a displacement (world x, y, z, m)")
            length = self.length
            if not math.isfinite(length) or length <= 0.0:
                raise ValueError("a sliding phase's displacement must be a finite, non-zero move")
            need = 4.0 * self.accel_time * self.speed / math.pi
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
        return self.length / self.speed + 2.0 * self.accel_time * (1.0 - 2.0 / math.pi)


@dataclass(frozen=True)
class ScheduleSample:
    """A contact's schedule at one instant.

    Attributes:
        mode: The mode in force.
        phase: Index of the phase in force, -1 before the first.
        offset: Displacement from where the current sliding phase started, world, m.
        velocity: Its planned velocity, world, m/s (zero when not sliding).
    """

    mode: str
    phase: int
    offset: Vec
    velocity: Vec


@dataclass(frozen=True)
class ContactSchedule:
    """A contact's phases, validated (see :func:`check_schedules`).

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
        zero = np.zeros(3)
        if k < 0:
            return ScheduleSample(self.initial_mode, -1, zero, zero.copy())
        p = self.phases[k]
        if p.mode != "sliding" or p.displacement is None:
            return ScheduleSample(p.mode, k, zero, zero.copy())
        axis = np.asarray(p.displacement, dtype=float) / p.length
        s, s_dot = rest_to_rest(t - p.start, p.length, p.speed, p.accel_time)
        return ScheduleSample(p.mode, k, s * axis, s_dot * axis)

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


def check_feet(schedules: dict[str, ContactSchedule], feet: Sequence[str]) -> None:
    """Refuse two feet sliding at the same time (the robot would stand on nothing fixed).

    Args:
        schedules: Contact name -> its schedule.
        feet: The names of the sole contacts.

    Raises:
        InputError: naming the second foot's phase.
    """
    moves: list[tuple[float, float, str, int]] = []
    for name in feet:
        s = schedules.get(name)
        if s is None:
            continue
        for i, p in enumerate(s.phases):
            if p.mode == "sliding":
                moves.append((p.start, p.start + p.duration, name, i))
    moves.sort()
    for (_a0, a1, a_name, _), (b0, _b1, b_name, j) in itertools.pairwise(moves):
        if b0 < a1 and a_name != b_name:
            raise InputError(
                f"slides from {b0:g} s while {a_name} still slides (until {a1:.3g} s): "
                "one foot at a time may slide, the other stays fixed",
                field=f"contact.{b_name}.phase.{j}",
            )
