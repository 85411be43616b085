"""The fault injector: a scenario's ``[[fault]]`` tables acting on a plant and its readings.

Timing: the injector acts once per control tick. A fault starts at the first
tick whose time (the plant's measurement instant) is at or after its ``time``
and ends at the first tick at or after ``time + duration``, so a fault is late
by less than one control period, and the controller sees a sensor fault at the
very tick it starts.

A mass error changes the plant's model when the injector is built. The
plant's force sensors keep compensating the nominal weight of the link below
them (as a real robot's compensation uses its model), so a scaled hand or
foot link shows as a force offset of scale times its weight.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.sim.fault_tables import (
    IMU,
    FrictionFault,
    MassErrorFault,
    PushFault,
    SensorBiasFault,
    SensorFault,
    describe,
)
from balance_sim.sim.plant import Plant
from balance_sim.sim.scene import FLOOR_GEOM, WALL_GEOM

#: Slack on the comparison of tick times with fault times, s (tick times are
#: sums of floating-point periods).
_EPS = 1e-9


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
                body = f.body if f.body is not None else self.plant.robot.torso_body
                self._push_body[i] = self._body(body, f"fault[{i}].body")
            elif isinstance(f, MassErrorFault):
                for body in f.add_mass:
                    self._body(body, f"fault[{i}].add_mass.{body}")
        self._geom = {
            "wall": mjcf.geom_id(m, WALL_GEOM) if WALL_GEOM in self._geoms() else -1,
            "floor": mjcf.geom_id(m, FLOOR_GEOM),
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
        base = mjcf.body_id(m, self.plant.robot.base_body)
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
        return mjcf.available_names(self.plant.model, "geom")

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
