"""One contact's block of the centroidal QP, by mode, in its contact frame.

Each mode writes the local wrench w = (f, tau) (contact frame, torque about
the contact point) as w = E z + e, with z the components the mode leaves
free, and keeps w in its set with rows l <= C z <= u
(:class:`~balance_sim.balance.contact.ContactMode`; docs/centroidal-qp.md):

- fixed: z = w (6); the 16 rows of the wrench cone U w <= 0
  (:func:`~balance_sim.balance.wrench_cone.cone_rows_local`) and
  f_min <= f_z <= f_max;
- prescribed: z = (f_x, f_y, tau_x, tau_y, tau_z) (5), f_z = N substituted
  (e = N e_z); the cone's rows with that f_z, U_z z <= -N U[:, f_z];
- sliding: z = (tau_x, tau_y) (2). The force is N (e_z - mu s), kinetic
  friction against the unit sliding direction s = (s_x, s_y) in the
  surface, and the yaw torque of corner forces with that friction is
  tau_z = mu (s_x tau_x + s_y tau_y) (E's last row); the CoP stays in the
  patch: |tau_x| <= Y N, |tau_y| <= X N.

:class:`ModeBlock` holds what depends on the contact's mode, size,
friction and force bounds only (the rows, E without the sliding row, the
bounds as l0 + N l1 and u0 + N u1); :func:`tick_parameters` gives what
changes with N and s.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.wrench_cone import CONE_ROWS, cone_rows_local

Array = NDArray[np.float64]

#: Components of the local wrench a prescribed contact leaves free (all but f_z).
_PRESCRIBED_FREE = (0, 1, 3, 4, 5)


@dataclass(frozen=True, eq=False)
class ModeBlock:
    """What a contact's block owes to its mode, size, friction and force bounds.

    Attributes:
        mode: The contact mode.
        E: (6, k) local wrench from the free variables (a sliding
            contact's last row, from :func:`tick_parameters`, left zero).
        C: (r, k) rows on z.
        l0: (r,) lower bounds at N = 0, -inf for none (N or N m).
        u0: (r,) upper bounds at N = 0, +inf for none.
        l1: (r,) change of the lower bounds per newton of normal force (m or 1).
        u1: (r,) the same for the upper bounds.
    """

    mode: ContactMode
    E: Array
    C: Array
    l0: Array
    u0: Array
    l1: Array
    u1: Array

    @property
    def size(self) -> int:
        """Free variables, k."""
        return int(self.E.shape[1])


def block_key(contact: Contact) -> tuple[ContactMode, float, float, float, float, float | None]:
    """Return what a contact's :class:`ModeBlock` depends on: mode, X, Y, mu, f_min, f_max.

    A fixed contact's force bounds are rows of its block; a prescribed or
    sliding contact's are checked on its normal force instead
    (:func:`normal_force_violation`).
    """
    fixed = contact.mode is ContactMode.FIXED
    return (
        contact.mode,
        contact.half_length,
        contact.half_width,
        contact.friction,
        contact.min_normal_force if fixed else 0.0,
        contact.max_normal_force if fixed else None,
    )


@lru_cache(maxsize=64)
def block(
    mode: ContactMode, X: float, Y: float, mu: float, f_min: float, f_max: float | None
) -> ModeBlock:
    """Return the block of a contact of this mode, size (X, Y, m), friction and force bounds (N)."""
    U = cone_rows_local(X, Y, mu)
    if mode is ContactMode.FIXED:
        E = np.eye(6)
        C = np.vstack([U, np.eye(6)[2]])  # the cone, then f_z
        l0 = np.full(CONE_ROWS + 1, -np.inf)
        l0[CONE_ROWS] = f_min
        u0 = np.zeros(CONE_ROWS + 1)
        u0[CONE_ROWS] = np.inf if f_max is None else f_max
        l1 = u1 = np.zeros(CONE_ROWS + 1)
    elif mode is ContactMode.PRESCRIBED:
        E = np.eye(6)[:, _PRESCRIBED_FREE]
        C = U[:, _PRESCRIBED_FREE]
        l0 = np.full(CONE_ROWS, -np.inf)
        u0 = l1 = np.zeros(CONE_ROWS)
        u1 = -U[:, 2]
    else:
        E = np.zeros((6, 2))
        E[3, 0] = E[4, 1] = 1.0
        C = np.eye(2)
        l0 = u0 = np.zeros(2)
        u1 = np.array([Y, X])
        l1 = -u1
    block = ModeBlock(mode, *(np.ascontiguousarray(a) for a in (E, C, l0, u0, l1, u1)))
    for a in (block.E, block.C, block.l0, block.u0, block.l1, block.u1):
        a.flags.writeable = False
    return block


def tick_parameters(contact: Contact) -> tuple[float, float, float]:
    """Return what a contact's block takes from this tick: (N, r_x, r_y).

    N is the prescribed or sliding normal force (0 for a fixed contact) and
    r = mu s the sliding row (0 unless sliding). The block's known wrench is
    then e = N (-r_x, -r_y, 1, 0, 0, 0), its bounds l0 + N l1 and u0 + N u1,
    and a sliding contact's last row of E is (r_x, r_y).
    """
    if contact.mode is ContactMode.FIXED:
        return (0.0, 0.0, 0.0)
    N = float(contact.normal_force or 0.0)
    if contact.mode is ContactMode.PRESCRIBED:
        return (N, 0.0, 0.0)
    s = contact.sliding_direction_local
    assert s is not None  # a sliding Contact has one
    sx, sy = s.tolist()
    return (N, contact.friction * sx, contact.friction * sy)


def normal_force_violation(contact: Contact) -> str | None:
    """Return why a prescribed or sliding contact's normal force is outside its bounds, or None."""
    if contact.mode is ContactMode.FIXED:
        return None
    N = float(contact.normal_force or 0.0)
    hi = contact.max_normal_force
    if N < contact.min_normal_force or (hi is not None and N > hi):
        return (
            f"contact '{contact.name}': normal_force {N:g} N is outside its bounds "
            f"[{contact.min_normal_force:g}, {'inf' if hi is None else format(hi, 'g')}] N"
        )
    return None
