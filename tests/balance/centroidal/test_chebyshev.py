"""The Chebyshev objective: the largest ball of balanced CoM positions, against geometry, an LP."""

from __future__ import annotations

import math

import numpy as np
import pytest
from qp_reference import FEET, MASS, foot, hand
from scipy.optimize import linprog

from balance_sim.balance.centroidal import CentroidalQP, backends
from balance_sim.balance.centroidal.chebyshev import adjustment
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.polygon import signed_margin
from balance_sim.balance.stance import load_stance
from balance_sim.balance.support_area import support_area
from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR

STANCES = SCENARIO_DIR / "stances"


def _square_foot(centre=(0.3, -0.2), yaw=0.5, half=0.08, mu=1.0) -> Contact:
    return Contact.from_normal(
        "foot", [*centre, 0.0], [0, 0, 1], [math.cos(yaw), math.sin(yaw), 0], half, half, mu
    )


def _tilted_set() -> list[Contact]:
    """Non-coplanar: a flat foot, a foot on a 15 deg ramp 5 cm up, the palm pressing a wall."""
    a = math.radians(15.0)
    ramp = Contact.from_normal(
        "left_foot", [0.05, 0.12, 0.05], [0, -math.sin(a), math.cos(a)], [1, 0, 0], 0.12, 0.065, 0.7
    )
    return [foot("right_foot", -0.1, mu=0.7), ramp, hand(force=40.0)]


#: A CoM weight small enough that the radius decides the CoM, m^-2.
FREE_COM = 1.0


def _lp_radius(problem, gamma=None) -> float:
    """The largest radius on the problem's own rows, by HiGHS (max rho, no cost).

    With ``gamma`` (N m), the CoM is fixed there.
    """
    G, h = problem.one_sided()
    cost = np.zeros(problem.n)
    cost[problem.radius_column] = -1.0
    bounds = [(None, None)] * problem.n
    if gamma is not None:
        bounds[-2:] = [(float(g), float(g)) for g in gamma]
    res = linprog(cost, A_ub=G, b_ub=h, A_eq=problem.A, b_eq=problem.b, bounds=bounds)
    assert res.status == 0
    return float(res.x[problem.radius_column]) / problem.settings.weight


def test_one_square_foot_gives_its_incircle():
    # one fixed contact: its wrench is a function of the CoM, the region is
    # the sole (friction ample), the ball its incircle whatever the desired CoM
    qp = CentroidalQP(MASS, chebyshev=True, com_weight=FREE_COM)
    for com_des in ((0.3, -0.2), (0.35, -0.16), (0.0, 0.0)):
        r = qp.solve_contacts([_square_foot()], com_des)
        assert r.ok
        np.testing.assert_allclose(r.com[:2], (0.3, -0.2), rtol=0, atol=1e-6)
        assert r.radius == pytest.approx(0.08, abs=1e-6)


@pytest.mark.parametrize("name", ["push_wall.toml", "wipe.toml"])
def test_the_radius_is_the_lp_optimum_on_the_same_rows(name):
    stance = load_stance(STANCES / name)
    area = support_area(stance.contacts, stance.mass, method="exact")
    r = CentroidalQP(stance.mass, chebyshev=True, com_weight=FREE_COM).solve_contacts(
        stance.contacts, area.chebyshev_center()
    )
    assert r.ok and r.solution is not None
    assert r.radius == pytest.approx(_lp_radius(r.problem), abs=1e-7)
    assert r.solution.is_optimal(1e-6)
    # a ball inside the exact region: no larger than its Chebyshev radius
    assert 0.05 < r.radius <= area.chebyshev_radius() + 1e-9


def test_a_non_coplanar_ball_lies_in_the_exact_region():
    contacts = _tilted_set()
    area = support_area(contacts, MASS, method="exact")
    r = CentroidalQP(MASS, chebyshev=True, com_weight=FREE_COM).solve_contacts(
        contacts, area.centroid()
    )
    assert r.ok
    assert r.radius == pytest.approx(_lp_radius(r.problem), abs=1e-7)
    assert r.radius > 0.02
    for t in np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False):
        p = r.com[:2] + r.radius * np.array([math.cos(t), math.sin(t)])
        assert area.contains(p, tol=1e-7), p


@pytest.mark.parametrize("name", ["push_wall.toml", "wipe.toml"])
def test_with_the_default_com_weight_the_com_stays_and_the_radius_is_largest_there(name):
    # the controller's weighting: the CoM at its desired point (the exact
    # region's Chebyshev centre), the radius the LP's with the CoM fixed there
    stance = load_stance(STANCES / name)
    area = support_area(stance.contacts, stance.mass, method="exact")
    centre = area.chebyshev_center()
    r = CentroidalQP(stance.mass, chebyshev=True).solve_contacts(stance.contacts, centre)
    assert r.ok and r.solution is not None
    assert np.linalg.norm(r.com[:2] - centre) < 1e-3
    gamma = r.solution.x[-2:]
    assert r.radius == pytest.approx(_lp_radius(r.problem, gamma), abs=1e-7)
    # the ball is inside the region: the CoM's distance to its boundary is larger
    assert 0.0 < r.radius <= signed_margin(area.vertices, r.com[:2]) + 1e-9


def test_the_adjustment_keeps_newton_euler():
    qp = CentroidalQP(MASS, chebyshev=True)
    problem = qp.build(_tilted_set(), (0.0, 0.0))
    base = CentroidalQP(MASS).build(_tilted_set(), (0.0, 0.0))
    K = adjustment(base)
    assert K is not None
    nz = base.n - 2
    np.testing.assert_allclose(base.A[:, :nz] @ K + base.A[:, nz:], 0.0, atol=1e-9)
    assert problem.radius_column == nz


def test_the_sign_slip_drives_the_radius_to_zero():
    # the released code's +w_r r: a minimiser ends at r = 0; ours at the LP's radius
    qp = CentroidalQP(MASS, chebyshev=True, com_weight=FREE_COM)
    problem = qp.build([*FEET, hand()], (0.1, 0.0))
    good = backends.solve(problem, "proxsuite")
    problem.q[problem.radius_column] *= -1.0
    slip = backends.solve(problem, "proxsuite")
    assert problem.radius(slip.x) == pytest.approx(0.0, abs=1e-7)
    assert problem.radius(good.x) > 0.08


def test_no_fixed_contact_holds_the_radius_at_zero():
    sliding = Contact.from_normal(
        "foot",
        [0, 0, 0],
        [0, 0, 1],
        [1, 0, 0],
        0.12,
        0.065,
        0.5,
        mode=ContactMode.PRESCRIBED,
        normal_force=MASS * 9.81,
    )
    r = CentroidalQP(MASS, chebyshev=True).solve_contacts([sliding], (0.0, 0.0))
    assert r.ok
    assert r.radius == pytest.approx(0.0, abs=1e-9)


def test_a_bad_radius_weight_is_refused():
    with pytest.raises(InputError, match=r"radius_weight must be a finite number > 0, m\^-1"):
        CentroidalQP(MASS, chebyshev=True, radius_weight=0.0)
