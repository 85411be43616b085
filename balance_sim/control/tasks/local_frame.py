"""A frame task whose axes are, each tick, position-controlled or velocity-fed.

The command's axes are the frame's local ones (linear first): the *local
twist* from the frame to its reference is ``t = (R^T (p_ref - p), log(R^T
R_ref))``. A reference moving at velocity ``u`` (local axes) adds ``u dt /
gain`` to it (the feed-forward), so that it is tracked without the lag ``u
/ K``; a *velocity-fed* axis has ``u dt / gain`` alone, so that the IK
moves it at ``u`` whatever its position (an admittance axis, whose position
target would be inside the wall). :class:`LocalFrameTask`'s error is minus
that twist in world axes, ``e = -blockdiag(R, R) t``, and its Jacobian the
frame's world Jacobian (MuJoCo's ``mj_jacSite``/``mj_jacBody``): mink's
first-order law ``J dq = -gain e`` then moves the frame by ``gain`` times
the twist per tick (to first order, as mink's FrameTask near its target).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.control.rotations import rotation_log
from balance_sim.jit import kernel
from balance_sim.robot import mjcf

Vec = NDArray[np.float64]


@dataclass
class FrameCommand:
    """What one frame task does this tick.

    Attributes:
        position: Reference position, world, m (for position-controlled axes).
        rotation: Reference orientation, world from frame (for position-
            controlled axes).
        feed: (6,) bool, local axes (vx, vy, vz, wx, wy, wz) that are
            velocity-fed instead of position-controlled.
        twist: (6,) velocity of the fed axes, frame's local axes, m/s and rad/s.
        feedforward: (6,) velocity of the reference along the position-
            controlled axes, local axes, m/s and rad/s.
    """

    position: Vec
    rotation: NDArray[np.float64]
    feed: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(6, dtype=bool))
    twist: Vec = field(default_factory=lambda: np.zeros(6))
    feedforward: Vec = field(default_factory=lambda: np.zeros(6))

    @staticmethod
    def hold(position: Vec, rotation: NDArray[np.float64]) -> FrameCommand:
        """Return a command that holds a pose (every axis position-controlled)."""
        return FrameCommand(np.array(position, float), np.array(rotation, float))


class LocalFrameTask(mink.Task):
    """A site's or a body's pose, commanded axis by axis (see the module docstring).

    Args:
        model: The robot's MjModel.
        kind: "site" or "body".
        name: Frame name.
        position_cost: mink cost of the linear axes, 1/m.
        orientation_cost: mink cost of the angular axes, 1/rad.
        gain: mink task gain in (0, 1].

    Raises:
        ModelError: no such frame.
    """

    k = 6

    def __init__(
        self,
        model: mujoco.MjModel,
        kind: str,
        name: str,
        position_cost: float,
        orientation_cost: float,
        gain: float,
    ):
        cost = np.array([position_cost] * 3 + [orientation_cost] * 3, dtype=float)
        super().__init__(cost=cost, gain=gain)
        self.kind = kind
        self.name = name
        self.id = mjcf.site_id(model, name) if kind == "site" else mjcf.body_id(model, name)
        self.command = FrameCommand.hold(np.zeros(3), np.eye(3))
        self.dt = 1.0
        self._scale = 1.0 / gain
        self._views: tuple[mujoco.MjData, Vec, NDArray[np.float64]] | None = None

    def set_command(self, command: FrameCommand, dt: float) -> None:
        """Set this tick's command; ``dt`` (s) scales its velocities into the error."""
        self.command = command
        self.dt = float(dt)
        self._scale = self.dt / self.gain

    def pose(self, data: mujoco.MjData) -> tuple[Vec, NDArray[np.float64]]:
        """Return the frame's (position, rotation) in ``data`` (views into it)."""
        views = self._views
        if views is None or views[0] is not data:
            if self.kind == "site":
                p, r = data.site_xpos[self.id], data.site_xmat[self.id].reshape(3, 3)
            else:
                p, r = data.xpos[self.id], data.xmat[self.id].reshape(3, 3)
            views = self._views = (data, p, r)
        return views[1], views[2]

    def compute_error(self, configuration: mink.Configuration) -> Vec:
        """Return minus the command's local twist (with its velocities), world axes."""
        model, data = configuration.model, configuration.data
        out = np.empty(6)
        self.rows_into(model, data, np.empty((3, model.nv)), np.empty((3, model.nv)), out)
        return out

    def compute_jacobian(self, configuration: mink.Configuration) -> NDArray[np.float64]:
        """Return the frame's world Jacobian (linear rows first)."""
        out = np.empty((6, configuration.model.nv))
        self.rows_into(configuration.model, configuration.data, out[:3], out[3:], np.empty(6))
        return out

    def rows_into(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        linear: NDArray[np.float64],
        angular: NDArray[np.float64],
        error: Vec,
    ) -> None:
        """Write the Jacobian rows (linear, angular: (3, nv), C-contiguous) and the error (6,)."""
        if self.kind == "site":
            mujoco.mj_jacSite(model, data, linear, angular, self.id)
        else:
            mujoco.mj_jacBody(model, data, linear, angular, self.id)
        p, rot = self.pose(data)
        cmd = self.command
        command_error(
            p, rot, cmd.position, cmd.rotation, cmd.feed, cmd.twist, cmd.feedforward,
            self._scale, error,
        )  # fmt: skip


@kernel
def command_error(
    p: Vec,
    rot: NDArray[np.float64],
    p_ref: Vec,
    rot_ref: NDArray[np.float64],
    feed: NDArray[np.bool_],
    twist: Vec,
    feedforward: Vec,
    scale: float,
    out: Vec,
) -> None:
    """Write a frame task's error into ``out`` (6,): see the module docstring.

    Args:
        p: The frame's position, world, m.
        rot: Its rotation, world from frame.
        p_ref: The reference position, world, m.
        rot_ref: The reference rotation.
        feed: (6,) the velocity-fed local axes.
        twist: (6,) their velocity, local axes.
        feedforward: (6,) the reference's velocity, local axes.
        scale: ``dt / gain``, s.
        out: (6,) receives ``-blockdiag(R, R) t``.
    """
    t = np.empty(6)
    t[:3] = rot.T @ (p_ref - p)
    t[3:] = rotation_log(rot.T @ rot_ref)
    for i in range(6):
        t[i] = twist[i] * scale if feed[i] else t[i] + feedforward[i] * scale
    out[:3] = -(rot @ t[:3])
    out[3:] = -(rot @ t[3:])
