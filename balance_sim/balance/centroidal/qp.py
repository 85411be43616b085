"""The centroidal QP a controller keeps across ticks (the paper's Sec. III-D).

Per tick, :meth:`CentroidalQP.solve_contacts` builds the QP from scratch
(:func:`~balance_sim.balance.centroidal.build.build_problem`) and answers
it on the previous tick's active set when that set's KKT point is
certified (:mod:`~balance_sim.balance.centroidal.active_set`). Otherwise
proxsuite solves it, warm-started from the previous tick's point, and its
answer is polished. When proxsuite reports no solution, an LP decides
whether one exists: if not the status is ``infeasible``, else daqp solves
it and, failing that, the status is ``failed``. An infeasible problem gets
a status, never an exception. See docs/centroidal-qp.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from balance_sim.balance.centroidal import backends
from balance_sim.balance.centroidal.active_set import ActiveSet, polish, solve_on_active_set
from balance_sim.balance.centroidal.backends.solution import Solution
from balance_sim.balance.centroidal.build import build_problem
from balance_sim.balance.centroidal.chebyshev import DEFAULT_RADIUS_WEIGHT, chebyshev_problem
from balance_sim.balance.centroidal.feasibility import lp_feasible
from balance_sim.balance.centroidal.problem import (
    DEFAULT_COM_WEIGHT,
    CentroidalProblem,
    CentroidalSettings,
)
from balance_sim.balance.centroidal.result import RESIDUAL_TOL, CentroidalResult, QPStatus
from balance_sim.balance.contact import Contact
from balance_sim.balance.support_area import ComTarget, desired_com
from balance_sim.exceptions import InputError

#: Why an LP-checked infeasible problem has no solution.
NO_EQUILIBRIUM = (
    "no wrenches satisfy Newton-Euler, the contact modes and the wrench cones: "
    "the stance has no static equilibrium with these forces"
)


class CentroidalQP:
    """The centroidal QP, kept alive across control ticks.

    Typical use, once per tick::

        qp = CentroidalQP(mass=39.0, com_height=0.78)
        result = qp.solve_contacts(contacts, com_des=(0.05, 0.0))
        if result.ok: ...  # result.com, result.wrenches["right_foot"].force

    :meth:`build` and :meth:`solve_problem` are separate, so that a tick's
    QP can be inspected or handed to another backend
    (:func:`~balance_sim.balance.centroidal.backends.solve`).

    Args:
        mass: Robot mass, kg (> 0).
        gravity: m/s^2 (> 0).
        com_height: CoM z reported with the solution, m.
        com_bounds: Optional reachable box [[xmin, xmax], [ymin, ymax]], m.
        com_weight: w_c, m^-2 (see :data:`DEFAULT_COM_WEIGHT`).
        wrench_weight: w_W, per N^2.
        active_set: Answer from the previous tick's active set when it
            certifies; False sends every tick to proxsuite (still polished).
        chebyshev: Maximise the radius of the ball of balanced CoM positions
            (:mod:`~balance_sim.balance.centroidal.chebyshev`); the desired
            CoM then only breaks ties.
        radius_weight: w_r of the Chebyshev objective, m^-1.

    Raises:
        InputError: a setting out of its range.
    """

    def __init__(
        self,
        mass: float,
        *,
        gravity: float = 9.81,
        com_height: float = 0.78,
        com_bounds: ArrayLike | None = None,
        com_weight: float = DEFAULT_COM_WEIGHT,
        wrench_weight: float = 1.0,
        active_set: bool = True,
        chebyshev: bool = False,
        radius_weight: float = DEFAULT_RADIUS_WEIGHT,
    ):
        self.settings = CentroidalSettings(
            mass,
            gravity,
            com_height,
            com_bounds,  # type: ignore[arg-type]
            com_weight,
            wrench_weight,
        )
        self.active_set = bool(active_set)
        self.chebyshev = bool(chebyshev)
        if not (math.isfinite(radius_weight) and radius_weight > 0.0):
            raise InputError(
                f"radius_weight must be a finite number > 0, m^-1; got {radius_weight!r}",
                field="radius_weight",
            )
        self.radius_weight = float(radius_weight)
        # the last solved tick's point and active set
        self._point: Solution | None = None
        self._active: ActiveSet | None = None

    def reset(self) -> None:
        """Forget the previous tick: the next solve starts cold."""
        self._point = self._active = None

    def _same_layout(self, problem: CentroidalProblem) -> bool:
        """Whether the last tick's problem had the same rows (an active set's indices hold).

        Problems of the same contact modes, sizes, frictions and bounds share
        their array C (:func:`~balance_sim.balance.centroidal.build.build_problem`).
        """
        return self._point is not None and self._point.problem.layout_key is problem.layout_key

    def build(self, contacts: Sequence[Contact], com_des: ArrayLike) -> CentroidalProblem:
        """Return the QP of these contacts and desired CoM (x, y), m (see :func:`build_problem`).

        With ``chebyshev``, its Chebyshev problem
        (:func:`~balance_sim.balance.centroidal.chebyshev.chebyshev_problem`).
        """
        problem = build_problem(contacts, com_des, self.settings)
        return chebyshev_problem(problem, self.radius_weight) if self.chebyshev else problem

    def solve_contacts(
        self,
        contacts: Sequence[Contact],
        com_des: ArrayLike | None = None,
        *,
        com_target: ComTarget = "centroid",
    ) -> CentroidalResult:
        """Build and solve this tick's QP (the per-tick entry point).

        Args:
            contacts: The contacts (unique names).
            com_des: Desired CoM (x, y), m. When None it is taken from the CoM
                support area (:func:`~balance_sim.balance.support_area.desired_com`),
                at the cost of a support-area computation.
            com_target: "centroid" or "chebyshev", used when com_des is None.

        Raises:
            InputError: no contacts, duplicate names, a bad com_des or com_target.
        """
        t0 = time.perf_counter()
        if com_des is None:
            s = self.settings
            com_des = desired_com(
                contacts, s.mass, s.gravity, target=com_target, com_bounds=s.com_bounds
            )
            if com_des is None:
                self.reset()
                return CentroidalResult(
                    status=QPStatus.INFEASIBLE,
                    com_des=np.full(2, math.nan),
                    contacts=tuple(contacts),
                    settings=s,
                    message="the CoM support area is empty: the stance has no static equilibrium",
                    build_time_us=(time.perf_counter() - t0) * 1e6,
                )
        problem = self.build(contacts, com_des)
        return self.solve_problem(problem, build_time_us=(time.perf_counter() - t0) * 1e6)

    def solve_problem(
        self, problem: CentroidalProblem, build_time_us: float = 0.0
    ) -> CentroidalResult:
        """Solve a problem of :meth:`build` (see the module docstring for the path).

        Raises:
            SolverError: a backend raised an error.
        """
        t0 = time.perf_counter()
        if problem.infeasible_reason is not None:
            reason = problem.infeasible_reason
            return self._failure(problem, QPStatus.INFEASIBLE, reason, t0, solver="")
        same = self._same_layout(problem)
        if same and self._active is not None:
            point = solve_on_active_set(problem, self._active)
            if point is not None:
                self._point = point
                return self._solved(point, "active-set", True, 0, build_time_us, t0)
        raw = backends.solve(problem, "proxsuite", self._point if same else None)
        iterations = raw.iterations
        if not _accept(raw):
            if not lp_feasible(problem):
                return self._failure(problem, QPStatus.INFEASIBLE, NO_EQUILIBRIUM, t0)
            # feasible, but proxsuite stopped without a solution (it can call a
            # problem with a nearly flat feasible set infeasible): daqp, cold
            raw = backends.solve(problem, "daqp")
            if not _accept(raw):
                message = f"proxsuite and daqp found no solution ({raw.message})"
                return self._failure(problem, QPStatus.FAILED, message, t0, solver="daqp")
        polished = polish(raw)
        point, self._active = (raw, None) if polished is None else polished
        if not self.active_set:
            self._active = None
        self._point = point
        solver = raw.solver
        return self._solved(point, solver, polished is not None, iterations, build_time_us, t0)

    def feasible(self, contacts: Sequence[Contact], com_des: ArrayLike) -> bool:
        """Return whether the QP of these contacts has a solution (``solve_contacts(...).ok``).

        A probe (:class:`~balance_sim.control.force_limit.ForceLimit`) needs
        the verdict only: the previous tick's active set proves the problem
        feasible when its KKT point satisfies every row, whatever the signs
        of its multipliers; so does daqp's answer (cold) when its rows are
        within :data:`RESIDUAL_TOL`. Otherwise an LP decides. A feasible
        problem is then solved, so that its active set serves the next
        probe. The verdict differs from ``solve_contacts`` only for problems
        within the tolerances of infeasible (:data:`RESIDUAL_TOL` against
        :data:`~balance_sim.balance.centroidal.active_set.FEASIBILITY_TOL`).
        """
        problem = self.build(contacts, com_des)
        if problem.infeasible_reason is not None:
            self.reset()
            return False
        if self._active is not None and self._same_layout(problem):
            if solve_on_active_set(problem, self._active, dual_tol=math.inf) is not None:
                return True
        if not _accept(backends.solve(problem, "daqp")) and not lp_feasible(problem):
            self.reset()
            return False
        return self.solve_problem(problem).ok

    def _solved(
        self,
        point: Solution,
        solver: str,
        polished: bool,
        iterations: int,
        build_time_us: float,
        t0: float,
    ) -> CentroidalResult:
        problem = point.problem
        return CentroidalResult(
            status=QPStatus.SOLVED,
            com_des=problem.com_des,
            contacts=problem.contacts,
            settings=problem.settings,
            problem=problem,
            solution=point,
            solver=solver,
            polished=polished,
            iterations=iterations,
            build_time_us=build_time_us,
            solve_time_us=(time.perf_counter() - t0) * 1e6,
        )

    def _failure(
        self,
        problem: CentroidalProblem,
        status: QPStatus,
        message: str,
        t0: float,
        solver: str = "proxsuite",
    ) -> CentroidalResult:
        """Forget the previous tick and return a result without a solution."""
        self.reset()
        return CentroidalResult(
            status=status,
            com_des=problem.com_des,
            contacts=problem.contacts,
            settings=problem.settings,
            problem=problem,
            message=message,
            solver=solver,
            solve_time_us=(time.perf_counter() - t0) * 1e6,
        )


def _accept(solution: Solution) -> bool:
    """Whether a backend's answer is a solution: reported found, rows within RESIDUAL_TOL."""
    return solution.found and solution.primal_residual() <= RESIDUAL_TOL
