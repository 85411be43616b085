"""A sole's schedule: unload it, slide it along the floor, load it again (foot shuffling).

A sole contact's phases (:mod:`balance_sim.control.schedule`) say how it
enters the centroidal QP:

- ``prescribed``: f_z = N (``normal_force``), its tangential force free in
  the static cone. From a fixed phase, f_z goes linearly from the sole's
  planned normal force at the phase's start to N over ``ramp_time``; from a
  prescribed or sliding phase, from that phase's N.
- ``sliding``: f_z = N and the kinetic friction mu N against the sole's
  planned velocity, mu ramped with the move's speed
  (:meth:`~balance_sim.control.schedule.ContactSchedule.friction_share`);
  it follows a prescribed phase (the sole is unloaded before it moves).
- ``fixed``: its wrench free in its cone. After a prescribed or sliding
  phase, the sole stays prescribed while f_z goes linearly from that phase's
  N back to the force it had when it was last fixed, over the fixed phase's
  ``ramp_time``; then it is fixed.

The sole's force is always given while it changes: the CSA and the QP then
move the CoM continuously with it. (A fixed sole under a ramped bound on
f_z is not: the CSA's region keeps the sole's whole polygon, and the QP
balances the bound with the palms' tangential forces, which the hands'
admittance holds at 0; the CoM target then jumped by 67 mm when the bound
gave way to a prescribed force, measured on scenarios/shuffle.toml.)

The sole's task target moves by its schedule's offset in the floor plane
(x, y), its planned velocity fed forward; foot force difference control
tracks the QP's normal forces, the unloaded sole's included.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.contact import ContactMode
from balance_sim.control.schedule import ContactSchedule, check_in_plane
from balance_sim.exceptions import InputError

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class SoleLoad:
    """How a scheduled sole enters the centroidal QP this tick.

    Attributes:
        mode: FIXED, PRESCRIBED or SLIDING.
        normal_force: Prescribed or sliding: its normal force N, N.
        velocity: Its planned velocity, world, m/s (zero unless sliding).
        friction_share: Sliding: the share of mu the QP gets (0 to 1).
    """

    mode: ContactMode
    normal_force: float | None
    velocity: Vec
    friction_share: float


class ScheduledSole:
    """A sole's schedule at run time: its QP load and its target's offset (module docstring).

    Args:
        schedule: The sole's checked schedule (:func:`check_sole`).
        weight: The robot's weight m g, N (half of it: a sole's force before any plan).
        min_speed: Planned speed above which the sole counts as sliding, m/s.
    """

    def __init__(self, schedule: ContactSchedule, weight: float, min_speed: float):
        self.schedule = schedule
        self.weight = float(weight)
        self.min_speed = float(min_speed)
        self._phase = -1
        self._f0 = self._f_fixed = 0.5 * self.weight

    def reset(self) -> None:
        """Start before the first phase."""
        self._phase = -1
        self._f0 = self._f_fixed = 0.5 * self.weight

    def load(self, t: float, planned_fz: float) -> SoleLoad:
        """Return the sole's QP load at ``t`` (s); ``planned_fz``: its last planned f_z, N."""
        s = self.schedule.sample(t)
        fz = planned_fz if math.isfinite(planned_fz) else 0.5 * self.weight
        if s.phase != self._phase:  # a phase starts: the force its ramp starts from
            was_fixed = self._phase < 0 or self.schedule.phases[self._phase].mode == "fixed"
            if was_fixed and s.mode != "fixed":
                self._f_fixed = fz  # what the sole carried standing: it comes back to it
            self._phase = s.phase
            self._f0 = fz
        zero = np.zeros(3)
        if s.phase < 0:
            return SoleLoad(ContactMode.FIXED, None, zero, 0.0)
        p = self.schedule.phases[s.phase]
        prev = self.schedule.phases[s.phase - 1] if s.phase > 0 else None
        a = min(1.0, max(0.0, (t - p.start) / p.ramp_time))
        prev_n = prev.normal_force if prev is not None else None
        if p.mode == "fixed":
            if prev_n is None or a >= 1.0:
                return SoleLoad(ContactMode.FIXED, None, zero, 0.0)
            n = prev_n + a * (self._f_fixed - prev_n)
            return SoleLoad(ContactMode.PRESCRIBED, n, zero, 0.0)
        target = float(p.normal_force if p.normal_force is not None else 0.0)
        start = self._f0 if prev_n is None else prev_n
        n = start + a * (target - start)
        speed = float(np.linalg.norm(s.velocity))
        if p.mode == "sliding" and speed > self.min_speed:
            share = self.schedule.friction_share(t, self.min_speed)
            return SoleLoad(ContactMode.SLIDING, n, s.velocity, share)
        return SoleLoad(ContactMode.PRESCRIBED, n, zero, 0.0)

    def mode_at(self, t: float) -> str:
        """Return the schedule's mode at ``t`` (s)."""
        return self.schedule.sample(t).mode

    def offset(self, t: float) -> tuple[Vec, Vec]:
        """Return the target's offset from where the sole stood and its velocity at ``t``, world."""
        s = self.schedule.sample(t)
        return s.offset, s.velocity


def check_sole(name: str, schedule: ContactSchedule) -> None:
    """Refuse a sole's schedule that the controller cannot run.

    A sole starts fixed; its prescribed and sliding phases give their
    ``normal_force``, its fixed ones none; a sliding phase follows a
    prescribed or sliding one, and a prescribed phase before a move lasts at
    least its ``ramp_time``; a move stays on the floor (no z).

    Raises:
        InputError: naming ``contact.<name>.mode`` or ``contact.<name>.phase.<i>...``.
    """
    if schedule.initial_mode != "fixed":
        raise InputError(
            f"is '{schedule.initial_mode}': a scheduled sole starts 'fixed' (standing)",
            field=f"contact.{name}.mode",
        )
    phases = schedule.phases
    for i, p in enumerate(phases):
        field = f"contact.{name}.phase.{i}"
        if p.mode == "fixed" and p.normal_force is not None:
            raise InputError(
                "is set on a fixed phase: the QP distributes a fixed sole's force; "
                "remove it, or make the phase 'prescribed'",
                field=f"{field}.normal_force",
            )
        if p.mode != "fixed" and p.normal_force is None:
            raise InputError(
                f"is missing: a sole's {p.mode} phase gives its normal force, N",
                field=f"{field}.normal_force",
            )
        check_in_plane(name, i, p, 2, "a sole slides on the floor; allowed (x, y, 0)")
        before = phases[i - 1] if i > 0 else None
        if p.mode == "sliding" and (before is None or before.mode == "fixed"):
            raise InputError(
                "is 'sliding' right after a fixed phase: unload the sole first with a "
                "'prescribed' phase (its normal_force) of at least its ramp_time",
                field=f"{field}.mode",
            )
        if p.mode == "sliding" and before is not None and before.mode == "prescribed":
            if p.start - before.start < before.ramp_time - 1e-9:
                raise InputError(
                    f"is {p.start:g} s, {p.start - before.start:.3g} s after the prescribed "
                    f"phase {i - 1}, shorter than its ramp_time ({before.ramp_time:g} s): the "
                    "sole would slide before it is unloaded",
                    field=f"{field}.start",
                )


def check_feet_apart(schedules: Mapping[str, ContactSchedule]) -> None:
    """Refuse two soles off fixed at once: one sole at a time is unloaded or slides.

    A sole is off fixed from the start of a prescribed or sliding phase to
    the end of the ramp of the fixed phase after it.

    Raises:
        InputError: naming the second sole's phase.
    """
    spans: list[tuple[float, float, str, int]] = []
    for name, s in schedules.items():
        start: tuple[float, int] | None = None
        for i, p in enumerate(s.phases):
            if p.mode != "fixed" and start is None:
                start = (p.start, i)
            elif p.mode == "fixed" and start is not None:
                spans.append((start[0], p.start + p.ramp_time, name, start[1]))
                start = None
        if start is not None:
            spans.append((start[0], math.inf, name, start[1]))
    spans.sort()
    for (_a0, a1, a_name, _), (b0, _b1, b_name, j) in itertools.pairwise(spans):
        if b0 < a1 and a_name != b_name:
            until = "to the end of the run" if math.isinf(a1) else f"until {a1:.3g} s"
            raise InputError(
                f"starts at {b0:g} s while {a_name} is unloaded or sliding ({until}): "
                "one foot at a time, the other stays fixed",
                field=f"contact.{b_name}.phase.{j}",
            )
