"""The layout a run's .rrd opens on in the rerun viewer.

Left: the 3D scene (robot, floor, wall, contact wrenches, CoM, support area).
Right: one time-series panel per plot group (hand normal force, CoM x, feet
vertical forces, QP solve time, then any other group the run logged), and
the events log (state-machine transitions, faults) under them.

A plot group is the first part of a scalar's name: the logger writes
``log_scalar("force/target", ...)`` at ``plots/force/target``, which the
``force`` panel shows.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import rerun.blueprint as rrb

#: Root of the 3D scene's entities.
WORLD = "world"
#: Root of the time series; a group ``g`` lives under ``plots/g``.
PLOTS = "plots"
#: Entity of the text events.
EVENTS = "events"
#: Timeline of the simulation time.
TIMELINE = "sim"

#: The standard plot groups, in display order, with their panel titles.
PLOT_GROUPS: dict[str, str] = {
    "force": "Hand normal force [N]",
    "com": "CoM x [m]",
    "feet": "Feet vertical forces [N]",
    "qp": "QP solve time [ms]",
}


def ordered_groups(groups: Iterable[str]) -> list[str]:
    """Return the standard groups first (in :data:`PLOT_GROUPS` order), then the others sorted."""
    given = set(groups)
    standard = [g for g in PLOT_GROUPS if g in given]
    return standard + sorted(given - set(PLOT_GROUPS))


def default_blueprint(
    groups: Sequence[str] | None = None,
    *,
    eye: Sequence[float] = (2.2, -2.4, 1.5),
    look_at: Sequence[float] = (0.3, 0.0, 0.7),
) -> rrb.Blueprint:
    """Build the default layout.

    Args:
        groups: Plot groups to show, one panel each (default: the standard
            ones); ordered by :func:`ordered_groups`.
        eye: Initial 3D camera position, m, world frame (default: in front
            and to the right of a robot standing at the origin facing +x).
        look_at: Point the camera looks at, m.

    Returns:
        The blueprint, to pass to ``RecordingStream.send_blueprint``.
    """
    names = ordered_groups(PLOT_GROUPS if groups is None else groups)
    plots = [
        rrb.TimeSeriesView(
            origin=f"{PLOTS}/{group}",
            name=PLOT_GROUPS.get(group, group),
            plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop),
        )
        for group in names
    ]
    scene = rrb.Spatial3DView(
        origin=WORLD,
        name="Scene",
        eye_controls=rrb.EyeControls3D(
            position=list(eye), look_target=list(look_at), eye_up=[0.0, 0.0, 1.0]
        ),
    )
    events = rrb.TextLogView(origin=EVENTS, name="Events")
    right = rrb.Vertical(*plots, events, row_shares=[*([2.0] * len(plots)), 1.0])
    return rrb.Blueprint(
        rrb.Horizontal(scene, right, column_shares=[3.0, 2.0]),
        rrb.TimePanel(timeline=TIMELINE, expanded=False),
        collapse_panels=True,
    )
