"""What the foot force sensors say about the soles' contacts: normal force and CoP.

A foot sensor's reading (:attr:`Measurements.wrenches`) is the wrench that
the floor exerts on the sole, in the sole site's frame (z: the normal into
the robot; the origin at the sole centre, on its bottom face), torque about
the site. From it, with no orientation estimate:

- the normal force ``f_z``, N (positive: pressed);
- the centre of pressure in the sole frame, m, ``(-tau_y / f_z, tau_x / f_z)``
  (the point of the sole plane about which the contact torque has no
  tangential part); the sole centre (0, 0) when ``f_z`` is at most
  :data:`COP_MIN_FORCE_N`.

A sole is in contact (loaded) when its normal force exceeds the contact
threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import InputError
from balance_sim.robot.measurements import Measurements
from balance_sim.robot.state import SOLES

#: Normal force, N, above which a sole counts as in contact. The robot weighs
#: about 383 N, so 20 N (about 5 % of the weight) is far above the force
#: sensors' residue on a foot in the air (its own mass is compensated) and far
#: below the load of a foot that carries the robot. Our choice.
DEFAULT_CONTACT_THRESHOLD_N = 20.0

#: Normal force, N, up to which the CoP is not computed (the sole centre is
#: used): the quotient of two residues would put it anywhere. Our choice.
COP_MIN_FORCE_N = 1.0


@dataclass(frozen=True)
class SoleReadings:
    """The soles' normal forces and centres of pressure, :data:`SOLES` order.

    Attributes:
        normal_forces: Normal force on each sole, N, shape (2,); 0 for a
            missing sensor.
        cops: Centre of pressure of each sole in its site frame, m, shape
            (2, 2) (x, y; z is 0); the sole centre when the force is at most
            :data:`COP_MIN_FORCE_N`.
    """

    normal_forces: NDArray[np.float64]
    cops: NDArray[np.float64]

    def loaded(self, threshold_N: float) -> NDArray[np.bool_]:
        """Return which soles' normal force exceeds ``threshold_N``, :data:`SOLES` order."""
        return self.normal_forces > threshold_N

    def stance(self, threshold_N: float) -> tuple[str, ...]:
        """Return the loaded soles' names, sorted (:attr:`RobotState.stance`)."""
        loaded = zip(SOLES, self.normal_forces.tolist(), strict=True)
        return tuple(sorted(s for s, f in loaded if f > threshold_N))

    def forces(self) -> dict[str, float]:
        """Return each sole's normal force, N, by name (:attr:`RobotState.sole_forces`)."""
        return dict(zip(SOLES, self.normal_forces.tolist(), strict=True))


def read_soles(measurements: Measurements) -> SoleReadings:
    """Return the soles' normal forces and CoPs from the foot force sensors (module doc)."""
    forces, cops = [], []
    for sole in SOLES:
        w = measurements.wrenches.get(sole)
        fz = 0.0 if w is None else float(w.force[2])
        if w is not None and fz > COP_MIN_FORCE_N:
            cops.append((-float(w.torque[1]) / fz, float(w.torque[0]) / fz))
        else:
            cops.append((0.0, 0.0))
        forces.append(fz)
    return SoleReadings(np.array(forces), np.array(cops))


def contact_threshold(value_N: float) -> float:
    """Return ``value_N`` as the contact threshold, N, after checking that it is positive.

    Raises:
        InputError: if it is not a positive force.
    """
    if not value_N > 0.0:
        raise InputError(
            f"the contact threshold must be a positive force in N; got {value_N}",
            field="contact_threshold_N",
        )
    return float(value_N)
