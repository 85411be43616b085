"""Mode switches of a scheduled contact: how smooth each switch is (arrays in, numbers out).

A hand with a schedule (:mod:`balance_sim.control.schedule`) logs its mode per
tick (``ctl/<contact>/mode``, :data:`~balance_sim.control.schedule.MODE_CODES`).
A switch is a tick whose mode differs from the tick before. Around each
switch, within :data:`SWITCH_WINDOW_S`:

- the palm's measured normal force should not jump: the largest
  |f(t) - f(t_s)| over the window;
- the centroidal QP's raw CoM target should not step: its largest change
  from one tick to the next over the window (a QP whose wrench targets jump
  moves it by several centimetres in one tick);

and while the contact is fixed after a move, static friction should hold it:
the palm's largest distance, in the wall plane, from where the phase started,
over the phase's ticks in the force hold (the palm leaves the wall after it).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.control.schedule import MODE_CODES
from balance_sim.metrics.push import hold_mask

FloatArray = NDArray[np.float64]

#: Half-width of the window round a switch, s (the issue's 0.1 s).
SWITCH_WINDOW_S = 0.1


@dataclass(frozen=True)
class SwitchFigures:
    """A scheduled contact's switching figures (NaN where there was no switch).

    Attributes:
        mode_switches: Number of mode changes during the run.
        switch_force_jump_max_N: Largest change of the measured normal force
            within :data:`SWITCH_WINDOW_S` of a switch, N.
        switch_com_step_max_m: Largest tick-to-tick change of the QP's raw
            CoM target within the same windows, m.
        fixed_drift_max_m: Largest distance of the palm (ground truth, wall
            plane) from where it was when a fixed or prescribed phase after a
            move started, over that phase's ticks in the hold, m.
    """

    mode_switches: int
    switch_force_jump_max_N: float
    switch_com_step_max_m: float
    fixed_drift_max_m: float


def switch_figures(
    t: FloatArray,
    mode: FloatArray,
    force: FloatArray,
    com_raw_xy: FloatArray,
    palm_yz: FloatArray,
    hold: NDArray[np.bool_],
    window: float = SWITCH_WINDOW_S,
) -> SwitchFigures:
    """Compute a scheduled contact's switching figures.

    Args:
        t: Tick times, s.
        mode: The contact's logged mode code per tick.
        force: Its measured normal force, N.
        com_raw_xy: The QP's raw CoM target (x, y), (n, 2), m.
        palm_yz: The palm's ground-truth position in the wall plane, (n, 2), m.
        hold: The ticks of the hand's force hold.
        window: Half-width of the window round a switch, s.
    """
    t, mode, force = (np.asarray(a, dtype=float) for a in (t, mode, force))
    com, palm = np.asarray(com_raw_xy, dtype=float), np.asarray(palm_yz, dtype=float)
    switches = np.flatnonzero(np.diff(mode) != 0) + 1
    if len(switches) == 0:
        return SwitchFigures(0, math.nan, math.nan, math.nan)
    jump = step = 0.0
    com_step = np.r_[0.0, np.linalg.norm(np.diff(com, axis=0), axis=1)]
    for i in switches:
        near = np.abs(t - t[i]) <= window + 1e-9
        jump = max(jump, float(np.nanmax(np.abs(force[near] - force[i]))))
        step = max(step, float(np.nanmax(com_step[near & (np.arange(len(t)) > 0)])))
    drift = math.nan
    moved = False
    bounds = [*switches.tolist(), len(t)]
    for a, b in itertools.pairwise(bounds):
        if mode[a] == MODE_CODES["sliding"]:
            moved = True
        elif moved and hold[a]:
            held = palm[a:b][np.asarray(hold[a:b], dtype=bool)]
            d = float(np.max(np.linalg.norm(held - palm[a], axis=1)))
            drift = d if math.isnan(drift) else max(drift, d)
    return SwitchFigures(len(switches), jump, step, drift)


def hand_switch_figures(
    t: FloatArray, column: Callable[[str], FloatArray], name: str, telemetry: str, peak: float
) -> dict[str, float]:
    """Return a scheduled hand's :class:`SwitchFigures` from a run's columns, as a dict.

    Args:
        t: Tick times, s.
        column: The series' column by name.
        name: The hand contact's name (its ``hand/<name>/...`` columns).
        telemetry: Its telemetry prefix: "" for the first hand, ``"<name>/"``
            for another (``ctl/<prefix>mode``).
        peak: Its profile's peak force, N.
    """
    target = column(f"hand/{name}/force_target")
    fig = switch_figures(
        t,
        column(f"ctl/{telemetry}mode"),
        column(f"hand/{name}/force_measured"),
        np.column_stack([column("ctl/com_raw_x"), column("ctl/com_raw_y")]),
        np.asarray(column(f"hand/{name}/palm_gt"))[:, 1:],
        hold_mask(target, peak),
    )
    return asdict(fig)
