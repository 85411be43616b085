"""The ``[[fault]]`` tables of a scenario: faults injected on purpose, validated on load.

Each fault has a ``time`` (s, simulation time at which it starts) and a
``kind``; the other fields depend on the kind:

- ``push``: an external force (N, world) on a robot body for ``duration`` s,
  at the body's centre of mass or at ``point`` (m, in the body's frame, from
  the body's origin);
- ``sensor-nan`` / ``sensor-stuck`` / ``sensor-bias``: a force sensor (named
  by its contact site: ``r_palm``, ``l_sole``...) or the ``imu`` reads NaN,
  stays at the value it had when the fault started, or reads with an offset,
  for ``duration`` s
  (until the end when absent). Only what the controller sees is changed: the
  metrics keep the true readings;
- ``friction``: the friction coefficient of the ``wall`` or ``floor`` becomes
  ``friction`` (MuJoCo's ``geom_friction``; the world geoms have priority 1,
  so theirs is the contact's coefficient);
- ``mass-error``: at the start, the plant's link masses (and inertias) are
  scaled by a seeded random factor in ``[1 - scale, 1 + scale]`` and/or
  ``add_mass`` kg is added at the centre of mass of named bodies. The
  controller's model stays nominal, so it balances a robot it does not know
  exactly.

:class:`~balance_sim.sim.faults.FaultInjector` applies them to a plant.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import pydantic
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, model_validator

from balance_sim.exceptions import InputError
from balance_sim.validation import field_path

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Vector3 = tuple[Finite, Finite, Finite]

#: What a sensor fault may name: the force/torque sensor of a contact site
#: (by its logical name) or the IMU.
IMU = "imu"
SensorName = Literal["r_sole", "l_sole", "r_palm", "l_palm", "imu"]
#: The fault kinds, in the order the messages list them.
KINDS = ("push", "sensor-nan", "sensor-stuck", "sensor-bias", "friction", "mass-error")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PushFault(_Strict):
    """An external force on a body for a while.

    Attributes:
        time: Start, s.
        kind: "push".
        force: Force, world frame, N.
        duration: s.
        body: Robot body that receives it (the robot's torso when absent).
        point: Point of application in the body's frame, from its origin, m;
            the body's centre of mass when absent.
    """

    time: NonNegative
    kind: Literal["push"]
    force: Vector3
    duration: Positive
    body: Annotated[str, Field(min_length=1)] | None = None
    point: Vector3 | None = None

    @property
    def magnitude(self) -> float:
        """Norm of the force, N."""
        return math.sqrt(sum(f * f for f in self.force))


class SensorFault(_Strict):
    """A sensor that reads NaN, or stays at its value at the fault's start.

    Attributes:
        time: Start, s.
        kind: "sensor-nan" or "sensor-stuck".
        sensor: A force sensor or "imu".
        duration: s; until the end of the run when absent.
    """

    time: NonNegative
    kind: Literal["sensor-nan", "sensor-stuck"]
    sensor: SensorName
    duration: Positive | None = None


class SensorBiasFault(_Strict):
    """A sensor that reads with an offset.

    Attributes:
        time: Start, s.
        kind: "sensor-bias".
        sensor: A force sensor or "imu".
        duration: s; until the end of the run when absent.
        force: Force offset of a force sensor, N, in its contact site's frame
            (the frame of ``Measurements.wrenches``).
        torque: Torque offset of a force sensor, N m, same frame.
        gyro: Angular-velocity offset of the IMU, rad/s, IMU frame.
        accelerometer: Specific-force offset of the IMU, m/s^2, IMU frame.
    """

    time: NonNegative
    kind: Literal["sensor-bias"]
    sensor: SensorName
    duration: Positive | None = None
    force: Vector3 | None = None
    torque: Vector3 | None = None
    gyro: Vector3 | None = None
    accelerometer: Vector3 | None = None

    @model_validator(mode="after")
    def _fields_match_sensor(self) -> SensorBiasFault:
        imu = self.sensor == IMU
        wrong = ("force", "torque") if imu else ("gyro", "accelerometer")
        for name in wrong:
            if getattr(self, name) is not None:
                allowed = "gyro, accelerometer" if imu else "force, torque"
                raise ValueError(
                    f"'{name}' is not a bias of sensor '{self.sensor}'; allowed: {allowed}"
                )
        mine = ("gyro", "accelerometer") if imu else ("force", "torque")
        given = [getattr(self, n) for n in mine]
        if all(v is None for v in given):
            need = "gyro and/or accelerometer" if imu else "force and/or torque"
            raise ValueError(f"a sensor-bias on '{self.sensor}' needs {need} (3 numbers each)")
        return self


class FrictionFault(_Strict):
    """A change of the wall's or the floor's friction coefficient.

    Attributes:
        time: When, s.
        kind: "friction".
        geom: "wall" or "floor".
        friction: New coefficient, in [0, 5] (the scene's range).
    """

    time: NonNegative
    kind: Literal["friction"]
    geom: Literal["wall", "floor"]
    friction: Annotated[float, Field(ge=0.0, le=5.0, allow_inf_nan=False)]


class MassErrorFault(_Strict):
    """The plant's masses differ from the controller's model (from the start).

    Attributes:
        time: Must be 0: the plant is changed before the run starts.
        kind: "mass-error".
        scale: Each link's mass and inertia are multiplied by 1 + u, u drawn
            uniformly in [-scale, scale] (0.1: +/-10 %), in [0, 0.9].
        seed: Seed of the draw; the scenario's seed when absent.
        add_mass: kg added at the centre of mass of each named body (its
            inertia about its centre of mass unchanged), e.g. {torso = 1.0};
            negative values remove mass, as long as the body keeps some.
    """

    time: NonNegative = 0.0
    kind: Literal["mass-error"]
    scale: Annotated[float, Field(ge=0.0, le=0.9, allow_inf_nan=False)] = 0.0
    seed: Annotated[int, Field(ge=0)] | None = None
    add_mass: dict[str, Finite] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _something_to_do(self) -> MassErrorFault:
        if self.time != 0.0:
            raise ValueError(
                f"a mass-error applies from the start: time must be 0 (got {self.time})"
            )
        if self.scale == 0.0 and not any(self.add_mass.values()):
            raise ValueError("a mass-error needs scale > 0 and/or a non-zero add_mass")
        return self


Fault = Annotated[
    PushFault | SensorFault | SensorBiasFault | FrictionFault | MassErrorFault,
    Field(discriminator="kind"),
]

_BY_KIND: dict[str, type[BaseModel]] = {
    "push": PushFault,
    "sensor-nan": SensorFault,
    "sensor-stuck": SensorFault,
    "sensor-bias": SensorBiasFault,
    "friction": FrictionFault,
    "mass-error": MassErrorFault,
}
_ADAPTERS = {k: TypeAdapter(m) for k, m in _BY_KIND.items()}


def check_fault_tables(tables: Any, source: str | Path) -> None:
    """Validate raw ``[[fault]]`` tables, naming fields as ``fault[1].force``.

    pydantic's discriminated union puts the tag in the error's location
    (``fault[1].push.force``); this check runs first so that the message
    names the field as the user wrote it.

    Args:
        tables: The parsed ``fault`` value (a list of tables), or None.
        source: The file, for the message.

    Raises:
        InputError: naming the file, each offending field and what is allowed.
    """
    if tables is None:
        return
    if not isinstance(tables, list):
        raise InputError(
            "must be a list of tables: write each fault as a [[fault]] table",
            field="fault",
            source=str(source),
        )
    problems: list[str] = []
    for i, table in enumerate(tables):
        where = f"fault[{i}]"
        if not isinstance(table, dict):
            problems.append(f"field '{where}': must be a table with 'time' and 'kind'")
            continue
        kind = table.get("kind")
        if kind not in _BY_KIND:
            got = "missing" if kind is None else f"got {kind!r}"
            problems.append(f"field '{where}.kind': {got}; allowed: {', '.join(KINDS)}")
            continue
        try:
            _ADAPTERS[kind].validate_python(table)
        except pydantic.ValidationError as exc:
            for e in exc.errors():
                problems.append(
                    f"field '{field_path(('fault', i, *e['loc']))}': {_describe(e, kind)}"
                )
    if problems:
        head = f"{source}: " if len(problems) == 1 else f"{source}: {len(problems)} problems: "
        raise InputError(head + "; ".join(problems))


def _describe(error: Any, kind: str) -> str:
    kinds = error["type"]
    msg = str(error["msg"])
    if kinds == "extra_forbidden":
        fields = ", ".join(_BY_KIND[kind].model_fields)
        return f"unknown field for a '{kind}' fault; its fields are: {fields}"
    if kinds == "missing":
        return f"missing required field of a '{kind}' fault"
    if kinds == "finite_number":
        return "must be a finite number (not NaN or infinite)"
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    return msg[0].lower() + msg[1:] if msg else kinds


def describe(f: Any) -> str:
    """Return one line for a fault, as the run's log shows it at its start."""
    until = "until the end" if getattr(f, "duration", None) is None else f"for {f.duration:g} s"
    if isinstance(f, PushFault):
        at = "" if f.point is None else f" at {list(f.point)} m (body frame)"
        return f"push {f.magnitude:g} N {list(f.force)} on {f.body or 'the torso'}{at} {until}"
    if isinstance(f, SensorFault):
        what = "reads NaN" if f.kind == "sensor-nan" else "stuck at its last value"
        return f"{f.kind}: {f.sensor} {what} {until}"
    if isinstance(f, SensorBiasFault):
        parts = [
            f"{n} {list(v)}"
            for n in ("force", "torque", "gyro", "accelerometer")
            if (v := getattr(f, n)) is not None
        ]
        return f"sensor-bias: {f.sensor} offset by {', '.join(parts)} {until}"
    if isinstance(f, FrictionFault):
        return f"friction of the {f.geom} -> {f.friction:g}"
    return f"{f.kind}"
