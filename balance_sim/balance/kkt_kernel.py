"""The active-set path's linear algebra as one compiled call (numba), when numba is installed.

:meth:`balance_sim.balance.centroidal_qp.CentroidalQP._fast_solve` solves,
every control tick, the KKT system of the previous tick's active set through
its Schur complement (see there for the equations). In numpy that is about a
dozen calls on matrices of 7 x 17 or so, and each call costs about a
microsecond of Python and dispatch overhead whatever its size: the overhead,
not the arithmetic (about 5000 flops), sets the time. :func:`schur_solve`
does the same arithmetic in plain loops compiled by numba: measured on the
benchmark's stances, 3-5 us against 13-16 us for the numpy calls.

numba is optional: :func:`load` returns None when it is not installed (or
cannot compile), and the caller then uses its numpy path, which computes the
same quantities (they agree to rounding, about 1e-15 relative).

The compiled function is cached on disk next to this module (numba's
``cache=True``; set ``NUMBA_CACHE_DIR`` to move it), so the compilation
(measured: 2-4 s) happens once per installation; afterwards a process pays
about 0.4-0.6 s of CPU to import numba and load it, when the first
:class:`~balance_sim.balance.centroidal_qp.CentroidalQP` is built (its
``compiled`` option; :func:`~balance_sim.balance.centroidal_qp.warm_up`), so
that no control tick pays it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def schur_solve(
    G: Array,
    H_inv: Array,
    HG: Array,
    w7: Array,
    MC: Array,
    off: Array,
    lu2: Array,
    hs_sign: Array,
    n: int,
    nw: int,
    h3: float,
    h4: float,
    tol: float,
    sign: Array,
    dual_tol: float,
    z: Array,
    out: Array,
    nu: Array,
) -> float:
    """Solve the active set's KKT system; return the smallest slack, or -inf.

    -inf means no certificate: S is not positive definite, a slack is NaN,
    the rows of G miss their right-hand sides by more than ``tol`` (a nearly
    singular S, whose solution is not accurate enough to be trusted), or an
    active row's multiplier has the wrong sign (beyond ``dual_tol``).

    Writes, with t = (HG w7)[n:] and H^-1 d = (HG w7)[:n]:

    - ``nu`` (6 + |W|): the solution of S nu = t, S = G H^-1 G^T + L, L =
      diag(0, 0, 0, h3, h4, 0, 0...), by Cholesky;
    - ``z`` (n): H^-1 G^T nu - H^-1 d;
    - ``out``: MC z + (off[:nw], lu2 * hs_sign): the wrenches, then the
      inequality slacks.

    Args:
        G: [J; C_W], (m, n).
        H_inv: Inverse wrench-weight Hessian, (n, n).
        HG: [H^-1 d_map, 0; G H^-1 d_map, r], (n + m, 7).
        w7: (desired wrench shares (6), 1).
        MC: [wrench map; slack rows], (nw + 2 n_in, n).
        off: Its offsets (the first nw used).
        lu2: [l; u], (2 n_in).
        hs_sign: Sign of each bound in the slacks, (2 n_in).
        n: Variables.
        nw: Wrench rows (6 per contact).
        h3: 1 / h, the CoM y row's diagonal term (0 when the CoM's y is held
            at a bound).
        h4: The same for the CoM x row.
        tol: Largest residual accepted on the rows of G (N, N m).
        sign: +1 (upper bound) or -1 (lower bound) for each active row, (m - 6,).
        dual_tol: The multipliers -nu[6 + j] must have the sign sign[j], within it.
        z: Output, (n,).
        out: Output, (nw + 2 n_in,).
        nu: Output, (m,).
    """
    m = G.shape[0]
    Y = np.zeros((m, n))
    for i in range(m):
        for k in range(n):
            g = G[i, k]
            if g != 0.0:
                for j in range(n):
                    Y[i, j] += g * H_inv[k, j]
    L = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            acc = 0.0
            for k in range(n):
                acc += Y[i, k] * G[j, k]
            L[i, j] = acc
    L[3, 3] += h3
    L[4, 4] += h4
    nh = HG.shape[0]
    hdt = np.zeros(nh)
    for i in range(nh):
        acc = 0.0
        for k in range(7):
            acc += HG[i, k] * w7[k]
        hdt[i] = acc
    # Cholesky S = C C^T in place (lower triangle of L)
    for j in range(m):
        d = L[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return -math.inf
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, m):
            acc = L[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d
    for i in range(m):
        acc = hdt[n + i]
        for k in range(i):
            acc -= L[i, k] * nu[k]
        nu[i] = acc / L[i, i]
    for i in range(m - 1, -1, -1):
        acc = nu[i]
        for k in range(i + 1, m):
            acc -= L[k, i] * nu[k]
        nu[i] = acc / L[i, i]
    # dual feasibility: the KKT multiplier -nu is >= 0 at an upper bound, <= 0 at a lower one
    for j in range(m - 6):
        if not nu[6 + j] * sign[j] <= dual_tol:
            return -math.inf
    for j in range(n):
        acc = -hdt[j]
        for i in range(m):
            acc += Y[i, j] * nu[i]
        z[j] = acc
    # the rows of G: G z - L nu_KKT = r with nu_KKT = -nu (the KKT multipliers)
    for i in range(m):
        acc = -HG[n + i, 6] * w7[6]
        for k in range(n):
            acc += G[i, k] * z[k]
        if i == 3:
            acc += h3 * nu[3]
        elif i == 4:
            acc += h4 * nu[4]
        if not abs(acc) <= tol:
            return -math.inf
    worst = math.inf
    for i in range(MC.shape[0]):
        acc = off[i] if i < nw else lu2[i - nw] * hs_sign[i - nw]
        for k in range(n):
            acc += MC[i, k] * z[k]
        out[i] = acc
        if i >= nw:
            if acc != acc:  # NaN: no certificate
                worst = -math.inf
            elif acc < worst:
                worst = acc
    return worst


_KERNEL: Callable[..., float] | None = None
_TRIED = False


def load() -> Callable[..., float] | None:
    """Return :func:`schur_solve` compiled by numba, or None without numba."""
    global _KERNEL, _TRIED
    if _TRIED:
        return _KERNEL
    _TRIED = True
    try:
        import numba
    except ImportError:
        return None
    try:
        try:
            kernel = numba.njit(cache=True)(schur_solve)
        except RuntimeError:  # no writable cache location: compile per process
            kernel = numba.njit(cache=False)(schur_solve)
        # compile (or load from the cache) now, on a problem whose answer is known:
        # G = H^-1 = I (7 x 7), t = 1, so S = I + L and nu = z = (1, 1, 1, 1/2, 1/2, 1, 1)
        n = 7
        HG = np.zeros((2 * n, 7))
        HG[n:, 6] = 1.0
        w7 = np.zeros(7)
        w7[6] = 1.0
        z, out, nu = np.zeros(n), np.zeros(n), np.zeros(n)
        eye = np.eye(n)
        kernel(
            eye,
            eye,
            HG,
            w7,
            eye,
            np.zeros(n),
            np.zeros(0),
            np.zeros(0),
            n,
            n,
            1.0,
            1.0,
            1e-12,
            -np.ones(1),  # row 6 taken at a lower bound: its multiplier -nu[6] = -1 <= 0
            0.0,
            z,
            out,
            nu,
        )
        expected = np.array([1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0])
        if not (np.allclose(z, expected, rtol=0, atol=1e-15) and np.allclose(out, expected)):
            return None
        _KERNEL = kernel
    except Exception:  # a broken numba install or a compile error: the numpy path
        _KERNEL = None
    return _KERNEL
