"""Rectangular surface contacts and their frames.

Conventions (see ../shared/paper/READING-NOTES.md):

- A contact frame has its z axis along the surface normal pointing from the
  surface into the robot (the direction of the normal force on the robot) and
  its x axis along the rectangle's length. Foot on the floor: normal (0, 0, 1).
  Hand on a wall in front of the robot (wall at +x): normal (-1, 0, 0).
- A contact wrench is what the environment exerts on the robot: force first,
  then torque, world coordinates, torque about the contact point (the centre
  of the rectangle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_sim.exceptions import InputError

Vec3 = NDArray[np.float64]
Mat3 = NDArray[np.float64]

#: Cosine above which two directions count as parallel (about 0.8 degree).
_PARALLEL_COS = 0.9999


def _orthonormal(rot: NDArray[np.float64]) -> bool:
    """Tell whether ``rot^T rot`` is the identity: ``np.allclose(rot.T @ rot, I, atol=1e-6)``.

    The same test (``|g - i| <= atol + rtol |i|`` per entry of the Gram
    matrix g, rtol = 1e-5, NaN rejected) on Python floats, on the six
    distinct entries of the symmetric g (tests/balance/test_contact.py
    checks it against numpy's allclose).
    """
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = rot.tolist()
    diag = 1e-6 + 1e-5  # atol + rtol * 1
    return (
        abs(a0 * a0 + b0 * b0 + c0 * c0 - 1.0) <= diag
        and abs(a1 * a1 + b1 * b1 + c1 * c1 - 1.0) <= diag
        and abs(a2 * a2 + b2 * b2 + c2 * c2 - 1.0) <= diag
        and abs(a0 * a1 + b0 * b1 + c0 * c1) <= 1e-6
        and abs(a0 * a2 + b0 * b2 + c0 * c2) <= 1e-6
        and abs(a1 * a2 + b1 * b2 + c1 * c2) <= 1e-6
    )


class ContactMode(StrEnum):
    """How the centroidal QP treats a contact's wrench.

    Attributes:
        FIXED: free inside the contact wrench cone (a foot that must not slip).
        PRESCRIBED: normal force fixed to ``normal_force``; tangential force
            and torques free inside the cone (a hand pushing a wall).
        SLIDING: corner normal forces n_j >= 0 summing to ``normal_force``, each
            with kinetic friction -mu n_j s against the sliding direction s:
            the force is fixed, the CoP is free inside the patch and the torque
            about the normal follows from the CoP.
    """

    FIXED = "fixed"
    PRESCRIBED = "prescribed"
    SLIDING = "sliding"


def skew(v: ArrayLike) -> Mat3:
    """Return the matrix [v]x such that [v]x u = v x u."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def frame_from_normal(normal: ArrayLike, x_axis: ArrayLike, *, name: str = "contact") -> Mat3:
    """Return the rotation (world from contact) with z = normal, x in the surface.

    Args:
        normal: Surface normal into the robot, world frame; normalised here.
        x_axis: Length direction of the rectangle; its component along the
            normal is removed.
        name: Contact name, for error messages.

    Returns:
        3x3 rotation matrix whose columns are the contact x, y, z axes.

    Raises:
        InputError: if the normal is zero or not finite, or x_axis is parallel
            to the normal.
    """
    n = np.asarray(normal, dtype=float).reshape(-1)
    xa = np.asarray(x_axis, dtype=float).reshape(-1)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-9:
        raise InputError(
            f"the normal of contact '{name}' must be three finite numbers, not all zero; "
            f"got {n.tolist()}",
            field=f"{name}.normal",
        )
    if xa.shape != (3,) or not np.all(np.isfinite(xa)) or np.linalg.norm(xa) < 1e-9:
        raise InputError(
            f"the x_axis of contact '{name}' must be three finite numbers, not all zero; "
            f"got {xa.tolist()}",
            field=f"{name}.x_axis",
        )
    z = n / np.linalg.norm(n)
    xu = xa / np.linalg.norm(xa)
    if abs(float(xu @ z)) > _PARALLEL_COS:
        raise InputError(
            f"the x_axis of contact '{name}' is parallel to its normal; it must lie in "
            "(or at least not along) the contact surface",
            field=f"{name}.x_axis",
        )
    x = xu - (xu @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


@dataclass(frozen=True)
class Contact:
    """A rectangular surface contact.

    Attributes:
        name: Unique name ("right_foot", "right_hand").
        position: Contact point (rectangle centre), world frame, m.
        rotation: World-from-contact rotation; columns x (length), y, z (normal
            into the robot).
        half_length: X, half size along contact x, m (>= 0; 0 gives a line).
        half_width: Y, half size along contact y, m (>= 0; 0 with X = 0 gives a
            point).
        friction: Friction coefficient mu (>= 0), static for fixed and
            prescribed contacts, kinetic for sliding ones.
        mode: See :class:`ContactMode`.
        normal_force: Normal force, N, for prescribed and sliding contacts.
        sliding_direction: Sliding velocity direction of the robot's link
            relative to the surface, world frame, for sliding contacts; its
            normal component is removed and it is normalised.
        min_normal_force: Lower bound on the normal force, N (>= 0).
        max_normal_force: Upper bound on the normal force, N, or None.
    """

    name: str
    position: Vec3
    rotation: Mat3
    half_length: float
    half_width: float
    friction: float
    mode: ContactMode = ContactMode.FIXED
    normal_force: float | None = None
    sliding_direction: Vec3 | None = None
    min_normal_force: float = 0.0
    max_normal_force: float | None = None
    _slide_local: NDArray[np.float64] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        name = self.name
        pos = np.asarray(self.position, dtype=float).reshape(-1)
        if pos.shape != (3,) or not all(math.isfinite(x) for x in pos.tolist()):
            raise InputError(
                f"the position of contact '{name}' must be three finite numbers (m); "
                f"got {pos.tolist()}",
                field=f"{name}.position",
            )
        rot = np.asarray(self.rotation, dtype=float)
        if rot.shape != (3, 3) or not _orthonormal(rot):
            raise InputError(
                f"the rotation of contact '{name}' must be a 3x3 rotation matrix",
                field=f"{name}.rotation",
            )
        for attr in ("half_length", "half_width", "friction", "min_normal_force"):
            value = float(getattr(self, attr))
            if not math.isfinite(value) or value < 0.0:
                raise InputError(
                    f"{attr} of contact '{name}' must be a finite number >= 0; got {value}",
                    field=f"{name}.{attr}",
                )
        mode = ContactMode(self.mode)
        if self.max_normal_force is not None:
            fmax = float(self.max_normal_force)
            if not math.isfinite(fmax) or fmax < self.min_normal_force:
                raise InputError(
                    f"max_normal_force of contact '{name}' must be a finite number >= "
                    f"min_normal_force ({self.min_normal_force} N); got {fmax}",
                    field=f"{name}.max_normal_force",
                )
        if mode is ContactMode.FIXED:
            if self.normal_force is not None:
                raise InputError(
                    f"contact '{name}' is fixed: its normal force is a QP variable, so "
                    "normal_force must be absent (use mode 'prescribed' or 'sliding')",
                    field=f"{name}.normal_force",
                )
        else:
            fn = self.normal_force
            if fn is None or not math.isfinite(float(fn)) or float(fn) < 0.0:
                raise InputError(
                    f"contact '{name}' is {mode.value}: normal_force must be a finite "
                    f"number >= 0 (N); got {fn}",
                    field=f"{name}.normal_force",
                )
        slide_local = None
        if mode is ContactMode.SLIDING:
            if self.sliding_direction is None:
                raise InputError(
                    f"contact '{name}' is sliding: sliding_direction (three numbers, in "
                    "the contact surface) is required",
                    field=f"{name}.sliding_direction",
                )
            s = np.asarray(self.sliding_direction, dtype=float).reshape(-1)
            if s.shape != (3,) or not np.all(np.isfinite(s)):
                raise InputError(
                    f"sliding_direction of contact '{name}' must be three finite numbers",
                    field=f"{name}.sliding_direction",
                )
            local = rot.T @ s
            tangent = local[:2]
            if np.linalg.norm(tangent) < 1e-6 * max(1.0, float(np.linalg.norm(s))) or (
                np.linalg.norm(s) > 0 and np.linalg.norm(tangent) / np.linalg.norm(s) < 1e-3
            ):
                raise InputError(
                    f"sliding_direction of contact '{name}' is along the normal (or zero); "
                    "it must have a component in the contact surface",
                    field=f"{name}.sliding_direction",
                )
            slide_local = tangent / np.linalg.norm(tangent)
        elif self.sliding_direction is not None:
            raise InputError(
                f"contact '{name}' is {mode.value}: sliding_direction is only for mode 'sliding'",
                field=f"{name}.sliding_direction",
            )
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "rotation", rot)
        object.__setattr__(self, "mode", mode)
        object.__setattr__(self, "_slide_local", slide_local)
        if slide_local is not None:
            world = rot[:, :2] @ slide_local
            object.__setattr__(self, "sliding_direction", world)

    @classmethod
    def from_normal(
        cls,
        name: str,
        position: ArrayLike,
        normal: ArrayLike,
        x_axis: ArrayLike,
        half_length: float,
        half_width: float,
        friction: float,
        **kwargs: object,
    ) -> Contact:
        """Build a contact from its normal (into the robot) and length direction."""
        rotation = frame_from_normal(normal, x_axis, name=name)
        return cls(
            name=name,
            position=np.asarray(position, dtype=float),
            rotation=rotation,
            half_length=float(half_length),
            half_width=float(half_width),
            friction=float(friction),
            **kwargs,  # type: ignore[arg-type]
        )

    @property
    def normal(self) -> Vec3:
        """Unit normal into the robot, world frame."""
        return self.rotation[:, 2]

    @property
    def sliding_direction_local(self) -> NDArray[np.float64] | None:
        """Unit sliding direction in the contact plane, (x, y) in the contact frame."""
        return self._slide_local

    def corners(self) -> NDArray[np.float64]:
        """Return the rectangle's four corners, world frame, shape (4, 3), CCW about z."""
        X, Y = self.half_length, self.half_width
        local = np.array([[X, Y, 0.0], [-X, Y, 0.0], [-X, -Y, 0.0], [X, -Y, 0.0]])
        return self.position + local @ self.rotation.T

    def local_to_world(self) -> NDArray[np.float64]:
        """Return the 6x6 map from a local wrench to the world wrench, both about the point."""
        out = np.zeros((6, 6))
        out[:3, :3] = self.rotation
        out[3:, 3:] = self.rotation
        return out

    def world_to_local(self) -> NDArray[np.float64]:
        """Return the 6x6 map from a world wrench to the local wrench, both about the point."""
        return self.local_to_world().T

    def sliding_force(self) -> Vec3 | None:
        """Return the sliding contact's force, world frame, N, or None if not sliding.

        Normal force ``normal_force`` along the normal plus kinetic friction
        ``-mu * normal_force * s`` against the sliding direction s.
        """
        if self.mode is not ContactMode.SLIDING:
            return None
        assert self.normal_force is not None and self.sliding_direction is not None
        fn = float(self.normal_force)
        return fn * self.normal - self.friction * fn * self.sliding_direction

    def _copy_with(self, **fields: object) -> Contact:
        """Return a copy with ``fields`` replaced, not validated (the caller checked them)."""
        new = object.__new__(Contact)
        d = new.__dict__
        d.update(self.__dict__)
        d.update(fields)
        return new

    def with_normal_force(self, normal_force: float) -> Contact:
        """Return a copy pressing with ``normal_force`` (N), only that value checked.

        The same contact as ``with_changes(normal_force=normal_force)`` (every
        field equal, the arrays shared with this one), without validating
        again the fields that did not change: the controller changes a
        palm's force within a tick. A fixed contact (its normal force a QP
        variable) or a bad value falls back to the full validation, which
        raises its InputError.
        """
        fn = float(normal_force)
        if self.mode is ContactMode.FIXED or not (math.isfinite(fn) and fn >= 0.0):
            return self.with_changes(normal_force=normal_force)
        return self._copy_with(normal_force=fn)

    def moved(
        self, position: ArrayLike, rotation: ArrayLike, normal_force: float | None
    ) -> Contact:
        """Return a copy at another pose (copies of the arrays), pressing with ``normal_force``.

        The same contact as ``with_changes(position=..., rotation=...,
        normal_force=...)`` on copies of the arrays: only the changed values
        are checked (the position finite, the rotation orthonormal, the
        normal force finite and >= 0, or None for a fixed contact); the
        name, sizes, friction, mode and force bounds were checked when this
        one was built. The controller moves its palm contact to the observed
        palm every tick. A sliding contact (its direction depends on the
        frame) and anything that fails a check take the full validation,
        which raises its InputError.
        """
        pos = np.array(position, dtype=float)
        rot = np.array(rotation, dtype=float)
        fixed = self.mode is ContactMode.FIXED
        fn = None if normal_force is None else float(normal_force)
        ok = (
            self.mode is not ContactMode.SLIDING
            and pos.shape == (3,)
            and rot.shape == (3, 3)
            and (fn is None if fixed else fn is not None and math.isfinite(fn) and fn >= 0.0)
        )
        if ok:
            x, y, z = pos.tolist()
            ok = math.isfinite(x) and math.isfinite(y) and math.isfinite(z) and _orthonormal(rot)
        if not ok:
            return self.with_changes(position=pos, rotation=rot, normal_force=normal_force)
        return self._copy_with(position=pos, rotation=rot, normal_force=fn)

    def with_changes(self, **changes: object) -> Contact:
        """Return a copy with some fields changed (validated again)."""
        fields = {
            "name": self.name,
            "position": self.position,
            "rotation": self.rotation,
            "half_length": self.half_length,
            "half_width": self.half_width,
            "friction": self.friction,
            "mode": self.mode,
            "normal_force": self.normal_force,
            "sliding_direction": self.sliding_direction,
            "min_normal_force": self.min_normal_force,
            "max_normal_force": self.max_normal_force,
        }
        fields.update(changes)
        return Contact(**fields)  # type: ignore[arg-type]
