"""The palm sensor's check, while its hand reaches or presses: a latched HandFault.

A palm reading is at fault when it is non-finite, stuck (bit-identical
while pressing, :class:`~balance_sim.control.sensor_check.StuckDetector`)
or inconsistent with the feet's horizontal forces
(:class:`~balance_sim.control.sensor_check.ConsistencyCheck`), the last only
once the hand's force target has been steady: while the CoM starts or stops
moving, the body's ``m a`` is a true gap between the palm's and the feet's
horizontal forces, not a sensor's error. The fault latches with the force
the hand applied then; the hand ramps its target from there to 0
(:meth:`HandFault.force_at`) and the palm's law runs on the feet's estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from balance_sim.balance.wrench import Wrench
from balance_sim.control.sensor_check import ConsistencyCheck, StuckDetector
from balance_sim.control.state_machine import State

#: The force target counts as steady once within STEADY_FORCE_TOL (N) of its
#: value STEADY_TIME (s) ago; the consistency check waits for that.
STEADY_FORCE_TOL = 0.5
STEADY_TIME = 1.0


@dataclass(frozen=True)
class HandFault:
    """A latched palm-sensor fault.

    Attributes:
        time: When it latched, s (the controller's clock).
        frozen: The hand force applied then, N (0 unless pressing).
        reason: What the check saw.
    """

    time: float
    frozen: float
    reason: str

    def force_at(self, t: float, rate: float) -> float:
        """Return the safe force target at ``t`` (s): ``frozen`` ramped to 0 at ``rate`` (N/s)."""
        return max(0.0, self.frozen - rate * (t - self.time))


class HandSensorCheck:
    """One palm sensor's detectors and its latched fault.

    Args:
        sensor: The sensor's name (in the messages).
        dt: Control period, s.
        contact_threshold: Normal force that counts as pressing, N.
    """

    def __init__(self, sensor: str, dt: float, contact_threshold: float):
        self.sensor = sensor
        self.contact_threshold = float(contact_threshold)
        self.stuck = StuckDetector()
        self.consistency = ConsistencyCheck(dt)
        self.reset()

    def reset(self) -> None:
        """Forget the readings and the fault."""
        self.stuck.reset()
        self.consistency.reset()
        self.fault: HandFault | None = None
        self._steady_value = 0.0
        self._steady_since = 0.0

    def update(
        self,
        wrench: Wrench,
        finite: bool,
        f_feet: float,
        feet_trusted: bool,
        t: float,
        phase: State,
        applied: float,
        events: list[str],
    ) -> HandFault | None:
        """Check one reading; return the fault (latched now or before), or None.

        Args:
            wrench: The palm's reading, contact frame (z: the normal into the robot).
            finite: Whether every value of ``wrench`` is finite.
            f_feet: The palm's normal force that the feet's horizontal
                forces balance, N (NaN: unknown).
            feet_trusted: Whether the foot sensors may judge the palm.
            t: Time, s.
            phase: The hand's state before this tick.
            applied: The hand force applied at the previous tick, N.
            events: Where the fault's message goes when it latches.
        """
        if abs(applied - self._steady_value) > STEADY_FORCE_TOL:
            self._steady_value = applied
            self._steady_since = t
        steady = t - self._steady_since >= STEADY_TIME
        if self.fault is not None:
            return self.fault
        name = self.sensor
        pressing = phase in (State.PUSH, State.SLIDE)
        f_n = float(wrench.force[2])
        loaded = pressing and finite and f_n >= self.contact_threshold
        why = ""
        if not finite:
            why = f"{name} reads non-finite values"
        elif self.stuck.update((wrench.force, wrench.torque), loaded):
            why = f"{name} stuck: {self.stuck.ticks} identical readings while pressing"
        elif self.consistency.update(
            f_n, f_feet, loaded and steady and math.isfinite(f_feet) and feet_trusted
        ):
            why = (
                f"{name} inconsistent with the feet: it reads {f_n:.1f} N, the feet "
                f"balance {f_feet:.1f} N (gap {self.consistency.gap:.1f} N over "
                f"{self.consistency.window:.1f} s)"
            )
        if why and phase in (State.APPROACH, State.PUSH, State.SLIDE):
            frozen = applied if pressing else 0.0
            self.fault = HandFault(t, frozen, why)
            events.append(
                f"sensor fault: {why}; force target frozen at {frozen:.1f} N and ramped "
                "to 0, palm released, balance kept"
            )
        return self.fault
