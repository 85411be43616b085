"""A run's statuses, worst first: a run's status is the worst thing that happened in it.

- ``diverged``: MuJoCo's state became non-finite or it warned (the plant stops);
- ``fell``: the robot fell (the plant stops);
- ``impact``: the palm hit the wall before the force ramp (the run stops;
  :data:`balance_sim.metrics.IMPACT_FACTOR`);
- ``infeasible``: the centroidal QP had no solution for the asked force;
- ``lost-contact``: the palm left the wall while a force was asked;
- ``force-not-reached``: the hold's mean force missed its target by more than
  ``force.tolerance``;
- ``sensor-fault``: the controller flagged a sensor (and kept its balance);
- ``incomplete``: the run's duration ends it before its phases end;
- ``ok``.
"""

from __future__ import annotations

from typing import Final

#: Run statuses, worst first.
STATUSES: Final[tuple[str, ...]] = (
    "diverged",
    "fell",
    "impact",
    "infeasible",
    "lost-contact",
    "force-not-reached",
    "sensor-fault",
    "incomplete",
    "ok",
)


def worst(a: str, b: str) -> str:
    """Return the worse of two :data:`STATUSES`."""
    return a if STATUSES.index(a) <= STATUSES.index(b) else b
