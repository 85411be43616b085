"""The run's PNG figures, drawn from arrays (not from the runner).

- :func:`plot_force` (``force.png``): hand normal force, target and measured,
  against time, with the controller's phases shaded, as in the paper's
  force-tracking figures;
- :func:`plot_com` (``com.png``): CoM x (observer, ground truth, target)
  against time, the normal force on a twin axis (the paper's CoM figure);
- :func:`plot_top` (``top.png``): the scene seen from above: feet rectangles,
  CoM support area(s), the CoM path and the CoP path(s);
- :func:`plot_path` (``path.png``): a wiping path and the hand's trace, in
  wall-plane coordinates.

Each function writes its file and returns the matplotlib ``Figure`` (built
without pyplot on the Agg canvas: no display, no global state, nothing to
close), so that a caller or a test can look at the lines drawn.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Polygon
from matplotlib.transforms import blended_transform_factory
from numpy.typing import ArrayLike, NDArray

from balance_sim.exceptions import InputError

#: Resolution of the written PNGs, dots per inch.
DPI = 150
#: Line colours: target, measured (observer), ground truth, force.
COLORS = {
    "target": "#2a9d55",
    "measured": "#e07b00",
    "ground_truth": "#333333",
    "force": "#1f5fbf",
    "support": "#1e78ff",
    "foot": "#777777",
    "path": "#c02cc0",
    "trace": "#e0a800",
}
#: (measured, target) colours of each hand, the first hand's first.
_HAND_COLORS = (
    (COLORS["measured"], COLORS["target"]),
    ("#1f5fbf", "#7a3fbf"),
    ("#c0392b", "#16a085"),
)
_PHASE_SHADES = ("#f2f2f2", "#dde8f5", "#f7eadb", "#e3f1e3", "#efe3f2", "#f5f5d5")


@dataclass(frozen=True)
class Phase:
    """A stretch of the run to shade: [start, end) in s, and its name."""

    start: float
    end: float
    label: str


def phases_from_labels(t: ArrayLike, labels: Sequence[str]) -> list[Phase]:
    """Turn a per-tick state label into phases (each maximal run of one label).

    Args:
        t: Tick times, s, increasing, shape (n,).
        labels: State at each tick ("approach", "push"...), length n.
    """
    times = np.asarray(t, dtype=np.float64)
    if len(times) != len(labels):
        raise InputError(f"{len(times)} times but {len(labels)} phase labels")
    phases: list[Phase] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            end = times[i] if i < len(labels) else times[-1]
            phases.append(Phase(float(times[start]), float(end), labels[start]))
            start = i
    return phases


def rectangle(center: ArrayLike, x_axis: ArrayLike, length: float, width: float) -> NDArray:
    """Return the 4 corners (4, 2) of a rectangle on the floor (a sole).

    Args:
        center: Centre (x, y), m.
        x_axis: Direction of the length (x, y), any norm.
        length: Size along ``x_axis``, m.
        width: Size across, m.
    """
    c = np.asarray(center, dtype=np.float64)[:2]
    u = np.asarray(x_axis, dtype=np.float64)[:2]
    u = u / np.linalg.norm(u)
    v = np.array([-u[1], u[0]])
    hl, hw = length / 2, width / 2
    return np.array(
        [c + hl * u + hw * v, c - hl * u + hw * v, c - hl * u - hw * v, c + hl * u - hw * v]
    )


def _figure(size: tuple[float, float]) -> tuple[Figure, Axes]:
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def _title(what: str, scenario: str | None, controller: str | None) -> str:
    who = ", ".join(s for s in (scenario, controller) if s)
    return f"{what} — {who}" if who else what


def _save(fig: Figure, path: str | Path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)


def _optional(name: str, values: ArrayLike | None, n: int) -> NDArray[np.float64] | None:
    return None if values is None else _series(name, values, n)


def _series(name: str, values: ArrayLike, n: int) -> NDArray[np.float64]:
    a = np.asarray(values, dtype=np.float64)
    if a.shape != (n,):
        raise InputError(f"'{name}' must have one value per time, shape ({n},); got {a.shape}")
    return a


def _shade(ax: Axes, phases: Sequence[Phase]) -> None:
    shades: dict[str, str] = {}
    label_at = blended_transform_factory(ax.transData, ax.transAxes)
    for phase in phases:
        shade = shades.setdefault(phase.label, _PHASE_SHADES[len(shades) % len(_PHASE_SHADES)])
        ax.axvspan(phase.start, phase.end, color=shade, zorder=0, linewidth=0)
        ax.text(
            (phase.start + phase.end) / 2,
            0.98,
            phase.label,
            transform=label_at,
            ha="center",
            va="top",
            fontsize=8,
            color="#555555",
            clip_on=True,
        )


def plot_force(
    path: str | Path,
    t: ArrayLike,
    target: ArrayLike,
    measured: ArrayLike,
    *,
    phases: Sequence[Phase] = (),
    scenario: str | None = None,
    controller: str | None = None,
    what: str = "Hand normal force",
    hands: Mapping[str, tuple[ArrayLike, ArrayLike]] | None = None,
) -> Figure:
    """Write ``force.png``: normal force target and measured, N, against time, s.

    With ``hands`` (several hands), each hand's target and measured force,
    labelled by its contact name, replace ``target`` and ``measured``.

    Args:
        path: Destination PNG.
        t: Times, s, shape (n,).
        target: Desired normal force, N, shape (n,).
        measured: Measured normal force, N, shape (n,).
        phases: Stretches to shade and name (see :func:`phases_from_labels`).
        scenario: Scenario name, for the title.
        controller: Controller name, for the title.
        what: First part of the title.
        hands: Each hand's (target, measured) normal force, N, by contact name.
    """
    times = np.asarray(t, dtype=np.float64)
    n = len(times)
    pairs = dict(hands) if hands else {"": (target, measured)}
    fig, ax = _figure((8.0, 4.0))
    _shade(ax, phases)
    for i, (name, (f_t, f_m)) in enumerate(pairs.items()):
        f_target = _series(f"{name} target".strip(), f_t, n)
        f_measured = _series(f"{name} measured".strip(), f_m, n)
        c_measured, c_target = _HAND_COLORS[i % len(_HAND_COLORS)]
        label = f"{name}: " if name else ""
        ax.plot(times, f_measured, color=c_measured, lw=1.2, label=f"{label}measured")
        ax.plot(
            times, f_target, color=c_target, lw=1.5, ls=("--", ":")[i % 2], label=f"{label}target"
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("normal force [N]")
    ax.set_title(_title(what, scenario, controller))
    ax.grid(True, alpha=0.3)
    fig.legend(loc="outside lower center", ncols=2, fontsize=8)
    if n:
        ax.set_xlim(times[0], times[-1])
    _save(fig, path)
    return fig


def plot_com(
    path: str | Path,
    t: ArrayLike,
    *,
    measured: ArrayLike | None = None,
    ground_truth: ArrayLike | None = None,
    target: ArrayLike | None = None,
    qp_target: ArrayLike | None = None,
    force: ArrayLike | None = None,
    phases: Sequence[Phase] = (),
    scenario: str | None = None,
    controller: str | None = None,
    axis: str = "x",
) -> Figure:
    """Write ``com.png``: a CoM coordinate, m, against time, the normal force on a twin axis.

    Args:
        path: Destination PNG.
        t: Times, s, shape (n,).
        measured: The observer's CoM coordinate, m, shape (n,).
        ground_truth: The simulator's CoM coordinate, m, shape (n,).
        target: The CoM task's reference the IK tracks, m, shape (n,).
        qp_target: The centroidal QP's raw CoM, m, shape (n,).
        force: Hand normal force, N, shape (n,), on the right axis.
        phases: Stretches to shade and name.
        scenario: Scenario name, for the title.
        controller: Controller name, for the title.
        axis: Name of the coordinate ("x", "y"), for the labels.
    """
    times = np.asarray(t, dtype=np.float64)
    n = len(times)
    curves = [
        ("ground truth", _optional("ground_truth", ground_truth, n), COLORS["ground_truth"], "-"),
        ("observer", _optional("measured", measured, n), COLORS["measured"], "-"),
        ("reference", _optional("target", target, n), COLORS["target"], "--"),
        ("QP target", _optional("qp_target", qp_target, n), COLORS["target"], ":"),
    ]
    fig, ax = _figure((8.0, 4.0))
    _shade(ax, phases)
    for label, values, color, style in curves:
        if values is not None:
            ax.plot(times, values, color=color, ls=style, lw=1.3, label=f"CoM {axis} {label}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"CoM {axis} [m]")
    ax.grid(True, alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    f = _optional("force", force, n)
    if f is not None:
        ax_f = ax.twinx()
        ax_f.plot(times, f, color=COLORS["force"], lw=1.0, alpha=0.7, label="normal force")
        ax_f.set_ylabel("normal force [N]", color=COLORS["force"])
        ax_f.tick_params(axis="y", colors=COLORS["force"])
        h, lab = ax_f.get_legend_handles_labels()
        handles, labels = handles + h, labels + lab
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8)
    ax.set_title(_title(f"CoM {axis} and hand force", scenario, controller))
    if n:
        ax.set_xlim(times[0], times[-1])
    _save(fig, path)
    return fig


def _xy(name: str, values: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(values, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] < 2:
        raise InputError(f"'{name}' must be points of shape (k, 2) or (k, 3); got {a.shape}")
    return a[:, :2]


def plot_top(
    path: str | Path,
    *,
    feet: Sequence[ArrayLike] = (),
    support_areas: Mapping[str, ArrayLike] | None = None,
    com: ArrayLike | None = None,
    cops: Mapping[str, ArrayLike] | None = None,
    traces: Mapping[str, ArrayLike] | None = None,
    scenario: str | None = None,
    controller: str | None = None,
) -> Figure:
    """Write ``top.png``: the feet, support area(s), CoM and CoP paths seen from above.

    Args:
        path: Destination PNG.
        feet: Each sole's corners, (4, 2) m (see :func:`rectangle`).
        support_areas: Name -> polygon vertices (k, 2), m, in order (e.g.
            "CSA at rest", "CSA at 60 N").
        com: CoM path (n, 2) or (n, 3), m (ground truth or observer).
        cops: Name -> CoP path (n, 2), m ("left sole", "right sole", "net").
        traces: Name -> another path (n, 2), m (a sliding sole's, planned and
            measured), drawn as a thick line.
        scenario: Scenario name, for the title.
        controller: Controller name, for the title.
    """
    fig, ax = _figure((6.5, 6.0))
    for k, corners in enumerate(feet):
        ax.add_patch(
            Polygon(
                _xy("feet", corners),
                closed=True,
                facecolor="#d9d9d9",
                edgecolor=COLORS["foot"],
                lw=1.0,
                label="soles" if k == 0 else None,
            )
        )
    styles = ("-", "--", ":", "-.")
    for k, (name, vertices) in enumerate((support_areas or {}).items()):
        v = _xy(f"support_areas[{name}]", vertices)
        closed = np.vstack([v, v[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color=COLORS["support"], ls=styles[k % 4], label=name)
    if com is not None:
        c = _xy("com", com)
        ax.plot(c[:, 0], c[:, 1], color=COLORS["ground_truth"], lw=1.5, label="CoM")
        ax.plot(c[:1, 0], c[:1, 1], "o", color=COLORS["ground_truth"], ms=4)
    cop_colors = ("#e07b00", "#b5179e", "#2a9d55", "#7a5195")
    for k, (name, points) in enumerate((cops or {}).items()):
        p = _xy(f"cops[{name}]", points)
        ax.plot(p[:, 0], p[:, 1], color=cop_colors[k % 4], lw=0.9, alpha=0.85, label=f"CoP {name}")
    for k, (name, points) in enumerate((traces or {}).items()):
        p = _xy(f"traces[{name}]", points)
        ax.plot(
            p[:, 0],
            p[:, 1],
            color=(COLORS["path"], COLORS["trace"])[k % 2],
            lw=2.0,
            ls=("--", "-")[k % 2],
            label=name,
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m] (towards the wall)")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title("Top view", scenario, controller))
    _save(fig, path)
    return fig


def plot_path(
    path: str | Path,
    planned: ArrayLike,
    trace: ArrayLike,
    *,
    axis_labels: tuple[str, str] = ("wall y [m]", "wall z [m]"),
    scenario: str | None = None,
    controller: str | None = None,
) -> Figure:
    """Write ``path.png``: a planned path on the wall and the hand's trace, wall coordinates.

    Args:
        path: Destination PNG.
        planned: The path, (k, 2) m, in the wall plane.
        trace: The hand's positions, (n, 2) m, in the same coordinates.
        axis_labels: Names of the two wall coordinates, with units.
        scenario: Scenario name, for the title.
        controller: Controller name, for the title.
    """
    p = _xy("planned", planned)
    h = _xy("trace", trace)
    fig, ax = _figure((7.0, 5.0))
    ax.plot(p[:, 0], p[:, 1], color=COLORS["path"], lw=2.0, ls="--", label="planned path")
    ax.plot(h[:, 0], h[:, 1], color=COLORS["trace"], lw=1.0, label="hand trace")
    if len(h):
        ax.plot(h[:1, 0], h[:1, 1], "o", color=COLORS["trace"], ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel(axis_labels[0])
    ax.set_ylabel(axis_labels[1])
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title("Wiping path on the wall", scenario, controller))
    _save(fig, path)
    return fig


#: Colour of each contact mode in ``modes.png`` (codes of balance_sim.control.schedule.MODE_CODES).
MODE_COLORS = {0: ("fixed", "#9a9a9a"), 1: ("prescribed", "#1f5fbf"), 2: ("sliding", "#e07b00")}


def plot_modes(
    path: str | Path,
    t: ArrayLike,
    modes: Mapping[str, ArrayLike],
    *,
    scenario: str | None = None,
    controller: str | None = None,
) -> Figure:
    """Write ``modes.png``: each contact's mode in the centroidal QP against time, one band each.

    Args:
        path: Destination PNG.
        t: Times, s, shape (n,).
        modes: Each contact's mode code per tick (0 fixed, 1 prescribed, 2
            sliding), by contact name, top row first.
        scenario: Scenario name, for the title.
        controller: Controller name, for the title.
    """
    times = np.asarray(t, dtype=np.float64)
    n = len(times)
    fig, ax = _figure((8.0, 0.6 + 0.5 * max(1, len(modes))))
    rows = list(modes.items())
    for row, (name, codes) in enumerate(reversed(rows)):
        c = _series(f"{name} mode", codes, n)
        edges = np.flatnonzero(np.diff(c) != 0) + 1
        for a, b in zip([0, *edges.tolist()], [*edges.tolist(), n], strict=True):
            if b <= a or not np.isfinite(c[a]) or int(c[a]) not in MODE_COLORS:
                continue
            end = times[b] if b < n else times[-1]
            ax.broken_barh(
                [(times[a], end - times[a])], (row - 0.4, 0.8), color=MODE_COLORS[int(c[a])][1]
            )
    ax.set_yticks(range(len(rows)), [name for name, _ in reversed(rows)])
    ax.set_ylim(-0.6, len(rows) - 0.4)
    handles = [Patch(color=color, label=label) for label, color in MODE_COLORS.values()]
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=8)
    ax.set_xlabel("time [s]")
    ax.set_title(_title("Contact modes in the centroidal QP", scenario, controller))
    ax.grid(True, axis="x", alpha=0.3)
    if n:
        ax.set_xlim(times[0], times[-1])
    _save(fig, path)
    return fig
