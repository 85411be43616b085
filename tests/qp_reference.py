"""An independent centroidal QP for the tests, in the paper's variables (on pytest's pythonpath).

The variables are y = (c_x, c_y, W_1, ..., W_n): the CoM and one world wrench
per contact, torque about the contact point. The rows are Newton-Euler about
the origin, the world-frame cone rows (``contact_inequalities_world``), the
modes' equalities written on the world wrench, and the CoM box. It shares
nothing with the package's reduced variables, frames or kernels, so an
answer of the package that matches it is checked, not copied.
"""

from __future__ import annotations

import math

import numpy as np
import qpsolvers
from scipy.optimize import linprog

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.wrench_cone import contact_inequalities_world

MASS = 39.0
G = 9.81


def foot(name: str, y: float, x: float = 0.0, yaw: float = 0.0, mu: float = 0.5) -> Contact:
    """A 0.24 m x 0.13 m sole on the floor at (x, y), turned by ``yaw`` (rad)."""
    return Contact.from_normal(
        name, [x, y, 0.0], [0, 0, 1], [math.cos(yaw), math.sin(yaw), 0], 0.12, 0.065, mu
    )


def hand(mode: str = "prescribed", force: float = 60.0, s=(0, 1, 0), mu: float = 0.1) -> Contact:
    """The right palm on a wall at x = 0.45 m, 1 m up, pressing with ``force`` N."""
    kwargs: dict = {"mode": ContactMode(mode)}
    if mode != "fixed":
        kwargs["normal_force"] = force
    if mode == "sliding":
        kwargs["sliding_direction"] = np.asarray(s, dtype=float)
    return Contact.from_normal(
        "right_hand", [0.45, -0.2, 1.0], [-1, 0, 0], [0, 0, 1], 0.1, 0.05, mu, **kwargs
    )


FEET = [foot("right_foot", -0.1), foot("left_foot", 0.1)]


def _skew(p):
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def full_constraints(contacts, mass=MASS, gravity=G, com_bounds=None, scale=None):
    """Return (A_eq, b_eq, A_ub, b_ub) in y = (k x, k y, W_1, ..., W_n), k = ``scale`` or 1."""
    n = 2 + 6 * len(contacts)
    mg = mass * gravity
    unit = 1.0 if scale is None else scale
    A_eq, b_eq, A_ub, b_ub = [], [], [], []
    ne = np.zeros((6, n))
    ne[4, 0] = mg / unit  # moment y: sum M_y + m g x = 0
    ne[3, 1] = -mg / unit  # moment x: sum M_x - m g y = 0
    for i, c in enumerate(contacts):
        sl = slice(2 + 6 * i, 8 + 6 * i)
        T = np.eye(6)
        T[3:, :3] = _skew(c.position)
        ne[:, sl] = T
        R = c.rotation
        if c.mode is ContactMode.SLIDING:
            f = c.normal_force * (R[:, 2] - c.friction * c.sliding_direction)
            for axis in range(3):
                row = np.zeros(n)
                row[sl.start + axis] = 1.0
                A_eq.append(row)
                b_eq.append(f[axis])
            s = c.sliding_direction_local
            row = np.zeros(n)  # tau_z = mu (s_x tau_x + s_y tau_y), contact frame
            row[sl.start + 3 : sl.stop] = R[:, 2] - c.friction * (s[0] * R[:, 0] + s[1] * R[:, 1])
            A_eq.append(row)
            b_eq.append(0.0)
            for axis, half in ((0, c.half_width), (1, c.half_length)):
                for sign in (1.0, -1.0):
                    row = np.zeros(n)
                    row[sl.start + 3 : sl.stop] = sign * R[:, axis]
                    A_ub.append(row)
                    b_ub.append(half * c.normal_force)
            continue
        Gc, hc = contact_inequalities_world(c)
        for g_row, h_val in zip(Gc, hc, strict=True):
            row = np.zeros(n)
            row[sl] = g_row
            A_ub.append(row)
            b_ub.append(h_val)
        if c.mode is ContactMode.PRESCRIBED:
            row = np.zeros(n)
            row[sl.start : sl.start + 3] = c.normal
            A_eq.append(row)
            b_eq.append(c.normal_force)
    A_eq = [*ne, *A_eq]
    b_eq = [0.0, 0.0, mg, 0.0, 0.0, 0.0, *b_eq]
    if com_bounds is not None:
        for axis in range(2):
            row = np.zeros(n)
            row[axis] = 1.0
            A_ub.append(row)
            b_ub.append(unit * com_bounds[axis][1])
            A_ub.append(-row)
            b_ub.append(-unit * com_bounds[axis][0])
    return np.array(A_eq), np.array(b_eq), np.array(A_ub), np.array(b_ub)


def lp(contacts, objective_xy=(0.0, 0.0), com_bounds=None, mass=MASS):
    """Maximise objective_xy . (x, y) over the equilibrium set; return linprog's result."""
    A_eq, b_eq, A_ub, b_ub = full_constraints(contacts, mass=mass, com_bounds=com_bounds)
    cost = np.zeros(A_eq.shape[1])
    cost[:2] = -np.asarray(objective_xy, dtype=float)
    return linprog(
        cost,
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=[(-5.0, 5.0)] * 2 + [(None, None)] * (A_eq.shape[1] - 2),
        method="highs",
    )


def desired_wrenches(contacts, com_des, mass=MASS, gravity=G):
    """The cost's desired world wrench (force, torque about the point) of each contact.

    The specification of docs/centroidal-qp.md, written in the world frame:
    prescribed and sliding contacts their known force and zero torque; the
    fixed ones an equal force and an equal torque, such that all desired
    wrenches balance gravity at the desired CoM, with zero yaw torque.
    """
    mg = mass * gravity
    out, force_sum, moment_sum = {}, np.zeros(3), np.zeros(3)
    for c in contacts:
        if c.mode is ContactMode.FIXED:
            continue
        f = c.normal_force * c.rotation[:, 2]
        if c.mode is ContactMode.SLIDING:
            f = f - c.friction * c.normal_force * c.sliding_direction
        out[c.name] = np.concatenate([f, np.zeros(3)])
        force_sum += f
        moment_sum += np.cross(c.position, f)
    fixed = [c for c in contacts if c.mode is ContactMode.FIXED]
    if fixed:
        f = (np.array([0.0, 0.0, mg]) - force_sum) / len(fixed)
        need = mg * np.array([com_des[1], -com_des[0], 0.0]) - moment_sum
        need -= sum(np.cross(c.position, f) for c in fixed)
        tau = need / len(fixed)
        tau[2] = 0.0
        for c in fixed:
            out[c.name] = np.concatenate([f, tau])
    return out


def reference_qp(contacts, com_des, com_bounds=None, com_weight=1e4, mass=MASS, gravity=G):
    """Solve min w_c (m g)^2 |c - c_des|^2 + sum |W - W_des|^2; return (CoM (x, y), W by name).

    The CoM is a variable in units of m g (a moment, N m), for conditioning.
    """
    mg = mass * gravity
    A_eq, b_eq, A_ub, b_ub = full_constraints(contacts, mass, gravity, com_bounds, scale=mg)
    n = A_eq.shape[1]
    target = np.zeros(n)
    target[:2] = mg * np.asarray(com_des, dtype=float)
    weights = np.ones(n)
    weights[:2] = com_weight
    for i, c in enumerate(contacts):
        target[2 + 6 * i : 8 + 6 * i] = desired_wrenches(contacts, com_des, mass, gravity)[c.name]
    P = np.diag(2.0 * weights)
    q = -2.0 * weights * target
    y = None
    for solver in ("quadprog", "daqp"):  # quadprog gives up at some degenerate vertices
        y = qpsolvers.solve_qp(P, q, A_ub, b_ub, A_eq, b_eq, solver=solver)
        if y is not None:
            break
    else:
        return None
    return y[:2] / mg, {c.name: y[2 + 6 * i : 8 + 6 * i] for i, c in enumerate(contacts)}
