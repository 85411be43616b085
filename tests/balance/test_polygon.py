"""Convex polygons: hull, area and centroid against independent references."""

import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from balance_sim.balance import polygon

SOLE = np.array([[0.12, 0.069], [-0.12, 0.069], [-0.12, -0.069], [0.12, -0.069]])


def two_soles(yaw=0.0, dx=0.0):
    """The 8 sole corners of two feet 0.157 m apart, the right one yawed and moved."""
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    return np.vstack([SOLE + np.array([0.0, 0.0785]), SOLE @ R.T + np.array([dx, -0.0785])])


def fan_area_centroid(v):
    """Area and centroid by a fan of triangles from the vertex mean (a different formula)."""
    m = v.mean(axis=0)
    total, moment = 0.0, np.zeros(2)
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        t = 0.5 * ((a[0] - m[0]) * (b[1] - m[1]) - (a[1] - m[1]) * (b[0] - m[0]))
        total += t
        moment += t * (m + a + b) / 3.0
    return total, moment / total


def test_hull_of_random_points_matches_qhull():
    rng = np.random.default_rng(3)
    for _ in range(100):
        pts = rng.normal(size=(int(rng.integers(3, 30)), 2))
        hull = polygon.convex_hull(pts)
        ref = pts[ConvexHull(pts).vertices]  # qhull: CCW, another algorithm
        assert sorted(map(tuple, hull.round(12))) == sorted(map(tuple, ref.round(12)))
        assert polygon.area(hull) > 0  # counter-clockwise
        assert tuple(hull[0]) == min(map(tuple, hull))  # starts at the lowest x, then y


def test_hull_drops_duplicates_and_collinear_points():
    # two aligned soles: the inner corners lie on the outer edges
    hull = polygon.convex_hull(np.vstack([two_soles(), two_soles()[:3]]))
    np.testing.assert_array_equal(
        hull, [[-0.12, -0.1475], [0.12, -0.1475], [0.12, 0.1475], [-0.12, 0.1475]]
    )
    line = polygon.convex_hull([[0, 0], [1, 1], [0.5, 0.5], [2, 2]])
    np.testing.assert_array_equal(line, [[0, 0], [2, 2]])
    np.testing.assert_array_equal(polygon.convex_hull([[1, 2], [1, 2]]), [[1, 2]])
    assert polygon.convex_hull(np.zeros((0, 2))).shape == (0, 2)


def test_area_and_centroid_match_a_triangle_fan_on_random_convex_polygons():
    rng = np.random.default_rng(7)
    for _ in range(200):
        offset = rng.normal(size=2) * 5.0
        v = polygon.convex_hull(rng.normal(size=(int(rng.integers(3, 40)), 2)) * 0.3 + offset)
        a, c = fan_area_centroid(v)
        assert polygon.area(v) == pytest.approx(a, rel=1e-12)
        np.testing.assert_allclose(polygon.centroid(v), c, rtol=0, atol=1e-12)


def test_centroid_of_degenerate_polygons_is_the_vertex_mean():
    np.testing.assert_array_equal(polygon.centroid([[1.0, 2.0]]), [1.0, 2.0])
    np.testing.assert_array_equal(polygon.centroid([[0.0, 0.0], [2.0, 4.0]]), [1.0, 2.0])
    np.testing.assert_allclose(polygon.centroid([[0, 0], [1, 1], [2, 2 + 1e-17]]), [1, 1])
    with pytest.raises(ValueError, match="the empty polygon has no centroid"):
        polygon.centroid(np.zeros((0, 2)))


def test_distance_to_boundary_is_the_least_distance_to_an_edge():
    rng = np.random.default_rng(7)
    for _ in range(300):
        n = int(rng.integers(1, 40))
        v, p = rng.normal(size=(n, 2)), 2.0 * rng.normal(size=2)
        edges = [(v[i], v[(i + 1) % n]) for i in range(n)]
        expected = min(polygon.distance_to_segment(p, a, b) for a, b in edges)
        assert polygon.distance_to_boundary(v, p) == pytest.approx(expected, abs=1e-12)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert polygon.distance_to_boundary(square, [0.5, 0.2]) == pytest.approx(0.2, abs=1e-15)
    assert polygon.distance_to_boundary(square, [2.0, 2.0]) == pytest.approx(np.sqrt(2.0))
    # a repeated vertex (a zero-length edge) counts as a point
    assert polygon.distance_to_boundary(np.vstack([square, square[-1:]]), [0.5, 0.2]) == (
        pytest.approx(0.2, abs=1e-15)
    )
