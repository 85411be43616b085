"""CentroidalQP.solve_contacts against statics, the LP and an independent QP in world variables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from qp_reference import FEET, MASS, G, foot, hand, lp, reference_qp
from scipy.optimize import linprog

from balance_sim.balance.centroidal import CentroidalQP, QPStatus, backends, contact_residuals
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.stance import load_stance
from balance_sim.balance.support_area import support_area
from balance_sim.balance.wrench_cone import cone_rows_world
from balance_sim.exceptions import InfeasibleError, InputError, SolverError
from balance_sim.scenario import SCENARIO_DIR

STANCES = SCENARIO_DIR / "stances"


def _assert_matches_reference(result, contacts, com_des, com_bounds=None, tol=1e-7):
    """The result is the optimum of the independent QP (world variables, quadprog)."""
    ref = reference_qp(contacts, com_des, com_bounds=com_bounds)
    assert ref is not None
    com, wrenches = ref
    np.testing.assert_allclose(result.com[:2], com, rtol=0, atol=tol)
    for name, w in wrenches.items():
        np.testing.assert_allclose(result.wrenches[name].as_vector(), w, rtol=0, atol=tol * 1e3)


# ------------------------------------------------------------------ physics
def test_push_wall_moves_the_com_forward_and_the_feet_take_the_push():
    r = CentroidalQP(MASS).solve_contacts([*FEET, hand()], (0.2, 0.0))
    assert r.ok
    # a reachable desired CoM is reached (the CoM weight dominates)
    assert np.linalg.norm(r.com[:2] - (0.2, 0.0)) < 1e-3
    # the feet's horizontal forces balance the wall's 60 N push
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
        np.testing.assert_allclose(tangential, -0.1 * 30.0 * direction, atol=1e-9)
        assert f @ c.normal == pytest.approx(30.0, abs=1e-9)
        forces[s] = tangential
    np.testing.assert_allclose(forces[(0, 1, 0)], -forces[(0, -1, 0)], atol=1e-9)


def test_sliding_hand_wrench_is_realised_by_corner_forces():
    """The sliding wrench is that of nonnegative corner forces with kinetic friction."""
    c = hand("sliding", force=30.0, s=(0, 0.6, 0.8))
    r = CentroidalQP(MASS).solve_contacts([*FEET, c], (0.05, 0.0))
    assert r.ok
    w = r.wrenches["right_hand"]
    t_loc = c.rotation.T @ w.torque
    X, Y, N, mu = c.half_length, c.half_width, 30.0, c.friction
    s = np.array([*c.sliding_direction_local, 0.0])
    corners = np.array([[X, Y, 0], [-X, Y, 0], [-X, -Y, 0], [X, -Y, 0]])
    cop = np.array([-t_loc[1] / N, t_loc[0] / N])
    A = np.vstack([np.ones(4), corners[:, 0], corners[:, 1]])
    res = linprog(np.zeros(4), A_eq=A, b_eq=[N, N * cop[0], N * cop[1]], bounds=[(0, None)] * 4)
    assert res.status == 0
    forces = res.x[:, None] * (np.array([0, 0, 1.0]) - mu * s)
    np.testing.assert_allclose(np.sum(np.cross(corners, forces), axis=0), t_loc, atol=1e-9)
    np.testing.assert_allclose(c.rotation @ forces.sum(axis=0), w.force, atol=1e-9)


def test_every_returned_wrench_is_inside_its_cone():
    for contacts in ([*FEET, hand()], [*FEET, hand("sliding", 30.0)], [*FEET, hand("fixed")]):
        r = CentroidalQP(MASS).solve_contacts(contacts, (0.1, -0.02))
        assert r.ok
        for c in contacts:
            if c.mode is not ContactMode.SLIDING:
                assert np.max(cone_rows_world(c) @ r.wrenches[c.name].as_vector()) <= 1e-7


def test_feasible_desired_com_is_reached_within_1mm():
    stance = load_stance(STANCES / "push_wall.toml")
    area = support_area(stance.contacts, stance.mass, method="exact")
    centre = area.chebyshev_center()
    qp = CentroidalQP(stance.mass)
    for vertex in area.vertices:  # 80 % of the way from the centre to each vertex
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
        assert area.contains(com, tol=1e-3)
        step = (target - com) / np.linalg.norm(target - com)
        assert not area.contains(com + 1e-3 * step)
        # no point of the region lies farther along target - com (independent LP)
        res = lp(stance.contacts, objective_xy=step)
        assert res.status == 0
        assert -res.fun <= step @ com + 1e-4


def test_com_bounds_keep_the_com_in_the_box():
    bounds = [[-0.05, 0.08], [-0.3, 0.3]]
    r = CentroidalQP(MASS, com_bounds=bounds).solve_contacts([*FEET, hand()], (0.157, 0.0))
    assert r.ok
    assert r.com[0] == pytest.approx(0.08, abs=1e-12)
    assert r.residuals.inequality <= 1e-9
    # a box outside the region leaves no equilibrium
    r2 = CentroidalQP(MASS, com_bounds=[[0.5, 0.6], [0.0, 0.1]]).solve_contacts(FEET, (0.0, 0.0))
    assert r2.status is QPStatus.INFEASIBLE


@pytest.mark.parametrize("box", [None, [[-0.2, 0.12], [-0.3, 0.3]]])
@pytest.mark.parametrize("mode", ["prescribed", "sliding", "fixed"])
def test_the_answer_is_the_optimum_of_the_qp_in_world_variables(mode, box):
    contacts = [*FEET, hand(mode, 40.0, s=(0, 0.6, -0.8))]
    r = CentroidalQP(MASS, com_bounds=box).solve_contacts(contacts, (0.14, 0.03))
    assert r.ok and r.polished
    _assert_matches_reference(r, contacts, (0.14, 0.03), com_bounds=box)


# -------------------------------------------------------------- infeasible
def test_an_infeasible_stance_gets_a_status_and_its_post_mortem():
    stance = load_stance(STANCES / "push_wall_infeasible.toml")
    assert lp(stance.contacts).status == 2  # the reference agrees: no equilibrium
    qp = CentroidalQP(stance.mass)
    r = qp.solve_contacts(stance.contacts, (0.3, 0.0))
    assert r.status is QPStatus.INFEASIBLE
    assert not r.ok and r.wrenches == {} and np.all(np.isnan(r.com))
    assert "no static equilibrium" in r.message
    with pytest.raises(InfeasibleError, match="infeasible") as info:
        r.check()
    assert info.value.result is r and info.value.problem is r.problem
    # the next feasible tick is solved again
    ok = qp.solve_contacts([*stance.contacts[:2], hand(force=60.0)], (0.15, 0.0))
    assert ok.ok and ok.residuals.ok()


def test_prescribed_force_outside_its_bounds_is_infeasible_without_a_solve():
    c = hand(force=60.0).with_changes(max_normal_force=50.0)
    r = CentroidalQP(MASS).solve_contacts([*FEET, c], (0.1, 0.0))
    assert r.status is QPStatus.INFEASIBLE and r.solver == ""
    assert r.message == ("contact 'right_hand': normal_force 60 N is outside its bounds [0, 50] N")


def test_the_support_area_behind_the_default_target_can_be_empty():
    # a palm lifting the robot off a table top with more than its weight
    lift = Contact.from_normal(
        "hand", [0.3, 0.0, 0.8], [0, 0, 1], [1, 0, 0], 0.1, 0.05, 0.5,
        mode=ContactMode.PRESCRIBED, normal_force=1.2 * MASS * G,
    )  # fmt: skip
    assert support_area([*FEET, lift], MASS, method="paper").is_empty
    r = CentroidalQP(MASS).solve_contacts([*FEET, lift])
    assert r.status is QPStatus.INFEASIBLE and r.problem is None
    assert r.message == "the CoM support area is empty: the stance has no static equilibrium"


# --------------------------------------------------------- random stances
@st.composite
def stances(draw):
    f = st.floats
    contacts = []
    width = draw(f(0.12, 0.5))
    for name, side in (("right_foot", -1), ("left_foot", 1)):
        y = side * width / 2 + draw(f(-0.03, 0.03))
        x, yaw, mu = draw(f(-0.1, 0.1)), draw(f(-0.5, 0.5)), draw(f(0.2, 1.0))
        contacts.append(foot(name, y, x=x, yaw=yaw, mu=mu))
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
    derandomize=True, max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(stances())
def test_random_stances_are_solved_as_the_lp_and_the_world_qp_say(case):
    contacts, com_des = case
    r = CentroidalQP(MASS).solve_contacts(contacts, com_des)
    feasible = lp(contacts).status == 0
    assert r.status is (QPStatus.SOLVED if feasible else QPStatus.INFEASIBLE)
    if not r.ok:
        return
    res = contact_residuals(contacts, r.wrenches, r.com, MASS, G)
    assert res.newton_euler < 1e-6 and res.equality < 1e-6 and res.inequality <= 1e-7
    assert r.solution is not None and r.solution.is_optimal(1e-5)
    _assert_matches_reference(r, contacts, com_des, tol=1e-6)


# ------------------------------------------------------------ tick to tick
def _cold(contacts, com_des, **kwargs):
    """A fresh object with the active-set path off: proxsuite, polished."""
    return CentroidalQP(MASS, active_set=False, **kwargs).solve_contacts(contacts, com_des)


def _assert_same(a, b, tol=1e-9):
    assert a.ok and b.ok
    np.testing.assert_allclose(a.com, b.com, rtol=0, atol=tol)
    assert a.wrenches.keys() == b.wrenches.keys()
    for name in a.wrenches:
        np.testing.assert_allclose(
            a.wrenches[name].as_vector(), b.wrenches[name].as_vector(), rtol=0, atol=tol * 1e3
        )


def _turned(rotation, angle, axis):
    """Return ``rotation`` turned by ``angle`` (rad) about a world axis (Rodrigues)."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return (np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K) @ rotation


@pytest.mark.parametrize("mode", ["prescribed", "sliding"])
def test_a_controller_loop_is_answered_on_the_previous_active_set_as_cold_solves_are(mode):
    """The palm moves, turns a little, its force ripples, it slides on a circle."""
    rng = np.random.default_rng(3)
    qp = CentroidalQP(MASS)
    base = hand(mode, 60.0 if mode == "prescribed" else 30.0)
    u, v = base.rotation[:, 0], base.rotation[:, 1]
    paths = []
    for tick in range(40):
        phase = 0.15 * tick
        turned = _turned(base.rotation, 0.01 * math.sin(phase), (0.3, 1.0, 0.2))
        changes: dict = {"normal_force": base.normal_force + 3.0 * math.sin(phase)}
        changes["rotation"] = turned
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
    assert paths[0] == "proxsuite"  # no active set yet
    assert paths[1:].count("active-set") >= 35


def test_rows_active_at_an_unreachable_target_are_kept_from_tick_to_tick():
    qp = CentroidalQP(MASS)
    first = qp.solve_contacts([*FEET, hand(force=60.0)], (0.6, 0.0))
    assert first.solver == "proxsuite" and first.solution is not None
    assert np.count_nonzero(first.solution.z) > 0  # rows bind
    for k in range(1, 6):
        contacts = [*FEET, hand(force=60.0 + 0.5 * k)]
        r = qp.solve_contacts(contacts, (0.6, 0.001 * k))
        assert r.solver == "active-set"
        _assert_same(r, _cold(contacts, (0.6, 0.001 * k)))


def test_a_tick_whose_active_set_changes_goes_to_proxsuite():
    qp = CentroidalQP(MASS)
    contacts = [*FEET, hand(force=60.0)]
    inside, outside = (0.15, 0.0), (0.6, 0.0)
    assert qp.solve_contacts(contacts, inside).solver == "proxsuite"
    assert qp.solve_contacts(contacts, inside).solver == "active-set"
    r = qp.solve_contacts(contacts, outside)  # rows become active
    assert r.solver == "proxsuite"
    _assert_same(r, _cold(contacts, outside))
    assert qp.solve_contacts(contacts, outside).solver == "active-set"
    r = qp.solve_contacts(contacts, inside)  # their multipliers would change sign
    assert r.solver == "proxsuite"
    assert np.linalg.norm(r.com[:2] - np.array(inside)) < 1e-3


@pytest.mark.parametrize("corner", [(0.12, None), (None, -0.05), (0.12, -0.05)])
def test_an_active_com_bound_holds_the_com_on_it_and_lets_go_inside(corner):
    xb, yb = corner
    bounds = [[-0.2, 0.3 if xb is None else xb], [-0.3 if yb is None else yb, 0.3]]
    target = (0.15, -0.1)
    contacts = [*FEET, hand(force=60.0)]
    qp = CentroidalQP(MASS, com_bounds=bounds)
    assert qp.solve_contacts(contacts, target).solver == "proxsuite"
    paths = []
    for k in range(1, 6):
        com_des = (target[0], target[1] + 2e-4 * k)
        moved = [*FEET, hand(force=60.0 + 0.1 * k)]
        r = qp.solve_contacts(moved, com_des)
        paths.append(r.solver)
        r.check()
        if xb is not None:
            assert r.com[0] == pytest.approx(xb, abs=1e-12)
        if yb is not None:
            assert r.com[1] == pytest.approx(yb, abs=1e-12)
        _assert_matches_reference(r, moved, com_des, com_bounds=bounds)
    assert paths.count("active-set") >= 4
    r = qp.solve_contacts(contacts, (0.05, 0.0))  # inside: the bound lets go
    assert r.solver == "proxsuite"
    assert np.linalg.norm(r.com[:2] - (0.05, 0.0)) < 1e-3


def test_after_an_infeasible_tick_no_active_set_is_kept():
    stance = load_stance(STANCES / "push_wall_infeasible.toml")
    qp = CentroidalQP(stance.mass)
    feasible = [*stance.contacts[:2], hand(force=60.0)]
    qp.solve_contacts(feasible, (0.15, 0.0))
    assert qp.solve_contacts(feasible, (0.15, 0.001)).solver == "active-set"
    r = qp.solve_contacts(stance.contacts, (0.15, 0.0))
    assert r.status is QPStatus.INFEASIBLE and r.solver == "proxsuite"
    again = qp.solve_contacts(feasible, (0.15, 0.0))
    assert again.ok and again.solver == "proxsuite"


def test_with_the_active_set_path_off_every_tick_is_polished_proxsuite():
    qp = CentroidalQP(MASS, active_set=False)
    for k in range(3):
        r = qp.solve_contacts([*FEET, hand(force=60.0 + k)], (0.15, 0.0))
        assert r.ok and r.solver == "proxsuite" and r.iterations > 0 and r.polished


# ----------------------------------------------------------- determinism
def _tick_943_of_the_300n_fault():
    """Tick 943 of faults/infeasible_300N: the desired CoM 16 mm beyond the box's x bound.

    That bound's multiplier is about 1e5 times a weakly binding friction row's.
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
    palm = Contact(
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
    return [*feet, palm], com_des, bounds


def _degenerate_vertex():
    """The force limit's first probe on wipe_far_feet: a frictionless palm at 5 N.

    Symmetric feet: many cone rows bind weakly, with equal multipliers.
    """

    def turn(e):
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
    palm = Contact(
        "right_hand",
        np.array([0.5002091102037591, -0.40022525659023794, 1.0999118065239337]),
        rot,
        0.04,
        0.03,
        0.0,
        mode=ContactMode.PRESCRIBED,
        normal_force=5.0,
    )
    com_des = np.array([6.9388939039072284e-18, -1.3877787807814457e-17])
    bounds = np.array([[-0.21108104332185537, 0.18891895667814465], [-0.2, 0.2]])
    return [*feet, palm], com_des, bounds


@pytest.mark.parametrize("case", [_tick_943_of_the_300n_fault, _degenerate_vertex])
def test_the_answer_does_not_depend_on_the_solvers_history(case):
    """proxsuite's last bits follow its warm start; the polished answer follows the data."""
    contacts, com_des, bounds = case()
    answers = []
    for before in (None, [0.05, 0.0], [-0.1, 0.1], [0.0, -0.1]):
        qp = CentroidalQP(MASS, gravity=G, com_height=0.76, com_bounds=bounds)
        if before is not None:
            assert qp.solve_contacts(contacts, com_des + np.array(before)).ok
        r = qp.solve_contacts(contacts, com_des)
        assert r.ok and r.polished  # a certified KKT point, after proxsuite or not
        assert r.solution is not None and r.solution.is_optimal(1e-6)
        _assert_matches_reference(r, contacts, com_des, com_bounds=bounds)
        answers.append(r.solution.x)
    for x in answers[1:]:
        np.testing.assert_array_equal(x, answers[0])


# --------------------------------------------------------------- feasible
def test_feasible_gives_the_verdict_of_solve_contacts_and_runs_proxsuite_only_when_needed(
    monkeypatch,
):
    bounds = [[-0.2, 0.2], [-0.2, 0.2]]
    probe = CentroidalQP(MASS, com_bounds=bounds)
    runs = []
    proxsuite = backends.BACKENDS["proxsuite"]

    def counted(problem, warm_start=None, **options):
        runs.append(problem.contacts[-1].normal_force)
        return proxsuite(problem, warm_start, **options)

    monkeypatch.setitem(backends.BACKENDS, "proxsuite", counted)
    for f in [20.0, 20.5, 21.0, 21.5, 22.0, 400.0, 22.5, 23.0]:
        contacts = [*FEET, hand(force=f, mu=0.0)]
        expected = lp(contacts, com_bounds=bounds).status == 0
        assert probe.feasible(contacts, (0.0, 0.0)) is expected
    # 400 N is beyond what the feet's friction holds (0.5 m g = 191 N): the LP
    # alone says so; proxsuite ran for the first probe and the one after it
    assert runs == [20.0, 22.5]
    stance = load_stance(STANCES / "push_wall_infeasible.toml")
    assert not CentroidalQP(stance.mass).feasible(stance.contacts, (0.0, 0.0))


def test_feasible_runs_the_lp_only_when_daqp_finds_no_point(monkeypatch):
    from balance_sim.balance.centroidal import qp as qp_module

    bounds = [[-0.2, 0.2], [-0.2, 0.2]]
    lps = []
    lp_feasible = qp_module.lp_feasible

    def counted(problem):
        lps.append(problem.contacts[-1].normal_force)
        return lp_feasible(problem)

    monkeypatch.setattr(qp_module, "lp_feasible", counted)
    verdicts = [
        CentroidalQP(MASS, com_bounds=bounds).feasible([*FEET, hand(force=f, mu=0.0)], (0.0, 0.0))
        for f in (22.0, 150.0, 400.0)
    ]
    # 22 N balances (daqp's point proves it); 150 N and 400 N do not (the LP,
    # scipy's HiGHS, says so)
    assert verdicts == [True, False, False]
    assert lps == [150.0, 400.0]


# ------------------------------------------------------------ the object
def test_default_targets_come_from_the_support_area():
    stance = load_stance(STANCES / "push_wall.toml")
    paper = support_area(stance.contacts, stance.mass, method="paper").centroid()
    exact = support_area(stance.contacts, stance.mass, method="exact").chebyshev_center()
    r = CentroidalQP(stance.mass).solve_contacts(stance.contacts)
    assert r.ok
    np.testing.assert_allclose(r.com_des, paper, atol=1e-12)
    assert np.linalg.norm(r.com[:2] - paper) < 1e-3
    r2 = CentroidalQP(stance.mass).solve_contacts(stance.contacts, com_target="chebyshev")
    assert r2.ok and np.linalg.norm(r2.com[:2] - exact) < 1e-3
    # outside the paper's assumptions (a fixed hand): the exact region's centroid
    contacts = [*FEET, hand("fixed")]
    r3 = CentroidalQP(MASS).solve_contacts(contacts)
    np.testing.assert_allclose(
        r3.com_des, support_area(contacts, MASS, method="exact").centroid(), atol=1e-12
    )


def test_bad_inputs_raise_input_errors():
    with pytest.raises(InputError, match=r"mass must be a finite number > 0; got -1\.0"):
        CentroidalQP(-1.0)
    with pytest.raises(InputError, match="com_bounds must be"):
        CentroidalQP(MASS, com_bounds=[[0.1, -0.1], [0, 1]])
    qp = CentroidalQP(MASS)
    with pytest.raises(InputError, match="com_des must be two finite numbers"):
        qp.solve_contacts(FEET, (math.nan, 0.0))
    with pytest.raises(InputError, match="duplicate contact names: right_foot"):
        qp.solve_contacts([FEET[0], FEET[0]], (0.0, 0.0))
    with pytest.raises(InputError, match="at least one contact"):
        qp.solve_contacts([], (0.0, 0.0))
    with pytest.raises(InputError, match="com_target must be 'centroid' or 'chebyshev'"):
        qp.solve_contacts(FEET, com_target="middle")  # type: ignore[arg-type]


def test_a_backend_error_is_re_raised_as_a_solver_error(monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("dimension mismatch")

    import balance_sim.balance.centroidal.backends.proxsuite as backend

    monkeypatch.setattr(backend.proxsuite.proxqp.dense, "QP", broken)
    with pytest.raises(SolverError, match="proxsuite failed on the centroidal QP: dimension"):
        CentroidalQP(MASS).solve_contacts(FEET, (0.01, 0.0))


def test_solve_problem_answers_a_built_problem_as_solve_contacts_does():
    qp = CentroidalQP(MASS)
    contacts = [*FEET, hand("sliding", 30.0)]
    problem = qp.build(contacts, (0.05, 0.0))
    r = CentroidalQP(MASS).solve_problem(problem)
    ref = CentroidalQP(MASS).solve_contacts(contacts, (0.05, 0.0))
    _assert_same(r, ref, tol=0.0)
    assert r.problem is problem and r.total_time_us == r.build_time_us + r.solve_time_us
