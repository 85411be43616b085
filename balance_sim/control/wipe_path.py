"""The wiping path: where the palm slides on the wall, and how fast.

The path lives in the wall plane, in world coordinates (y, z): the wall's
normal is x. It starts at the press point (the scenario's
``scene.palm_lateral``, ``scene.palm_height``) at the time sliding starts and
is made of motions from rest to rest (a stroke, or the whole circle), each
with the speed profile of :mod:`~balance_sim.control.rest_to_rest`.

The planned velocity gives the sliding direction of the palm contact each
tick (the direction of the kinetic friction, against it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.control.rest_to_rest import rest_to_rest
from balance_sim.control.spec import ForceProfile, WipeSpec

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class PathSample:
    """The path at one instant.

    Attributes:
        position: Planned palm position in the wall plane, (y, z) world, m.
        velocity: Its velocity, (y, z), m/s.
        sliding: Whether the planned speed is above ``min_speed`` (the palm is
            meant to slide, not to stick), and the time is inside the wipe.
    """

    position: Vec
    velocity: Vec
    sliding: bool


@dataclass(frozen=True)
class WipePath:
    """The wiping path of a scenario (see the module docstring).

    Attributes:
        spec: The ``[wipe]`` table.
        origin: The press point, (y, z) world, m.
        t_start: Time sliding starts, s (the controller's clock).
    """

    spec: WipeSpec
    origin: Vec
    t_start: float

    @classmethod
    def for_hold(
        cls, wipe: WipeSpec | None, force: ForceProfile, press_point: tuple[float, float]
    ) -> WipePath | None:
        """Return the path of a wipe during a force profile's hold (None without a wipe).

        It starts at the press point ((y, z) world, m) ``wipe.start`` seconds
        after the hold begins (time from the start of the run).
        """
        if wipe is None:
            return None
        origin = np.array([float(press_point[0]), float(press_point[1])])
        return cls(wipe, origin, force.approach + force.ramp_up + wipe.start)

    def points_3d(self, wall_x: float, n: int = 400) -> Vec:
        """Return the path's points in the world, (n, 3) m, on the wall face at x = wall_x."""
        yz = self.points(n)
        return np.column_stack([np.full(len(yz), float(wall_x)), yz])

    @property
    def t_end(self) -> float:
        """Time sliding ends, s."""
        return self.t_start + self.spec.duration

    def sample(self, t: float) -> PathSample:
        """Return the planned palm position and velocity at time t (s)."""
        sp = self.spec
        o = np.asarray(self.origin, dtype=float)
        tau = t - self.t_start
        if tau <= 0.0 or tau >= sp.duration:
            end = tau >= sp.duration
            return PathSample(self._end_point() if end else o.copy(), np.zeros(2), False)
        k = min(int(tau // sp.segment_time), sp.segments - 1)
        s, s_dot = rest_to_rest(
            tau - k * sp.segment_time, sp.segment_length, sp.speed, sp.accel_time
        )
        if sp.pattern == "strokes":
            sign = 1.0 if k % 2 == 0 else -1.0
            y0 = o[0] if k % 2 == 0 else o[0] + sp.stroke_length
            pos = np.array([y0 + sign * s, o[1]])
            vel = np.array([sign * s_dot, 0.0])
        else:
            r = sp.radius
            theta = -0.5 * math.pi + s / r
            centre = o + np.array([0.0, r])
            pos = centre + r * np.array([math.cos(theta), math.sin(theta)])
            vel = s_dot * np.array([-math.sin(theta), math.cos(theta)])
        return PathSample(pos, vel, bool(s_dot > sp.min_speed))

    def _end_point(self) -> Vec:
        sp = self.spec
        o = np.asarray(self.origin, dtype=float)
        if sp.pattern == "strokes":
            return o + np.array([sp.stroke_length if sp.strokes % 2 else 0.0, 0.0])
        theta = -0.5 * math.pi + sp.segment_length / sp.radius
        return (
            o
            + np.array([0.0, sp.radius])
            + sp.radius * np.array([math.cos(theta), math.sin(theta)])
        )

    def points(self, n: int = 400) -> Vec:
        """Return n points of the whole path, (n, 2) (y, z) m, for plots and the log."""
        ts = np.linspace(self.t_start, self.t_end, max(2, n))
        pts = np.array([self.sample(float(t)).position for t in ts[:-1]])
        return np.vstack([pts, self._end_point()])
