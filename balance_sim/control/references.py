"""The hand's normal-force reference: a trapezoid after an approach.

Phases, from t = 0: ``approach`` (reach the wall; no force asked), ``ramp_up``
(0 to the target, linear), ``hold``, ``ramp_down`` (target to 0), ``rest``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from balance_sim.control.spec import ForceProfile


@dataclass(frozen=True)
class ForceReference:
    """f_des(t) of a :class:`~balance_sim.control.spec.ForceProfile`.

    Attributes:
        profile: The profile (target N, phase durations s).
        starts: Start of the ramp up, the hold, the ramp down and the rest, s.
    """

    profile: ForceProfile
    starts: tuple[float, float, float, float] = field(init=False, compare=False)

    def __post_init__(self) -> None:
        """Sum the phases' start times."""
        p = self.profile
        t_ramp = p.approach
        t_hold = t_ramp + p.ramp_up
        t_down = t_hold + p.hold
        object.__setattr__(self, "starts", (t_ramp, t_hold, t_down, t_down + p.ramp_down))

    @property
    def t_rest(self) -> float:
        """Start of the rest (force back to 0 for good), s."""
        return self.starts[3]

    def force(self, t: float) -> float:
        """Return the desired normal force at time t, N (>= 0)."""
        p = self.profile
        t_ramp, t_hold, t_down, t_rest = self.starts
        if t < t_ramp:
            return 0.0
        if t < t_hold:
            return p.target * (t - t_ramp) / p.ramp_up
        if t < t_down:
            return p.target
        if t < t_rest:
            return p.target * (1.0 - (t - t_down) / p.ramp_down)
        return 0.0
