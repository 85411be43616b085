"""A hand's path on the wall: the ``[wipe]`` pattern, or its own schedule's moves.

- A hand contact with ``mode = "sliding"`` and no phases follows the
  scenario's ``[wipe]`` pattern from its press point during its hold
  (:class:`~balance_sim.control.wipe_path.WipePath`).
- A hand contact with phases (``[[contact.phase]]``,
  :mod:`~balance_sim.control.schedule`) follows its sliding phases' moves
  from its press point (:class:`SchedulePath`): it slides during a sliding
  phase (above ``min_speed``) and holds still in a fixed or prescribed one.

Both give the palm's planned position and velocity in the wall plane, (y, z)
world, and the sliding settings of ``[wipe]`` (friction source, direction,
sticking speed; :class:`~balance_sim.control.spec.WipeSpec`'s defaults
without the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.control.schedule import ContactSchedule
from balance_sim.control.spec import HandSpec, WipeSpec
from balance_sim.control.wipe_path import PathSample, WipePath

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class SchedulePath:
    """A hand's path made of its schedule's sliding phases (see the module docstring).

    Attributes:
        spec: The sliding settings (the ``[wipe]`` table or its defaults).
        origin: The press point, (y, z) world, m.
        schedule: The hand contact's schedule; it slides at least once.
    """

    spec: WipeSpec
    origin: Vec
    schedule: ContactSchedule

    @property
    def t_start(self) -> float:
        """Time the first sliding phase starts, s."""
        window = self.schedule.slide_window
        assert window is not None
        return window[0]

    @property
    def t_end(self) -> float:
        """Time the last sliding phase's move ends, s."""
        window = self.schedule.slide_window
        assert window is not None
        return window[1]

    def sample(self, t: float) -> PathSample:
        """Return the planned palm position and velocity at time t (s)."""
        s = self.schedule.sample(t)
        velocity = np.array(s.velocity[1:])
        sliding = s.mode == "sliding" and float(np.hypot(*velocity)) > self.spec.min_speed
        return PathSample(self.origin + s.offset[1:], velocity, bool(sliding))

    def points(self, n: int = 400) -> Vec:
        """Return n points of the whole path, (n, 2) (y, z) m, for plots and the log."""
        ts = np.linspace(self.t_start, self.t_end, max(2, n))
        return np.array([self.sample(float(t)).position for t in ts])

    def points_3d(self, wall_x: float, n: int = 400) -> Vec:
        """Return the path's points in the world, (n, 3) m, on the wall face at x = wall_x."""
        yz = self.points(n)
        return np.column_stack([np.full(len(yz), float(wall_x)), yz])


#: A hand's path: the wipe pattern's or its schedule's.
PalmPath = WipePath | SchedulePath


def palm_path(hand: HandSpec, wipe: WipeSpec | None) -> PalmPath | None:
    """Return a hand's path on the wall (None: it never slides).

    Args:
        hand: The hand contact, its profile and press point.
        wipe: The scenario's ``[wipe]`` table, or None.
    """
    contact = hand.contact
    origin = np.array([float(hand.press[0]), float(hand.press[1])])
    if contact.phase:
        schedule = contact.schedule
        if schedule.slide_window is None:
            return None
        return SchedulePath(wipe if wipe is not None else WipeSpec(), origin, schedule)
    if contact.mode == "sliding":
        return WipePath.for_hold(wipe, hand.force, hand.press)
    return None
