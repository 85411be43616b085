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

Speed (``balance-sim bench``, fresh Contact objects at every call): two
feet and a hand take ~0.21 ms on the stance files and ~0.27-0.30 ms on
generic (moved) copies of them, 11-16 times less than pypoman's Bretl
projection on the same stances, which is also less accurate (its output
merges vertices closer than 1 cm: up to 6 mm off); two feet alone take
~0.04 ms (closed form). Of the 0.21 ms, ~0.15 ms is the turn (~25 pivots at
~5 us, all call overhead on tiny arrays), ~0.02 ms building the LP (the
contacts' local generators are cached per shape: only the pose is new) and
~0.02 ms the DAQP start. Nothing is cached per Contact object: a new object
with the same values costs the same.

The paper's method costs ~12 us per call in the controller's loop (~45 us
before): its feet checks and the hull of the sole corners depend only on the
feet's poses and sizes, which stay put during a run, so they are kept for
the last few sole geometries (keyed on the exact bytes of the feet's
positions and rotations) and each call only maps the kept hull vertices by
A + S_c x (:class:`polygon.ScaledHull`, which returns the very array the
hull of the mapped corners would be, bit for bit).
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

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
    _centroid: NDArray[np.float64] | None = field(
        default=None, init=False, repr=False, compare=False
    )

    def centroid(self) -> NDArray[np.float64]:
        """Return the area centroid, m (the vertex mean for a degenerate region).

        Computed on the first call and kept (a copy is returned).

        Raises:
            ValueError: if the region is empty.
        """
        c = self._centroid
        if c is None:
            c = polygon.centroid(self.vertices)
            object.__setattr__(self, "_centroid", c)
        return c.copy()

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


#: Sole geometry -> its checked floor height and sole-corner hull, most recent last.
_FEET_CACHE: OrderedDict[tuple[object, ...], tuple[float, polygon.ScaledHull]] = OrderedDict()
#: Stances whose feet the cache remembers (a run has one, or a few if a foot moves).
_FEET_CACHE_SIZE = 8


def _feet_key(feet: Sequence[Contact]) -> tuple[object, ...]:
    """Return what the feet's checks and corners depend on, exactly (array bytes)."""
    return tuple(
        (c.position.tobytes(), c.rotation.tobytes(), c.half_length, c.half_width) for c in feet
    )


def _paper_feet(feet: Sequence[Contact]) -> tuple[float, polygon.ScaledHull]:
    """Check the feet against the paper's assumptions; return floor height and corner hull.

    The result depends only on the feet's poses and sizes, so it is kept for
    the last few sole geometries (keyed on the exact bytes of position and
    rotation): in a run the feet stay put and only the hand's force changes.

    Raises:
        AssumptionError: a fixed contact is not a flat foot, or the feet are
            not at one height (never cached: raised again every call).
    """
    key = _feet_key(feet)
    hit = _FEET_CACHE.get(key)
    if hit is not None:
        _FEET_CACHE.move_to_end(key)
        return hit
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
    corners = np.vstack([c.corners()[:, :2] for c in feet])
    value = (h, polygon.ScaledHull(corners))
    _FEET_CACHE[key] = value
    if len(_FEET_CACHE) > _FEET_CACHE_SIZE:
        _FEET_CACHE.popitem(last=False)
    return value


def _paper(contacts: Sequence[Contact], mg: float) -> NDArray[np.float64]:
    feet = [c for c in contacts if c.mode is ContactMode.FIXED]
    if not feet:
        raise AssumptionError(
            "the paper's CSA needs at least one fixed contact (a foot on the floor) to "
            "carry the rest of the weight; this stance has none; use --method exact",
            field="contact",
        )
    h, hull = _paper_feet(feet)
    # A and S_c as Python floats: the same IEEE operations, in the same order, as
    # shift += f_z p_xy - (p_z - h) f_xy on arrays (so the same bits), faster
    shift_x = shift_y = 0.0
    fz_known = 0.0
    for c in contacts:
        if c.mode is ContactMode.FIXED:
            continue
        fx, fy, fz = known_force(c).tolist()
        px, py, pz = c.position.tolist()
        dz = pz - h
        shift_x += fz * px - dz * fx
        shift_y += fz * py - dz * fy
        fz_known += fz
    S = 1.0 - fz_known / mg
    if S < -1e-12:
        # the known forces lift more than the weight: the feet would have to pull
        return np.zeros((0, 2))
    return hull.image((shift_x / mg, shift_y / mg), max(S, 0.0))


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
_EDGES = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))
#: Corner signs in the order of Contact.corners(): (X, Y), (-X, Y), (-X, -Y), (X, -Y).
_CORNERS = _EDGES


@lru_cache(maxsize=256)
def _local_generators(
    half_length: float, half_width: float, mu: float, slide: tuple[float, float] | None
) -> NDArray[np.float64]:
    """Return a contact's generators in its own frame: (3, 2k) = [forces | torques].

    Column j < k is the unit-normal force of generator j, column k + j its
    torque about the contact point (corner offset x force), both in the
    contact frame. Fixed and prescribed contacts: a force on each edge of
    the square friction pyramid at each corner (the columns of
    :func:`corner_force_span`), corner-major; sliding contacts (``slide``,
    the unit sliding direction in the contact plane): the one
    kinetic-friction force e_z - mu s at each corner. Repeated corners (a
    line or point contact) and repeated edges (mu = 0) are dropped.

    These depend on the contact's shape and friction only, not on its pose,
    so they are cached: a fresh Contact object of the same size reuses them.
    """
    X, Y = half_length, half_width
    if X == 0.0 and Y == 0.0:
        offsets: list[tuple[float, float]] = [(0.0, 0.0)]
    elif X == 0.0:
        offsets = [(0.0, Y), (0.0, -Y)]
    elif Y == 0.0:
        offsets = [(X, 0.0), (-X, 0.0)]
    else:
        offsets = [(sx * X, sy * Y) for sx, sy in _CORNERS]
    if slide is not None:
        tang = [(-mu * slide[0], -mu * slide[1])]
    elif mu == 0.0:
        tang = [(0.0, 0.0)]
    else:
        tang = [(mu * ex, mu * ey) for ex, ey in _EDGES]
    k = len(offsets) * len(tang)
    out = np.zeros((3, 2 * k))
    j = 0
    for ox, oy in offsets:
        for fx, fy in tang:
            # force (fx, fy, 1); torque (ox, oy, 0) x (fx, fy, 1)
            out[:, j] = (fx, fy, 1.0)
            out[:, k + j] = (oy, -ox, ox * fy - oy * fx)
            j += 1
    out.flags.writeable = False
    return out


def _world_generators(
    contacts: Sequence[Contact],
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[int]]:
    """Return the generators' world forces F (3, N), torques about the origin M (3, N) and counts.

    Each contact's cached local generators are turned by one 3 x 3 product;
    the moments about the origin, p x f + R tau, are then formed for all
    columns at once. The order is the contacts' order.
    """
    blocks = []
    sizes = []
    for c in contacts:
        s = c.sliding_direction_local if c.mode is ContactMode.SLIDING else None
        g = _local_generators(
            c.half_length,
            c.half_width,
            c.friction,
            None if s is None else (float(s[0]), float(s[1])),
        )
        blocks.append(c.rotation @ g)
        sizes.append(g.shape[1] // 2)
    n = sum(sizes)
    F = np.empty((3, n))
    M = np.empty((3, n))
    P = np.empty((3, n))
    start = 0
    for c, w, k in zip(contacts, blocks, sizes, strict=True):
        stop = start + k
        F[:, start:stop] = w[:, :k]
        M[:, start:stop] = w[:, k:]
        P[:, start:stop] = c.position[:, None]
        start = stop
    # moments about the origin: torque about the point plus p x f
    M[0] += P[1] * F[2] - P[2] * F[1]
    M[1] += P[2] * F[0] - P[0] * F[2]
    M[2] += P[0] * F[1] - P[1] * F[0]
    return F, M, sizes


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
    F, M, sizes = _world_generators(contacts)
    n_gen = F.shape[1]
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
    A[:3, :n_gen] = F
    A[3, :n_gen] = M[2]  # yaw moment about the origin
    L = np.zeros((2, n_gen + n_slack))
    L[0, :n_gen] = -M[1]
    L[1, :n_gen] = M[0]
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


ComTarget = Literal["centroid", "chebyshev"]


def desired_com(
    contacts: Sequence[Contact],
    mass: float,
    gravity: float = 9.81,
    *,
    target: ComTarget = "centroid",
    com_bounds: ArrayLike | None = None,
) -> NDArray[np.float64] | None:
    """Return a desired CoM (x, y), m, from the CoM support area, or None if it is empty.

    ``centroid`` is the paper's choice: the centroid of its construction
    when the stance meets that construction's assumptions, else of the exact
    region. ``chebyshev`` is the centre of the largest disc inside the exact
    region (the follow-up paper's largest margin).

    Raises:
        InputError: an unknown target.
    """
    if target not in ("centroid", "chebyshev"):
        raise InputError(
            f"com_target must be 'centroid' or 'chebyshev'; got {target!r}", field="com_target"
        )
    if target == "centroid":
        try:
            area = support_area(contacts, mass, gravity, "paper", com_bounds)
        except AssumptionError:
            area = support_area(contacts, mass, gravity, "exact", com_bounds)
        return None if area.is_empty else area.centroid()
    area = support_area(contacts, mass, gravity, "exact", com_bounds)
    return None if area.is_empty else area.chebyshev_center()
