"""The paper's claims against statics and our runs: the table of ``balance-sim paper``.

Each claim of the paper's experiments (Sec. IV, and the QP time of the
follow-up) is one :class:`Claim`: what the paper says, what statics predicts
for our geometry, what our run measured, and a verdict from a criterion
stated in the row. :func:`paper_claims` is pure (the runs' metrics in, claims
out); :func:`render_markdown` writes the report.

A figure a run did not measure (an incomplete run: JSON null) gives the
verdict "not measured", never a pass.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

#: The paper's runs: report name -> (shipped scenario, overrides).
PAPER_RUNS: dict[str, tuple[str, dict[str, Any]]] = {
    "push": ("push_wall", {}),
    "baseline": ("push_wall", {"controller.kind": "fixed-com"}),
    "wipe": ("wipe", {}),
}

#: The baseline's measured limit must be within this fraction of statics' m g d / h.
BASELINE_LIMIT_REL = 0.05
#: The CoM shift at the target force must be within this fraction of h F / (m g).
COM_SHIFT_REL = 0.15
#: The CoM must follow the measured force at least this well (Pearson r).
COM_CORRELATION_MIN = 0.9
#: The wiping force after the onset transient must be within this of its target, N.
WIPE_FORCE_TOL_N = 1.5
#: The palm's measured |f_t| / f_n while sliding must be within this fraction of the wall's mu.
FRICTION_REL = 0.1
#: The follow-up paper's QP time, us.
PAPER_QP_US = 500.0


class Verdict(StrEnum):
    """How our figure stands against the row's criterion."""

    REPRODUCED = "reproduced"
    NOT_REPRODUCED = "not reproduced"
    NOT_MEASURED = "not measured"


@dataclass(frozen=True)
class Claim:
    """One row of the report.

    Attributes:
        experiment: The paper's experiment (push, baseline, wipe, QP).
        claim: What the paper claims, in a few words.
        paper: The paper's figure or statement.
        statics: Statics' prediction for our geometry ("-" when it has none).
        ours: What our run measured.
        criterion: The test that gives the verdict.
        verdict: See :class:`Verdict`.
    """

    experiment: str
    claim: str
    paper: str
    statics: str
    ours: str
    criterion: str
    verdict: Verdict


def _num(metrics: Mapping[str, Any], key: str) -> float | None:
    """The metric as a finite float, or None (absent, null or not finite)."""
    value = metrics.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) else None


def _verdict(ok: bool | None) -> Verdict:
    if ok is None:
        return Verdict.NOT_MEASURED
    return Verdict.REPRODUCED if ok else Verdict.NOT_REPRODUCED


def _fmt(value: float | None, spec: str, unit: str = "") -> str:
    return "n/a" if value is None else f"{value:{spec}}{unit}"


def _baseline_claims(m: Mapping[str, Any]) -> list[Claim]:
    limit = _num(m, "predicted_baseline_limit_N")
    held = _num(m, "max_flat_footed_force_N")
    target = _num(m, "target_force_N")
    status = m.get("status")
    fails = None if status in (None, "incomplete") else status == "force-not-reached"
    near = None
    if fails is not None and limit is not None and held is not None:
        near = abs(held - limit) <= BASELINE_LIMIT_REL * limit
    return [
        Claim(
            "baseline (fixed CoM)",
            "the fixed-CoM posture cannot reach the target force",
            "fails before 60 N",
            f"fails above m g d / h = {_fmt(limit, '.1f', ' N')}",
            f"status {status}, target {_fmt(target, '.0f', ' N')}",
            "status force-not-reached",
            _verdict(fails),
        ),
        Claim(
            "baseline (fixed CoM)",
            "the force at which it fails",
            "below 20 N (HRP-4; the paper gives no geometry)",
            f"m g d / h = {_fmt(limit, '.1f', ' N')}",
            f"largest force held flat-footed {_fmt(held, '.1f', ' N')}",
            f"within {BASELINE_LIMIT_REL:.0%} of statics",
            _verdict(near),
        ),
    ]


def _push_claims(m: Mapping[str, Any], tolerance: float) -> list[Claim]:
    target = _num(m, "target_force_N")
    mean = _num(m, "hold_force_mean_N")
    rmse = _num(m, "hold_force_rmse_N")
    shift = _num(m, "com_shift_at_target_m")
    predicted = _num(m, "predicted_com_shift_m")
    corr = _num(m, "com_force_correlation")
    tracks = None if target is None or mean is None else abs(mean - target) <= tolerance
    if tracks is not None:
        tracks = tracks and m.get("status") == "ok"
    follows = None
    if shift is not None and predicted and corr is not None:
        follows = abs(shift / predicted - 1.0) <= COM_SHIFT_REL and corr >= COM_CORRELATION_MIN
    mm = None if shift is None else 1e3 * shift
    pmm = None if predicted is None else 1e3 * predicted
    claims = [
        Claim(
            "push (centroidal QP)",
            "the normal force is tracked to the target",
            "60 N tracked (figure)",
            "-",
            f"hold mean {_fmt(mean, '.2f', ' N')}, rmse {_fmt(rmse, '.2f', ' N')}",
            f"status ok and |mean - {_fmt(target, '.0f')}| <= {tolerance:g} N",
            _verdict(tracks),
        ),
        Claim(
            "push (centroidal QP)",
            "the CoM moves forward as the force rises and back as it falls",
            "CoM forward with the force (figure)",
            f"h F / (m g) = {_fmt(pmm, '.1f', ' mm')}",
            f"shift {_fmt(mm, '.1f', ' mm')}, correlation with the measured force "
            f"{_fmt(corr, '.3f')}",
            f"shift within {COM_SHIFT_REL:.0%} of statics and correlation >= {COM_CORRELATION_MIN}",
            _verdict(follows),
        ),
    ]
    lag, hysteresis = _num(m, "com_lag_s"), _num(m, "com_hysteresis_m")
    if "com_lag_s" in m or "com_hysteresis_m" in m:
        ok = None if lag is None or hysteresis is None else lag <= 0.3 and hysteresis <= 0.03
        claims.append(
            Claim(
                "push (centroidal QP)",
                "the CoM follows the force without lag or hysteresis",
                "CoM task stiffness 60 (the authors' controller)",
                "-",
                f"lag {_fmt(lag, '.2f', ' s')}, hysteresis "
                f"{_fmt(None if hysteresis is None else 1e3 * hysteresis, '.1f', ' mm')}",
                "lag <= 0.3 s and hysteresis <= 30 mm",
                _verdict(ok),
            )
        )
    return claims


def _wipe_claims(m: Mapping[str, Any], wall_friction: float) -> list[Claim]:
    target = _num(m, "target_force_N")
    mean = _num(m, "sliding_force_mean_N")
    rmse = _num(m, "sliding_force_rmse_N")
    onset = _num(m, "onset_force_error_max_N")
    ratio = _num(m, "friction_ratio_measured")
    converges = None
    if target is not None and mean is not None and rmse is not None and onset is not None:
        converges = abs(mean - target) <= WIPE_FORCE_TOL_N and onset > rmse
    coulomb = None if ratio is None else abs(ratio - wall_friction) <= FRICTION_REL * wall_friction
    claims = [
        Claim(
            "wipe (sliding palm)",
            "an error when sliding starts, then the force converges to the target",
            "30 N; an error at the onset (t = 16 s), then convergence (figure)",
            "-",
            f"onset error {_fmt(onset, '.1f', ' N')}; after it mean "
            f"{_fmt(mean, '.2f', ' N')}, rmse {_fmt(rmse, '.2f', ' N')}",
            f"|mean - {_fmt(target, '.0f')}| <= {WIPE_FORCE_TOL_N} N and onset error > rmse",
            _verdict(converges),
        ),
        Claim(
            "wipe (sliding palm)",
            "the sliding palm's friction is kinetic: f_t = mu N against the motion",
            "sliding contact on the friction cone's edge (Sec. III-B)",
            f"mu of the wall = {wall_friction:g}",
            f"measured |f_t| / f_n = {_fmt(ratio, '.3f')}",
            f"within {FRICTION_REL:.0%} of the wall's mu",
            _verdict(coulomb),
        ),
    ]
    estimate = _num(m, "friction_estimate_error")
    if "friction_estimate_error" in m:
        claims.append(
            Claim(
                "wipe (sliding palm)",
                "online estimation of the friction (the paper's future work)",
                "future work",
                f"mu of the wall = {wall_friction:g}",
                f"relative error of the online estimate {_fmt(estimate, '.3f')}",
                "<= 0.1",
                _verdict(None if estimate is None else estimate <= 0.1),
            )
        )
    return claims


def _qp_claim(m: Mapping[str, Any]) -> Claim:
    qp = _num(m, "qp_us_median")
    return Claim(
        "centroidal QP",
        "the QP is fast enough for the control loop",
        f"under {PAPER_QP_US / 1e3:g} ms (the follow-up paper)",
        "-",
        f"median {_fmt(qp, '.0f', ' us')} on this machine (push run)",
        f"< {PAPER_QP_US:.0f} us",
        _verdict(None if qp is None else qp < PAPER_QP_US),
    )


def paper_claims(
    runs: Mapping[str, Mapping[str, Any]], *, push_tolerance: float, wall_friction: float
) -> list[Claim]:
    """Return the report's rows from the runs' metrics.

    Args:
        runs: metrics.json of each run of :data:`PAPER_RUNS`, by its name.
        push_tolerance: The push run's ``force.tolerance``, N.
        wall_friction: The wipe run's ``scene.wall_friction`` (MuJoCo's mu).
    """
    return [
        *_baseline_claims(runs["baseline"]),
        *_push_claims(runs["push"], push_tolerance),
        *_wipe_claims(runs["wipe"], wall_friction),
        _qp_claim(runs["push"]),
    ]


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def render_markdown(
    claims: Sequence[Claim],
    runs: Mapping[str, Mapping[str, Any]],
    figures: Mapping[str, Sequence[str]],
    command: str,
) -> str:
    """Return paper.md.

    Args:
        claims: The rows.
        runs: Each run's metrics (for its status, variant and versions).
        figures: Each run's figure paths, relative to paper.md.
        command: The command line that wrote the report.
    """
    counts = {v: sum(c.verdict is v for c in claims) for v in Verdict}
    lines = [
        "# balance-sim against the paper",
        "",
        'Samadi, Caron, Tanguy, Kheddar, "Balance of Humanoid robot in Multi-contact and '
        'Sliding Scenarios". Written by `' + command + "`.",
        "",
        ", ".join(f"{n} {v.value}" for v, n in counts.items()) + ".",
        "",
        "| experiment | claim | paper | statics | ours | criterion | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        cells = (c.experiment, c.claim, c.paper, c.statics, c.ours, c.criterion, c.verdict.value)
        lines.append("| " + " | ".join(_cell(x) for x in cells) + " |")
    lines += ["", "## Runs", ""]
    for name, m in runs.items():
        lines.append(
            f"- **{name}**: `{m.get('variant', m.get('scenario'))}`, status {m.get('status')}, "
            f"state_sha256 `{str(m.get('state_sha256', ''))[:16]}`; outputs in `{name}/`"
        )
        lines += [f"  ![{name} {p}]({p})" for p in figures.get(name, ())]
    versions = next(iter(runs.values()), {}).get("versions", {})
    if versions:
        lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()) + "."]
    return "\n".join(lines) + "\n"
