"""The CoM support area: exact projection against an LP reference, paper vs exact."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from balance_sim.balance import polygon
from balance_sim.balance.contact import Contact, ContactMode, frame_from_normal
from balance_sim.balance.stance import load_stance
from balance_sim.balance.support_area import (
    CLIP_HALF_SIZE,
    known_force,
    support_area,
)
from balance_sim.balance.wrench_cone import cone_rows_local, contact_inequalities_world
from balance_sim.exceptions import AssumptionError, InputError
from balance_sim.scenario import SCENARIO_DIR

G = 9.81
MASS = 39.0
STANCES = SCENARIO_DIR / "stances"


# ---------------------------------------------------------------- reference
def _reference_rows(contacts, mass, gravity):
    """Static equilibrium in wrench variables (H-representation), independent of the
    corner-force generators that the implementation uses.

    Variables: [c_x, c_y, W_1 .. W_n] (world wrench about each contact point).
    Returns (A_eq, b_eq, A_ub, b_ub).
    """
    mg = mass * gravity
    n = 2 + 6 * len(contacts)
    eq_rows, eq_rhs, ub_rows, ub_rhs = [], [], [], []
    ne = np.zeros((6, n))
    ne[3, 1] = -mg  # sum M_x - m g c_y = 0
    ne[4, 0] = mg  # sum M_y + m g c_x = 0
    for i, c in enumerate(contacts):
        j = 2 + 6 * i
        ne[:3, j : j + 3] = np.eye(3)
        p = c.position
        ne[3:, j : j + 3] = [[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]]
        ne[3:, j + 3 : j + 6] = np.eye(3)
    eq_rows.append(ne)
    eq_rhs.append([0, 0, mg, 0, 0, 0])
    for i, c in enumerate(contacts):
        j = 2 + 6 * i
        T = c.world_to_local()  # local wrench = T W
        if c.mode is ContactMode.SLIDING:
            # force fixed; CoP in the patch; yaw torque tied to the CoP
            row = np.zeros((3, n))
            row[:, j : j + 3] = np.eye(3)
            eq_rows.append(row)
            eq_rhs.append(c.sliding_force())
            s = c.sliding_direction_local
            row = np.zeros((1, n))
            row[0, j : j + 6] = T[5] - c.friction * (s[0] * T[3] + s[1] * T[4])
            eq_rows.append(row)
            eq_rhs.append([0.0])
            N = c.normal_force
            for k, half in ((3, c.half_width), (4, c.half_length)):
                for sign in (1.0, -1.0):
                    row = np.zeros(n)
                    row[j : j + 6] = sign * T[k]
                    ub_rows.append(row[None])
                    ub_rhs.append([half * N])
            continue
        Gc, hc = contact_inequalities_world(c)
        row = np.zeros((len(Gc), n))
        row[:, j : j + 6] = Gc
        ub_rows.append(row)
        ub_rhs.append(hc)
        if c.mode is ContactMode.PRESCRIBED:
            row = np.zeros((1, n))
            row[0, j : j + 6] = T[2]
            eq_rows.append(row)
            eq_rhs.append([c.normal_force])
    return (
        np.vstack(eq_rows),
        np.concatenate([np.ravel(r) for r in eq_rhs]),
        np.vstack(ub_rows),
        np.concatenate([np.ravel(r) for r in ub_rhs]),
    )


def reference_ray(contacts, c0, d, mass=MASS, gravity=G, bounds=None):
    """max t such that the CoM c0 + t d has a static equilibrium (None if unbounded)."""
    A_eq, b_eq, A_ub, b_ub = _reference_rows(contacts, mass, gravity)
    n = A_eq.shape[1]
    # variables [t, W...]: substitute c = c0 + t d
    Ae = np.column_stack([A_eq[:, :2] @ d, A_eq[:, 2:]])
    be = b_eq - A_eq[:, :2] @ c0
    Au = np.column_stack([A_ub[:, :2] @ d, A_ub[:, 2:]])
    bu = b_ub - A_ub[:, :2] @ c0
    if bounds is not None:
        for axis in (0, 1):
            row = np.zeros(n - 1)
            row[0] = d[axis]
            Au = np.vstack([Au, row, -row])
            bu = np.concatenate([bu, [bounds[axis][1] - c0[axis], c0[axis] - bounds[axis][0]]])
    cost = np.zeros(n - 1)
    cost[0] = -1.0
    res = linprog(
        cost, A_ub=Au, b_ub=bu, A_eq=Ae, b_eq=be, bounds=[(None, None)] * (n - 1), method="highs"
    )
    if res.status == 3:
        return None
    assert res.status == 0, res.message
    return float(res.x[0])


def reference_feasible(contacts, mass=MASS, gravity=G, bounds=None):
    """Whether some CoM (in the bounds) has a static equilibrium."""
    A_eq, b_eq, A_ub, b_ub = _reference_rows(contacts, mass, gravity)
    box = [(None, None), (None, None)] if bounds is None else [tuple(b) for b in bounds]
    res = linprog(
        np.zeros(A_eq.shape[1]),
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=box + [(None, None)] * (A_eq.shape[1] - 2),
        method="highs",
    )
    return res.status == 0


def polygon_ray(vertices, c0, d):
    """max t such that c0 + t d is in the CCW polygon."""
    A, b = polygon.halfplanes(vertices)
    ad = A @ d
    slack = b - A @ c0
    return float(np.min(slack[ad > 1e-12] / ad[ad > 1e-12]))


def assert_matches_reference(contacts, area, bounds=None, n_dirs=48):
    assert not area.is_empty
    c0 = area.chebyshev_center()
    assert area.chebyshev_radius() > 1e-3, "region too thin for a ray test"
    worst = 0.0
    for th in np.linspace(0, 2 * math.pi, n_dirs, endpoint=False) + 0.0123:
        d = np.array([math.cos(th), math.sin(th)])
        t_ref = reference_ray(contacts, c0, d, bounds=bounds)
        assert t_ref is not None
        worst = max(worst, abs(polygon_ray(area.vertices, c0, d) - t_ref))
    assert worst < 1e-3, f"exact CSA off the LP reference by {worst * 1e3:.3f} mm"
    return worst


# ---------------------------------------------------------------- stances
def feet(mu=0.5, y=0.1, z=0.0):
    return [
        Contact.from_normal(n, [0.0, s * y, z], [0, 0, 1], [1, 0, 0], 0.12, 0.065, mu)
        for n, s in (("left_foot", 1.0), ("right_foot", -1.0))
    ]


def wall_hand(mode="prescribed", force=60.0, mu=0.1, X=0.1, Y=0.05, **kw):
    if mode == "sliding":
        kw.setdefault("sliding_direction", [0, 1, 0])
    if mode != "fixed":
        kw["normal_force"] = force
    return Contact.from_normal(
        "right_hand", [0.45, -0.2, 1.0], [-1, 0, 0], [0, 0, 1], X, Y, mu, mode=mode, **kw
    )


def table_hand(force, mode="prescribed", normal=(0, 0, 1), position=(0.3, -0.25, 0.8)):
    """A point hand on a horizontal surface (frictionless): a purely vertical known force."""
    kw = {"sliding_direction": [1, 0, 0]} if mode == "sliding" else {}
    return Contact.from_normal(
        "right_hand",
        position,
        normal,
        [1, 0, 0],
        0.0,
        0.0,
        0.0,
        mode=mode,
        normal_force=force,
        **kw,
    )


def stance_file(name):
    s = load_stance(STANCES / name)
    return list(s.contacts), s.mass, s.gravity


# ---------------------------------------------------------------- exact vs reference
@pytest.mark.parametrize("name", ["push_wall.toml", "wipe.toml", "wipe_far_feet.toml"])
def test_exact_matches_lp_reference_on_stance_files(name):
    contacts, mass, gravity = stance_file(name)
    area = support_area(contacts, mass, gravity, method="exact")
    assert area.method == "exact"
    assert polygon.area(area.vertices) == pytest.approx(area.area)
    assert area.area > 0.01
    assert_matches_reference(contacts, area)


def test_exact_matches_reference_on_non_coplanar_stance_with_fixed_hand():
    # left foot on a 10 cm step tilted 12 degrees, right foot on the floor, right
    # hand held (fixed) on the wall with bounded normal force, low foot friction
    tilt = math.radians(12)
    left = Contact.from_normal(
        "left_foot",
        [0.05, 0.12, 0.1],
        [math.sin(tilt), 0.0, math.cos(tilt)],
        [math.cos(tilt), 0.0, -math.sin(tilt)],
        0.12,
        0.065,
        0.3,
    )
    right = feet(mu=0.3)[1]
    hand = wall_hand("fixed", mu=0.6, min_normal_force=0.0, max_normal_force=80.0)
    contacts = [left, right, hand]
    area = support_area(contacts, MASS, method="exact")
    assert_matches_reference(contacts, area)
    with pytest.raises(AssumptionError, match="'left_foot' is fixed but not a flat foot"):
        support_area(contacts, MASS, method="paper")


def test_exact_matches_reference_on_random_stances():
    rng = np.random.default_rng(11)
    checked = empty = 0
    bounds = [[-0.6, 0.8], [-0.7, 0.7]]
    for _ in range(12):
        contacts = []
        for name, y in (("left_foot", 0.1), ("right_foot", -0.1)):
            yaw = rng.uniform(-0.5, 0.5)
            tilt = rng.uniform(0.0, 0.25)
            n = [math.sin(tilt) * math.cos(yaw), math.sin(tilt) * math.sin(yaw), math.cos(tilt)]
            contacts.append(
                Contact.from_normal(
                    name,
                    [rng.uniform(-0.1, 0.1), y + rng.uniform(-0.1, 0.1), rng.uniform(0, 0.15)],
                    n,
                    [math.cos(yaw), math.sin(yaw), 0.0],
                    rng.uniform(0.05, 0.15),
                    rng.uniform(0.03, 0.08),
                    rng.uniform(0.2, 1.0),
                )
            )
        mode = ["fixed", "prescribed", "sliding"][int(rng.integers(3))]
        kw = {"max_normal_force": 150.0} if mode == "fixed" else {}
        hand = wall_hand(
            mode,
            force=rng.uniform(0.0, 80.0),
            mu=rng.uniform(0.0, 0.6),
            X=rng.uniform(0.0, 0.1),
            Y=rng.uniform(0.0, 0.05),
            **kw,
        )
        contacts.append(hand)
        area = support_area(contacts, MASS, method="exact", com_bounds=bounds)
        if area.is_empty:
            assert not reference_feasible(contacts, bounds=bounds)
            empty += 1
            continue
        if area.chebyshev_radius() < 2e-3:
            continue
        assert_matches_reference(contacts, area, bounds=bounds, n_dirs=24)
        checked += 1
    assert checked >= 8


def test_general_projection_equals_closed_form_on_flat_feet():
    contacts = [
        *feet(mu=0.4),
        Contact.from_normal("extra", [0.3, 0.0, 0.0], [0, 0, 1], [1, 1, 0], 0.05, 0.02, 0.2),
    ]
    closed = support_area(contacts, MASS, method="exact")
    general = support_area(contacts, MASS, method="exact", closed_form=False)
    assert "closed form" in closed.notes[0]
    assert polygon.hausdorff(closed.vertices, general.vertices) < 1e-9
    corners = np.vstack([c.corners()[:, :2] for c in contacts])
    assert polygon.hausdorff(closed.vertices, polygon.convex_hull(corners)) < 1e-12


def test_normal_force_bounds_on_feet_shrink_the_region():
    # each foot carries at most 60% of the weight: the CoM stays off the outer edges
    cap = 0.6 * MASS * G
    contacts = [c.with_changes(max_normal_force=cap) for c in feet()]
    area = support_area(contacts, MASS, method="exact")
    assert "closed form" not in " ".join(area.notes)
    # statics: y_com = (f_l * 0.1 - f_r * 0.1) / mg over the soles' CoPs; with
    # f <= 0.6 mg the CoM y is within 0.6 * 0.165 - 0.4 * 0.035 = 0.085 m... checked by LP
    assert_matches_reference(contacts, area)
    ys = area.vertices[:, 1]
    assert ys.max() == pytest.approx(0.6 * 0.165 - 0.4 * 0.035, abs=1e-9)


# ---------------------------------------------------------------- paper vs exact
AGREE_CASES = {
    "feet only": feet(mu=0.5),
    "feet on a 0.1 m platform": feet(mu=0.5, z=0.1),
    "hand pressing a table": [*feet(mu=1.0), table_hand(80.0)],
    "hand pushed down by a ceiling": [
        *feet(mu=1.0),
        table_hand(50.0, normal=(0, 0, -1), position=(0.2, 0.3, 1.6)),
    ],
    "hand sliding on a frictionless table": [
        *feet(mu=1.0),
        table_hand(40.0, mode="sliding", position=(0.4, 0.1, 0.9)),
    ],
}


@pytest.mark.parametrize("case", sorted(AGREE_CASES))
def test_paper_and_exact_agree_where_assumptions_coincide(case):
    contacts = AGREE_CASES[case]
    paper = support_area(contacts, MASS, method="paper")
    exact = support_area(contacts, MASS, method="exact")
    assert paper.method == "paper"
    assert not paper.is_empty
    assert polygon.hausdorff(paper.vertices, exact.vertices) < 1e-3
    assert paper.area == pytest.approx(exact.area, rel=1e-6)


def test_paper_scales_about_the_world_origin():
    # a known vertical 80 N at (0.3, -0.25): A = f p / (m g), S_c = 1 - f / (m g)
    hand = table_hand(80.0)
    paper = support_area([*feet(), hand], MASS, method="paper")
    mg = MASS * G
    corners = np.vstack([c.corners()[:, :2] for c in feet()])
    expected = polygon.convex_hull(80.0 * np.array([0.3, -0.25]) / mg + (1 - 80.0 / mg) * corners)
    assert polygon.hausdorff(paper.vertices, expected) < 1e-12


def paper_reference(contacts, mass, gravity):
    """The paper's region computed from scratch: hull of A + S_c * (sole corners)."""
    feet_ = [c for c in contacts if c.mode is ContactMode.FIXED]
    h = float(feet_[0].position[2])
    shift, fz = np.zeros(2), 0.0
    for c in contacts:
        if c.mode is not ContactMode.FIXED:
            f = known_force(c)
            shift += f[2] * c.position[:2] - (c.position[2] - h) * f[:2]
            fz += float(f[2])
    mg = mass * gravity
    corners = np.vstack([c.corners()[:, :2] for c in feet_])
    return polygon.convex_hull(shift / mg + max(1.0 - fz / mg, 0.0) * corners)


@pytest.mark.parametrize("name", ["push_wall.toml", "wipe.toml"])
def test_paper_kept_feet_hull_gives_the_hull_of_each_stance(name):
    # a run's ticks: the same feet, the hand's force and pose changing: the
    # paper's region is the hull of the mapped corners, computed afresh
    contacts, mass, gravity = stance_file(name)
    *soles, hand = contacts
    rng = np.random.default_rng(4)
    for k in range(60):
        moved = hand.with_changes(
            position=hand.position + rng.normal(size=3) * 0.05,
            normal_force=float(rng.uniform(0.0, 120.0)),
        )
        stance = [*soles, moved] if k % 4 else list(soles)
        area = support_area(stance, mass, gravity, method="paper")
        expected = paper_reference(stance, mass, gravity)
        assert area.vertices.shape == expected.shape
        np.testing.assert_allclose(area.vertices, expected, rtol=0, atol=2e-12)
        assert area.area == pytest.approx(polygon.area(expected), rel=1e-12, abs=1e-15)


def test_paper_region_follows_a_moved_foot():
    hand = wall_hand(force=40.0)
    before = support_area([*feet(), hand], MASS, method="paper")
    left, right = feet()
    # 5 cm forward: a new hull (the cache must not give the old one)
    stepped = [left, right.with_changes(position=right.position + np.array([0.05, 0.0, 0.0])), hand]
    after = support_area(stepped, MASS, method="paper")
    np.testing.assert_allclose(after.vertices, paper_reference(stepped, MASS, G), atol=2e-12)
    assert after.vertices[:, 0].max() == pytest.approx(
        before.vertices[:, 0].max() + 0.05 * (1.0 - known_force(hand)[2] / (MASS * G)), abs=1e-12
    )
    # and the first stance again: its hull is still right
    again = support_area([*feet(), hand], MASS, method="paper")
    np.testing.assert_array_equal(again.vertices, before.vertices)


def test_paper_refusal_is_not_cached():
    tilted = feet()[0].with_changes(rotation=frame_from_normal([0.1, 0, 1], [1, 0, 0]))
    for _ in range(2):
        with pytest.raises(AssumptionError, match="'left_foot' is fixed but not a flat foot"):
            support_area([tilted, feet()[1]], MASS, method="paper")


def test_area_centroid_is_the_fan_centroid_and_kept():
    rng = np.random.default_rng(8)
    for _ in range(100):
        hand = table_hand(float(rng.uniform(0, 200)), position=(*rng.normal(size=2) * 0.3, 0.8))
        soles = feet(y=float(rng.uniform(0.07, 0.2)))
        soles[1] = soles[1].with_changes(
            rotation=frame_from_normal([0, 0, 1], [1.0, float(rng.uniform(-0.5, 0.5)), 0.0])
        )
        area = support_area([*soles, hand], MASS, method="paper")
        v = area.vertices
        m = v.mean(axis=0)
        tri = [
            (0.5 * ((a - m)[0] * (b - m)[1] - (a - m)[1] * (b - m)[0]), (m + a + b) / 3.0)
            for a, b in zip(v, np.roll(v, -1, axis=0), strict=True)
        ]
        fan = sum(t * c for t, c in tri) / sum(t for t, _ in tri)
        c = area.centroid()
        np.testing.assert_allclose(c, fan, rtol=0, atol=1e-12)
        first = c.copy()
        c += 1.0  # the caller's copy: the kept centroid does not move
        np.testing.assert_array_equal(area.centroid(), first)


def test_low_foot_friction_with_large_hand_force():
    # the paper only shifts its region by the wall force; the feet cannot take
    # 300 N horizontally with friction 0.5 (at most 0.5 * 412.6 N): no equilibrium
    contacts, mass, gravity = stance_file("push_wall_infeasible.toml")
    paper = support_area(contacts, mass, gravity, method="paper")
    exact = support_area(contacts, mass, gravity, method="exact")
    assert paper.area == pytest.approx(0.24 * 0.33, rel=1e-9)  # S_c = 1: hull of the soles
    assert paper.centroid()[0] == pytest.approx(300.0 * 1.0 / (mass * gravity), rel=1e-9)
    assert exact.is_empty
    assert exact.vertices.shape == (0, 2)
    assert exact.area == 0.0
    # 60 N with foot friction 0.1 (6 kgf less than the 60 N push... 0.1 * 382.6 < 60)
    contacts = [*feet(mu=0.1), wall_hand(mu=0.0)]
    assert support_area(contacts, MASS, method="exact").is_empty
    assert not support_area(contacts, MASS, method="paper").is_empty
    # with friction 0.2 the exact region exists but is much smaller than the paper's
    contacts = [*feet(mu=0.2), wall_hand(mu=0.0, X=0.0, Y=0.0)]
    paper = support_area(contacts, MASS, method="paper")
    exact = support_area(contacts, MASS, method="exact")
    assert not exact.is_empty
    assert all(paper.contains(v, tol=1e-9) for v in exact.vertices)
    assert exact.area < 0.9 * paper.area


def test_yaw_moment_of_a_sliding_hand_cuts_the_paper_region():
    # a point hand sliding along the wall: force known and at a point, but with a
    # horizontal part whose moment about the vertical the feet must balance; a
    # sole corner alone cannot, so the exact region loses slivers at the paper's
    # vertices, thinner as the feet's friction grows
    def cut(mu):
        contacts = [*feet(mu=mu), wall_hand("sliding", force=30.0, X=0.0, Y=0.0)]
        paper = support_area(contacts, MASS, method="paper")
        exact = support_area(contacts, MASS, method="exact")
        assert all(paper.contains(v, tol=1e-9) for v in exact.vertices)
        return polygon.hausdorff(paper.vertices, exact.vertices)

    low, high = cut(0.5), cut(20.0)
    assert low > 1e-3  # more than the 1 mm accuracy: a real difference
    assert high < 0.2 * low


def test_prescribed_hand_friction_extends_the_exact_region():
    # the exact region lets the wall's friction carry some weight (or press down),
    # which the paper's purely normal force does not
    contacts = [*feet(mu=1.0), wall_hand(mu=0.6)]
    paper = support_area(contacts, MASS, method="paper")
    exact = support_area(contacts, MASS, method="exact")
    outside = [polygon.distance_to_boundary(paper.vertices, v) for v in exact.vertices]
    outside = [d for v, d in zip(exact.vertices, outside, strict=True) if not paper.contains(v)]
    assert max(outside) > 0.01


def test_paper_refuses_feet_at_two_heights():
    contacts = [feet()[0], feet(z=0.05)[1]]
    with pytest.raises(AssumptionError, match=r"'right_foot' is a flat foot at height 0\.0500 m"):
        support_area(contacts, MASS, method="paper")
    area = support_area(contacts, MASS, method="exact")
    assert_matches_reference(contacts, area)


def test_paper_refuses_without_feet():
    contacts = [wall_hand("prescribed")]
    with pytest.raises(AssumptionError, match="at least one fixed contact"):
        support_area(contacts, MASS, method="paper")


def test_paper_empty_when_known_forces_lift_the_robot():
    contacts = [*feet(), table_hand(500.0)]  # more than m g = 382.6 N upward
    area = support_area(contacts, MASS, method="paper")
    assert area.is_empty
    assert support_area(contacts, MASS, method="exact").is_empty


# ---------------------------------------------------------------- bounds, unbounded, input
def test_com_bounds_intersect_the_region():
    contacts, mass, gravity = stance_file("push_wall.toml")
    bounds = [[0.0, 0.1], [-0.3, 0.05]]
    for method in ("paper", "exact"):
        full = support_area(contacts, mass, gravity, method=method)
        cut = support_area(contacts, mass, gravity, method=method, com_bounds=bounds)
        expected = polygon.clip_to_box(full.vertices, bounds)
        assert polygon.hausdorff(cut.vertices, expected) < 1e-9
        assert cut.area < full.area
    far = support_area(contacts, mass, gravity, method="exact", com_bounds=[[1, 2], [1, 2]])
    assert far.is_empty


def test_unbounded_region_is_clipped_and_said_so():
    # two palms squeezing opposite walls with friction: internal forces can balance
    # any moment, so every CoM is statically feasible
    left = Contact.from_normal("lh", [0, 0.4, 1.0], [0, -1, 0], [1, 0, 0], 0.05, 0.05, 1.0)
    right = Contact.from_normal("rh", [0, -0.4, 1.0], [0, 1, 0], [1, 0, 0], 0.05, 0.05, 1.0)
    area = support_area([left, right], MASS, method="exact")
    assert area.clipped
    assert "unbounded" in area.notes[0]
    assert area.area == pytest.approx((2 * CLIP_HALF_SIZE) ** 2, rel=1e-6)
    boxed = support_area([left, right], MASS, method="exact", com_bounds=[[-1, 2], [-0.5, 0.5]])
    assert not boxed.clipped
    assert boxed.area == pytest.approx(3.0, rel=1e-9)


def test_bad_input_is_an_input_error():
    with pytest.raises(InputError, match="unknown CSA method 'bretl'; allowed: paper, exact"):
        support_area(feet(), MASS, method="bretl")
    with pytest.raises(InputError, match="mass must be a finite number > 0"):
        support_area(feet(), -1.0)
    with pytest.raises(InputError, match="com_bounds must be"):
        support_area(feet(), MASS, com_bounds=[[1, 0], [0, 1]])
    with pytest.raises(InputError, match="unique"):
        support_area(feet() + feet(), MASS)


def test_area_dataclass_checks_itself():
    area = support_area(feet(), MASS, method="exact")
    assert area.contains([0.0, 0.0])
    assert area.contains([0.12, 0.165])
    assert not area.contains([0.13, 0.0])
    np.testing.assert_allclose(area.centroid(), [0.0, 0.0], atol=1e-12)
    # the largest circles (radius 0.12) have centres on a segment along y: its middle
    np.testing.assert_allclose(area.chebyshev_center(), [0.0, 0.0], atol=1e-8)
    assert area.chebyshev_radius() == pytest.approx(0.12)
    assert area.time_us > 0
    verts = area.vertices
    assert polygon.area(verts) > 0  # counter-clockwise
    assert area.to_json()["vertices"] == verts.tolist()


def test_chebyshev_center_is_the_point_of_largest_margin():
    rng = np.random.default_rng(9)
    for _ in range(5):
        pts = rng.normal(size=(12, 2)) * [0.2, 0.1]
        hull = polygon.convex_hull(pts)
        centre, r = polygon.chebyshev_center(hull)
        A, b = polygon.halfplanes(hull)
        margins = b - A @ centre
        assert margins.min() == pytest.approx(r, abs=1e-9)  # touches the nearest edge
        # no point of a fine grid has a larger margin
        xs = np.linspace(hull[:, 0].min(), hull[:, 0].max(), 60)
        ys = np.linspace(hull[:, 1].min(), hull[:, 1].max(), 60)
        grid = np.array([(x, y) for x in xs for y in ys])
        assert (b[None, :] - grid @ A.T).min(axis=1).max() <= r + 1e-9


def test_sliding_yaw_equality_matches_corner_forces():
    # tau_z = mu (s_x tau_x + s_y tau_y) for corner normal forces n_j with kinetic
    # friction -mu n_j s: checked on random corner loads, in the contact frame
    rng = np.random.default_rng(5)
    X, Y, mu = 0.1, 0.05, 0.3
    for _ in range(50):
        s = rng.normal(size=2)
        s /= np.linalg.norm(s)
        n = rng.exponential(size=4)
        tau = np.zeros(3)
        for nj, (cx, cy) in zip(n, ((X, Y), (-X, Y), (-X, -Y), (X, -Y)), strict=True):
            f = nj * np.array([-mu * s[0], -mu * s[1], 1.0])
            tau += np.cross([cx, cy, 0.0], f)
        assert tau[2] == pytest.approx(mu * (s[0] * tau[0] + s[1] * tau[1]), abs=1e-12)
        # the CoP is in the patch, as the CoP rows of the cone say
        U = cone_rows_local(X, Y, mu)
        w = np.concatenate([n.sum() * np.array([-mu * s[0], -mu * s[1], 1.0]), tau])
        assert (U[4:8] @ w).max() <= 1e-12


def test_fresh_contacts_give_the_same_lp_as_the_originals():
    from balance_sim.balance.equilibrium_lp import build_equilibrium_lp

    for name in ("push_wall.toml", "wipe.toml"):
        stance = load_stance(STANCES / name)
        fresh = [c.with_changes() for c in stance.contacts]
        assert all(a is not b for a, b in zip(fresh, stance.contacts, strict=True))
        mg = stance.mass * stance.gravity
        for x, y in zip(
            build_equilibrium_lp(stance.contacts, mg, None),
            build_equilibrium_lp(fresh, mg, None),
            strict=True,
        ):
            np.testing.assert_array_equal(x, y)
        # and moving a contact moves its columns: nothing stale is reused
        moved = [
            *fresh[:2],
            fresh[2].with_changes(position=fresh[2].position + np.array([0, 0.01, 0])),
        ]
        a = support_area(stance.contacts, stance.mass, method="exact")
        b = support_area(moved, stance.mass, method="exact")
        assert polygon.hausdorff(a.vertices, b.vertices) > 1e-4
        assert_matches_reference(moved, b, n_dirs=24)
