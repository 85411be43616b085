"""Robustness sweeps: push-wall over a grid or a seeded sample of pushes, friction, any field.

- :mod:`~balance_sim.sweep.spec`: the parameters and one scenario per case;
- :mod:`~balance_sim.sweep.run`: the runs (local pool or Ray), resumable, and the summary;
- :mod:`~balance_sim.sweep.report`: sweep.json, sweep.md and sweep.png.
"""

from balance_sim.sweep.report import write_outputs
from balance_sim.sweep.run import (
    MAX_EVENTS,
    MAX_SLIP,
    SweepResult,
    case_key,
    read_stream,
    run_sweep,
    status_events,
    summarise,
    throughput,
)
from balance_sim.sweep.spec import PARAMS, Param, SweepSpec, case_scenario, cases_of

__all__ = [
    "MAX_EVENTS",
    "MAX_SLIP",
    "PARAMS",
    "Param",
    "SweepResult",
    "SweepSpec",
    "case_key",
    "case_scenario",
    "cases_of",
    "read_stream",
    "run_sweep",
    "status_events",
    "summarise",
    "throughput",
    "write_outputs",
]
