"""A frame task whose error is set axis by axis each tick: position-controlled or velocity-fed.

See :class:`FrameCommand` and :class:`LocalFrameTask`.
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
            controlled axes, local axes, m/s and rad/s: added to the position
            error as ``feedforward * dt / gain`` so that a moving reference is
            tracked without the lag v / K.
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
    """A frame task whose error is set per tick, axis by axis (see :class:`FrameCommand`).

    The error is the local twist towards the reference (linear first), as in
    mink's FrameTask near its target; the Jacobian is minus the frame's body
    Jacobian. Fed axes get ``twist * dt / gain``, so that the IK moves them at
    that velocity.

    Args:
        model: The robot's MjModel.
        kind: "site" or "body".
        name: Frame name.
        position_cost: mink cost of the linear axes, 1/m.
        orientation_cost: mink cost of the angular axes, 1/rad.
        gain: mink task gain in (0, 1].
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
        if kind == "site":
            self.id = description.site_id(model, name)
        else:
            self.id = description.body_id(model, name)
        self._jw = np.zeros((6, model.nv))
        self._jac = np.zeros((6, model.nv))
        self._err = np.zeros(6)

    def pose(self, data: mujoco.MjData) -> tuple[Vec, NDArray[np.float64]]:
        """Return the frame's (position, rotation) in ``data``."""
        if self.kind == "site":
            return data.site_xpos[self.id], data.site_xmat[self.id].reshape(3, 3)
        return data.xpos[self.id], data.xmat[self.id].reshape(3, 3)

    def set_command(
        self, model: mujoco.MjModel, data: mujoco.MjData, cmd: FrameCommand, dt: float
    ) -> None:
        """Refresh the error and the Jacobian at the configuration in ``data``."""
        p, rot = self.pose(data)
        err = self._err
        err[:3] = rot.T @ (cmd.position - p)
        err[3:] = rotation_log(rot.T @ cmd.rotation)
        # any() on the lists: a tenth of numpy's any() on 6 elements
        if any(cmd.feedforward.tolist()):
            err += cmd.feedforward * dt / self.gain
        feed = cmd.feed
        if True in feed.tolist():
            err[feed] = cmd.twist[feed] * dt / self.gain
        # the IK solves J dq = -gain * e: with e the twist towards the reference,
        # J = -(body Jacobian)
        if self.kind == "site":
            mujoco.mj_jacSite(model, data, self._jw[:3], self._jw[3:], self.id)
        else:
            mujoco.mj_jacBody(model, data, self._jw[:3], self._jw[3:], self.id)
        np.matmul(rot.T, self._jw[:3], out=self._jac[:3])
        np.matmul(rot.T, self._jw[3:], out=self._jac[3:])
        np.negative(self._jac, out=self._jac)

    def compute_error(self, configuration: mink.Configuration) -> Vec:
        """Return the error set by :meth:`set_command`."""
        return self._err

    def compute_jacobian(self, configuration: mink.Configuration) -> NDArray[np.float64]:
        """Return the Jacobian set by :meth:`set_command`."""
        return self._jac
