"""The layout a run's .rrd opens on in the rerun viewer.

Left: the 3D scene (robot, floor, wall, contact wrenches, CoM, support area,
the hand's trace), seen from the robot's side of the wall: the robot stands
at the origin facing +x, the wall at x = 0.5 m (the shipped scenarios), and
the camera stands behind the robot's right shoulder, looking at the palm's
height over the feet, so that the robot, its right palm on the wall and the
support area on the floor are in view. Labels are hidden (the viewer's
selection panel names an entity). Right: one time-series panel per plot
group, titled with the unit of its data, and the events log under them;
with a video (``run.mp4``), a video panel above the plots.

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
#: Entity of the hand's trace (one point per tick, shown up to the time cursor).
HAND_TRACE = f"{WORLD}/hand_trace"
#: Entity of the run's video, when it has one.
VIDEO = "video"
#: Timeline of the simulation time.
TIMELINE = "sim"

#: The plot groups the runner logs, in display order, with their panel titles
#: (the unit is that of the data logged in the group).
PLOT_GROUPS: dict[str, str] = {
    "force": "Hand normal force [N]",
    "com_x": "CoM x [m]",
    "com_y": "CoM y [m]",
    "feet_fz": "Feet vertical forces [N]",
    "friction": "Wall friction coefficient [-]",
    "timing": "QP solve time [us]",
}

#: Default 3D camera, m, world frame: behind the robot's right shoulder.
EYE = (-1.1, -2.1, 1.6)
#: Default point the camera looks at, m: between the feet and the palm.
LOOK_AT = (0.2, -0.1, 0.7)


def ordered_groups(groups: Iterable[str]) -> list[str]:
    """Return the standard groups first (in :data:`PLOT_GROUPS` order), then the others sorted."""
    given = set(groups)
    standard = [g for g in PLOT_GROUPS if g in given]
    return standard + sorted(given - set(PLOT_GROUPS))


def default_blueprint(
    groups: Sequence[str] | None = None,
    *,
    eye: Sequence[float] = EYE,
    look_at: Sequence[float] = LOOK_AT,
    video: bool = False,
) -> rrb.Blueprint:
    """Build the default layout.

    Args:
        groups: Plot groups to show, one panel each (default: the standard
            ones); ordered by :func:`ordered_groups`.
        eye: Initial 3D camera position, m, world frame.
        look_at: Point the camera looks at, m.
        video: Add a panel for the video at :data:`VIDEO`.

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
    trace_range = rrb.VisibleTimeRange(
        TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    scene = rrb.Spatial3DView(
        origin=WORLD,
        name="Scene",
        eye_controls=rrb.EyeControls3D(
            position=list(eye), look_target=list(look_at), eye_up=[0.0, 0.0, 1.0]
        ),
        overrides={HAND_TRACE: rrb.VisibleTimeRanges([trace_range])},
    )
    events = rrb.TextLogView(origin=EVENTS, name="Events")
    panels: list[rrb.View] = [*plots, events]
    shares = [*([2.0] * len(plots)), 1.0]
    if video:
        panels.insert(0, rrb.Spatial2DView(origin=VIDEO, name="Video (run.mp4)"))
        shares.insert(0, 4.0)
    right = rrb.Vertical(*panels, row_shares=shares)
    return rrb.Blueprint(
        rrb.Horizontal(scene, right, column_shares=[3.0, 2.0]),
        rrb.TimePanel(timeline=TIMELINE, expanded=False),
        collapse_panels=True,
    )
