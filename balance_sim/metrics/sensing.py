"""The sensing figures: the sensing in force and how far the observer's tilt strays.

- ``sensing``: the ``[robot.sensors]`` settings in force
  (:meth:`~balance_sim.robot.sensor_config.SensorsConfig.summary`), with the
  seed of the sensors' draws;
- ``observer_tilt_error_max_deg``: the largest angle, deg, between the
  observer's up direction in the base's axes (``ctl/base_up_x|y|z``, its
  ``R^T e_z``) and the ground truth's (``base_up_gt``) over the run: the
  error of the estimated base tilt, blind to the yaw.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_sim.logging.series import RunSeries
from balance_sim.robot.sensor_config import SensorsConfig

FloatArray = NDArray[np.float64]

#: The observer's up direction's columns in a run's series.
ESTIMATE_COLUMNS = ("ctl/base_up_x", "ctl/base_up_y", "ctl/base_up_z")


def tilt_error_deg(estimate: FloatArray, truth: FloatArray) -> FloatArray:
    """Return the angle, deg, between two rows of up directions (n, 3) (any norm).

    NaN where either row is not finite or is zero.
    """
    e, g = np.asarray(estimate, dtype=float), np.asarray(truth, dtype=float)
    dot = np.einsum("ij,ij->i", e, g)
    cross = np.linalg.norm(np.cross(e, g), axis=1)
    with np.errstate(invalid="ignore"):
        angle = np.degrees(np.arctan2(cross, dot))
    bad = ~(np.isfinite(e).all(axis=1) & np.isfinite(g).all(axis=1))
    bad |= (np.linalg.norm(e, axis=1) == 0) | (np.linalg.norm(g, axis=1) == 0)
    angle[bad] = np.nan
    return angle


def max_tilt_error_deg(series: RunSeries) -> float:
    """Return ``observer_tilt_error_max_deg`` of a run (NaN without the columns)."""
    if not all(c in series for c in (*ESTIMATE_COLUMNS, "base_up_gt")) or len(series) == 0:
        return math.nan
    estimate = np.column_stack([np.asarray(series[c], dtype=float) for c in ESTIMATE_COLUMNS])
    angle = tilt_error_deg(estimate, np.asarray(series["base_up_gt"], dtype=float))
    finite = angle[np.isfinite(angle)]
    return float(np.max(finite)) if len(finite) else math.nan


def sensing_figures(config: SensorsConfig, seed: int, series: RunSeries) -> dict[str, Any]:
    """Return the ``sensing`` table and ``observer_tilt_error_max_deg`` of a run.

    Args:
        config: The scenario's ``[robot.sensors]``.
        seed: The seed the sensors' draws used.
        series: The run's series.
    """
    table = config.summary()
    if "seed" in table:
        table["seed"] = seed
    return {"sensing": table, "observer_tilt_error_max_deg": max_tilt_error_deg(series)}
