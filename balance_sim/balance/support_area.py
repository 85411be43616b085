"""The CoM support area (CSA): where the CoM may be for static equilibrium.

Two methods, both returning a :class:`SupportArea`:

``paper`` (Samadi et al., Sec. II). With the fixed contacts flat feet on one
floor and every other contact's force known and applied at its contact point,
Newton-Euler gives m g p_G^xy = sum_i (f_i^z p_i^xy - p_i^z f_i^xy), hence

    p_G^xy in A + S_c * conv(foot corners),
    A   = sum over known contacts of (f^z p^xy - (p^z - h) f^xy) / (m g),
    S_c = 1 - sum over known contacts of f^z / (m g),

scaled about the world origin, with h the floor height (the paper takes
h = 0; subtracting h is the same formula in a frame whose origin is on the
floor, exact because the horizontal forces sum to zero). A prescribed contact
contributes its normal force only (normal_force * normal), a sliding one its
normal force plus kinetic friction (:meth:`Contact.sliding_force`). Outside
those assumptions :func:`support_area` raises :class:`AssumptionError`.

``exact``. The projection onto the CoM (x, y) plane of the static-equilibrium
polytope {(c, w_1..w_n)}: Newton-Euler with the CoM at c, each fixed contact's
wrench in its cone with its normal-force bounds, a prescribed contact's normal
force fixed and its tangential force and torques free in its cone, a sliding
contact's force fixed (normal force plus kinetic friction) with its CoP free
in the patch and the torque about the normal tied to the CoP,
tau_z = mu (s_x tau_x + s_y tau_y) in the contact frame. Each wrench is
written as nonnegative corner forces on the edges of square friction
pyramids (the cone's generators, :func:`corner_force_span`; for a sliding
contact the one force direction e_z - mu s at each corner), which leaves an
LP with only 4 equality rows (force, yaw moment) plus one per force-prescribed
contact or active bound; the polygon is traced exactly by a parametric
simplex (:mod:`balance_sim.balance.projection`). For stances whose only
contacts are fixed flat feet on one floor with no binding normal-force bound,
the exact region is the convex hull of the sole corners (vertical corner
forces realise any point of the hull; the tilting moments of horizontal
forces at one height cancel because those forces sum to zero), and that
closed form is used.

Why the two differ (tests/balance/test_support_area.py shows each case):

- The paper's region ignores the feet's friction: a large horizontal hand
  force must be taken by the feet, and with little friction the exact region
  shrinks or vanishes while the paper's only shifts.
- It ignores the yaw moment: the feet must also balance the moment about the
  vertical of every known horizontal force (a sliding hand's friction, a wall
  push off the feet's centre line); near a vertex of the paper's region all
  the weight sits on one sole corner, which cannot produce a yaw moment, so
  the exact region loses a sliver there (thinner with more foot friction).
- It applies each known force at its contact point: the exact region lets a
  hand's CoP move in its pad, and moving the point of a horizontal force up
  or down shifts the CoM by (height change) * F / (m g) (a few mm for the
  wiping pad), so there the exact region reaches beyond the paper's.
- It takes a prescribed contact's force as purely normal: the exact region
  lets the tangential force use the contact's friction, so it can reach
  farther than the paper's.
- It needs coplanar flat feet: non-coplanar or tilted fixed contacts (a hand
  held on a wall) make it refuse, while the exact projection handles them.

Both methods agree (to rounding) for flat coplanar feet with ample friction
when every other force is known, acts at a point and has no horizontal
component (no yaw moment to balance). They also ignore (paper) or honour
(exact) the contacts' normal-force bounds.

Regions without bound. Internal forces (palms squeezing two walls) can make
every CoM statically feasible: without ``com_bounds`` the region is then
clipped to +-CLIP_HALF_SIZE m about the contacts' mean, ``clipped`` is set
and a note says so. No static equilibrium gives an empty region
(``is_empty``, vertices of shape (0, 2)).

Speed (``balance-sim bench``): two feet and a hand take ~0.3 ms here,
about 8-10 times less than pypoman's Bretl projection on the same stances,
which is also less accurate (its output merges vertices closer than 1 cm:
up to 6 mm off); two feet alone take ~0.04 ms (closed form).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_sim.balance import polygon
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.projection import (
    Projection2D,
    project_by_support_lps,
    project_standard_form,
)
from balance_sim.exceptions import AssumptionError, InputError

METHODS = ("paper", "exact")
#: A normal counts as vertical when its z component exceeds this (0.08 degree).
_FLAT_COS = 1.0 - 1e-6
#: Contacts count as on one floor when their heights differ by less than this, m.
_HEIGHT_TOL = 1e-6
#: Half size of the box that clips an unbounded region when no com_bounds are given, m.
CLIP_HALF_SIZE = 10.0


@dataclass(frozen=True)
class SupportArea:
    """A CoM support area: a convex polygon in the world (x, y) plane.

    Attributes:
        method: "paper" or "exact".
        vertices: (N, 2) CCW vertices, m; shape (0, 2) when empty.
        area: Area, m^2.
        is_empty: True when the stance has no static equilibrium (within the
            bounds, if any).
        time_us: Wall-clock time of the computation, microseconds.
        clipped: True when the region was unbounded and has been cut by a box
            (``com_bounds`` or, if none, +-CLIP_HALF_SIZE m about the contacts).
        notes: Human-readable remarks (the box used for clipping, the closed
            form used).
    """

    method: str
    vertices: NDArray[np.float64]
    area: float
    is_empty: bool
    time_us: float
    clipped: bool = False
    notes: tuple[str, ...] = field(default=())

    def centroid(self) -> NDArray[np.float64]:
        """Return the area centroid, m (the vertex mean for a degenerate region).

        Raises:
            ValueError: if the region is empty.
        """
        return polygon.centroid(self.vertices)

    def chebyshev_center(self) -> NDArray[np.float64]:
        """Return the centre of the largest inscribed circle, m: the point of largest margin.

        Raises:
            ValueError: if the region is empty.
        """
        return polygon.chebyshev_center(self.vertices)[0]

    def chebyshev_radius(self) -> float:
        """Return the radius of the largest inscribed circle, m."""
        return polygon.chebyshev_center(self.vertices)[1]

    def contains(self, xy: ArrayLike, tol: float = 1e-9) -> bool:
        """Tell whether the CoM position ``xy`` (m) is in the region, up to ``tol`` m."""
        return polygon.contains(self.vertices, xy, tol)

    def to_json(self) -> dict[str, object]:
        """Return the JSON form: method, vertices (CCW), area_m2, time_us."""
        return {
            "method": self.method,
            "vertices": self.vertices.tolist(),
            "area_m2": self.area,
            "time_us": self.time_us,
        }


def support_area(
    contacts: Sequence[Contact],
    mass: float,
    gravity: float = 9.81,
    method: str = "paper",
    com_bounds: ArrayLike | None = None,
    *,
    closed_form: bool = True,
) -> SupportArea:
    """Compute the CoM support area of a stance.

    Args:
        contacts: The stance's contacts (unique names).
        mass: Robot mass, kg (> 0).
        gravity: Gravity magnitude, m/s^2 (> 0).
        method: "paper" (the paper's construction, valid under its
            assumptions) or "exact" (projection of the static-equilibrium
            polytope).
        com_bounds: Optional box [[xmin, xmax], [ymin, ymax]] (m) the CoM must
            stay in; the region is intersected with it.
        closed_form: Let ``exact`` use the convex hull of the soles for stances
            of flat feet only (exact there); False forces the general
            projection (for tests and benchmarks).

    Returns:
        The region; ``is_empty`` when the stance has no static equilibrium.

    Raises:
        InputError: bad method, mass, gravity or bounds.
        AssumptionError: method "paper" outside its assumptions.
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise InputError(
            f"unknown CSA method '{method}'; allowed: {', '.join(METHODS)}", field="method"
        )
    mg = _check_mass_gravity(mass, gravity)
    bounds = _check_bounds(com_bounds)
    names = [c.name for c in contacts]
    if len(set(names)) != len(names):
        raise InputError(f"contact names must be unique; got {names}", field="contact")
    if not contacts:
        raise InputError("a stance needs at least one contact", field="contact")
    notes: list[str] = []
    clipped = False
    if method == "paper":
        verts = _paper(contacts, mg)
    else:
        verts, notes, clipped = _exact(contacts, mg, bounds, closed_form)
    if bounds is not None and len(verts):
        verts = polygon.clip_to_box(verts, bounds)
    elapsed = (time.perf_counter() - t0) * 1e6
    return SupportArea(
        method=method,
        vertices=np.asarray(verts, dtype=float).reshape(-1, 2),
        area=polygon.area(verts),
        is_empty=len(verts) == 0,
        time_us=elapsed,
        clipped=clipped,
        notes=tuple(notes),
    )


def _check_mass_gravity(mass: float, gravity: float) -> float:
    for label, value in (("mass", mass), ("gravity", gravity)):
        if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
            raise InputError(f"{label} must be a finite number > 0; got {value!r}", field=label)
    return float(mass) * float(gravity)


def _check_bounds(com_bounds: ArrayLike | None) -> NDArray[np.float64] | None:
    if com_bounds is None:
        return None
    try:
        b = np.asarray(com_bounds, dtype=float)
    except (TypeError, ValueError):
        b = np.zeros(0)
    if b.shape != (2, 2) or not np.all(np.isfinite(b)) or np.any(b[:, 0] > b[:, 1]):
        raise InputError(
            "com_bounds must be [[xmin, xmax], [ymin, ymax]] with finite numbers (m) and "
            f"min <= max; got {np.asarray(com_bounds, dtype=object).tolist()}",
            field="com_bounds",
        )
    return b


def known_force(contact: Contact) -> NDArray[np.float64]:
    """Return the force the paper's construction assigns to a non-fixed contact, N.

    Prescribed: ``normal_force`` along the normal; sliding: that plus kinetic
    friction against the sliding direction.
    """
    if contact.mode is ContactMode.SLIDING:
        f = contact.sliding_force()
        assert f is not None
        return f
    assert contact.normal_force is not None
    return float(contact.normal_force) * contact.normal


def _paper(contacts: Sequence[Contact], mg: float) -> NDArray[np.float64]:
    feet = [c for c in contacts if c.mode is ContactMode.FIXED]
    if not feet:
        raise AssumptionError(
            "the paper's CSA needs at least one fixed contact (a foot on the floor) to "
            "carry the rest of the weight; this stance has none; use --method exact",
            field="contact",
        )
    for c in feet:
        if c.normal[2] < _FLAT_COS:
            raise AssumptionError(
                f"contact '{c.name}' is fixed but not a flat foot on the floor (normal "
                f"{np.round(c.normal, 4).tolist()}, not [0, 0, 1]): the paper's CSA needs "
                "every fixed contact to be a flat foot on one common floor height; use "
                "--method exact",
                field=f"{c.name}.normal",
            )
    h = float(feet[0].position[2])
    for c in feet[1:]:
        if abs(float(c.position[2]) - h) > _HEIGHT_TOL:
            raise AssumptionError(
                f"contact '{c.name}' is a flat foot at height {c.position[2]:.4f} m but "
                f"'{feet[0].name}' is at {h:.4f} m: the paper's CSA needs every fixed "
                "contact on one common floor height; use --method exact",
                field=f"{c.name}.position",
            )
    shift = np.zeros(2)
    fz_known = 0.0
    for c in contacts:
        if c.mode is ContactMode.FIXED:
            continue
        f = known_force(c)
        p = c.position
        shift += f[2] * p[:2] - (p[2] - h) * f[:2]
        fz_known += float(f[2])
    A = shift / mg
    S = 1.0 - fz_known / mg
    if S < -1e-12:
        # the known forces lift more than the weight: the feet would have to pull
        return np.zeros((0, 2))
    corners = np.vstack([c.corners()[:, :2] for c in feet])
    return polygon.convex_hull(A + max(S, 0.0) * corners)


def _flat_feet_only(contacts: Sequence[Contact], mg: float) -> bool:
    if any(c.mode is not ContactMode.FIXED for c in contacts):
        return False
    h = float(contacts[0].position[2])
    for c in contacts:
        if c.normal[2] < 1.0 - 1e-12 or abs(float(c.position[2]) - h) > 1e-12:
            return False
        if c.min_normal_force > 0.0:
            return False
        if c.max_normal_force is not None and c.max_normal_force < mg:
            return False
    return True


#: Unit-normal corner forces on the four edges of a square friction pyramid, / mu
#: for the tangential part: (+-1, +-1) in the order of corner_force_span.
_EDGES = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
_CORNERS = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


def _generators(c: Contact) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the points (k, 3) and unit-normal forces (k, 3) of a contact's generators.

    Fixed and prescribed contacts: a force on each edge of the square friction
    pyramid at each corner (the columns of :func:`corner_force_span`); sliding
    contacts: the one kinetic-friction force e_z - mu s at each corner.
    Repeated corners (a line or point contact) and repeated edges (mu = 0)
    are dropped. World frame.
    """
    X, Y, mu = c.half_length, c.half_width, c.friction
    # corners in the order of Contact.corners(): (X, Y), (-X, Y), (-X, -Y), (X, -Y)
    if X == 0.0 and Y == 0.0:
        offsets = np.zeros((1, 2))
    elif X == 0.0:
        offsets = np.array([[0.0, Y], [0.0, -Y]])
    elif Y == 0.0:
        offsets = np.array([[X, 0.0], [-X, 0.0]])
    else:
        offsets = _CORNERS * (X, Y)
    if c.mode is ContactMode.SLIDING:
        s = c.sliding_direction_local
        assert s is not None
        tang = -mu * s[None, :]
    elif mu == 0.0:
        tang = np.zeros((1, 2))
    else:
        tang = mu * _EDGES
    R = c.rotation
    points = c.position + offsets @ R[:, :2].T
    forces = tang @ R[:, :2].T + R[:, 2]
    k, e = len(points), len(forces)
    return np.repeat(points, e, axis=0), np.tile(forces, (k, 1))


def _all_generators(
    contacts: Sequence[Contact],
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[int]]:
    """Return the generators' points and forces (N, 3) and each contact's count.

    Rectangular contacts with friction that are not sliding (16 generators
    each, the common case) are computed in one batch; the others one by one.
    The order is the contacts' order.
    """
    regular = [
        i
        for i, c in enumerate(contacts)
        if c.mode is not ContactMode.SLIDING
        and c.half_length > 0.0
        and c.half_width > 0.0
        and c.friction > 0.0
    ]
    blocks: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    if regular:
        R = np.array([contacts[i].rotation[:, :2] for i in regular])  # (C, 3, 2)
        nz = np.array([contacts[i].rotation[:, 2] for i in regular])  # (C, 3)
        pos = np.array([contacts[i].position for i in regular])  # (C, 3)
        size = np.array([(contacts[i].half_length, contacts[i].half_width) for i in regular])
        mu = np.array([contacts[i].friction for i in regular])
        corners = pos[:, None, :] + (_CORNERS[None] * size[:, None, :]) @ R.transpose(0, 2, 1)
        forces = (_EDGES[None] * mu[:, None, None]) @ R.transpose(0, 2, 1) + nz[:, None, :]
        pts = np.repeat(corners, 4, axis=1)  # (C, 16, 3): corner-major
        frc = np.tile(forces, (1, 4, 1))
        for b, i in enumerate(regular):
            blocks[i] = (pts[b], frc[b])
    for i, c in enumerate(contacts):
        if i not in blocks:
            blocks[i] = _generators(c)
    order = [blocks[i] for i in range(len(contacts))]
    return (
        np.concatenate([p for p, _ in order]),
        np.concatenate([f for _, f in order]),
        [len(p) for p, _ in order],
    )


def build_equilibrium_lp(
    contacts: Sequence[Contact], mg: float, bounds: NDArray[np.float64] | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """Return (A, b, L): the CoM region is L({x >= 0 : A x = b}).

    x holds the generators' magnitudes (their normal force components, in
    units of m g) followed by slack variables for the normal-force and CoM
    bounds. The rows of A are the force balance (3), the balance of moments
    about the vertical axis through the origin (1), one row per contact
    whose normal force is prescribed, and one per active bound. The tilting
    moments give the CoM: m g c_x = -M_y, m g c_y = M_x, so L holds those
    moments of each generator. None if a prescribed normal force violates its
    own bounds (no equilibrium).
    """
    P, F, sizes = _all_generators(contacts)
    n_gen = len(F)
    extra: list[tuple[int, int, float, float]] = []  # (start, stop, slack sign, rhs)
    start = 0
    for c, size in zip(contacts, sizes, strict=True):
        stop = start + size
        if c.mode is not ContactMode.FIXED:
            fn = float(c.normal_force or 0.0)
            if fn < c.min_normal_force or (
                c.max_normal_force is not None and fn > c.max_normal_force
            ):
                return None
            extra.append((start, stop, 0.0, fn / mg))
        else:
            if c.min_normal_force > 0.0:
                extra.append((start, stop, -1.0, c.min_normal_force / mg))
            if c.max_normal_force is not None:
                extra.append((start, stop, 1.0, c.max_normal_force / mg))
        start = stop
    n_box = 0 if bounds is None else 4
    n_slack = sum(1 for e in extra if e[2] != 0.0) + n_box
    m_rows = 4 + len(extra) + n_box
    A = np.zeros((m_rows, n_gen + n_slack))
    b = np.zeros(m_rows)
    A[:3, :n_gen] = F.T
    Px, Py, Pz = P.T
    Fx, Fy, Fz = F.T
    A[3, :n_gen] = Px * Fy - Py * Fx  # yaw moment about the origin
    L = np.zeros((2, n_gen + n_slack))
    L[0, :n_gen] = Px * Fz - Pz * Fx  # -M_y
    L[1, :n_gen] = Py * Fz - Pz * Fy  # M_x
    b[2] = 1.0
    col = n_gen
    for i, (lo, hi, sign, rhs) in enumerate(extra):
        A[4 + i, lo:hi] = 1.0
        b[4 + i] = rhs
        if sign != 0.0:
            A[4 + i, col] = sign
            col += 1
    if bounds is not None:
        row = 4 + len(extra)
        for axis in (0, 1):
            for sign, rhs in ((1.0, bounds[axis, 1]), (-1.0, bounds[axis, 0])):
                A[row, :n_gen] = L[axis, :n_gen]
                A[row, col] = sign
                b[row] = rhs
                row += 1
                col += 1
    return A, b, L


def _project(
    A: NDArray[np.float64], b: NDArray[np.float64], L: NDArray[np.float64]
) -> Projection2D:
    """The parametric simplex; on numerical trouble, the slow iterative projection."""
    try:
        return project_standard_form(A, b, L)
    except RuntimeError:
        return project_by_support_lps(A, b, L)


def _exact(
    contacts: Sequence[Contact],
    mg: float,
    bounds: NDArray[np.float64] | None,
    closed_form: bool,
) -> tuple[NDArray[np.float64], list[str], bool]:
    if closed_form and _flat_feet_only(contacts, mg):
        corners = np.vstack([c.corners()[:, :2] for c in contacts])
        return polygon.convex_hull(corners), ["closed form: hull of the sole corners"], False
    lp = build_equilibrium_lp(contacts, mg, bounds)
    if lp is None:
        return np.zeros((0, 2)), ["a prescribed normal force is outside its bounds"], False
    res = _project(*lp)
    if res.status == "infeasible":
        return np.zeros((0, 2)), [], False
    if res.status == "ok":
        return res.vertices, [], False
    # unbounded: clip with a large box about the contacts
    centre = np.mean([c.position[:2] for c in contacts], axis=0)
    box = np.column_stack([centre - CLIP_HALF_SIZE, centre + CLIP_HALF_SIZE])
    lp = build_equilibrium_lp(contacts, mg, box)
    assert lp is not None
    ray = res.ray
    res = _project(*lp)
    note = (
        "the static-equilibrium CoM region is unbounded (direction "
        f"{np.round(ray, 3).tolist() if ray is not None else '?'}); clipped to "
        f"+-{CLIP_HALF_SIZE} m about the contacts' mean; give com_bounds to choose the box"
    )
    return res.vertices if res.status == "ok" else np.zeros((0, 2)), [note], True
