"""A backend's answer to a centroidal QP, able to check itself (qpsolvers' ``Solution``).

Multipliers follow proxsuite's convention: stationarity reads
P x + q + A'y + C'z = 0, with z_i >= 0 when row i sits on its upper bound
and z_i <= 0 on its lower one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from balance_sim.balance.centroidal.problem import Array, CentroidalProblem


@dataclass(slots=True)
class Solution:
    """A primal-dual point of a :class:`CentroidalProblem`.

    Attributes:
        problem: The problem it answers.
        x: Primal point (n,).
        y: Multipliers of the 6 equality rows.
        z: Multipliers of the inequality rows (n_in,), signed as in the module docstring.
        found: Whether the backend reports a solution.
        solver: Who produced it: a backend's name, or ``"active-set"``
            (:mod:`~balance_sim.balance.centroidal.active_set`).
        iterations: The backend's iterations (0 when it does not say).
        message: The backend's status in its own words.
    """

    problem: CentroidalProblem
    x: Array
    y: Array
    z: Array
    found: bool
    solver: str
    iterations: int = 0
    message: str = ""

    def primal_residual(self) -> float:
        """Return the largest violation of Ax = b and l <= Cx <= u, N or N m."""
        eq, ineq = self.problem.violation(self.x)
        return max(eq, ineq)

    def dual_residual(self) -> float:
        """Return max |P x + q + A'y + C'z| and of the multipliers on bounds that are infinite."""
        p = self.problem
        r = p.P @ self.x + p.q + p.A.T @ self.y + p.C.T @ self.z
        wrong_side = np.where(np.isinf(p.u), np.maximum(self.z, 0.0), 0.0) - np.where(
            np.isinf(p.l), np.minimum(self.z, 0.0), 0.0
        )
        return float(max(np.max(np.abs(r)), np.max(wrong_side, initial=0.0)))

    def duality_gap(self) -> float:
        """Return |x'Px + q'x + b'y + u'max(z, 0) + l'min(z, 0)| over the finite bounds."""
        p = self.problem
        up = np.where(np.isfinite(p.u), np.maximum(self.z, 0.0), 0.0)
        lo = np.where(np.isfinite(p.l), np.minimum(self.z, 0.0), 0.0)
        bound = np.where(up > 0.0, p.u, 0.0) @ up + np.where(lo < 0.0, p.l, 0.0) @ lo
        return float(abs(self.x @ p.P @ self.x + p.q @ self.x + p.b @ self.y + bound))

    def is_optimal(self, eps: float) -> bool:
        """Return whether the point is a solution and optimal, to ``eps``.

        The primal residual is compared with ``eps`` itself (the rows are in
        N or N m); the dual residual with ``eps`` times max(1, max |q|) and the
        duality gap with ``eps`` times max(1, |x'Px| + |q'x|), the scales of
        the terms they are the sums of (the CoM term makes q reach 1e6 here).
        """
        p = self.problem
        q_scale = max(1.0, float(np.max(np.abs(p.q))))
        f_scale = max(1.0, abs(float(self.x @ p.P @ self.x)) + abs(float(p.q @ self.x)))
        return (
            self.found
            and self.primal_residual() <= eps
            and self.dual_residual() <= eps * q_scale
            and self.duality_gap() <= eps * f_scale
        )
