"""What one control tick records: the run's series, from the readings, the telemetry and the truth.

The columns of every tick, in their order (world frame, SI units):

- ``hand_force_target``, N: the controller's normal-force target at the hand;
- ``hand_force_measured``, N: the hand's measured normal force as the
  controller reports it, or the true one (ground truth: the palm sensor's
  wrench without noise, its link weight removed) while a sensor fault
  changes what the controller sees;
- ``hand_force_seen``, N: the hand's normal force as the controller saw it;
- ``com_gt``, ``com_est``, ``com_target``, m (3,): the CoM from ground truth,
  from the controller's observer, and the controller's target;
- ``foot_tilt_deg``: the larger of the two soles' angles from horizontal;
- ``foot_slip_m``: the larger of the two soles' horizontal distances from
  their positions at the start of the run;
- ``tick_us``, ``qp_us``, ``ik_us``: wall-clock times of the controller's
  step, of its centroidal QP and of its IK, us (never part of the state hash);
- ``phase``: index of the controller's phase in the order the phases
  appeared (-1 before the first);
- ``palm_gt``, m (3,): the first hand's palm site;
- ``base_up_gt`` (3,): the world's up direction in the base's axes (ground
  truth; ``R^T e_z``, the base's tilt);
- ``faults_active``: how many injected faults are active;
- ``rf_fz``, ``lf_fz``, N: vertical force of the right / left sole's wrench
  (its force sensor, world axes);
- ``rf_cop``, ``lf_cop``, m (2,): the centre of pressure (x, y) of that
  wrench on its sole, NaN while the sole carries less than
  :data:`COP_MIN_FZ_N`;
- ``rf_pos``, ``lf_pos``, m (3,): the right / left sole site (ground truth);

then, for each hand contact (the first one too), ``hand/<contact>/force_target``
and ``hand/<contact>/force_measured`` (N, as ``hand_force_target`` and
``hand_force_measured``) and ``hand/<contact>/palm_gt`` (m (3,), its palm
site); then ``target_fz/<contact>`` (N: the vertical force of each wrench
target of the controller's centroidal QP) and ``ctl/<name>`` (the
controller's other telemetry scalars) as the controller reports them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_sim.control.interface import ControlOutput
from balance_sim.logging.series import SOLE_PREFIX, RunSeries
from balance_sim.robot.description import PALMS
from balance_sim.robot.measurements import Measurements
from balance_sim.sim.truth import GroundTruth

#: The columns every tick writes, in their order (the controller's follow).
COLUMNS = (
    "hand_force_target",
    "hand_force_measured",
    "hand_force_seen",
    "com_gt",
    "com_est",
    "com_target",
    "foot_tilt_deg",
    "foot_slip_m",
    "tick_us",
    "qp_us",
    "ik_us",
    "phase",
    "palm_gt",
    "base_up_gt",
    "faults_active",
    "rf_fz",
    "rf_cop",
    "rf_pos",
    "lf_fz",
    "lf_cop",
    "lf_pos",
)

#: Below this vertical force a sole's centre of pressure is undefined, N.
COP_MIN_FZ_N = 1.0

#: The two soles: series prefix, site (its force sensor's key too).
_SOLES = tuple((prefix, site) for site, prefix in SOLE_PREFIX.items())


def tilt_deg(cos_z: float) -> float:
    """Return the angle, deg, of a frame's z axis from the vertical, from its z component."""
    return math.degrees(math.acos(max(-1.0, min(1.0, cos_z))))


def horizontal_distance(a: Sequence[float], b: Sequence[float]) -> float:
    """Return the distance, m, between two points (x, y, ...) projected on the floor."""
    dx, dy = a[0] - b[0], a[1] - b[1]
    return math.sqrt(dx * dx + dy * dy)


def cop(x: float, y: float, fz: float, tx: float, ty: float) -> tuple[float, float]:
    """Return the centre of pressure (x, y), m, of a wrench on a horizontal sole.

    Args:
        x: The sole centre's x, world, m.
        y: Its y, world, m.
        fz: The wrench's vertical force, N.
        tx: Its torque about the sole's centre, x, N m.
        ty: The same, y, N m.
    """
    if fz < COP_MIN_FZ_N:
        return (math.nan, math.nan)
    return (x - ty / fz, y + tx / fz)


def _up_in_body(quat: NDArray[np.float64]) -> tuple[float, float, float]:
    """Return ``R^T e_z`` (the third row of R) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = quat.tolist()
    return (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


class TickRecorder:
    """Records a run tick by tick: its series, its phases, its support areas.

    Args:
        capacity: Ticks expected (the series grows past it).
        meta: Strings saved with the series (scenario, controller).
        start: The ground truth at the start of the run (the soles' start).
        peak_force: The force profile's peak, N: the support area seen while
            the hand's target is at it is kept as "CSA at peak force".
        hands: Each hand contact's (name, palm site), the first hand's first
            (``palm_gt`` and the measured hand force are the first's; with
            none, the first of :data:`~balance_sim.robot.description.PALMS`).

    Attributes:
        series: The recorded columns.
        phases: The controller's phases in the order they came, a phase
            listed again when it comes back.
        support_areas: "CSA at rest" (the first support area the controller
            reported) and "CSA at peak force" (the last one at the peak),
            vertices (k, 2), m.
        soles: Each sole site's position at the start, world, m.
    """

    def __init__(
        self,
        capacity: int,
        meta: dict[str, str],
        start: GroundTruth,
        peak_force: float,
        hands: Sequence[tuple[str, str]],
    ):
        self.series = RunSeries(capacity=max(1, capacity), meta=meta)
        self.phases: list[str] = []
        self.support_areas: dict[str, NDArray[np.float64]] = {}
        self.soles = {site: start.sites[site] for _, site in _SOLES}
        self._phase_index: dict[str, float] = {}
        self._peak_force = peak_force
        site = {name: i for i, name in enumerate(start.site_names)}
        sensor = {name: i for i, name in enumerate(start.sensor_names)}
        # rows of the truth's arrays: (prefix, site, sensor) of each sole, the palm
        self._soles = [(prefix, site[s], sensor[s]) for prefix, s in _SOLES]
        self._hands = [(name, palm, site[palm]) for name, palm in hands]
        self._palm_site = hands[0][1] if hands else PALMS[0]
        self._palm = site[self._palm_site]
        self._palm_sensor = sensor[self._palm_site]
        self._start = start.site_positions.tolist()

    def record(
        self,
        measured: Measurements,
        seen: Measurements,
        out: ControlOutput,
        truth: GroundTruth,
        faults_active: int,
        tick_us: float,
    ) -> None:
        """Add one tick's row.

        Args:
            measured: The plant's readings of the tick.
            seen: What the controller saw (``measured`` unless a sensor fault).
            out: The controller's output of the tick.
            truth: The ground truth of the tick (the same instant as the readings).
            faults_active: How many faults are active.
            tick_us: Wall-clock time of the controller's step, us.
        """
        tel = out.telemetry
        self._note_phase(tel.phase)
        area = tel.support_area
        if area is not None and len(area):
            if "CSA at rest" not in self.support_areas:
                self.support_areas["CSA at rest"] = np.array(area)
            if tel.hand_force_target >= self._peak_force > 0:
                self.support_areas["CSA at peak force"] = np.array(area)
        hand = tel.hand_force_measured
        if seen is not measured:  # the true palm wrench's normal force (its contact frame)
            f = truth.sensor_wrenches[0][self._palm_sensor]
            hand = float(truth.site_matrices[self._palm][:, 2] @ f)
        positions = truth.site_positions.tolist()
        cos_z = truth.site_matrices[:, 2, 2].tolist()
        forces, torques = truth.sensor_wrenches.tolist()
        start, soles = self._start, self._soles
        row: dict[str, Any] = {
            "hand_force_target": tel.hand_force_target,
            "hand_force_measured": hand,
            "hand_force_seen": tel.hand_force_measured,
            "com_gt": truth.com,
            "com_est": tel.com_estimate,
            "com_target": tel.com_target,
            "foot_tilt_deg": max([tilt_deg(cos_z[i]) for _, i, _ in soles]),
            "foot_slip_m": max([horizontal_distance(positions[i], start[i]) for _, i, _ in soles]),
            "tick_us": tick_us,
            "qp_us": tel.qp_time_us,
            "ik_us": tel.ik_time_us,
            "phase": self._phase_index.get(tel.phase, -1.0),
            "palm_gt": truth.site_positions[self._palm],
            "base_up_gt": _up_in_body(truth.base_quat),
            "faults_active": float(faults_active),
        }
        for prefix, i, j in soles:
            (x, y, _), fz, (tx, ty, _) = positions[i], forces[j][2], torques[j]
            row[f"{prefix}_fz"] = fz
            row[f"{prefix}_cop"] = cop(x, y, fz, tx, ty)
            row[f"{prefix}_pos"] = positions[i]
        for name, palm, i in self._hands:
            target, seen_force = tel.hands.get(name, (math.nan, math.nan))
            if seen is not measured:
                seen_force = float(measured.wrenches[palm].force[2])
            row[f"hand/{name}/force_target"] = target
            row[f"hand/{name}/force_measured"] = seen_force
            row[f"hand/{name}/palm_gt"] = truth.site_positions[i]
        for contact, w in tel.wrench_targets.items():
            row[f"target_fz/{contact}"] = float(w.force[2])
        for name, value in tel.scalars.items():
            row[f"ctl/{name}"] = value
        self.series.append(measured.t, row)

    def _note_phase(self, phase: str) -> None:
        if phase and (not self.phases or self.phases[-1] != phase):
            self.phases.append(phase)
            self._phase_index.setdefault(phase, float(len(self.phases) - 1))
