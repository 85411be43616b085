"""The centroidal QP (the paper's Sec. III-D): CoM and contact wrenches in static equilibrium.

Modules: :mod:`.problem` (the matrices and their maps back to the world),
:mod:`.modes` (one block per contact mode), :mod:`.build` (from scratch per
tick), :mod:`.backends` (proxsuite, daqp, quadprog behind one signature),
:mod:`.active_set` (the certified KKT point of an active set; the polish),
:mod:`.feasibility` (the LP's verdict), :mod:`.result` (status, residuals)
and :mod:`.qp` (the object a controller keeps). docs/centroidal-qp.md has
the derivation.
"""

from balance_sim.balance.centroidal.backends import Solution
from balance_sim.balance.centroidal.build import build_problem
from balance_sim.balance.centroidal.feasibility import lp_feasible
from balance_sim.balance.centroidal.problem import (
    DEFAULT_COM_WEIGHT,
    CentroidalProblem,
    CentroidalSettings,
)
from balance_sim.balance.centroidal.qp import CentroidalQP, ComTarget
from balance_sim.balance.centroidal.result import (
    RESIDUAL_TOL,
    CentroidalResiduals,
    CentroidalResult,
    QPStatus,
    contact_residuals,
)

__all__ = [
    "DEFAULT_COM_WEIGHT",
    "RESIDUAL_TOL",
    "CentroidalProblem",
    "CentroidalQP",
    "CentroidalResiduals",
    "CentroidalResult",
    "CentroidalSettings",
    "ComTarget",
    "QPStatus",
    "Solution",
    "build_problem",
    "contact_residuals",
    "lp_feasible",
]
