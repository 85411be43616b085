"""Force/torque sensors in the project's convention: the environment's wrench at a contact.

MuJoCo's ``force`` and ``torque`` sensors report, in the sensor site's frame,
the force f_s and the torque t_s about the sensor site s that the parent body
exerts on the sensor's body (the foot, the palm). The project's convention
(DESIGN.md) is the wrench that the environment exerts on the robot at the
contact site c (sole centre, palm), torque about c. With R_s the sensor site's
rotation (site to world), m_l g the weight of the link below the sensor (its
subtree, centre of mass l), quasi-statics (the link's own inertia neglected,
as a real robot's gravity compensation does), in world axes:

    f = -R_s f_s - m_l g
    t = -R_s t_s - (s - c) x (R_s f_s) - (l - c) x (m_l g)

and in the contact site's frame (R_c its rotation) R_c^T f, R_c^T t, which is
the ground truth's. What :class:`~balance_sim.robot.measurements.Measurements`
carries from a realistic sensor is the same wrench with the link's weight
still in it (the second of :meth:`ForceSensors.world_wrench_pair`: the terms
in ``m_l g`` left out); the controller removes it with its own orientation
estimate (:mod:`balance_sim.robot.sensing`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import kernel
from balance_sim.robot import mjcf
from balance_sim.robot.description import CONTACT_SITES, RobotDescription


@dataclass(frozen=True)
class ForceSensors:
    """Where the robot's force/torque sensors are: one per logical contact site.

    Every array has one row per sensor, in :data:`CONTACT_SITES` order.

    Attributes:
        names: The logical contact site each sensor carries.
        force_torque: Indices in ``data.sensordata`` of each sensor's force
            (x, y, z) at [0] and torque at [1], (2, n, 3).
        sensor_site: The site each sensor measures at, (n,).
        contact_site: The contact site its wrench is expressed at, (n,).
        link: The body that carries the sensor site, (n,).
        link_weight: m_l g of that body's subtree, world, N, (n, 3).
    """

    names: tuple[str, ...]
    force_torque: NDArray[np.intp]
    sensor_site: NDArray[np.intp]
    contact_site: NDArray[np.intp]
    link: NDArray[np.intp]
    link_weight: NDArray[np.float64]

    @classmethod
    def of(cls, model: mujoco.MjModel, robot: RobotDescription) -> ForceSensors:
        """Look a robot's sensors up in a model.

        Raises:
            ModelError: A sensor or a contact site is missing.
        """
        force, torque, sensor_site, contact_site, link, weight = [], [], [], [], [], []
        gravity = np.array(model.opt.gravity, dtype=np.float64)
        for contact in CONTACT_SITES:
            name = robot.force_sensors[contact]
            f = mjcf.sensor_slice(model, f"{name}_force")
            t = mjcf.sensor_slice(model, f"{name}_torque")
            site = int(model.sensor_objid[mjcf.element_id(model, "sensor", f"{name}_force")])
            body = int(model.site_bodyid[site])
            force.append(np.arange(f.start, f.stop))
            torque.append(np.arange(t.start, t.stop))
            sensor_site.append(site)
            contact_site.append(mjcf.site_id(model, robot.site(contact)))
            link.append(body)
            weight.append(float(model.body_subtreemass[body]) * gravity)
        return cls(
            names=CONTACT_SITES,
            force_torque=np.array([force, torque], dtype=np.intp),
            sensor_site=np.array(sensor_site, dtype=np.intp),
            contact_site=np.array(contact_site, dtype=np.intp),
            link=np.array(link, dtype=np.intp),
            link_weight=np.array(weight),
        )

    def world_wrench_pair(
        self, data: mujoco.MjData, sensordata: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the environment's wrenches at the contact sites, world axes (see the module).

        Args:
            data: The state whose site poses and link CoMs are used.
            sensordata: The sensors' values (``data.sensordata`` or a mean of it).

        Returns:
            Without the links' weight (removed with the true orientation), and
            with it, in that order; each of shape (2, n, 3): [0] the forces,
            N; [1] the torques about the contact sites, N m; one row per sensor.
        """
        r_s = data.site_xmat.take(self.sensor_site, axis=0).reshape(-1, 3, 3)
        parent = np.matmul(r_s, sensordata.take(self.force_torque)[..., None])[..., 0]
        compensated, raw = np.empty_like(parent), np.empty_like(parent)
        environment_wrenches(
            parent, data.site_xpos, data.subtree_com, self.sensor_site, self.contact_site,
            self.link, self.link_weight, raw, compensated,
        )  # fmt: skip
        return compensated, raw

    def in_contact_frames(
        self, data: mujoco.MjData, world: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Return world vectors (..., n, 3), a row per sensor, in their contact sites' frames."""
        r_c = data.site_xmat.take(self.contact_site, axis=0).reshape(-1, 3, 3)
        return np.matmul(r_c.transpose(0, 2, 1), world[..., None])[..., 0]


@kernel
def environment_wrenches(
    parent: NDArray[np.float64],
    site_xpos: NDArray[np.float64],
    subtree_com: NDArray[np.float64],
    sensor_site: NDArray[np.intp],
    contact_site: NDArray[np.intp],
    link: NDArray[np.intp],
    link_weight: NDArray[np.float64],
    raw: NDArray[np.float64],
    compensated: NDArray[np.float64],
) -> None:
    """Write the environment's wrenches at the contact sites, world axes, (2, n, 3) each.

    ``parent`` (2, n, 3) holds each sensor's ``R_s f_s`` and ``R_s t_s``;
    ``raw`` gets ``f = -R_s f_s`` and ``t = -R_s t_s - (s - c) x (R_s f_s)``,
    ``compensated`` those minus the link weight's terms, ``f - m_l g`` and
    ``t - (l - c) x (m_l g)`` (the module docstring);
    ``(a x b)_i = a_(i+1) b_(i+2) - a_(i+2) b_(i+1)``.
    """
    for i in range(parent.shape[1]):
        s, c, body = sensor_site[i], contact_site[i], link[i]
        for a in range(3):
            raw[0, i, a] = -parent[0, i, a]
            compensated[0, i, a] = raw[0, i, a] - link_weight[i, a]
        for a in range(3):
            j, k = (a + 1) % 3, (a + 2) % 3
            lever_j = site_xpos[s, j] - site_xpos[c, j]
            lever_k = site_xpos[s, k] - site_xpos[c, k]
            cross = lever_j * parent[0, i, k] - lever_k * parent[0, i, j]
            raw[1, i, a] = -parent[1, i, a] - cross
            lever_j = subtree_com[body, j] - site_xpos[c, j]
            lever_k = subtree_com[body, k] - site_xpos[c, k]
            weight = lever_j * link_weight[i, k] - lever_k * link_weight[i, j]
            compensated[1, i, a] = raw[1, i, a] - weight
