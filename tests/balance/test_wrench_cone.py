"""The closed-form wrench cone against its definition: corner forces in square pyramids."""

import numpy as np
import pytest
from scipy.optimize import linprog

from balance_sim.balance.contact import Contact
from balance_sim.balance.wrench_cone import (
    CONE_ROWS,
    cone_rows_local,
    cone_rows_world,
    contact_inequalities_world,
    corner_force_span,
)

SHAPES = [
    (0.12, 0.065, 0.5),  # HRP-4 sole
    (0.1, 0.05, 0.1),  # hand pad, low friction
    (0.03, 0.0, 0.7),  # a line contact
    (0.0, 0.0, 0.3),  # a point contact
]


def in_span(G: np.ndarray, w: np.ndarray) -> bool:
    """Whether w = G lam for some lam >= 0 (LP feasibility, HiGHS)."""
    res = linprog(
        np.zeros(G.shape[1]),
        A_eq=G,
        b_eq=w,
        bounds=[(0, None)] * G.shape[1],
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10},
    )
    return res.status == 0


def margin(U: np.ndarray, w: np.ndarray) -> float:
    """Largest row violation of U w <= 0, relative to |w|."""
    return float((U @ w).max() / np.linalg.norm(w))


@pytest.mark.parametrize(("X", "Y", "mu"), SHAPES)
def test_rows_accept_exactly_corner_force_wrenches(X, Y, mu):
    rng = np.random.default_rng(7)
    U = cone_rows_local(X, Y, mu)
    G = corner_force_span(X, Y, mu)
    assert U.shape == (CONE_ROWS, 6)
    assert G.shape == (6, 16)
    inside = outside = random_inside = 0
    for k in range(300):
        if k % 3 == 0:
            # a combination of a few generators: on or near a face of the cone
            lam = rng.exponential(size=16) * (rng.random(16) < 0.3)
            if lam.sum() == 0:
                continue
            w = G @ lam
            assert margin(U, w) <= 1e-12, w
            inside += 1
            # pushed out of the cone along a random direction
            w = w + 0.05 * np.linalg.norm(w) * rng.normal(size=6)
        else:
            # scaled to the cone's extent, so that both classes are common
            fz = rng.uniform(0.1, 10.0)
            u = rng.uniform(-1.3, 1.3, size=5)
            w = fz * np.array([mu * u[0], mu * u[1], 1.0, Y * u[2], X * u[3], mu * (X + Y) * u[4]])
            if k % 7 == 1:
                w = rng.normal(size=6)  # anything, including f_z < 0
        m = margin(U, w)
        if abs(m) < 1e-7:
            continue  # too close to the boundary to be decided robustly
        member = in_span(G, w)
        assert member == (m < 0), (w, m)
        inside += member
        outside += not member
        random_inside += member and k % 3 != 0
    # both classes well represented, so the test can fail either way
    assert inside >= 100
    assert outside > 50
    if X > 0 and Y > 0:  # a full-dimensional cone: random wrenches fall inside too
        assert random_inside > 10


def test_negative_normal_force_is_outside():
    U = cone_rows_local(0.12, 0.065, 0.5)
    assert (U @ np.array([0, 0, -1.0, 0, 0, 0])).max() > 0
    assert (U @ np.array([0, 0, 1.0, 0, 0, 0])).max() <= 0


def world_corner_wrench(c: Contact, lam: np.ndarray) -> np.ndarray:
    """World wrench about the contact point of corner forces lam (4 corners x 4 edges)."""
    R, mu = c.rotation, c.friction
    f_tot = np.zeros(3)
    tau = np.zeros(3)
    for i, q in enumerate(c.corners()):
        for j, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
            f = lam[4 * i + j] * (R @ np.array([sx * mu, sy * mu, 1.0]))
            f_tot += f
            tau += np.cross(q - c.position, f)
    return np.concatenate([f_tot, tau])


def test_rotation_to_world_is_consistent():
    rng = np.random.default_rng(3)
    c = Contact.from_normal(
        "hand",
        [0.45, -0.2, 1.0],
        [-1.0, 0.2, 0.1],
        [0.1, 0.0, 1.0],
        0.1,
        0.05,
        0.4,
        min_normal_force=5.0,
        max_normal_force=80.0,
    )
    Uw = cone_rows_world(c)
    G, h = contact_inequalities_world(c)
    U = cone_rows_local(c.half_length, c.half_width, c.friction)
    for _ in range(200):
        w_local = rng.normal(size=6) * [1, 1, 1, 0.1, 0.1, 0.1]
        W = c.local_to_world() @ w_local
        np.testing.assert_allclose(Uw @ W, U @ w_local, atol=1e-12)
        np.testing.assert_allclose(c.world_to_local() @ W, w_local, atol=1e-12)
    # world corner forces (built from corners() and the rotation) are inside
    for _ in range(50):
        lam = rng.exponential(size=16) * (rng.random(16) < 0.5)
        W = world_corner_wrench(c, lam)
        assert (Uw @ W).max() <= 1e-9 * np.linalg.norm(W)
    # the normal-force bounds act on the normal component, in newtons
    lam = np.zeros(16)
    lam[[0, 5, 10, 15]] = 10.0  # 40 N
    assert (G @ world_corner_wrench(c, lam) - h).max() <= 1e-9
    assert (G @ world_corner_wrench(c, lam * 2.5) - h).max() > 0  # 100 N > 80 N
    assert (G @ world_corner_wrench(c, lam * 0.1) - h).max() > 0  # 4 N < 5 N
