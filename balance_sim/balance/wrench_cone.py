"""The contact wrench cone of a rectangular contact (the paper's Sec. III-C).

For a rectangle of half sizes X (along contact x) and Y (along contact y) with
friction mu, the wrench w = (f_x, f_y, f_z, tau_x, tau_y, tau_z) in the contact
frame, torque about the rectangle's centre, is the resultant of four corner
forces in square friction pyramids if and only if (Caron, Pham, Nakamura, ICRA
2015, the paper's eqs. (boundaries), (tau-min), (tau-max)):

    |f_x| <= mu f_z,   |f_y| <= mu f_z,
    |tau_x| <= Y f_z,  |tau_y| <= X f_z,
    tau_min <= tau_z <= tau_max, with
    tau_min = -mu (X + Y) f_z + |Y f_x - mu tau_x| + |X f_y - mu tau_y|,
    tau_max =  mu (X + Y) f_z - |Y f_x + mu tau_x| - |X f_y + mu tau_y|.

Each absolute value expands into its two signs, which gives the 16 rows of
:func:`cone_rows_local` (``U w <= 0``). Normal-force bounds are separate rows
(:func:`normal_force_rows_local`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.contact import Contact

#: Number of rows of the closed-form wrench cone of a rectangular contact.
CONE_ROWS = 16


def cone_rows_local(half_length: float, half_width: float, friction: float) -> NDArray[np.float64]:
    """Return U (16 x 6) with U w <= 0 the wrench cone in the contact frame.

    Args:
        half_length: X, m.
        half_width: Y, m.
        friction: mu.

    Returns:
        The rows, in order: friction (4), CoP (4), tau_z lower bound (4),
        tau_z upper bound (4).
    """
    X, Y, mu = float(half_length), float(half_width), float(friction)
    rows = [
        # friction pyramid |f_x| <= mu f_z, |f_y| <= mu f_z
        [1.0, 0.0, -mu, 0.0, 0.0, 0.0],
        [-1.0, 0.0, -mu, 0.0, 0.0, 0.0],
        [0.0, 1.0, -mu, 0.0, 0.0, 0.0],
        [0.0, -1.0, -mu, 0.0, 0.0, 0.0],
        # centre of pressure |tau_x| <= Y f_z, |tau_y| <= X f_z
        [0.0, 0.0, -Y, 1.0, 0.0, 0.0],
        [0.0, 0.0, -Y, -1.0, 0.0, 0.0],
        [0.0, 0.0, -X, 0.0, 1.0, 0.0],
        [0.0, 0.0, -X, 0.0, -1.0, 0.0],
    ]
    c = -mu * (X + Y)
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            # tau_min - tau_z <= 0:
            # c f_z + s1 (Y f_x - mu tau_x) + s2 (X f_y - mu tau_y) - tau_z <= 0
            rows.append([s1 * Y, s2 * X, c, -s1 * mu, -s2 * mu, -1.0])
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            # tau_z - tau_max <= 0:
            # c f_z + s1 (Y f_x + mu tau_x) + s2 (X f_y + mu tau_y) + tau_z <= 0
            rows.append([s1 * Y, s2 * X, c, s1 * mu, s2 * mu, 1.0])
    return np.array(rows)


def normal_force_rows_local(
    min_normal_force: float, max_normal_force: float | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return (A, b) with A w <= b the normal-force bounds in the contact frame.

    ``-f_z <= -f_min`` always; ``f_z <= f_max`` when a maximum is given.
    """
    rows = [[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]]
    rhs = [-float(min_normal_force)]
    if max_normal_force is not None:
        rows.append([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
        rhs.append(float(max_normal_force))
    return np.array(rows), np.array(rhs)


def cone_rows_world(contact: Contact) -> NDArray[np.float64]:
    """Return U_w (16 x 6) with U_w W <= 0 for the world wrench W about the contact point."""
    return cone_rows_local(contact.half_length, contact.half_width, contact.friction) @ (
        contact.world_to_local()
    )


def contact_inequalities_world(
    contact: Contact,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return (G, h) with G W <= h: the cone and the normal-force bounds, world wrench.

    W is the contact's world wrench about its contact point.
    """
    U = cone_rows_local(contact.half_length, contact.half_width, contact.friction)
    A, b = normal_force_rows_local(contact.min_normal_force, contact.max_normal_force)
    G = np.vstack([U, A]) @ contact.world_to_local()
    h = np.concatenate([np.zeros(U.shape[0]), b])
    return G, h


def corner_force_span(half_length: float, half_width: float, friction: float) -> NDArray:
    """Return the 6 x 16 generators of the cone: corner forces on pyramid edges.

    Column k is the local wrench (about the centre) of a unit-normal force at
    one corner along one edge of its square friction pyramid, (±mu, ±mu, 1).
    Nonnegative combinations of the columns are exactly the wrench cone.
    """
    X, Y, mu = float(half_length), float(half_width), float(friction)
    cols = []
    for cx, cy in ((X, Y), (-X, Y), (-X, -Y), (X, -Y)):
        p = np.array([cx, cy, 0.0])
        for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
            f = np.array([sx * mu, sy * mu, 1.0])
            cols.append(np.concatenate([f, np.cross(p, f)]))
    return np.array(cols).T
