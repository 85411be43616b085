"""A scheduled sole's figures: how far and how well it slid, and the other sole's slip.

A scheduled sole (:mod:`balance_sim.control.sole_schedule`) logs its mode
(``ctl/<contact>/mode``), its planned position on the floor
(``ctl/<contact>/path_x``, ``path_y``) and its given normal force
(``ctl/<contact>/fz_given``, NaN while fixed); the recording has each sole's
ground-truth position (``rf_pos``, ``lf_pos``) and vertical force (``rf_fz``,
``lf_fz``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.control.schedule import MODE_CODES
from balance_sim.metrics.push import force_tracking
from balance_sim.metrics.switching import switch_figures

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SoleSlideFigures:
    """A scheduled sole's figures (NaN when it never slid).

    Attributes:
        foot_slide_distance_m: Horizontal distance from where the sole stood
            at the start to where it stands at the end, m.
        foot_slide_target_m: The same for its planned position, m.
        foot_path_rmse_m: RMS horizontal distance between the sole and its
            planned position over its sliding ticks, m.
        foot_slide_force_mean_N: Mean measured normal force over its sliding ticks, N.
        foot_slide_force_rmse_N: RMS of measured minus given normal force, same ticks, N.
    """

    foot_slide_distance_m: float
    foot_slide_target_m: float
    foot_path_rmse_m: float
    foot_slide_force_mean_N: float
    foot_slide_force_rmse_N: float


def sole_slide_figures(
    mode: FloatArray, position: FloatArray, path: FloatArray, fz: FloatArray, fz_given: FloatArray
) -> SoleSlideFigures:
    """Compute a scheduled sole's figures.

    Args:
        mode: Its mode code per tick (:data:`~balance_sim.control.schedule.MODE_CODES`).
        position: Its ground-truth position, (n, 3) or (n, 2), m.
        path: Its planned position (x, y), (n, 2), m.
        fz: Its measured vertical force, N.
        fz_given: The normal force the controller gave it, N (NaN while fixed).
    """
    xy = np.asarray(position, dtype=float)[:, :2]
    path = np.asarray(path, dtype=float)
    sliding = np.asarray(mode) == MODE_CODES["sliding"]
    if not np.any(sliding):
        return SoleSlideFigures(*([math.nan] * 5))
    distance = float(np.linalg.norm(xy[-1] - xy[0]))
    target = float(np.linalg.norm(path[-1] - path[0]))
    err = np.linalg.norm(xy[sliding] - path[sliding], axis=1)
    mean, rmse = force_tracking(np.asarray(fz, dtype=float), np.asarray(fz_given), sliding)
    return SoleSlideFigures(distance, target, float(np.sqrt(np.mean(err**2))), mean, rmse)


def other_soles_slip(positions: dict[str, FloatArray], moved: set[str]) -> float:
    """Return the largest horizontal displacement from its start of a sole not in ``moved``, m."""
    slips = [
        float(np.max(np.linalg.norm(np.asarray(p)[:, :2] - np.asarray(p)[0, :2], axis=1)))
        for name, p in positions.items()
        if name not in moved
    ]
    return max(slips) if slips else math.nan


def sole_figures(
    t: FloatArray,
    column: Callable[[str], FloatArray],
    name: str,
    prefix: str,
    hold: NDArray[np.bool_],
) -> dict[str, float]:
    """Return a scheduled sole's figures and its switches, from a run's columns.

    Args:
        t: Tick times, s.
        column: The series' column by name.
        name: The sole contact's name.
        prefix: Its recording prefix ("rf" or "lf").
        hold: The ticks of the hand's force hold (for the drift after its move).
    """
    mode = column(f"ctl/{name}/mode")
    pos = column(f"{prefix}_pos")
    path = np.column_stack([column(f"ctl/{name}/path_x"), column(f"ctl/{name}/path_y")])
    fz = column(f"{prefix}_fz")
    out = asdict(sole_slide_figures(mode, pos, path, fz, column(f"ctl/{name}/fz_given")))
    com = np.column_stack([column("ctl/com_raw_x"), column("ctl/com_raw_y")])
    switches = asdict(switch_figures(t, mode, fz, com, np.asarray(pos)[:, :2], hold))
    out.update({f"foot_{k}": v for k, v in switches.items()})
    return out
