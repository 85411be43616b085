"""A MuJoCo model's visible geoms as rerun archetypes, in their bodies' frames.

Boxes, spheres, ellipsoids, capsules, cylinders and meshes are drawn as
themselves, planes as thin boxes whose top face is the plane, each with its
model colour (its material's when the geom keeps MuJoCo's default rgba, as
in MuJoCo's viewer). Height fields and SDFs are not drawn. Entity paths:
``world/robot/<body>/<geom>`` for moving bodies, ``world/scene/<body>/<geom>``
for bodies welded to the world, ``world/scene/<geom>`` for the world body's own
geoms (the floor).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import rerun as rr
from numpy.typing import NDArray

from balance_sim.logging.blueprint import WORLD

Color = tuple[int, int, int, int]

#: MuJoCo's viewer shows geom groups 0-2 by default; 3+ usually hold collision-only geoms.
DEFAULT_GEOM_GROUPS = (0, 1, 2)
#: Half-extent, m, drawn for a plane whose size is 0 (infinite in MuJoCo).
INFINITE_PLANE_HALF_SIZE = 5.0
#: Thickness, m, of the box that stands for a plane (its top face is the plane).
PLANE_THICKNESS = 0.002
_MJ_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)


def rerun_quaternion(wxyz: NDArray[np.float64]) -> rr.Quaternion:
    """Return a MuJoCo quaternion (w, x, y, z) as rerun's (x, y, z, w)."""
    w, x, y, z = (float(c) for c in wxyz)
    return rr.Quaternion(xyzw=[x, y, z, w])


def _rgba255(rgba: NDArray[np.float32]) -> Color:
    r, g, b, a = (round(255 * float(c)) for c in np.clip(rgba, 0.0, 1.0))
    return (r, g, b, a)


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, index: int, prefix: str) -> str:
    name = mujoco.mj_id2name(model, obj, index)
    return rr.escape_entity_path_part(name) if name else f"{prefix}{index}"


@dataclass(frozen=True)
class GeomShape:
    """One geom as the logger draws it.

    Attributes:
        geom_id: MuJoCo geom index.
        body_id: MuJoCo body index.
        entity: Entity path of the geom.
        kind: "box", "sphere", "ellipsoid", "capsule", "cylinder", "plane" or "mesh".
        size: MuJoCo's ``geom_size`` row, m.
        pos: Geom position in its body frame, m.
        quat: Geom orientation in its body frame, (w, x, y, z).
        rgba: Colour, 0-255.
    """

    geom_id: int
    body_id: int
    entity: str
    kind: str
    size: NDArray[np.float64]
    pos: NDArray[np.float64]
    quat: NDArray[np.float64]
    rgba: Color


_KINDS = {
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}


def moving_bodies(model: mujoco.MjModel) -> list[int]:
    """Return the bodies whose pose can change: not welded to the world, or mocap."""
    return [
        b for b in range(1, model.nbody) if model.body_weldid[b] != 0 or model.body_mocapid[b] >= 0
    ]


def body_entity(model: mujoco.MjModel, body_id: int) -> str:
    """Return the entity path of a body's frame (moving bodies under robot/, others scene/)."""
    root = "robot" if body_id in set(moving_bodies(model)) else "scene"
    return f"{WORLD}/{root}/{_name(model, mujoco.mjtObj.mjOBJ_BODY, body_id, 'body')}"


def geom_shapes(
    model: mujoco.MjModel, groups: Sequence[int] = DEFAULT_GEOM_GROUPS
) -> list[GeomShape]:
    """Return the geoms the logger draws: those of the given groups and a drawable type.

    Height fields and SDFs are not drawn. A geom with a material and MuJoCo's
    default rgba takes the material's colour, as in MuJoCo's viewer.
    """
    moving = set(moving_bodies(model))
    shapes = []
    for g in range(model.ngeom):
        kind = _KINDS.get(int(model.geom_type[g]))
        if kind is None or int(model.geom_group[g]) not in groups:
            continue
        body = int(model.geom_bodyid[g])
        rgba = np.asarray(model.geom_rgba[g], dtype=np.float32)
        matid = int(model.geom_matid[g])
        if matid >= 0 and np.array_equal(rgba, _MJ_DEFAULT_RGBA):
            rgba = np.asarray(model.mat_rgba[matid], dtype=np.float32)
        geom = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, "geom")
        if body == 0:  # the world body's own geoms: no body frame in between
            entity = f"{WORLD}/scene/{geom}"
        else:
            root = "robot" if body in moving else "scene"
            body_name = _name(model, mujoco.mjtObj.mjOBJ_BODY, body, "body")
            entity = f"{WORLD}/{root}/{body_name}/{geom}"
        shapes.append(
            GeomShape(
                geom_id=g,
                body_id=body,
                entity=entity,
                kind=kind,
                size=np.array(model.geom_size[g], dtype=np.float64),
                pos=np.array(model.geom_pos[g], dtype=np.float64),
                quat=np.array(model.geom_quat[g], dtype=np.float64),
                rgba=_rgba255(rgba),
            )
        )
    return shapes


def primitive(model: mujoco.MjModel, shape: GeomShape) -> rr.AsComponents:
    """Return the rerun archetype of a geom, in the geom's own frame."""
    s, color = shape.size, [shape.rgba]
    solid = rr.components.FillMode.Solid
    if shape.kind == "box":
        return rr.Boxes3D(half_sizes=[s], colors=color, fill_mode=solid)
    if shape.kind == "plane":
        hx = s[0] if s[0] > 0 else INFINITE_PLANE_HALF_SIZE
        hy = s[1] if s[1] > 0 else INFINITE_PLANE_HALF_SIZE
        return rr.Boxes3D(
            half_sizes=[[hx, hy, PLANE_THICKNESS / 2]],
            centers=[[0.0, 0.0, -PLANE_THICKNESS / 2]],
            colors=color,
            fill_mode=solid,
        )
    if shape.kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[[s[0]] * 3], colors=color, fill_mode=solid)
    if shape.kind == "ellipsoid":
        return rr.Ellipsoids3D(half_sizes=[s], colors=color, fill_mode=solid)
    if shape.kind == "capsule":
        # rerun's capsule runs from (0,0,0) to (0,0,length); MuJoCo's is centred.
        return rr.Capsules3D(
            lengths=[2 * s[1]], radii=[s[0]], translations=[[0.0, 0.0, -s[1]]], colors=color
        )
    if shape.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * s[1]], radii=[s[0]], colors=color, fill_mode=solid)
    mesh = int(model.geom_dataid[shape.geom_id])
    v0, nv = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    f0, nf = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
    return rr.Mesh3D(
        vertex_positions=model.mesh_vert[v0 : v0 + nv],
        triangle_indices=model.mesh_face[f0 : f0 + nf],
        albedo_factor=shape.rgba,
    )
