"""The ``hands`` table of metrics.json: each hand contact's force figures (arrays in, numbers out).

A hand's columns in the series (:mod:`balance_sim.recording`):
``hand/<contact>/force_target``, ``hand/<contact>/force_measured`` (N) and
``hand/<contact>/palm_gt`` (m). Its hold is the ticks where its own target is
at its own profile's peak (:func:`~balance_sim.metrics.push.hold_mask`).

Statics with several hands: horizontal wall forces F_i at heights h_i above
the soles move the CoM that balances them forward by sum_i h_i F_i / (m g)
(:func:`predicted_com_shift_hands`; one hand: h F / (m g)).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.metrics.push import force_tracking, hold_mask

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class HandFigures:
    """One hand's figures.

    Attributes:
        target_force_N: Its profile's peak, N.
        hold_force_mean_N: Mean measured normal force over its hold, N.
        hold_force_rmse_N: RMS of measured minus target over its hold, N.
        hand_height_m: Its palm's mean height above the soles while its
            target is above 0 (ground truth), m; NaN when it never pushed.
    """

    target_force_N: float
    hold_force_mean_N: float
    hold_force_rmse_N: float
    hand_height_m: float


def hand_figures(
    target: FloatArray, measured: FloatArray, palm_z: FloatArray, peak: float, sole_z: float
) -> HandFigures:
    """Compute one hand's figures.

    Args:
        target: Its desired normal force per tick, N.
        measured: Its measured normal force per tick, N.
        palm_z: Its palm's ground-truth height per tick, world, m.
        peak: Its profile's peak force, N.
        sole_z: The soles' height at the start, m.
    """
    target, measured = np.asarray(target, dtype=float), np.asarray(measured, dtype=float)
    hold = hold_mask(target, peak) if peak > 0 else np.zeros(len(target), dtype=bool)
    mean, rmse = force_tracking(measured, target, hold)
    pushing = target > 0
    height = float(np.mean(np.asarray(palm_z)[pushing])) - sole_z if np.any(pushing) else np.nan
    return HandFigures(peak, mean, rmse, height)


def predicted_com_shift_hands(
    mass: float, gravity: float, forces: Sequence[float], heights: Sequence[float]
) -> float:
    """Return the forward CoM shift that balances wall forces F_i at heights h_i, m.

    sum_i h_i F_i / (m g).
    """
    moment = sum(h * f for h, f in zip(heights, forces, strict=True))
    return moment / (mass * gravity)


def hands_table(
    column: Callable[[str], FloatArray],
    hands: Sequence[tuple[str, float]],
    sole_z: float,
    sliding: Callable[[str], dict[str, float]] | None = None,
) -> dict[str, dict[str, float]]:
    """Return the ``hands`` table: contact name -> its figures.

    Args:
        column: The series' column by name.
        hands: Each hand contact's (name, profile peak N), the first hand's first.
        sole_z: The soles' height at the start, m.
        sliding: A sliding hand's wiping figures by contact name (None: no
            hand slides); only the names it answers for get them.
    """
    out: dict[str, dict[str, float]] = {}
    for name, peak in hands:
        fig = hand_figures(
            column(f"hand/{name}/force_target"),
            column(f"hand/{name}/force_measured"),
            np.asarray(column(f"hand/{name}/palm_gt"))[:, 2],
            peak,
            sole_z,
        )
        out[name] = asdict(fig)
        if sliding is not None:
            out[name].update(sliding(name))
    return out
