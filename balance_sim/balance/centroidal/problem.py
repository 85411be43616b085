"""The centroidal QP of one tick, as matrices: min 1/2 x'Px + q'x s.t. Ax = b, l <= Cx <= u.

The variables are x = (z_1, ..., z_N, gamma): each contact's free wrench
components z_i in its contact frame (:mod:`.modes`) and gamma = m g (c_x,
c_y), the horizontal CoM scaled to a moment (N m), so that every variable,
row and multiplier is in newtons or newton-metres. The 6 equality rows are
Newton-Euler about the world origin; the inequality rows are the contacts'
wrench cones and bounds, then the CoM box on gamma. Bounds of +-inf mean
none. The maps back to the world (:meth:`CentroidalProblem.com`,
:meth:`CentroidalProblem.wrenches`) are kept with the matrices. The
derivation is in docs/centroidal-qp.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_sim.balance.contact import Contact
from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import InputError

Array = NDArray[np.float64]

#: CoM weight w_c, m^-2, against a wrench weight of 1 per N^2: dominant, so
#: that a reachable desired CoM is reached (within 1 mm when a cone binds,
#: tests/balance/centroidal/test_qp.py) and an unreachable one ends on the
#: boundary of the region, at the point nearest to it.
DEFAULT_COM_WEIGHT = 1e4


@dataclass(frozen=True, eq=False)
class CentroidalSettings:
    """What the QP needs besides the contacts; validated when built.

    Attributes:
        mass: Robot mass, kg (> 0).
        gravity: Gravity magnitude, m/s^2 (> 0).
        com_height: CoM z reported with the solution, m (statics does not
            depend on it).
        com_bounds: Reachable CoM box [[xmin, xmax], [ymin, ymax]], m, or None.
        com_weight: w_c, m^-2 (> 0).
        wrench_weight: w_W, per N^2 (> 0).
    """

    mass: float
    gravity: float = 9.81
    com_height: float = 0.78
    com_bounds: Array | None = None
    com_weight: float = DEFAULT_COM_WEIGHT
    wrench_weight: float = 1.0

    def __post_init__(self) -> None:
        for label in ("mass", "gravity", "com_weight", "wrench_weight"):
            value = _number(self, label)
            if not value > 0.0:
                raise InputError(
                    f"{label} must be a finite number > 0; got {getattr(self, label)!r}",
                    field=label,
                )
        _number(self, "com_height")
        if self.com_bounds is not None:
            try:
                bx = np.array(self.com_bounds, dtype=float)
            except (TypeError, ValueError):
                bx = np.zeros(0)
            if bx.shape != (2, 2) or not np.all(np.isfinite(bx)) or np.any(bx[:, 0] > bx[:, 1]):
                raise InputError(
                    "com_bounds must be [[xmin, xmax], [ymin, ymax]] with finite numbers and "
                    f"min <= max, m; got {self.com_bounds!r}",
                    field="com_bounds",
                )
            bx.flags.writeable = False
            object.__setattr__(self, "com_bounds", bx)

    @property
    def weight(self) -> float:
        """M g, N."""
        return self.mass * self.gravity


@dataclass(slots=True)
class CentroidalProblem:
    """The QP of one tick and the maps from its solution back to the world.

    A problem's arrays are its own, except C, which problems of the same
    contact modes and sizes share (read-only).

    Attributes:
        P: Hessian (n, n), symmetric positive definite.
        q: Linear term (n,).
        A: Newton-Euler rows (6, n): force (3), then moment about the origin (3).
        b: (6,), N and N m.
        C: Inequality rows (n_in, n): the contacts' rows in order, then the CoM box.
        l: Lower bounds (n_in,), -inf for none.
        u: Upper bounds (n_in,), +inf for none.
        contacts: The contacts, in variable order.
        slices: Each contact's slice of x.
        wrench_map: M (6 N_c, n): the contacts' world wrenches about their
            contact points (force, torque; contact after contact) are M x + m.
        wrench_offset: m (6 N_c,).
        contact_rows: Number of contact rows in C (the CoM box follows).
        settings: Mass, gravity, CoM height, box and weights.
        com_des: Desired CoM (x, y), m.
        infeasible_reason: Why the problem has no solution before any solve
            (a prescribed normal force outside its bounds), or None.
        radius_column: Index of rho = m g r, the Chebyshev radius scaled to
            a moment (N m), in a problem of :mod:`.chebyshev`; None otherwise.
        layout: What problems of the same rows share (C itself when None):
            the base problem's C for a problem of :mod:`.chebyshev`.
    """

    P: Array
    q: Array
    A: Array
    b: Array
    C: Array
    l: Array  # noqa: E741 (the QP's name)
    u: Array
    contacts: tuple[Contact, ...]
    slices: tuple[slice, ...]
    wrench_map: Array
    wrench_offset: Array
    contact_rows: int
    settings: CentroidalSettings
    com_des: Array
    infeasible_reason: str | None = None
    radius_column: int | None = None
    layout: object = None

    @property
    def layout_key(self) -> object:
        """The object that problems of the same rows share (an active set's indices hold)."""
        return self.C if self.layout is None else self.layout

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.P.shape[0])

    @property
    def names(self) -> tuple[str, ...]:
        """The contacts' names, in variable order."""
        return tuple(c.name for c in self.contacts)

    def com(self, x: ArrayLike) -> Array:
        """Return the CoM (x, y, z) of a point x, m."""
        gx, gy = np.asarray(x)[-2:].tolist()
        mg = self.settings.weight
        return np.array((gx / mg, gy / mg, self.settings.com_height))

    def radius(self, x: ArrayLike) -> float:
        """Return the Chebyshev radius r of a point x, m (NaN without a radius variable)."""
        if self.radius_column is None:
            return math.nan
        return float(np.asarray(x)[self.radius_column]) / self.settings.weight

    def wrenches(self, x: ArrayLike) -> dict[str, Wrench]:
        """Return each contact's world wrench about its contact point at a point x."""
        w = self.wrench_map @ np.asarray(x, dtype=float)
        w += self.wrench_offset
        parts = list(w.reshape(-1, 3))  # force, torque, contact after contact
        return {c.name: Wrench(parts[2 * i], parts[2 * i + 1]) for i, c in enumerate(self.contacts)}

    def objective(self, x: ArrayLike) -> float:
        """Return 1/2 x'Px + q'x."""
        xx = np.asarray(x, dtype=float)
        return float(0.5 * xx @ self.P @ xx + self.q @ xx)

    def violation(self, x: ArrayLike) -> tuple[float, float]:
        """Return (max |Ax - b|, largest violation of l <= Cx <= u, >= 0) at a point x."""
        xx = np.asarray(x, dtype=float)
        eq = float(np.max(np.abs(self.A @ xx - self.b)))
        cx = self.C @ xx
        ineq = max(0.0, float(np.max(cx - self.u)), float(np.max(self.l - cx)))
        return eq, ineq

    def one_sided(self) -> tuple[Array, Array]:
        """Return (G, h) with Gx <= h equivalent to l <= Cx <= u (finite bounds only)."""
        upper = np.isfinite(self.u)
        lower = np.isfinite(self.l)
        G = np.vstack([self.C[upper], -self.C[lower]])
        h = np.concatenate([self.u[upper], -self.l[lower]])
        return G, h


def _number(settings: CentroidalSettings, label: str) -> float:
    """Set ``label`` to its value as a float and return it; raise InputError unless finite."""
    value = getattr(settings, label)
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not math.isfinite(number):
        unit = ", m" if label == "com_height" else " > 0"
        raise InputError(f"{label} must be a finite number{unit}; got {value!r}", field=label)
    object.__setattr__(settings, label, number)
    return number


def check_contacts(contacts: Sequence[Contact]) -> None:
    """Raise InputError unless there is at least one contact and the names are unique."""
    if not contacts:
        raise InputError("the centroidal QP needs at least one contact", field="contact")
    names = [c.name for c in contacts]
    if len(set(names)) != len(names):
        dup = sorted({x for x in names if names.count(x) > 1})
        raise InputError(
            f"duplicate contact names: {', '.join(dup)}; names must be unique", field="contact"
        )


def check_com_des(com_des: ArrayLike) -> tuple[float, float]:
    """Return the desired CoM (x, y), m; raise InputError unless two finite numbers."""
    try:
        x, y = (float(v) for v in com_des)  # type: ignore[union-attr, arg-type]
    except (TypeError, ValueError):
        x = y = math.nan
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(
            f"com_des must be two finite numbers (x, y), m; got {np.asarray(com_des).tolist()}",
            field="com_des",
        )
    return x, y
