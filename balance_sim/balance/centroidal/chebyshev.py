"""The centroidal QP with a Chebyshev-centre objective: the CoM of largest margin.

The follow-up paper (Samadi et al., RA-L 2021) adds a radius r and asks
every inequality row to hold for a ball of CoM positions of radius r about
the CoM. In the QP of :mod:`.build` the CoM enters the rows only through
Newton-Euler, so the equality is eliminated first: a shift d of gamma =
m g c is taken by the fixed contacts' free wrench variables, dz = K d, K the
least change in the metric ||df||^2 + ||dtau||^2 / L^2 (L the root mean
square distance of the fixed contacts to their mean, at least
:data:`MIN_LEVER`) that keeps Newton-Euler, A_z K = -A_gamma; the other
contacts' wrenches are held. Row i, l_i <= C_i x <= u_i, then reads, with
g_i = C_i^z K + C_i^gamma its coefficients on gamma and rho = m g r,

    C_i x + ||g_i|| rho <= u_i,    C_i x - ||g_i|| rho >= l_i,

the CoM box included (g the unit vector), and rho >= 0. Every CoM within r
of the solution's is then balanced by the solution's wrenches plus K d: the
ball lies inside the exact region (a lower bound on its Chebyshev radius,
equal to it when the equality fixes the wrenches, e.g. one fixed contact).

The cost is the QP's minus w_r r: the radius is maximised. (The authors'
released code adds +w_r r, which a minimiser drives to r = 0.) The CoM
term w_c ||gamma - m g c_des||^2 weighs against it: with a small w_c
(1 m^-2) the radius decides the CoM and the desired CoM only breaks ties
between centres of equal radius; with the controller's w_c (1e4 m^-2) the
CoM stays within a millimetre of its desired one (the exact region's
Chebyshev centre, :func:`~balance_sim.balance.support_area.desired_com`) and
the radius chooses the wrenches that keep the largest margin to every row.
``x = (z, rho, gamma)``: the CoM stays last, so
:meth:`~.problem.CentroidalProblem.com` reads it as before.
"""

from __future__ import annotations

import math

import numpy as np

from balance_sim.balance.centroidal.problem import Array, CentroidalProblem
from balance_sim.balance.contact import ContactMode

#: w_r, m^-1: the radius's weight, large enough that the radius reaches its
#: largest value (tests/balance/centroidal/test_chebyshev.py compares it with
#: an LP on the same rows) against the tie-breaking terms.
DEFAULT_RADIUS_WEIGHT = 1e6
#: Smallest lever L of the adjustment's metric, m.
MIN_LEVER = 0.01
#: Where the radius term alone would peak, m: the curvature on rho,
#: w_r / (FAR_RADIUS (m g)^2), keeps the Hessian positive definite and the
#: KKT systems well conditioned, and moves no bound optimum (a region's
#: radius is under 0.5 m).
FAR_RADIUS = 10.0
#: Largest Newton-Euler residual of the adjustment, per unit of gamma: above
#: it the fixed contacts cannot take a CoM shift and r is held at 0.
ADJUSTMENT_TOL = 1e-9


def adjustment(problem: CentroidalProblem) -> Array | None:
    """Return K (n_z, 2), the fixed contacts' wrench change per unit shift of gamma.

    None when the fixed contacts cannot balance a CoM shift (no fixed
    contact, or too few free components).
    """
    nz = problem.n - 2
    weights = np.zeros(nz)
    fixed = [
        (c, sl)
        for c, sl in zip(problem.contacts, problem.slices, strict=True)
        if c.mode is ContactMode.FIXED
    ]
    if not fixed:
        return None
    points = np.array([c.position for c, _ in fixed])
    lever = math.sqrt(float(np.mean(np.sum((points - points.mean(axis=0)) ** 2, axis=1))))
    lever = max(lever, MIN_LEVER)
    for _, sl in fixed:
        weights[sl] = (1.0, 1.0, 1.0, lever**-2, lever**-2, lever**-2)
    cols = np.flatnonzero(weights)
    Az, Ag = problem.A[:, cols], problem.A[:, nz:]
    Hinv = 1.0 / weights[cols]
    S = (Az * Hinv) @ Az.T
    lam = np.linalg.lstsq(S, -Ag, rcond=None)[0]
    Kc = Hinv[:, None] * (Az.T @ lam)
    if np.max(np.abs(Az @ Kc + Ag)) > ADJUSTMENT_TOL:
        return None
    K = np.zeros((nz, 2))
    K[cols] = Kc
    return K


def chebyshev_problem(
    problem: CentroidalProblem, radius_weight: float = DEFAULT_RADIUS_WEIGHT
) -> CentroidalProblem:
    """Return the Chebyshev problem of a problem of :func:`~.build.build_problem`.

    Args:
        problem: The tick's QP (its CoM the last two variables).
        radius_weight: w_r, m^-1 (> 0).
    """
    n = problem.n
    nz = n - 2
    mg = problem.settings.weight
    K = adjustment(problem)
    gamma_coef = problem.C[:, :nz] @ K + problem.C[:, nz:] if K is not None else problem.C[:, nz:]
    norms = np.linalg.norm(gamma_coef, axis=1)
    rows: list[Array] = []
    lo: list[float] = []
    hi: list[float] = []
    contact_rows = 0
    for i in range(problem.C.shape[0]):
        for sign, bound in ((1.0, problem.u[i]), (-1.0, problem.l[i])):
            if not math.isfinite(bound):
                continue
            rows.append(np.concatenate([problem.C[i, :nz], [sign * norms[i]], problem.C[i, nz:]]))
            lo.append(-math.inf if sign > 0 else bound)
            hi.append(bound if sign > 0 else math.inf)
        if i + 1 == problem.contact_rows:
            contact_rows = len(rows)
    rows.append(np.eye(1, n + 1, nz)[0])  # rho >= 0 (= 0 when no adjustment exists)
    lo.append(0.0)
    hi.append(math.inf if K is not None else 0.0)
    P = np.insert(np.insert(problem.P, nz, 0.0, axis=0), nz, 0.0, axis=1)
    P[nz, nz] = radius_weight / (FAR_RADIUS * mg**2)
    q = np.insert(problem.q, nz, -radius_weight / mg)
    return CentroidalProblem(
        P=P,
        q=q,
        A=np.insert(problem.A, nz, 0.0, axis=1),
        b=problem.b.copy(),
        C=np.array(rows),
        l=np.array(lo),
        u=np.array(hi),
        contacts=problem.contacts,
        slices=problem.slices,
        wrench_map=np.insert(problem.wrench_map, nz, 0.0, axis=1),
        wrench_offset=problem.wrench_offset,
        contact_rows=contact_rows,
        settings=problem.settings,
        com_des=problem.com_des,
        infeasible_reason=problem.infeasible_reason,
        radius_column=nz,
        layout=problem.layout_key,
    )
