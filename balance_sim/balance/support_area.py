"""The CoM support area (CSA): where the CoM (x, y, world, m) may be for static equilibrium.

Two methods, both returning a :class:`SupportArea` (docs/csa.md derives
them and lists where they differ):

- ``paper`` (Samadi et al., Sec. II): with the fixed contacts flat feet on
  one floor at height h and every other contact's force known (a prescribed
  contact's normal force along its normal, a sliding one's plus kinetic
  friction, :meth:`Contact.sliding_force`), c in A + S_c conv(sole corners),
  A = sum (f^z p^xy - (p^z - h) f^xy) / (m g), S_c = 1 - sum f^z / (m g),
  over the known contacts, scaled about the world origin. Outside those
  assumptions it raises :class:`AssumptionError`.
- ``exact``: the projection onto the CoM plane of the static-equilibrium
  polytope, each wrench written as nonnegative corner forces on the edges of
  square friction pyramids (:mod:`balance_sim.balance.equilibrium_lp`), traced by the
  parametric simplex of :mod:`balance_sim.balance.projection`; the hull of
  the soles for flat feet alone (its closed form).

An unbounded region (internal forces) is clipped to the CoM box or to
+-CLIP_HALF_SIZE m about the contacts' mean (``clipped``); no equilibrium
gives an empty region (``is_empty``). :func:`desired_com` picks the CoM the
centroidal QP aims at.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_sim.balance import polygon
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.equilibrium_lp import build_equilibrium_lp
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


def _paper_feet(feet: Sequence[Contact]) -> tuple[float, NDArray[np.float64]]:
    """Check the feet against the paper's assumptions; return the floor height and sole hull.

    A function of the feet's names, poses and sizes (:func:`_sole_hull`),
    which stay put over a run while the hand's force changes.

    Raises:
        AssumptionError: a fixed contact is not a flat foot, or the feet are
            not at one height.
    """
    return _sole_hull(
        tuple(
            (c.name, c.position.tobytes(), c.rotation.tobytes(), c.half_length, c.half_width)
            for c in feet
        )
    )


@lru_cache(maxsize=8)
def _sole_hull(soles: tuple[tuple[str, bytes, bytes, float, float], ...]) -> tuple[float, NDArray]:
    """Return the floor height and the hull of the sole corners of (name, p, R, X, Y) feet."""
    feet = [
        (name, np.frombuffer(p), np.frombuffer(R).reshape(3, 3), X, Y) for name, p, R, X, Y in soles
    ]
    for name, _, R, _, _ in feet:
        if R[2, 2] < _FLAT_COS:
            raise AssumptionError(
                f"contact '{name}' is fixed but not a flat foot on the floor (normal "
                f"{np.round(R[:, 2], 4).tolist()}, not [0, 0, 1]): the paper's CSA needs "
                "every fixed contact to be a flat foot on one common floor height; use "
                "--method exact",
                field=f"{name}.normal",
            )
    first, h = feet[0][0], float(feet[0][1][2])
    for name, p, _, _, _ in feet[1:]:
        if abs(float(p[2]) - h) > _HEIGHT_TOL:
            raise AssumptionError(
                f"contact '{name}' is a flat foot at height {p[2]:.4f} m but '{first}' is at "
                f"{h:.4f} m: the paper's CSA needs every fixed contact on one common floor "
                "height; use --method exact",
                field=f"{name}.position",
            )
    corners = [
        (p + np.array([[X, Y, 0.0], [-X, Y, 0.0], [-X, -Y, 0.0], [X, -Y, 0.0]]) @ R.T)[:, :2]
        for _, p, R, X, Y in feet
    ]
    hull = polygon.convex_hull(np.vstack(corners))
    hull.flags.writeable = False
    return h, hull


def _paper(contacts: Sequence[Contact], mg: float) -> NDArray[np.float64]:
    feet = [c for c in contacts if c.mode is ContactMode.FIXED]
    if not feet:
        raise AssumptionError(
            "the paper's CSA needs at least one fixed contact (a foot on the floor) to "
            "carry the rest of the weight; this stance has none; use --method exact",
            field="contact",
        )
    h, hull = _paper_feet(feet)
    # A and S_c: the known forces' moments about the floor's origin and their share of the weight
    shift_x = shift_y = fz_known = 0.0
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
    if S < -1e-12:  # the known forces lift more than the weight (1e-12: their rounding)
        return np.zeros((0, 2))
    if S <= 0.0:  # the feet carry nothing: one CoM
        return np.array([[shift_x / mg, shift_y / mg]])
    # the hull of the scaled and shifted corners is the scaled and shifted hull (S > 0)
    out = S * hull
    out += (shift_x / mg, shift_y / mg)
    return out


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
