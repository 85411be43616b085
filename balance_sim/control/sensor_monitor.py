"""The controller's sensor checks, once per tick: what it may trust, what latched.

The checks (the detectors and the physics behind their thresholds are in
:mod:`balance_sim.control.sensor_check`):

- every force reading finite: a NaN palm reading holds the palm where it is,
  a NaN sole reading stops foot force difference control (its law ignores
  it); logged when it starts and ends;
- the gyro against the stance soles' rate (both soles in stance): a fault
  latches, and from the next tick on the soles' rate replaces the gyro
  (:meth:`SensorMonitor.substitute_gyro`);
- the foot sensors: stuck (bit-identical while loaded), or their vertical
  forces with the palm's inconsistent with the weight: a fault latches and
  foot force difference control holds its offset;
- the palm sensor while the hand reaches or presses
  (:mod:`balance_sim.control.hand_sensor`): a fault latches; from then on
  the palm's law runs on the normal force the feet balance, and the hand
  ramps its target to 0.

Forces are turned to world axes with the *estimated* orientation of their
frame, as on a real robot.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench
from balance_sim.control.finite import all_finite
from balance_sim.control.hand_sensor import HandFault, HandSensorCheck
from balance_sim.control.sensor_check import (
    GYRO_GAP_RAD_S,
    WEIGHT_GAP_N,
    ConsistencyCheck,
    StuckDetector,
    feet_normal_force,
    kinematic_gyro,
    weight_gap,
)
from balance_sim.control.state_machine import State
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.observer import imu_in_base
from balance_sim.robot.pinocchio_model import RobotModel
from balance_sim.robot.state import SOLES, RobotState

Vec = NDArray[np.float64]


#: The force/torque sensor of each contact site.
def sensor_label(site: str) -> str:
    """Return how the messages name the force/torque sensor of a contact site."""
    return f"{site} force sensor"


_FEET = SOLES


@dataclass(frozen=True)
class PalmReading:
    """What one palm's law may use at one tick.

    Attributes:
        wrench: The palm wrench its law uses (contact frame, torque about the
            contact point): the reading, or under a hand fault the normal
            force the feet balance.
        ok: The palm's law may run on ``wrench`` (it is finite).
        fault: The latched palm fault, if any.
    """

    wrench: Wrench
    ok: bool
    fault: HandFault | None

    @property
    def force(self) -> float:
        """The normal force of ``wrench``, N."""
        return float(self.wrench.force[2])


@dataclass
class SensorVerdict:
    """The sensor checks' answer at one tick.

    Attributes:
        palms: Each hand's palm reading, by palm site, the first hand's first.
        readings_finite: Every force reading of this tick is finite.
        sole_fz: World vertical force of the floor on each sole, by site, N.
        feet_trusted: The foot sensors are not at fault (foot force control runs).
        trusted: No sensor is at fault.
        events: Messages of this tick (faults latched, readings lost or back).
        scalars: The checks' figures for the telemetry (the first hand's).
    """

    palms: dict[str, PalmReading]
    readings_finite: bool
    sole_fz: dict[str, float]
    feet_trusted: bool
    trusted: bool
    events: list[str] = field(default_factory=list)
    scalars: dict[str, float] = field(default_factory=dict)

    @property
    def first(self) -> PalmReading:
        """The first hand's palm reading."""
        return next(iter(self.palms.values()))

    @property
    def palm_wrench(self) -> Wrench:
        """The first hand's palm wrench (:attr:`PalmReading.wrench`)."""
        return self.first.wrench

    @property
    def palm_ok(self) -> bool:
        """Whether the first hand's law may run (:attr:`PalmReading.ok`)."""
        return self.first.ok

    @property
    def hand_fault(self) -> HandFault | None:
        """The first hand's latched fault, if any."""
        return self.first.fault

    @property
    def palm_force(self) -> float:
        """The first hand's normal force, N."""
        return self.first.force


class SensorMonitor:
    """Runs the checks and holds what latched (see the module docstring).

    Args:
        robot: The controller's robot model (the soles' rates for the gyro).
        palm_sites: The hands' palm sites, the first hand's first.
        dt: Control period, s.
        mass: Robot mass, kg.
        gravity: Gravity's magnitude, m/s^2.
        contact_threshold: Normal force above which a sensor counts as loaded, N.
    """

    def __init__(
        self,
        robot: RobotModel,
        palm_sites: Sequence[str],
        dt: float,
        mass: float,
        gravity: float,
        contact_threshold: float,
    ):
        self.robot = robot
        self.palm_sites = tuple(palm_sites)  # Measurements.wrenches is keyed by site
        self.palm_site = self.palm_sites[0]
        self.mass = mass
        self.gravity = gravity
        self.contact_threshold = float(contact_threshold)
        self._imu_in_base = imu_in_base(robot)
        self._imu_b9 = tuple(self._imu_in_base.ravel().tolist())
        self.hands = {
            site: HandSensorCheck(sensor_label(site), dt, contact_threshold)
            for site in self.palm_sites
        }
        self.hand = self.hands[self.palm_site]
        # one check per base axis: the signed gap averages the gyro's white noise
        # out (the norm of a noise does not average to zero)
        self.gyro_checks = tuple(ConsistencyCheck(dt, threshold=GYRO_GAP_RAD_S) for _ in range(3))
        self.weight_check = ConsistencyCheck(dt, threshold=WEIGHT_GAP_N)
        self.feet_stuck = {s: StuckDetector() for s in _FEET}
        self._frames = tuple((s, s) for s in (*_FEET, *self.palm_sites))
        self._weight_sensors = (*self.feet_stuck, *self.palm_sites)
        self.reset()

    def reset(self) -> None:
        """Forget every reading and fault."""
        for check in self.hands.values():
            check.reset()
        for gyro in self.gyro_checks:
            gyro.reset()
        self.weight_check.reset()
        for det in self.feet_stuck.values():
            det.reset()
        self.gyro_fault: str | None = None
        self.feet_fault: str | None = None
        self._bad: set[str] = set()
        self._gyro_gap = math.nan
        self._weight_gap = math.nan

    def world_forces(self, measurements: Measurements, state: RobotState) -> dict[str, Vec]:
        """Return the soles' and the palms' forces in world axes, by sensor, N."""
        out: dict[str, Vec] = {}
        for site, sensor in self._frames:
            w = measurements.wrenches.get(sensor)
            frame = state.frames.get(site)
            if w is not None and frame is not None:
                out[sensor] = frame.rotation @ w.force
        return out

    def substitute_gyro(self, measurements: Measurements) -> Measurements:
        """Replace a faulty gyro's reading by the stance soles' rate (both soles loaded).

        Without a gyro fault, or with a sole off the floor (nothing to replace
        the gyro with), the measurements are returned as they are.
        """
        if self.gyro_fault is None:
            return measurements
        loads = []
        for s in _FEET:
            w = measurements.wrenches.get(s)
            loads.append(float(w.force[2]) if w is not None else 0.0)
        if not all(f > self.contact_threshold for f in loads):
            return measurements
        kin = self.robot.base_frame_kinematics(measurements.q, measurements.qdot, _FEET, _FEET)
        rates = []
        for s in _FEET:
            wx, wy, wz = kin.frame_motions[s].angular.tolist()
            rates.append((wx, wy, wz))
        gyro = self._imu_in_base.T @ np.array(kinematic_gyro(rates))  # base axes -> the IMU's
        imu = measurements.imu
        return dataclasses.replace(
            measurements, imu=ImuReading(imu.orientation, gyro, imu.accelerometer)
        )

    def check(
        self,
        measurements: Measurements,
        state: RobotState,
        sole_rates: Mapping[str, tuple[float, float, float]] | None,
        t: float,
        hand_phases: Mapping[str, State],
        hand_forces: Mapping[str, float],
    ) -> SensorVerdict:
        """Run this tick's checks.

        Args:
            measurements: This tick's readings.
            state: The estimate from them.
            sole_rates: The observer's soles' rates relative to the base
                (None: the observer has none, no gyro check).
            t: Time, s (the controller's clock).
            hand_phases: Each hand's state-machine state before this tick, by palm site.
            hand_forces: Each hand's force applied at the previous tick, by palm site, N.
        """
        events: list[str] = []
        raws = {site: measurements.wrenches.get(site) for site in self.palm_sites}
        wrenches = {site: w if w is not None else Wrench.zero() for site, w in raws.items()}
        world = self.world_forces(measurements, state)
        xyz: dict[str, tuple[float, float, float]] = {}
        for n, f in world.items():
            x, y, z = f.tolist()
            xyz[n] = (x, y, z)
        sole_fz = {s: xyz[s][2] if s in xyz else 0.0 for s in _FEET}
        palm_finite = {site: all_finite(w.force, w.torque) for site, w in wrenches.items()}
        finite = self._check_finite(palm_finite, sole_fz, events)
        self._check_gyro(measurements, state, sole_rates, events)
        self._check_feet(measurements, xyz, events)
        feet_ok = self.feet_fault is None
        palms: dict[str, PalmReading] = {}
        for site, wrench in wrenches.items():
            f_feet = self._feet_normal_force(state, xyz, site, wrenches)
            fault = self.hands[site].update(
                wrench, palm_finite[site], f_feet, feet_ok, t, hand_phases[site],
                hand_forces[site], events,
            )  # fmt: skip
            if fault is not None:
                est = f_feet if math.isfinite(f_feet) else 0.0
                wrench = Wrench(np.array([0.0, 0.0, est]), np.zeros(3))
            palms[site] = PalmReading(wrench, palm_finite[site] or fault is not None, fault)
        faults = [p.fault for p in palms.values() if p.fault is not None]
        fault = palms[self.palm_site].fault
        return SensorVerdict(
            palms=palms,
            readings_finite=finite,
            sole_fz=sole_fz,
            feet_trusted=self.feet_fault is None,
            trusted=(finite and self.gyro_fault is None and self.feet_fault is None and not faults),
            events=events,
            scalars={
                "hand_force_gap_N": self.hand.consistency.gap,
                "hand_fault": float(fault is not None),
                "gyro_gap_rad_s": self._gyro_gap,
                "weight_gap_N": self._weight_gap,
                "gyro_fault": float(self.gyro_fault is not None),
                "feet_fault": float(self.feet_fault is not None),
            },
        )

    def _check_finite(
        self, palms: Mapping[str, bool], sole_fz: Mapping[str, float], events: list[str]
    ) -> bool:
        """Log the readings that turn non-finite (or finite again); return all finite."""
        bad = {site for site, ok in palms.items() if not ok}
        for site in (_FEET[1], _FEET[0]):
            if not math.isfinite(sole_fz[site]):
                bad.add(site)
        for name in sorted(bad - self._bad):
            events.append(f"{sensor_label(name)} reads non-finite values: its law holds")
        for name in sorted(self._bad - bad):
            events.append(f"{sensor_label(name)} reads finite values again")
        self._bad = bad
        return not bad

    def _check_gyro(
        self,
        measurements: Measurements,
        state: RobotState,
        sole_rates: Mapping[str, tuple[float, float, float]] | None,
        events: list[str],
    ) -> None:
        """The gyro against the stance soles' rate (both soles in stance)."""
        if self.gyro_fault is not None or sole_rates is None:
            return
        stance = state.stance
        if len(sole_rates) == 2 and all(s in stance for s in sole_rates):
            gx, gy, gz = np.asarray(measurements.imu.gyro, dtype=float).tolist()
            r = self._imu_b9  # base-from-IMU, row-major
            sx = sy = sz = 0.0  # the soles' mean rate
            for wx, wy, wz in sole_rates.values():
                sx += wx
                sy += wy
                sz += wz
            n = len(sole_rates)
            axes = (
                r[0] * gx + r[1] * gy + r[2] * gz + sx / n,
                r[3] * gx + r[4] * gy + r[5] * gz + sy / n,
                r[6] * gx + r[7] * gy + r[8] * gz + sz / n,
            )
        else:
            axes = (math.nan, math.nan, math.nan)
        isfinite = math.isfinite
        fired = False
        largest = math.nan  # the telemetry: the largest averaged gap about an axis
        for check, axis in zip(self.gyro_checks, axes, strict=True):
            fired = check.update(axis, 0.0, isfinite(axis)) or fired
            if isfinite(check.gap) and not abs(check.gap) <= largest:
                largest = abs(check.gap)
        self._gyro_gap = largest
        if fired:
            check = max(self.gyro_checks, key=lambda c: abs(c.gap) if math.isfinite(c.gap) else 0.0)
            self.gyro_fault = (
                f"IMU gyro inconsistent with the stance soles: it differs from their "
                f"rate by {abs(check.gap):.3f} rad/s about an axis over {check.window:.1f} s "
                f"(allowed {GYRO_GAP_RAD_S} rad/s)"
            )
            events.append(
                f"sensor fault: {self.gyro_fault}; the soles' rate replaces the gyro, balance kept"
            )

    def _check_feet(
        self,
        measurements: Measurements,
        xyz: Mapping[str, tuple[float, float, float]],
        events: list[str],
    ) -> None:
        """The foot sensors: stuck readings, and the vertical forces against the weight."""
        if self.feet_fault is not None:
            return
        why = ""
        for sensor, det in self.feet_stuck.items():
            w = measurements.wrenches.get(sensor)  # the sensor's raw reading
            if w is None:
                continue
            loaded = float(w.force[2]) > self.contact_threshold  # (False for NaN)
            if det.update((w.force, w.torque), loaded) and not why:
                why = f"{sensor_label(sensor)} stuck: {det.ticks} identical readings while loaded"
        vertical = [xyz[n][2] for n in self._weight_sensors if n in xyz]
        gap = weight_gap(vertical, self.mass, self.gravity)
        active = (
            len(vertical) == len(self._weight_sensors)
            and math.isfinite(gap)
            and all(h.fault is None for h in self.hands.values())  # it would blame the feet
        )
        self._weight_gap = gap if active else math.nan
        if self.weight_check.update(gap, 0.0, active) and not why:
            why = (
                f"foot force sensors inconsistent with the robot's weight: the contacts "
                f"carry {self.weight_check.gap:+.1f} N more than m g = "
                f"{self.mass * self.gravity:.1f} N over {self.weight_check.window:.1f} s "
                f"(allowed {WEIGHT_GAP_N:.0f} N)"
            )
        if why:
            self.feet_fault = why
            events.append(
                f"sensor fault: {why}; foot force difference control holds its offset, balance kept"
            )

    def _feet_normal_force(
        self,
        state: RobotState,
        xyz: Mapping[str, tuple[float, float, float]],
        site: str,
        wrenches: Mapping[str, Wrench],
    ) -> float:
        """Return the normal force of the palm on ``site`` that the feet balance, N.

        With several hands the feet balance their sum: the other palms'
        readings (their normal forces) are taken off.
        """
        feet = [(xyz[n][0], xyz[n][1]) for n in self.feet_stuck if n in xyz]
        if len(feet) != 2:
            return math.nan
        rot = state.frames[site].rotation
        f = feet_normal_force(tuple(feet), float(rot[0, 2]), float(rot[1, 2]))
        others = [float(w.force[2]) for s, w in wrenches.items() if s != site]
        return f - sum(others) if others else f
