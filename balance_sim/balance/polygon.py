"""Convex polygons in the plane: hull, area, centroid, clipping, margins.

Small helpers for the CoM support area. A polygon is an (N, 2) array of
vertices in counter-clockwise order without repetition; N = 0 is the empty
set, N = 1 a point and N = 2 a segment.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Points = NDArray[np.float64]


def convex_hull(points: ArrayLike, tol: float = 1e-12) -> Points:
    """Return the convex hull of 2-D points, CCW, without collinear vertices.

    Andrew's monotone chain. Vertices closer than ``tol`` (m) to the line of
    their neighbours are dropped, so the result has only true corners.

    The points are snapped to a 1e-12 m grid first (points on one vertical
    line must sort by y, not by the rounding noise of their x), then sorted,
    deduplicated and chained.

    Args:
        points: (N, 2) points.
        tol: Distance below which a vertex counts as collinear, m.

    Returns:
        (K, 2) hull vertices, CCW, starting from the lowest-x (then lowest-y) one.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0:
        return np.zeros((0, 2))
    rows: list[list[float]] = np.round(pts, 12).tolist()
    # lexicographic (x, then y) and stable, as np.lexsort((y, x))
    rows.sort()
    # drop a point equal (within tol) to the one sorted before it
    kept = [rows[0]]
    prev = rows[0]
    for p in rows[1:]:
        if abs(p[0] - prev[0]) > tol or abs(p[1] - prev[1]) > tol:
            kept.append(p)
        prev = p
    if len(kept) <= 2:
        if len(kept) == 2 and math.hypot(kept[1][0] - kept[0][0], kept[1][1] - kept[0][1]) <= tol:
            return np.array(kept[:1])
        return np.array(kept)
    lower = _chain(kept, tol)
    upper = _chain(kept[::-1], tol)
    hull = lower[:-1] + upper[:-1]
    if len(hull) < 3:
        # all points collinear: keep the two extremes
        return np.array([kept[0], kept[-1]]) if len(hull) != 1 else np.array(hull)
    return np.array(hull)


def _chain(seq: list[list[float]], tol: float) -> list[list[float]]:
    """Return one monotone chain of the sorted points ``seq`` (left turns only)."""
    out: list[list[float]] = []
    for p in seq:
        px, py = p
        while len(out) >= 2:
            o, a = out[-2], out[-1]
            ox, oy = o
            cr = (a[0] - ox) * (py - oy) - (a[1] - oy) * (px - ox)
            span = max(abs(px - ox), abs(py - oy), 1e-300)
            if cr <= tol * span:
                out.pop()
            else:
                break
        out.append(p)
    return out


def _shoelace(rows: list[list[float]]) -> float:
    """Return twice the signed area of the polygon ``rows`` about its first vertex, m^2."""
    ox, oy = rows[0]
    total = 0.0
    xp, yp = 0.0, 0.0
    for x, y in rows[1:]:
        x -= ox
        y -= oy
        total += xp * y - x * yp
        xp, yp = x, y
    return total


def area(vertices: ArrayLike) -> float:
    """Return the area of a CCW polygon, m^2 (0 for fewer than 3 vertices)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) < 3:
        return 0.0
    return 0.5 * _shoelace(v.tolist())


def centroid(vertices: ArrayLike) -> Points:
    """Return the area centroid of a CCW polygon (the vertex mean if degenerate).

    The shoelace sums about the first vertex (accurate far from the origin),
    as Python floats: a stance's polygon has a handful of vertices.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) == 0:
        raise ValueError("the empty polygon has no centroid")
    if len(v) < 3:
        return v.mean(axis=0)
    rows = v.tolist()
    ox, oy = rows[0]
    twice = sx = sy = 0.0
    xp, yp = 0.0, 0.0
    for x, y in rows[1:]:
        x -= ox
        y -= oy
        cr = xp * y - x * yp
        twice += cr
        sx += (xp + x) * cr
        sy += (yp + y) * cr
        xp, yp = x, y
    if 0.5 * twice <= 1e-15:
        return v.mean(axis=0)
    return np.array([ox + sx / (3.0 * twice), oy + sy / (3.0 * twice)])


def halfplanes(vertices: ArrayLike) -> tuple[Points, Points]:
    """Return (A, b) with A x <= b the polygon's edges, rows of A unit normals.

    Needs at least 3 CCW vertices.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    e = np.roll(v, -1, axis=0) - v
    n = np.column_stack([e[:, 1], -e[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.einsum("ij,ij->i", n, v)


def contains(vertices: ArrayLike, xy: ArrayLike, tol: float = 1e-9) -> bool:
    """Tell whether the point ``xy`` lies in the polygon, up to ``tol`` (m)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    p = np.asarray(xy, dtype=float).reshape(2)
    if len(v) == 0:
        return False
    if len(v) == 1:
        return bool(np.linalg.norm(p - v[0]) <= tol)
    if len(v) == 2:
        return distance_to_segment(p, v[0], v[1]) <= tol
    A, b = halfplanes(v)
    return bool(np.all(A @ p - b <= tol))


def distance_to_segment(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> float:
    """Return the distance from point p to segment [a, b], m."""
    p, a, b = (np.asarray(u, dtype=float) for u in (p, a, b))
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / denom))
    return float(np.linalg.norm(p - (a + t * ab)))


def distance_to_boundary(vertices: ArrayLike, xy: ArrayLike) -> float:
    """Return the distance from a point to the polygon's boundary, m.

    The least distance to its edges [v_i, v_i+1], each as :func:`distance_to_segment`.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    p = np.asarray(xy, dtype=float)
    if len(v) == 1:
        return float(np.linalg.norm(p - v[0]))
    a, ab = v, np.roll(v, -1, axis=0) - v
    denom = np.einsum("ij,ij->i", ab, ab)
    along = np.einsum("ij,ij->i", p - a, ab)
    t = np.clip(np.divide(along, denom, out=np.zeros_like(along), where=denom > 0.0), 0.0, 1.0)
    return float(np.min(np.hypot(*(p - (a + t[:, None] * ab)).T)))


def signed_margin(vertices: ArrayLike, xy: ArrayLike) -> float:
    """Return the point's distance to the polygon's boundary, m: > 0 inside, < 0 outside.

    NaN for the empty polygon; a point or a segment has no inside.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) == 0:
        return math.nan
    d = distance_to_boundary(v, xy)
    return d if len(v) >= 3 and contains(v, xy, tol=0.0) else -d


def hausdorff(p: ArrayLike, q: ArrayLike) -> float:
    """Return the Hausdorff distance between two convex polygons, m.

    For convex sets it is attained at a vertex of one of them; the distance
    from a vertex to the other set is 0 inside it, else its distance to the
    other's boundary.
    """
    P = np.asarray(p, dtype=float).reshape(-1, 2)
    Q = np.asarray(q, dtype=float).reshape(-1, 2)
    if len(P) == 0 or len(Q) == 0:
        return 0.0 if len(P) == len(Q) else float("inf")

    def one_way(a: Points, b: Points) -> float:
        worst = 0.0
        for x in a:
            if not contains(b, x, tol=0.0):
                worst = max(worst, distance_to_boundary(b, x))
        return worst

    return max(one_way(P, Q), one_way(Q, P))


def clip_to_box(vertices: ArrayLike, bounds: ArrayLike) -> Points:
    """Intersect a CCW polygon with the box [[xmin, xmax], [ymin, ymax]].

    Sutherland-Hodgman against the four sides; returns the hull of the result
    (possibly empty).
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    (xmin, xmax), (ymin, ymax) = np.asarray(bounds, dtype=float).reshape(2, 2)
    if len(v) == 0:
        return v
    if len(v) < 3:
        inside = (v[:, 0] >= xmin) & (v[:, 0] <= xmax) & (v[:, 1] >= ymin) & (v[:, 1] <= ymax)
        if len(v) == 1:
            return v[inside]
        # segment: clip parametrically
        a, b = v
        t0, t1 = 0.0, 1.0
        d = b - a
        for k, lo, hi in ((0, xmin, xmax), (1, ymin, ymax)):
            if abs(d[k]) < 1e-300:
                if a[k] < lo or a[k] > hi:
                    return np.zeros((0, 2))
                continue
            ta, tb = (lo - a[k]) / d[k], (hi - a[k]) / d[k]
            t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
        if t0 > t1:
            return np.zeros((0, 2))
        return convex_hull(np.array([a + t0 * d, a + t1 * d]))
    poly = [tuple(p) for p in v]
    sides = [
        (np.array([-1.0, 0.0]), -xmin),
        (np.array([1.0, 0.0]), xmax),
        (np.array([0.0, -1.0]), -ymin),
        (np.array([0.0, 1.0]), ymax),
    ]
    for n, off in sides:
        out: list[tuple[float, float]] = []
        if not poly:
            break
        for i in range(len(poly)):
            p = np.array(poly[i])
            q = np.array(poly[(i + 1) % len(poly)])
            dp, dq = float(n @ p - off), float(n @ q - off)
            if dp <= 0.0:
                out.append(tuple(p))
            if (dp < 0.0 < dq) or (dq < 0.0 < dp):
                t = dp / (dp - dq)
                out.append(tuple(p + t * (q - p)))
        poly = out
    if not poly:
        return np.zeros((0, 2))
    return convex_hull(np.array(poly))


def chebyshev_center(vertices: ArrayLike) -> tuple[Points, float]:
    """Return the centre and radius of the largest circle inside a convex polygon.

    Solved as the LP max r s.t. a_i . x + r <= b_i over the unit-normal edges.
    The centres of largest circles can form a segment (a rectangle's do): then
    the middle of that segment is returned, so that the answer does not depend
    on the LP solver's choice. A polygon with fewer than 3 vertices returns its
    vertex mean and radius 0.

    Returns:
        (centre (2,), radius m).
    """
    from scipy.optimize import linprog

    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) == 0:
        raise ValueError("the empty polygon has no Chebyshev centre")
    if len(v) < 3 or area(v) <= 1e-15:
        return v.mean(axis=0), 0.0
    o = v.mean(axis=0)
    A, b = halfplanes(v - o)
    res = linprog(
        c=[0.0, 0.0, -1.0],
        A_ub=np.column_stack([A, np.ones(len(A))]),
        b_ub=b,
        bounds=[(None, None), (None, None), (0.0, None)],
        method="highs",
    )
    if res.status != 0:  # pragma: no cover - a convex polygon always has one
        return centroid(v), 0.0
    r = float(res.x[2])
    # the set of centres: the polygon with every edge moved in by r (less a hair)
    inner = v - o
    shrink = max(r - 1e-11 * max(1.0, r), 0.0)
    for a_i, b_i in zip(A, b, strict=True):
        inner = _clip_halfplane(inner, a_i, b_i - shrink)
    if len(inner) == 0:  # pragma: no cover - the LP's point is in it
        return np.asarray(res.x[:2]) + o, r
    # the middle of the (segment-like) set: halfway between its two farthest vertices
    gaps = np.linalg.norm(inner[:, None, :] - inner[None, :, :], axis=2)
    i, j = np.unravel_index(int(gaps.argmax()), gaps.shape)
    return 0.5 * (inner[i] + inner[j]) + o, r


def _clip_halfplane(poly: Points, a: Points, b: float) -> Points:
    """Return the part of the convex polygon ``poly`` with a . x <= b (Sutherland-Hodgman)."""
    out: list[Points] = []
    n = len(poly)
    for k in range(n):
        p, q = poly[k], poly[(k + 1) % n]
        dp, dq = float(a @ p - b), float(a @ q - b)
        if dp <= 0.0:
            out.append(p)
        if (dp < 0.0 < dq) or (dq < 0.0 < dp):
            out.append(p + dp / (dp - dq) * (q - p))
    return np.array(out).reshape(-1, 2)
