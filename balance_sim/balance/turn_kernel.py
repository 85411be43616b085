"""The parametric simplex's turn (``projection._turn``) as one compiled call.

:func:`~balance_sim.balance.projection._turn` follows the optimal basis
once around the circle of directions; each pivot there is a dozen numpy and
BLAS calls on a tableau of about 12 x 60, and their overhead (about 5 us a
pivot), not the arithmetic, sets its time. :func:`turn` does the same steps
in plain loops compiled by numba: the same entering column (smallest
breakpoint angle; Dantzig's rule on the slope row, then Bland's, along an
edge), the same ratio test and the same rank-1 update, so the same vertices
up to rounding. The rank-1 update and the plane rotation are summed in
another order than BLAS's and math.atan2 is libm's, so where two columns tie
exactly (symmetric stances) the pivot path may differ; the polygon does
not: measured on 480 projections of the shipped stances, moved, the same
vertex counts and vertices within 5e-15 m. The exact CSA of the moved
push-wall stance: 270 -> 110 us.

numba is optional: :func:`load` returns None without it (or when it cannot
compile), and the caller keeps its numpy path. The compiled function is
cached on disk next to this module (numba's ``cache=True``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import njit

Array = NDArray[np.float64]

#: Status codes of :func:`turn`.
OK, UNBOUNDED, TOO_MANY_PIVOTS = 0, 1, 2


def turn(
    T: Array,
    m: int,
    basis: NDArray[np.int64],
    lx: Array,
    ly: Array,
    pivots: int,
    max_pivots: int,
    tol: float,
    angle_tol: float,
    same_point: float,
    points: Array,
    info: Array,
) -> int:
    """Turn the direction once around from an optimal basis for theta = 0; return a status.

    The steps of :func:`~balance_sim.balance.projection._turn` (see there),
    on the same tableau ``T`` ((m + 2, n + 1): constraint rows, then the
    value and slope rows, RHS last), updated in place.

    Args:
        T: The tableau, its objective rows not yet negated.
        m: Constraint rows.
        basis: Basic column of each row, (m,), updated in place.
        lx: The projection's first row, (n,).
        ly: Its second row, (n,).
        pivots: Pivots done before the turn.
        max_pivots: Cap on the total.
        tol: Pivot element and reduced-cost tolerance.
        angle_tol: A basis optimal over a shorter turn (rad) gives no vertex.
        same_point: Vertices closer than this (L1, m) are one.
        points: Output, (max_pivots + 2, 2): the vertices, CCW.
        info: Output, (4,): the number of vertices, the pivots done, and
            the direction (cos theta, sin theta) at which the polygon is
            unbounded (status UNBOUNDED).

    Returns:
        OK, UNBOUNDED or TOO_MANY_PIVOTS.
    """
    n = T.shape[1] - 1
    for j in range(n + 1):
        T[m, j] = -T[m, j]
        T[m + 1, j] = -T[m + 1, j]
    inf = math.inf
    half_pi = 0.5 * math.pi
    pen = np.zeros(n)
    for i in range(m):
        pen[basis[i]] = inf
    beta = np.empty(n)
    col = np.empty(m + 2)
    prow = np.empty(n + 1)
    count = 0
    last0, last1 = inf, inf
    theta = 0.0
    end = 2.0 * math.pi - 1e-9
    lim = angle_tol - half_pi
    degenerate = 0
    status = OK
    while True:
        for j in range(n):
            beta[j] = math.atan2(T[m + 1, j], T[m, j]) + pen[j]
        k = 0
        for j in range(1, n):
            if beta[j] < beta[k]:
                k = j
        b_k = beta[k]
        while b_k != inf and abs(T[m, k]) + abs(T[m + 1, k]) <= tol:
            # zero reduced costs in every direction: it never enters
            beta[k] = inf
            k = 0
            for j in range(1, n):
                if beta[j] < beta[k]:
                    k = j
            b_k = beta[k]
        phi = b_k + half_pi
        if phi > angle_tol:
            px = 0.0
            py = 0.0
            for i in range(m):
                x = T[i, n]
                px += lx[basis[i]] * x
                py += ly[basis[i]] * x
            if abs(px - last0) + abs(py - last1) > same_point:
                last0, last1 = px, py
                points[count, 0] = px
                points[count, 1] = py
                count += 1
            if not theta + phi < end:
                break
            theta += phi
            c, s = math.cos(phi), math.sin(phi)
            for j in range(n + 1):
                x, y = T[m, j], T[m + 1, j]
                T[m, j] = c * x + s * y
                T[m + 1, j] = c * y - s * x
            degenerate = 0
        else:
            degenerate += 1
            if degenerate > 20:
                k = -1
                for j in range(n):
                    if beta[j] <= lim and T[m + 1, j] < -tol:
                        k = j
                        break
            else:
                # the most negative slope among the columns entering at theta
                # (argmin of S where beta <= lim, 0 elsewhere: the first minimum)
                k = 0
                best_s = T[m + 1, 0] if beta[0] <= lim else 0.0
                for j in range(1, n):
                    v = T[m + 1, j] if beta[j] <= lim else 0.0
                    if v < best_s:
                        best_s = v
                        k = j
        for i in range(m + 2):
            col[i] = T[i, k]
        row = -1
        best = inf
        bland = degenerate > 20
        for i in range(m):
            a = col[i]
            if a > tol:
                r = T[i, n]
                t = (r if r > 0.0 else 0.0) / a
                if t < best or (bland and t == best and basis[i] < basis[row]):
                    row = i
                    best = t
        if row < 0:
            info[2] = math.cos(theta)
            info[3] = math.sin(theta)
            status = UNBOUNDED
            break
        # pivot: T -= (col - e_row) T[row] / a
        a = col[row]
        col[row] = a - 1.0
        alpha = -1.0 / a
        for j in range(n + 1):
            prow[j] = T[row, j]
        for j in range(n + 1):
            temp = alpha * prow[j]
            if temp != 0.0:
                for i in range(m + 2):
                    T[i, j] += col[i] * temp
        pen[basis[row]] = 0.0
        pen[k] = inf
        basis[row] = k
        pivots += 1
        if pivots > max_pivots:
            status = TOO_MANY_PIVOTS
            break
    if (
        status == OK
        and count > 1
        and abs(points[0, 0] - last0) + abs(points[0, 1] - last1) <= same_point
    ):
        count -= 1
    info[0] = count
    info[1] = pivots
    return status


_KERNEL: Callable[..., int] | None = None
_TRIED = False


def load() -> Callable[..., int] | None:
    """Return :func:`turn` compiled by numba, or None without numba."""
    global _KERNEL, _TRIED
    if _TRIED:
        return _KERNEL
    _TRIED = True
    try:
        jitted = njit(turn)
        if jitted is None:
            return None
        (kernel,) = jitted
        # compile (or load) now, on the unit square: x, y in [0, 1] as
        # x + s1 = 1, y + s2 = 1 (columns x, y, s1, s2), optimal for d = (1, 0)
        # on the basis (x, s2); the rows below the constraints are the reduced
        # costs of L_x and L_y and minus the point's coordinates. The turn
        # first walks the edge x = 1 (a tie at theta = 0), then visits the 4
        # corners CCW from (1, 1).
        T = np.array(
            [
                [1.0, 0.0, 1.0, 0.0, 1.0],
                [0.0, 1.0, 0.0, 1.0, 1.0],
                [0.0, 0.0, -1.0, 0.0, -1.0],
                [0.0, 1.0, 0.0, 0.0, 0.0],
            ]
        )
        basis = np.array([0, 3], dtype=np.int64)
        points = np.zeros((20, 2))
        info = np.zeros(4)
        L = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
        status = kernel(T, 2, basis, L[0], L[1], 0, 18, 1e-9, 1e-10, 1e-9, points, info)
        expected = np.array([[1.0, 1.0], [0.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
        if status != OK or int(info[0]) != 4 or not np.allclose(points[:4], expected):
            return None
        _KERNEL = kernel
    except Exception:  # a broken numba install or a compile error: the numpy path
        _KERNEL = None
    return _KERNEL
