"""The active-set path's kernel, run as plain Python against numpy's own solve."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_sim.balance import kkt_kernel

ANY = np.array([1.0])  # with an infinite dual tolerance: any sign


def _problem(rng, m=7, n=12, nw=6, n_in=5):
    G = rng.normal(size=(m, n))
    A = rng.normal(size=(n, n))
    H_inv = A @ A.T + n * np.eye(n)
    HG = rng.normal(size=(n + m, 7))
    # [H^-1 d_map, 0; G H^-1 d_map, r], as the QP builds it
    HG[:n, 6] = 0.0
    HG[n:, :6] = G @ HG[:n, :6]
    w7 = rng.normal(size=7)
    MC = rng.normal(size=(nw + 2 * n_in, n))
    off = rng.normal(size=nw + 2 * n_in)
    lu2 = rng.normal(size=2 * n_in)
    hs_sign = rng.choice([-1.0, 0.0, 1.0], size=2 * n_in)
    return G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw


def _reference(G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw, h3=0.3, h4=0.2):
    S = G @ H_inv @ G.T + np.diag([0, 0, 0, h3, h4, 0, 0])
    hdt = HG @ w7
    nu = np.linalg.solve(S, hdt[n:])
    z = H_inv @ G.T @ nu - hdt[:n]
    out = MC @ z + np.concatenate([off[:nw], lu2 * hs_sign])
    return nu, z, out


@pytest.mark.parametrize("seed", range(5))
def test_schur_solve_matches_numpy(seed):
    G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw = _problem(np.random.default_rng(seed))
    nu_ref, z_ref, out_ref = _reference(G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw)
    m = G.shape[0]
    z, out, nu = np.zeros(n), np.zeros(MC.shape[0]), np.zeros(m)
    right = np.array([-np.sign(nu_ref[6])])  # the sign its multiplier -nu[6] has
    worst = kkt_kernel.schur_solve(
        G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw, 0.3, 0.2, 1e-6, right, 1e-9, z, out, nu
    )
    np.testing.assert_allclose(nu, nu_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(z, z_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(out, out_ref, rtol=1e-10, atol=1e-10)
    assert worst == pytest.approx(out_ref[nw:].min(), rel=1e-12, abs=1e-12)
    # the other sign: that multiplier is not dual feasible, no certificate
    worst = kkt_kernel.schur_solve(
        G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw, 0.3, 0.2, 1e-6, -right, 1e-9, z, out, nu
    )
    assert worst == -math.inf


def test_a_com_coordinate_held_at_its_bound_drops_its_diagonal_term():
    """h4 = 0: the CoM x row is a plain equality (the CoM held at a bound)."""
    G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw = _problem(np.random.default_rng(7))
    nu_ref, z_ref, _ = _reference(G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw, h4=0.0)
    z, out, nu = np.zeros(n), np.zeros(MC.shape[0]), np.zeros(G.shape[0])
    worst = kkt_kernel.schur_solve(
        G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw, 0.3, 0.0, 1e-6, ANY, math.inf, z, out, nu
    )
    assert worst > -math.inf
    np.testing.assert_allclose(nu, nu_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(z, z_ref, rtol=1e-10, atol=1e-12)
    # row 4 holds exactly (no multiplier term), row 3 with its 0.3 nu_3
    t = HG[n:, 6] * w7[6]
    assert abs(G[4] @ z - t[4]) < 1e-9
    assert abs(G[3] @ z + 0.3 * nu[3] - t[3]) < 1e-9


def test_schur_solve_reports_a_singular_system_and_nan_slacks():
    G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw = _problem(np.random.default_rng(9))
    m = G.shape[0]
    z, out, nu = np.zeros(n), np.zeros(MC.shape[0]), np.zeros(m)
    G[6] = G[5]  # two equal rows with other right-hand sides: S is singular
    HG[n:, :6] = G @ HG[:n, :6]
    HG[n + 6, 6] = HG[n + 5, 6] + 1.0
    args = (H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw, 0.3, 0.2, 1e-6, ANY, math.inf, z, out, nu)
    assert kkt_kernel.schur_solve(G, *args) == -math.inf
    G[6] += 1.0  # independent again: solved
    HG[n:, :6] = G @ HG[:n, :6]
    assert kkt_kernel.schur_solve(G, *args) > -math.inf
    lu2[0] = math.nan
    hs_sign[0] = 1.0
    assert kkt_kernel.schur_solve(G, *args) == -math.inf


def _packed(G, H_inv, HG, w7, MC, off, lu2, hs_sign, sign, bidx):
    """Return (ws, layout) holding the arrays as CentroidalQP lays them out."""
    parts = [MC, off, lu2, H_inv, G, HG, w7, hs_sign, sign]
    offsets = np.cumsum([0] + [a.size for a in parts[:-1]]).tolist()
    ws = np.concatenate([np.ravel(a) for a in parts])
    n, nw = G.shape[1], MC.shape[0] - lu2.size
    return ws, kkt_kernel.pack_layout(n, nw, MC.shape[0], G.shape[0], offsets, bidx)


@pytest.mark.parametrize("compiled", [False, True])
def test_the_workspace_form_writes_the_right_hand_sides_and_solves_the_same(compiled):
    """schur_solve_ws: r from its six arguments and the active rows' bounds, then schur_solve."""
    if compiled:
        pytest.importorskip("numba")
    G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw = _problem(np.random.default_rng(11))
    m = G.shape[0]
    sign, bidx = np.array([-1.0]), [3]  # row 6 sits on lu2[3]
    r6 = HG[n : n + 6, 6].copy()
    ref = HG.copy()
    ref[n + 6, 6] = lu2[3]
    z, out, nu = np.zeros(n), np.zeros(MC.shape[0]), np.zeros(m)
    want = kkt_kernel.schur_solve(
        G, H_inv, ref, w7, MC, off, lu2, hs_sign, n, nw, 0.3, 0.2, 1e-6, ANY, math.inf, z, out, nu
    )
    HG[n:, 6] = 99.0  # overwritten by the call
    ws, lay = _packed(G, H_inv, HG, w7, MC, off, lu2, hs_sign, sign, bidx)
    f = kkt_kernel.load() if compiled else kkt_kernel.schur_solve_ws
    assert f is not None
    res = np.full(MC.shape[0] + n + m, np.nan)
    got = f(ws, lay, *r6.tolist(), 0.3, 0.2, 1e-6, math.inf, res)
    assert got == pytest.approx(want, rel=1e-13, abs=1e-13)
    np.testing.assert_allclose(res[: MC.shape[0]], out, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(res[MC.shape[0] : MC.shape[0] + n], z, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(res[MC.shape[0] + n :], nu, rtol=1e-13, atol=1e-13)
    # the right-hand sides it wrote into HG's last column, in the workspace
    hg0 = lay[10]
    written = ws[hg0 : hg0 + (n + m) * 7].reshape(n + m, 7)[n:, 6]
    np.testing.assert_array_equal(written, ref[n:, 6])
    # a multiplier of the wrong sign (row 6 taken at the other bound): no certificate
    right = -np.sign(nu[6])
    ws, lay = _packed(G, H_inv, HG, w7, MC, off, lu2, hs_sign, np.array([-right]), bidx)
    assert f(ws, lay, *r6.tolist(), 0.3, 0.2, 1e-6, 1e-9, res) == -math.inf


def test_pack_layout_checks_its_sizes():
    with pytest.raises(ValueError, match="9 offsets and m - 6 bound indices"):
        kkt_kernel.pack_layout(12, 6, 16, 8, list(range(9)), [0])


def test_the_compiled_kernel_equals_the_python_one():
    pytest.importorskip("numba")
    kernel = kkt_kernel.load()
    assert kernel is not None
    compiled = kkt_kernel._inner  # schur_solve as load() compiled it
    assert compiled is not kkt_kernel.schur_solve
    G, H_inv, HG, w7, MC, off, lu2, hs_sign, n, nw = _problem(np.random.default_rng(4))
    outs = []
    for f in (compiled, kkt_kernel.schur_solve):
        z, out, nu = np.zeros(n), np.zeros(MC.shape[0]), np.zeros(G.shape[0])
        worst = f(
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
            0.3,
            0.2,
            1e-6,
            ANY,
            math.inf,
            z,
            out,
            nu,
        )
        outs.append((worst, z, out, nu))
    assert outs[0][0] == pytest.approx(outs[1][0], rel=1e-13)
    for a, b in zip(outs[0][1:], outs[1][1:], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
