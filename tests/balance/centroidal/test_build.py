"""build_problem against the definitions it encodes: Newton-Euler, the cones, the cost."""

from __future__ import annotations

import numpy as np
import pytest
from qp_reference import FEET, MASS, G, desired_wrenches, hand

from balance_sim.balance.centroidal import CentroidalSettings, build_problem
from balance_sim.balance.contact import ContactMode
from balance_sim.balance.wrench_cone import cone_rows_world
from balance_sim.exceptions import InputError

SETTINGS = CentroidalSettings(MASS, G, 0.78, np.array([[-0.3, 0.3], [-0.2, 0.25]]))
MG = MASS * G
STANCES = {
    mode: [*FEET, hand(mode, 40.0, s=(0, 0.6, -0.8))] for mode in ("prescribed", "sliding", "fixed")
}


def _world(problem, x):
    """The CoM (x, y) and the world wrenches (6,) about each contact point at x."""
    return problem.com(x)[:2], {k: w.as_vector() for k, w in problem.wrenches(x).items()}


@pytest.mark.parametrize("mode", STANCES)
def test_the_equality_rows_are_newton_euler_about_the_origin(mode):
    contacts = STANCES[mode]
    problem = build_problem(contacts, (0.05, 0.01), SETTINGS)
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = rng.normal(scale=50.0, size=problem.n)
        com, wrenches = _world(problem, x)
        total = np.zeros(6)
        for c in contacts:
            f, tau = wrenches[c.name][:3], wrenches[c.name][3:]
            total += np.concatenate([f, np.cross(c.position, f) + tau])
        target = np.array([0.0, 0.0, MG, MG * com[1], -MG * com[0], 0.0])
        np.testing.assert_allclose(problem.A @ x - problem.b, total - target, atol=1e-9)


@pytest.mark.parametrize("mode", STANCES)
def test_the_rows_are_the_world_cones_and_the_modes(mode):
    contacts = STANCES[mode]
    problem = build_problem(contacts, (0.05, 0.01), SETTINGS)
    rng = np.random.default_rng(2)
    x = rng.normal(scale=30.0, size=problem.n)
    com, wrenches = _world(problem, x)
    cx, rows = problem.C @ x, iter(range(problem.C.shape[0]))
    for c in contacts:
        W = wrenches[c.name]
        f_loc, t_loc = c.rotation.T @ W[:3], c.rotation.T @ W[3:]
        if c.mode is ContactMode.SLIDING:
            # the force is the sliding force, the yaw torque follows the CoP
            np.testing.assert_allclose(W[:3], c.sliding_force(), atol=1e-12)
            s = c.sliding_direction_local
            assert t_loc[2] == pytest.approx(c.friction * (s @ t_loc[:2]), abs=1e-12)
            r0, r1 = next(rows), next(rows)  # |tau_x| <= Y N, |tau_y| <= X N
            assert (cx[r0], problem.u[r0]) == pytest.approx((t_loc[0], c.half_width * 40.0))
            assert (cx[r1], problem.u[r1]) == pytest.approx((t_loc[1], c.half_length * 40.0))
            continue
        # the 16 cone rows: (C x - u) is the world cone U_w W
        cone = [next(rows) for _ in range(16)]
        np.testing.assert_allclose(cx[cone] - problem.u[cone], cone_rows_world(c) @ W, atol=1e-9)
        if c.mode is ContactMode.PRESCRIBED:
            assert f_loc[2] == pytest.approx(40.0, abs=1e-12)
        else:
            r = next(rows)  # f_min <= f_z <= f_max
            assert cx[r] == pytest.approx(f_loc[2], abs=1e-12)
            assert (problem.l[r], problem.u[r]) == (0.0, np.inf)
    box = [next(rows), next(rows)]  # the CoM box, scaled by m g
    np.testing.assert_allclose(cx[box], MG * com, atol=1e-9)
    np.testing.assert_allclose(problem.l[box], MG * SETTINGS.com_bounds[:, 0])
    np.testing.assert_allclose(problem.u[box], MG * SETTINGS.com_bounds[:, 1])
    assert next(rows, None) is None


@pytest.mark.parametrize("mode", STANCES)
def test_the_objective_is_the_weighted_distance_to_the_desired_com_and_wrenches(mode):
    contacts = STANCES[mode]
    c_des = (0.05, 0.01)
    problem = build_problem(contacts, c_des, SETTINGS)
    desired = desired_wrenches(contacts, c_des)

    def cost(x):
        com, wrenches = _world(problem, x)
        c = 1e4 * MG**2 * np.sum((com - c_des) ** 2)
        return c + sum(np.sum((wrenches[k] - desired[k]) ** 2) for k in wrenches)

    rng = np.random.default_rng(3)
    x0 = rng.normal(scale=20.0, size=problem.n)
    for _ in range(4):
        x1 = rng.normal(scale=20.0, size=problem.n)
        # equal up to a constant: compare differences
        expected = cost(x1) - cost(x0)
        assert problem.objective(x1) - problem.objective(x0) == pytest.approx(expected, rel=1e-9)
    np.testing.assert_array_equal(problem.P, problem.P.T)
    assert np.linalg.eigvalsh(problem.P).min() > 0.0


def test_problems_of_one_layout_share_their_rows_and_others_do_not():
    a = build_problem(STANCES["prescribed"], (0.0, 0.0), SETTINGS)
    b = build_problem([*FEET, hand("prescribed", 55.0)], (0.1, 0.0), SETTINGS)
    c = build_problem(STANCES["sliding"], (0.0, 0.0), SETTINGS)
    assert a.C is b.C and a.C is not c.C
    assert not a.C.flags.writeable
    assert a.names == ("right_foot", "left_foot", "right_hand")
    assert [sl.stop - sl.start for sl in c.slices] == [6, 6, 2]  # the free variables


def test_a_normal_force_outside_its_bounds_is_the_problems_reason():
    c = hand(force=60.0).with_changes(min_normal_force=70.0)
    problem = build_problem([*FEET, c], (0.0, 0.0), SETTINGS)
    assert problem.infeasible_reason == (
        "contact 'right_hand': normal_force 60 N is outside its bounds [70, inf] N"
    )


def test_bad_contacts_and_targets_are_input_errors():
    with pytest.raises(InputError, match="at least one contact"):
        build_problem([], (0.0, 0.0), SETTINGS)
    with pytest.raises(InputError, match="duplicate contact names: left_foot"):
        build_problem([FEET[1], FEET[1]], (0.0, 0.0), SETTINGS)
    with pytest.raises(InputError, match=r"com_des must be two finite numbers \(x, y\), m"):
        build_problem(FEET, (0.0, np.inf), SETTINGS)
    with pytest.raises(InputError, match="com_des must be two finite numbers"):
        build_problem(FEET, (0.0, 0.0, 1.0), SETTINGS)
