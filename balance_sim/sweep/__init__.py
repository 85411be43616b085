"""Robustness sweeps: push-wall over a grid or a seeded sample of pushes, friction, mass, force.

- :mod:`~balance_sim.sweep.spec`: the parameters and one scenario per case;
- :mod:`~balance_sim.sweep.run`: the runs (one process each) and the summary;
- :mod:`~balance_sim.sweep.report`: sweep.json, sweep.md and sweep.png.
"""

from balance_sim.sweep.report import write_outputs
from balance_sim.sweep.run import MAX_SLIP, SweepResult, run_sweep, summarise
from balance_sim.sweep.spec import PARAMS, Param, SweepSpec, case_scenario, cases_of

__all__ = [
    "MAX_SLIP",
    "PARAMS",
    "Param",
    "SweepResult",
    "SweepSpec",
    "case_scenario",
    "cases_of",
    "run_sweep",
    "summarise",
    "write_outputs",
]
