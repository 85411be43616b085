"""The parametric-simplex projection against support values from HiGHS."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from balance_sim.balance import polygon
from balance_sim.balance.projection import project_by_support_lps, project_standard_form


def support(A, b, L, d):
    res = linprog(-(d @ L), A_eq=A, b_eq=b, bounds=[(0, None)] * A.shape[1], method="highs")
    assert res.status == 0
    return -res.fun


def random_polytope(rng, m, n, degenerate=False):
    A = rng.normal(size=(m, n))
    A[-1] = 1.0  # sum(x) = 1: bounded
    if degenerate:
        A[:, 1] = A[:, 0]  # a duplicated column
        A[:-1, 2] = 0.0  # a column that only the sum row sees
        A[:, 3] = 0.5 * A[:, 4] + 0.5 * A[:, 5]  # a combination of two others
    x0 = rng.exponential(size=n) * (rng.random(n) < 0.6)
    x0[0] += 0.1
    x0 /= x0.sum()
    b = A @ x0
    L = rng.normal(size=(2, n))
    if degenerate:
        L[:, 1] = L[:, 0]
    return A, b, L


@pytest.mark.parametrize("degenerate", [False, True])
def test_polygon_matches_support_values(degenerate):
    rng = np.random.default_rng(42 + degenerate)
    for _ in range(10):
        m, n = int(rng.integers(3, 7)), int(rng.integers(12, 40))
        A, b, L = random_polytope(rng, m, n, degenerate)
        res = project_standard_form(A, b, L)
        assert res.status == "ok"
        V = res.vertices
        assert polygon.area(V) >= 0.0  # counter-clockwise
        if len(V) >= 3:
            assert polygon.area(polygon.convex_hull(V)) == pytest.approx(polygon.area(V))
            assert len(polygon.convex_hull(V)) == len(V)  # every vertex is a corner
        for th in np.linspace(0, 2 * math.pi, 40, endpoint=False) + 0.01:
            d = np.array([math.cos(th), math.sin(th)])
            assert (V @ d).max() == pytest.approx(support(A, b, L, d), abs=1e-9)


def test_infeasible_and_unbounded():
    A = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    assert project_standard_form(A, np.array([-1.0, 1.0]), np.eye(2, 3)).status == "infeasible"
    # x2 free to grow with nothing bounding it, and L sees it
    A = np.array([[1.0, 1.0, 0.0]])
    res = project_standard_form(A, np.array([1.0]), np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    assert res.status == "unbounded"
    assert res.ray is not None
    # the same unbounded variable, invisible to L: a bounded segment
    res = project_standard_form(A, np.array([1.0]), np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
    assert res.status == "ok"
    np.testing.assert_allclose(sorted(map(tuple, res.vertices)), [(0.0, 1.0), (1.0, 0.0)])


def test_redundant_rows_and_a_point():
    # two identical rows (phase 1 drops one) and a single feasible point
    A = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    res = project_standard_form(A, np.array([2.0, 2.0, 3.0]), np.eye(2))
    assert res.status == "ok"
    np.testing.assert_allclose(res.vertices, [[2.0, 3.0]])


def test_fallback_iterative_projection_agrees():
    rng = np.random.default_rng(3)
    for _ in range(4):
        A, b, L = random_polytope(rng, 4, 20, degenerate=True)
        exact = project_standard_form(A, b, L)
        slow = project_by_support_lps(A, b, L, tol=1e-9)
        assert slow.status == "ok"
        assert polygon.hausdorff(exact.vertices, slow.vertices) < 1e-7


def test_support_area_falls_back_when_the_simplex_gives_up(monkeypatch):
    from balance_sim.balance import support_area as sa
    from balance_sim.balance.contact import Contact

    feet = [
        Contact.from_normal(n, [0.0, y, 0.0], [0, 0, 1], [1, 0, 0], 0.12, 0.065, 0.5)
        for n, y in (("l", 0.1), ("r", -0.1))
    ]
    hand = Contact.from_normal(
        "h",
        [0.45, -0.2, 1.0],
        [-1, 0, 0],
        [0, 0, 1],
        0.1,
        0.05,
        0.1,
        mode="prescribed",
        normal_force=60.0,
    )
    fast = sa.support_area([*feet, hand], 39.0, method="exact")

    def give_up(*args, **kwargs):
        raise RuntimeError("simplex did not terminate")

    monkeypatch.setattr(sa, "project_standard_form", give_up)
    slow = sa.support_area([*feet, hand], 39.0, method="exact")
    assert polygon.hausdorff(fast.vertices, slow.vertices) < 1e-6


def test_phase_one_start_gives_the_same_polygon_as_the_dual_start(monkeypatch):
    from balance_sim.balance import projection

    rng = np.random.default_rng(8)
    problems = [random_polytope(rng, 5, 30, degenerate=d) for d in (False, True, True)]
    fast = [project_standard_form(*p) for p in problems]
    monkeypatch.setattr(projection, "_crash", lambda A, b, L: None)
    for p, f in zip(problems, fast, strict=True):
        slow = project_standard_form(*p)
        assert slow.status == f.status == "ok"
        assert len(slow.vertices) == len(f.vertices)
        assert polygon.hausdorff(slow.vertices, f.vertices) < 1e-9
