"""One turn of the parametric simplex of the exact CoM support area, compiled.

:func:`turn` follows the optimal basis of max d(theta) . L x (A x = b,
x >= 0) once around the circle of directions, from a basis optimal for
theta = 0 (the method of :mod:`balance_sim.balance.projection`, which
explains it): each vertex of L(P) is recorded when no column enters at the
current angle; a column enters at its breakpoint angle, the smallest over
the nonbasic columns; along an edge (several pivots at one angle) the
steepest rising column enters (Dantzig's rule on the slope row, then
Bland's, which cannot cycle); the ratio test and a rank-1 update of the
dense tableau do the pivot. It runs compiled by numba
(:func:`balance_sim.jit.kernel`), or interpreted with ``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import kernel

Array = NDArray[np.float64]

#: Status codes of :func:`turn`.
OK, UNBOUNDED, TOO_MANY_PIVOTS = 0, 1, 2


@kernel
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

    ``T`` ((m + 2, n + 1): constraint rows, then the value and slope rows,
    RHS last) is updated in place. The two objective rows are negated, then
    kept in the frame that turns with the direction: row m holds N_j = -(the
    reduced cost of d(theta) . L), row m + 1 S_j = -(that of d'(theta) . L),
    and their RHS the current point's coordinates along d and d'. With
    (N_j, S_j) = rho_j (cos beta_j, sin beta_j), column j's reduced cost at
    theta + phi is -rho_j cos(phi - beta_j): it turns positive when phi
    passes beta_j + pi/2. Optimality keeps every nonbasic beta_j in
    [-pi/2, pi/2] up to rounding, so the first column to enter is the one of
    smallest beta_j (basic columns are kept out by an infinite penalty), and
    a column whose beta_j is below -pi/2 + ``angle_tol`` enters at once. When
    the direction turns by phi the two rows turn with it (a plane rotation).
    The vertices are L_B x_B, formed from the basis.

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
