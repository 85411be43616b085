"""The largest hand force the robot can balance: bisection on the centroidal QP's feasibility.

A pushing target beyond what the feet's friction, the feet's CoP or the
reachable CoM can balance makes the centroidal QP infeasible. The controller
then falls back to the largest normal force it can balance, found by
bisection over the palm's prescribed normal force with the QP's feasibility
(:class:`ForceLimit`), once when the target first becomes infeasible; after
that the limit is tracked: every tick the probe is solved at the limit
(a feasible, warm-started solve), and a limit that turned infeasible (the
palm or the feet moved) is bisected again below it.

The probe is a separate :class:`~balance_sim.balance.centroidal.CentroidalQP`
on conservative contacts, so that the force it grants can be held by the real
robot and not only by the QP's model of it:

- the soles shrunk by ``cop_margin`` on every side (the CoP keeps that much
  margin to the sole's edges: a CoP at the heel's edge is the edge of tipping);
- the palm without friction (the controller regulates only the palm's normal
  force: its tangential force is not commanded, so the probe must not count
  on the wall carrying part of the weight);
- several hands (a :class:`~balance_sim.control.contact_set.HandGroup`):
  the force is their total, each hand pressing its share of it; the verified
  forces are forgotten when the shares change (another ray of forces);
- the same reachable-CoM box as the controller's QP.

A probe is the probe QP's
:meth:`~balance_sim.balance.centroidal.CentroidalQP.feasible`. A target at
or below the largest force already balanced on the same soles is not probed
(a steady hold asks nothing).

A ramping target would otherwise be probed every tick (it always exceeds
the force verified at the previous tick). So, once a force has been
verified on the current soles, a target above it is probed ``lookahead``
times higher (``LOOKAHEAD``): if that force balances, every
target up to it is granted without a probe, so a ramp costs a logarithmic
number of probes. The set of prescribed palm forces that the probe
balances is an interval (the probe's constraints are linear in the force,
so its feasible set is a polyhedron and its projection on the force
convex), as the bisection and the verified force already assume: a target
between two balanced forces is balanced. A look-ahead that fails is
remembered (``_ahead_failed``) and the target itself is then probed, as
without the look-ahead, so the limit found is the same.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from balance_sim.balance.centroidal import CentroidalQP
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.control.contact_set import HandGroup

#: The hand(s) a limit is found for: one palm contact, or several scaled together.
Palms = Contact | HandGroup

#: Factor of the look-ahead probe above a ramping target: a ramp from 1 N to
#: 300 N costs about log(300) / log(1.25) = 26 probes instead of one per tick.
LOOKAHEAD = 1.25

#: Ticks between two probes above a tracked limit (100: 0.5 s at 200 Hz). A
#: limit found in a worse posture (the palm higher, the CoM box or the soles
#: changed) rises back when the robot can balance more: every RECHECK_TICKS
#: ticks at the limit, the probe tries ``LOOKAHEAD`` times the limit (or the
#: target, if lower) and bisects up to it.
RECHECK_TICKS = 100

#: Palm displacement, m, after which the forces verified are probed again:
#: the limit scales as 1 / (palm height), so 1 cm at 1.1 m changes it by
#: under 1 %, about the bisection's 1 N tolerance at 100 N.
PALM_MOVE_TOL = 0.01


def conservative_foot(c: Contact, cop_margin: float) -> Contact:
    """Return a sole contact shrunk by ``cop_margin`` (m) on every side."""
    return dataclasses.replace(
        c,
        half_length=max(1e-3, c.half_length - cop_margin),
        half_width=max(1e-3, c.half_width - cop_margin),
    )


def frictionless_palm(c: Contact, force: float) -> Contact:
    """Return the palm as a prescribed, frictionless contact pressing with ``force`` (N)."""
    return Contact(
        name=c.name,
        position=c.position,
        rotation=c.rotation,
        half_length=c.half_length,
        half_width=c.half_width,
        friction=0.0,
        mode=ContactMode.PRESCRIBED,
        normal_force=float(force),
    )


@dataclasses.dataclass
class ForceLimit:
    """Tracks the largest palm normal force that the probe QP can balance.

    Attributes:
        probe: The probe QP (same mass, gravity and CoM bounds as the controller's).
        cop_margin: CoP margin to the soles' edges, m.
        tolerance: Bisection tolerance, N.
        limit: The tracked limit, N; inf while no target was found infeasible.
        probes: Number of probe solves so far (for the telemetry).
        verified: Largest force the probe balanced on the current sole
            contacts and about the current palm position (within
            :data:`PALM_MOVE_TOL`), N: a target below it is not probed again
            (a steady hold costs nothing).
        recheck_ticks: Ticks at the limit between two tries above it
            (:data:`RECHECK_TICKS`; 0: the limit never rises).
    """

    probe: CentroidalQP
    cop_margin: float = 0.03
    tolerance: float = 1.0
    limit: float = math.inf
    probes: int = 0
    verified: float = 0.0
    lookahead: float = LOOKAHEAD
    recheck_ticks: int = RECHECK_TICKS
    _ahead_failed: float = math.inf
    _at_limit: int = 0
    _palm_ref: tuple[float, ...] | None = None
    _feet_key: tuple[int, ...] = ()
    _feet: list[Contact] = dataclasses.field(default_factory=list)

    def reset(self) -> None:
        """Forget the limit."""
        self.limit = math.inf
        self.verified = 0.0
        self._ahead_failed = math.inf
        self._at_limit = 0
        self._palm_ref = None

    def feasible(self, feet: Sequence[Contact], palm: Palms, force: float) -> bool:
        """Tell whether the probe balances ``force`` (N) on the palm(s) with these feet."""
        self.probes += 1
        self._use_feet(feet)
        if isinstance(palm, HandGroup):
            pairs = zip(palm.contacts, palm.forces_at(force), strict=True)
            contacts = [*self._feet, *(frictionless_palm(c, f) for c, f in pairs)]
        else:
            contacts = [*self._feet, frictionless_palm(palm, force)]
        centre = np.mean([c.position[:2] for c in feet], axis=0)
        ok = self.probe.feasible(contacts, centre)
        if ok:
            self.verified = max(self.verified, float(force))
        return ok

    def _use_feet(self, feet: Sequence[Contact]) -> None:
        key = tuple(map(id, feet))
        if key != self._feet_key:  # the same sole objects: the probe reuses their rows
            self._feet_key = key
            self._feet = [conservative_foot(c, self.cop_margin) for c in feet]
            self.verified = 0.0
            self._ahead_failed = math.inf

    def _use_palm(self, palm: Palms) -> None:
        """Forget the verified forces when a palm moved by more than PALM_MOVE_TOL.

        For several hands, also when their shares of the force changed.
        """
        if isinstance(palm, HandGroup):
            key = tuple(x for c in palm.contacts for x in c.position.tolist())
            weights = palm.weights
            ref = self._palm_ref
            n = len(key)
            if (
                ref is None
                or len(ref) != n + len(weights)
                or ref[n:] != weights
                or max(abs(a - b) for a, b in zip(key, ref[:n], strict=True)) > PALM_MOVE_TOL
            ):
                self._palm_ref = (*key, *weights)
                self.verified = 0.0
                self._ahead_failed = math.inf
            return
        x, y, z = palm.position.tolist()
        ref = self._palm_ref
        if (
            ref is None
            or len(ref) != 3
            or max(abs(x - ref[0]), abs(y - ref[1]), abs(z - ref[2])) > PALM_MOVE_TOL
        ):
            self._palm_ref = (x, y, z)
            self.verified = 0.0
            self._ahead_failed = math.inf

    def update(self, feet: Sequence[Contact], palm: Palms, target: float) -> float:
        """Return the force to apply for ``target`` (N): the target, or the limit below it.

        Args:
            feet: The fixed sole contacts of this tick.
            palm: The palm's contact (its normal force is replaced).
            target: The desired normal force, N.
        """
        if target <= 0.0:
            return target
        self._use_feet(feet)
        self._use_palm(palm)
        if target <= self.verified:  # already balanced by the probe on these feet
            return target
        if target < self.limit:
            if math.isfinite(self.limit) or self._ahead(feet, palm, target):
                return target
            if self.feasible(feet, palm, target):
                return target
            self.limit = self._bisect(feet, palm, 0.0, target)
            return self.limit
        if self.limit <= self.verified or self.feasible(feet, palm, self.limit):
            self._at_limit += 1
            if self.recheck_ticks > 0 and self._at_limit >= self.recheck_ticks:
                self._at_limit = 0
                self._rise(feet, palm, target)
            return min(target, self.limit)
        self.limit = self._bisect(feet, palm, 0.0, self.limit)
        return self.limit

    def _rise(self, feet: Sequence[Contact], palm: Palms, target: float) -> None:
        """Raise a balanced limit towards ``target`` when more force balances now."""
        hi = min(target, self.lookahead * self.limit) if self.limit > 0.0 else target
        if hi <= self.limit:
            return
        if self.feasible(feet, palm, hi):
            # the target itself balances: no longer limited (a higher one is probed anew)
            self.limit = math.inf if hi >= target else hi
            return
        self.limit = max(self.limit, self._bisect(feet, palm, self.limit, hi))

    def _ahead(self, feet: Sequence[Contact], palm: Palms, target: float) -> bool:
        """Probe ``lookahead * target`` (N) when a lower force is verified; True if it balances."""
        if self.verified <= 0.0:
            return False  # nothing verified on these soles yet: probe the target itself
        ahead = self.lookahead * target
        if ahead >= self._ahead_failed:
            return False
        if self.feasible(feet, palm, ahead):
            return True
        self._ahead_failed = ahead
        return False

    def _bisect(self, feet: Sequence[Contact], palm: Palms, lo: float, hi: float) -> float:
        """Return the largest feasible force in [lo, hi] to ``tolerance`` (hi known infeasible)."""
        if not self.feasible(feet, palm, lo):
            return 0.0
        while hi - lo > self.tolerance:
            mid = 0.5 * (lo + hi)
            if self.feasible(feet, palm, mid):
                lo = mid
            else:
                hi = mid
        return lo
