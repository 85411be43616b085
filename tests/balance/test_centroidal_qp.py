"""Tests of the centroidal QP against an independent full formulation.

The reference here is written in the paper's variables (CoM x, y and one world
wrench per contact, torque about the contact point), with the lead's
world-frame cone rows, so it shares nothing with the QP's reduced variables.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import qpsolvers
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from balance_sim.balance.centroidal import (
    CentroidalQP,
    QPStatus,
    SolverError,
    contact_residuals,
)
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.stance import load_stance
from balance_sim.balance.support_area import support_area
from balance_sim.balance.wrench_cone import cone_rows_world, contact_inequalities_world
from balance_sim.exceptions import InputError

STANCES = Path(__file__).resolve().parents[2] / "scenarios" / "stances"
MASS = 39.0
G = 9.81


def foot(name: str, y: float, x: float = 0.0, yaw: float = 0.0, mu: float = 0.5) -> Contact:
    return Contact.from_normal(
        name, [x, y, 0.0], [0, 0, 1], [math.cos(yaw), math.sin(yaw), 0], 0.12, 0.065, mu
    )


def hand(mode: str = "prescribed", force: float = 60.0, s=(0, 1, 0), mu: float = 0.1) -> Contact:
    kwargs: dict = {"mode": ContactMode(mode)}
    if mode != "fixed":
        kwargs["normal_force"] = force
    if mode == "sliding":
        kwargs["sliding_direction"] = np.asarray(s, dtype=float)
    return Contact.from_normal(
        "right_hand", [0.45, -0.2, 1.0], [-1, 0, 0], [0, 0, 1], 0.1, 0.05, mu, **kwargs
    )


FEET = [foot("right_foot", -0.1), foot("left_foot", 0.1)]


# --------------------------------------------------------------- reference
def full_constraints(contacts, mass=MASS, gravity=G, com_bounds=None):
    """Return (A_eq, b_eq, A_ub, b_ub) in y = (x, y, W_1, ..., W_n), world wrenches."""
    n = 2 + 6 * len(contacts)
    mg = mass * gravity
    A_eq, b_eq, A_ub, b_ub = [], [], [], []
    ne = np.zeros((6, n))
    ne[4, 0] = mg  # -(-mg x): moment y balance: sum M_y + mg x = 0
    ne[3, 1] = -mg  # sum M_x - mg y = 0
    for i, c in enumerate(contacts):
        sl = slice(2 + 6 * i, 8 + 6 * i)
        T = np.eye(6)
        px, py, pz = c.position
        T[3:, :3] = [[0, -pz, py], [pz, 0, -px], [-py, px, 0]]
        ne[:, sl] = T
        R = c.rotation
        if c.mode is ContactMode.SLIDING:
            f = c.sliding_force()
            for k in range(3):
                row = np.zeros(n)
                row[sl.start + k] = 1.0
                A_eq.append(row)
                b_eq.append(f[k])
            s = c.sliding_direction_local
            row = np.zeros(n)
            row[sl.start + 3 : sl.stop] = R[:, 2] - c.friction * (s[0] * R[:, 0] + s[1] * R[:, 1])
            A_eq.append(row)
            b_eq.append(0.0)
            N = c.normal_force
            for axis, half in ((0, c.half_width), (1, c.half_length)):
                for sign in (1.0, -1.0):
                    row = np.zeros(n)
                    row[sl.start + 3 : sl.stop] = sign * R[:, axis]
                    A_ub.append(row)
                    b_ub.append(half * N)
            continue
        Gc, hc = contact_inequalities_world(c)
        for g_row, h_val in zip(Gc, hc, strict=True):
            row = np.zeros(n)
            row[sl] = g_row
            A_ub.append(row)
            b_ub.append(h_val)
        if c.mode is ContactMode.PRESCRIBED:
            row = np.zeros(n)
            row[sl.start : sl.start + 3] = c.normal
            A_eq.append(row)
            b_eq.append(c.normal_force)
    rhs = np.array([0.0, 0.0, mg, 0.0, 0.0, 0.0])
    A_eq = [*ne, *A_eq]
    b_eq = [*rhs, *b_eq]
    if com_bounds is not None:
        for k in range(2):
            row = np.zeros(n)
            row[k] = 1.0
            A_ub.append(row)
            b_ub.append(com_bounds[k][1])
            A_ub.append(-row)
            b_ub.append(-com_bounds[k][0])
    return np.array(A_eq), np.array(b_eq), np.array(A_ub), np.array(b_ub)


def lp(contacts, objective_xy=(0.0, 0.0), com_bounds=None):
    """Maximise objective_xy . (x, y) over the equilibrium set; return linprog's result."""
    A_eq, b_eq, A_ub, b_ub = full_constraints(contacts, com_bounds=com_bounds)
    cost = np.zeros(A_eq.shape[1])
    cost[:2] = -np.asarray(objective_xy, dtype=float)
    return linprog(
        cost,
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=[(-5.0, 5.0)] * 2 + [(None, None)] * (A_eq.shape[1] - 2),
        method="highs",
    )


# ------------------------------------------------------------------- tests
def test_push_wall_shifts_the_com_by_h_f_over_mg():
    qp = CentroidalQP(MASS)
    com_des = np.array([0.2, 0.0])
    r = qp.solve_contacts([*FEET, hand()], com_des)
    assert r.ok
    # with the CoM weight dominant the QP reaches the (feasible) target
    assert np.linalg.norm(r.com[:2] - com_des) < 1e-3
    # and the feet take the wall's push: horizontal forces sum to +60 N
    fx = sum(w.force[0] for n, w in r.wrenches.items() if n != "right_hand")
    assert fx == pytest.approx(60.0, abs=1e-6)


def test_prescribed_normal_force_is_exact():
    for force in (0.0, 12.5, 60.0, 95.0):
        c = hand(force=force)
        r = CentroidalQP(MASS).solve_contacts([*FEET, c], (0.1, 0.0))
        assert r.ok
        assert float(r.wrenches["right_hand"].force @ c.normal) == pytest.approx(force, abs=1e-9)


def test_sliding_friction_opposes_the_motion_and_flips_with_it():
    forces = {}
    for s in ((0, 1, 0), (0, -1, 0), (0, 0.6, 0.8)):
        c = hand("sliding", force=30.0, s=s)
        r = CentroidalQP(MASS).solve_contacts([*FEET, c], (0.05, 0.0))
        assert r.ok
        f = r.wrenches["right_hand"].force
        tangential = f - (f @ c.normal) * c.normal
        direction = np.asarray(s, dtype=float) / np.linalg.norm(s)
        # kinetic friction: mu N, exactly against the sliding direction
        np.testing.assert_allclose(tangential, -0.1 * 30.0 * direction, atol=1e-9)
        assert f @ c.normal == pytest.approx(30.0, abs=1e-9)
        forces[s] = tangential
    np.testing.assert_allclose(forces[(0, 1, 0)], -forces[(0, -1, 0)], atol=1e-9)


def test_sliding_yaw_torque_matches_explicit_corner_forces():
    """tau_z = mu (s_x tau_x + s_y tau_y) for any corner normal forces (local frame)."""
    rng = np.random.default_rng(3)
    X, Y, mu, N = 0.1, 0.05, 0.3, 30.0
    corners = np.array([[X, Y, 0], [-X, Y, 0], [-X, -Y, 0], [X, -Y, 0]])
    for _ in range(200):
        angle = rng.uniform(0, 2 * math.pi)
        s = np.array([math.cos(angle), math.sin(angle), 0.0])
        n = rng.dirichlet(np.ones(4)) * N
        forces = n[:, None] * (np.array([0, 0, 1.0]) - mu * s)
        tau = np.sum(np.cross(corners, forces), axis=0)
        assert tau[2] == pytest.approx(mu * (s[0] * tau[0] + s[1] * tau[1]), abs=1e-12)
        cop = n @ corners / N
        # CoP = (-tau_y / N, tau_x / N), inside the patch
        assert cop[0] == pytest.approx(-tau[1] / N, abs=1e-12)
        assert cop[1] == pytest.approx(tau[0] / N, abs=1e-12)
        assert abs(tau[0]) <= Y * N + 1e-12 and abs(tau[1]) <= X * N + 1e-12


def test_sliding_hand_wrench_is_realised_by_corner_forces():
    """The QP's sliding wrench is that of nonnegative corner forces with kinetic friction."""
    c = hand("sliding", force=30.0, s=(0, 0.6, 0.8))
    r = CentroidalQP(MASS).solve_contacts([*FEET, c], (0.05, 0.0))
    assert r.ok
    w = r.wrenches["right_hand"]
    t_loc = c.rotation.T @ w.torque
    X, Y, N, mu = c.half_length, c.half_width, 30.0, c.friction
    s = np.array([*c.sliding_direction_local, 0.0])
    corners = np.array([[X, Y, 0], [-X, Y, 0], [-X, -Y, 0], [X, -Y, 0]])
    # corner normal forces with the QP's CoP: sum n = N, sum n c = N CoP
    cop = np.array([-t_loc[1] / N, t_loc[0] / N])
    A = np.vstack([np.ones(4), corners[:, 0], corners[:, 1]])
    res = linprog(np.zeros(4), A_eq=A, b_eq=[N, N * cop[0], N * cop[1]], bounds=[(0, None)] * 4)
    assert res.status == 0
    forces = res.x[:, None] * (np.array([0, 0, 1.0]) - mu * s)
    tau = np.sum(np.cross(corners, forces), axis=0)
    np.testing.assert_allclose(tau, t_loc, atol=1e-9)
    np.testing.assert_allclose(c.rotation @ forces.sum(axis=0), w.force, atol=1e-9)


def test_every_returned_wrench_is_inside_its_cone():
    for contacts in ([*FEET, hand()], [*FEET, hand("sliding", 30.0)], [*FEET, hand("fixed")]):
        r = CentroidalQP(MASS).solve_contacts(contacts, (0.1, -0.02))
        assert r.ok
        for c in contacts:
            if c.mode is ContactMode.SLIDING:
                continue
            W = r.wrenches[c.name].as_vector()
            assert np.max(cone_rows_world(c) @ W) <= 1e-7


def test_feasible_desired_com_is_reached_within_1mm():
    stance = load_stance(STANCES / "push_wall.toml")
    area = support_area(stance.contacts, stance.mass, method="exact")
    centre = area.chebyshev_center()
    qp = CentroidalQP(stance.mass)
    # points between the largest-margin centre and each vertex, 80 % of the way
    for vertex in area.vertices:
        target = centre + 0.8 * (vertex - centre)
        assert area.contains(target)
        r = qp.solve_contacts(stance.contacts, target)
        assert r.ok
        assert np.linalg.norm(r.com[:2] - target) < 1e-3


@pytest.mark.parametrize("name", ["push_wall.toml", "wipe.toml"])
def test_unreachable_desired_com_ends_on_the_boundary_nearest_to_it(name):
    stance = load_stance(STANCES / name)
    area = support_area(stance.contacts, stance.mass, method="exact")
    qp = CentroidalQP(stance.mass)
    for target in ([1.0, 0.0], [0.1, 0.6], [-0.5, -0.5], [0.4, 0.3]):
        target = np.asarray(target)
        assert not area.contains(target)
        r = qp.solve_contacts(stance.contacts, target)
        assert r.ok
        com = r.com[:2]
        # on the exact region's boundary (B2's support area, 1 mm)
        assert area.contains(com, tol=1e-3)
        step = (target - com) / np.linalg.norm(target - com)
        assert not area.contains(com + 1e-3 * step)
        # the nearest point: no point of the region is farther along target - com
        # (independent LP over the full formulation)
        res = lp(stance.contacts, objective_xy=step)
        assert res.status == 0
        assert -res.fun <= step @ com + 1e-4


def test_com_bounds_keep_the_com_in_the_box():
    bounds = [[-0.05, 0.08], [-0.3, 0.3]]
    qp = CentroidalQP(MASS, com_bounds=bounds)
    r = qp.solve_contacts([*FEET, hand()], (0.157, 0.0))
    assert r.ok
    assert r.com[0] == pytest.approx(0.08, abs=1e-6)
    assert r.residuals.inequality <= 1e-7
    # a box outside the region leaves no equilibrium
    r2 = CentroidalQP(MASS, com_bounds=[[0.5, 0.6], [0.0, 0.1]]).solve_contacts(FEET, (0.0, 0.0))
    assert r2.status is QPStatus.INFEASIBLE


def test_infeasible_stance_is_reported_not_returned():
    stance = load_stance(STANCES / "push_wall_infeasible.toml")
    assert lp(stance.contacts).status == 2  # the reference agrees: no equilibrium
    qp = CentroidalQP(stance.mass)
    r = qp.solve_contacts(stance.contacts, (0.3, 0.0))
    assert r.status is QPStatus.INFEASIBLE
    assert not r.ok and r.wrenches == {} and np.all(np.isnan(r.com))
    assert "no static equilibrium" in r.message
    with pytest.raises(SolverError, match="infeasible"):
        r.check()
    # the next feasible tick is solved again (the object recovers)
    ok = qp.solve_contacts([*stance.contacts[:2], hand(force=60.0)], (0.15, 0.0))
    assert ok.ok and ok.residuals.ok()


def test_prescribed_force_outside_its_bounds_is_infeasible():
    c = hand(force=60.0).with_changes(max_normal_force=50.0)
    r = CentroidalQP(MASS).solve_contacts([*FEET, c], (0.1, 0.0))
    assert r.status is QPStatus.INFEASIBLE
    assert "outside its bounds" in r.message


@pytest.mark.parametrize("solver", ["daqp", "quadprog"])
@pytest.mark.parametrize("mode", ["prescribed", "sliding", "fixed"])
def test_optimum_matches_another_solver_on_the_same_matrices(solver, mode):
    qp = CentroidalQP(MASS, com_bounds=[[-0.2, 0.12], [-0.3, 0.3]])
    contacts = [*FEET, hand(mode, 40.0, s=(0, 0.6, -0.8))]
    r = qp.solve_contacts(contacts, (0.14, 0.03))
    assert r.ok
    problem = qp.build(contacts, (0.14, 0.03)).copy()
    G_, h_ = problem.one_sided()
    x = qpsolvers.solve_qp(problem.P, problem.q, G_, h_, problem.A, problem.b, solver=solver)
    assert x is not None
    np.testing.assert_allclose(r._z, x, atol=1e-6)
    assert problem.objective(r._z) == pytest.approx(problem.objective(x), rel=1e-9, abs=1e-9)


def test_warm_started_ticks_equal_fresh_solves():
    """Updating only what changed gives the same answers as building from scratch."""
    qp = CentroidalQP(MASS, com_bounds=[[-0.3, 0.3], [-0.3, 0.3]])
    rng = np.random.default_rng(7)
    for tick in range(60):
        phase = 0.2 * tick
        if tick < 20:
            c = hand("prescribed", 40.0 + 10 * math.sin(phase))
        elif tick < 40:
            c = hand("sliding", 30.0, s=(0, math.cos(phase), math.sin(phase)))
            c = c.with_changes(position=c.position + np.array([0, 0.05 * math.cos(phase), 0]))
        else:
            c = hand("fixed")
        feet = FEET if tick % 7 else [foot("right_foot", -0.1 + 0.01 * rng.normal()), FEET[1]]
        contacts = [*feet, c]
        com_des = (0.05 + 0.05 * math.sin(phase), 0.02 * math.cos(phase))
        warm = qp.solve_contacts(contacts, com_des)
        fresh = CentroidalQP(MASS, com_bounds=[[-0.3, 0.3], [-0.3, 0.3]]).solve_contacts(
            contacts, com_des
        )
        assert warm.ok and fresh.ok
        np.testing.assert_allclose(warm.com, fresh.com, atol=1e-6)
        for name in warm.wrenches:
            np.testing.assert_allclose(
                warm.wrenches[name].as_vector(), fresh.wrenches[name].as_vector(), atol=1e-5
            )


def test_build_exposes_the_reduced_problem():
    qp = CentroidalQP(MASS)
    contacts = [*FEET, hand("sliding", 30.0)]
    problem = qp.build(contacts, (0.0, 0.0))
    # 6 + 6 free wrench components for the feet, (tau_x, tau_y) for the sliding hand
    assert problem.n == 14
    assert problem.A.shape == (4, 14)
    assert problem.C.shape == (17 + 17 + 2, 14)
    np.testing.assert_allclose(problem.P, problem.P.T, atol=0)
    assert np.min(np.linalg.eigvalsh(problem.P)) > 0
    assert problem.names == ("right_foot", "left_foot", "right_hand")


def test_default_targets_come_from_the_support_area():
    stance = load_stance(STANCES / "push_wall.toml")
    paper = support_area(stance.contacts, stance.mass, method="paper").centroid()
    exact = support_area(stance.contacts, stance.mass, method="exact").chebyshev_center()
    r = CentroidalQP(stance.mass).solve_contacts(stance.contacts)
    assert r.ok
    np.testing.assert_allclose(r.com_des, paper, atol=1e-12)
    assert np.linalg.norm(r.com[:2] - paper) < 1e-3
    r2 = CentroidalQP(stance.mass).solve_contacts(stance.contacts, com_target="chebyshev")
    assert r2.ok
    assert np.linalg.norm(r2.com[:2] - exact) < 1e-3


def test_bad_inputs_raise_input_errors():
    with pytest.raises(InputError, match="mass"):
        CentroidalQP(-1.0)
    with pytest.raises(InputError, match="com_bounds"):
        CentroidalQP(MASS, com_bounds=[[0.1, -0.1], [0, 1]])
    qp = CentroidalQP(MASS)
    with pytest.raises(InputError, match="com_des"):
        qp.build(FEET, (math.nan, 0.0))
    with pytest.raises(InputError, match="duplicate contact names: right_foot"):
        qp.build([FEET[0], FEET[0]], (0.0, 0.0))
    with pytest.raises(InputError, match="at least one contact"):
        qp.build([], (0.0, 0.0))
    with pytest.raises(InputError, match="com_target"):
        qp.solve_contacts(FEET, com_target="middle")  # type: ignore[arg-type]


# ----------------------------------------------------- random stances (hypothesis)
@st.composite
def stances(draw):
    f = st.floats
    contacts = []
    width = draw(f(0.12, 0.5))
    for name, side in (("right_foot", -1), ("left_foot", 1)):
        contacts.append(
            foot(
                name,
                side * width / 2 + draw(f(-0.03, 0.03)),
                x=draw(f(-0.1, 0.1)),
                yaw=draw(f(-0.5, 0.5)),
                mu=draw(f(0.2, 1.0)),
            )
        )
    mode = draw(st.sampled_from(["none", "fixed", "prescribed", "sliding"]))
    if mode != "none":
        angle = draw(f(-1.0, 1.0))
        normal = [-math.cos(angle), -math.sin(angle), 0.0]
        position = [0.45 * math.cos(angle), 0.45 * math.sin(angle), draw(f(0.6, 1.3))]
        kwargs: dict = {"mode": ContactMode(mode)}
        if mode != "fixed":
            kwargs["normal_force"] = draw(f(0.0, 120.0))
        if mode == "sliding":
            beta = draw(f(0, 2 * math.pi))
            kwargs["sliding_direction"] = np.array(
                [
                    math.sin(angle) * math.cos(beta),
                    -math.cos(angle) * math.cos(beta),
                    math.sin(beta),
                ]
            )
        contacts.append(
            Contact.from_normal(
                "hand", position, normal, [0, 0, 1], 0.1, 0.05, draw(f(0.05, 0.6)), **kwargs
            )
        )
    com_des = (draw(f(-0.3, 0.4)), draw(f(-0.3, 0.3)))
    return contacts, com_des


@settings(
    derandomize=True,
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(stances())
def test_random_stances_satisfy_newton_euler_and_cones(case):
    contacts, com_des = case
    r = CentroidalQP(MASS).solve_contacts(contacts, com_des)
    feasible = lp(contacts).status == 0
    assert r.status is (QPStatus.SOLVED if feasible else QPStatus.INFEASIBLE)
    if not r.ok:
        return
    res = contact_residuals(contacts, r.wrenches, r.com, MASS, G)
    assert res.newton_euler < 1e-6
    assert res.equality < 1e-6
    assert res.inequality <= 1e-7
    for c in contacts:
        if c.mode is not ContactMode.SLIDING:
            assert np.max(cone_rows_world(c) @ r.wrenches[c.name].as_vector()) <= 1e-7


def test_default_target_falls_back_to_the_exact_area_outside_the_papers_assumptions():
    contacts = [*FEET, hand("fixed")]  # a fixed hand: the paper's construction refuses
    r = CentroidalQP(MASS).solve_contacts(contacts)
    assert r.ok
    exact = support_area(contacts, MASS, method="exact")
    np.testing.assert_allclose(r.com_des, exact.centroid(), atol=1e-12)
    assert np.linalg.norm(r.com[:2] - r.com_des) < 1e-3


def test_solved_results_pass_their_own_check():
    r = CentroidalQP(MASS).solve_contacts([*FEET, hand("sliding", 30.0)], (0.05, 0.0))
    r.check()
    assert r.residuals.ok()
    assert r.total_time_us == r.build_time_us + r.solve_time_us
    assert r.iterations > 0


def test_backend_errors_are_re_raised_as_balance_sim_errors(monkeypatch):
    qp = CentroidalQP(MASS, active_set=False)  # every tick goes to proxsuite
    qp.solve_contacts(FEET, (0.0, 0.0))

    class Broken:
        settings = qp._qp.settings

        def update(self, *args, **kwargs):
            raise ValueError("dimension mismatch")

    monkeypatch.setattr(qp, "_qp", Broken())
    with pytest.raises(SolverError, match="proxsuite failed on the centroidal QP"):
        qp.solve_contacts(FEET, (0.01, 0.0))


def test_solving_a_copied_problem_sends_all_its_matrices():
    qp = CentroidalQP(MASS)
    moved = hand(force=20.0)
    first = [*FEET, moved.with_changes(position=moved.position + np.array([0.0, 0.1, -0.2]))]
    kept = qp.build(first, (0.05, 0.0)).copy()
    qp.solve_contacts([*FEET, hand(force=60.0)], (0.15, 0.0))
    again = qp.solve(kept, first)
    fresh = CentroidalQP(MASS).solve_contacts(first, (0.05, 0.0))
    assert again.ok
    np.testing.assert_allclose(again.com, fresh.com, atol=1e-6)
    # and the next tick (same matrices as before the copy) is solved with its own
    later = [*FEET, hand(force=61.0)]
    nxt = qp.solve_contacts(later, (0.15, 0.0))
    ref = CentroidalQP(MASS).solve_contacts(later, (0.15, 0.0))
    np.testing.assert_allclose(nxt.com, ref.com, atol=1e-6)
    with pytest.raises(InputError, match="this object's build"):
        CentroidalQP(MASS).solve(kept, first)


# ------------------------------------------------------- active-set path
def _cold(contacts, com_des, **kwargs):
    """proxsuite alone, from a cold start (a fresh object, the active-set path off)."""
    return CentroidalQP(MASS, active_set=False, **kwargs).solve_contacts(contacts, com_des)


def _assert_same(a, b, tol=1e-8):
    assert a.ok and b.ok
    np.testing.assert_allclose(a.com, b.com, rtol=0, atol=tol)
    assert a.wrenches.keys() == b.wrenches.keys()
    for name in a.wrenches:
        np.testing.assert_allclose(
            a.wrenches[name].as_vector(), b.wrenches[name].as_vector(), rtol=0, atol=tol
        )


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("mode", ["prescribed", "sliding"])
def test_active_set_path_equals_cold_proxsuite_on_perturbed_ticks(mode, compiled):
    """A loop like the controller's: the hand moves, its force ripples, it slides on a circle."""
    rng = np.random.default_rng(3)
    qp = CentroidalQP(MASS, compiled=compiled)
    base = hand(mode, 60.0 if mode == "prescribed" else 30.0)
    u, v = base.rotation[:, 0], base.rotation[:, 1]
    paths = []
    for tick in range(40):
        phase = 0.15 * tick
        changes: dict = {"normal_force": base.normal_force + 3.0 * math.sin(phase)}
        if mode == "prescribed":
            changes["position"] = base.position + base.normal * rng.normal(0.0, 2e-4)
        else:
            changes["position"] = base.position + 0.1 * (math.cos(phase) * u + math.sin(phase) * v)
            changes["sliding_direction"] = -math.sin(phase) * u + math.cos(phase) * v
        contacts = [*FEET, base.with_changes(**changes)]
        com_des = (0.15 + 0.002 * math.sin(phase), 0.003 * math.cos(phase))
        r = qp.solve_contacts(contacts, com_des)
        r.check()
        _assert_same(r, _cold(contacts, com_des))
        paths.append(r.solver)
    assert paths[0] == "proxsuite"  # the first tick has no active set yet
    assert paths[1:].count("active-set") >= 35
    assert set(paths) <= {"active-set", "proxsuite"}


def test_active_set_path_answers_with_a_cone_row_active():
    """An unreachable desired CoM: the answer sits on the region's boundary (rows active)."""
    qp = CentroidalQP(MASS)
    contacts = [*FEET, hand(force=60.0)]
    first = qp.solve_contacts(contacts, (0.6, 0.0))
    assert first.solver == "proxsuite"
    assert qp._act is not None and qp._act[0].size > 0  # rows are active
    for k in range(1, 6):
        contacts = [*FEET, hand(force=60.0 + 0.5 * k)]
        r = qp.solve_contacts(contacts, (0.6, 0.001 * k))
        assert r.solver == "active-set"
        _assert_same(r, _cold(contacts, (0.6, 0.001 * k)))


def test_a_tick_whose_active_set_changes_falls_back_to_proxsuite():
    qp = CentroidalQP(MASS)
    contacts = [*FEET, hand(force=60.0)]
    inside, outside = (0.15, 0.0), (0.6, 0.0)
    assert qp.solve_contacts(contacts, inside).solver == "proxsuite"
    assert qp.solve_contacts(contacts, inside).solver == "active-set"
    # out of the region: rows become active -> the old active set's point violates them
    r = qp.solve_contacts(contacts, outside)
    assert r.solver == "proxsuite"
    _assert_same(r, _cold(contacts, outside))
    assert qp.solve_contacts(contacts, outside).solver == "active-set"
    # back inside: the active rows' multipliers would change sign -> proxsuite again
    r = qp.solve_contacts(contacts, inside)
    assert r.solver == "proxsuite"
    _assert_same(r, _cold(contacts, inside))
    assert np.linalg.norm(r.com[:2] - np.array(inside)) < 1e-3


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("corner", [(0.12, None), (None, -0.05), (0.12, -0.05)])
def test_active_set_path_holds_the_com_at_an_active_bound_and_respects_inactive_ones(
    corner, compiled
):
    """The box binds in x, in y or in both: the CoM sits on it, as proxsuite finds."""
    xb, yb = corner
    bounds = [[-0.2, 0.3 if xb is None else xb], [-0.3 if yb is None else yb, 0.3]]
    target = (0.15, -0.1)
    contacts = [*FEET, hand(force=60.0)]
    qp = CentroidalQP(MASS, com_bounds=bounds, compiled=compiled)
    assert qp.solve_contacts(contacts, target).solver == "proxsuite"
    paths = []
    for k in range(1, 6):
        com_des = (target[0], target[1] + 2e-4 * k)
        moved = [*FEET, hand(force=60.0 + 0.1 * k)]
        r = qp.solve_contacts(moved, com_des)
        paths.append(r.solver)
        r.check()
        if xb is not None:
            assert r.com[0] == xb
        if yb is not None:
            assert r.com[1] == yb
        _assert_same(r, _cold(moved, com_des, com_bounds=bounds), tol=1e-7)
    # the held coordinates are KKT rows too: the active set answers
    assert paths.count("active-set") >= 4
    # well inside the box: the bound lets go (its multiplier would be negative)
    r = qp.solve_contacts(contacts, (0.05, 0.0))
    assert r.solver == "proxsuite"
    assert np.linalg.norm(r.com[:2] - (0.05, 0.0)) < 1e-3
    assert qp.solve_contacts(contacts, (0.05, 0.001)).solver == "active-set"
    # leaving the box is not certified: proxsuite puts the CoM back on the bound
    r = qp.solve_contacts(contacts, target)
    assert r.solver == "proxsuite"
    if xb is not None:
        assert r.com[0] == pytest.approx(xb, abs=1e-9)


def test_an_infeasible_tick_after_active_set_ticks_is_still_infeasible():
    stance = load_stance(STANCES / "push_wall_infeasible.toml")
    qp = CentroidalQP(stance.mass)
    feasible = [*stance.contacts[:2], hand(force=60.0)]
    qp.solve_contacts(feasible, (0.15, 0.0))
    assert qp.solve_contacts(feasible, (0.15, 0.001)).solver == "active-set"
    r = qp.solve_contacts(stance.contacts, (0.15, 0.0))
    assert r.status is QPStatus.INFEASIBLE and r.solver == "proxsuite"
    again = qp.solve_contacts(feasible, (0.15, 0.0))
    assert again.ok and again.solver == "proxsuite"  # no active set kept from a failure


def test_disabled_active_set_path_always_uses_proxsuite():
    qp = CentroidalQP(MASS, active_set=False)
    for k in range(3):
        r = qp.solve_contacts([*FEET, hand(force=60.0 + k)], (0.15, 0.0))
        assert r.ok and r.solver == "proxsuite" and r.iterations > 0


def test_compiled_and_numpy_active_set_paths_agree():
    pytest.importorskip("numba")
    fast, plain = CentroidalQP(MASS), CentroidalQP(MASS, compiled=False)
    for k in range(8):
        contacts = [*FEET, hand("sliding", 30.0 + k, s=(0, math.cos(0.3 * k), math.sin(0.3 * k)))]
        a = fast.solve_contacts(contacts, (0.08, 0.01))
        b = plain.solve_contacts(contacts, (0.08, 0.01))
        assert a.solver == b.solver
        _assert_same(a, b, tol=1e-11)
    assert fast._kernel is not None and plain._kernel is None


def _turned(rotation, angle, axis):
    """Return rotation turned by angle (rad) about a world axis (Rodrigues)."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return (np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K) @ rotation


def test_a_prescribed_hand_whose_frame_turns_every_tick_matches_fresh_solves():
    """The measured palm's frame changes a little every tick (its cone rows do not)."""
    qp = CentroidalQP(MASS)
    base = hand("prescribed", 60.0)
    paths = []
    for tick in range(30):
        phase = 0.2 * tick
        turned = _turned(base.rotation, 0.01 * math.sin(phase), (0.3, 1.0, 0.2))
        contacts = [
            *FEET,
            base.with_changes(
                rotation=turned,
                position=base.position + np.array([0.0, 1e-3 * math.cos(phase), 0.0]),
                normal_force=60.0 + 2.0 * math.sin(phase),
            ),
        ]
        com_des = (0.15, 0.002 * math.sin(phase))
        r = qp.solve_contacts(contacts, com_des)
        r.check()
        # the same answer as a fresh object (every matrix built from scratch) ...
        fresh = CentroidalQP(MASS).solve_contacts(contacts, com_des)
        _assert_same(r, fresh, tol=1e-9)
        # ... and as proxsuite alone
        _assert_same(r, _cold(contacts, com_des))
        # the hand's world force is N times its turned normal
        np.testing.assert_allclose(
            r.wrenches["right_hand"].force[:3] @ turned[:, 2],
            contacts[-1].normal_force,
            rtol=0,
            atol=1e-9,
        )
        paths.append(r.solver)
    assert paths[1:].count("active-set") >= 25


@pytest.mark.parametrize("compiled", [True, False])
def test_a_sliding_hand_whose_frame_turns_every_tick_matches_fresh_solves(compiled):
    """The wiping palm's measured frame turns a little every tick while it slides on a circle."""
    qp = CentroidalQP(MASS, compiled=compiled)
    base = hand("sliding", 30.0)
    u, v = base.rotation[:, 0], base.rotation[:, 1]
    paths = []
    for tick in range(30):
        phase = 0.2 * tick
        turned = _turned(base.rotation, 0.01 * math.sin(phase), (0.3, 1.0, 0.2))
        assert not np.array_equal(turned, base.rotation) or tick == 0
        contacts = [
            *FEET,
            base.with_changes(
                rotation=turned,
                position=base.position + 0.05 * (math.cos(phase) * u + math.sin(phase) * v),
                # the same direction in the turned frame for two ticks: then
                # only the frame changes M's torque rows
                sliding_direction=turned
                @ [math.cos(0.4 * (tick // 2)), math.sin(0.4 * (tick // 2)), 0],
                normal_force=30.0 + 2.0 * math.sin(phase),
            ),
        ]
        com_des = (0.08, 0.002 * math.sin(phase))
        r = qp.solve_contacts(contacts, com_des)
        r.check()
        fresh = CentroidalQP(MASS).solve_contacts(contacts, com_des)
        _assert_same(r, fresh, tol=1e-9)
        _assert_same(r, _cold(contacts, com_des))
        # the hand's force is the sliding force of its turned frame, N (n - mu s)
        np.testing.assert_allclose(
            r.wrenches["right_hand"].force, contacts[-1].sliding_force(), rtol=0, atol=1e-9
        )
        paths.append(r.solver)
    assert paths[1:].count("active-set") >= 25


def test_the_reduced_problem_after_turning_frames_equals_a_fresh_build():
    """The per-tick scatters write the same P, q, A, b, C, l, u as a build from scratch."""
    qp = CentroidalQP(MASS, com_bounds=[[-0.3, 0.3], [-0.2, 0.2]])
    for mode in ("prescribed", "sliding"):
        base = hand(mode, 40.0)
        for tick in range(6):
            turned = _turned(base.rotation, 0.02 * tick, (0.3, 1.0, 0.2))
            changes: dict = {
                "rotation": turned,
                "position": base.position + np.array([0.0, 1e-3 * tick, 2e-3 * tick]),
                "normal_force": 40.0 + tick,
            }
            if mode == "sliding":
                changes["sliding_direction"] = turned[:, 0] + 0.3 * tick * turned[:, 1]
            contacts = [*FEET, base.with_changes(**changes)]
            qp.solve_contacts(contacts, (0.05, 0.01))
            ours = qp.build(contacts, (0.05, 0.01)).copy()
            ref = CentroidalQP(MASS, com_bounds=[[-0.3, 0.3], [-0.2, 0.2]])
            theirs = ref.build(contacts, (0.05, 0.01))
            for name in ("P", "q", "A", "b", "C", "l", "u", "com_map", "com_offset"):
                np.testing.assert_allclose(
                    getattr(ours, name), getattr(theirs, name), rtol=1e-13, atol=1e-9, err_msg=name
                )
            np.testing.assert_allclose(ours.wrench_map_all, theirs.wrench_map_all, atol=1e-13)
            np.testing.assert_allclose(ours.wrench_offset_all, theirs.wrench_offset_all, atol=1e-12)


def test_feasible_agrees_with_solve_contacts_and_answers_on_the_active_set():
    """The probe's verdict: the active-set point proves feasibility, proxsuite decides the rest."""
    stance = load_stance(STANCES / "push_wall_infeasible.toml")
    bounds = [[-0.2, 0.2], [-0.2, 0.2]]
    probe = CentroidalQP(MASS, com_bounds=bounds)
    calls = []
    solve = probe.solve_contacts

    def counted(contacts, com_des=None, **kwargs):
        calls.append(contacts[-1].normal_force)
        return solve(contacts, com_des, **kwargs)

    probe.solve_contacts = counted  # type: ignore[method-assign]
    forces = [20.0, 20.5, 21.0, 21.5, 22.0, 400.0, 22.5, 23.0]
    for f in forces:
        contacts = [*FEET, hand(force=f, mu=0.0)]
        ref = CentroidalQP(MASS, com_bounds=bounds, active_set=False)
        expected = ref.solve_contacts(contacts, (0.0, 0.0)).ok
        assert probe.feasible(contacts, (0.0, 0.0)) is expected
    # 400 N is beyond what the feet's friction holds (0.5 m g = 191 N)
    too_much = [*FEET, hand(force=400.0, mu=0.0)]
    assert CentroidalQP(MASS).solve_contacts(too_much, (0, 0)).status is QPStatus.INFEASIBLE
    # proxsuite ran for the first probe and the one after the infeasible one
    # only (no active set left); the LP alone answered the infeasible one
    assert calls == [20.0, 22.5]
    # an infeasible stance is infeasible for the probe too
    assert not CentroidalQP(stance.mass).feasible(stance.contacts, (0.0, 0.0))


def test_construction_pays_the_one_off_costs_not_the_first_solves():
    """A fresh interpreter: building the QP imports scipy.optimize and loads the kernel."""
    pytest.importorskip("numba")
    script = """
import sys
import numpy as np
from balance_sim.balance import kkt_kernel
from balance_sim.balance.centroidal import CentroidalQP
from balance_sim.balance.contact import Contact, ContactMode

before = "scipy.optimize" in sys.modules, kkt_kernel._KERNEL is not None
qp = CentroidalQP(39.0)
kernel = kkt_kernel._KERNEL
sigs = len(kernel.signatures)
mods = set(sys.modules)
feet = [Contact.from_normal(n, [0, y, 0], [0, 0, 1], [1, 0, 0], 0.12, 0.065, 0.5)
        for n, y in (("r", -0.1), ("l", 0.1))]
hand = lambda f: Contact.from_normal("h", [0.45, -0.2, 1.0], [-1, 0, 0], [0, 0, 1], 0.1, 0.05,
                                     0.0, mode=ContactMode.PRESCRIBED, normal_force=f)
paths = [qp.solve_contacts([*feet, hand(f)], (0.1, 0.0)).solver for f in (60.0, 61.0, 62.0)]
infeasible = qp.solve_contacts([*feet, hand(400.0)], (0.1, 0.0)).status.value  # runs the LP
new = sorted(m for m in set(sys.modules) - mods if m.startswith(("scipy", "numba")))
print(before, "scipy.optimize" in sys.modules, qp._kernel is kernel, sigs,
      len(kernel.signatures), paths, infeasible, new)
"""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120
    ).stdout.split(maxsplit=5)
    # nothing loaded before; after construction: scipy.optimize and the compiled kernel
    assert out[0] == "(False," and out[1] == "False)"
    assert out[2] == "True" and out[3] == "True"
    assert int(out[4]) >= 1  # the kernel's signature, compiled or loaded from the cache
    rest = out[5]
    # the solves (active-set ones and an LP) added no signature and imported nothing
    assert rest.startswith(out[4] + " ['proxsuite', 'active-set', 'active-set'] infeasible []")


def _tick_943_of_the_300n_fault() -> tuple[list[Contact], np.ndarray, np.ndarray]:
    """The contacts, desired CoM and CoM bounds of tick 943 of faults/infeasible_300N.

    The desired CoM lies 16 mm beyond the CoM box's x bound, so that bound's
    multiplier is ~5e7, while a foot's friction row binds with a multiplier
    of ~0.02 (4e-10 of the largest).
    """
    feet = [
        Contact(name, np.array([6.938893903907228e-18, y, 0.0]), np.eye(3), 0.12, 0.069, 0.5)
        for name, y in (("right_foot", -0.07844999999999999), ("left_foot", 0.07844999999999999))
    ]
    rot = np.array(
        [
            [-8.5235835259193579e-04, 1.3453051929192218e-04, -9.9999962769331974e-01],
            [1.5575224141081950e-04, 9.9999997883923397e-01, 1.3439780975846281e-04],
            [9.9999962461316838e-01, -1.5563762832750437e-04, -8.5237928798546393e-04],
        ]
    )
    hand = Contact(
        "right_hand",
        np.array([0.5001486163301313, -0.19994217223450197, 1.1003153454248646]),
        rot,
        0.04,
        0.03,
        0.5,
        mode=ContactMode.PRESCRIBED,
        normal_force=71.3999999999909,
    )
    com_des = np.array([2.0526424482750003e-01, 4.2077075000090947e-06])
    bounds = np.array([[-0.2108428846548328, 0.18915711534516721], [-0.2, 0.2]])
    return [*feet, hand], com_des, bounds


def test_the_answer_under_a_pressed_com_bound_does_not_depend_on_the_solvers_history():
    # proxsuite's last bits depend on its warm start (and, across processes, on
    # memory alignment); the returned answer must be the polished KKT point of
    # the data, the same bits whatever came before. The weakly active friction
    # row used to fall below the active-dual threshold scaled by the CoM
    # bound's huge multiplier: the polish failed and the raw answer leaked.
    contacts, com_des, bounds = _tick_943_of_the_300n_fault()
    answers = []
    for before in (None, [0.05, 0.0], [-0.3, 0.1], [0.0, -0.3]):
        qp = CentroidalQP(MASS, gravity=G, com_height=0.7678273354285768, com_bounds=bounds)
        if before is not None:
            assert qp.solve_contacts(contacts, com_des + np.array(before)).ok
        result = qp.solve_contacts(contacts, com_des)
        assert result.ok and result.solver == "proxsuite"
        assert qp._act is not None and qp._fast_point(1e-9) is not None  # certified
        raw = qp._qp.results.x
        assert np.abs(result._z - raw).max() <= 1e-9  # the QP's optimum
        assert result.com[0] == pytest.approx(bounds[0, 1], abs=1e-12)  # held at the bound
        answers.append(result._z)
    for z in answers[1:]:
        np.testing.assert_array_equal(z, answers[0])


def test_at_a_degenerate_vertex_the_answer_is_certified_on_daqps_basis_whatever_the_history():
    # The force limit's first probe on wipe_far_feet: a frictionless palm at
    # 5 N, symmetric feet, many cone rows weakly active with equal duals.
    # proxsuite's multipliers are one of many there; the independent subset
    # taken from them had a multiplier of the wrong sign, so its raw answer,
    # whose last bits follow its warm start, was returned.
    def turn(e: float) -> np.ndarray:
        return np.array([[1.0, e, 0.0], [-e, 1.0, 0.0], [0.0, 0.0, 1.0]])

    feet = [
        Contact(
            "right_foot",
            np.array([6.938893903907228e-18, -2.249999999301385e-01, -5.551115123125783e-17]),
            turn(2.4847623958375373e-12),
            0.09,
            0.03900000000000001,
            0.5,
        ),
        Contact(
            "left_foot",
            np.array([6.9388939039072284e-18, 2.2499999993013847e-01, -5.5511151231257827e-17]),
            turn(-2.4847762736261654e-12),
            0.09,
            0.03900000000000001,
            0.5,
        ),
    ]
    rot = np.array(
        [
            [1.1596268926082254e-03, 4.9818605653151934e-03, -9.9998691807982065e-01],
            [1.6615349373148798e-04, 9.9998757567574215e-01, 4.9820565199894676e-03],
            [9.9999931382900809e-01, -1.7192864684579168e-04, 1.1587847314893491e-03],
        ]
    )
    hand = Contact(
        "right_hand",
        np.array([0.5002091102037591, -0.40022525659023794, 1.0999118065239337]),
        rot,
        0.04,
        0.03,
        0.0,
        mode=ContactMode.PRESCRIBED,
        normal_force=5.0,
    )
    contacts = [*feet, hand]
    com_des = np.array([6.9388939039072284e-18, -1.3877787807814457e-17])
    bounds = np.array([[-0.21108104332185537, 0.18891895667814465], [-0.2, 0.2]])
    answers = []
    for before in (None, [-0.1, 0.1], [0.0, -0.1]):
        qp = CentroidalQP(MASS, gravity=G, com_height=0.7588842672892879, com_bounds=bounds)
        if before is not None:
            assert qp.solve_contacts(contacts, com_des + np.array(before)).ok
        result = qp.solve_contacts(contacts, com_des)
        assert result.ok and result.solver == "proxsuite"
        assert qp._act is not None and qp._fast_point(1e-9) is not None  # certified
        p = qp._reduce()
        ref = qpsolvers.solve_qp(
            p.P, p.q, *p.one_sided(), p.A, p.b, solver="daqp"
        )  # an independent solve
        assert ref is not None
        assert np.abs(result._z - ref).max() <= 1e-9
        assert np.abs(result._z - qp._qp.results.x).max() <= 1e-9  # and proxsuite's
        answers.append(result._z)
    for z in answers[1:]:
        np.testing.assert_array_equal(z, answers[0])
