"""Foot force difference control (Kajita et al., IROS 2010; the paper's Sec. III-E).

The difference of the soles' vertical forces is regulated to the one the
centroidal QP asks for by damping control of a virtual height offset z:

    z_dot = A_z ((f_lz^d - f_rz^d) - (f_lz - f_rz)) - D z,

and the left sole is moved by -z_dot, the right by +z_dot (vertical, world).
Sign: when the left sole carries less than asked (the bracket is positive)
z grows, the left sole goes down (presses harder) and the right one goes up:
the law is stabilising. The paper prints the bracket as measured minus
desired; with its assignment of -z_dot to the left foot that would push the
already overloaded foot down, so we use mc_rtc's reading (desired minus
measured). D (1/s) pulls z back to 0 so that the offset does not wander when
the force error averages to zero; |z| and |z_dot| are limited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class FootForceDifference:
    """The law and its state z.

    Attributes:
        admittance: A_z, s/kg (m/s per N).
        damping: D, 1/s.
        max_offset: Limit of |z|, m.
        max_speed: Limit of |z_dot|, m/s.
        z: The current offset, m (left sole lowered by z, right raised by z).
        z_dot: The last rate, m/s.
    """

    admittance: float
    damping: float
    max_offset: float
    max_speed: float
    z: float = field(default=0.0)
    z_dot: float = field(default=0.0)

    def reset(self) -> None:
        """Set z and z_dot to 0."""
        self.z = 0.0
        self.z_dot = 0.0

    def update(
        self,
        f_left: float,
        f_right: float,
        f_left_des: float,
        f_right_des: float,
        dt: float,
        leak: bool = True,
    ) -> float:
        """Advance the law by dt and return z_dot, m/s.

        The left sole's vertical velocity is ``-z_dot``, the right's ``+z_dot``.
        ``leak=False`` drops the D z term: while a sole is unloaded on purpose
        (a scheduled sole, :mod:`~balance_sim.control.sole_schedule`) the
        split is sustained, and D z would leave an error of D z / A_z.

        Args:
            f_left: Measured vertical force of the floor on the left sole, N.
            f_right: The same for the right sole, N.
            f_left_des: Desired vertical force on the left sole, N.
            f_right_des: The same for the right sole, N.
            dt: Control period, s.
            leak: Whether the D z term pulls the offset back to 0.
        """
        error = (f_left_des - f_right_des) - (f_left - f_right)
        rate = self.admittance * error - (self.damping * self.z if leak else 0.0)
        if not math.isfinite(rate):
            rate = 0.0
        rate = min(self.max_speed, max(-self.max_speed, rate))
        z_new = min(self.max_offset, max(-self.max_offset, self.z + rate * dt))
        self.z_dot = (z_new - self.z) / dt
        self.z = z_new
        return self.z_dot
