"""``balance-sim support-area STANCE.toml``: the CoM support area of a stance.

Prints the region (vertices counter-clockwise, area, computation time) as a
table, or as JSON with ``--json``::

    {"method": "exact", "vertices": [[x, y], ...], "area_m2": a, "time_us": t}

``--method paper`` is the paper's construction (valid for flat feet on one
floor with every other force known); ``exact`` (the default) is the
projection of the static-equilibrium polytope. ``--plot FILE.png`` draws the
contacts seen from above, both regions (the paper's where its assumptions
hold) and the CoM that the centroidal QP chooses.

Exit status: 0; 3 when the stance has no static equilibrium (``"vertices": []``);
2 for bad input, including ``--method paper`` outside its assumptions (the
message names the one that fails).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from balance_sim.balance.contact import Contact
from balance_sim.balance.stance import Stance, load_stance
from balance_sim.balance.support_area import METHODS, SupportArea, support_area
from balance_sim.commands import EXIT_INFEASIBLE, EXIT_OK
from balance_sim.exceptions import AssumptionError, InputError
from balance_sim.outputs import json_ready
from balance_sim.validation import load_toml

NAME = "support-area"
HELP = (
    "CoM support area of a stance file (the paper's construction or the exact projection): "
    "exit 0, 3 without static equilibrium, 2 bad input."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("stance", metavar="STANCE.toml", help="the stance file")
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="exact",
        help="paper: A + S_c conv(foot corners), valid for flat feet on one floor and known "
        "other forces; exact: projection of the static-equilibrium polytope (default)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="draw the contacts from above, both regions and the QP's CoM to FILE.png",
    )


def _check_plot_path(path: str) -> Path:
    out = Path(path)
    if out.suffix.lower() != ".png":
        raise InputError(f"must be a .png file; got '{path}'", field="--plot")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"directory '{parent}' does not exist", field="--plot")
    return out


def _print_table(area: SupportArea, source: str) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    if area.is_empty:
        console.print(
            f"{source}: [bold red]no static equilibrium[/] ({area.method} CSA is empty; "
            f"{area.time_us:.0f} us)"
        )
        return
    console.print(
        f"{source}: {area.method} CSA, area {area.area * 1e4:.1f} cm^2, "
        f"{len(area.vertices)} vertices, {area.time_us:.0f} us"
    )
    for note in area.notes:
        console.print(f"  note: {note}")
    table = Table(title="vertices (counter-clockwise), m")
    table.add_column("#", justify="right")
    table.add_column("x", justify="right")
    table.add_column("y", justify="right")
    for i, (x, y) in enumerate(area.vertices):
        table.add_row(str(i), f"{x:.4f}", f"{y:.4f}")
    console.print(table)
    cx, cy = area.centroid()
    console.print(f"centroid ({cx:.4f}, {cy:.4f}) m")


def run(args: argparse.Namespace) -> int:
    """Compute, print and optionally plot; return the exit status."""
    plot = None if args.plot is None else _check_plot_path(args.plot)
    load_toml(args.stance, kind="stance")  # a scenario given here: say so
    stance = load_stance(args.stance)
    try:
        area = support_area(
            stance.contacts,
            stance.mass,
            gravity=stance.gravity,
            method=args.method,
            com_bounds=stance.com_bounds,
        )
    except InputError as exc:
        raise InputError(str(exc), source=str(args.stance)) from None
    if plot is not None:
        write_plot(stance, plot)
    if args.json:
        json.dump(json_ready(area.to_json()), sys.stdout)
        sys.stdout.write("\n")
    else:
        _print_table(area, str(args.stance))
    return EXIT_INFEASIBLE if area.is_empty else EXIT_OK


def _qp_com(stance: Stance) -> np.ndarray | None:
    """The CoM that the centroidal QP chooses (x, y), or None."""
    try:
        from balance_sim.balance.centroidal import CentroidalQP, QPStatus
    except ImportError:  # pragma: no cover - the QP is part of the package
        return None
    qp = CentroidalQP(
        stance.mass,
        gravity=stance.gravity,
        com_height=stance.com_height,
        com_bounds=stance.com_bounds,
    )
    result = qp.solve_contacts(stance.contacts)
    if result.status is not QPStatus.SOLVED:
        return None
    return np.asarray(result.com[:2], dtype=float)


def _outline(c: Contact) -> np.ndarray:
    corners = c.corners()[:, :2]
    return np.vstack([corners, corners[:1]])


def write_plot(stance: Stance, path: Path) -> None:
    """Draw the stance from above with both CSAs and the QP's CoM to a PNG file.

    Written to a temporary file first, then moved into place, so that a
    failure leaves nothing half-written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    regions: dict[str, SupportArea | str] = {}
    for method in METHODS:
        try:
            regions[method] = support_area(
                stance.contacts,
                stance.mass,
                gravity=stance.gravity,
                method=method,
                com_bounds=stance.com_bounds,
            )
        except AssumptionError as exc:
            regions[method] = str(exc).split(":")[1 if ":" in str(exc) else 0].strip()
    fig, ax = plt.subplots(figsize=(6.4, 6.4), dpi=110)
    for c in stance.contacts:
        xy = _outline(c)
        floor = c.normal[2] > 0.99
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            color="0.25" if floor else "tab:purple",
            ls="-" if floor else "--",
            lw=1.2,
        )
        ax.annotate(
            c.name,
            (float(c.position[0]), float(c.position[1])),
            fontsize=7,
            ha="center",
            color="0.3",
        )
    styles = {"paper": ("tab:orange", 0.25), "exact": ("tab:green", 0.35)}
    for method, region in regions.items():
        color, alpha = styles[method]
        if isinstance(region, str):
            ax.plot([], [], color=color, label=f"{method}: n/a ({region[:60]}...)")
            continue
        if region.is_empty:
            ax.plot([], [], color=color, label=f"{method}: empty (no static equilibrium)")
            continue
        v = np.vstack([region.vertices, region.vertices[:1]])
        ax.fill(v[:, 0], v[:, 1], color=color, alpha=alpha, lw=0)
        ax.plot(
            v[:, 0],
            v[:, 1],
            color=color,
            lw=1.5,
            label=f"{method} CSA ({region.area * 1e4:.0f} cm^2)",
        )
        cx, cy = region.centroid()
        ax.plot(cx, cy, "+", color=color, ms=9, mew=1.5)
    com = _qp_com(stance)
    if com is not None:
        ax.plot(com[0], com[1], "o", color="tab:red", ms=7, label="CoM (centroidal QP)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    name = stance.source.name if stance.source is not None else "stance"
    ax.set_title(f"CoM support area, {name} (+ = centroid)", fontsize=9)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=path.parent if str(path.parent) else ".")
    os.close(fd)
    try:
        fig.savefig(tmp)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
