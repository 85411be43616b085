"""The push-wall figures, from a run's columns (arrays in, numbers out).

Statics of the paper's first experiment: a horizontal wall force F at height
h moves the centre of pressure back by h F / (m g); with the CoM held still
the soles tip when it reaches the heel edge, at distance d behind the CoM
(:func:`baseline_limit`, m g d / h); the centroidal QP instead shifts the CoM
forward by h F / (m g) (:func:`predicted_com_shift`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: A sole counts as flat while it tilts less than this, deg (the acceptance's bound).
FLAT_TILT_DEG = 1.0
#: A sole stands flat-footed only while its centre of pressure stays this far
#: inside its rectangle, m. A rigid sole's CoP reaches an edge exactly when the
#: contacts away from that edge unload, so this is "all its corners loaded",
#: read from the sole's force sensor (its wrench is recorded, its corners' forces
#: are not); 3 mm is a few times the CoP's ripple in a flat-footed hold.
COP_MARGIN_M = 0.003
#: How long a force must be held to count as sustained, s.
SUSTAIN_S = 0.5


def hold_mask(target: FloatArray, peak: float, tol: float = 1e-9) -> NDArray[np.bool_]:
    """Return the ticks of the hold phase: the target at its peak value."""
    return np.abs(target - peak) <= tol * max(1.0, abs(peak))


def force_tracking(
    measured: FloatArray, target: FloatArray, mask: NDArray[np.bool_]
) -> tuple[float, float]:
    """Return (mean measured force, RMS tracking error) over ``mask``, N."""
    if not np.any(mask):
        return float("nan"), float("nan")
    m = measured[mask]
    e = m - target[mask]
    return float(np.mean(m)), float(np.sqrt(np.mean(e * e)))


def max_sustained(
    t: FloatArray, force: FloatArray, flat: NDArray[np.bool_], window: float = SUSTAIN_S
) -> float:
    """Return the highest force held for ``window`` seconds with the feet flat, N.

    For every window of that length the held force is the window's minimum
    (NaN-free ticks only); windows with a non-flat tick do not count.

    Args:
        t: Tick times, s, increasing.
        force: Measured normal force, N.
        flat: Whether both soles were flat at each tick.
        window: Duration, s.
    """
    n = len(t)
    if n == 0:
        return 0.0
    dt = float(np.median(np.diff(t))) if n > 1 else window
    w = max(1, round(window / dt))
    if n < w:
        return 0.0
    f = np.where(flat & np.isfinite(force), force, -np.inf)
    # minimum over each window of w ticks, via a strided view
    windows = np.lib.stride_tricks.sliding_window_view(f, w)
    best = float(np.max(np.min(windows, axis=1)))
    return max(best, 0.0)


def until_first_loss(flat: NDArray[np.bool_], after: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Return ``flat`` with every tick from its first False tick within ``after`` on set False."""
    lost = np.flatnonzero(after & ~flat)
    out = flat.copy()
    if len(lost):
        out[lost[0] :] = False
    return out


def max_flat(force: FloatArray, flat: NDArray[np.bool_]) -> float:
    """Return the largest measured force at a tick where the soles stand flat, N (0: none)."""
    f = force[flat & np.isfinite(force)]
    return max(float(np.max(f)), 0.0) if len(f) else 0.0


def cop_inside(
    cop: FloatArray,
    centre: FloatArray,
    half_length: float,
    half_width: float,
    margin: float = COP_MARGIN_M,
) -> NDArray[np.bool_]:
    """Return the ticks where a sole's CoP lies at least ``margin`` inside its rectangle.

    Args:
        cop: The CoP (x, y), world, (n, 2), m; NaN where the sole is unloaded
            (then False).
        centre: The sole's centre (x, y), world, m (its x axis along world x).
        half_length: Half size along x, m.
        half_width: Half size along y, m.
        margin: m.
    """
    rel = np.asarray(cop, dtype=float)[:, :2] - np.asarray(centre, dtype=float)[:2]
    with np.errstate(invalid="ignore"):
        return (np.abs(rel[:, 0]) <= half_length - margin) & (
            np.abs(rel[:, 1]) <= half_width - margin
        )


def pearson(x: FloatArray, y: FloatArray) -> float:
    """Return the Pearson correlation of two signals (NaN rows dropped)."""
    ok = np.isfinite(x) & np.isfinite(y)
    if np.count_nonzero(ok) < 3:
        return float("nan")
    xs, ys = x[ok] - np.mean(x[ok]), y[ok] - np.mean(y[ok])
    den = float(np.sqrt(np.sum(xs * xs) * np.sum(ys * ys)))
    return float(np.sum(xs * ys) / den) if den > 0 else float("nan")


def baseline_limit(mass: float, gravity: float, heel_distance: float, hand_height: float) -> float:
    """Return the wall force at which a fixed CoM tips the robot back, N: m g d / h.

    With the CoM held over the feet, a horizontal force F at height h moves the
    CoP back by h F / (m g); the soles stop being flat when it reaches the heel
    edge, at distance d behind the initial CoM.
    """
    return mass * gravity * heel_distance / hand_height


def predicted_com_shift(mass: float, gravity: float, force: float, hand_height: float) -> float:
    """Return the forward CoM shift that balances a wall force F at height h, m: h F / (m g)."""
    return hand_height * force / (mass * gravity)


@dataclass(frozen=True)
class PushFigures:
    """The push-wall figures computed from the series (see :func:`push_figures`)."""

    hold_force_mean_N: float
    hold_force_rmse_N: float
    max_sustained_force_N: float
    max_flat_footed_force_N: float
    max_sustained_tilt_only_N: float
    com_shift_at_target_m: float
    com_force_correlation: float
    max_foot_tilt_deg: float
    max_foot_slip_m: float
    observer_com_error_max_m: float
    tick_us_median: float
    qp_us_median: float


def push_figures(
    t: FloatArray,
    target: FloatArray,
    measured: FloatArray,
    com_gt: FloatArray,
    com_est: FloatArray,
    tilt_deg: FloatArray,
    slip_m: FloatArray,
    tick_us: FloatArray,
    qp_us: FloatArray,
    peak: float,
    settle_s: float = 0.5,
    cop_ok: NDArray[np.bool_] | None = None,
) -> PushFigures:
    """Compute the push-wall figures.

    Args:
        t: Tick times, s.
        target: Desired normal force, N.
        measured: Measured normal force, N.
        com_gt: Ground-truth CoM, (n, 3), m.
        com_est: Observer's CoM, (n, 3), m.
        tilt_deg: Larger sole tilt, deg.
        slip_m: Larger sole slip, m.
        tick_us: Controller tick time, us.
        qp_us: QP time, us (0 or NaN where no QP runs).
        peak: The force profile's peak, N.
        settle_s: Initial settling excluded from tilt/slip/observer figures and
            from the search for the soles' first loss of flat footing, s.
        cop_ok: Whether both soles' CoPs were inside their margins
            (:func:`cop_inside`) at each tick; None: not known. A force
            counts as sustained only flat-footed: the soles tilted less than
            :data:`FLAT_TILT_DEG` and, when known, ``cop_ok``, and only until
            the soles first stop standing flat after the settle (whether a
            robot that tipped onto its heels lands flat again, and at which
            force, is chaotic: OpenBLAS's AVX2 and AVX-512 kernels moved it by
            2.7 N on push_wall_g1:fixed-com, docs/ci.md); the force held
            with the tilt bound alone (a baseline resting on its heel edges
            included) is ``max_sustained_tilt_only_N``; the largest force
            at a flat-footed tick, held or not, ``max_flat_footed_force_N``
            (statics' m g d / h minus the margin's share, for a quasi-static
            push).
    """
    hold = hold_mask(target, peak) if peak > 0 else np.zeros(len(t), dtype=bool)
    mean, rmse = force_tracking(measured, target, hold)
    level = tilt_deg < FLAT_TILT_DEG
    flat = level if cop_ok is None else level & cop_ok
    after = t >= t[0] + settle_s
    sustained = max_sustained(t, measured, until_first_loss(flat, after))
    # CoM shift: hold mean minus the mean over the last 0.5 s before the ramp starts
    started = np.nonzero(target > 0)[0]
    if len(started) and np.any(hold):
        k0 = started[0]
        rest = (t < t[k0]) & (t >= t[k0] - 0.5)
        rest_x = float(np.mean(com_gt[rest, 0])) if np.any(rest) else float(com_gt[0, 0])
        shift = float(np.mean(com_gt[hold, 0])) - rest_x
    else:
        shift = float("nan")
    err = np.linalg.norm(com_est - com_gt, axis=1)

    def _max(x: FloatArray) -> float:
        x = x[after & np.isfinite(x)]
        return float(np.max(x)) if len(x) else float("nan")

    def _median(x: FloatArray) -> float:
        x = x[np.isfinite(x) & (x > 0)]
        return float(np.median(x)) if len(x) else float("nan")

    return PushFigures(
        hold_force_mean_N=mean,
        hold_force_rmse_N=rmse,
        max_sustained_force_N=sustained,
        max_flat_footed_force_N=max_flat(measured, flat),
        max_sustained_tilt_only_N=max_sustained(t, measured, level),
        com_shift_at_target_m=shift,
        com_force_correlation=pearson(com_gt[:, 0] - com_gt[0, 0], measured),
        max_foot_tilt_deg=_max(tilt_deg),
        max_foot_slip_m=_max(slip_m),
        observer_com_error_max_m=_max(err),
        tick_us_median=_median(tick_us),
        qp_us_median=_median(qp_us),
    )
