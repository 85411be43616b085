"""Where the CoM goes and how the soles share the load: the controller's CoM strategy.

A strategy answers, every tick, with a :class:`ComPlan`: the CoM target
(x, y; its height is held), the vertical force each sole should carry (foot
force difference control tracks the split) and the contact wrenches it
planned, for a desired hand normal force.

- :class:`CentroidalQPStrategy` (the paper): the CoM desired at the centroid
  of the CoM support area of the current contacts, then the centroidal QP
  (:mod:`balance_sim.balance.centroidal`) for the CoM and the contact
  wrenches. With ``com_target = "chebyshev"`` the CoM is desired at the
  centre of the largest disc in the exact region and the QP also maximises
  the radius of a ball of balanced CoM positions
  (:mod:`balance_sim.balance.centroidal.chebyshev`). It reports
  ``csa_margin_m``, the signed distance of the QP's CoM (before the
  controller's smoothing) to the boundary of the exact region of the current
  contacts (> 0 inside, -inf when the region is empty), every tick with the
  Chebyshev target (its CoM target is that region's centre) and every
  :data:`MARGIN_TICKS` ticks with the centroid (the exact region is a
  projection, dearer than the rest of the tick; other ticks: absent), and
  ``com_radius_m``, the QP's radius (NaN for the centroid). A hand force
  that the robot cannot balance falls back to the largest one it can
  (:class:`~balance_sim.control.force_limit.ForceLimit`), status
  ``infeasible``; a CSA or a QP without an answer holds the last plan, status
  ``infeasible``.
- :class:`FixedComStrategy` (the baseline): the CoM held where it started,
  the measured vertical load split evenly between the soles.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance import polygon
from balance_sim.balance.centroidal import CentroidalQP, QPStatus
from balance_sim.balance.contact import Contact
from balance_sim.balance.support_area import SupportArea, support_area
from balance_sim.balance.wrench import Wrench
from balance_sim.control.config import ControllerConfig
from balance_sim.control.contact_set import ContactSet, HandGroup
from balance_sim.control.force_limit import ForceLimit
from balance_sim.control.interface import ControllerStatus, Telemetry
from balance_sim.exceptions import AssumptionError
from balance_sim.robot.state import RobotState

Vec = NDArray[np.float64]

#: Smallest hand force, N, that enters the centroidal QP as a contact. Below it
#: (the first ticks of the preload's ramp) the palm would move the CoM target
#: by h F / (m g) < 0.3 mm, and a prescribed contact pressing with ~1e-5 N has
#: friction rows that all but meet at one point, an ill-conditioned problem
#: whose answer's last bits the solver does not reproduce run to run.
MIN_PALM_QP_FORCE_N = 0.1


@dataclass
class ComPlan:
    """A strategy's answer at one tick.

    Attributes:
        com: CoM target (x, y), world, m (before the smoothing).
        sole_forces: Desired vertical force of the floor on each sole, by site, N.
        wrenches: Planned contact wrenches by contact name (world, about the
            contact point); empty without a QP.
        support: The CoM support area's vertices (N, 2) in use, or None.
        hand_force: The hand normal force planned for, N (the desired one, or
            the largest one balanced when that is lower).
        status: OK, or INFEASIBLE (a limited force, or a plan held).
    """

    com: Vec
    sole_forces: dict[str, float]
    wrenches: dict[str, Wrench] = field(default_factory=dict)
    support: NDArray[np.float64] | None = None
    hand_force: float = 0.0
    status: ControllerStatus = ControllerStatus.OK


#: Builds the hand's contact pressing with a given normal force (N); with
#: several hands, their group pressing with that total (their shares kept).
HandContact = Callable[[float], Contact | HandGroup]


class ComStrategy(Protocol):
    """Chooses the CoM target and the soles' split."""

    def reset(self, state: RobotState, sole_forces: Mapping[str, float]) -> None:
        """Start from the robot standing in ``state`` with this vertical split (N)."""
        ...

    def plan(
        self,
        state: RobotState,
        contacts: ContactSet,
        hand: HandContact,
        hand_force: float,
        telemetry: Telemetry,
    ) -> ComPlan:
        """Return this tick's plan for a desired hand normal force (N, 0: no hand contact)."""
        ...


class FixedComStrategy:
    """The baseline: the CoM held at its initial value, the measured load split evenly."""

    def __init__(self) -> None:
        self._com0 = np.zeros(2)

    def reset(self, state: RobotState, sole_forces: Mapping[str, float]) -> None:
        """Hold the CoM of ``state``."""
        self._com0 = np.array(state.com, dtype=float)[:2]

    def plan(
        self,
        state: RobotState,
        contacts: ContactSet,
        hand: HandContact,
        hand_force: float,
        telemetry: Telemetry,
    ) -> ComPlan:
        """Return the initial CoM and half the soles' measured vertical load each."""
        sites = contacts.feet_specs
        total = sum(state.sole_forces.get(s, 0.0) for s in sites)
        if not math.isfinite(total):
            total = 0.0
        return ComPlan(self._com0.copy(), {s: 0.5 * total for s in sites}, hand_force=hand_force)


#: Ticks between two samples of the CoM's margin in the exact region with
#: the centroid target (20: 10 Hz at 200 Hz).
MARGIN_TICKS = 20


class CentroidalQPStrategy:
    """The paper's: the CoM at the support area's centre, balanced by the centroidal QP.

    Args:
        mass: Robot mass, kg.
        gravity: Gravity's magnitude, m/s^2.
        config: The controller's settings (``csa_method``, ``com_target``,
            ``com_reach``, ``qp_com_weight``, ``qp_radius_weight``, ``cop_margin``).
    """

    def __init__(self, mass: float, gravity: float, config: ControllerConfig):
        self.mass = mass
        self.gravity = gravity
        self.config = config
        self.com_bounds = np.zeros((2, 2))
        self.qp: CentroidalQP | None = None
        self.limiter: ForceLimit | None = None
        self._plan = ComPlan(np.zeros(2), {})
        self._last_ok = True
        self._limited = False
        #: the last support area: (its contacts, the area, its desired CoM, the exact region)
        self._memo: tuple[tuple[Contact, ...], SupportArea, Vec, SupportArea | None] | None = None
        self._ticks = 0

    def reset(self, state: RobotState, sole_forces: Mapping[str, float]) -> None:
        """Centre the reachable-CoM box (``com_reach``) on the CoM of ``state``."""
        reach = self.config.com_reach
        c0 = np.asarray(state.com, dtype=float)
        self.com_bounds = np.array([[c0[0] - reach, c0[0] + reach], [c0[1] - reach, c0[1] + reach]])
        height = float(state.com[2])
        self.qp = CentroidalQP(
            self.mass,
            gravity=self.gravity,
            com_height=height,
            com_bounds=self.com_bounds,
            com_weight=self.config.qp_com_weight,
            chebyshev=self.config.com_target == "chebyshev",
            radius_weight=self.config.qp_radius_weight,
        )
        probe = CentroidalQP(
            self.mass, gravity=self.gravity, com_height=height, com_bounds=self.com_bounds
        )
        self.limiter = ForceLimit(probe, cop_margin=self.config.cop_margin)
        self._plan = ComPlan(c0[:2].copy(), dict(sole_forces))
        self._last_ok = True
        self._limited = False
        self._memo = None
        self._ticks = 0

    def plan(
        self,
        state: RobotState,
        contacts: ContactSet,
        hand: HandContact,
        hand_force: float,
        telemetry: Telemetry,
    ) -> ComPlan:
        """Return the QP's plan, or the last one held (status INFEASIBLE) when it has none."""
        assert self.qp is not None and self.limiter is not None, "call reset first"
        t0 = time.perf_counter()
        stance = contacts.feet(state)
        applied = hand_force
        if hand_force > 0.0:
            palm = hand(hand_force)
            applied = self.limiter.update(stance, palm, hand_force)
            self._log_limit(telemetry, hand_force, applied)
            if applied < hand_force:
                # the same contact pressing less (its pose, mode and sliding
                # direction do not depend on the force)
                palm = palm.with_normal_force(applied)
            if isinstance(palm, HandGroup):
                stance.extend(
                    c for c in palm.contacts if (c.normal_force or 0.0) >= MIN_PALM_QP_FORCE_N
                )
            elif applied >= MIN_PALM_QP_FORCE_N:
                stance.append(palm)
        elif self._limited:
            self._log_limit(telemetry, hand_force, hand_force)
        memo = self._memo
        cfg = self.config
        sample = self._ticks % MARGIN_TICKS == 0 or cfg.com_target == "chebyshev"
        self._ticks += 1
        if memo is not None and _same_objects(memo[0], stance):
            area, com_des, exact = memo[1], memo[2].copy(), memo[3]  # the same (frozen) contacts
            if exact is None and sample:
                exact = support_area(stance, self.mass, self.gravity, method="exact")
                self._memo = (memo[0], area, memo[2], exact)
        else:
            exact = (
                support_area(stance, self.mass, self.gravity, method="exact") if sample else None
            )
            if cfg.com_target == "chebyshev":
                assert exact is not None
                area = exact
            else:
                try:
                    area = support_area(stance, self.mass, self.gravity, method=cfg.csa_method)
                except AssumptionError as exc:  # the paper's CSA outside its assumptions
                    return self._hold(telemetry, t0, applied, f"CoM support area: {exc}")
            if area.is_empty:
                self._margin(telemetry, exact if sample else None, self._plan.com)
                return self._hold(telemetry, t0, applied, "CoM support area empty")
            com_des = area.centroid() if cfg.com_target == "centroid" else area.chebyshev_center()
            self._memo = (tuple(stance), area, com_des.copy(), exact)
        self._plan.support = area.vertices
        result = self.qp.solve_contacts(stance, com_des)
        telemetry.qp_status = _QP_STATUS_NAME[result.status]
        telemetry.qp_time_us = (time.perf_counter() - t0) * 1e6
        telemetry.scalars["com_radius_m"] = result.radius
        com_x, com_y = result.com.tolist()[:2]
        if not result.ok or not (math.isfinite(com_x) and math.isfinite(com_y)):
            self._margin(telemetry, exact if sample else None, self._plan.com)
            return self._held(
                telemetry, applied, f"centroidal QP {result.status.value}: {result.message}"
            )
        self._margin(telemetry, exact if sample else None, (com_x, com_y))
        if not self._last_ok:
            telemetry.events.append("centroidal QP solved")
        self._last_ok = True
        sole_forces = dict(self._plan.sole_forces)
        wrenches = result.wrenches
        for site, spec in contacts.feet_specs.items():
            w = wrenches.get(spec.name)
            if w is not None:
                sole_forces[site] = float(w.force[2])
        status = ControllerStatus.INFEASIBLE if self._limited else ControllerStatus.OK
        self._plan = ComPlan(
            np.array([com_x, com_y]), sole_forces, wrenches, area.vertices, applied, status
        )
        return self._plan

    @staticmethod
    def _margin(telemetry: Telemetry, exact: SupportArea | None, com: Any) -> None:
        """Report ``csa_margin_m`` of ``com`` in ``exact`` (-inf: empty; nothing without it)."""
        if exact is None:
            return
        margin = polygon.signed_margin(exact.vertices, com) if not exact.is_empty else -math.inf
        telemetry.scalars["csa_margin_m"] = margin

    def _hold(self, telemetry: Telemetry, t0: float, applied: float, message: str) -> ComPlan:
        """Report a CSA without an answer, then hold the last plan."""
        telemetry.qp_status = "infeasible"
        telemetry.qp_time_us = (time.perf_counter() - t0) * 1e6
        return self._held(telemetry, applied, message)

    def _held(self, telemetry: Telemetry, applied: float, message: str) -> ComPlan:
        """Hold the last plan; log the message when the fault starts."""
        if self._last_ok:
            telemetry.events.append(f"{message}; CoM target and feet split held")
        self._last_ok = False
        plan = self._plan
        return ComPlan(
            plan.com,
            plan.sole_forces,
            plan.wrenches,
            plan.support,
            applied,
            ControllerStatus.INFEASIBLE,
        )

    def _log_limit(self, telemetry: Telemetry, f_des: float, f_use: float) -> None:
        """Log when the fallback to the force limit starts and ends; report the limit."""
        assert self.limiter is not None
        limited = f_use < f_des
        if limited and not self._limited:
            telemetry.events.append(
                f"hand force target {f_des:.1f} N infeasible (centroidal QP with "
                f"{self.limiter.cop_margin * 1000:.0f} mm CoP margin and the reachable CoM): "
                f"falling back to the largest force balanced, {f_use:.1f} N "
                f"({self.limiter.probes} probes)"
            )
        elif self._limited and not limited:
            telemetry.events.append(f"hand force target {f_des:.1f} N feasible again")
        self._limited = limited
        limit = self.limiter.limit
        telemetry.scalars["force_limit_N"] = limit if math.isfinite(limit) else math.nan
        telemetry.scalars["force_applied_N"] = f_use


#: Each QP status's name, for the telemetry.
_QP_STATUS_NAME = {status: status.value for status in QPStatus}


def _same_objects(a: tuple[Contact, ...], b: list[Contact]) -> bool:
    """Tell whether a and b hold the very same objects, in the same order."""
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))
