"""The parametric simplex's turn: the unit square, HiGHS's support values, its source run plain."""

from __future__ import annotations

import math

import numpy as np
import pytest
from doubles import interpreted
from scipy.optimize import linprog

from balance_sim.balance import projection, turn_kernel
from balance_sim.balance.equilibrium_lp import build_equilibrium_lp
from balance_sim.balance.stance import load_stance
from balance_sim.scenario import SCENARIO_DIR

L_SQUARE = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


def test_the_turn_traces_the_unit_square_from_a_tie():
    """0 <= x, y <= 1 with slacks (x, y, s1, s2), optimal for d = (1, 0) on basis (x, s2).

    The basis is optimal along the whole edge x = 1: the turn first walks it
    (a tie at theta = 0), then visits the corners counter-clockwise.
    """
    T = np.array(
        [
            [1.0, 0.0, 1.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0, 1.0],
            [0.0, 0.0, -1.0, 0.0, -1.0],  # reduced costs of L_x; -x
            [0.0, 1.0, 0.0, 0.0, 0.0],  # reduced costs of L_y; -y
        ]
    )
    basis = np.array([0, 3], dtype=np.int64)
    points, info = np.zeros((20, 2)), np.zeros(4)
    status = turn_kernel.turn(
        T, 2, basis, L_SQUARE[0], L_SQUARE[1], 0, 18, 1e-9, 1e-10, 1e-9, points, info
    )
    assert status == turn_kernel.OK
    assert int(info[0]) == 4
    np.testing.assert_array_equal(points[:4], [[1, 1], [0, 1], [0, 0], [1, 0]])


def _stance_problems():
    """The exact CSA's LPs of the shipped stances, moved a little."""
    rng = np.random.default_rng(5)
    out = []
    for name in ("push_wall", "wipe", "wipe_far_feet"):
        stance = load_stance(SCENARIO_DIR / "stances" / f"{name}.toml")
        for shift in (0.0, 1e-3, 3e-2):
            contacts = [
                c.with_changes(position=c.position + np.append(rng.uniform(-shift, shift, 2), 0))
                for c in stance.contacts
            ]
            lp = build_equilibrium_lp(contacts, stance.mass * stance.gravity, None)
            assert lp is not None
            out.append(lp)
    return out


def test_the_stances_polygons_have_the_support_values_of_highs():
    for A, b, L in _stance_problems():
        res = projection.project_standard_form(A, b, L)
        assert res.status == "ok" and len(res.vertices) >= 4
        for th in np.linspace(0.0, 2 * math.pi, 24, endpoint=False) + 0.013:
            d = np.array([math.cos(th), math.sin(th)])
            lp = linprog(-(d @ L), A_eq=A, b_eq=b, bounds=[(0, None)] * A.shape[1])
            assert lp.status == 0
            assert abs((res.vertices @ d).max() + lp.fun) <= 1e-9


def test_unbounded_and_runaway_turns_are_reported():
    A = np.array([[1.0, 1.0, 0.0]])
    L = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    res = projection.project_standard_form(A, np.array([1.0]), L)
    assert res.status == "unbounded"
    assert res.ray is not None and math.isclose(float(np.linalg.norm(res.ray)), 1.0)
    A, b, L = _stance_problems()[0]
    with pytest.raises(RuntimeError, match=r"^parametric simplex did not terminate$"):
        projection.project_standard_form(A, b, L, max_pivots=2)


def _polygons():
    """The stance problems' projected vertices (also run by the interpreted copy)."""
    return [projection.project_standard_form(*p).vertices.tolist() for p in _stance_problems()]


def test_the_same_source_interpreted_gives_the_same_polygons():
    """NUMBA_DISABLE_JIT=1 runs turn() as plain Python: the same vertices."""
    here = _polygons()
    there = interpreted(__file__, "_polygons")
    assert [len(v) for v in there] == [len(v) for v in here]
    for a, b in zip(here, there, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
