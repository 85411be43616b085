"""A sweep's outputs: sweep.json (every case and the summary), sweep.md and sweep.png."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from balance_sim.outputs import json_ready, staged_output
from balance_sim.sweep.run import HOLD_TOLERANCE, MAX_SLIP, SweepResult
from balance_sim.sweep.spec import PARAMS, SweepSpec


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write_markdown(path: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Write the table of cases and the summary."""
    names = list(spec.axes)
    head = [*(f"{n} ({PARAMS[n].unit})" if PARAMS[n].unit else n for n in names)]
    head += ["status", "survived", "holds", "hold force (N)", "max slip (m)", "max tilt (deg)"]
    lines = [
        f"# Sweep of {spec.scenario.name}",
        "",
        f"{len(result.cases)} cases ({'grid' if spec.samples is None else 'seeded sample'}, "
        f"seed {spec.seed}); survived = not fell/diverged and sole slip <= "
        f"{MAX_SLIP * 1e3:g} mm; holds = survived, status ok and hold force within "
        f"{HOLD_TOLERANCE:.0%} of the target.",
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
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## Summary", ""]
    for key, value in result.summary.items():
        lines.append(f"- {key}: {_fmt(value) if not isinstance(value, dict) else value}")
    path.write_text("\n".join(lines) + "\n")


def write_plot(path: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Plot the balanced share of the cases over the first one or two parameters."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = list(spec.axes)
    fig = Figure(figsize=(6.4, 4.8))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x_name = names[0]
    y_name = names[1] if len(names) > 1 else None
    groups: dict[tuple[float, float], list[float]] = {}
    for r in result.cases:
        x = r["params"][x_name]
        y = r["params"][y_name] if y_name else 0.0
        score = 1.0 if r["holds"] else 0.5 if r["survived"] else 0.0
        groups.setdefault((x, y), []).append(score)
    xs = np.array([k[0] for k in groups])
    ys = np.array([k[1] for k in groups])
    share = np.array([np.mean(v) for v in groups.values()])
    sc = ax.scatter(xs, ys, c=share, cmap="RdYlGn", vmin=0.0, vmax=1.0, s=120, edgecolors="k")
    fig.colorbar(sc, ax=ax, label="1: holds the target, 0.5: survives, 0: falls or slides")
    ax.set_xlabel(f"{x_name} ({PARAMS[x_name].unit})" if PARAMS[x_name].unit else x_name)
    if y_name:
        ax.set_ylabel(f"{y_name} ({PARAMS[y_name].unit})" if PARAMS[y_name].unit else y_name)
    else:
        ax.set_yticks([])
    ax.set_title(f"where the robot stays balanced: {spec.scenario.stem}")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def write_outputs(out: Path, spec: SweepSpec, result: SweepResult) -> None:
    """Write sweep.json, sweep.md and sweep.png into ``out`` (all or nothing)."""
    with staged_output(out) as stage:
        assert stage is not None
        doc = {
            "experiment": "push-wall",
            "scenario": str(spec.scenario),
            "mode": "grid" if spec.samples is None else "sample",
            "samples": spec.samples,
            "seed": spec.seed,
            "duration_s": spec.duration,
            "axes": {k: list(v) for k, v in spec.axes.items()},
            "summary": result.summary,
            "cases": result.cases,
        }
        (stage / "sweep.json").write_text(json.dumps(json_ready(doc), indent=2) + "\n")
        write_markdown(stage / "sweep.md", spec, result)
        write_plot(stage / "sweep.png", spec, result)
