"""A run's figures: push-wall and wiping figures from arrays, metrics.json from a series.

- :mod:`~balance_sim.metrics.push`: the push-wall figures and the statics' predictions;
- :mod:`~balance_sim.metrics.com`: how the CoM follows the QP (its lag, its hysteresis);
- :mod:`~balance_sim.metrics.wipe`: the wiping figures;
- :mod:`~balance_sim.metrics.margin`: the CoM's margin in the exact region;
- :mod:`~balance_sim.metrics.run`: a run's metrics.json, status and success criteria.
"""

from balance_sim.metrics.com import com_hysteresis, com_lag, ramp_mask
from balance_sim.metrics.margin import MarginFigures, margin_figures
from balance_sim.metrics.push import (
    COP_MARGIN_M,
    FLAT_TILT_DEG,
    SUSTAIN_S,
    PushFigures,
    baseline_limit,
    cop_inside,
    force_tracking,
    hold_mask,
    max_flat,
    max_sustained,
    pearson,
    predicted_com_shift,
    push_figures,
)
from balance_sim.metrics.run import (
    IMPACT_FACTOR,
    LOST_CONTACT_S,
    check_success,
    incomplete_note,
    library_versions,
    lost_contact,
    run_metrics,
)
from balance_sim.metrics.wipe import WIPE_SETTLE_S, WipeFigures, wipe_figures
from balance_sim.statuses import STATUSES, worst

__all__ = [
    "COP_MARGIN_M",
    "FLAT_TILT_DEG",
    "IMPACT_FACTOR",
    "LOST_CONTACT_S",
    "STATUSES",
    "SUSTAIN_S",
    "WIPE_SETTLE_S",
    "MarginFigures",
    "PushFigures",
    "WipeFigures",
    "baseline_limit",
    "check_success",
    "com_hysteresis",
    "com_lag",
    "cop_inside",
    "force_tracking",
    "hold_mask",
    "incomplete_note",
    "library_versions",
    "lost_contact",
    "margin_figures",
    "max_flat",
    "max_sustained",
    "pearson",
    "predicted_com_shift",
    "push_figures",
    "ramp_mask",
    "run_metrics",
    "wipe_figures",
    "worst",
]
