"""The sliding palm contact: its rows from the path's velocity, and the friction estimate.

While the palm wipes the wall, its contact is ``sliding`` (Sec. III-B of the
paper): the wall's force on the palm is fixed, ``f = N n - mu N s``, with n
the wall's normal into the robot, N the commanded normal force and s the unit
sliding velocity of the palm relative to the wall. Here s is the *planned*
velocity of the wiping path at the tick (``wipe.preview`` seconds ahead when
set, :class:`~balance_sim.control.spec.WipeSpec`), so the friction in the
centroidal QP opposes the motion and flips sign when a stroke reverses. The
direction changes along the path, so the palm contact is rebuilt every tick.

Below ``min_speed`` (the reversal of a stroke) the palm sticks: its contact
is then prescribed (normal force fixed, friction free inside the cone).

The friction coefficient the QP uses is the scenario's (the palm contact's
``friction``) or the online estimate of the measured tangential / normal
ratio (:class:`FrictionEstimator`), a scenario setting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.control.finite import all_finite

Vec = NDArray[np.float64]


def palm_contact(
    name: str,
    position: Vec,
    rotation: NDArray[np.float64],
    half_length: float,
    half_width: float,
    friction: float,
    normal_force: float,
    velocity: Vec | None = None,
    min_speed: float = 0.0,
) -> Contact:
    """Return the palm's contact: sliding along ``velocity``, or prescribed.

    Args:
        name: Contact name.
        position: Contact point, world, m.
        rotation: World-from-contact rotation (z = the wall's normal into the robot).
        half_length: m.
        half_width: m.
        friction: mu: static for a prescribed contact, kinetic for a sliding one.
        normal_force: N, >= 0.
        velocity: Planned velocity of the palm relative to the wall, world,
            m/s; None: not sliding.
        min_speed: Speed (in the wall plane) below which the palm sticks, m/s.

    Returns:
        A sliding contact whose friction opposes ``velocity`` when its
        tangential speed exceeds ``min_speed``; a prescribed one otherwise.
    """
    mode = ContactMode.PRESCRIBED
    direction = None
    if velocity is not None:
        v = np.asarray(velocity, dtype=float)
        n = np.asarray(rotation, dtype=float)[:, 2]
        tangent = v - float(v @ n) * n
        speed = float(np.linalg.norm(tangent))
        if math.isfinite(speed) and speed > max(min_speed, 1e-9):
            mode = ContactMode.SLIDING
            direction = tangent / speed
    return Contact(
        name=name,
        position=np.asarray(position, dtype=float),
        rotation=np.asarray(rotation, dtype=float),
        half_length=half_length,
        half_width=half_width,
        friction=friction,
        mode=mode,
        normal_force=float(normal_force),
        sliding_direction=direction,
    )


@dataclass
class FrictionEstimator:
    """Online kinetic friction: a first-order filter of |f_t| / f_n while sliding.

    Attributes:
        value: The estimate (starts at the configured coefficient).
        time_constant: Filter time constant, s.
        min_normal_force: Readings below this normal force are ignored, N
            (the ratio of two small forces is noise).
        samples: Readings taken so far.
    """

    value: float
    time_constant: float
    min_normal_force: float = 5.0
    samples: int = 0

    def update(self, force_local: Vec, sliding: bool, dt: float) -> float:
        """Fold in one reading; return the estimate.

        Args:
            force_local: Measured force of the wall on the palm, contact frame
                (z = normal into the robot), N.
            sliding: Whether the palm is meant to slide this tick.
            dt: Period, s.
        """
        f = np.asarray(force_local, dtype=float)
        fn = float(f[2])
        if not sliding or not all_finite(f) or fn < self.min_normal_force:
            return self.value
        ratio = float(np.hypot(f[0], f[1])) / fn
        a = dt / (self.time_constant + dt)
        self.value += a * (ratio - self.value)
        self.samples += 1
        return self.value
