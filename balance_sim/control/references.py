"""The hand's normal-force reference: a trapezoid after an approach.

Phases, from t = 0: ``approach`` (reach the wall; no force asked), ``ramp_up``
(0 to the target, linear), ``hold``, ``ramp_down`` (target to 0), ``rest``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from balance_sim.control.spec import ForceProfile


class Phase(StrEnum):
    """Phase of the force profile."""

    APPROACH = "approach"
    RAMP_UP = "ramp_up"
    HOLD = "hold"
    RAMP_DOWN = "ramp_down"
    REST = "rest"


@dataclass(frozen=True)
class ForceReference:
    """f_des(t) of a :class:`~balance_sim.control.spec.ForceProfile`.

    Attributes:
        profile: The profile (target N, phase durations s).
    """

    profile: ForceProfile
    #: (t_ramp, t_hold, t_down, t_rest), s: summed once (the profile is frozen),
    #: in the order the properties define them (the same floats)
    _times: tuple[float, float, float, float] = field(
        init=False, repr=False, compare=False, default=(0.0, 0.0, 0.0, 0.0)
    )

    def __post_init__(self) -> None:
        """Sum the phases' start times."""
        p = self.profile
        t_ramp = p.approach
        t_hold = t_ramp + p.ramp_up
        t_down = t_hold + p.hold
        object.__setattr__(self, "_times", (t_ramp, t_hold, t_down, t_down + p.ramp_down))

    @property
    def t_ramp(self) -> float:
        """Start of the ramp up, s."""
        return self._times[0]

    @property
    def t_hold(self) -> float:
        """Start of the hold, s (``t_ramp + ramp_up``)."""
        return self._times[1]

    @property
    def t_down(self) -> float:
        """Start of the ramp down, s (``t_hold + hold``)."""
        return self._times[2]

    @property
    def t_rest(self) -> float:
        """Start of the rest (force back to 0), s (``t_down + ramp_down``)."""
        return self._times[3]

    def phase(self, t: float) -> Phase:
        """Return the phase at time t (s)."""
        if t < self.t_ramp:
            return Phase.APPROACH
        if t < self.t_hold:
            return Phase.RAMP_UP
        if t < self.t_down:
            return Phase.HOLD
        if t < self.t_rest:
            return Phase.RAMP_DOWN
        return Phase.REST

    def force(self, t: float) -> float:
        """Return the desired normal force at time t, N (>= 0)."""
        p = self.profile
        t_ramp, t_hold, t_down, t_rest = self._times
        if t < t_ramp:
            return 0.0
        if t < t_hold:
            return p.target * (t - t_ramp) / p.ramp_up
        if t < t_down:
            return p.target
        if t < t_rest:
            return p.target * (1.0 - (t - t_down) / p.ramp_down)
        return 0.0
