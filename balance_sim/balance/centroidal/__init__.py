"""The centroidal QP (the paper's Sec. III-D): CoM and contact wrenches in static equilibrium."""

from balance_sim.balance.centroidal._legacy import (
    DEFAULT_COM_WEIGHT,
    RESIDUAL_TOL,
    CentroidalProblem,
    CentroidalQP,
    CentroidalResiduals,
    CentroidalResult,
    QPStatus,
    SolverError,
    contact_residuals,
    desired_com,
    warm_up,
)

__all__ = [
    "DEFAULT_COM_WEIGHT",
    "RESIDUAL_TOL",
    "CentroidalProblem",
    "CentroidalQP",
    "CentroidalResiduals",
    "CentroidalResult",
    "QPStatus",
    "SolverError",
    "contact_residuals",
    "desired_com",
    "warm_up",
]
