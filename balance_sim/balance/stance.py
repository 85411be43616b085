"""Stance files: a robot's mass and its contacts, for the balance commands.

A stance is TOML (see scenarios/stances/)::

    mass = 39.0                                # kg
    gravity = 9.81                             # optional, m/s^2
    com_height = 0.78                          # optional, m: the CoM z of the QP
    com_bounds = [[-0.2, 0.4], [-0.3, 0.3]]    # optional reachable box, m
    [[contact]]
    name = "right_hand"
    position = [0.45, -0.2, 1.0]               # contact point, world, m
    normal = [-1, 0, 0]                        # into the robot
    x_axis = [0, 0, 1]                         # length direction, in the surface
    half_length = 0.03                         # m
    half_width = 0.04                          # m
    friction = 0.3
    mode = "sliding"                           # fixed | prescribed | sliding
    normal_force = 30.0                        # N, prescribed and sliding only
    sliding_direction = [0, 1, 0]              # sliding only
    # min_normal_force = 0.0                   # optional, N
    # max_normal_force = 500.0                 # optional; unbounded when absent

Every error is an :class:`~balance_sim.exceptions.InputError` naming the file,
the field (``contact[1].normal``) and what is allowed. :class:`ContactSpec`
is the contact table's model, for other file formats that embed it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.exceptions import InputError
from balance_sim.validation import load_toml, validate

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Vector3 = tuple[Finite, Finite, Finite]

#: Same thresholds as balance_sim.balance.contact: |cos| above which the
#: x_axis counts as parallel to the normal, and the smallest in-surface share of
#: a sliding direction.
_PARALLEL_COS = 0.9999
_MIN_TANGENT = 1e-3

MODES = ("fixed", "prescribed", "sliding")


def _norm(v: tuple[float, float, float]) -> float:
    return math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)


class ContactSpec(BaseModel):
    """One ``[[contact]]`` table: a rectangular contact in world coordinates.

    Attributes:
        name: Unique name.
        position: Contact point (rectangle centre), world, m.
        normal: Surface normal into the robot, world (any non-zero length).
        x_axis: Length direction of the rectangle (not along the normal).
        half_length: X, m (>= 0).
        half_width: Y, m (>= 0).
        friction: Friction coefficient (>= 0); kinetic for sliding contacts.
        mode: fixed | prescribed | sliding.
        normal_force: N (>= 0), required for prescribed and sliding, absent for fixed.
        sliding_direction: Sliding velocity direction, world; sliding only.
        min_normal_force: N (>= 0), default 0.
        max_normal_force: N (> 0), unbounded when absent.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: Annotated[str, Field(min_length=1)]
    position: Vector3
    normal: Vector3
    x_axis: Vector3
    half_length: NonNegative
    half_width: NonNegative
    friction: NonNegative
    mode: Literal["fixed", "prescribed", "sliding"] = "fixed"
    normal_force: NonNegative | None = Field(default=None, validate_default=True)
    sliding_direction: Vector3 | None = Field(default=None, validate_default=True)
    min_normal_force: NonNegative = 0.0
    max_normal_force: Positive | None = None

    @field_validator("normal")
    @classmethod
    def _normal_nonzero(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if _norm(v) < 1e-9:
            raise ValueError("must be a non-zero vector (the surface normal, into the robot)")
        return v

    @field_validator("x_axis")
    @classmethod
    def _x_axis_in_surface(
        cls, v: tuple[float, float, float], info: ValidationInfo
    ) -> tuple[float, float, float]:
        if _norm(v) < 1e-9:
            raise ValueError("must be a non-zero vector (the rectangle's length direction)")
        n = info.data.get("normal")
        if n is not None:
            cos = abs(sum(a * b for a, b in zip(v, n, strict=True))) / (_norm(v) * _norm(n))
            if cos > _PARALLEL_COS:
                raise ValueError(
                    f"is parallel to the normal {list(n)}; it must lie in the contact surface"
                )
        return v

    @field_validator("normal_force")
    @classmethod
    def _normal_force_for_mode(cls, v: float | None, info: ValidationInfo) -> float | None:
        mode = info.data.get("mode")
        if mode == "fixed" and v is not None:
            raise ValueError(
                "must be absent for mode 'fixed' (its normal force is a QP variable); "
                "allowed only for modes 'prescribed' and 'sliding'"
            )
        if mode in ("prescribed", "sliding") and v is None:
            raise ValueError(f"is required for mode '{mode}' (a number >= 0, N)")
        return v

    @field_validator("sliding_direction")
    @classmethod
    def _sliding_direction_for_mode(
        cls, v: tuple[float, float, float] | None, info: ValidationInfo
    ) -> tuple[float, float, float] | None:
        mode = info.data.get("mode")
        if mode == "sliding":
            if v is None:
                raise ValueError(
                    "is required for mode 'sliding' (three numbers, a direction in the "
                    "contact surface)"
                )
            n = info.data.get("normal")
            if _norm(v) < 1e-9:
                raise ValueError("must be a non-zero vector in the contact surface")
            if n is not None:
                nn = _norm(n)
                along = sum(a * b for a, b in zip(v, n, strict=True)) / nn
                tangent = math.sqrt(max(0.0, _norm(v) ** 2 - along**2))
                if tangent / _norm(v) < _MIN_TANGENT:
                    raise ValueError(
                        f"is along the normal {list(n)}; it must have a component in the "
                        "contact surface"
                    )
        elif v is not None and mode is not None:
            raise ValueError(
                f"is only for mode 'sliding' (this contact's mode is '{mode}'); remove it"
            )
        return v

    @field_validator("max_normal_force")
    @classmethod
    def _max_above_min(cls, v: float | None, info: ValidationInfo) -> float | None:
        lo = info.data.get("min_normal_force")
        if v is not None and lo is not None and v < lo:
            raise ValueError(f"must be >= min_normal_force ({lo} N); got {v}")
        return v

    def to_contact(self) -> Contact:
        """Return the :class:`Contact` (raises InputError from its own checks)."""
        return Contact.from_normal(
            self.name,
            self.position,
            self.normal,
            self.x_axis,
            self.half_length,
            self.half_width,
            self.friction,
            mode=ContactMode(self.mode),
            normal_force=self.normal_force,
            sliding_direction=None
            if self.sliding_direction is None
            else np.asarray(self.sliding_direction, dtype=float),
            min_normal_force=self.min_normal_force,
            max_normal_force=self.max_normal_force,
        )


ComBounds = tuple[tuple[Finite, Finite], tuple[Finite, Finite]]


class StanceSpec(BaseModel):
    """A whole stance file.

    Attributes:
        mass: kg (> 0).
        gravity: m/s^2 (> 0), default 9.81.
        com_height: CoM height used by the centroidal QP, m, default 0.78
            (HRP-4 half-sitting, see shared model facts).
        com_bounds: Optional [[xmin, xmax], [ymin, ymax]], m.
        contact: The contacts (at least one, unique names).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    mass: Positive
    gravity: Positive = 9.81
    com_height: Finite = 0.78
    com_bounds: ComBounds | None = None
    contact: Annotated[list[ContactSpec], Field(min_length=1)]

    @field_validator("com_bounds")
    @classmethod
    def _bounds_ordered(cls, v: ComBounds | None) -> ComBounds | None:
        if v is not None:
            for axis, (lo, hi) in zip("xy", v, strict=True):
                if lo > hi:
                    raise ValueError(
                        f"the {axis} range [{lo}, {hi}] is reversed; write [[xmin, xmax], "
                        "[ymin, ymax]] with min <= max"
                    )
        return v

    @field_validator("contact")
    @classmethod
    def _unique_names(cls, v: list[ContactSpec]) -> list[ContactSpec]:
        names = [c.name for c in v]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"duplicate contact names: {', '.join(dup)}; names must be unique")
        return v


@dataclass(frozen=True)
class Stance:
    """A validated stance.

    Attributes:
        mass: kg.
        gravity: m/s^2.
        com_height: m.
        com_bounds: (2, 2) array [[xmin, xmax], [ymin, ymax]] or None.
        contacts: The contacts, in file order.
        source: The file it came from, if any.
    """

    mass: float
    gravity: float
    com_height: float
    com_bounds: NDArray[np.float64] | None
    contacts: tuple[Contact, ...]
    source: Path | None = None


def stance_from_spec(spec: StanceSpec, source: str | Path = "<stance>") -> Stance:
    """Return the :class:`Stance` of a validated spec.

    Raises:
        InputError: a contact that the Contact class itself rejects, naming
            ``contact[i]``.
    """
    contacts = []
    for i, c in enumerate(spec.contact):
        try:
            contacts.append(c.to_contact())
        except InputError as exc:
            sub = (exc.field or "").split(".", 1)[-1]
            field = f"contact[{i}].{sub}" if sub else f"contact[{i}]"
            raise InputError(str(exc), field=field, source=str(source)) from None
    bounds = None if spec.com_bounds is None else np.asarray(spec.com_bounds, dtype=float)
    return Stance(
        mass=spec.mass,
        gravity=spec.gravity,
        com_height=spec.com_height,
        com_bounds=bounds,
        contacts=tuple(contacts),
        source=Path(source) if not str(source).startswith("<") else None,
    )


def load_stance(path: str | Path) -> Stance:
    """Load and validate a stance file.

    Raises:
        InputError: naming the file, the field and what is allowed.
    """
    data = load_toml(path)
    spec = validate(StanceSpec, data, path)
    return stance_from_spec(spec, path)
