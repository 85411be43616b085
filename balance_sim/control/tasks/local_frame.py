"""A frame task whose axes are, each tick, position-controlled or velocity-fed.

The error of :class:`LocalFrameTask` is the twist, in the frame's local axes
(linear first), from the frame to its reference, as mink's FrameTask near its
target: ``e = (R^T (p_ref - p), log(R^T R_ref))``; its Jacobian is minus the
frame's body Jacobian, so that mink's first-order law ``J dq = -gain e``
moves the frame by ``gain e`` per tick. A reference moving at velocity ``u``
(local axes) adds ``u dt / gain`` to the error (the feed-forward), so that
it is tracked without the lag ``u / K``. A *velocity-fed* axis has the error
``u dt / gain`` alone: the IK moves it at ``u`` whatever its position (an
admittance axis, whose position target would be inside the wall).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.control.rotations import rotation_log
from balance_sim.robot import description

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
        self.id = (
            description.site_id(model, name) if kind == "site" else description.body_id(model, name)
        )
        self.command = FrameCommand.hold(np.zeros(3), np.eye(3))
        self.dt = 1.0

    def set_command(self, command: FrameCommand, dt: float) -> None:
        """Set this tick's command; ``dt`` (s) scales its velocities into the error."""
        self.command = command
        self.dt = float(dt)

    def pose(self, data: mujoco.MjData) -> tuple[Vec, NDArray[np.float64]]:
        """Return the frame's (position, rotation) in ``data`` (views)."""
        if self.kind == "site":
            return data.site_xpos[self.id], data.site_xmat[self.id].reshape(3, 3)
        return data.xpos[self.id], data.xmat[self.id].reshape(3, 3)

    def compute_error(self, configuration: mink.Configuration) -> Vec:
        """Return the local twist towards the command's reference, with its velocities."""
        p, rot = self.pose(configuration.data)
        cmd = self.command
        err = np.concatenate([rot.T @ (cmd.position - p), rotation_log(rot.T @ cmd.rotation)])
        scale = self.dt / self.gain
        err += cmd.feedforward * scale
        err[cmd.feed] = cmd.twist[cmd.feed] * scale
        return err

    def compute_jacobian(self, configuration: mink.Configuration) -> NDArray[np.float64]:
        """Return minus the frame's body Jacobian (local axes, linear first)."""
        model, data = configuration.model, configuration.data
        jac = np.zeros((6, model.nv))
        if self.kind == "site":
            mujoco.mj_jacSite(model, data, jac[:3], jac[3:], self.id)
        else:
            mujoco.mj_jacBody(model, data, jac[:3], jac[3:], self.id)
        rot_t = self.pose(data)[1].T
        return -np.vstack([rot_t @ jac[:3], rot_t @ jac[3:]])
