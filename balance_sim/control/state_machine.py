"""The controller's state machine: reach, approach, push, slide, release, rest.

- ``reach``: the palm moves from its posture to the pre-contact pose, a few
  centimetres in front of the wall (``hand.reach_time``).
- ``approach``: the palm moves along the wall normal at ``approach_speed``
  until the measured normal force exceeds the contact threshold.
- ``push``: the admittance tracks the force profile.
- ``slide`` (wiping scenarios only): from ``slide_start`` to ``slide_end``
  the palm, still pressing, follows the wiping path; then back to ``push``.
- ``release``: once the profile is back to 0 (its ``rest`` phase), the palm
  backs off by the standoff distance.
- ``rest``: the palm holds the pre-contact pose.

Every transition is an event string (``"approach -> push (contact detected,
3.4 N)"``) that the controller puts in the telemetry of that tick (the runner
stamps it with the tick's time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum


class State(StrEnum):
    """Controller state."""

    REACH = "reach"
    APPROACH = "approach"
    PUSH = "push"
    SLIDE = "slide"
    RELEASE = "release"
    REST = "rest"


@dataclass
class HandStateMachine:
    """Transitions of the hand's task.

    Attributes:
        reach_time: Duration of ``reach``, s.
        contact_threshold: Normal force that counts as contact, N.
        release_time: Duration of ``release`` (standoff / speed), s.
        t_rest: Time at which the force profile is back to 0 for good, s.
        lost_after: Time below half the threshold, while a force above the
            threshold is asked, after which contact counts as lost, s.
        slide_start: Time sliding starts, s; None: never (push only).
        slide_end: Time sliding ends, s.
        entered: Time the current state was entered, s.
        touched: Time the palm first touched the wall (``approach -> push``),
            s; NaN before.
    """

    reach_time: float
    contact_threshold: float
    release_time: float
    t_rest: float
    lost_after: float = 0.2
    slide_start: float | None = None
    slide_end: float = math.inf
    state: State = State.REACH
    entered: float = 0.0
    touched: float = math.nan
    contact_lost: bool = False
    _low_since: float | None = field(default=None, repr=False)

    def reset(self, t: float) -> None:
        """Start in ``reach`` at time t."""
        self.state = State.REACH
        self.entered = t
        self.touched = math.nan
        self.contact_lost = False
        self._low_since = None

    def _go(self, new: State, t: float, why: str, events: list[str]) -> None:
        events.append(f"{self.state.value} -> {new.value} ({why})")
        self.state = new
        self.entered = t

    def update(self, t: float, f_normal: float, f_des: float) -> list[str]:
        """Advance the machine; return the events of this tick.

        Args:
            t: Time, s.
            f_normal: Measured normal force at the palm, N.
            f_des: The force profile's value at t, N.
        """
        events: list[str] = []
        since = t - self.entered
        if self.state is State.REACH and since >= self.reach_time:
            self._go(State.APPROACH, t, "pre-contact pose reached", events)
        elif self.state is State.APPROACH and f_normal >= self.contact_threshold:
            self._go(State.PUSH, t, f"contact detected, {f_normal:.1f} N", events)
            self.touched = t
        elif self.state in (State.PUSH, State.SLIDE):
            if t >= self.t_rest:
                self._go(State.RELEASE, t, "force profile back to 0", events)
            elif (
                self.state is State.PUSH
                and self.slide_start is not None
                and self.slide_start <= t < self.slide_end
            ):
                self._go(State.SLIDE, t, "sliding starts", events)
            elif self.state is State.SLIDE and t >= self.slide_end:
                self._go(State.PUSH, t, "sliding ends", events)
            elif f_des > self.contact_threshold and f_normal < 0.5 * self.contact_threshold:
                if self._low_since is None:
                    self._low_since = t
                elif not self.contact_lost and t - self._low_since >= self.lost_after:
                    self.contact_lost = True
                    events.append(f"contact lost ({f_normal:.1f} N)")
            else:
                self._low_since = None
                if self.contact_lost and f_normal >= self.contact_threshold:
                    self.contact_lost = False
                    events.append(f"contact regained ({f_normal:.1f} N)")
        elif self.state is State.RELEASE and since >= self.release_time:
            self._go(State.REST, t, "palm backed off", events)
        return events
