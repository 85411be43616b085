"""The CoM's margin in the exact CoM support area over a run.

Each control tick the centroidal-QP strategy records ``ctl/csa_margin_m``:
the signed distance, m, from the CoM the QP commands (before the
controller's smoothing filter) to the boundary of the exact region of that
tick's contacts (:mod:`balance_sim.balance.equilibrium_lp`'s projection),
positive inside, negative outside, -inf when the region is empty, and NaN
at the ticks where it was not sampled (the centroid target samples it every
:data:`balance_sim.control.com_strategy.MARGIN_TICKS` ticks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class MarginFigures:
    """The margin figures of metrics.json.

    Attributes:
        csa_margin_min_m: The smallest signed margin over the ticks that have
            an exact region, m (< 0: the commanded CoM left the region).
        csa_margin_min_t_s: When it occurred, s.
        csa_margin_empty_ticks: Ticks whose exact region was empty.
    """

    csa_margin_min_m: float
    csa_margin_min_t_s: float
    csa_margin_empty_ticks: int


def margin_figures(t: ArrayLike, margin: ArrayLike) -> MarginFigures:
    """Return the margin figures of a series' times (s) and signed margins.

    Margins in m: -inf where the region was empty, NaN where it was not sampled.
    """
    tt = np.asarray(t, dtype=float)
    m = np.asarray(margin, dtype=float)
    known = np.isfinite(m)
    empty = int(np.count_nonzero(np.isneginf(m)))
    if not np.any(known):
        return MarginFigures(math.nan, math.nan, empty)
    i = int(np.flatnonzero(known)[np.argmin(m[known])])
    return MarginFigures(float(m[i]), float(tt[i]), empty)
