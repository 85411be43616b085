"""The regression suite's baselines file (``scenarios/baselines.toml``): its model and I/O.

A metric passes when ``|value - baseline| <= tol + rel * |baseline|`` (NaN
matches NaN only); the run's status and whether it met its scenario's
success criteria must match exactly; ``state_sha256`` is reported, not
compared (bit-identity holds only on the same machine and library builds).
``[variants.<scenario>]`` gives a scenario one case per variant, each with its
overrides. ``balance-sim regress --update`` rewrites the values and keeps the
tolerances (:func:`balance_sim.regress.compare.updated_baselines`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

from balance_sim.exceptions import InputError
from balance_sim.metrics import STATUSES
from balance_sim.outputs import write_text_atomic
from balance_sim.scenario import SCENARIO_DIR
from balance_sim.validation import load_toml, validate

#: The committed baselines file.
BASELINES_FILE = SCENARIO_DIR / "baselines.toml"

#: Wall-clock figures: measured, never compared (they depend on the machine's load).
TIMING_METRICS = frozenset({"realtime_factor", "tick_us_median", "qp_us_median"})

#: Tolerances given to a metric the first time ``--update`` records it (the
#: file's ``[defaults]`` overrides them). Absolute ``tol`` in the metric's unit
#: plus ``rel`` times the baseline: wide enough for another CPU's rounding
#: (the closed loop amplifies the last bits over 17 s), narrow enough to
#: catch a change a user would see in the paper's figures.
DEFAULT_TOLERANCES: dict[str, tuple[float, float]] = {
    "duration_s": (0.005, 0.0),  # one control tick: a run that ends early
    "hold_force_mean_N": (0.5, 0.0),
    "hold_force_rmse_N": (0.3, 0.0),
    "max_sustained_force_N": (1.0, 0.0),
    "max_flat_footed_force_N": (1.0, 0.0),
    "com_lag_s": (0.02, 0.0),
    "com_tracking_lag_s": (0.01, 0.0),  # two ticks
    "com_hysteresis_m": (0.003, 0.0),
    "com_shift_at_target_m": (0.005, 0.0),
    "com_force_correlation": (0.01, 0.0),
    "max_foot_tilt_deg": (0.05, 0.1),
    "max_foot_slip_m": (0.0005, 0.1),
    "observer_com_error_max_m": (0.001, 0.1),
    # the palm's force loop identified on the ramp (metrics/force_loop.py)
    "force_loop_stiffness_N_per_m": (0.0, 0.05),
    # the stand experiment's figures
    "foot_force_error": (0.002, 0.0),
    "max_base_drift_m": (0.0005, 0.1),
    "com_height_m": (0.001, 0.0),
}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]


class ToleranceSpec(_Strict):
    """Allowed deviation: ``tol + rel * |baseline|``.

    Attributes:
        tol: Absolute, in the metric's unit.
        rel: Relative to the baseline's magnitude.
    """

    tol: NonNegative = 0.0
    rel: NonNegative = 0.0

    def allowed(self, baseline: float) -> float:
        """Return the allowed |value - baseline| for a finite baseline."""
        return self.tol + self.rel * abs(baseline)


class MetricBaseline(ToleranceSpec):
    """A metric's baseline value (NaN allowed: the metric is undefined) and tolerance."""

    value: float


class CaseBaseline(_Strict):
    """What a case produced when its baseline was recorded.

    Attributes:
        status: The run's status (compared exactly).
        success: Whether the run met its scenario's success criteria (exactly).
        state_sha256: Hash of its state trajectory (reported, not compared).
        wall_s: Wall-clock time of the case when recorded, s: never compared,
            only used to start the longest cases first.
        metrics: Metric name -> baseline and tolerance.
    """

    status: Annotated[str, Field(min_length=1)]
    success: bool | None = None
    state_sha256: str | None = None
    wall_s: NonNegative | None = None
    metrics: dict[str, MetricBaseline] = Field(default_factory=dict)


class Baselines(_Strict):
    """The whole baselines file.

    Attributes:
        defaults: Tolerances of metrics recorded for the first time.
        variants: Scenario name -> variant name -> scenario overrides
            (dotted keys, as ``load_scenario`` takes them).
        cases: Case name -> its baseline.
    """

    defaults: dict[str, ToleranceSpec] = Field(default_factory=dict)
    variants: dict[str, dict[str, dict[str, Any]]] = Field(default_factory=dict)
    cases: dict[str, CaseBaseline] = Field(default_factory=dict)

    def tolerance(self, metric: str) -> ToleranceSpec:
        """Return the default tolerance of a metric (file first, then built-in)."""
        if metric in self.defaults:
            return self.defaults[metric]
        tol, rel = DEFAULT_TOLERANCES.get(metric, (0.0, 0.0))
        return ToleranceSpec(tol=tol, rel=rel)

    def tracked(self) -> list[str]:
        """Return the metrics a new case's baseline records, in order."""
        return list(dict.fromkeys([*DEFAULT_TOLERANCES, *self.defaults]))


def load_baselines(path: str | Path = BASELINES_FILE) -> Baselines:
    """Read and validate a baselines file; a missing file is an empty one.

    Raises:
        InputError: naming the file and the field.
    """
    p = Path(path)
    if not p.exists():
        return Baselines()
    baselines = validate(Baselines, load_toml(p), p)
    for name, case in baselines.cases.items():
        if case.status not in STATUSES:
            raise InputError(
                f"'{case.status}' is not a run status; allowed: {', '.join(STATUSES)}",
                field=f"cases.{name}.status",
                source=str(p),
            )
    return baselines


def _toml_key(key: str) -> str:
    bare = key.replace("_", "").replace("-", "").isalnum() and key.isascii()
    return key if bare else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, Mapping):
        inner = ", ".join(f"{_toml_key(str(k))} = {_toml_value(v)}" for k, v in value.items())
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise InputError(f"cannot write {type(value).__name__} to the baselines file")


HEADER = """\
# Baselines of the regression suite (`balance-sim regress`, see docs/ci.md).
#
# [defaults]: the tolerance a metric gets when `--update` records it for the
#   first time: |value - baseline| <= tol + rel * |baseline|.
# [variants.<scenario>]: one case per variant, with scenario overrides
#   (dotted keys, as on the command line of `run`).
# [cases.<case>]: status and success (compared exactly), state_sha256
#   (reported only: bit-identical on the same machine and builds) and the
#   metrics with their value and tolerance.
#
# `balance-sim regress --update` rewrites the values and keeps the tolerances;
# edit the tolerances by hand. This file is rewritten whole (comments other
# than this header are not kept).
"""


def dump_baselines(baselines: Baselines) -> str:
    """Return the TOML text of a baselines file (the header, then the tables)."""
    lines = [HEADER]
    if baselines.defaults:
        lines.append("[defaults]")
        for name, spec in baselines.defaults.items():
            lines.append(f"{_toml_key(name)} = {_toml_value(spec.model_dump())}")
        lines.append("")
    for scenario, variants in baselines.variants.items():
        lines.append(f"[variants.{_toml_key(scenario)}]")
        for variant, overrides in variants.items():
            lines.append(f"{_toml_key(variant)} = {_toml_value(overrides)}")
        lines.append("")
    for name in sorted(baselines.cases):
        case = baselines.cases[name]
        lines.append(f"[cases.{_toml_key(name)}]")
        lines.append(f"status = {_toml_value(case.status)}")
        if case.success is not None:
            lines.append(f"success = {_toml_value(case.success)}")
        if case.state_sha256 is not None:
            lines.append(f"state_sha256 = {_toml_value(case.state_sha256)}")
        if case.wall_s is not None:
            lines.append(f"wall_s = {_toml_value(case.wall_s)}")
        if case.metrics:
            lines.append(f"[cases.{_toml_key(name)}.metrics]")
            for metric, b in case.metrics.items():
                entry = {"value": b.value, "tol": b.tol, "rel": b.rel}
                lines.append(f"{_toml_key(metric)} = {_toml_value(entry)}")
        lines.append("")
    return "\n".join(lines)


def write_baselines(baselines: Baselines, path: str | Path = BASELINES_FILE) -> Path:
    """Write a baselines file atomically (a temporary file renamed into place)."""
    return write_text_atomic(Path(path), dump_baselines(baselines))
