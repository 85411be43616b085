"""The MuJoCo plant: stepping, sensor readout, pushes, falls, ground truth.

The plant is the only place that touches ``mujoco.MjData``. A controller sees
it through :meth:`Plant.read` (what a real HRP-4 would measure: encoders, IMU,
force/torque sensors as in :mod:`balance_sim.sim.force_sensors`) and drives it
through :meth:`Plant.apply` (joint position targets); the metrics and the log
may read :meth:`Plant.ground_truth`.

Snapshot. ``mj_step`` computes every derived quantity (body and site poses,
sensors, contacts) from the state *before* it integrates, so after a step the
derived data belong to the previous instant. The plant keeps a copy of the
state from before the last substep, so that :meth:`Plant.read` and
:meth:`Plant.ground_truth` describe one instant, stamped with its own time.

Tick mean. The servos' targets change once per control tick, so the contact
forces ripple at the control rate, phase-locked to it: a sample taken at one
phase of the ripple carries a bias that the robot's momentum does not have.
A real force/torque sensor is read through its own low-pass filter; with
``force_average`` the plant reports each force/torque sensor's mean over the
substeps of the last :meth:`Plant.step` call (a boxcar at the physics rate),
whose sum over the feet follows the rate of the linear momentum
(tests/sim/test_plant.py measures both). The IMU reads its sample.

Sensing. With realistic sensing (a :class:`~balance_sim.robot.sensor_config.SensorsConfig`
of kind "realistic") :meth:`Plant.read` gives what the robot's sensors give
(:mod:`balance_sim.robot.sensor_models`, drawn once per snapshot): quantised
encoders, a gyro and an accelerometer with bias and noise, the force/torque
readings with noise and with their link's weight still in them (the
controller removes it, :mod:`balance_sim.robot.sensing`), and the IMU's
orientation only when the scenario asks for the simulator's (else NaN: the
controller estimates it). The gyro and the accelerometer read their tick
mean too (an IMU's own anti-aliasing: a gyro sampled once per tick aliases
the body's vibrations above half the control rate, and the attitude
filter integrates the alias; tests/robot/test_attitude.py measures it on a
synthetic vibration). Ideal sensing
(the default of a bare ``Plant``) reads the exact values, the link weight
removed with the true orientation.
:meth:`Plant.ground_truth` is exact either way.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.description import CONTACT_SITES, RobotDescription
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.sensor_config import SensorsConfig
from balance_sim.robot.sensor_models import SensorModel
from balance_sim.sim.force_sensors import ForceSensors
from balance_sim.sim.scene import SceneConfig, build_model
from balance_sim.sim.truth import GroundTruth, robot_contacts

Vec3 = NDArray[np.float64]

#: The contact sites whose poses :meth:`Plant.ground_truth` reports.
#: The free joint's linear velocity in ``qvel`` (world frame).
_LINEAR = np.arange(3)
#: The IMU's orientation when the controller estimates it (read copies it).
_NO_ORIENTATION = np.full(4, np.nan)
_NO_ORIENTATION.flags.writeable = False


class Status(enum.StrEnum):
    """State of a run as the plant sees it."""

    OK = "ok"
    FELL = "fell"
    DIVERGED = "diverged"


@dataclass(frozen=True)
class FallCriteria:
    """When the robot counts as fallen (chosen thresholds).

    Attributes:
        min_waist_height: Waist (base body) height, m, below which the robot
            has fallen; half-sitting puts it at 0.747 m.
        max_tilt: Angle, rad, between the waist's z axis and the vertical
            beyond which the robot has fallen (0.7 rad = 40 deg).
    """

    min_waist_height: float = 0.45
    max_tilt: float = 0.7


class Plant:
    """MuJoCo simulation of the robot in its scene.

    :meth:`read` and :meth:`ground_truth` describe the snapshot that the last
    :meth:`reset` or :meth:`step` took; between them, change ``data`` through
    the plant's own methods (pushes), not with MuJoCo's functions.

    Args:
        robot: The robot in the scene (its names).
        model: A compiled scene of that robot (see
            :func:`balance_sim.sim.scene.build_model`); built from ``scene`` if None.
        scene: Scene settings used when ``model`` is None.
        fall: Fall thresholds.
        force_average: The force/torque sensors read their mean over the last
            :meth:`step` call's substeps (see the module docstring); False:
            their value at the snapshot.
        sensing: How the sensors read (module doc); None: ideal.
        seed: The seed of the sensors' draws (realistic sensing).

    Attributes:
        robot: The robot's description.
        model: The MuJoCo model (a mass-error fault may change its masses).
        data: The MuJoCo state.
        mass: The robot's mass, kg.
        status: :class:`Status` of the run so far.
        fault: What ended the run ("t=... s: ..."), or None.

    Raises:
        ModelError: The model lacks a joint, site, sensor or keyframe of
            the robot's description.
    """

    def __init__(
        self,
        robot: RobotDescription,
        model: mujoco.MjModel | None = None,
        *,
        scene: SceneConfig | None = None,
        fall: FallCriteria | None = None,
        force_average: bool = True,
        sensing: SensorsConfig | None = None,
        seed: int = 0,
    ):
        self.robot = robot
        self.model = model if model is not None else build_model(robot, scene)
        # Never let MuJoCo reset the state behind our back.
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.data = mujoco.MjData(self.model)
        self.fall = fall or FallCriteria()
        self.force_average = bool(force_average)
        m = self.model
        self._base = mjcf.body_id(m, robot.base_body)
        if m.jnt_type[m.body_jntadr[self._base]] != mujoco.mjtJoint.mjJNT_FREE:
            raise InputError("the base body must carry a free joint", field=robot.base_body)
        self._joints = mjcf.joint_index(m, robot)
        self._key = mjcf.element_id(m, "keyframe", robot.standing_key)
        self._sensors = ForceSensors.of(m, robot)
        imu = robot.imu
        # where the IMU's readings are in sensordata
        self._quat, self._gyro, self._accel = (
            mjcf.sensor_slice(m, n) for n in (imu.quat, imu.gyro, imu.accel)
        )
        self._sites = np.array(
            [mjcf.site_id(m, robot.site(s)) for s in CONTACT_SITES], dtype=np.intp
        )
        self._is_robot_geom = np.zeros(m.ngeom, dtype=bool)
        self._is_robot_geom[mjcf.robot_geoms(m, robot)] = True
        self.mass = mjcf.robot_mass(m, robot)
        self._warnings = self.data.warning.number  # MuJoCo's counters, a live view
        self.sensing = sensing if sensing is not None and not sensing.ideal else None
        self._simulator_orientation = (
            self.sensing is not None and self.sensing.imu.orientation == "simulator"
        )
        self._seed = int(seed)
        self.reset()

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        """Simulation time, s."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics time step, s."""
        return float(self.model.opt.timestep)

    @property
    def joint_targets(self) -> NDArray[np.float64]:
        """The current joint position targets, rad (a copy), the robot's joint order."""
        return np.array(self.data.ctrl[self._joints.actuator])

    def reset(self, qpos: NDArray[np.float64] | None = None) -> None:
        """Reset to the standing keyframe (or to ``qpos``), at rest, with targets = posture.

        Args:
            qpos: Full configuration (base + joints) to start from; the
                standing keyframe if None.
        """
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self._key)
        if qpos is not None:
            qpos = np.asarray(qpos, dtype=np.float64)
            if qpos.shape != (m.nq,) or not np.all(np.isfinite(qpos)):
                raise InputError(f"qpos must be {m.nq} finite numbers", field="qpos")
            d.qpos[:] = qpos
            d.ctrl[self._joints.actuator] = qpos[self._joints.qpos]
        mujoco.mj_forward(m, d)
        self._snapshot()
        self._sensor_mean: NDArray[np.float64] | None = None  # no step yet: the sample
        self.sensor_model = (
            SensorModel(self.sensing, self.robot.joints, self._sensors.names, self._seed)
            if self.sensing is not None
            else None
        )
        self.status = Status.OK
        self.fault: str | None = None

    def _snapshot(self) -> None:
        """Keep the state that the derived quantities in ``data`` belong to."""
        self._qpos = self.data.qpos.copy()
        self._qvel = self.data.qvel.copy()
        self._t = float(self.data.time)
        # with and without the links' weight, computed when first read
        self._wrenches: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._reading: tuple[NDArray[np.float64], ...] | None = None  # the sensors' draw

    def apply(self, targets: NDArray[np.float64]) -> None:
        """Set the joint position targets.

        A target vector with a NaN or an infinity is never sent to MuJoCo: the
        previous targets stay and the run's status becomes ``diverged``.

        Args:
            targets: Joint angles, rad, in the robot's joint order.

        Raises:
            InputError: ``targets`` has the wrong shape (a programming error).
        """
        t = np.asarray(targets, dtype=np.float64)
        joints = self.robot.joints
        if t.shape != (len(joints),):
            raise InputError(
                f"joint targets must have shape ({len(joints)},), got {t.shape}",
                field="targets",
            )
        if not all(map(math.isfinite, t.tolist())):
            bad = ", ".join(joints[i] for i in np.flatnonzero(~np.isfinite(t)))
            self._set_fault(Status.DIVERGED, f"non-finite joint targets for {bad}")
            return
        self.data.ctrl[self._joints.actuator] = t

    def step(self, n: int = 1) -> Status:
        """Advance the physics by ``n`` time steps (none once a fault happened).

        After the ``n`` substeps ``data.warning`` is read: any MuJoCo warning
        (bad acceleration, full contact buffer, ...) ends the run as
        ``diverged``; otherwise the fall criteria are checked.

        Returns:
            The status after stepping.
        """
        if self.status is not Status.OK:
            return self.status
        m, d = self.model, self.data
        self._wrenches = None  # the state moves on
        self._reading = None
        sensordata = d.sensordata  # a view: MuJoCo updates it in place
        total = np.zeros(m.nsensordata) if self.force_average else None
        for k in range(n):
            if k == n - 1:
                self._snapshot()
            mujoco.mj_step(m, d)
            if total is not None:
                total += sensordata  # this substep's sensors (of its start state)
        if any(self._warnings.tolist()):
            self._set_fault(Status.DIVERGED, self._warning_text())
            return self.status
        if total is not None and n > 0:
            self._sensor_mean = total * (1.0 / n)
        self._check_fall()
        return self.status

    def _check_fall(self) -> None:
        z = float(self.data.xpos[self._base, 2])
        cos_tilt = float(self.data.xmat[self._base, 8])
        if not (math.isfinite(z) and math.isfinite(cos_tilt)):
            self._set_fault(Status.DIVERGED, "non-finite base pose")
        elif z < self.fall.min_waist_height:
            self._set_fault(
                Status.FELL, f"waist height {z:.3f} m below {self.fall.min_waist_height} m"
            )
        elif cos_tilt < math.cos(self.fall.max_tilt):
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt))))
            self._set_fault(
                Status.FELL,
                f"waist tilt {tilt:.1f} deg beyond {math.degrees(self.fall.max_tilt):.1f} deg",
            )

    def _set_fault(self, status: Status, reason: str) -> None:
        if self.status is Status.OK:
            self.status = status
            self.fault = f"t={self.data.time:.3f} s: {reason}"

    def _warning_text(self) -> str:
        warnings = self.data.warning
        parts = [
            f"{mujoco.mjtWarning(i).name} (x{warnings[i].number}, info {warnings[i].lastinfo})"
            for i, count in enumerate(warnings.number)
            if count
        ]
        return "MuJoCo warning " + ", ".join(parts)

    def warning_counts(self) -> dict[str, int]:
        """Return MuJoCo's warning counters since the last reset, by name."""
        return {mujoco.mjtWarning(i).name: int(c) for i, c in enumerate(self._warnings)}

    # --------------------------------------------------------------- pushes
    def push(
        self,
        force: Vec3,
        torque: Vec3 | None = None,
        body: str | None = None,
        point: Vec3 | None = None,
    ) -> None:
        """Apply an external wrench on a body until changed or cleared.

        Args:
            force: Force, world frame, N.
            torque: Torque, world frame, N m, about ``point`` (zero if None).
            body: Body that receives it (the base body if None).
            point: Point of application, world frame, m; the body's CoM if
                None (MuJoCo's ``xfrc_applied`` acts at the CoM).
        """
        f = np.asarray(force, dtype=np.float64)
        tau = np.zeros(3) if torque is None else np.asarray(torque, dtype=np.float64)
        if f.shape != (3,) or tau.shape != (3,) or not np.isfinite(np.r_[f, tau]).all():
            raise InputError("push force and torque must be 3 finite numbers each", field="push")
        b = mjcf.body_id(self.model, body if body is not None else self.robot.base_body)
        if point is not None:
            # Moving the force from the point to the CoM adds (point - com) x f.
            tau = tau + np.cross(np.asarray(point, dtype=np.float64) - self.data.xipos[b], f)
        self.data.xfrc_applied[b, :3] = f
        self.data.xfrc_applied[b, 3:] = tau

    def clear_pushes(self) -> None:
        """Remove every external wrench."""
        self.data.xfrc_applied[:] = 0.0

    # -------------------------------------------------------------- reading
    def _world_wrenches(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The force sensors' wrenches at the snapshot, world axes, (2, n, 3): forces, torques.

        With the links' weight removed and with it in, in that order; from
        the tick mean of the force/torque sensors, or their sample at the
        snapshot; computed once per snapshot, for :meth:`read` and
        :meth:`ground_truth` alike.
        """
        if self._wrenches is None:
            values = self._sensor_mean if self._sensor_mean is not None else self.data.sensordata
            self._wrenches = self._sensors.world_wrench_pair(self.data, values)
        return self._wrenches

    def read(self) -> Measurements:
        """Return the sensors' readings at the snapshot (what a controller may see).

        Every call returns fresh arrays (a controller may keep them); with
        realistic sensing every call at one snapshot returns the same draw.
        """
        if self.sensor_model is None:
            sensordata = self.data.sensordata
            quat = sensordata[self._quat].copy()
            gyro, accel = sensordata[self._gyro].copy(), sensordata[self._accel].copy()
            force, torque = self._sensors.in_contact_frames(self.data, self._world_wrenches()[0])
            q = self._qpos[self._joints.qpos]
        else:
            q, quat, gyro, accel, force, torque = self._realistic_reading()
            q, quat, gyro, accel = q.copy(), quat.copy(), gyro.copy(), accel.copy()
            force, torque = force.copy(), torque.copy()
        rows = zip(self._sensors.names, force, torque, strict=True)
        return Measurements(
            t=self._t,
            q=q,
            qdot=self._qvel[self._joints.dof],
            imu=ImuReading(quat, gyro, accel),
            wrenches={name: Wrench(f, tau) for name, f, tau in rows},
        )

    def _realistic_reading(self) -> tuple[NDArray[np.float64], ...]:
        """Return this snapshot's draw: encoders, quaternion, gyro, accelerometer, wrench."""
        model = self.sensor_model
        assert model is not None
        if self._reading is None:
            values = self._sensor_mean if self._sensor_mean is not None else self.data.sensordata
            if self._simulator_orientation:
                quat = self.data.sensordata[self._quat].copy()
            else:
                quat = _NO_ORIENTATION
            gyro, accel = model.imu(values[self._gyro], values[self._accel])
            raw = self._world_wrenches()[1]
            force, torque = model.wrenches(self._sensors.in_contact_frames(self.data, raw))
            q = model.encoders(self._qpos[self._joints.qpos])
            self._reading = (q, quat, gyro, accel, force, torque)
        return self._reading

    def ground_truth(self, with_contacts: bool = True) -> GroundTruth:
        """Return the simulator's truth at the snapshot of :meth:`read` (fresh arrays).

        Args:
            with_contacts: Also list every robot-world contact.
        """
        d, base = self.data, self._base
        return GroundTruth(
            t=self._t,
            base_position=d.xpos.take(base, axis=0),
            base_quat=d.xquat.take(base, axis=0),
            base_linear_velocity=self._qvel.take(_LINEAR),
            com=d.subtree_com.take(base, axis=0),
            site_names=CONTACT_SITES,
            site_positions=d.site_xpos.take(self._sites, axis=0),
            site_matrices=d.site_xmat.take(self._sites, axis=0).reshape(-1, 3, 3),
            sensor_names=self._sensors.names,
            sensor_wrenches=self._world_wrenches()[0].copy(),
            contacts=robot_contacts(self.model, d, self._is_robot_geom) if with_contacts else (),
        )
