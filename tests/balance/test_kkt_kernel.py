"""solve_kkt against numpy's solve of the same KKT system, and its certificate."""

from __future__ import annotations

import numpy as np
from doubles import interpreted

from balance_sim.balance.kkt_kernel import solve_kkt


def _qp(seed, n=12, ne=3, n_in=20):
    """A random strictly convex QP whose optimum has some rows at their bounds."""
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    P = M @ M.T + n * np.eye(n)
    A = rng.normal(size=(ne, n))
    C = rng.normal(size=(n_in, n))
    x0 = rng.normal(size=n)
    b = A @ x0
    cx = C @ x0
    l = cx - rng.uniform(0.0, 1.0, n_in)  # noqa: E741
    u = cx + rng.uniform(0.0, 1.0, n_in)
    l[::3] = -np.inf
    q = rng.normal(scale=20.0, size=n)
    return P, q, A, b, C, l, u


def _kkt(P, q, A, b, C, l, u, rows, upper):  # noqa: E741
    """numpy's solve of the same system: (x, y, z_W)."""
    n, ne, k = P.shape[0], A.shape[0], len(rows)
    G = np.vstack([A, C[rows]])
    K = np.block([[P, G.T], [G, np.zeros((ne + k, ne + k))]])
    r = np.where(upper, u[rows], l[rows])
    sol = np.linalg.solve(K, np.concatenate([-q, b, r]))
    return sol[:n], sol[n : n + ne], sol[n + ne :]


def _call(P, q, A, b, C, l, u, rows, upper, dual_tol=1e-9):  # noqa: E741
    x, y, z = np.empty(P.shape[0]), np.empty(A.shape[0]), np.empty(C.shape[0])
    rows = np.asarray(rows, dtype=np.int64)
    upper = np.asarray(upper, dtype=bool)
    ok = solve_kkt(P, q, A, b, C, l, u, rows, upper, 1e-12, dual_tol, 1e-8, x, y, z)
    return ok, x, y, z


def _optimal_set(P, q, A, b, C, l, u):  # noqa: E741
    """The optimum's active set, by daqp (an independent active-set solver)."""
    import daqp

    sense = np.zeros(A.shape[0] + C.shape[0], dtype=np.int32)
    sense[: A.shape[0]] = 5
    _, _, flag, info = daqp.solve(
        P,
        q,
        np.vstack([A, C]),
        np.concatenate([b, np.minimum(u, 1e30)]),
        np.concatenate([b, np.maximum(l, -1e30)]),
        sense,
    )
    assert flag == 1
    lam = np.asarray(info["lam"])[A.shape[0] :]
    rows = np.flatnonzero(lam != 0.0)
    return rows, lam[rows] > 0.0


def test_the_optimums_active_set_is_certified_and_solved_as_numpy_solves_it():
    for seed in range(20):
        qp = _qp(seed)
        rows, upper = _optimal_set(*qp)
        assert rows.size > 0
        ok, x, y, z = _call(*qp, rows, upper)
        assert ok
        x_ref, y_ref, zw_ref = _kkt(*qp, rows, upper)
        np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-10)
        np.testing.assert_allclose(y, y_ref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(z[rows], zw_ref, rtol=0, atol=1e-9)
        assert np.count_nonzero(z) <= rows.size  # zero off the active set


def test_the_certificate_rejects_wrong_signs_violated_rows_and_singular_systems():
    qp = _qp(4)
    rows, upper = _optimal_set(*qp)
    # an active row read at its other bound (where it has one) gives an infeasible point
    # or a multiplier of the wrong sign
    flipped = upper.copy()
    flipped[0] = not flipped[0]
    assert not _call(*qp, rows, flipped)[0]
    # a row repeated: a singular system
    assert not _call(*qp, np.append(rows, rows[0]), np.append(upper, upper[0]))[0]
    # a binding row dropped: its point (numpy's) violates that row, so even a
    # check of feasibility alone fails
    _, _, _, _, C, l, u = qp  # noqa: E741
    cx = C @ _kkt(*qp, rows[1:], upper[1:])[0]
    assert max(np.max(cx - u), np.max(l - cx)) > 1e-3
    assert not _call(*qp, rows[1:], upper[1:], dual_tol=np.inf)[0]


def _seeded_solve():
    """solve_kkt on QP 7's optimal active set: [ok, x] (also run by the interpreted copy)."""
    qp = _qp(7)
    rows, upper = _optimal_set(*qp)
    ok, x, _, _ = _call(*qp, rows, upper)
    return [bool(ok), x.tolist()]


def test_the_same_source_interpreted_gives_the_same_point():
    """NUMBA_DISABLE_JIT=1 runs solve_kkt as plain Python: the same function, the same answer."""
    _, x = _seeded_solve()
    ok, x_py = interpreted(__file__, "_seeded_solve")
    assert ok
    np.testing.assert_allclose(x_py, x, rtol=0, atol=1e-12)
