"""Faults injected on purpose: the ``[[fault]]`` tables of a scenario.

Each fault has a ``time`` (s, simulation time at which it starts) and a
``kind``; the other fields depend on the kind:

- ``push``: an external force (N, world) on a robot body for ``duration`` s,
  at the body's centre of mass or at ``point`` (m, in the body's frame, from
  the body's origin);
- ``sensor-nan`` / ``sensor-stuck`` / ``sensor-bias``: a force sensor
  (``RightHandForceSensor``...) or the ``imu`` reads NaN, stays at the value
  it had when the fault started, or reads with an offset, for ``duration`` s
  (until the end when absent). Only what the controller sees is changed: the
  metrics keep the true readings;
- ``friction``: the friction coefficient of the ``wall`` or ``floor`` becomes
  ``friction`` (MuJoCo's ``geom_friction``; the world geoms have priority 1,
  so theirs is the contact's coefficient);
- ``mass-error``: at the start, the plant's link masses (and inertias) are
  scaled by a seeded random factor in ``[1 - scale, 1 + scale]`` and/or
  ``add_mass`` kg is added at the centre of mass of named bodies. The
  controller's model stays nominal, so it balances a robot it does not know
  exactly. The plant's force sensors keep compensating the nominal weight of
  the link below them (as a real robot's compensation uses its model), so a
  scaled hand or foot link shows as a small force offset (0.1 x its weight).

Timing: the injector acts once per control tick. A fault starts at the first
tick whose time (the plant's measurement instant) is at or after its ``time``
and ends at the first tick at or after ``time + duration``, so a fault is late
by less than one control period, and the controller sees a sensor fault at the
very tick it starts.

:class:`FaultInjector` turns the validated tables into actions on a
:class:`~balance_sim.sim.plant.Plant` (:meth:`FaultInjector.before_step`) and
a transform of the measurements (:meth:`FaultInjector.filter`), and keeps the
events ("push 40 N on torso for 0.2 s") for the run's log.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import mujoco
import numpy as np
import pydantic
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, model_validator

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import InputError
from balance_sim.robot import description, names
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.sim.scene import FLOOR_GEOM, WALL_GEOM
from balance_sim.validation import field_path

if TYPE_CHECKING:
    from balance_sim.sim.plant import Plant

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Vector3 = tuple[Finite, Finite, Finite]

#: What a sensor fault may name: the four force sensors and the waist IMU.
IMU = "imu"
SensorName = Literal[
    "RightFootForceSensor",
    "LeftFootForceSensor",
    "RightHandForceSensor",
    "LeftHandForceSensor",
    "imu",
]
KINDS = ("push", "sensor-nan", "sensor-stuck", "sensor-bias", "friction", "mass-error")

#: Slack on the comparison of tick times with fault times, s (tick times are
#: sums of floating-point periods).
_EPS = 1e-9


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PushFault(_Strict):
    """An external force on a body for a while.

    Attributes:
        time: Start, s.
        kind: "push".
        force: Force, world frame, N.
        duration: s.
        body: Robot body that receives it (default the torso).
        point: Point of application in the body's frame, from its origin, m;
            the body's centre of mass when absent.
    """

    time: NonNegative
    kind: Literal["push"]
    force: Vector3
    duration: Positive
    body: Annotated[str, Field(min_length=1)] = names.TORSO_BODY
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


# ------------------------------------------------------------------ injector
def _nan_wrench() -> Wrench:
    return Wrench(np.full(3, np.nan), np.full(3, np.nan))


def _add(w: Wrench, force: NDArray[np.float64], torque: NDArray[np.float64]) -> Wrench:
    return Wrench(w.force + force, w.torque + torque)


@dataclasses.dataclass
class _Window:
    """A fault's active interval [start, end), s."""

    start: float
    end: float

    def contains(self, t: float) -> bool:
        return self.start - _EPS <= t < self.end - _EPS


class FaultInjector:
    """Applies a scenario's faults to a plant and to its measurements.

    Build it right after the plant and before the controller: a mass error
    changes the plant's model at once. Per tick, call :meth:`before_step`
    (pushes, friction changes) before stepping the plant and give the
    controller ``filter(plant.read(), t)``.

    Args:
        faults: The validated faults.
        plant: The plant to act on.
        seed: Default seed of the mass-error draws (the scenario's).
        source: The scenario file, for error messages.

    Raises:
        InputError: a fault names a body the robot does not have (listing the
            bodies), or removes more mass than a body has.
    """

    def __init__(
        self,
        faults: Sequence[Any],
        plant: Plant,
        *,
        seed: int = 0,
        source: str | Path = "<scenario>",
    ):
        self.faults = tuple(faults)
        self.plant = plant
        self.source = str(source)
        self._events: list[tuple[float, str]] = []
        self._all_events: list[tuple[float, str]] = []
        m = plant.model
        self._bodies = self._robot_bodies()
        self._windows: list[_Window] = []
        for f in self.faults:
            duration = getattr(f, "duration", None)
            end = math.inf if duration is None else f.time + duration
            self._windows.append(_Window(float(f.time), end))
        self._push_body: dict[int, int] = {}
        for i, f in enumerate(self.faults):
            if isinstance(f, PushFault):
                self._push_body[i] = self._body(f.body, f"fault[{i}].body")
            elif isinstance(f, MassErrorFault):
                for body in f.add_mass:
                    self._body(body, f"fault[{i}].add_mass.{body}")
        self._geom = {
            "wall": description.geom_id(m, WALL_GEOM) if WALL_GEOM in self._geoms() else -1,
            "floor": description.geom_id(m, FLOOR_GEOM),
        }
        # what filter() looks at: the sensor faults, in their order
        self._sensor_faults = tuple(
            (i, f)
            for i, f in enumerate(self.faults)
            if isinstance(f, SensorFault | SensorBiasFault)
        )
        self._started: set[int] = set()
        self._ended: set[int] = set()
        self._stuck: dict[int, Any] = {}
        self._pushed: set[int] = set()
        for i, f in enumerate(self.faults):
            if isinstance(f, MassErrorFault):
                self._apply_mass_error(i, f, seed)
            elif isinstance(f, FrictionFault) and self._geom[f.geom] < 0:
                raise InputError(
                    "the scene has no wall (scene.wall_distance absent); allowed: floor",
                    field=f"fault[{i}].geom",
                    source=self.source,
                )

    @classmethod
    def from_scenario(cls, scenario: Any, plant: Plant, source: str | Path) -> FaultInjector:
        """Build the injector of a validated :class:`~balance_sim.scenario.Scenario`."""
        return cls(scenario.fault, plant, seed=scenario.seed, source=source)

    # ------------------------------------------------------------ lookups
    def _robot_bodies(self) -> dict[str, int]:
        m = self.plant.model
        base = description.body_id(m, names.BASE_BODY)
        out = {}
        for b in range(m.nbody):
            # robot bodies: the base's subtree
            root = b
            while root not in (0, base):
                root = int(m.body_parentid[root])
            if root == base:
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
                if name:
                    out[name] = b
        return out

    def _geoms(self) -> list[str]:
        return description.available_names(self.plant.model, "geom")

    def _body(self, name: str, field: str) -> int:
        if name not in self._bodies:
            raise InputError(
                f"the robot has no body '{name}'; available: {', '.join(sorted(self._bodies))}",
                field=field,
                source=self.source,
            )
        return self._bodies[name]

    # ------------------------------------------------------------- events
    def _event(self, t: float, text: str) -> None:
        self._events.append((t, text))
        self._all_events.append((t, text))

    def pop_events(self) -> list[tuple[float, str]]:
        """Return the events since the last call: (t, text)."""
        out, self._events = self._events, []
        return out

    @property
    def events(self) -> list[tuple[float, str]]:
        """Every event so far: (t, text)."""
        return list(self._all_events)

    def active(self, t: float) -> list[int]:
        """Return the indices of the faults active at time t (mass errors: always)."""
        return [i for i, w in enumerate(self._windows) if w.contains(t)]

    def count_active(self, t: float) -> int:
        """Return how many faults are active at time t: ``len(active(t))``, cheaper."""
        if not self._windows:
            return 0
        return sum(1 for w in self._windows if w.contains(t))

    # --------------------------------------------------------- mass error
    def _apply_mass_error(self, i: int, f: MassErrorFault, seed: int) -> None:
        m = self.plant.model
        rng = np.random.default_rng(f.seed if f.seed is not None else seed)
        ids = sorted(self._bodies.values())
        nominal = float(sum(m.body_mass[b] for b in ids))
        if f.scale > 0.0:
            factors = 1.0 + rng.uniform(-f.scale, f.scale, size=len(ids))
            for b, k in zip(ids, factors, strict=True):
                m.body_mass[b] *= k
                m.body_inertia[b] *= k  # same shape and size, density scaled
        for body, extra in f.add_mass.items():
            b = self._bodies[body]
            if m.body_mass[b] + extra <= 0.0:
                raise InputError(
                    f"removes {-extra} kg from '{body}', which has {m.body_mass[b]:.3f} kg; "
                    "a body's mass must stay > 0",
                    field=f"fault[{i}].add_mass.{body}",
                    source=self.source,
                )
            m.body_mass[b] += extra
        # mj_setConst recomputes the subtree masses (and the rest that depends on
        # the masses) at qpos0 in the data it is given: a scratch one, so the
        # plant keeps its state.
        mujoco.mj_setConst(m, mujoco.MjData(m))
        mujoco.mj_forward(m, self.plant.data)
        total = float(sum(m.body_mass[b] for b in ids))
        self.plant.mass = total
        parts = []
        if f.scale > 0.0:
            parts.append(f"link masses x U(1 -/+ {f.scale:g})")
        parts += [f"{v:+g} kg on {k}" for k, v in f.add_mass.items() if v]
        self._event(
            0.0,
            f"fault[{i}] mass-error: {', '.join(parts)}: robot mass {nominal:.2f} -> "
            f"{total:.2f} kg (the controller's model stays nominal)",
        )
        self._started.add(i)

    # ---------------------------------------------------------- per tick
    def before_step(self, plant: Plant, t: float) -> None:
        """Apply the pushes and friction changes due at tick time ``t``, s."""
        if not self.faults:
            return
        wrench: dict[int, NDArray[np.float64]] = {}
        d = plant.data
        for i, f in enumerate(self.faults):
            w = self._windows[i]
            if isinstance(f, FrictionFault):
                if i not in self._started and t >= w.start - _EPS:
                    gid = self._geom[f.geom]
                    old = float(plant.model.geom_friction[gid, 0])
                    plant.model.geom_friction[gid, 0] = f.friction
                    self._started.add(i)
                    self._event(
                        t, f"fault[{i}] friction of the {f.geom}: {old:g} -> {f.friction:g}"
                    )
                continue
            self._track(i, f, t)
            if isinstance(f, PushFault):
                b = self._push_body[i]
                acc = wrench.setdefault(b, np.zeros(6))
                if w.contains(t):
                    force = np.asarray(f.force, dtype=np.float64)
                    acc[:3] += force
                    if f.point is not None:
                        r = d.xmat[b].reshape(3, 3)
                        p = d.xpos[b] + r @ np.asarray(f.point, dtype=np.float64)
                        acc[3:] += np.cross(p - d.xipos[b], force)
        for b, acc in wrench.items():
            if b in self._pushed or np.any(acc):
                d.xfrc_applied[b] = acc
                self._pushed.add(b)

    def _track(self, i: int, f: Any, t: float) -> None:
        w = self._windows[i]
        if i not in self._started and w.contains(t):
            self._started.add(i)
            self._event(t, f"fault[{i}] {describe(f)}")
        elif i in self._started and i not in self._ended and t >= w.end - _EPS:
            self._ended.add(i)
            self._event(t, f"fault[{i}] {f.kind} ended")

    def filter(self, measurements: Measurements, t: float) -> Measurements:
        """Return what the controller sees at tick time ``t``: the faulty readings.

        With no sensor fault active, this is ``measurements`` itself (the same object).
        """
        out = measurements
        for i, f in self._sensor_faults:
            self._track(i, f, t)
            if not self._windows[i].contains(t):
                continue
            out = self._sensor_fault(i, f, out)
        return out

    def _sensor_fault(self, i: int, f: Any, meas: Measurements) -> Measurements:
        if f.sensor == IMU:
            imu = meas.imu
            if f.kind == "sensor-nan":
                imu = ImuReading(np.full(4, np.nan), np.full(3, np.nan), np.full(3, np.nan))
            elif f.kind == "sensor-stuck":
                imu = self._stuck.setdefault(i, imu)
            else:
                gyro = imu.gyro + (np.asarray(f.gyro) if f.gyro is not None else 0.0)
                acc = imu.accelerometer + (
                    np.asarray(f.accelerometer) if f.accelerometer is not None else 0.0
                )
                imu = ImuReading(imu.orientation.copy(), gyro, acc)
            return dataclasses.replace(meas, imu=imu)
        local = dict(meas.wrenches)
        s = f.sensor
        if f.kind == "sensor-nan":
            local[s] = _nan_wrench()
        elif f.kind == "sensor-stuck":
            local[s] = self._stuck.setdefault(i, local[s])
        else:
            df = np.asarray(f.force if f.force is not None else (0.0, 0.0, 0.0))
            dt = np.asarray(f.torque if f.torque is not None else (0.0, 0.0, 0.0))
            local[s] = _add(local[s], df, dt)
        return dataclasses.replace(meas, wrenches=local)


def describe(f: Any) -> str:
    """Return one line for a fault, as the run's log shows it at its start."""
    until = "until the end" if getattr(f, "duration", None) is None else f"for {f.duration:g} s"
    if isinstance(f, PushFault):
        at = "" if f.point is None else f" at {list(f.point)} m (body frame)"
        return f"push {f.magnitude:g} N {list(f.force)} on {f.body}{at} {until}"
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
