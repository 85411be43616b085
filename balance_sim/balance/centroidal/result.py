"""The centroidal QP's answer: a status, the CoM and the wrenches, and their residuals.

A result is its own post-mortem: it keeps the problem and the solver's
point (:class:`~balance_sim.balance.centroidal.backends.solution.Solution`),
and :attr:`CentroidalResult.residuals` recomputes Newton-Euler, the modes
and the cones from the contacts in the world frame, without the QP's maps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from balance_sim.balance.centroidal.backends.solution import Solution
from balance_sim.balance.centroidal.problem import Array, CentroidalProblem, CentroidalSettings
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.wrench import Wrench
from balance_sim.balance.wrench_cone import cone_rows_world
from balance_sim.exceptions import InfeasibleError, SolverError

#: Tolerance on the residuals of a solution, N, N m or m.
RESIDUAL_TOL = 1e-6


class QPStatus(StrEnum):
    """Outcome of a centroidal QP.

    Attributes:
        SOLVED: A solution whose residuals pass :data:`RESIDUAL_TOL`.
        INFEASIBLE: The constraints have no solution (an LP says so, or a
            prescribed normal force is outside its bounds, or the CoM
            support area behind the default desired CoM is empty): the
            stance has no static equilibrium with these modes and forces.
        FAILED: The constraints have a solution but neither proxsuite nor
            daqp found one.
    """

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


@dataclass(frozen=True)
class CentroidalResiduals:
    """Residuals of a CoM and wrenches, recomputed from the contacts in world frame.

    Attributes:
        newton_euler: Largest absolute Newton-Euler residual, N or N m.
        equality: Largest absolute residual of the mode equalities (prescribed
            normal force, sliding force and yaw torque), N or N m.
        inequality: Largest violation of an inequality (cone rows, normal-force
            bounds, sliding CoP, CoM box), >= 0, N, N m or m.
    """

    newton_euler: float
    equality: float
    inequality: float

    def ok(self, tol: float = RESIDUAL_TOL) -> bool:
        """Return whether every residual is within ``tol``."""
        return max(self.newton_euler, self.equality, self.inequality) <= tol


def contact_residuals(
    contacts: Sequence[Contact],
    wrenches: dict[str, Wrench],
    com: ArrayLike,
    mass: float,
    gravity: float = 9.81,
    com_bounds: ArrayLike | None = None,
) -> CentroidalResiduals:
    """Return the residuals of a CoM (x, y, z), m, and world wrenches about the contact points.

    Checked against Newton-Euler about the origin, the world-frame cone rows
    (:func:`~balance_sim.balance.wrench_cone.cone_rows_world`), the modes and
    the CoM box [[xmin, xmax], [ymin, ymax]] (m), if any.
    """
    mg = mass * gravity
    c = np.asarray(com, dtype=float)
    total = np.zeros(6)
    eq = ineq = 0.0
    for contact in contacts:
        w = wrenches[contact.name]
        f, tau = np.asarray(w.force), np.asarray(w.torque)
        total[:3] += f
        total[3:] += np.cross(contact.position, f) + tau
        R = contact.rotation
        f_loc, t_loc = R.T @ f, R.T @ tau
        if contact.mode is ContactMode.SLIDING:
            N = float(contact.normal_force or 0.0)
            sliding, s = contact.sliding_force(), contact.sliding_direction_local
            assert sliding is not None and s is not None  # a sliding contact has both
            eq = max(eq, float(np.max(np.abs(f - sliding))))
            eq = max(eq, abs(t_loc[2] - contact.friction * (s[0] * t_loc[0] + s[1] * t_loc[1])))
            ineq = max(
                ineq,
                abs(t_loc[0]) - contact.half_width * N,
                abs(t_loc[1]) - contact.half_length * N,
            )
            continue
        ineq = max(ineq, float(np.max(cone_rows_world(contact) @ np.concatenate([f, tau]))))
        if contact.mode is ContactMode.PRESCRIBED:
            eq = max(eq, abs(f_loc[2] - float(contact.normal_force or 0.0)))
        ineq = max(ineq, contact.min_normal_force - f_loc[2])
        if contact.max_normal_force is not None:
            ineq = max(ineq, f_loc[2] - contact.max_normal_force)
    target = np.array([0.0, 0.0, mg, mg * c[1], -mg * c[0], 0.0])
    ne = float(np.max(np.abs(total - target)))
    if com_bounds is not None:
        bx = np.asarray(com_bounds, dtype=float)
        ineq = max(ineq, bx[0, 0] - c[0], c[0] - bx[0, 1], bx[1, 0] - c[1], c[1] - bx[1, 1])
    return CentroidalResiduals(newton_euler=ne, equality=eq, inequality=max(0.0, ineq))


@dataclass
class CentroidalResult:
    """A solution of the centroidal QP, or the reason there is none.

    The CoM and the wrenches are read off the solution point when first
    asked for (:attr:`com`, :attr:`wrenches`).

    Attributes:
        status: See :class:`QPStatus`; only ``solved`` carries a solution.
        com_des: The desired CoM (x, y), m; NaN when none could be found.
        contacts: The contacts the QP was built for.
        settings: Mass, gravity, CoM height, box and weights.
        problem: The QP (None when no desired CoM could be found).
        solution: The point returned, with its multipliers (None unless solved).
        message: Why the status is not ``solved`` (empty otherwise).
        solver: Which path answered: ``"active-set"`` (the previous tick's
            active set, certified), ``"proxsuite"`` (the solver of record) or
            ``"daqp"`` (when proxsuite found no solution of a feasible
            problem); empty when no solver ran.
        polished: Whether the point is the certified KKT point of an active
            set (always on the active-set path; after proxsuite, unless
            neither its active set nor daqp's certified).
        iterations: proxsuite's iterations (0 on the active-set path).
        build_time_us: Wall-clock time of the build, us.
        solve_time_us: Wall-clock time of the solve and of deciding the status, us.
    """

    status: QPStatus
    com_des: Array
    contacts: tuple[Contact, ...]
    settings: CentroidalSettings
    problem: CentroidalProblem | None = field(default=None, repr=False)
    solution: Solution | None = field(default=None, repr=False)
    message: str = ""
    solver: str = ""
    polished: bool = False
    iterations: int = 0
    build_time_us: float = 0.0
    solve_time_us: float = 0.0

    @cached_property
    def com(self) -> Array:
        """CoM (x, y, z), m; NaN unless solved."""
        if not self.ok or self.problem is None or self.solution is None:
            return np.full(3, math.nan)
        return self.problem.com(self.solution.x)

    @cached_property
    def radius(self) -> float:
        """The Chebyshev radius, m: NaN without a solution or outside the Chebyshev objective."""
        if self.solution is None or self.problem is None:
            return math.nan
        return self.problem.radius(self.solution.x)

    @cached_property
    def wrenches(self) -> dict[str, Wrench]:
        """World wrench about each contact point, by name (N, N m); empty unless solved."""
        if not self.ok or self.problem is None or self.solution is None:
            return {}
        return self.problem.wrenches(self.solution.x)

    @property
    def ok(self) -> bool:
        """True when the status is ``solved``."""
        return self.status is QPStatus.SOLVED

    @property
    def total_time_us(self) -> float:
        """Build plus solve time, us."""
        return self.build_time_us + self.solve_time_us

    @cached_property
    def residuals(self) -> CentroidalResiduals:
        """Residuals recomputed from the contacts (NaN when not solved)."""
        if not self.ok:
            return CentroidalResiduals(math.nan, math.nan, math.nan)
        s = self.settings
        return contact_residuals(
            self.contacts, self.wrenches, self.com, s.mass, s.gravity, s.com_bounds
        )

    def check(self, tol: float = RESIDUAL_TOL) -> None:
        """Raise unless the result is solved and its residuals are within ``tol``.

        Raises:
            InfeasibleError: the status is ``infeasible``.
            SolverError: the status is ``failed``, or a residual exceeds ``tol``.
            Both carry the problem and this result.
        """
        if self.status is QPStatus.INFEASIBLE:
            raise InfeasibleError(f"centroidal QP infeasible: {self.message}", self.problem, self)
        if not self.ok:
            raise SolverError(
                f"centroidal QP {self.status.value}: {self.message}", self.problem, self
            )
        r = self.residuals
        if not r.ok(tol):
            raise SolverError(
                f"centroidal QP solution fails its own check (tolerance {tol:g}): "
                f"Newton-Euler {r.newton_euler:.3g}, equalities {r.equality:.3g}, "
                f"inequalities {r.inequality:.3g}",
                self.problem,
                self,
            )

    def as_dict(self) -> dict[str, object]:
        """Return the JSON form: status, com, wrenches, solve_time_us (build and solve)."""
        return {
            "status": self.status.value,
            "com": [float(v) for v in self.com] if self.ok else [],
            "wrenches": {
                name: {"force": w.force.tolist(), "torque": w.torque.tolist()}
                for name, w in self.wrenches.items()
            },
            "solve_time_us": self.total_time_us,
        }
