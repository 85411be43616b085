"""The KKT point of a QP's active set and its certificate, as one compiled function.

For min 1/2 x'Px + q'x s.t. Ax = b, l <= Cx <= u and an active set W (rows
of C held at one of their bounds), :func:`solve_kkt` solves

    [P   A'  C_W'] [x  ]   [-q ]
    [A   0   0   ] [y  ] = [ b ]
    [C_W 0   0   ] [z_W]   [r_W]

by Gaussian elimination with partial pivoting (as LAPACK's dgesv) and
checks the point: the stationarity rows' residual, the signs of the active
multipliers and every row of the QP. The arithmetic is plain loops, so the
point depends on the data only (no SIMD path that changes with memory
alignment). It runs compiled by numba (:func:`balance_sim.jit.kernel`), or
interpreted with ``NUMBA_DISABLE_JIT=1``; the math and its use are in
docs/centroidal-qp.md and :mod:`balance_sim.balance.centroidal.active_set`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import kernel

Array = NDArray[np.float64]


@kernel
def solve_kkt(
    P: Array,
    q: Array,
    A: Array,
    b: Array,
    C: Array,
    l: Array,  # noqa: E741 (the QP's name)
    u: Array,
    rows: NDArray[np.int64],
    upper: NDArray[np.bool_],
    stationarity_tol: float,
    dual_tol: float,
    feasibility_tol: float,
    x: Array,
    y: Array,
    z: Array,
) -> bool:
    """Solve the KKT system of the active set (``rows``, at ``upper`` or lower bounds).

    Writes x (n,), y (ne,) and z (n_in,: the active rows' multipliers, 0
    elsewhere; >= 0 at an upper bound, <= 0 at a lower one) and returns True
    when the point is certified:

    - the stationarity residual |P x + q + A'y + C'z| is within
      ``stationarity_tol`` times max(1, max |q|) (a singular or nearly
      singular system misses it);
    - each active multiplier has its bound's sign, within ``dual_tol``;
    - |Ax - b| and the violation of l <= Cx <= u are within ``feasibility_tol``.

    Args:
        P: (n, n) symmetric positive definite.
        q: (n,).
        A: (ne, n).
        b: (ne,).
        C: (n_in, n).
        l: (n_in,), -inf for none.
        u: (n_in,), +inf for none.
        rows: Active rows, indices into C (k,).
        upper: For each active row, True at its upper bound (k,).
        stationarity_tol: Relative tolerance on the stationarity rows.
        dual_tol: Tolerance on the multipliers' signs.
        feasibility_tol: Tolerance on the QP's rows.
        x: Output (n,).
        y: Output (ne,).
        z: Output (n_in,).
    """
    n, ne, k = P.shape[0], A.shape[0], rows.shape[0]
    m = n + ne + k
    K = np.zeros((m, m))
    rhs = np.empty(m)
    for i in range(n):
        for j in range(n):
            K[i, j] = P[i, j]
        rhs[i] = -q[i]
    for e in range(ne):
        for j in range(n):
            K[n + e, j] = K[j, n + e] = A[e, j]
        rhs[n + e] = b[e]
    for a in range(k):
        r = rows[a]
        for j in range(n):
            K[n + ne + a, j] = K[j, n + ne + a] = C[r, j]
        rhs[n + ne + a] = u[r] if upper[a] else l[r]
    # LU with partial pivoting, applied to rhs as it goes
    M = K.copy()
    sol = rhs.copy()
    for c in range(m):
        p = c
        for i in range(c + 1, m):
            if abs(M[i, c]) > abs(M[p, c]):
                p = i
        if M[p, c] == 0.0:
            return False
        if p != c:
            for j in range(m):
                M[c, j], M[p, j] = M[p, j], M[c, j]
            sol[c], sol[p] = sol[p], sol[c]
        for i in range(c + 1, m):
            f = M[i, c] / M[c, c]
            if f != 0.0:
                for j in range(c + 1, m):
                    M[i, j] -= f * M[c, j]
                sol[i] -= f * sol[c]
    for i in range(m - 1, -1, -1):
        acc = sol[i]
        for j in range(i + 1, m):
            acc -= M[i, j] * sol[j]
        sol[i] = acc / M[i, i]
    # the certificate (each test also fails on NaN)
    scale = 1.0
    for i in range(n):
        scale = max(scale, abs(q[i]))
    for i in range(n):
        acc = -rhs[i]
        for j in range(m):
            acc += K[i, j] * sol[j]
        if not abs(acc) <= stationarity_tol * scale:
            return False
    for a in range(k):
        w = sol[n + ne + a]
        if not (w >= -dual_tol if upper[a] else w <= dual_tol):
            return False
    for i in range(n):
        x[i] = sol[i]
    for e in range(ne):
        acc = -b[e]
        for j in range(n):
            acc += A[e, j] * x[j]
        if not abs(acc) <= feasibility_tol:
            return False
        y[e] = sol[n + e]
    for r in range(C.shape[0]):
        acc = 0.0
        for j in range(n):
            acc += C[r, j] * x[j]
        if not (acc <= u[r] + feasibility_tol and acc >= l[r] - feasibility_tol):
            return False
        z[r] = 0.0
    for a in range(k):
        z[rows[a]] = sol[n + ne + a]
    return True
