"""The compiled turn of the parametric simplex against the numpy one."""

import math

import numpy as np
import pytest

from balance_sim.balance import projection, support_area, turn_kernel
from balance_sim.balance.stance import load_stance
from balance_sim.scenario import SCENARIO_DIR

L_SQUARE = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


def _square_tableau():
    """0 <= x, y <= 1 with slacks (x, y, s1, s2), optimal for d = (1, 0) on basis (x, s2)."""
    T = np.array(
        [
            [1.0, 0.0, 1.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0, 1.0],
            [0.0, 0.0, -1.0, 0.0, -1.0],  # reduced costs of L_x; -x
            [0.0, 1.0, 0.0, 0.0, 0.0],  # reduced costs of L_y; -y
        ]
    )
    return T, np.array([0, 3], dtype=np.int64)


def test_the_python_turn_traces_the_unit_square():
    """The uncompiled function: the corners, CCW, the edge x = 1 walked first."""
    T, basis = _square_tableau()
    points, info = np.zeros((20, 2)), np.zeros(4)
    status = turn_kernel.turn(
        T, 2, basis, L_SQUARE[0], L_SQUARE[1], 0, 18, 1e-9, 1e-10, 1e-9, points, info
    )
    assert status == turn_kernel.OK
    assert int(info[0]) == 4
    np.testing.assert_array_equal(points[:4], [[1, 1], [0, 1], [0, 0], [1, 0]])
    # and the numpy turn on the same tableau
    T, basis = _square_tableau()
    tab = projection._Tableau(T, basis.tolist())
    ref = projection._turn(tab, L_SQUARE, 18, compiled=False)
    np.testing.assert_array_equal(ref.vertices, points[:4])
    assert ref.pivots == int(info[1])


def _equilibrium_problems():
    """The exact CSA's projection problems of the shipped stances, moved a little."""
    rng = np.random.default_rng(5)
    problems = []
    spy_calls = []
    orig = projection.project_standard_form

    def spy(A, b, L, max_pivots=5000, compiled=True):
        spy_calls.append((A.copy(), b.copy(), L.copy()))
        return orig(A, b, L, max_pivots, compiled=compiled)

    for name in ("push_wall", "wipe", "wipe_far_feet"):
        stance = load_stance(SCENARIO_DIR / "stances" / f"{name}.toml")
        for shift in (0.0, 1e-3, 3e-2):
            contacts = [
                c.with_changes(position=c.position + np.append(rng.uniform(-shift, shift, 2), 0))
                for c in stance.contacts
            ]
            spy_calls.clear()
            support_area.project_standard_form = spy
            try:
                support_area.support_area(
                    contacts, stance.mass, stance.gravity, method="exact", closed_form=False
                )
            finally:
                support_area.project_standard_form = orig
            problems.extend(spy_calls)
    return problems


def test_the_compiled_turn_gives_the_numpy_polygons():
    pytest.importorskip("numba")
    assert turn_kernel.load() is not None
    problems = _equilibrium_problems()
    assert len(problems) >= 9
    rng = np.random.default_rng(1)
    # and random polytopes, some with duplicated columns (ties)
    for k in range(20):
        m, n = int(rng.integers(3, 8)), int(rng.integers(12, 50))
        problems.append(_random_polytope(rng, m, n, duplicate=bool(k % 2)))
    for A, b, L in problems:
        fast = projection.project_standard_form(A, b, L, compiled=True)
        slow = projection.project_standard_form(A, b, L, compiled=False)
        assert fast.status == slow.status == "ok"
        assert fast.vertices.shape == slow.vertices.shape
        np.testing.assert_allclose(fast.vertices, slow.vertices, rtol=0, atol=1e-12)


def test_the_compiled_turn_reports_unbounded_and_runaway_turns():
    pytest.importorskip("numba")
    A = np.array([[1.0, 1.0, 0.0]])
    L = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rays = []
    for compiled in (True, False):
        res = projection.project_standard_form(A, np.array([1.0]), L, compiled=compiled)
        assert res.status == "unbounded"
        assert res.ray is not None and math.isclose(float(np.linalg.norm(res.ray)), 1.0)
        rays.append(res.ray)
    np.testing.assert_allclose(rays[0], rays[1], atol=1e-15)
    A, b, L = _random_polytope(np.random.default_rng(3), 5, 30)
    for compiled in (True, False):
        with pytest.raises(RuntimeError, match="parametric simplex did not terminate"):
            projection.project_standard_form(A, b, L, max_pivots=2, compiled=compiled)


def _random_polytope(rng, m, n, duplicate=False):
    """A bounded {x >= 0 : A x = b} (sum x = 1) with a feasible point; L random."""
    A = rng.normal(size=(m, n))
    A[-1] = 1.0
    L = rng.normal(size=(2, n))
    if duplicate:
        A[:, 1] = A[:, 0]  # a duplicated column: ties in the turn
        L[:, 1] = L[:, 0]
    x0 = rng.exponential(size=n) * (rng.random(n) < 0.6)
    x0[0] += 0.1
    return A, A @ (x0 / x0.sum()), L
