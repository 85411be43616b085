"""The balance layer's contacts, built each tick from the observed robot.

- The soles are fixed contacts on the floor: their position (x, y) and
  heading come from the observed sole frames, their height is the floor's
  (the soles' mean height at reset) and their normal is vertical, so that
  the estimate's micrometres and tenths of a degree do not take the stance
  out of the paper's CSA assumptions (flat feet at one height). When the
  soles' mean normal at reset is more than :data:`LEVEL_FLOOR_DEG` from the
  vertical (a slope), the floor is the plane through their mean centre with
  that normal n: a sole's contact is on it below the observed (x, y), turned
  by the least rotation taking z to n after its heading. A sole that
  moved less than :data:`FOOT_MOVE_TOL` since its contact was built keeps
  that very Contact object (the CSA and the QP see the same stance).
- A scheduled sole (:mod:`balance_sim.control.sole_schedule`) is, as its
  load of the tick says, fixed, prescribed, or sliding against its planned
  velocity, on the level floor.
- A hand is prescribed at the observed palm frame (its normal force given,
  its friction free in the cone), or sliding against a planned velocity
  (:func:`balance_sim.control.sliding.palm_contact`).
- Several hands pressing at once are one :class:`HandGroup`: the CoM
  strategy plans, and the force limit scales, their total normal force
  along the ray of their targets (each hand keeps its share f_i / sum f).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.control.sliding import palm_contact
from balance_sim.control.sole_schedule import SoleLoad
from balance_sim.control.spec import ContactSpec
from balance_sim.robot.pose import rot_z, yaw_of
from balance_sim.robot.state import RobotState

Vec = NDArray[np.float64]

#: A sole contact is rebuilt when the observed sole moved by more than this
#: (m, rad) since it was built: 0.1 mm moves the QP's CoM by less than 0.1 mm,
#: below the CoM tracking error of the closed loop.
FOOT_MOVE_TOL = (1e-4, 1e-3)
#: A floor whose normal (the soles' mean normal at reset) is within this of
#: the vertical, deg, is level: the soles' contacts then have vertical normals.
LEVEL_FLOOR_DEG = 2.0


@dataclass(frozen=True)
class Slide:
    """How a sliding hand moves on its surface this tick.

    Attributes:
        velocity: Planned velocity of the palm relative to the surface, world, m/s.
        friction: Kinetic friction coefficient the QP uses.
        min_speed: Tangential speed below which the palm sticks (prescribed), m/s.
    """

    velocity: Vec
    friction: float
    min_speed: float


@dataclass(frozen=True)
class HandGroup:
    """Several hand contacts pressing at once, scaled together.

    Attributes:
        contacts: Each hand's contact at its desired normal force f_i (> 0), N.
    """

    contacts: tuple[Contact, ...]

    @property
    def total(self) -> float:
        """The sum of the hands' normal forces, N."""
        return float(sum(c.normal_force or 0.0 for c in self.contacts))

    @property
    def weights(self) -> tuple[float, ...]:
        """Each hand's share of the total, f_i / sum f."""
        total = self.total
        return tuple(float(c.normal_force or 0.0) / total for c in self.contacts)

    def forces_at(self, total: float) -> tuple[float, ...]:
        """Return each hand's normal force for a total of ``total`` N (the same shares)."""
        return tuple(total * w for w in self.weights)

    def with_normal_force(self, total: float) -> HandGroup:
        """Return the group pressing with a total of ``total`` N, the shares kept."""
        forces = self.forces_at(total)
        pairs = zip(self.contacts, forces, strict=True)
        return HandGroup(tuple(c.with_normal_force(f) for c, f in pairs))


class ContactSet:
    """The soles' and the hands' contacts at the observed frames.

    Args:
        feet: The sole contacts' specifications, by site.
        hands: The hand contacts' specifications, by site.
    """

    def __init__(self, feet: Mapping[str, ContactSpec], hands: Mapping[str, ContactSpec]):
        self.feet_specs = dict(feet)
        self.hand_specs = dict(hands)
        self.floor_z = 0.0
        self.floor_point = np.zeros(3)
        self.floor_normal = np.array([0.0, 0.0, 1.0])
        self.floor_tilt: Vec | None = None
        self._cache: dict[str, tuple[float, float, float, Contact]] = {}
        #: each scheduled sole's load this tick (:mod:`~balance_sim.control.sole_schedule`),
        #: set by the controller before it plans; a sole absent is fixed
        self.sole_loads: dict[str, SoleLoad] = {}
        # each hand's contact, validated once; a tick moves it to the observed palm
        self._templates = {
            site: Contact(
                name=spec.name,
                position=np.zeros(3),
                rotation=np.eye(3),
                half_length=spec.half_length,
                half_width=spec.half_width,
                friction=spec.friction,
                mode=ContactMode.PRESCRIBED,
                normal_force=0.0,
            )
            for site, spec in self.hand_specs.items()
        }

    def reset(self, state: RobotState) -> None:
        """Set the floor: the soles' mean height in ``state``, m, and its tilt (a slope)."""
        centres = [np.array(state.frames[s].position) for s in self.feet_specs]
        self.floor_z = float(np.mean(centres, axis=0)[2])
        self._cache = {}
        normals = [np.array(state.frames[s].rotation)[:, 2] for s in self.feet_specs]
        n = np.mean(normals, axis=0) if normals else np.array([0.0, 0.0, 1.0])
        n = n / np.linalg.norm(n)
        self.floor_point = np.mean(centres, axis=0) if centres else np.zeros(3)
        self.floor_normal = n
        self.floor_tilt = None
        if np.degrees(np.arccos(min(1.0, float(n[2])))) > LEVEL_FLOOR_DEG:
            self.floor_tilt = _tilt_to(n)

    def feet(self, state: RobotState) -> list[Contact]:
        """Return the sole contacts at the observed sole frames, on the floor.

        Fixed, or as a scheduled sole's :attr:`sole_loads` says this tick.
        """
        out = []
        tol_p, tol_r = FOOT_MOVE_TOL
        for site, spec in self.feet_specs.items():
            frame = state.frames[site]
            x, y, _ = frame.position.tolist()
            yaw = yaw_of(frame.rotation)
            load = self.sole_loads.get(site)
            if load is not None and load.mode is not ContactMode.FIXED:
                out.append(sole_contact(spec, np.array([x, y, self.floor_z]), yaw, load))
                continue
            cached = self._cache.get(site)
            if cached is not None:
                c_x, c_y, c_yaw, contact = cached
                if abs(x - c_x) < tol_p and abs(y - c_y) < tol_p and abs(yaw - c_yaw) < tol_r:
                    out.append(contact)
                    continue
            position, rotation = np.array([x, y, self.floor_z]), rot_z(yaw)
            if self.floor_tilt is not None:  # on the sloped plane, below (x, y)
                n, p0 = self.floor_normal, self.floor_point
                position[2] = p0[2] - (n[0] * (x - p0[0]) + n[1] * (y - p0[1])) / n[2]
                rotation = self.floor_tilt @ rotation
            contact = Contact(
                name=spec.name,
                position=position,
                rotation=rotation,
                half_length=spec.half_length,
                half_width=spec.half_width,
                friction=spec.friction,
                mode=ContactMode.FIXED,
                min_normal_force=spec.min_normal_force,
                max_normal_force=spec.max_normal_force,
            )
            self._cache[site] = (x, y, yaw, contact)
            out.append(contact)
        return out

    def hand(
        self, site: str, state: RobotState, normal_force: float, slide: Slide | None = None
    ) -> Contact:
        """Return a hand's contact at its observed palm frame, pressing with ``normal_force`` (N).

        Prescribed without ``slide``; with it, sliding against
        ``slide.velocity`` (prescribed below ``slide.min_speed``).
        """
        frame = state.frames[site]
        if slide is None:
            return self._templates[site].moved(frame.position, frame.rotation, float(normal_force))
        spec = self.hand_specs[site]
        return palm_contact(
            spec.name,
            np.array(frame.position),
            np.array(frame.rotation),
            spec.half_length,
            spec.half_width,
            slide.friction,
            normal_force,
            slide.velocity,
            slide.min_speed,
        )


def sole_contact(spec: ContactSpec, position: Vec, yaw: float, load: SoleLoad) -> Contact:
    """Return a scheduled sole's contact at ``position`` (m), heading ``yaw`` (rad), level.

    Prescribed at the load's normal force, or sliding against its velocity
    with the sole's friction times the load's share (:class:`SoleLoad`).
    """
    sliding = load.mode is ContactMode.SLIDING
    return palm_contact(
        spec.name,
        position,
        rot_z(yaw),
        spec.half_length,
        spec.half_width,
        spec.friction * (load.friction_share if sliding else 1.0),
        float(load.normal_force or 0.0),
        load.velocity if sliding else None,
    )


def _tilt_to(n: Vec) -> Vec:
    """Return the least rotation taking the world z axis to the unit vector n (Rodrigues)."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = float(np.linalg.norm(axis)), float(n[2])
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)
