"""Load the HRP-4-class MJCF model and look up its elements by name.

Every lookup that can miss raises :class:`~balance_sim.exceptions.ModelError`
listing the names that do exist, so a typo in a scenario or a model that lacks
a site fails with a message that says what to write instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import InputError, ModelError
from balance_sim.robot.description import RobotDescription

_KINDS: dict[str, mujoco.mjtObj] = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "sensor": mujoco.mjtObj.mjOBJ_SENSOR,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "keyframe": mujoco.mjtObj.mjOBJ_KEY,
}
_COUNTS: dict[str, str] = {
    "body": "nbody",
    "joint": "njnt",
    "geom": "ngeom",
    "site": "nsite",
    "sensor": "nsensor",
    "actuator": "nu",
    "keyframe": "nkey",
}


def load_model(path: Path | str) -> mujoco.MjModel:
    """Load an MJCF file.

    Args:
        path: The MJCF file (for a configured scene, see
            :func:`balance_sim.sim.scene.build_model`).

    Returns:
        The compiled model.

    Raises:
        InputError: The file does not exist or MuJoCo cannot compile it.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("the model file does not exist", source=str(path))
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise InputError(f"MuJoCo cannot load the model: {exc}", source=str(path)) from exc


def available_names(model: mujoco.MjModel, kind: str) -> list[str]:
    """Return the names of every element of one kind ("body", "site", ...)."""
    obj = _KINDS[kind]
    count = int(getattr(model, _COUNTS[kind]))
    found = (mujoco.mj_id2name(model, obj, i) for i in range(count))
    return [n for n in found if n]


def element_id(model: mujoco.MjModel, kind: str, name: str) -> int:
    """Return the id of a named element.

    Args:
        model: The model.
        kind: One of "body", "joint", "geom", "site", "sensor", "actuator",
            "keyframe".
        name: The element's name.

    Raises:
        ModelError: No element of that kind has that name (the message lists
            the available names).
    """
    if kind not in _KINDS:
        raise ModelError("element kind", kind, _KINDS)
    i = mujoco.mj_name2id(model, _KINDS[kind], name)
    if i < 0:
        raise ModelError(kind, name, available_names(model, kind))
    return int(i)


def body_id(model: mujoco.MjModel, name: str) -> int:
    """Return the id of a body (ModelError if absent)."""
    return element_id(model, "body", name)


def site_id(model: mujoco.MjModel, name: str) -> int:
    """Return the id of a site (ModelError if absent)."""
    return element_id(model, "site", name)


def geom_id(model: mujoco.MjModel, name: str) -> int:
    """Return the id of a geom (ModelError if absent)."""
    return element_id(model, "geom", name)


def sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    """Return where a sensor's values sit in ``data.sensordata``."""
    i = element_id(model, "sensor", name)
    adr = int(model.sensor_adr[i])
    return slice(adr, adr + int(model.sensor_dim[i]))


@dataclass(frozen=True)
class JointIndex:
    """Where the robot's actuated joints sit in the MuJoCo arrays.

    All arrays follow :attr:`RobotDescription.joints` order.

    Attributes:
        qpos: Indices into ``data.qpos``.
        dof: Indices into ``data.qvel`` / ``data.qacc``.
        actuator: Indices into ``data.ctrl``.
        contiguous: True when ``qpos[7:]``, ``qvel[6:]`` and ``ctrl`` hold the
            joints in order, so that slices can replace fancy indexing.
    """

    qpos: NDArray[np.intp]
    dof: NDArray[np.intp]
    actuator: NDArray[np.intp]
    contiguous: bool


def joint_index(model: mujoco.MjModel, robot: RobotDescription) -> JointIndex:
    """Map the robot's actuated joints to qpos, qvel and ctrl indices.

    Raises:
        ModelError: A joint or its actuator is missing.
    """
    jids = [element_id(model, "joint", n) for n in robot.joints]
    qpos = np.array([model.jnt_qposadr[j] for j in jids], dtype=np.intp)
    dof = np.array([model.jnt_dofadr[j] for j in jids], dtype=np.intp)
    act = np.empty(len(jids), dtype=np.intp)
    for k, (j, jname) in enumerate(zip(jids, robot.joints, strict=True)):
        matches = np.flatnonzero(
            (model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
            & (model.actuator_trnid[:, 0] == j)
        )
        if matches.size != 1:
            raise ModelError("actuator of joint", jname, available_names(model, "actuator"))
        act[k] = matches[0]
    n = len(jids)
    contiguous = (
        bool(np.array_equal(qpos, np.arange(7, 7 + n)))
        and bool(np.array_equal(dof, np.arange(6, 6 + n)))
        and bool(np.array_equal(act, np.arange(n)))
    )
    return JointIndex(qpos, dof, act, contiguous)


def standing_qpos(model: mujoco.MjModel, robot: RobotDescription) -> NDArray[np.float64]:
    """Return a copy of the standing keyframe's qpos (base on the floor)."""
    k = element_id(model, "keyframe", robot.standing_key)
    return np.array(model.key_qpos[k], dtype=np.float64)


def standing_targets(model: mujoco.MjModel, robot: RobotDescription) -> NDArray[np.float64]:
    """Return the standing joint angles, rad, in the robot's joint order."""
    return standing_qpos(model, robot)[joint_index(model, robot).qpos]


def robot_mass(model: mujoco.MjModel, robot: RobotDescription) -> float:
    """Return the robot's total mass, kg (the subtree of the base body)."""
    return float(model.body_subtreemass[body_id(model, robot.base_body)])


def robot_geoms(model: mujoco.MjModel, robot: RobotDescription) -> NDArray[np.intp]:
    """Return the ids of the geoms that belong to the robot (not to the world)."""
    base = body_id(model, robot.base_body)
    bodies = [b for b in range(model.nbody) if _is_in_subtree(model, b, base)]
    return np.flatnonzero(np.isin(model.geom_bodyid, bodies)).astype(np.intp)


def _is_in_subtree(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return root == 0


def standing_height(model: mujoco.MjModel, robot: RobotDescription) -> float:
    """Return the robot's height, m, standing straight (every joint at 0).

    The height is the distance from the lowest to the highest point of the
    robot's geoms (their bounding boxes), i.e. from the soles to the top of the
    head.
    """
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    mujoco.mj_kinematics(model, data)
    tops = []
    bottoms = []
    for g in robot_geoms(model, robot):
        center = model.geom_aabb[g, :3]
        half = model.geom_aabb[g, 3:]
        rot = data.geom_xmat[g].reshape(3, 3)
        z = data.geom_xpos[g, 2] + rot[2] @ center
        extent = np.abs(rot[2]) @ half
        tops.append(z + extent)
        bottoms.append(z - extent)
    return float(max(tops) - min(bottoms))
