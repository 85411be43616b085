"""The centroidal QP (the paper's Sec. III-D), for any number of contacts.

The problem. Find the horizontal CoM p_G = (x, y) (height z_G given) and one
wrench W_i = (f_i, tau_i) per contact (world frame, torque about the contact
point p_i) that satisfy static equilibrium

    sum_i f_i = m g e_z,
    sum_i (p_i x f_i + tau_i) = m g (p_G x e_z) = m g (y, -x, 0),

each contact's mode (:class:`~balance_sim.balance.contact.ContactMode`) and
wrench cone, and minimise

    w_c ||p_G - p_des||^2 + (w_W / (m g)^2) sum_i ||W_i - W_i^des||^2,

with the CoM weight dominant (``com_weight`` = 1e4 m^-2 against a unit
wrench weight): a desired CoM that is reachable is reached to a few
micrometres, and an unreachable one ends on the boundary of the region, at
the point nearest to it. The desired wrenches follow the paper's even split:
prescribed and sliding contacts their known force (normal force along the
normal, kinetic friction for sliding) and zero torque; the fixed contacts
share evenly the rest of the weight (the force that balances gravity and the
known forces, divided by their number) and the horizontal moment that static
equilibrium at the desired CoM then asks of them (as a torque at each contact
point, divided by their number); their desired yaw torque is zero. The
desired CoM and wrenches are then in equilibrium together (up to the yaw
moment), so the wrench term does not pull the CoM away from a reachable
desired CoM unless a cone binds (then the miss stays below 0.6 mm in the
shipped stances, measured at points 95 % of the way to the region's vertices;
the tests require 1 mm). Sharing the yaw moment too made proxsuite's warm
starts slower on the wiping loop (7 iterations instead of 2), so it is not.

Reduced variables. Every wrench is written in its contact frame, w_i =
E_i z_i + e_i, with z_i the part that the mode leaves free:

- fixed: z_i = w_i (6), rows: the 16-row cone U w_i <= 0 and
  f_min <= f_z <= f_max;
- prescribed: z_i = (f_x, f_y, tau_x, tau_y, tau_z) (5), f_z = normal_force
  substituted, rows: the cone with that f_z;
- sliding: z_i = (tau_x, tau_y) (2). The force is fixed, f = N (e_z - mu s)
  with s the unit sliding direction in the surface, and the yaw torque follows
  from the CoP. With corner normal forces n_j >= 0 at corners c_j (sum N),
  tau = sum_j c_j x n_j (e_z - mu s) gives tau_x = sum n_j c_jy,
  tau_y = -sum n_j c_jx and tau_z = -mu sum n_j (c_jx s_y - c_jy s_x); with
  CoP = sum n_j c_j / N = (-tau_y / N, tau_x / N) this is
  tau_z = mu (s_x tau_x + s_y tau_y). The CoP stays in the patch:
  |tau_x| <= Y N, |tau_y| <= X N (two double-sided rows).

The cone rows are constant in the contact frame, so they only change when a
contact's size or friction does. The CoM follows from the moment equations,
x = -M_y / (m g) and y = M_x / (m g) (M = the contacts' total moment about the
origin), so it is eliminated too and its cost becomes a quadratic in z. What
remains are 4 equalities (the 3 force rows and the yaw moment row) and the
cone rows. ``com_bounds`` adds two double-sided rows on that CoM map.

Per tick, :meth:`CentroidalQP.build` recomputes only the contacts whose
:class:`Contact` object is not the one of the previous tick (contacts are
frozen, so an unchanged object has unchanged data) and the sums; the proxsuite
object is kept and warm-started from the previous solution.

Active-set path. Between control ticks the set of binding inequality rows
rarely changes. :meth:`CentroidalQP.solve_contacts` therefore first solves
the KKT system of the previous tick's active set (one Cholesky solve of 6 +
|W| rows through the Schur complement, with the CoM and the moment equations
kept as KKT rows instead of the reduced problem's dense Hessian; see
:meth:`CentroidalQP._fast_solve`) and accepts it only with its certificate:
every inequality row holds (within 1e-9) and every active row's multiplier
has the sign of its bound, which are, with the solved stationarity and
equality rows, the KKT conditions of this convex QP, so the point is its
unique optimum. An active CoM-bound row holds that CoM coordinate at its
bound (its moment row becomes an equality there, and the bound's multiplier
must push outwards). Anything else (no active set yet, a changed active set,
a problem known infeasible) goes to proxsuite, the solver of record, whose
solution gives the next active set. The result says
which path answered (``solver``). The reduced problem (P, q, A, b) is only
formed when proxsuite, :meth:`CentroidalQP.build` or another solver needs it.
Measured on the benchmark loops (``balance-sim bench``, 2000 ticks): 100 %
(push-wall) and 99.5 % (wiping) of the ticks take the active-set path; on
the 300 N fault's recorded ticks, where the CoM sits on its reachable box,
99.6 % (43 % before the held CoM coordinates: 98 us against 21 us median). At a
degenerate vertex (more rows active than independent, e.g. an unreachable
desired CoM at a corner of a friction pyramid) an independent subset of the
active rows is used. The solve itself is one compiled call when numba is
installed (:mod:`balance_sim.balance.kkt_kernel`), numpy calls otherwise.

Determinism. proxsuite's last bits (~1e-11) depend on where its buffers sit
in memory (SIMD alignment), so its answer is never returned as it is: it is
polished, i.e. replaced by the certified KKT point of the active set it found
(rows whose dual exceeds 1e-9 of the largest dual of their group: cone rows
and CoM-bound rows apart, since a CoM bound's multiplier reaches 1e8 when an
unreachable desired CoM presses on it, where a weakly binding friction row's
is 0.02). At a degenerate vertex, where proxsuite's multipliers are one of
many and the subset taken from them may not certify, the active set of daqp
(a dual active-set solver in plain C, cold-started: a function of the data
only) is polished instead. Only when neither certifies is proxsuite's raw
answer returned (not seen in the shipped scenarios).

Infeasible problems. proxsuite answers an infeasible problem with a "closest"
point; that answer is never returned as valid. When proxsuite does not report
a solution whose residuals pass, an LP (scipy's HiGHS) decides whether the
constraints have a solution at all: if not the status is ``infeasible``,
otherwise the solver is retried from a cold start and, failing that, the
status is ``failed``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from functools import cached_property
from typing import Literal

import numpy as np
import proxsuite
from daqp import solve as _daqp_solve
from numpy.typing import ArrayLike, NDArray
from scipy.linalg.lapack import dposv as _dposv

from balance_sim.balance import kkt_kernel, turn_kernel
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.wrench import Wrench
from balance_sim.balance.wrench_cone import cone_rows_local, cone_rows_world
from balance_sim.exceptions import BalanceSimError, InputError

Array = NDArray[np.float64]

#: Stand-in for an infinite bound (proxsuite takes finite bounds).
_INF = 1e20
#: Default CoM weight, m^-2, against a wrench weight of 1 / (m g)^2 per unit.
#: It sets how far from the region an unreachable desired CoM's answer may
#: stay (micrometres) and how little a binding cone may pull a reachable one.
#: A larger weight conditions the QP worse: with 1e5, proxsuite, daqp and
#: quadprog failed on unreachable targets of some random stances.
DEFAULT_COM_WEIGHT = 1e4
#: Tolerance on the equality and inequality residuals of a solution, N or N m.
RESIDUAL_TOL = 1e-6
#: proxsuite's absolute accuracy, in the units of the rows (N, N m).
EPS_ABS = 1e-9
#: Tolerance of the active-set path's certificate (N, N m, and the same for
#: the multipliers): primal rows within it of their bounds, active multipliers
#: not below -it. Well under :data:`RESIDUAL_TOL`, and at proxsuite's accuracy.
_FAST_TOL = 1e-9
#: Tolerance on the rows the active-set path solves (Newton-Euler and the
#: active rows), N or N m: 100 times below :data:`RESIDUAL_TOL`. Rounding
#: leaves about 5e-10 there when the multipliers are large (1e6, an
#: unreachable desired CoM held by the CoM weight); a nearly singular system
#: leaves more, and falls back to proxsuite.
_FAST_ROW_TOL = 1e-8
#: An inequality dual of proxsuite's above this (relative to the largest) marks
#: its row active.
_ACTIVE_DUAL = 1e-9

#: Proximal parameters for a warm start. proxsuite restarts from its defaults
#: (rho 1e-6, mu_eq 1e-3, mu_in 1e-1), which suit a cold start; from the
#: previous tick's solution, small ones converge in 2 iterations instead of 5
#: on the push-wall stance (measured: 39 us against 57 us per solve).
_WARM_RHO = 1e-9
_WARM_MU_EQ = 1e-7
_WARM_MU_IN = 1e-6

ComTarget = Literal["centroid", "chebyshev"]


class SolverError(BalanceSimError):
    """The QP backend raised an error (re-raised so callers never see its types)."""


class QPStatus(StrEnum):
    """Outcome of a centroidal QP.

    Attributes:
        SOLVED: A solution whose residuals pass :data:`RESIDUAL_TOL`.
        INFEASIBLE: The constraints have no solution (checked by an LP): the
            stance has no static equilibrium with these modes and forces.
        FAILED: The constraints have a solution but the solver did not find
            one, even from a cold start.
    """

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


@dataclass(frozen=True)
class CentroidalResiduals:
    """Residuals of a solution, recomputed from the contacts in world frame.

    Attributes:
        newton_euler: Largest absolute Newton-Euler residual, N or N m.
        equality: Largest absolute residual of the mode equalities (prescribed
            normal force, sliding force and yaw torque), N or N m.
        inequality: Largest violation of an inequality (cone rows, normal-force
            bounds, sliding CoP, CoM bounds), >= 0, N, N m or m.
    """

    newton_euler: float
    equality: float
    inequality: float

    def ok(self, tol: float = RESIDUAL_TOL) -> bool:
        """Return whether every residual is within ``tol``."""
        return max(self.newton_euler, self.equality, self.inequality) <= tol


@dataclass
class CentroidalProblem:
    """The reduced QP: min 1/2 z^T P z + q^T z s.t. A z = b, l <= C z <= u.

    The object and its arrays are the QP's own buffers, overwritten by the
    next :meth:`CentroidalQP.build`; call :meth:`copy` to keep them. Bounds of
    +-1e20 stand for none.

    Attributes:
        P: Hessian, (n, n).
        q: Linear term, (n,).
        A: Equalities (force and yaw moment balance), (4, n).
        b: (4,).
        C: Inequality rows, (n_in, n).
        l: Lower bounds, (n_in,).
        u: Upper bounds, (n_in,).
        names: Contact names, in variable order.
        slices: Each contact's slice of z.
        wrench_maps: M_i (6, n_i): the world wrench about the contact point is
            M_i z_i + m_i.
        wrench_offsets: m_i (6,).
        com_map: (2, n): the CoM (x, y) is com_map z + com_offset.
        com_offset: (2,).
        com_des: Desired CoM (x, y), m.
        com_height: CoM z, m.
        infeasible_reason: Set when the problem is infeasible before any solve
            (e.g. a prescribed normal force outside its bounds).
    """

    P: Array
    q: Array
    A: Array
    b: Array
    C: Array
    l: Array  # noqa: E741 (proxsuite's name)
    u: Array
    names: tuple[str, ...]
    slices: tuple[slice, ...]
    wrench_maps: tuple[Array, ...]
    wrench_offsets: tuple[Array, ...]
    com_map: Array
    com_offset: Array
    com_des: Array
    com_height: float
    infeasible_reason: str | None = None
    wrench_map_all: Array | None = None
    wrench_offset_all: Array | None = None

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.P.shape[0])

    def copy(self) -> CentroidalProblem:
        """Return a copy that later builds do not overwrite."""
        return CentroidalProblem(
            P=self.P.copy(),
            q=self.q.copy(),
            A=self.A.copy(),
            b=self.b.copy(),
            C=self.C.copy(),
            l=self.l.copy(),
            u=self.u.copy(),
            names=self.names,
            slices=self.slices,
            wrench_maps=tuple(m.copy() for m in self.wrench_maps),
            wrench_offsets=tuple(m.copy() for m in self.wrench_offsets),
            com_map=self.com_map.copy(),
            com_offset=self.com_offset.copy(),
            com_des=self.com_des.copy(),
            com_height=self.com_height,
            infeasible_reason=self.infeasible_reason,
            wrench_map_all=None if self.wrench_map_all is None else self.wrench_map_all.copy(),
            wrench_offset_all=None
            if self.wrench_offset_all is None
            else self.wrench_offset_all.copy(),
        )

    def one_sided(self) -> tuple[Array, Array]:
        """Return (G, h) with G z <= h equivalent to l <= C z <= u (finite bounds only)."""
        upper = self.u < _INF / 2
        lower = self.l > -_INF / 2
        G = np.vstack([self.C[upper], -self.C[lower]])
        h = np.concatenate([self.u[upper], -self.l[lower]])
        return G, h

    def objective(self, z: ArrayLike) -> float:
        """Return 1/2 z^T P z + q^T z."""
        zz = np.asarray(z, dtype=float)
        return float(0.5 * zz @ self.P @ zz + self.q @ zz)

    def constraint_violation(self, z: ArrayLike) -> tuple[float, float]:
        """Return (max |A z - b|, max violation of l <= C z <= u) of a point z."""
        zz = np.asarray(z, dtype=float)
        eq = float(np.max(np.abs(self.A @ zz - self.b))) if self.A.size else 0.0
        if self.C.shape[0]:
            cz = self.C @ zz
            ineq = float(max(0.0, np.max(cz - self.u), np.max(self.l - cz)))
        else:
            ineq = 0.0
        return eq, ineq

    def com(self, z: ArrayLike) -> Array:
        """Return the CoM (x, y, z) of a point z, m."""
        xy = self.com_map @ np.asarray(z, dtype=float) + self.com_offset
        return np.array([xy[0], xy[1], self.com_height])

    def wrenches(self, z: ArrayLike) -> dict[str, Wrench]:
        """Return each contact's world wrench about its contact point for a point z."""
        zz = np.asarray(z, dtype=float)
        if self.wrench_map_all is not None and self.wrench_offset_all is not None:
            W = (self.wrench_map_all @ zz + self.wrench_offset_all).reshape(-1, 6)
            return {name: Wrench(W[i, :3], W[i, 3:]) for i, name in enumerate(self.names)}
        out = {}
        for name, sl, M, m in zip(
            self.names, self.slices, self.wrench_maps, self.wrench_offsets, strict=True
        ):
            w = M @ zz[sl] + m
            out[name] = Wrench(w[:3].copy(), w[3:].copy())
        return out


def contact_residuals(
    contacts: Sequence[Contact],
    wrenches: dict[str, Wrench],
    com: ArrayLike,
    mass: float,
    gravity: float = 9.81,
    com_bounds: ArrayLike | None = None,
) -> CentroidalResiduals:
    """Return the residuals of a CoM and wrenches, from the contacts alone.

    This does not use the QP's reduced maps: it checks the world wrenches
    against Newton-Euler, the world-frame cone rows
    (:func:`~balance_sim.balance.wrench_cone.cone_rows_world`) and the modes.

    Args:
        contacts: The contacts.
        wrenches: World wrench about each contact point, by name.
        com: CoM (x, y, z), m.
        mass: kg.
        gravity: m/s^2.
        com_bounds: Optional [[xmin, xmax], [ymin, ymax]], m.
    """
    mg = mass * gravity
    c = np.asarray(com, dtype=float)
    total = np.zeros(6)
    eq = 0.0
    ineq = 0.0
    for contact in contacts:
        w = wrenches[contact.name]
        f, tau = np.asarray(w.force), np.asarray(w.torque)
        total[:3] += f
        total[3:] += np.cross(contact.position, f) + tau
        W = np.concatenate([f, tau])
        R = contact.rotation
        f_loc, t_loc = R.T @ f, R.T @ tau
        if contact.mode is ContactMode.SLIDING:
            N = float(contact.normal_force or 0.0)
            sliding = contact.sliding_force()
            assert sliding is not None
            s = contact.sliding_direction_local
            assert s is not None
            eq = max(eq, float(np.max(np.abs(f - sliding))))
            eq = max(eq, abs(t_loc[2] - contact.friction * (s[0] * t_loc[0] + s[1] * t_loc[1])))
            ineq = max(
                ineq,
                abs(t_loc[0]) - contact.half_width * N,
                abs(t_loc[1]) - contact.half_length * N,
            )
            continue
        ineq = max(ineq, float(np.max(cone_rows_world(contact) @ W)))
        if contact.mode is ContactMode.PRESCRIBED:
            eq = max(eq, abs(f_loc[2] - float(contact.normal_force or 0.0)))
        ineq = max(ineq, contact.min_normal_force - f_loc[2])
        if contact.max_normal_force is not None:
            ineq = max(ineq, f_loc[2] - contact.max_normal_force)
    target = np.array([0.0, 0.0, mg, mg * c[1], -mg * c[0], 0.0])
    ne = float(np.max(np.abs(total - target)))
    if com_bounds is not None:
        bx = np.asarray(com_bounds, dtype=float)
        ineq = max(ineq, bx[0, 0] - c[0], c[0] - bx[0, 1], bx[1, 0] - c[1], c[1] - bx[1, 1])
    return CentroidalResiduals(newton_euler=ne, equality=eq, inequality=max(0.0, ineq))


@dataclass(frozen=True)
class CentroidalResult:
    """A solution of the centroidal QP, or the reason there is none.

    Attributes:
        status: See :class:`QPStatus`; only ``solved`` carries a solution.
        com: CoM (x, y, z), m; NaN unless solved.
        wrenches: World wrench about each contact point, by name (N, N m);
            empty unless solved.
        com_des: The desired CoM (x, y), m, NaN when none could be found.
        build_time_us: Time spent building the QP, us.
        solve_time_us: Time spent solving it (and deciding its status), us.
        iterations: proxsuite's iterations (0 when no solve ran; 1 for the
            active-set path's one KKT solve).
        contacts: The contacts the QP was built for.
        mass: kg.
        gravity: m/s^2.
        com_bounds: The CoM box, or None.
        message: Why the status is not ``solved`` (empty otherwise).
        solver: Which path answered: ``"active-set"`` (the previous tick's
            active set, certified by its KKT conditions) or ``"proxsuite"``
            (the solver of record; also for every status but ``solved``).
    """

    status: QPStatus
    com: Array
    wrenches: dict[str, Wrench]
    com_des: Array
    build_time_us: float
    solve_time_us: float
    iterations: int
    contacts: tuple[Contact, ...]
    mass: float
    gravity: float
    com_bounds: Array | None = None
    message: str = ""
    solver: str = "proxsuite"
    _z: Array | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """True when the status is ``solved``."""
        return self.status is QPStatus.SOLVED

    @property
    def total_time_us(self) -> float:
        """Build plus solve time, us."""
        return self.build_time_us + self.solve_time_us

    @cached_property
    def residuals(self) -> CentroidalResiduals:
        """Residuals recomputed from the contacts (NaN when not solved)."""
        if not self.ok:
            return CentroidalResiduals(math.nan, math.nan, math.nan)
        return contact_residuals(
            self.contacts, self.wrenches, self.com, self.mass, self.gravity, self.com_bounds
        )

    def check(self, tol: float = RESIDUAL_TOL) -> None:
        """Raise unless the result is solved and its residuals are within ``tol``.

        Raises:
            InfeasibleError-like :class:`SolverError` naming the failing residual.
        """
        if not self.ok:
            raise SolverError(f"centroidal QP {self.status.value}: {self.message}")
        r = self.residuals
        if not r.ok(tol):
            raise SolverError(
                f"centroidal QP solution fails its own check (tolerance {tol:g}): "
                f"Newton-Euler {r.newton_euler:.3g}, equalities {r.equality:.3g}, "
                f"inequalities {r.inequality:.3g}"
            )

    def as_dict(self) -> dict[str, object]:
        """Return the JSON form: status, com, wrenches, solve_time_us."""
        return {
            "status": self.status.value,
            "com": [float(v) for v in self.com] if self.ok else [],
            "wrenches": {
                name: {"force": w.force.tolist(), "torque": w.torque.tolist()}
                for name, w in self.wrenches.items()
            },
            "solve_time_us": self.total_time_us,
        }


@dataclass
class _Slot:
    """Cached per-contact data of the current structure."""

    contact: Contact | None
    index: int
    start: int
    size: int
    row: int
    n_rows: int
    M: Array  # (6, n_i) world wrench about p from z_i
    m: Array  # (6,) world wrench about p, constant part
    fz_col: Array | None = None  # prescribed: -U[:, 2], the cone's bound per newton
    u_rows: Array | None = None  # view of the upper bounds of its rows
    cols: list[list[float]] | None = None  # the columns of its rotation (x, y, z)
    # prescribed and sliding: where in the workspace its per-tick numbers go
    # (see _update_known), and the last ones (sliding: the bounds and the force,
    # prescribed: J's moments of the force columns and the force)
    scatter: NDArray[np.intp] | None = None
    scatter_tail: NDArray[np.intp] | None = None
    s_last: list[float] | None = None  # sliding: the direction its M was written for


def _flat_index(ws: Array, view: Array) -> NDArray[np.intp]:
    """Return the indices in ``ws`` (1-D) of a view's elements, in C order."""
    base = ws.__array_interface__["data"][0]
    start = (view.__array_interface__["data"][0] - base) // ws.itemsize
    idx = np.full(view.shape, start, dtype=np.intp)
    for axis, stride in enumerate(view.strides):
        shape = [1] * view.ndim
        shape[axis] = view.shape[axis]
        idx += (np.arange(view.shape[axis]) * (stride // ws.itemsize)).reshape(shape)
    out = idx.ravel()
    assert np.shares_memory(ws, view) and np.array_equal(ws[out], view.ravel())
    return out


def _same_geometry(old: Contact | None, new: Contact) -> bool:
    """Return whether the rows of the cone (size and friction) are unchanged."""
    return (
        old is not None
        and old.half_length == new.half_length
        and old.half_width == new.half_width
        and old.friction == new.friction
    )


def _same_rotation(old: Contact | None, new: Contact) -> bool:
    """Return whether the contact frame is unchanged (the same array, or equal)."""
    if old is None:
        return False
    if old.rotation is new.rotation:
        return True
    return bool(old.rotation.tolist() == new.rotation.tolist())


def _same_matrices(old: Contact | None, new: Contact, same_rotation: bool) -> bool:
    """Return whether the QP's matrices are unchanged (only the normal force may differ)."""
    if not (same_rotation and _same_geometry(old, new)):
        return False
    assert old is not None
    if old.position is not new.position and old.position.tolist() != new.position.tolist():
        return False
    if new.mode is ContactMode.SLIDING:
        a, b = old.sliding_direction_local, new.sliding_direction_local
        return a is not None and b is not None and a.tolist() == b.tolist()
    return True


_FIXED = ContactMode.FIXED
_PRESCRIBED = ContactMode.PRESCRIBED
_SLIDING = ContactMode.SLIDING
_SIZES = {ContactMode.FIXED: 6, ContactMode.PRESCRIBED: 5, ContactMode.SLIDING: 2}
_ROWS = {ContactMode.FIXED: 17, ContactMode.PRESCRIBED: 16, ContactMode.SLIDING: 2}


class CentroidalQP:
    """The centroidal QP, kept alive across control ticks.

    Typical use, once per tick::

        qp = CentroidalQP(mass=39.0, com_height=0.78)
        result = qp.solve_contacts(contacts, com_des=(0.05, 0.0))
        if result.ok: ...  # result.com, result.wrenches["right_foot"].force

    :meth:`build` and :meth:`solve` are separate, so the QP of a tick can be
    inspected (:class:`CentroidalProblem`) or handed to another solver. Pass
    the same :class:`Contact` object for a contact that has not changed since
    the previous tick: it is then skipped. When only normal forces changed,
    proxsuite gets new vectors only (its matrices are not resent).

    Costs measured here (``balance-sim bench --core``, 2 shared cores): a
    tick on the active-set path about 12-13 us with the compiled kernel
    (build about 5, solve about 5, the result objects the rest; about 25-30
    us with numpy calls only; 14-15 us on the closed loops' recorded ticks,
    where the hand's frame turns every tick), a warm proxsuite tick about
    65-70 us, of which proxsuite about 35-40 us; a change of the contacts'
    names or modes reallocates the QP and solves cold (about 0.5 ms); an infeasible tick, a
    cold solve and an LP, about 2 ms.

    Args:
        mass: Robot mass, kg (> 0).
        gravity: m/s^2 (> 0).
        com_height: CoM z used for the result, m (statics does not depend on it).
        com_bounds: Optional reachable box [[xmin, xmax], [ymin, ymax]], m.
        com_weight: CoM weight, m^-2 (see :data:`DEFAULT_COM_WEIGHT`).
        wrench_weight: Wrench weight, in units of 1 / (m g)^2.
        eps_abs: proxsuite's absolute accuracy (N, N m).
        active_set: Try the previous tick's active set before proxsuite (see
            the module docstring); False sends every tick to proxsuite.
        compiled: Run the active-set path's linear algebra as one numba-compiled
            call (:mod:`balance_sim.balance.kkt_kernel`) when numba is
            installed; False (or no numba) uses numpy calls, same results.
    """

    def __init__(
        self,
        mass: float,
        *,
        gravity: float = 9.81,
        com_height: float = 0.78,
        com_bounds: ArrayLike | None = None,
        com_weight: float = DEFAULT_COM_WEIGHT,
        wrench_weight: float = 1.0,
        eps_abs: float = EPS_ABS,
        active_set: bool = True,
        compiled: bool = True,
    ):
        for label, value in (
            ("mass", mass),
            ("gravity", gravity),
            ("com_weight", com_weight),
            ("wrench_weight", wrench_weight),
            ("eps_abs", eps_abs),
        ):
            if not math.isfinite(float(value)) or float(value) <= 0.0:
                raise InputError(f"{label} must be a finite number > 0; got {value}", field=label)
        if not math.isfinite(float(com_height)):
            raise InputError(f"com_height must be finite; got {com_height}", field="com_height")
        self.mass = float(mass)
        self.gravity = float(gravity)
        self.com_height = float(com_height)
        self.com_bounds = _check_bounds(com_bounds)
        self.com_weight = float(com_weight)
        self.wrench_weight = float(wrench_weight)
        self.eps_abs = float(eps_abs)
        self.active_set = bool(active_set)
        self.compiled = bool(compiled)
        # The one-off costs of the solve path, paid here and not at a control
        # tick: the compiled kernel of the active-set path and the LP's import
        # (see :func:`warm_up`).
        self._kernel: Callable[..., float] | None = warm_up(compiled=self.compiled)
        # Hessian of gamma = m g (x, y) (the CoM moment, N m) in the KKT form of
        # the active-set path: w_c (m g)^2 ||c - c_des||^2 = w_c ||gamma - m g c_des||^2
        self._hg = 2.0 * self.com_weight
        self._h_inv = 1.0 / self._hg
        self._act: tuple[NDArray[np.intp], list[float], list[int]] | None = None
        # the CoM coordinates held at a bound by the active set: (x, y) as +1
        # (upper), -1 (lower) or 0 (free), and the bounds they sit on, m
        self._com_act: tuple[int, int, float, float] = (0, 0, 0.0, 0.0)
        self._kkt: Array | None = None
        # the active-set result's fields that do not change between ticks
        self._fast_fields: dict[str, object] = {
            "status": QPStatus.SOLVED,
            "iterations": 1,
            "mass": self.mass,
            "gravity": self.gravity,
            "com_bounds": self.com_bounds,
            "message": "",
            "solver": "active-set",
        }
        self._ghd_stale = True
        self._mg = self.mass * self.gravity
        self._hm = self._hg * self._mg  # gamma's Hessian times m g
        self._s_hm = 1.0 / self._hm
        # the CoM box widened by the certificate's tolerance, as floats (the box
        # is fixed at construction)
        bx = self.com_bounds
        self._box_tol: tuple[float, float, float, float] | None = (
            None
            if bx is None
            else (
                float(bx[0, 0]) - _FAST_TOL,
                float(bx[0, 1]) + _FAST_TOL,
                float(bx[1, 0]) - _FAST_TOL,
                float(bx[1, 1]) + _FAST_TOL,
            )
        )
        # The cost is scaled by (m g)^2 so that the wrench term is w_W ||dW||^2:
        # w_c (m g)^2 ||dc||^2 + w_W ||dW||^2.
        self._wc2 = 2.0 * self.com_weight * self._mg**2
        self._ww2 = 2.0 * self.wrench_weight
        self._slots: list[_Slot] = []
        self._qp: proxsuite.proxqp.dense.QP | None = None
        self._initialised = False
        self._warm = False
        self._dirty_H = self._dirty_A = self._dirty_C = True

    # ----------------------------------------------------------------- build
    def _allocate(self, contacts: Sequence[Contact]) -> None:
        if not contacts:
            raise InputError("the centroidal QP needs at least one contact", field="contact")
        names = [c.name for c in contacts]
        if len(set(names)) != len(names):
            dup = sorted({x for x in names if names.count(x) > 1})
            raise InputError(
                f"duplicate contact names: {', '.join(dup)}; names must be unique",
                field="contact",
            )
        slots: list[_Slot] = []
        start = 0
        row = 0
        n = sum(_SIZES[c.mode] for c in contacts)
        n_in = sum(_ROWS[c.mode] for c in contacts) + (2 if self.com_bounds is not None else 0)
        # every contact's world wrench about its point, stacked: W = M_all z + m_all.
        # For the active-set path, the rows below M_all are the inequality rows
        # as slacks (C z - l; u - C z) >= 0 and those below m_all their offsets,
        # so that one product gives the wrenches and the slacks.
        nw = 6 * len(contacts)
        self._nw = nw
        n_mc = nw + 2 * n_in
        # The active-set path's arrays are views of one workspace, so that the
        # compiled kernel takes them as one argument (kkt_kernel.schur_solve_ws):
        # MC, off, lu2, H^-1, G = [J; C_W] (at most max(6, n + 2) rows: 6 + the
        # independent active rows), HG, w7, the slacks' signs, the active signs.
        g_rows = max(6, n + 2)
        sizes = (n_mc * n, n_mc, 2 * n_in, n * n, g_rows * n, (n + g_rows) * 7, 7, 2 * n_in)
        offsets = [0]
        for size in sizes:
            offsets.append(offsets[-1] + size)
        ws = np.zeros(offsets[-1] + g_rows)
        self._ws = ws
        self._ws_offsets = offsets
        o_mc, o_off, o_lu2, o_h, o_g, o_hg, o_w7, o_hs, o_sign = offsets
        self._MC = ws[o_mc:o_off].reshape(n_mc, n)
        self._off = ws[o_off:o_lu2]
        self._G_full = ws[o_g:o_hg].reshape(g_rows, n)
        self._HG_full = ws[o_hg:o_w7].reshape(n + g_rows, 7)
        self._w7 = ws[o_w7:o_hs]
        self._w7[6] = 1.0
        self._hs_sign = ws[o_hs:o_sign]
        self._sign_ws = ws[o_sign:]
        self._M_all = self._MC[:nw]
        self._m_all = self._off[:nw]
        for i, c in enumerate(contacts):
            size = _SIZES[c.mode]
            n_rows = _ROWS[c.mode]
            M = self._M_all[6 * i : 6 * i + 6, start : start + size]
            m = self._m_all[6 * i : 6 * i + 6]
            slots.append(_Slot(None, i, start, size, row, n_rows, M, m))
            start += size
            row += n_rows
        nc = len(contacts)
        self._slots = slots
        self._n = n
        self._n_in = n_in
        self._J = self._G_full[:6]  # world wrench about the origin, from z (G's first rows)
        self._P = np.zeros((n, n))
        self._P_wrench = np.zeros((n, n))
        self._H_inv = ws[o_h:o_g].reshape(n, n)  # its inverse (block diagonal)
        self._q = np.zeros(n)
        self._A = np.zeros((4, n))
        self._b = np.zeros(4)
        self._C = np.zeros((n_in, n))
        # l and u side by side, so that the active-set path takes its bounds in one go
        self._lu2 = ws[o_lu2:o_h]
        self._l = self._lu2[:n_in]
        self._l[:] = -_INF
        self._u = self._lu2[n_in:]
        for slot in slots:
            slot.u_rows = self._u[slot.row : slot.row + slot.n_rows]
            if slot.size == 2:  # sliding
                st, r = slot.start, slot.row
                H = self._H_inv
                slot.scatter = np.concatenate(
                    [
                        _flat_index(ws, slot.M[3:]),
                        _flat_index(ws, self._J[3:, st : st + 2]),
                        _flat_index(ws, H[st : st + 2, st : st + 2]),
                        _flat_index(ws, self._u[r : r + 2]),
                        _flat_index(ws, self._l[r : r + 2]),
                        _flat_index(ws, slot.m[:3]),
                    ]
                )
                slot.scatter_tail = slot.scatter[-7:].copy()
            elif slot.size == 5:  # prescribed: M's and J's frame columns, J's
                st = slot.start  # moments of the force columns, the known force
                J = self._J
                slot.scatter = np.concatenate(
                    [
                        _flat_index(ws, slot.M[:3, :2]),
                        _flat_index(ws, slot.M[3:, 2:]),
                        _flat_index(ws, J[:3, st : st + 2]),
                        _flat_index(ws, J[3:, st + 2 : st + 5]),
                        _flat_index(ws, J[3:, st : st + 2]),
                        _flat_index(ws, slot.m[:3]),
                    ]
                )
                slot.scatter_tail = slot.scatter[-9:].copy()
        self._n_cone = row
        self._Ccom = np.zeros((2, n))
        self._c0 = np.zeros(2)
        self._d = np.zeros(n)  # E^T (e - w_des), stacked
        fixed = [s for s in slots if s.size == 6]
        self._n_fixed = len(fixed)
        # indices of the fixed contacts' local wrench variables in z
        self._fixed_idx = np.array([s.start + j for s in fixed for j in range(6)], dtype=np.intp)
        self._fixed_Rw = np.zeros((len(fixed), 3, 3))  # -w_W R per fixed contact
        self._fixed_pos = np.zeros((len(fixed), 3))
        self._pos_sum = [0.0, 0.0, 0.0]
        # desired (force, torque) of each fixed contact, in w7 = (w_share6, 1)
        self._w_share6 = self._w7[:6]
        # d = d_map @ w_share6: -w_W R^T (force, torque) in each fixed contact's rows
        self._d_map = np.zeros((n, 6))
        self._known_rows = [s.index for s in slots if s.size != 6]
        self._hd_map = np.zeros((n, 6))
        # sliding contacts' P_w blocks not yet written, by first variable
        self._pw_pending: dict[int, tuple[tuple[float, float], tuple[float, float]]] = {}
        self._K_py: list[list[float]] = [[0.0] * 6 for _ in slots]
        self._ksum = [0.0] * 6
        self._cd = (0.0, 0.0)
        self._fixed_slot_pos = {s.index: k for k, s in enumerate(fixed)}
        self._names = tuple(names)
        self._slices = tuple(slice(s.start, s.start + s.size) for s in slots)
        self._maps = tuple(s.M for s in slots)
        self._offsets = tuple(s.m for s in slots)
        self._key = tuple((c.name, c.mode) for c in contacts)
        self._reasons: list[str | None] = [None] * nc
        self._D2 = np.eye(2)
        self._problem = CentroidalProblem(
            P=self._P,
            q=self._q,
            A=self._A,
            b=self._b,
            C=self._C,
            l=self._l,
            u=self._u,
            names=self._names,
            slices=self._slices,
            wrench_maps=self._maps,
            wrench_offsets=self._offsets,
            com_map=self._Ccom,
            com_offset=self._c0,
            com_des=np.zeros(2),
            com_height=self.com_height,
            wrench_map_all=self._M_all,
            wrench_offset_all=self._m_all,
        )
        self._new_qp()
        self._warm = False
        self._dirty_H = self._dirty_A = self._dirty_C = True
        self._act = None
        self._kkt = None

    def _new_qp(self, strict: bool = False) -> None:
        """Create the proxsuite object (a fresh one also serves a cold restart).

        ``strict`` turns proxsuite's own infeasibility test nearly off (its
        default threshold, 1e-4, declared some feasible stances infeasible);
        it is used for the retry once an LP has shown the problem feasible.
        """
        try:
            qp = proxsuite.proxqp.dense.QP(self._n, 4, self._n_in)
        except (RuntimeError, ValueError, TypeError) as exc:  # pragma: no cover
            raise SolverError(f"proxsuite could not create the QP: {exc}") from exc
        s = qp.settings
        s.eps_abs = self.eps_abs
        s.eps_rel = 0.0
        s.verbose = False
        s.max_iter = 1000
        s.initial_guess = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        if strict:
            s.eps_primal_inf = 1e-12
            s.eps_dual_inf = 1e-12
        self._qp = qp
        self._initialised = False

    def _update_slot(self, slot: _Slot, c: Contact) -> None:
        """Recompute one contact's maps and rows (its Contact object changed)."""
        old = slot.contact
        # a hand's common tick: the same size, friction and bounds (_same_geometry)
        if (
            old is not None
            and c.mode is not _FIXED
            and old.half_length == c.half_length
            and old.half_width == c.half_width
            and old.friction == c.friction
            and old.min_normal_force == c.min_normal_force
            and old.max_normal_force == c.max_normal_force
        ):
            if old.rotation is c.rotation:
                self._update_known(slot, old, c)
                return
            cols = c.rotation.T.tolist()
            if cols == slot.cols:  # the same frame (as _same_rotation tells)
                self._update_known(slot, old, c)
                return
            # a pushing or wiping hand's frame follows the measured palm: it
            # turns a little every tick, its cone or CoP rows (local) do not change
            if c.mode is _PRESCRIBED and slot.fz_col is not None:
                slot.cols = cols
                self._update_known(slot, old, c, rotated=True)
                return
            if c.mode is _SLIDING and slot.cols is not None:
                slot.cols = cols
                slot.s_last = None  # M's torque rows depend on the frame too
                self._update_known(slot, old, c)
                return
        same_geometry = _same_geometry(old, c)
        same_rotation = _same_rotation(old, c)
        same_matrices = same_geometry and _same_matrices(old, c, same_rotation)
        R = c.rotation
        mode = c.mode
        N = float(c.normal_force or 0.0)
        sl = self._slices[slot.index]
        self._reasons[slot.index] = None
        if mode is not ContactMode.FIXED:
            hi = c.max_normal_force
            if N < c.min_normal_force - 1e-12 or (hi is not None and N > hi + 1e-12):
                self._reasons[slot.index] = (
                    f"contact '{c.name}': normal_force {N:g} N is outside its bounds "
                    f"[{c.min_normal_force:g}, {hi if hi is not None else 'inf'}] N"
                )
        # The constant part: the known force (prescribed: N n; sliding:
        # N (n - mu s)), zero torque about p, hence p x f about the origin.
        if mode is not ContactMode.FIXED:
            if mode is ContactMode.PRESCRIBED:
                f = R[:, 2] * N
            else:
                assert c.sliding_direction is not None
                f = (R[:, 2] - c.friction * c.sliding_direction) * N
            slot.m[:3] = f
            px, py, pz = c.position.tolist()
            fx, fy, fz = f.tolist()
            k_row = [fx, fy, fz, py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx]
            self._K_py[slot.index] = k_row  # its constant part about the origin
        if not same_matrices:
            # M: world wrench about p from z (the local wrench's free part
            # rotated); J: the same about the origin (moment += p x force).
            M = slot.M
            J = self._J
            if mode is ContactMode.FIXED:
                M[:3, :3] = R
                M[3:, 3:] = R
                k = self._fixed_slot_pos[slot.index]
                self._fixed_Rw[k] = -self._ww2 * R
                RT = self._fixed_Rw[k].T
                self._d_map[slot.start : slot.start + 3, :3] = RT
                self._d_map[slot.start + 3 : slot.start + 6, 3:] = RT
                # H^-1 d_map (the fixed contacts' Hessian block is w_W I)
                self._ghd_stale = True
                np.multiply(
                    self._d_map[slot.start : slot.start + 6],
                    1.0 / self._ww2,
                    out=self._hd_map[slot.start : slot.start + 6],
                )
                self._fixed_pos[k] = c.position
                self._pos_sum = self._fixed_pos.sum(axis=0).tolist()
                D = None if same_geometry else np.eye(6)
            elif mode is ContactMode.PRESCRIBED:
                if not (same_rotation and same_geometry):
                    M[:3, :2] = R[:, :2]
                    M[3:, 2:] = R
                D = None if same_geometry else np.eye(5)
            else:
                s = c.sliding_direction_local
                assert s is not None
                mu = c.friction
                # tau_z = mu (s_x tau_x + s_y tau_y) in the contact frame
                M[3:] = R[:, :2] + (mu * R[:, 2:3]) * s
                s0, s1 = s.tolist()
                m2 = mu * mu
                D = self._D2
                D[0, 0] = 1.0 + m2 * s0 * s0
                D[1, 1] = 1.0 + m2 * s1 * s1
                D[0, 1] = D[1, 0] = m2 * s0 * s1
            if mode is ContactMode.SLIDING:
                # no free force: J's force rows stay zero, its moment rows are M's
                J[3:, sl] = M[3:]
            else:
                J[:3, sl] = M[:3]
                px, py, pz = c.position.tolist()
                sk = np.array(((0.0, -pz, py), (pz, 0.0, -px), (-py, px, 0.0)))  # skew(p)
                Jm = J[3:, sl]
                np.matmul(sk, M[:3], out=Jm)
                Jm += M[3:]
            if D is not None:
                self._P_wrench[sl, sl] = self._ww2 * D
                self._pw_pending.pop(slot.start, None)
                if mode is ContactMode.SLIDING:
                    # D = I + mu^2 s s^T with |s| = 1: det 1 + mu^2
                    inv = 1.0 / (self._ww2 * (1.0 + m2))
                    self._H_inv[sl, sl] = (
                        (D[1, 1] * inv, -D[0, 1] * inv),
                        (-D[0, 1] * inv, D[0, 0] * inv),
                    )
                else:
                    self._H_inv[sl, sl] = D * (1.0 / self._ww2)
            self._matrices_changed()
        rows = slice(slot.row, slot.row + slot.n_rows)
        if mode is ContactMode.FIXED:
            if not same_geometry:
                self._C[rows, sl] = 0.0
                self._C[slot.row : slot.row + 16, sl] = cone_rows_local(
                    c.half_length, c.half_width, c.friction
                )
                self._C[slot.row + 16, slot.start + 2] = 1.0
                self._l[slot.row : slot.row + 16] = -_INF
                self._u[slot.row : slot.row + 16] = 0.0
                self._dirty_C = True
                self._kkt = None
            self._l[slot.row + 16] = c.min_normal_force
            self._u[slot.row + 16] = _INF if c.max_normal_force is None else c.max_normal_force
        elif mode is ContactMode.PRESCRIBED:
            if not same_geometry or slot.fz_col is None:
                U = cone_rows_local(c.half_length, c.half_width, c.friction)
                self._C[rows, sl] = U[:, [0, 1, 3, 4, 5]]
                self._l[rows] = -_INF
                slot.fz_col = -U[:, 2]
                self._dirty_C = True
                self._kkt = None
            np.multiply(slot.fz_col, N, out=self._u[rows])
        else:
            if not same_geometry:
                self._C[rows, sl] = np.eye(2)
                self._dirty_C = True
                self._kkt = None
            self._u[slot.row] = c.half_width * N
            self._l[slot.row] = -c.half_width * N
            self._u[slot.row + 1] = c.half_length * N
            self._l[slot.row + 1] = -c.half_length * N
        slot.cols = R.T.tolist()
        if mode is ContactMode.SLIDING:
            sd = c.sliding_direction_local
            assert sd is not None
            slot.s_last = sd.tolist()  # the direction M's torque rows now hold
        slot.contact = c

    def _update_known(
        self, slot: _Slot, old: Contact, c: Contact, *, rotated: bool = False
    ) -> None:
        """Update a prescribed or sliding contact whose frame, size and bounds are unchanged.

        The common per-tick change of a hand (its point, normal force, frame
        and sliding direction), in floats: the same numbers as
        :meth:`_update_slot` (bit for bit for a prescribed contact, to rounding
        for a sliding one). ``rotated``: a prescribed contact whose frame
        (``slot.cols``, already the new one) changed: M = [R e_x, R e_y, 0; 0,
        R] and J's columns R e_x, R e_y (force rows) and R (moment rows,
        torque variables) are written too. A sliding contact whose frame
        changed comes with ``slot.s_last`` None (its M is rewritten).
        """
        assert slot.cols is not None
        (x0, x1, x2), (y0, y1, y2), (n0, n1, n2) = slot.cols
        N = float(c.normal_force or 0.0)
        hi = c.max_normal_force
        if N < c.min_normal_force - 1e-12 or (hi is not None and N > hi + 1e-12):
            self._reasons[slot.index] = (
                f"contact '{c.name}': normal_force {N:g} N is outside its bounds "
                f"[{c.min_normal_force:g}, {hi if hi is not None else 'inf'}] N"
            )
        else:
            self._reasons[slot.index] = None
        px, py, pz = c.position.tolist()
        st = slot.start
        if c.mode is _PRESCRIBED:
            moved = old.position is not c.position and old.position.tolist() != [px, py, pz]
            fx, fy, fz = n0 * N, n1 * N, n2 * N
            if moved or rotated:
                # moments about the origin of the force columns, p x (R e_x) and
                # p x (R e_y) (J[3:, st : st + 2]), and the known force (m), in one
                # scatter into the workspace; rotated: the frame's columns first
                cross = (
                    py * x2 - pz * x1,
                    py * y2 - pz * y1,
                    pz * x0 - px * x2,
                    pz * y0 - px * y2,
                    px * x1 - py * x0,
                    px * y1 - py * y0,
                    fx,
                    fy,
                    fz,
                )
                if rotated:
                    assert slot.scatter is not None
                    r6 = (x0, y0, x1, y1, x2, y2)  # R[:, :2], row-major
                    r9 = (x0, y0, n0, x1, y1, n1, x2, y2, n2)  # R
                    self._ws[slot.scatter] = r6 + r9 + r6 + r9 + cross
                else:
                    assert slot.scatter_tail is not None
                    self._ws[slot.scatter_tail] = cross
                self._matrices_changed()
            else:
                slot.m[:3] = (fx, fy, fz)
            assert slot.fz_col is not None and slot.u_rows is not None
            np.multiply(slot.fz_col, N, out=slot.u_rows)
        else:
            mu = c.friction
            s_new = c.sliding_direction_local
            assert s_new is not None
            s0, s1 = s_new.tolist()
            # the force N (n - mu s), s = R (s0, s1, 0)
            fx = N * (n0 - mu * (s0 * x0 + s1 * y0))
            fy = N * (n1 - mu * (s0 * x1 + s1 * y1))
            fz = N * (n2 - mu * (s0 * x2 + s1 * y2))
            if slot.s_last != [s0, s1]:  # the direction M's torque rows hold
                # tau_z = mu (s_x tau_x + s_y tau_y): M's torque rows R[:, :2] + mu R e_z s^T
                a, b = mu * s0, mu * s1
                m00, m01 = x0 + a * n0, y0 + b * n0
                m10, m11 = x1 + a * n1, y1 + b * n1
                m20, m21 = x2 + a * n2, y2 + b * n2
                m2 = mu * mu
                d00, d11, d01 = 1.0 + m2 * s0 * s0, 1.0 + m2 * s1 * s1, m2 * s0 * s1
                w = self._ww2
                # P_w's block is written by _reduce (only the proxsuite path needs it)
                self._pw_pending[st] = ((w * d00, w * d01), (w * d01, w * d11))
                inv = 1.0 / (w * (1.0 + m2))  # det D = 1 + mu^2 (|s| = 1)
                h01 = -d01 * inv
                hw, hl = c.half_width * N, c.half_length * N
                # one scatter into the workspace (slot.scatter): M's torque rows,
                # J's moment rows of the slot (the same: no free force), the
                # block of H^-1, the CoP rows' bounds (u, then l) and the force
                assert slot.scatter is not None
                self._ws[slot.scatter] = (
                    m00,
                    m01,
                    m10,
                    m11,
                    m20,
                    m21,
                    m00,
                    m01,
                    m10,
                    m11,
                    m20,
                    m21,
                    d11 * inv,
                    h01,
                    h01,
                    d00 * inv,
                    hw,
                    hl,
                    -hw,
                    -hl,
                    fx,
                    fy,
                    fz,
                )
                slot.s_last = [s0, s1]
                self._dirty_H = self._dirty_A = True  # _matrices_changed, inline
                if self.com_bounds is not None:
                    self._dirty_C = True
            else:
                hw, hl = c.half_width * N, c.half_length * N
                # the CoP rows |tau_x| <= Y N, |tau_y| <= X N and the known force:
                # the last 7 places of the slot's scatter
                assert slot.scatter_tail is not None
                self._ws[slot.scatter_tail] = (hw, hl, -hw, -hl, fx, fy, fz)
        self._K_py[slot.index] = [
            fx,
            fy,
            fz,
            py * fz - pz * fy,
            pz * fx - px * fz,
            px * fy - py * fx,
        ]
        slot.contact = c

    def _matrices_changed(self) -> None:
        """Mark J (and so P, A and the active-set matrices) as changed."""
        self._dirty_H = self._dirty_A = True
        if self.com_bounds is not None:
            self._dirty_C = True

    def build(self, contacts: Sequence[Contact], com_des: ArrayLike) -> CentroidalProblem:
        """Build the QP for this tick, reusing what has not changed.

        Args:
            contacts: The contacts (unique names). Passing the same Contact
                object as on the previous tick marks it unchanged.
            com_des: Desired CoM (x, y), m.

        Returns:
            The problem (its arrays are this object's buffers).

        Raises:
            InputError: no contacts, duplicate names, a non-finite com_des.
        """
        self._build_core(contacts, com_des)
        return self._reduce()

    def _build_core(self, contacts: Sequence[Contact], com_des: ArrayLike) -> None:
        """Update the per-contact data, the sums and the desired-wrench term.

        This is what both the active-set path (:meth:`_fast_solve`) and the
        reduced problem (:meth:`_reduce`) need: J, K, the cone rows and
        bounds, ``d`` and the desired CoM.
        """
        cdl = com_des.tolist() if type(com_des) is np.ndarray else None
        if cdl is None or len(cdl) != 2 or type(cdl[0]) is not float or type(cdl[1]) is not float:
            # not the common case (a float64 array of two): convert
            cdl = np.asarray(com_des, dtype=float).ravel().tolist()[:2]
        if len(cdl) != 2 or not (math.isfinite(cdl[0]) and math.isfinite(cdl[1])):
            raise InputError(
                f"com_des must be two finite numbers (x, y), m; got {cdl}",
                field="com_des",
            )
        if not contacts:
            raise InputError("the centroidal QP needs at least one contact", field="contact")
        slots = self._slots
        if len(slots) != len(contacts):
            self._allocate(contacts)
            slots = self._slots
        for slot, c in zip(slots, contacts, strict=True):
            old = slot.contact
            if old is c:
                continue
            if old is None or old.name != c.name or old.mode is not c.mode:
                if (c.name, c.mode) != self._key[slot.index]:
                    self._allocate(contacts)
                    self._build_core(contacts, cdl)
                    return
            self._update_slot(slot, c)
        mg = self._mg
        known = self._known_rows
        if len(known) == 1:
            ksum = self._K_py[known[0]]
        elif known:
            ksum = [sum(col) for col in zip(*(self._K_py[i] for i in known), strict=True)]
        else:
            ksum = [0.0] * 6
        self._ksum = ksum
        k0, k1, k2, k3, k4, _k5 = ksum
        xd, yd = cdl
        self._cd = (xd, yd)
        # Desired wrenches (see the module docstring): prescribed and sliding
        # contacts their known force and zero torque (their part of
        # d = E^T (e - w_des) is 0); the fixed contacts share evenly the force
        # and the horizontal moment (about the origin) that balance gravity at
        # the desired CoM with the known forces; zero desired yaw torque.
        # sum_i p_i x f = (sum_i p_i) x f.
        if self._n_fixed:
            # K's rows of the fixed contacts are zero: (k0, k1, k2) is the known force
            inv = 1.0 / self._n_fixed
            fx, fy, fz = -k0 * inv, -k1 * inv, (mg - k2) * inv
            px, py, pz = self._pos_sum
            self._w_share6[:] = (
                fx,
                fy,
                fz,
                (mg * yd - k3 - (py * fz - pz * fy)) * inv,
                (-mg * xd - k4 - (pz * fx - px * fz)) * inv,
                0.0,
            )
            # d = d_map @ w_share6 is formed where it is needed: the rows of
            # the other contacts' variables are zero
        reasons = self._reasons
        reason = None
        if any(reasons):  # the reasons are non-empty messages or None
            for x in reasons:
                if x is not None:
                    reason = x
                    break
        self._problem.infeasible_reason = reason

    def _reduce(self) -> CentroidalProblem:
        """Fill the reduced problem's P, q, A, b and CoM-bound rows (after the core)."""
        mg = self._mg
        self._problem.com_des[:] = self._cd
        if self._pw_pending:
            for st, block in self._pw_pending.items():
                self._P_wrench[st : st + 2, st : st + 2] = block
            self._pw_pending.clear()
        # row form: (-w_W R^T w)^T = w^T (-w_W R), for force and torque at once
        np.matmul(self._d_map, self._w_share6, out=self._d)
        J = self._J
        k0, k1, k2, k3, k4, k5 = self._ksum
        self._b[:] = (-k0, -k1, mg - k2, -k5)
        Cc = self._Ccom
        if self._dirty_A:
            # equalities: the force rows and the yaw moment row
            self._A[:3] = J[:3]
            self._A[3] = J[5]
            # CoM map: x = -M_y / (m g), y = M_x / (m g)
            np.multiply(J[4], -1.0 / mg, out=Cc[0])
            np.multiply(J[3], 1.0 / mg, out=Cc[1])
            np.matmul(Cc.T, Cc, out=self._P)
            self._P *= self._wc2
            self._P += self._P_wrench
        c0 = self._c0
        c0[:] = (-k4 / mg, k3 / mg)
        q = self._q
        np.matmul(Cc.T, (c0 - self._problem.com_des) * self._wc2, out=q)
        q += self._d
        if self.com_bounds is not None:
            r = self._n_in - 2
            if self._dirty_C:
                self._C[r:] = Cc
            self._l[r:] = self.com_bounds[:, 0] - c0
            self._u[r:] = self.com_bounds[:, 1] - c0
        return self._problem

    # ----------------------------------------------------------------- solve
    def _run(self, problem: CentroidalProblem, cold: bool, strict: bool = False) -> None:
        if cold and self._initialised:
            # proxsuite keeps its proximal parameters across init(): restart clean
            self._new_qp(strict=strict)
        qp = self._qp
        assert qp is not None
        first = not self._initialised
        try:
            if first:
                qp.init(problem.P, problem.q, problem.A, problem.b, problem.C, problem.l, problem.u)
                self._initialised = True
            else:
                qp.update(
                    H=problem.P if self._dirty_H else None,
                    g=problem.q,
                    A=problem.A if self._dirty_A else None,
                    b=problem.b,
                    C=problem.C if self._dirty_C else None,
                    l=problem.l,
                    u=problem.u,
                    rho=_WARM_RHO,
                    mu_eq=_WARM_MU_EQ,
                    mu_in=_WARM_MU_IN,
                )
            self._dirty_H = self._dirty_A = self._dirty_C = False
            qp.solve()
            if first:
                qp.settings.initial_guess = (
                    proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
                )
        except (RuntimeError, ValueError, TypeError) as exc:
            raise SolverError(f"proxsuite failed on the centroidal QP: {exc}") from exc

    def solve(
        self, problem: CentroidalProblem, contacts: Sequence[Contact], build_time_us: float = 0.0
    ) -> CentroidalResult:
        """Solve the problem returned by the last :meth:`build`.

        Args:
            problem: The problem of this tick (from this object's last build).
            contacts: The contacts it was built for (kept in the result).
            build_time_us: Build time to report, us.

        Returns:
            The result; check ``result.ok`` before using it.

        Raises:
            SolverError: proxsuite raised an error.
        """
        t0 = time.perf_counter()
        status = QPStatus.SOLVED
        message = ""
        z: Array | None = None
        iterations = 0
        foreign = problem is not getattr(self, "_problem", None)
        if foreign:
            # not this object's buffers (e.g. a copy): send every matrix
            if self._qp is None or problem.n != self._n or problem.C.shape[0] != self._n_in:
                raise InputError(
                    "solve() takes the problem returned by this object's build()",
                    field="problem",
                )
            self._dirty_H = self._dirty_A = self._dirty_C = True
        if problem.infeasible_reason is not None:
            status, message = QPStatus.INFEASIBLE, problem.infeasible_reason
            self._warm = False
            self._act = None
        else:
            self._run(problem, cold=not self._warm)
            assert self._qp is not None
            res = self._qp.results
            iterations = int(res.info.iter)
            z = res.x
            if not self._accept(res):
                # not a valid answer: is the problem feasible at all?
                if not _lp_feasible(problem):
                    status = QPStatus.INFEASIBLE
                    message = (
                        "no wrenches satisfy Newton-Euler, the contact modes and the "
                        "wrench cones: the stance has no static equilibrium with these forces"
                    )
                else:
                    self._run(problem, cold=True, strict=True)
                    res = self._qp.results
                    iterations += int(res.info.iter)
                    z = res.x
                    if not self._accept(res):
                        status = QPStatus.FAILED
                        message = f"proxsuite stopped with {res.info.status.name}"
            self._warm = status is QPStatus.SOLVED
            if status is QPStatus.SOLVED and not foreign:
                self._set_active(self._qp.results.z)
            else:
                self._act = None
            if foreign:
                # proxsuite now holds the copy's matrices: resend ours next tick
                self._dirty_H = self._dirty_A = self._dirty_C = True
        if status is QPStatus.SOLVED:
            assert z is not None
            z = z.copy()
            com = problem.com(z)
            wrenches = problem.wrenches(z)
        else:
            com = np.full(3, math.nan)
            wrenches = {}
            z = None
        solve_us = (time.perf_counter() - t0) * 1e6
        return CentroidalResult(
            status=status,
            com=com,
            wrenches=wrenches,
            com_des=problem.com_des.copy(),
            build_time_us=build_time_us,
            solve_time_us=solve_us,
            iterations=iterations,
            contacts=tuple(contacts),
            mass=self.mass,
            gravity=self.gravity,
            com_bounds=self.com_bounds,
            message=message,
            _z=z,
        )

    def _accept(self, res: object) -> bool:
        """Return whether proxsuite's answer is a solution (status and primal residual)."""
        info = res.info  # type: ignore[attr-defined]
        return bool(
            info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
            and info.pri_res <= RESIDUAL_TOL
        )

    def solve_contacts(
        self,
        contacts: Sequence[Contact],
        com_des: ArrayLike | None = None,
        *,
        com_target: ComTarget = "centroid",
    ) -> CentroidalResult:
        """Build and solve in one call (the per-tick entry point).

        Args:
            contacts: The contacts of this tick.
            com_des: Desired CoM (x, y), m. When None it is taken from the CoM
                support area (:func:`desired_com`), which costs a support-area
                computation: a controller should pass it.
            com_target: "centroid" or "chebyshev", used when com_des is None.
        """
        if com_des is None:
            t0 = time.perf_counter()
            target = desired_com(
                contacts, self.mass, self.gravity, target=com_target, com_bounds=self.com_bounds
            )
            if target is None:
                return CentroidalResult(
                    status=QPStatus.INFEASIBLE,
                    com=np.full(3, math.nan),
                    wrenches={},
                    com_des=np.full(2, math.nan),
                    build_time_us=(time.perf_counter() - t0) * 1e6,
                    solve_time_us=0.0,
                    iterations=0,
                    contacts=tuple(contacts),
                    mass=self.mass,
                    gravity=self.gravity,
                    com_bounds=self.com_bounds,
                    message="the CoM support area is empty: the stance has no static equilibrium",
                )
            com_des = target
        t0 = time.perf_counter()
        self._build_core(contacts, com_des)
        t_fast = 0.0
        if self._act is not None and self._problem.infeasible_reason is None:
            t1 = time.perf_counter()
            fast = self._fast_solve(contacts, (t1 - t0) * 1e6, t1)
            if fast is not None:
                return fast
            t_fast = time.perf_counter() - t1
        problem = self._reduce()
        build_us = (time.perf_counter() - t0 - t_fast) * 1e6
        result = self.solve(problem, contacts, build_us)
        if result.ok and self._act is not None:
            # Polish: the answer on proxsuite's active set, by the same KKT solve
            # as the fast path. proxsuite's last bits depend on where its
            # buffers sit in memory (SIMD alignment), so its raw answer differs
            # by ~1e-11 between identical runs; the KKT solve on the active set
            # it found does not, and runs stay bit-identical.
            t2 = time.perf_counter()
            polished = self._fast_solve(contacts, build_us, t2)
            if polished is None:
                # proxsuite's active set does not certify (a degenerate vertex,
                # where its multipliers are one of many and the independent
                # subset taken from them has a multiplier of the wrong sign):
                # take daqp's, a deterministic function of the data
                polished = self._polish_with_daqp(problem, contacts, build_us, t2)
            if polished is not None:
                spent = result.solve_time_us + t_fast * 1e6
                return replace(
                    polished,
                    solver="proxsuite",
                    iterations=result.iterations,
                    solve_time_us=polished.solve_time_us + spent,
                )
        if t_fast:
            # the failed active-set attempt counts as solve time
            result = replace(result, solve_time_us=result.solve_time_us + t_fast * 1e6)
        return result

    def _polish_with_daqp(
        self, problem: CentroidalProblem, contacts: Sequence[Contact], build_us: float, t2: float
    ) -> CentroidalResult | None:
        """Polish on daqp's active set; None (proxsuite's set kept) when it does not certify.

        daqp is a dual active-set solver whose working set stays linearly
        independent, with multipliers of the right signs at its solution: at a
        degenerate vertex it gives the basis that proxsuite's multipliers do
        not. It is plain C (no alignment-dependent SIMD), started cold here,
        so its active set, and the KKT point solved on it by
        :meth:`_fast_solve`, depend on the problem's data only. Measured:
        ~3 solves in a 15 s run (the force limit's probe at the limit's vertex).
        """
        previous = (self._act, self._com_act)
        ne = problem.A.shape[0]
        sense = np.zeros(ne + problem.C.shape[0], dtype=np.int32)
        sense[:ne] = 5  # daqp: equality rows
        _, _, flag, info = _daqp_solve(
            problem.P,
            problem.q,
            np.vstack([problem.A, problem.C]),
            np.concatenate([problem.b, problem.u]),
            np.concatenate([problem.b, problem.l]),
            sense,
        )
        if flag != 1:  # 1: solved (2: solved, soft constraints violated; <0: failed)
            return None
        self._set_active(np.asarray(info["lam"], dtype=float)[ne:])
        polished = None if self._act is None else self._fast_solve(contacts, build_us, t2)
        if polished is None:
            # proxsuite's set back (its matrices reassembled on the next use)
            self._act, self._com_act = previous
            self._kkt = None
        return polished

    def feasible(self, contacts: Sequence[Contact], com_des: ArrayLike) -> bool:
        """Return whether the QP of these contacts has a solution (``solve_contacts(...).ok``).

        The force limit's probe (:class:`~balance_sim.control.force_limit.ForceLimit`)
        only needs the verdict, not the optimum. So the active-set path's KKT
        point is accepted as soon as it satisfies every row of the QP
        (Newton-Euler and the mode rows within :data:`_FAST_ROW_TOL`, the
        inequalities and the CoM bounds within :data:`_FAST_TOL`), whatever
        the signs of its multipliers: a feasible point proves the problem
        feasible. When that point misses a row, the LP that
        :meth:`solve_contacts` runs after a failed proxsuite solve decides
        first (about 2 ms): an infeasible problem is answered without
        proxsuite, whose warm start can take seconds to declare a problem
        just past the limit infeasible (measured: 49 s on one stance, 0.1 s
        on push-wall's); a feasible one goes to :meth:`solve_contacts`, whose
        verdict is returned and whose active set warm-starts the next probe.
        The verdicts differ from ``solve_contacts`` only for problems within
        those tolerances of infeasible (proxsuite accepts residuals up to
        :data:`RESIDUAL_TOL`, the LP 1e-6). The active set and the proxsuite
        warm start are the ones :meth:`solve_contacts` leaves, except after a
        probe answered by the active-set point, which leaves them as they
        were.

        Args:
            contacts: The contacts (as for :meth:`solve_contacts`).
            com_des: Desired CoM (x, y), m.
        """
        self._build_core(contacts, com_des)
        if self._problem.infeasible_reason is None:
            if self._act is not None and self._fast_point(math.inf) is not None:
                return True
            if not _lp_feasible(self._reduce()):
                # what solve() leaves after an infeasible problem: a cold start next
                self._warm = False
                self._act = None
                return False
        return self.solve_contacts(contacts, com_des).ok

    # ------------------------------------------------------ active-set path
    def _set_active(self, duals: Array) -> None:
        """Remember the active set of proxsuite's solution (from its inequality duals).

        A row is active when its dual is nonzero: positive at its upper bound,
        negative at its lower one. An active CoM-bound row holds that
        coordinate of the CoM at its bound (``_com_act``: +1 upper, -1 lower,
        0 free; see :meth:`_fast_point`). The active-set path is off (None)
        when it is disabled or when the active rows and the 6 Newton-Euler
        rows exceed the variables (a degenerate vertex: the KKT matrix would
        be singular).
        """
        self._act = None
        if not self.active_set:
            return
        y = np.asarray(duals, dtype=float)
        a = np.abs(y)
        nc = self._n_cone
        # each group's rows against its own largest multiplier: a CoM-bound
        # row's (per metre of CoM) reaches 1e8 when an unreachable desired CoM
        # presses on the bound, where the cone rows' (per N, N m) are 1-100
        thr = np.empty_like(a)
        thr[:nc] = _ACTIVE_DUAL * max(1.0, float(a[:nc].max())) if nc else 0.0
        thr[nc:] = _ACTIVE_DUAL * max(1.0, float(a[nc:].max())) if a.size > nc else 0.0
        found = np.flatnonzero(a > thr)
        held = [0, 0]
        bound = [0.0, 0.0]
        if found.size and found[-1] >= self._n_cone:
            assert self.com_bounds is not None
            for i in found[found >= self._n_cone].tolist():
                axis = i - self._n_cone
                held[axis] = 1 if y[i] > 0.0 else -1
                bound[axis] = float(self.com_bounds[axis, 1 if y[i] > 0.0 else 0])
            found = found[found < self._n_cone]
        self._com_act = (held[0], held[1], bound[0], bound[1])
        active = self._independent_rows(found, y) if found.size else found
        if active is None:
            return
        sign = np.where(y[active] > 0.0, 1.0, -1.0)
        # index into [l; u]: the bound each active row sits on
        bidx = active + np.where(sign > 0.0, self._n_in, 0)
        self._act = (active, sign.tolist(), bidx.tolist())
        self._kkt = None

    def _independent_rows(self, active: NDArray[np.intp], duals: Array) -> NDArray[np.intp] | None:
        """Return active rows that are independent of each other and of J, or None.

        At a degenerate vertex (e.g. a foot's friction pyramid at a corner) more
        rows are active than independent, and proxsuite's multipliers are one
        of many. The rows are taken greedily, largest multiplier first, while
        they add to the rank of [J; rows]; the KKT system of that subset is
        nonsingular and, when its multipliers have the right signs and the
        other rows hold, certifies the same optimum. Runs only when the active
        set changes.
        """
        n = self._n
        # the rows in (z, gamma): the moment rows 3 and 4 hold gamma (the CoM) too
        basis = np.zeros((6, n + 2))
        basis[:, :n] = self._J
        # a CoM coordinate held at its bound is no variable: its column is zero
        basis[4, n] = 0.0 if self._com_act[0] else 1.0
        basis[3, n + 1] = 0.0 if self._com_act[1] else -1.0
        if np.linalg.matrix_rank(basis) < 6:
            return None
        keep = []
        row = np.zeros(n + 2)
        # largest multiplier first, compared to 1e-6 of the largest, ties by
        # row: mirrored rows (symmetric feet) have multipliers equal but for
        # proxsuite's last, alignment-dependent bits, which must not decide
        # the order
        mags = np.abs(duals[active])
        quantum = 1e-6 * max(float(mags.max()), 1e-300)
        order = sorted(
            zip(np.round(mags / quantum).tolist(), active.tolist(), strict=True),
            key=lambda t: (-t[0], t[1]),
        )
        for _, i in order:
            row[:n] = self._C[i]
            cand = np.vstack([basis, row])
            if np.linalg.matrix_rank(cand) > basis.shape[0]:
                basis = cand
                keep.append(i)
                if basis.shape[0] == n + 2:
                    break
        return np.array(sorted(keep), dtype=np.intp)

    def _assemble_fast(self) -> None:
        """Assemble the active-set path's matrices for the current active set."""
        assert self._act is not None
        rows, sign, bidx = self._act
        n, k = self._n, rows.shape[0]
        G = self._G_full[: 6 + k]  # J in its first 6 rows
        if k:
            G[6:] = self._C[rows]
        self._G = G
        # [H^-1 d_map, 0; G H^-1 d_map, r] @ (w_share, 1) = (H^-1 d, G H^-1 d + r):
        # one product; r (the rows' right-hand sides) lives in the last column
        HG = self._HG_full[: n + 6 + k]
        HG[:] = 0.0
        HG[:n, :6] = self._hd_map
        np.matmul(G, self._hd_map, out=HG[n:, :6])
        self._HG = HG
        r = HG[n:, 6]
        # the inequality rows as slacks, C z - l >= 0 and u - C z >= 0, in the
        # order of [l; u], below the wrench map; the CoM-bound rows (checked on
        # the CoM itself) are left out: zero rows, zero offsets
        nc, n_in, nw = self._n_cone, self._n_in, 6 * len(self._slots)
        MC = self._MC
        MC[nw:] = 0.0
        MC[nw : nw + nc] = self._C[:nc]
        MC[nw + n_in : nw + n_in + nc] = -self._C[:nc]
        hs_sign = self._hs_sign
        hs_sign[:] = 0.0
        hs_sign[:nc] = -1.0
        hs_sign[n_in : n_in + nc] = 1.0
        self._sign_ws[:k] = sign
        o = self._ws_offsets
        self._lay = kkt_kernel.pack_layout(n, nw, MC.shape[0], 6 + k, o[:9], bidx)
        self._res_len = MC.shape[0] + n + 6 + k
        self._i_z = MC.shape[0]  # where z and nu start in the kernel's output
        self._i_nu = MC.shape[0] + n
        self._fast_refs = (
            G,
            HG,
            self._w7,
            r,
            n,
            nw,
            MC,
            self._off,
            self._off[nw:],
            hs_sign,
            self._lu2,
            [(6 + j, i) for j, i in enumerate(bidx)],
            sign,
        )
        self._kkt = G
        self._ghd_stale = False

    def _fast_solve(
        self, contacts: Sequence[Contact], build_us: float, t1: float
    ) -> CentroidalResult | None:
        """Solve this tick on the previous tick's active set; None when not certified.

        See :meth:`_fast_point` for the equations and the certificate.
        """
        found = self._fast_point(_FAST_TOL)
        if found is None:
            return None
        z, out, cx, cy = found
        # each contact's force and torque: views of consecutive rows of 3
        rows = iter(out[: self._nw].reshape(-1, 3))
        wrenches = {}
        for name in self._names:
            w = _new(Wrench)
            d = w.__dict__
            d["force"] = next(rows)
            d["torque"] = next(rows)
            wrenches[name] = w
        solve_us = (time.perf_counter() - t1) * 1e6
        # The result without the frozen dataclass's __init__, which sets each of
        # its 14 fields through object.__setattr__ (about 3 us a tick): its
        # __dict__ filled in place, the same instance (still frozen).
        result = _new(CentroidalResult)
        fields = result.__dict__
        fields.update(self._fast_fields)
        fields["com"] = np.array((cx, cy, self.com_height))
        fields["wrenches"] = wrenches
        fields["com_des"] = np.array(self._cd)
        fields["build_time_us"] = build_us
        fields["solve_time_us"] = solve_us
        fields["contacts"] = tuple(contacts)
        fields["_z"] = z
        return result

    def _fast_point(self, dual_tol: float) -> tuple[Array, Array, float, float] | None:
        """Solve the KKT system of the previous tick's active set; None when not certified.

        Returns (z, the wrenches and slacks, the CoM x and y) of a point that
        satisfies every row of the QP, and whose active multipliers have the
        signs of their bounds within ``dual_tol``: with :data:`_FAST_TOL` the
        point is the QP's optimum, with ``inf`` it is only known feasible
        (:meth:`feasible`).

        With the CoM written as gamma = m g (x, y) (its moment, N m) and
        eliminated through its own stationarity (gamma = m g c_des - (lambda_4,
        -lambda_3) / h, h = 2 w_c), the KKT system of the active set W is

            [H   G^T] [z]   [-d]
            [G  -L  ] [nu] = [r ],    G = [J; C_W],

        with H = P_w (the wrench weights, block diagonal), J the 6
        Newton-Euler rows about the origin in z, C_W the active rows, L =
        diag(0, 0, 0, 1/h, 1/h, 0, 0...) and r their right-hand sides. It is
        solved through its Schur complement: S nu' = G H^-1 d + r with S = G
        H^-1 G^T + L (symmetric positive definite, 6 + |W| rows: one Cholesky
        solve, LAPACK's dposv), nu = -nu' and z = H^-1 G^T nu' - H^-1 d. The
        rows of G then hold to rounding (Cholesky is backward stable) and
        stationarity holds by construction. The point is the QP's unique
        optimum when it is also primal feasible (every inequality row within
        :data:`_FAST_TOL`) and dual feasible (each active row's multiplier has
        the sign of its bound): the KKT conditions of a convex QP, checked
        here, are its certificate. Otherwise the caller falls back to proxsuite.

        A CoM coordinate held at its bound by the active set (``_com_act``) is
        no variable: its moment row is the equality at the bound (r uses the
        bound, L has no 1/h there), and the bound's multiplier, h m g times
        how far beyond the bound the CoM that the row's multiplier asks lies
        (towards the outside), must not be negative (within ``dual_tol``).
        """
        assert self._act is not None
        if self._kkt is None:
            self._assemble_fast()
        elif self._ghd_stale:  # a fixed contact's columns changed
            HG, n = self._HG, self._n
            HG[:n, :6] = self._hd_map
            np.matmul(self._G, self._hd_map, out=HG[n:, :6])
            self._ghd_stale = False
        mg = self._mg
        k0, k1, k2, k3, k4, k5 = self._ksum
        xd, yd = self._cd
        held_x, held_y, bound_x, bound_y = self._com_act
        h_inv = self._h_inv
        # a CoM coordinate held at its bound: its moment row is an equality at
        # the bound (no 1/h term), otherwise at the desired CoM with 1/h
        h3, ya = (0.0, bound_y) if held_y else (h_inv, yd)
        h4, xa = (0.0, bound_x) if held_x else (h_inv, xd)
        kernel = self._kernel
        if kernel is not None:
            # the same arithmetic in one compiled call (balance_sim.balance.kkt_kernel),
            # which also writes r; res = (wrenches and slacks, z, nu)
            res = np.empty(self._res_len)
            worst = kernel(
                self._ws,
                self._lay,
                -k0,
                -k1,
                mg - k2,
                -k3 + mg * ya,
                -k4 - mg * xa,
                -k5,
                h3,
                h4,
                _FAST_ROW_TOL,
                dual_tol,
                res,
            )
            if not worst >= -_FAST_TOL:  # a slack below -tol, NaN, S not PD, rows missed,
                return None  # or a multiplier of the wrong sign
            out = res
            i_z = self._i_z  # res = (out, z, nu)
            z = res[i_z : i_z + self._n]
            nu3, nu4 = res.item(self._i_nu + 3), res.item(self._i_nu + 4)
        else:
            G, HG, w7, r, n, nw, MC, off, hs, hs_sign, lu2, bounds, sign = self._fast_refs
            r[:6] = (-k0, -k1, mg - k2, -k3 + mg * ya, -k4 - mg * xa, -k5)
            for j, i in bounds:
                r[j] = lu2[i]
            Y = G @ self._H_inv
            S = Y @ G.T
            S[3, 3] += h3
            S[4, 4] += h4
            Hdt = HG @ w7
            nu, info = _dposv(S.T, Hdt[n:], overwrite_a=1)[1:]  # t = G H^-1 d + r
            if info != 0:
                return None
            z = Y.T @ nu
            z -= Hdt[:n]  # H^-1 d
            # the rows of G hold (a nearly singular S would not give them)
            e = G @ z
            e -= HG[n:, 6]
            e[3] += h3 * nu[3]
            e[4] += h4 * nu[4]
            if not np.abs(e).max() <= _FAST_ROW_TOL:
                return None
            np.multiply(lu2, hs_sign, out=hs)
            out = MC @ z
            out += off
            if not out[nw:].min() >= -_FAST_TOL:  # the slacks (NaN fails too)
                return None
            for m, sg in zip(nu[6:].tolist(), sign, strict=True):
                # multiplier -m: >= 0 at an upper bound, <= 0 at a lower one
                if m * sg > dual_tol:
                    return None
            nu3, nu4 = nu[3:5].tolist()
        hm = self._hm
        s = self._s_hm
        # the CoM that the moment rows' multipliers ask (gamma's stationarity)
        cx = xd + nu4 * s
        cy = yd - nu3 * s
        if held_x or held_y:
            # a held coordinate: the bound's multiplier, h m g (asked - bound)
            # towards the outside, must not be negative
            if held_x:
                if not held_x * (cx - bound_x) * hm >= -dual_tol:
                    return None
                cx = bound_x
            if held_y:
                if not held_y * (cy - bound_y) * hm >= -dual_tol:
                    return None
                cy = bound_y
        box = self._box_tol
        if box is not None and not (box[0] <= cx <= box[1] and box[2] <= cy <= box[3]):
            return None
        return z, out, cx, cy


_new = object.__new__


def _check_bounds(com_bounds: ArrayLike | None) -> Array | None:
    if com_bounds is None:
        return None
    bx = np.asarray(com_bounds, dtype=float)
    if bx.shape != (2, 2) or not np.all(np.isfinite(bx)) or np.any(bx[:, 0] > bx[:, 1]):
        raise InputError(
            "com_bounds must be [[xmin, xmax], [ymin, ymax]] with finite numbers and "
            f"min <= max, m; got {bx.tolist()}",
            field="com_bounds",
        )
    return bx


_LP_READY = False


def warm_up(compiled: bool = True) -> Callable[..., float] | None:
    """Pay the solve path's one-off costs now; return the compiled kernel (or None).

    The first tick that needs them would otherwise pay: the import of
    scipy.optimize and HiGHS's first LP (measured: about 0.4 s of CPU, at the
    first infeasible or failed solve, :func:`_lp_feasible`) and numba's
    import and load of :mod:`~balance_sim.balance.kkt_kernel` from its cache
    (about 0.4 s, at the first active-set solve; 2-4 s when it compiles),
    and with it :mod:`~balance_sim.balance.turn_kernel` (the exact CSA's).
    :class:`CentroidalQP` calls this at construction, so a controller that
    builds its QPs in its reset pays it there; later calls cost nothing (the
    import, the LP and the kernel are kept for the process). The results of
    later solves do not depend on it: the LP and the kernel test-run here are
    stateless.

    Args:
        compiled: Also load (or compile) the numba kernel; False: only the LP.

    Returns:
        The kernel, None when ``compiled`` is False or numba is missing.
    """
    global _LP_READY
    if not _LP_READY:
        from scipy.optimize import linprog

        # a two-variable LP with a known answer: HiGHS's first call costs more
        linprog(
            np.zeros(2),
            A_ub=np.array([[1.0, 1.0]]),
            b_ub=np.array([1.0]),
            A_eq=np.array([[1.0, -1.0]]),
            b_eq=np.zeros(1),
            bounds=[(None, None)] * 2,
            method="highs",
        )
        _LP_READY = True
    if not compiled:
        return None
    kernel = kkt_kernel.load()
    if kernel is not None:
        # the exact CSA's compiled turn too (a controller may ask for that
        # area every tick): about 5 ms once numba is imported
        turn_kernel.load()
    return kernel


def _lp_feasible(problem: CentroidalProblem) -> bool:
    """Return whether A z = b, l <= C z <= u has a solution (HiGHS LP)."""
    from scipy.optimize import linprog

    G, h = problem.one_sided()
    res = linprog(
        np.zeros(problem.n),
        A_ub=G if G.size else None,
        b_ub=h if G.size else None,
        A_eq=problem.A,
        b_eq=problem.b,
        bounds=[(None, None)] * problem.n,
        method="highs",
    )
    if res.status == 2:
        return False
    if res.status != 0:
        return True  # undecided: let the caller report a solver failure
    eq, ineq = problem.constraint_violation(res.x)
    return eq <= 1e-6 and ineq <= 1e-6


def desired_com(
    contacts: Sequence[Contact],
    mass: float,
    gravity: float = 9.81,
    *,
    target: ComTarget = "centroid",
    com_bounds: ArrayLike | None = None,
) -> Array | None:
    """Return the desired CoM (x, y) from the CoM support area, or None if it is empty.

    ``centroid`` is the paper's choice: the centroid of its CSA construction
    when the stance meets that construction's assumptions, else of the exact
    region. ``chebyshev`` is the centre of the largest disc inside the exact
    region (the follow-up paper's largest margin).

    Raises:
        InputError: an unknown target.
    """
    from balance_sim.balance.support_area import support_area
    from balance_sim.exceptions import AssumptionError

    if target not in ("centroid", "chebyshev"):
        raise InputError(
            f"com_target must be 'centroid' or 'chebyshev'; got {target!r}", field="com_target"
        )
    bounds = None if com_bounds is None else np.asarray(com_bounds, dtype=float)
    if target == "centroid":
        try:
            area = support_area(contacts, mass, gravity=gravity, method="paper", com_bounds=bounds)
        except AssumptionError:
            area = support_area(contacts, mass, gravity=gravity, method="exact", com_bounds=bounds)
        if area.is_empty:
            return None
        return np.asarray(area.centroid(), dtype=float)[:2]
    area = support_area(contacts, mass, gravity=gravity, method="exact", com_bounds=bounds)
    if area.is_empty:
        return None
    return np.asarray(area.chebyshev_center(), dtype=float)[:2]
