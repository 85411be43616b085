"""The static equilibrium of a stance as a standard-form LP whose image is the exact CSA.

Each contact's wrench is a nonnegative combination of generators: a
unit-normal force on each edge of the square friction pyramid at each
corner (fixed and prescribed contacts; the columns of
:func:`~balance_sim.balance.wrench_cone.corner_force_span`), or the one
kinetic-friction force e_z - mu s at each corner (sliding contacts). With x
the generators' magnitudes (their normal force, in units of m g) and slacks
for the normal-force and CoM bounds, static equilibrium is A x = b, x >= 0,
and the CoM is L x: m g c_x = -M_y, m g c_y = M_x (the generators' tilting
moments about the origin). docs/csa.md derives it.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.contact import Contact, ContactMode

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
