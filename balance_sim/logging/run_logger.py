"""The interface of a run's logger, doing nothing: what a run with ``--no-log`` holds.

:class:`~balance_sim.logging.rerun_log.RerunLogger` implements every method
(an .rrd file). Positions are in metres in the world frame, forces in
newtons, times in seconds.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import mujoco
from numpy.typing import ArrayLike


class RunLogger:
    """The logging interface, doing nothing (a run with ``--no-log``).

    :class:`RerunLogger` implements every method. Positions are in metres in
    the world frame, forces in newtons, times in seconds.

    Attributes:
        path: The file written, or None.
        enabled: Whether anything is written (a caller may skip building
            what it would log).
    """

    path: Path | None = None
    enabled: bool = False

    def set_time(self, t: float) -> None:
        """Set the simulation time, s, of what is logged next."""

    def log_bodies(self, data: mujoco.MjData) -> None:
        """Log the world pose of every moving body (``data.xpos``, ``data.xquat``)."""

    def log_wrench(
        self, contact: str, point: ArrayLike, force: ArrayLike, kind: str = "measured"
    ) -> None:
        """Log a contact force as an arrow at its point.

        Args:
            contact: Contact name ("left_sole", "palm"...).
            point: Application point, m, world frame.
            force: Force that the environment exerts on the robot, N, world frame.
            kind: "measured" or "target".
        """

    def log_com(
        self,
        measured: ArrayLike | None = None,
        ground_truth: ArrayLike | None = None,
        target: ArrayLike | None = None,
    ) -> None:
        """Log CoM positions, m, and their projections on the floor."""

    def log_scalar(self, name: str, value: float | ArrayLike) -> None:
        """Log a scalar (or a small vector) at ``plots/<name>``.

        A name "group/series" puts the series in the group's panel ("force/target").
        """

    def log_scalars(self, values: Mapping[str, float | ArrayLike]) -> None:
        """Log several scalars, see :meth:`log_scalar`."""

    def log_support_area(self, vertices: ArrayLike, name: str = "csa") -> None:
        """Log a floor polygon (vertices (k, 2) x, y in m) when it differs from the last one."""

    def log_wall_path(self, points: ArrayLike, hand: str = "") -> None:
        """Log a planned hand path on the wall, (k, 3) m, once (``hand``: empty for the first)."""

    def log_floor_path(self, points: ArrayLike, sole: str) -> None:
        """Log a scheduled sole's planned path on the floor, (k, 3) m, once."""

    def log_hand(self, position: ArrayLike, hand: str = "") -> None:
        """Add a hand's position, m, to its trace (``hand``: empty for the first hand)."""

    def log_event(self, text: str, level: str = "INFO") -> None:
        """Log a text event (state transition "INFO", fault "WARN"/"ERROR")."""

    def close(self) -> None:
        """Write everything still buffered and close the file."""

    def __enter__(self) -> RunLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
