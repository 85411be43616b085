"""The regression suite: every scenario, headless, against committed baselines.

- :mod:`~balance_sim.regress.baselines`: the baselines file
  (``scenarios/baselines.toml``) and its tolerances;
- :mod:`~balance_sim.regress.cases`: the cases (every scenario file, its
  variants, the stand experiment) and their runs, one per spawned process;
- :mod:`~balance_sim.regress.compare`: the table of metrics against baselines;
- :mod:`~balance_sim.regress.report`: regress.json and regress.md;
- :mod:`~balance_sim.regress.suite`: all of it in one call (``balance-sim regress``).
"""

from balance_sim.regress.baselines import (
    BASELINES_FILE,
    DEFAULT_TOLERANCES,
    TIMING_METRICS,
    Baselines,
    CaseBaseline,
    MetricBaseline,
    ToleranceSpec,
    dump_baselines,
    load_baselines,
    write_baselines,
)
from balance_sim.regress.cases import (
    STAND_CASE,
    Case,
    Outcome,
    discover_cases,
    run_case,
    run_cases,
    scenario_files,
    select_cases,
)
from balance_sim.regress.compare import (
    Row,
    compare,
    compare_case,
    compare_metric,
    fmt,
    stale_cases,
    updated_baselines,
)
from balance_sim.regress.report import Report
from balance_sim.regress.suite import run_suite

__all__ = [
    "BASELINES_FILE",
    "DEFAULT_TOLERANCES",
    "STAND_CASE",
    "TIMING_METRICS",
    "Baselines",
    "Case",
    "CaseBaseline",
    "MetricBaseline",
    "Outcome",
    "Report",
    "Row",
    "ToleranceSpec",
    "compare",
    "compare_case",
    "compare_metric",
    "discover_cases",
    "dump_baselines",
    "fmt",
    "load_baselines",
    "run_case",
    "run_cases",
    "run_suite",
    "scenario_files",
    "select_cases",
    "stale_cases",
    "updated_baselines",
    "write_baselines",
]
