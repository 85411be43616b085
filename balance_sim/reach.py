"""Whether a palm can reach the wall point a scenario asks for, from the standing posture.

The robot stands in its description's standing keyframe (soles at z = 0,
their midpoint at the origin, x forward); only the joints between the base
and the palm move (the waist's and the arm's), within their limits. The palm
reaches the point ``(x, y, z)`` of the wall ``x = wall_distance`` when damped
least squares on those joints brings the palm site there (within
:data:`POSITION_TOL`) with its normal along the wall's (site z axis along
-x, within :data:`ANGLE_TOL_DEG`). Collisions are not considered. The
reachable range of ``wall_distance`` at a palm height and lateral position is
found by bisection on that test.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import InputError
from balance_sim.robot.robots import get_robot

#: Largest palm position error that counts as reached, m.
POSITION_TOL = 0.005
#: Largest angle between the palm's normal and the wall's that counts as reached, deg.
ANGLE_TOL_DEG = 5.0
#: Wall distances searched for a reachable one when the asked one is not, m.
_SEARCH = tuple(np.round(np.arange(0.05, 1.01, 0.05), 3))
#: The joint types the reach test moves.
_MOVABLE = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
#: Bisection's resolution, m.
_RESOLUTION = 0.005


@dataclass(frozen=True)
class ReachRange:
    """The wall distances at which a palm reaches a given height and lateral position.

    Attributes:
        lateral: The palm's y, m.
        height: The palm's height above the soles, m.
        nearest: Smallest reachable wall distance, m (None: none is).
        farthest: Largest reachable wall distance, m (None: none is).
    """

    lateral: float
    height: float
    nearest: float | None
    farthest: float | None


class _Arm:
    """The scene model in the standing posture and the joints from the base to one palm."""

    def __init__(self, robot: str, palm: str) -> None:
        desc = get_robot(robot)
        self.model = desc.scene_spec().compile()
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(desc.standing_key).id)
        self.q0 = self.data.qpos.copy()
        self.site = self.model.site(desc.site(palm)).id
        joints = _chain_joints(self.model, int(self.model.site_bodyid[self.site]))
        self.qadr = np.array([j.qposadr[0] for j in joints])
        self.dadr = np.array([j.dofadr[0] for j in joints])
        self.lo = np.array([j.range[0] for j in joints])
        self.hi = np.array([j.range[1] for j in joints])

    def reaches(self, target: NDArray[np.float64], iterations: int = 300) -> bool:
        """Return whether the palm reaches ``target`` facing the wall (see the module)."""
        m, d = self.model, self.data
        d.qpos[:] = self.q0
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        wall_normal = np.array([-1.0, 0.0, 0.0])
        for _ in range(iterations):
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            ep = target - d.site_xpos[self.site]
            z = d.site_xmat[self.site].reshape(3, 3)[:, 2]
            ez = np.cross(z, wall_normal)
            angle = np.degrees(np.arccos(np.clip(z @ wall_normal, -1.0, 1.0)))
            if np.linalg.norm(ep) < 0.1 * POSITION_TOL and angle < 0.1 * ANGLE_TOL_DEG:
                return True
            mujoco.mj_jacSite(m, d, jp, jr, self.site)
            jac = np.vstack([jp[:, self.dadr], 0.3 * jr[:, self.dadr]])
            err = np.concatenate([ep, 0.3 * ez])
            dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
            d.qpos[self.qadr] = np.clip(d.qpos[self.qadr] + dq, self.lo, self.hi)
        return bool(np.linalg.norm(ep) < POSITION_TOL and angle < ANGLE_TOL_DEG)


def _chain_joints(model: mujoco.MjModel, body: int) -> list[Any]:
    """Return the hinge and slide joints of ``body`` and its ancestors (base to body)."""
    joints = []
    while body > 0:
        for j in range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]):
            if int(model.jnt_type[j]) in _MOVABLE:
                joints.append(model.joint(j))
        body = int(model.body_parentid[body])
    return joints[::-1]


@functools.cache
def _arm(robot: str, palm: str) -> _Arm:
    return _Arm(robot, palm)


@functools.cache
def reaches(robot: str, palm: str, wall_distance: float, lateral: float, height: float) -> bool:
    """Return whether ``palm`` (a logical site) reaches the wall point from the standing posture."""
    return _arm(robot, palm).reaches(np.array([wall_distance, lateral, height]))


def reach_range(robot: str, palm: str, lateral: float, height: float) -> ReachRange:
    """Return the wall distances at which ``palm`` reaches ``(lateral, height)`` (bisection)."""
    ok = [x for x in _SEARCH if reaches(robot, palm, float(x), lateral, height)]
    if not ok:
        return ReachRange(lateral, height, None, None)

    def edge(inside: float, outside: float) -> float:
        while abs(outside - inside) > _RESOLUTION:
            mid = 0.5 * (inside + outside)
            if reaches(robot, palm, mid, lateral, height):
                inside = mid
            else:
                outside = mid
        return inside

    near, far = float(ok[0]), float(ok[-1])
    nearest = edge(near, near - 0.05) if near > _SEARCH[0] else near
    farthest = edge(far, far + 0.05)
    return ReachRange(lateral, height, nearest, farthest)


def check_reach(
    robot: str, palms: list[tuple[str, str]], point: tuple[float, float, float], source: str
) -> None:
    """Refuse a wall point ``(wall_distance, palm_lateral, palm_height)`` a palm cannot reach.

    Args:
        robot: The robot's name.
        palms: (contact name, logical palm site) of each palm contact.
        point: The scene's wall distance, palm lateral position and height, m.
        source: The scenario file, for the message.

    Raises:
        InputError: naming the scene fields and the reachable wall distances.
    """
    x, y, z = point
    for name, site in palms:
        if reaches(robot, site, x, y, z):
            continue
        r = reach_range(robot, site, y, z)
        where = (
            f"it reaches wall distances from {r.nearest:.3f} to {r.farthest:.3f} m there"
            if r.nearest is not None and r.farthest is not None
            else "no wall distance lets it reach that height and lateral position"
        )
        raise InputError(
            f"the palm of contact '{name}' ({site}) cannot reach the wall point "
            f"scene.wall_distance = {x} m, scene.palm_lateral = {y} m, scene.palm_height = "
            f"{z} m from the standing posture (the waist's and the arm's joints within their "
            f"limits, the palm flat on the wall, collisions not considered): {where}",
            source=source,
        )
