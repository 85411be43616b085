"""The hand's normal-force reference: a trapezoid after an approach.

Phases, from t = 0: ``approach`` (reach the wall; no force asked), ``ramp_up``
(0 to the target, linear), ``hold``, ``ramp_down`` (target to 0), ``rest``.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from balance_sim.scenario import ForceProfile


class Phase(StrEnum):
    """Phase of the force profile."""

    APPROACH = "approach"
    RAMP_UP = "ramp_up"
    HOLD = "hold"
    RAMP_DOWN = "ramp_down"
    REST = "rest"


@dataclass(frozen=True)
class ForceReference:
    """f_des(t) of a :class:`~balance_sim.scenario.ForceProfile`.

    Attributes:
        profile: The scenario's profile (target N, phase durations s).
    """

    profile: ForceProfile

    @property
    def t_ramp(self) -> float:
        """Start of the ramp up, s."""
        return self.profile.approach

    @property
    def t_hold(self) -> float:
        """Start of the hold, s."""
        return self.t_ramp + self.profile.ramp_up

    @property
    def t_down(self) -> float:
        """Start of the ramp down, s."""
        return self.t_hold + self.profile.hold

    @property
    def t_rest(self) -> float:
        """Start of the rest (force back to 0), s."""
        return self.t_down + self.profile.ramp_down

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
        if t < self.t_ramp:
            return 0.0
        if t < self.t_hold:
            return p.target * (t - self.t_ramp) / p.ramp_up
        if t < self.t_down:
            return p.target
        if t < self.t_rest:
            return p.target * (1.0 - (t - self.t_down) / p.ramp_down)
        return 0.0
