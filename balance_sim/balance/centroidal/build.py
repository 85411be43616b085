"""Build the centroidal QP of one tick from its contacts.

Each contact's local wrench is w_i = E_i z_i + e_i (:mod:`.modes`); with its
rotation R_i and point p_i, T_i = [[R_i, 0], [[p_i]x R_i, R_i]] maps it to
the world wrench about the origin. Static equilibrium with gamma = m g (c_x,
c_y):

    sum_i T_i (E_i z_i + e_i) - (0, 0, 0, gamma_y, -gamma_x, 0) = (0, 0, m g, 0, 0, 0).

The cost is w_c ||gamma - m g c_des||^2 + w_W sum_i ||w_i - w_i^des||^2:
prescribed and sliding contacts desire their known force and zero torque;
the fixed contacts share evenly the force and the horizontal moment that
static equilibrium at the desired CoM leaves to them, with zero yaw torque
(docs/centroidal-qp.md).

Every call builds the problem from the contacts it is given. What depends
only on the contacts' modes, sizes, frictions and force bounds and on the
settings (the rows C, the maps E, most of P) is a function of those values,
kept once computed (:func:`_layout`); the rest is one compiled pass over
the contacts' poses and forces (:func:`_assemble`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_sim.balance.centroidal.modes import (
    block,
    block_key,
    normal_force_violation,
    tick_parameters,
)
from balance_sim.balance.centroidal.problem import (
    Array,
    CentroidalProblem,
    CentroidalSettings,
    check_com_des,
    check_contacts,
)
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.jit import kernel


@dataclass(frozen=True)
class _Layout:
    """What the contacts' blocks and the settings fix in a problem (read-only arrays).

    Attributes:
        E: (6 N_c, n) the stacked local wrench maps (sliding rows zero).
        C: (n_in, n) the rows: the contacts' in order, then the CoM box.
        P: (n, n) the Hessian without the sliding rows' share.
        bounds: (4, n_in) l0, u0, l1, u1: the bounds are l0 + N l1, u0 + N u1.
        owner: (n_in,) the contact whose N scales each row (N_c for the box).
        slices: Each contact's slice of x.
        starts: (N_c + 1,) contact i's variables are starts[i]:starts[i + 1].
        fixed: Indices of the fixed contacts.
        contact_rows: Rows of the contacts (the box follows).
    """

    E: Array
    C: Array
    P: Array
    bounds: Array
    owner: NDArray[np.intp]
    slices: tuple[slice, ...]
    starts: NDArray[np.intp]
    fixed: NDArray[np.intp]
    contact_rows: int


@lru_cache(maxsize=32)
def _layout(keys: tuple[tuple[object, ...], ...], settings: CentroidalSettings) -> _Layout:
    blocks = [block(*key) for key in keys]  # type: ignore[arg-type]
    nc = len(blocks)
    n = sum(blk.size for blk in blocks) + 2  # the contacts' variables, then gamma
    rows = sum(blk.C.shape[0] for blk in blocks)
    box = settings.com_bounds
    n_in = rows + (0 if box is None else 2)
    E = np.zeros((6 * nc, n))
    C = np.zeros((n_in, n))
    bounds = np.zeros((4, n_in))
    owner = np.full(n_in, nc)
    slices = []
    start = row = 0
    for i, blk in enumerate(blocks):
        sl, r = slice(start, start + blk.size), slice(row, row + blk.C.shape[0])
        E[6 * i : 6 * i + 6, sl] = blk.E
        C[r, sl] = blk.C
        bounds[:, r] = blk.l0, blk.u0, blk.l1, blk.u1
        owner[r] = i
        slices.append(sl)
        start, row = sl.stop, r.stop
    if box is not None:  # rows on gamma: m g (x_min, y_min) <= gamma <= m g (x_max, y_max)
        C[row, n - 2] = C[row + 1, n - 1] = 1.0
        bounds[0, row:] = settings.weight * box[:, 0]
        bounds[1, row:] = settings.weight * box[:, 1]
    P = 2.0 * settings.wrench_weight * (E.T @ E)
    P[n - 2, n - 2] = P[n - 1, n - 1] = 2.0 * settings.com_weight
    starts = np.array([sl.start for sl in slices] + [n - 2], dtype=np.intp)
    fixed = np.array(
        [i for i, blk in enumerate(blocks) if blk.mode is ContactMode.FIXED], dtype=np.intp
    )
    for a in (E, C, P, bounds, owner, starts, fixed):
        a.flags.writeable = False
    return _Layout(E, C, P, bounds, owner, tuple(slices), starts, fixed, rows)


def build_problem(
    contacts: Sequence[Contact], com_des: ArrayLike, settings: CentroidalSettings
) -> CentroidalProblem:
    """Return the QP of these contacts and desired CoM (x, y), m.

    The problem's arrays are its own, except C, which the problems of one
    layout share (read-only).

    Raises:
        InputError: no contacts, duplicate names, a com_des that is not two
            finite numbers.
    """
    check_contacts(contacts)
    cx, cy = check_com_des(com_des)
    lay = _layout(tuple(block_key(c) for c in contacts), settings)
    n, n_in, nw = lay.P.shape[0], lay.C.shape[0], lay.E.shape[0]
    P, q, A, b = np.empty((n, n)), np.empty(n), np.empty((6, n)), np.empty(6)
    l, u, M, m = np.empty(n_in), np.empty(n_in), np.empty((nw, n)), np.empty(nw)  # noqa: E741
    rows: list[float] = []  # each contact's R (9), p (3), tick parameters (3)
    reasons = []
    for c in contacts:
        rows += c.rotation.ravel().tolist()
        rows += c.position.tolist()
        rows += tick_parameters(c)
        if c.mode is not ContactMode.FIXED:
            reason = normal_force_violation(c)
            if reason is not None:
                reasons.append(reason)
    _assemble(
        np.array(rows).reshape(len(contacts), 15),
        lay.E,
        lay.P,
        lay.bounds,
        lay.owner,
        lay.starts,
        lay.fixed,
        settings.weight,
        2.0 * settings.wrench_weight,
        cx,
        cy,
        P,
        q,
        A,
        b,
        l,
        u,
        M,
        m,
    )
    return CentroidalProblem(
        P=P,
        q=q,
        A=A,
        b=b,
        C=lay.C,
        l=l,
        u=u,
        contacts=tuple(contacts),
        slices=lay.slices,
        wrench_map=M,
        wrench_offset=m,
        contact_rows=lay.contact_rows,
        settings=settings,
        com_des=np.array((cx, cy)),
        infeasible_reason=reasons[0] if reasons else None,
    )


@kernel
def _assemble(
    poses: Array,
    E0: Array,
    P0: Array,
    bounds: Array,
    owner: NDArray[np.intp],
    starts: NDArray[np.intp],
    fixed: NDArray[np.intp],
    mg: float,
    ww2: float,
    cx: float,
    cy: float,
    P: Array,
    q: Array,
    A: Array,
    b: Array,
    l: Array,  # noqa: E741 (the QP's name)
    u: Array,
    M: Array,
    m: Array,
) -> None:
    """Write a problem's per-tick arrays P, q, A, b, l, u, M, m (see the module docstring).

    Row i of ``poses`` is contact i's rotation R_i (9, row-major), point p_i
    (3, m) and tick parameters (N, r_x, r_y)
    (:func:`~balance_sim.balance.centroidal.modes.tick_parameters`). Each
    column of its local map E_i, r added to the last row (r = 0 unless
    sliding), and its known wrench e_i = N (-r_x, -r_y, 1, 0, 0, 0) give the
    world wrench about p_i, (R_i f, R_i tau), into M and m, and about the
    origin, adding p_i x R_i f, into A and the known wrench k. Then b =
    (0, 0, m g, 0, 0, 0) - k; P = P0 plus 2 w_W r r^T on a sliding block;
    l = l0 + N l1, u = u0 + N u1; q = -2 w_c m g c_des on gamma and, on each
    fixed contact, -2 w_W times its desired local wrench (R_i^T f, R_i^T
    tau): the even share of the force and horizontal moment that balance
    gravity at the desired CoM with k, sum_i (p_i x f + tau) = (sum_i p_i)
    x f + n tau, tau_z = 0.
    """
    nc, n = poses.shape[0], P0.shape[0]
    P[:, :] = P0
    A[:, :] = 0.0
    M[:, :] = 0.0
    known = np.zeros(6)
    loc = np.empty(6)
    w = np.empty(6)
    for i in range(nc):
        px, py, pz = poses[i, 9], poses[i, 10], poses[i, 11]
        N, r0, r1 = poses[i, 12], poses[i, 13], poses[i, 14]
        s0, s1 = starts[i], starts[i + 1]
        if r0 != 0.0 or r1 != 0.0:  # a sliding block: tau_z = r . (tau_x, tau_y)
            P[s0, s0] += ww2 * r0 * r0
            P[s0, s0 + 1] += ww2 * r0 * r1
            P[s0 + 1, s0] += ww2 * r0 * r1
            P[s0 + 1, s0 + 1] += ww2 * r1 * r1
        for j in range(s0, s1 + 1):  # the block's columns, then (j = s1) its known wrench
            if j < s1:
                for a in range(6):
                    loc[a] = E0[6 * i + a, j]
                loc[5] += r0 if j == s0 else (r1 if j == s0 + 1 else 0.0)
            else:
                loc[0], loc[1], loc[2] = -r0 * N, -r1 * N, N
                loc[3] = loc[4] = loc[5] = 0.0
            for a in range(3):
                ra = 3 * a
                w[a] = poses[i, ra] * loc[0] + poses[i, ra + 1] * loc[1] + poses[i, ra + 2] * loc[2]
                w[3 + a] = (
                    poses[i, ra] * loc[3] + poses[i, ra + 1] * loc[4] + poses[i, ra + 2] * loc[5]
                )
            for a in range(6):
                if j < s1:
                    M[6 * i + a, j] = w[a]
                else:
                    m[6 * i + a] = w[a]
            w[3] += py * w[2] - pz * w[1]
            w[4] += pz * w[0] - px * w[2]
            w[5] += px * w[1] - py * w[0]
            for a in range(6):
                if j < s1:
                    A[a, j] = w[a]
                else:
                    known[a] += w[a]
    A[3, n - 1] = -1.0  # the moment rows read M_x = gamma_y, M_y = -gamma_x
    A[4, n - 2] = 1.0
    for a in range(6):
        b[a] = -known[a]
    b[2] += mg
    for r in range(l.shape[0]):
        N = poses[owner[r], 12] if owner[r] < nc else 0.0
        l[r] = bounds[0, r] + bounds[2, r] * N
        u[r] = bounds[1, r] + bounds[3, r] * N
    q[:] = 0.0
    q[n - 2] = -P0[n - 2, n - 2] * mg * cx
    q[n - 1] = -P0[n - 1, n - 1] * mg * cy
    nf = fixed.shape[0]
    if nf == 0:
        return
    sx = sy = sz = 0.0
    for k in range(nf):
        sx += poses[fixed[k], 9]
        sy += poses[fixed[k], 10]
        sz += poses[fixed[k], 11]
    fx, fy, fz = -known[0] / nf, -known[1] / nf, (mg - known[2]) / nf
    # (gamma_y, -gamma_x) at the desired CoM, less the known moment and (sum p) x f
    tx = (mg * cy - known[3] - (sy * fz - sz * fy)) / nf
    ty = (-mg * cx - known[4] - (sz * fx - sx * fz)) / nf
    for k in range(nf):
        i = fixed[k]
        s = starts[i]
        for c in range(3):  # R^T f and R^T tau: column c of R is poses[i, c::3]
            q[s + c] = -ww2 * (poses[i, c] * fx + poses[i, 3 + c] * fy + poses[i, 6 + c] * fz)
            q[s + 3 + c] = -ww2 * (poses[i, c] * tx + poses[i, 3 + c] * ty)
