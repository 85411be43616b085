"""Exact 2-D projection of a standard-form polytope by a parametric simplex.

Given P = {x >= 0 : A x = b} and a linear map L: R^n -> R^2, the polygon L(P)
is traced by turning the objective direction d(theta) = (cos theta, sin theta)
once around the circle and following the optimal basis of

    max d(theta) . L x   subject to   A x = b, x >= 0.

A basis stays optimal over an interval of theta; at its end one reduced
cost turns positive and one pivot moves to the next basis. Every basis
optimal over an interval of positive length gives a vertex of L(P), so one
turn visits them all, counter-clockwise, exactly to rounding (Bretl and
Lall's iterative projection, :func:`project_by_support_lps`, solves an LP
per direction instead). Where L(P) has an edge, several pivots happen at
one angle. The turn is one compiled function,
:func:`balance_sim.balance.turn_kernel.turn`.

The start: daqp solves the LP for theta = 0 through its dual and its
multipliers give a basis (:func:`_crash`); phase 1 with artificial
variables is the fallback, and the one that decides infeasibility and drops
redundant rows. docs/csa.md has the construction and where it is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from daqp import solve as _daqp_solve
from numpy.typing import NDArray
from scipy.linalg.blas import dger as _dger
from scipy.linalg.lapack import dgesv as _dgesv

from balance_sim.balance import turn_kernel
from balance_sim.balance.polygon import convex_hull

#: Pivot element and reduced-cost tolerance (the rows are scaled to O(1)).
_TOL = 1e-9
#: Phase-1 residual above which the system A x = b, x >= 0 counts as infeasible.
_FEAS_TOL = 1e-8
_INF = np.full(4096, 1e30)  # DAQP's "no upper bound"
#: A basis optimal over a turn shorter than this (rad) is not recorded as a vertex.
_ANGLE_TOL = 1e-10
#: Vertices closer than this (L1, m) are one: no edge is shorter, so every edge
#: has a well-defined normal.
_SAME_POINT = 1e-9


@dataclass(frozen=True)
class Projection2D:
    """The result of :func:`project_standard_form`.

    Attributes:
        status: "ok", "infeasible" (P is empty) or "unbounded" (L(P) is not
            bounded; ``ray`` then holds a direction along which it is not).
        vertices: (N, 2) CCW vertices of L(P) when status is "ok".
        pivots: Number of simplex pivots done (phase 1, phase 2 and the turn).
        ray: A direction of unboundedness of L(P), when status is "unbounded".
    """

    status: str
    vertices: NDArray[np.float64]
    pivots: int
    ray: NDArray[np.float64] | None = None


class _Tableau:
    """Dense simplex tableau: m constraint rows, then objective rows, RHS last.

    In the turn, the two rows after the constraints hold, for the current
    angle theta, the reduced costs of the objective d(theta) . L x (the
    "value" row) and of its derivative d'(theta) . L x (the "slope" row);
    their RHS entries hold minus the current point's coordinates along d and
    d'. Basic columns have exactly zero in both rows (a pivot writes exact
    zeros there), which keeps them out of every test below.
    """

    def __init__(self, T: NDArray[np.float64], basis: list[int]):
        self.T = T
        self.basis = basis
        self.m = len(basis)
        self.pivots = 0
        self.rhs = T[: self.m, -1]

    def pivot(self, r: int, j: int) -> None:
        T = self.T
        prow = T[r] * (1.0 / T[r, j])
        col = T[:, j].copy()
        col[r] -= 1.0  # so that row r becomes prow itself
        _dger(-1.0, col, prow, a=T, overwrite_a=1)
        self.basis[r] = j
        self.pivots += 1

    def ratio(self, j: int, bland: bool = False) -> tuple[int, float]:
        """Ratio test for entering column j: (leaving row, step); row -1 if unbounded.

        Ties go to the row whose basic variable has the smallest index when
        ``bland`` (Bland's rule), else to the largest pivot element.
        """
        col = self.T[: self.m, j].tolist()
        rhs = self.rhs.tolist()
        best, row, piv = math.inf, -1, 0.0
        basis = self.basis
        for i, a in enumerate(col):
            if a > _TOL:
                t = max(rhs[i], 0.0) / a
                if t < best - 1e-14 or (
                    t <= best + 1e-14 and (basis[i] < basis[row] if bland else a > piv)
                ):
                    best, row, piv = t, i, a
        return row, best

    def optimize(self, obj: int, max_pivots: int, lexicographic: bool) -> str:
        """Primal simplex on row ``obj`` (then row obj + 1 to break ties if lexicographic).

        Dantzig's rule (largest reduced cost) on the value row, then on the
        slope row among the columns of zero value; after a run of degenerate
        pivots, Bland's rule (smallest index), which cannot cycle.
        """
        T = self.T
        degenerate = 0
        while True:
            r = T[obj, :-1]
            j = int(r.argmax())
            score = r
            if r[j] <= _TOL:
                if not lexicographic:
                    return "optimal"
                score = np.where(r > -_TOL, T[obj + 1, :-1], 0.0)
                j = int(score.argmax())
                if score[j] <= _TOL:
                    return "optimal"
            bland = degenerate > 8
            if bland:
                j = int(np.flatnonzero(score > _TOL)[0])
            row, step = self.ratio(j, bland)
            if row < 0:
                return "unbounded"
            degenerate = degenerate + 1 if step <= 1e-13 else 0
            self.pivot(row, j)
            if self.pivots > max_pivots:
                raise RuntimeError("simplex did not terminate")


def _phase_one(A: NDArray[np.float64], b: NDArray[np.float64], max_pivots: int) -> _Tableau | None:
    """Return a tableau (2 zero objective rows) with a feasible basis, or None if infeasible."""
    m, n = A.shape
    sign = np.where(b < 0.0, -1.0, 1.0)
    T = np.zeros((m + 1, n + m + 1), order="F")
    T[:m, :n] = A * sign[:, None]
    T[:m, n : n + m] = np.eye(m)
    T[:m, -1] = b * sign
    # phase-1 objective: maximise -sum(artificials); reduced costs of the originals
    T[m, :n] = T[:m, :n].sum(axis=0)
    tab = _Tableau(T, list(range(n, n + m)))
    tab.optimize(m, max_pivots, lexicographic=False)
    basis = tab.basis
    if sum(T[i, -1] for i in range(m) if basis[i] >= n) > _FEAS_TOL:
        return None
    # drive basic artificials (at zero) out of the basis; drop redundant rows
    redundant = []
    if max(basis) >= n:
        is_basic = np.zeros(n, dtype=bool)
        is_basic[[k for k in basis if k < n]] = True
        for i in range(m):
            if basis[i] < n:
                continue
            cand = np.abs(T[i, :n]) * ~is_basic
            j = int(np.argmax(cand))
            if cand[j] > 1e-7:
                tab.pivot(i, j)
                is_basic[j] = True
            else:
                redundant.append(i)
    keep = [i for i in range(m) if i not in redundant]
    out = np.zeros((len(keep) + 2, n + 1), order="F")
    out[: len(keep), :n] = T[keep, :n]
    out[: len(keep), -1] = T[keep, -1]
    tab2 = _Tableau(out, [basis[i] for i in keep])
    tab2.pivots = tab.pivots
    return tab2


def _crash(
    A: NDArray[np.float64], b: NDArray[np.float64], L: NDArray[np.float64]
) -> _Tableau | None:
    """Return a tableau, objective rows included, on a basis for theta = 0, or None.

    The LP max L_x x (A x = b, x >= 0) is solved through its dual,
    min b.y s.t. A^T y >= L_x (m variables), by daqp (a dual active-set
    solver); its multipliers are a primal solution x. The
    basis is the support of x, completed with the columns farthest from the
    span of the others; it is used only if it is nonsingular and primal
    feasible. Optimality is not trusted: the caller's simplex finishes the
    job. None sends the caller to phase 1 (which also decides infeasibility
    and drops redundant rows).

    The whole tableau comes from one LU solve of size m + 2: with the basis
    matrix B and its projection L_B,

        [[B, 0], [L_B, I]] X = [[A, b], [L, 0]]

    gives X = [[B^-1 A, B^-1 b], [L - L_B B^-1 A, -L_B B^-1 b]], the
    constraint rows and the reduced costs of L_x and L_y with their RHS.
    """
    m, n = A.shape
    _, _, flag, info = _daqp_solve(None, b, np.ascontiguousarray(A.T), _INF[:n], L[0])
    if flag != 1:
        return None
    x = -info["lam"]
    cols = np.flatnonzero(x > 1e-12).tolist()
    if len(cols) > m:
        return None
    if len(cols) < m:
        Q, _ = np.linalg.qr(A[:, cols]) if cols else (np.zeros((m, 0)), None)
        rest = A - Q @ (Q.T @ A)
        while len(cols) < m:
            norms = np.einsum("ij,ij->j", rest, rest)
            norms[cols] = 0.0
            j = int(norms.argmax())
            if norms[j] < 1e-14:
                return None  # redundant rows: phase 1 handles them
            cols.append(j)
            q = rest[:, j] / math.sqrt(norms[j])
            rest -= np.outer(q, q @ rest)
    T = np.zeros((m + 2, n + 1), order="F")
    T[:m, :n] = A
    T[:m, n] = b
    T[m:, :n] = L
    M = np.zeros((m + 2, m + 2), order="F")
    M[:, :m] = T[:, cols]
    M[m, m] = M[m + 1, m + 1] = 1.0
    _, _, T, info_lu = _dgesv(M, T, overwrite_a=1, overwrite_b=1)
    if info_lu != 0:
        return None  # singular
    rhs = T[:m, n]
    if not rhs.min() >= -1e-9:  # also catches NaN
        return None
    np.maximum(rhs, 0.0, out=rhs)
    return _Tableau(T, cols)


def project_standard_form(
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    L: NDArray[np.float64],
    max_pivots: int = 5000,
) -> Projection2D:
    """Return the polygon L({x >= 0 : A x = b}), exactly, by a parametric simplex.

    Args:
        A: (m, n) equality matrix; rows scaled so that entries are O(1).
        b: (m,) right-hand side.
        L: (2, n) projection.
        max_pivots: Safety cap; exceeding it raises RuntimeError (numerical
            trouble; the caller may fall back to another method).

    Returns:
        The polygon, or the status "infeasible" or "unbounded".
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    L = np.asarray(L, dtype=float)
    tab = _crash(A, b, L)
    if tab is None:
        tab = _phase_one(A, b, max_pivots)
        if tab is None:
            return Projection2D("infeasible", np.zeros((0, 2)), 0)
        # theta = 0: value row for d = (1, 0), slope row for d' = (0, 1)
        T, m = tab.T, tab.m
        obj = T[m : m + 2]
        LB = L[:, tab.basis]
        obj[:, :-1] = L - LB @ T[:m, :-1]
        obj[:, -1] = -(LB @ T[:m, -1])
    T, m = tab.T, tab.m
    # optimal for d = (1, 0); ties along d' = (0, 1) are the turn's first pivots
    if T[m, :-1].max() > _TOL and tab.optimize(m, max_pivots, False) == "unbounded":
        return Projection2D("unbounded", np.zeros((0, 2)), tab.pivots, np.array([1.0, 0.0]))
    return _turn(tab, L, max_pivots)


def _turn(tab: _Tableau, L: NDArray[np.float64], max_pivots: int) -> Projection2D:
    """Turn the direction once around the circle from an optimal basis for theta = 0.

    One compiled call, :func:`~balance_sim.balance.turn_kernel.turn`.

    Raises:
        RuntimeError: more than ``max_pivots`` pivots (numerical trouble).
    """
    basis = np.array(tab.basis, dtype=np.int64)
    points = np.empty((max_pivots + 2, 2))
    info = np.zeros(4)
    status = turn_kernel.turn(
        np.asfortranarray(tab.T),
        tab.m,
        basis,
        np.ascontiguousarray(L[0]),
        np.ascontiguousarray(L[1]),
        tab.pivots,
        max_pivots,
        _TOL,
        _ANGLE_TOL,
        _SAME_POINT,
        points,
        info,
    )
    pivots = int(info[1])
    if status == turn_kernel.TOO_MANY_PIVOTS:
        raise RuntimeError("parametric simplex did not terminate")
    if status == turn_kernel.UNBOUNDED:
        return Projection2D("unbounded", np.zeros((0, 2)), pivots, info[2:4].copy())
    return Projection2D("ok", points[: int(info[0])].copy(), pivots)


def project_by_support_lps(
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    L: NDArray[np.float64],
    tol: float = 1e-7,
    max_lps: int = 2000,
) -> Projection2D:
    """Return L({x >= 0 : A x = b}) by Bretl and Lall's iterative projection.

    The slow, robust fallback of :func:`project_standard_form`: one HiGHS LP
    per direction, starting from four axis directions and then along the
    outward normal of every edge of the inner polygon until no LP finds a
    point farther than ``tol`` (m) beyond that edge. Each vertex found is a
    support point, so the result is exact up to ``tol``.
    """
    from scipy.optimize import linprog

    n = A.shape[1]
    bounds = [(0.0, None)] * n
    count = 0

    def extreme(d: NDArray[np.float64]) -> NDArray[np.float64] | str:
        nonlocal count
        count += 1
        res = linprog(-(d @ L), A_eq=A, b_eq=b, bounds=bounds, method="highs")
        if res.status == 2:
            return "infeasible"
        if res.status == 3:
            return "unbounded"
        if res.status != 0:
            raise RuntimeError(f"HiGHS failed: {res.message}")
        return np.asarray(L @ res.x)

    pts: list[NDArray[np.float64]] = []
    for d in ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)):
        p = extreme(np.array(d))
        if isinstance(p, str):
            ray = np.array(d) if p == "unbounded" else None
            return Projection2D(p, np.zeros((0, 2)), 0, ray)
        pts.append(p)
    done: set[tuple[float, float, float, float]] = set()
    while count < max_lps:
        hull = convex_hull(np.array(pts), tol=1e-12)
        if len(hull) < 3:
            return Projection2D("ok", hull, 0)
        new = False
        for i in range(len(hull)):
            p, q = hull[i], hull[(i + 1) % len(hull)]
            key = (*np.round(p, 12), *np.round(q, 12))
            if key in done:
                continue
            e = q - p
            normal = np.array([e[1], -e[0]]) / np.linalg.norm(e)
            r = extreme(normal)
            if isinstance(r, str):  # pragma: no cover - bounded by the first four
                raise RuntimeError(f"LP {r} after a bounded start")
            if normal @ (r - p) > tol:
                pts.append(r)
                new = True
            else:
                done.add(key)
        if not new:
            return Projection2D("ok", hull, 0)
    raise RuntimeError("iterative projection did not converge")
