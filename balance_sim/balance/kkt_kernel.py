"""The active-set path's linear algebra as one compiled call (numba), when numba is installed.

:meth:`balance_sim.balance.centroidal.CentroidalQP._fast_solve` solves,
every control tick, the KKT system of the previous tick's active set through
its Schur complement (see there for the equations). In numpy that is about a
dozen calls on matrices of 7 x 17 or so, and each call costs about a
microsecond of Python and dispatch overhead whatever its size: the overhead,
not the arithmetic (about 5000 flops), sets the time. :func:`schur_solve`
does the same arithmetic in plain loops compiled by numba: measured on the
benchmark's stances, 3-5 us against 13-16 us for the numpy calls. The QP
calls it through :func:`schur_solve_ws`, whose arrays are views of one
workspace (13 arguments to unbox instead of 18, and the right-hand sides
written inside): 1.5 us a call, of which 0.4 us the call itself.

numba is optional: :func:`load` returns None when it is not installed (or
cannot compile), and the caller then uses its numpy path, which computes the
same quantities (they agree to rounding, about 1e-15 relative).

The compiled function is cached on disk next to this module (numba's
``cache=True``; set ``NUMBA_CACHE_DIR`` to move it), so the compilation
(measured: 2-4 s) happens once per installation; afterwards a process pays
about 0.4-0.6 s of CPU to import numba and load it, when the first
:class:`~balance_sim.balance.centroidal.CentroidalQP` is built (its
``compiled`` option; :func:`~balance_sim.balance.centroidal.warm_up`), so
that no control tick pays it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import njit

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


#: Entries of a :func:`pack_layout` before the active rows' bound indices.
HEADER = 14


def pack_layout(
    n: int, nw: int, n_mc: int, m: int, offsets: Sequence[int], bidx: Sequence[int]
) -> NDArray[np.int64]:
    """Return the layout :func:`schur_solve_ws` reads its arrays from.

    Args:
        n: Variables.
        nw: Wrench rows (6 per contact).
        n_mc: Rows of MC (nw + 2 n_in).
        m: Rows of G (6 + the active rows).
        offsets: Where MC, off, lu2, H_inv, G, HG, w7, hs_sign and sign start
            in the workspace (9 indices; each array row-major).
        bidx: For each active row, the index in lu2 of the bound it sits on.
    """
    if len(offsets) != 9 or len(bidx) != m - 6:
        raise ValueError("pack_layout takes 9 offsets and m - 6 bound indices")
    return np.array([n, nw, n_mc, m, m - 6, *offsets, *bidx], dtype=np.int64)


def schur_solve_ws(
    ws: Array,
    lay: NDArray[np.int64],
    r0: float,
    r1: float,
    r2: float,
    r3: float,
    r4: float,
    r5: float,
    h3: float,
    h4: float,
    tol: float,
    dual_tol: float,
    res: Array,
) -> float:
    """:func:`schur_solve` on arrays that live in one workspace; the same return value.

    A compiled call pays for each argument it unboxes (about 50 ns an
    array): the 18 of :func:`schur_solve` cost about 0.8 us, more than its
    arithmetic on the benchmark's stances. Here the arrays are views of
    ``ws`` at the places ``lay`` (:func:`pack_layout`) gives, and the right-
    hand sides r = (HG[n:, 6]) are written here too: r0..r5 for the 6
    Newton-Euler rows, and each active row's bound lu2[bidx[j]].

    Args:
        ws: The workspace (float64, contiguous).
        lay: Its layout (:func:`pack_layout`).
        r0: Right-hand side of Newton-Euler row 0 (r1..r5 the others), N or N m.
        r1: Row 1.
        r2: Row 2.
        r3: Row 3.
        r4: Row 4.
        r5: Row 5.
        h3: As for :func:`schur_solve`.
        h4: As for :func:`schur_solve`.
        tol: As for :func:`schur_solve`.
        dual_tol: As for :func:`schur_solve`.
        res: Output, (n_mc + n + m,): out, then z, then nu.
    """
    n, nw, n_mc, m, k = lay[0], lay[1], lay[2], lay[3], lay[4]
    o_mc, o_off, o_lu2, o_h, o_g, o_hg, o_w7, o_hs, o_sign = (
        lay[5],
        lay[6],
        lay[7],
        lay[8],
        lay[9],
        lay[10],
        lay[11],
        lay[12],
        lay[13],
    )
    n_lu = n_mc - nw
    MC = ws[o_mc : o_mc + n_mc * n].reshape((n_mc, n))
    off = ws[o_off : o_off + n_mc]
    lu2 = ws[o_lu2 : o_lu2 + n_lu]
    H_inv = ws[o_h : o_h + n * n].reshape((n, n))
    G = ws[o_g : o_g + m * n].reshape((m, n))
    HG = ws[o_hg : o_hg + (n + m) * 7].reshape((n + m, 7))
    w7 = ws[o_w7 : o_w7 + 7]
    hs_sign = ws[o_hs : o_hs + n_lu]
    sign = ws[o_sign : o_sign + k]
    HG[n, 6] = r0
    HG[n + 1, 6] = r1
    HG[n + 2, 6] = r2
    HG[n + 3, 6] = r3
    HG[n + 4, 6] = r4
    HG[n + 5, 6] = r5
    for j in range(k):
        HG[n + 6 + j, 6] = lu2[lay[HEADER + j]]
    return _inner(
        G,
        H_inv,
        HG,
        w7,
        MC,
        off,
        lu2,
        hs_sign,
        n,
        nw,
        h3,
        h4,
        tol,
        sign,
        dual_tol,
        res[n_mc : n_mc + n],
        res[:n_mc],
        res[n_mc + n :],
    )


#: What :func:`schur_solve_ws` calls: :func:`schur_solve`, or its compiled form
#: once :func:`load` has compiled it (numba binds globals when it compiles).
_inner: Callable[..., float] = schur_solve

_KERNEL: Callable[..., float] | None = None
_TRIED = False


def load() -> Callable[..., float] | None:
    """Return :func:`schur_solve_ws` compiled by numba, or None without numba."""
    global _KERNEL, _TRIED, _inner
    if _TRIED:
        return _KERNEL
    _TRIED = True
    try:
        jitted = njit(schur_solve, schur_solve_ws)
        if jitted is None:
            return None
        _inner, kernel = jitted
        # compile (or load from the cache) now, on a problem whose answer is known:
        # G = H^-1 = I (7 x 7), t = 1, so S = I + L and nu = z = (1, 1, 1, 1/2, 1/2, 1, 1)
        n = 7
        ws, lay = _identity_problem(n)
        res = np.zeros(3 * n + 1)
        worst = kernel(ws, lay, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1e-12, 0.0, res)
        out, z = res[:n], res[n + 1 : 2 * n + 1]
        expected = np.array([1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0])
        if not (
            worst == 0.0
            and np.allclose(z, expected, rtol=0, atol=1e-15)
            and np.allclose(out, expected)
        ):
            return None
        _KERNEL = kernel
    except Exception:  # a broken numba install or a compile error: the numpy path
        _KERNEL = None
    return _KERNEL


def _identity_problem(n: int) -> tuple[Array, NDArray[np.int64]]:
    """Return a workspace and layout with G = H^-1 = I (n x n), w7 = e_6, r = 1.

    MC is I with one zero slack row below (its bound's sign 0: slack 0).
    Rows 6.. are taken at a lower bound (sign -1) whose bound is 1: their
    multipliers -nu = -1 <= 0 have the right sign.
    """
    eye = np.eye(n).ravel()
    parts = {
        "MC": np.vstack([np.eye(n), np.zeros((1, n))]).ravel(),
        "off": np.zeros(n + 1),
        "lu2": np.ones(1),
        "H": eye,
        "G": eye,
        "HG": np.zeros(2 * n * 7),
        "w7": np.array([0, 0, 0, 0, 0, 0, 1.0]),
        "hs": np.zeros(1),
        "sign": -np.ones(n - 6),
    }
    offsets, start = [], 0
    for a in parts.values():
        offsets.append(start)
        start += a.size
    ws = np.concatenate(list(parts.values()))
    # nw = n: every row of MC is a wrench row, no slacks; lu2 has one entry (the bound)
    lay = pack_layout(n, n, n + 1, n, offsets, [0] * (n - 6))
    return ws, lay
