"""A sweep's outputs: sweep.json (every case and the summary), sweep.md and sweep.png.

sweep.png is the robustness map: each case a marker at its values of the
first two axes (the first alone: on a line), coloured by its verdict
(:func:`verdict`); cases that share a point (other axes) are drawn side by
side around it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from balance_sim.outputs import json_ready, write_text_atomic
from balance_sim.sweep.run import HOLD_TOLERANCE, MAX_SLIP, SweepResult
from balance_sim.sweep.spec import SweepSpec, unit_of

#: The verdicts of the map, best first, with their colours.
VERDICTS: dict[str, str] = {
    "holds the target": "#1a9850",
    "balanced, target missed": "#a6d96a",
    "feet slid": "#fdae61",
    "status not ok": "#fee08b",
    "fell": "#d73027",
    "diverged": "#762a83",
}


def verdict(row: dict[str, Any]) -> str:
    """Return a case's verdict: one of :data:`VERDICTS`."""
    if row["holds"]:
        return "holds the target"
    if row["balanced"]:
        return "balanced, target missed"
    if row["status"] in ("fell", "diverged"):
        return str(row["status"])
    if not row["survived"]:
        return "feet slid"
    return "status not ok"


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _first_event(row: dict[str, Any]) -> str:
    """Return a row's first kept event for a table cell ("-": none; "|" escaped)."""
    events = row.get("events") or []
    return str(events[0]).replace("|", "\\|") if events else "-"


def _label(name: str) -> str:
    unit = unit_of(name)
    return f"{name} ({unit})" if unit else name


def write_markdown(path: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Write the table of cases, the summary and the throughput."""
    names = list(spec.axes)
    head = [_label(n) for n in names]
    head += ["status", "survived", "holds", "hold force (N)", "max slip (m)", "max tilt (deg)"]
    head += ["first event"]
    lines = [
        f"# Sweep of {spec.scenario.name}",
        "",
        f"{len(result.cases)} cases ({'grid' if spec.samples is None else 'seeded sample'}, "
        f"seed {spec.seed}); survived = not fell/diverged and sole slip <= "
        f"{MAX_SLIP * 1e3:g} mm; holds = survived, status ok and hold force within "
        f"{HOLD_TOLERANCE:.0%} of the target.",
        "",
        "![robustness map](sweep.png)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for r in result.cases:
        cells = [_fmt(r["params"][n]) for n in names]
        cells += [
            r["status"],
            _fmt(r["survived"]),
            _fmt(r["holds"]),
            _fmt(r["hold_force_mean_N"]),
            _fmt(r["max_foot_slip_m"]),
            _fmt(r["max_foot_tilt_deg"]),
            _first_event(r),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## Summary", ""]
    for key, value in result.summary.items():
        lines.append(f"- {key}: {_fmt(value) if not isinstance(value, dict) else value}")
    t = result.throughput
    if t:
        lines += [
            "",
            "## Throughput",
            "",
            f"{t['runs']} runs on {t['workers']} {t['backend']} workers in {t['wall_s']:.1f} s: "
            f"{_fmt(t['runs_per_min'])} runs/min; the workers ran cases "
            f"{_fmt(100 * t['worker_busy'] if t['worker_busy'] is not None else None)} % "
            "of their time (the cases a resumed sweep took from cases.jsonl are not counted).",
        ]
    write_text_atomic(path, "\n".join(lines) + "\n")


def _positions(values: Sequence[Any]) -> tuple[list[float], list[Any] | None]:
    """Return the values as plot coordinates, and the tick labels of non-numeric ones."""
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return [float(v) for v in values], None
    labels = sorted({str(v) for v in values})
    return [float(labels.index(str(v))) for v in values], labels


def write_plot(path: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Draw the robustness map (see the module docstring)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    names = list(spec.axes)
    fig = Figure(figsize=(7.2, 4.8))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x_name = names[0]
    y_name = names[1] if len(names) > 1 else None
    rows = result.cases
    xs, x_labels = _positions([r["params"][x_name] for r in rows])
    ys, y_labels = (
        _positions([r["params"][y_name] for r in rows]) if y_name else ([0.0] * len(rows), None)
    )
    shared: dict[tuple[float, float], list[int]] = {}
    for k, point in enumerate(zip(xs, ys, strict=True)):
        shared.setdefault(point, []).append(k)
    span = max(xs) - min(xs) if len(set(xs)) > 1 else 1.0
    for (x, y), members in shared.items():
        step = 0.025 * span
        for j, k in enumerate(members):
            dx = (j - (len(members) - 1) / 2) * step
            colour = VERDICTS[verdict(rows[k])]
            ax.scatter([x + dx], [y], c=colour, s=110, edgecolors="k", zorder=3)
    present = [v for v in VERDICTS if any(verdict(r) == v for r in rows)]
    handles = [
        Line2D([], [], marker="o", ls="", mfc=VERDICTS[v], mec="k", ms=9, label=v) for v in present
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.set_xlabel(_label(x_name))
    if x_labels:
        ax.set_xticks(range(len(x_labels)), x_labels)
    if y_name:
        ax.set_ylabel(_label(y_name))
        if y_labels:
            ax.set_yticks(range(len(y_labels)), y_labels)
    else:
        ax.set_yticks([])
    others = names[2:]
    extra = f" (side by side: {', '.join(others)})" if others else ""
    ax.set_title(f"robustness map: {spec.scenario.stem}{extra}")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def write_outputs(out: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Write sweep.json, sweep.md and sweep.png into ``out``, each file atomically."""
    out.mkdir(parents=True, exist_ok=True)
    doc = {
        "experiment": "push-wall",
        "scenario": str(spec.scenario),
        "mode": "grid" if spec.samples is None else "sample",
        "samples": spec.samples,
        "seed": spec.seed,
        "duration_s": spec.duration,
        "overrides": spec.overrides,
        "axes": {k: list(v) for k, v in spec.axes.items()},
        "summary": result.summary,
        "throughput": result.throughput,
        "cases": result.cases,
    }
    write_text_atomic(out / "sweep.json", json.dumps(json_ready(doc), indent=2) + "\n")
    write_markdown(out / "sweep.md", spec, result)
    tmp = out / ".sweep.png.tmp.png"
    write_plot(tmp, spec, result)
    tmp.replace(out / "sweep.png")
