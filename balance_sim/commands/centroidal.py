"""``balance-sim centroidal STANCE.toml``: solve the centroidal QP of a stance.

Prints the CoM and the contact wrenches (world frame, torque about each
contact point) as a table, or as JSON with ``--json``::

    {"status": "solved", "com": [x, y, z],
     "wrenches": {name: {"force": [...], "torque": [...]}}, "solve_time_us": t}

``solve_time_us`` is the QP's build and solve time (a first, cold solve; not
the support-area computation behind the default desired CoM). Exit status: 0
solved, 3 infeasible (no static equilibrium; ``"com": []`` and no wrenches),
1 solver failure, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from balance_sim.balance.centroidal import CentroidalQP, CentroidalResult, QPStatus
from balance_sim.balance.stance import load_stance
from balance_sim.commands import EXIT_INFEASIBLE
from balance_sim.exceptions import InputError
from balance_sim.outputs import json_ready
from balance_sim.validation import load_toml

NAME = "centroidal"
HELP = (
    "Solve the centroidal QP of a stance file (CoM and contact wrenches): exit 0 solved, "
    "3 infeasible, 2 bad input."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("stance", metavar="STANCE.toml", help="the stance file")
    parser.add_argument(
        "--com-des",
        nargs=2,
        type=float,
        metavar=("X", "Y"),
        default=None,
        help="desired CoM (x, y), m; default: from the CoM support area (--com-target)",
    )
    parser.add_argument(
        "--com-target",
        choices=("centroid", "chebyshev"),
        default="centroid",
        help="desired CoM when --com-des is absent: the support area's centroid (the "
        "paper's choice) or its point of largest margin (default: centroid)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _print_table(result: CentroidalResult, source: str) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    if not result.ok:
        console.print(f"[bold red]{result.status.value}[/]: {result.message}")
        return
    x, y, z = result.com
    console.print(
        f"{source}: [bold green]solved[/] in {result.total_time_us:.0f} us; "
        f"CoM = ({x:.4f}, {y:.4f}, {z:.3f}) m, desired ({result.com_des[0]:.4f}, "
        f"{result.com_des[1]:.4f}) m"
    )
    table = Table(title="contact wrenches (world frame, torque about the contact point)")
    table.add_column("contact")
    for label in ("fx", "fy", "fz"):
        table.add_column(f"{label} (N)", justify="right")
    for label in ("tx", "ty", "tz"):
        table.add_column(f"{label} (N m)", justify="right")
    for name, w in result.wrenches.items():
        table.add_row(name, *(f"{v:.2f}" for v in w.force), *(f"{v:.3f}" for v in w.torque))
    console.print(table)
    r = result.residuals
    console.print(
        f"residuals: Newton-Euler {r.newton_euler:.1e}, equalities {r.equality:.1e}, "
        f"inequalities {r.inequality:.1e}"
    )


def run(args: argparse.Namespace) -> int:
    """Solve and print; return the exit status."""
    load_toml(args.stance, kind="stance")  # a scenario given here: say so
    stance = load_stance(args.stance)
    com_des = args.com_des
    if com_des is not None and not all(math.isfinite(v) for v in com_des):
        raise InputError(f"must be two finite numbers, m; got {com_des}", field="--com-des")
    qp = CentroidalQP(
        stance.mass,
        gravity=stance.gravity,
        com_height=stance.com_height,
        com_bounds=stance.com_bounds,
    )
    result = qp.solve_contacts(stance.contacts, com_des, com_target=args.com_target)
    if args.json:
        json.dump(json_ready(result.as_dict()), sys.stdout)
        sys.stdout.write("\n")
    else:
        _print_table(result, str(args.stance))
    if result.status is QPStatus.SOLVED:
        return 0
    if result.status is QPStatus.INFEASIBLE:
        return EXIT_INFEASIBLE
    print(f"balance-sim centroidal: error: {result.message}", file=sys.stderr)
    return 1
