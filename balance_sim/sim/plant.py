"""The MuJoCo plant: stepping, sensor readout, faults, ground truth.

The plant is the only place that touches ``mujoco.MjData``. A controller sees
it through :meth:`Plant.read` (what a real HRP-4 would measure) and drives it
through :meth:`Plant.apply` (joint position targets); the metrics and the log
may read :meth:`Plant.ground_truth`.

Force/torque sensors. MuJoCo's ``force``/``torque`` sensors report, in the
sensor site's frame, the force and torque (about the site) that the parent
body exerts on the sensor's body (the foot or the palm). The plant turns them
into the project's convention: the wrench that the environment exerts on the
robot at the contact site (sole centre, palm), in world coordinates, torque
about the contact site, with the weight of the link between sensor and contact
removed (as mc_rtc's force-sensor gravity compensation does). Quasi-statics:
the link's own inertia forces are neglected, as on the real robot.

Force/torque sensors read the mean over the control tick. The servos' targets
change once per tick (zero-order hold on stiff position servos), so the contact
forces ripple at the control rate, phase-locked to it: while the push-wall
force ramps at 20 N/s, the robot's total horizontal contact force per substep
of a tick averages -6.3, +7.7, +3.2, -0.4, -3.5 N (its mean, +0.14 N, is the
body's m a), and an instantaneous sample at one phase reads a steady -6.3 N
that the momentum does not have: the feet seem to lag the palm by 0.3 s. A
real F/T sensor is read through its own low-pass filter; here the plant
averages each sensor's raw force and torque over the tick's substeps (a
boxcar at the physics rate, decimated to the control rate), which removes
that aliasing (measured: the sampled horizontal balance during the ramp is
+0.14 N, as m a). ``force_average=False`` gives the instantaneous sample.

Timing. ``mj_step`` computes every derived quantity (positions of bodies,
sensors, contacts) from the state *before* it integrates, so after a step the
sensor data belong to the previous time. The plant keeps a copy of the state
from before the last substep, so that :meth:`read` and :meth:`ground_truth`
return one consistent snapshot, stamped with its own time.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import InputError
from balance_sim.robot import description, names
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.sim.scene import SceneConfig, build_model

Vec3 = NDArray[np.float64]

#: Contact site of each force sensor.
SENSOR_CONTACT_SITE: dict[str, str] = {
    names.RIGHT_FOOT_SENSOR: names.R_SOLE,
    names.LEFT_FOOT_SENSOR: names.L_SOLE,
    names.RIGHT_HAND_SENSOR: names.R_PALM,
    names.LEFT_HAND_SENSOR: names.L_PALM,
}

#: The contact sites that :meth:`Plant.ground_truth` and :meth:`Plant.truth_arrays` report.
CONTACT_SITES = (names.R_SOLE, names.L_SOLE, names.R_PALM, names.L_PALM)
_CONTACT_SITES = CONTACT_SITES


_new = object.__new__
#: One encoder (angle and velocity) per joint of :data:`balance_sim.robot.names.JOINTS`.
N_JOINTS = len(names.JOINTS)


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
            has fallen; half-sitting puts it at 0.747 m, a deep squat at about
            0.55 m.
        max_tilt: Angle, rad, between the waist's z axis and the vertical
            beyond which the robot has fallen (0.7 rad = 40 deg; the pushing
            scenarios lean by less than 10 deg).
    """

    min_waist_height: float = 0.45
    max_tilt: float = 0.7


@dataclass(frozen=True)
class Contact:
    """One MuJoCo contact between a robot geom and a world geom.

    Attributes:
        robot_geom: Name of the robot's geom (a sole or a palm pad).
        world_geom: Name of the world geom (floor, wall).
        position: Contact point, world frame, m.
        normal: Unit normal into the robot, world frame.
        force: Force that the world exerts on the robot, world frame, N.
        penetration: Depth of penetration, m (positive when penetrating).
    """

    robot_geom: str
    world_geom: str
    position: Vec3
    normal: Vec3
    force: Vec3
    penetration: float


@dataclass(frozen=True)
class GroundTruth:
    """The simulator's truth at time ``t``: for metrics and logs only.

    Attributes:
        t: Simulation time, s.
        base_position: Waist position, world, m.
        base_quat: Waist orientation (w, x, y, z).
        base_linear_velocity: Waist linear velocity, world, m/s.
        com: Centre of mass of the robot, world, m.
        sites: Position of each contact site (sole, palm), world, m.
        site_rotations: Rotation matrix (site to world) of each contact site.
        contacts: Every robot-world contact.
    """

    t: float
    base_position: Vec3
    base_quat: NDArray[np.float64]
    base_linear_velocity: Vec3
    com: Vec3
    sites: dict[str, Vec3] = field(default_factory=dict)
    site_rotations: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    contacts: tuple[Contact, ...] = ()

    def contact_force(self, robot_geom: str) -> Vec3:
        """Return the total force, N, world, that the world exerts on one robot geom."""
        total = np.zeros(3)
        for c in self.contacts:
            if c.robot_geom == robot_geom:
                total += c.force
        return total


@dataclass
class _Sensor:
    """Preprocessed addresses of one force/torque sensor."""

    name: str
    force: slice
    torque: slice
    sensor_site: int
    contact_site: int
    link: int
    link_mass: float


#: Column permutations of a row-wise cross product: (a x b)_j = a_P1 b_P2 - a_P2 b_P1,
#: the same products and difference as ``np.cross`` component by component.
_P1 = np.array([1, 2, 0], dtype=np.intp)
_P2 = np.array([2, 0, 1], dtype=np.intp)


class Plant:
    """MuJoCo simulation of the robot in its scene.

    The plant keeps views of ``data``'s arrays for its per-tick reads: change
    ``data``'s contents freely (MuJoCo functions, pushes), never replace
    ``data`` itself.

    Args:
        model: A compiled scene (see :func:`balance_sim.sim.scene.build_model`);
            built from ``scene`` if None.
        scene: Scene settings used when ``model`` is None.
        fall: Fall thresholds.
        force_average: The force/torque sensors read their mean over the
            last :meth:`step` call's substeps (see the module docstring);
            False: their value at the snapshot.

    Raises:
        ModelError: The model lacks a joint, site, sensor or keyframe of
            :mod:`balance_sim.robot.names`.
    """

    def __init__(
        self,
        model: mujoco.MjModel | None = None,
        *,
        scene: SceneConfig | None = None,
        fall: FallCriteria | None = None,
        force_average: bool = True,
    ):
        self.model = model if model is not None else build_model(scene)
        self.force_average = bool(force_average)
        # Never let MuJoCo reset the state behind our back.
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.data = mujoco.MjData(self.model)
        self.fall = fall or FallCriteria()
        m = self.model
        self._base = description.body_id(m, names.BASE_BODY)
        if m.jnt_type[m.body_jntadr[self._base]] != mujoco.mjtJoint.mjJNT_FREE:
            raise InputError("the base body must carry a free joint", field=names.BASE_BODY)
        self._joints = description.joint_index(m)
        self._key = description.element_id(m, "keyframe", names.HALF_SITTING_KEY)
        self._gravity = np.array(m.opt.gravity, dtype=np.float64)
        self._sensors = [self._sensor(n) for n in names.FORCE_SENSORS]
        # The same, as arrays, for a vectorised read().
        self._s_names = tuple(s.name for s in self._sensors)
        self._s_site = np.array([s.sensor_site for s in self._sensors], dtype=np.intp)
        self._c_site = np.array([s.contact_site for s in self._sensors], dtype=np.intp)
        self._s_link = np.array([s.link for s in self._sensors], dtype=np.intp)
        self._s_force = np.array([np.arange(s.force.start, s.force.stop) for s in self._sensors])
        self._s_torque = np.array([np.arange(s.torque.start, s.torque.stop) for s in self._sensors])
        self._s_weight = np.array([s.link_mass * self._gravity for s in self._sensors])
        # read() works on the four sensors at once, force and torque stacked
        # (rows [:n] forces, [n:] torques): one gather of the rotations (sensor
        # site twice, then contact site twice) and one matrix-vector product
        # per frame change. Both levers' moments come from one cross product,
        # rows [:n] the sensor site's lever and force, rows [n:] the link CoM's
        # lever and weight (a constant, set here once); its operands are
        # gathered with their columns already permuted (see _P1, _P2): the levers
        # as [P1 | P2], the forces as [P2 | P1].
        ns = len(self._sensors)
        self._rot_sites = np.concatenate([self._s_site, self._s_site, self._c_site, self._c_site])
        self._ft_idx = np.concatenate([self._s_force, self._s_torque])[..., None]
        self._ft = np.empty(self._ft_idx.shape)
        # the span of sensordata that holds the four sensors' forces and
        # torques: summed over a tick's substeps when force_average is on
        lo, hi = int(self._ft_idx.min()), int(self._ft_idx.max()) + 1
        self._ft_span = slice(lo, hi)
        self._ft_sum = np.zeros(hi - lo)
        self._ft_mean = np.zeros(m.nsensordata)  # sensordata with the means in the span
        self._ft_mean_valid = False
        self._parent_out = np.empty(self._ft_idx.shape)
        self._parent = self._parent_out[..., 0]
        lever_cols, force_cols = np.r_[_P1, _P2], np.r_[_P2, _P1]
        self._force_cols = force_cols
        c_site2 = np.concatenate([self._c_site, self._c_site])
        site_lever_idx = self._s_site[:, None] * 3 + lever_cols
        contact_lever_idx = c_site2[:, None] * 3 + lever_cols
        # one buffer for the gathered points: rows [:2n] the contact sites (the
        # levers' origin), [2n:3n] the sensor sites, [3n:] the links' CoMs; the
        # first two gathered from site_xpos in one take
        self._site_points_idx = np.concatenate([contact_lever_idx, site_lever_idx])
        self._com_lever_idx = self._s_link[:, None] * 3 + lever_cols
        gathered = np.empty((4 * ns, 6))
        self._gathered_sites, self._gathered_com = gathered[: 3 * ns], gathered[3 * ns :]
        self._contact_points, self._points = gathered[: 2 * ns], gathered[2 * ns :]
        self._lever = np.empty((2 * ns, 6))
        self._arm = np.empty((2 * ns, 6))
        self._arm_force = self._arm[:ns]
        self._arm[ns:] = self._s_weight[:, force_cols]
        self._parent_force = self._parent[:ns]
        # the cross products' two halves, as views of one product buffer
        self._product = np.empty((2 * ns, 6))
        self._prod_halves = (self._product[:, :3], self._product[:, 3:])
        # rows [:n] the links' weights, [n:2n] the sensor sites' moments, [2n:]
        # the links' CoMs' moments: what the wrenches subtract from minus the
        # parent's is its rows [:2n] ([weight; moment of the force])
        subtracted = np.empty((3 * ns, 3))
        subtracted[:ns] = self._s_weight
        self._moments = subtracted[ns:]
        self._minus, self._moment_com = subtracted[: 2 * ns], subtracted[2 * ns :]
        # the gathered rotations (rows: sensor site x2, contact site x2, flat)
        # and their views: site to world for the parent's wrench, world to
        # contact site (transposed) for the local one
        self._rot = np.empty((4 * ns, 9))
        self._rot_parent = self._rot[: 2 * ns].reshape(-1, 3, 3)
        self._rot_local = self._rot[2 * ns :].reshape(-1, 3, 3).transpose(0, 2, 1)
        # Live views of MjData's arrays (MuJoCo never moves them), so that the
        # per-tick reads do not rebuild them attribute by attribute.
        d = self.data
        self._sd = d.sensordata
        self._sd_ft = d.sensordata[self._ft_span]  # views: MuJoCo never moves them
        self._ft_mean_span = self._ft_mean[self._ft_span]
        self._site_xpos = d.site_xpos
        self._site_xmat = d.site_xmat
        self._subtree_com = d.subtree_com
        self._site_xpos_flat = d.site_xpos.reshape(-1)  # views (C-ordered arrays)
        self._subtree_com_flat = d.subtree_com.reshape(-1)
        self._xpos = d.xpos
        self._xmat = d.xmat
        self._xquat = d.xquat
        self._ctrl = d.ctrl
        self._qpos, self._qvel = d.qpos, d.qvel
        self._targets_shape = (len(names.JOINTS),)
        # the joints' actuators as a view of ctrl when they come first, in order
        self._ctrl_joints = d.ctrl[: len(names.JOINTS)] if self._joints.contiguous else None
        self._contact_sites = {s: description.site_id(m, s) for s in _CONTACT_SITES}
        self._gyro = description.sensor_slice(m, names.IMU_GYRO)
        self._accel = description.sensor_slice(m, names.IMU_ACCEL)
        self._quat = description.sensor_slice(m, names.IMU_QUAT)
        # The IMU's three readings in one gather: orientation, gyro, accelerometer.
        self._imu_idx = np.r_[self._quat, self._gyro, self._accel].astype(np.intp)
        n_quat, n_gyro = self._quat.stop - self._quat.start, self._gyro.stop - self._gyro.start
        self._imu_split: tuple[slice, slice, slice] = (
            slice(0, n_quat),
            slice(n_quat, n_quat + n_gyro),
            slice(n_quat + n_gyro, len(self._imu_idx)),
        )
        self._cs_names = tuple(self._contact_sites)
        self._cs_idx = np.array(list(self._contact_sites.values()), dtype=np.intp)
        self._cs_zz = self._cs_idx * 9 + 8  # flat index of each site's xmat[2, 2]
        self._site_xmat_flat = d.site_xmat.reshape(-1)  # a view (C-ordered)
        self._robot_geom = np.zeros(m.ngeom, dtype=bool)
        self._robot_geom[description.robot_geoms(m)] = True
        self.mass = description.robot_mass(m)
        # State snapshot that matches the derived quantities in data (see module doc).
        # (one buffer, qpos then qvel: read() gathers the joints' angles and
        # velocities in one take)
        self._state_meas = np.zeros(m.nq + m.nv)
        self._qpos_meas = self._state_meas[: m.nq]
        self._qvel_meas = self._state_meas[m.nq :]
        self._joint_state_idx = np.concatenate(
            [self._joints.qpos, m.nq + np.asarray(self._joints.dof)]
        ).astype(np.intp)
        self._t_meas = 0.0
        self._warnings = self.data.warning.number  # a live view, read every substep
        # The same counters as a memoryview: any() over it costs a seventh of
        # ndarray.any() (five times per tick).
        self._warning_view = memoryview(self._warnings)
        self.status = Status.OK
        self.fault: str | None = None
        # read()'s operands in one tuple: one attribute lookup and a compact
        # unpacking instead of some 35 lookups in this instance's large
        # __dict__ (the loop calls read() with its caches cold: fewer places
        # touched is what makes it cheaper there)
        self._read_args = (
            self._sd,
            self._ft_mean,
            self._imu_idx,
            self._imu_split,
            self._site_xmat,
            self._rot_sites,
            self._rot,
            self._ft_idx,
            self._ft,
            self._rot_parent,
            self._parent_out,
            self._parent,
            self._site_xpos_flat,
            self._site_points_idx,
            self._gathered_sites,
            self._subtree_com_flat,
            self._com_lever_idx,
            self._gathered_com,
            self._points,
            self._contact_points,
            self._lever,
            self._parent_force,
            self._force_cols,
            self._arm_force,
            self._arm,
            self._product,
            self._prod_halves,
            self._moments,
            self._minus,
            self._moment_com,
            self._rot_local,
            self._s_names,
            self._state_meas,
            self._joint_state_idx,
        )
        self.reset()

    def _sensor(self, name: str) -> _Sensor:
        m = self.model
        force = description.sensor_slice(m, f"{name}_force")
        torque = description.sensor_slice(m, f"{name}_torque")
        sid = int(m.sensor_objid[description.element_id(m, "sensor", f"{name}_force")])
        link = int(m.site_bodyid[sid])
        return _Sensor(
            name=name,
            force=force,
            torque=torque,
            sensor_site=sid,
            contact_site=description.site_id(m, SENSOR_CONTACT_SITE[name]),
            link=link,
            link_mass=float(m.body_subtreemass[link]),
        )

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
        """The current joint position targets, rad (a copy), JOINTS order."""
        return np.array(self.data.ctrl[self._joints.actuator])

    def reset(self, qpos: NDArray[np.float64] | None = None) -> None:
        """Reset to half-sitting (or to ``qpos``), at rest, with targets = posture.

        Args:
            qpos: Full configuration (base + joints) to start from; the
                half-sitting keyframe if None.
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
        self._qpos_meas[:] = d.qpos
        self._qvel_meas[:] = d.qvel
        self._t_meas = float(d.time)
        self._ft_mean_valid = False  # no substep yet: read() gives the sample
        self.status = Status.OK
        self.fault = None

    def apply(self, targets: NDArray[np.float64]) -> None:
        """Set the joint position targets.

        A target vector with a NaN or an infinity is never sent to MuJoCo: the
        previous targets stay and the run's status becomes ``diverged``.

        Args:
            targets: Joint angles, rad, in JOINTS order (30 values).

        Raises:
            InputError: ``targets`` has the wrong shape (a programming error).
        """
        t = np.asarray(targets, dtype=np.float64)
        if t.shape != self._targets_shape:
            raise InputError(
                f"joint targets must have shape ({len(names.JOINTS)},), got {t.shape}",
                field="targets",
            )
        # the sum is finite exactly when every target is (or it overflowed,
        # past 1e307 rad: then the exact test decides); summed as floats: with
        # the loop's caches cold, tolist and sum cost less than BLAS's dot
        if not math.isfinite(sum(t.tolist())) and not np.all(np.isfinite(t)):
            bad = [names.JOINTS[i] for i in np.flatnonzero(~np.isfinite(t))]
            self._set_fault(Status.DIVERGED, "non-finite joint targets for " + ", ".join(bad))
            return
        ctrl = self._ctrl_joints
        if ctrl is not None:
            ctrl[...] = t
        else:
            self._ctrl[self._joints.actuator] = t

    def step(self, n: int = 1) -> Status:
        """Advance the physics by ``n`` time steps (none once a fault happened).

        After every substep ``data.warning`` is read: any MuJoCo warning
        (bad acceleration, full contact buffer, ...) ends the run as
        ``diverged``. After the ``n`` substeps the fall criteria are checked.

        Returns:
            The status after stepping.
        """
        if self.status is not Status.OK:
            return self.status
        m, d = self.model, self.data
        mj_step, warnings = mujoco.mj_step, self._warning_view
        average = self.force_average and n > 0
        if average:
            acc, sd_ft = self._ft_sum, self._sd_ft
            acc.fill(0.0)
        for k in range(n):
            if k == n - 1:
                self._qpos_meas[:] = self._qpos
                self._qvel_meas[:] = self._qvel
                self._t_meas = d.time
            mj_step(m, d)
            if average:
                acc += sd_ft  # this substep's sensors (of its start state)
            if any(warnings):
                self._set_fault(Status.DIVERGED, self._warning_text())
                return self.status
        if average:
            mean = self._ft_mean
            mean[:] = self._sd
            np.multiply(acc, 1.0 / n, out=self._ft_mean_span)
            self._ft_mean_valid = True
        z = self._xpos[self._base, 2]
        cos_tilt = self._xmat[self._base, 8]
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
        return self.status

    def _set_fault(self, status: Status, reason: str) -> None:
        if self.status is Status.OK:
            self.status = status
            self.fault = f"t={self.data.time:.3f} s: {reason}"

    def _warning_text(self) -> str:
        parts = []
        for i, count in enumerate(self._warnings):
            if count:
                w = self.data.warning[i]
                parts.append(f"{mujoco.mjtWarning(i).name} (x{count}, info {w.lastinfo})")
        return "MuJoCo warning " + ", ".join(parts)

    def warning_counts(self) -> dict[str, int]:
        """Return MuJoCo's warning counters since the last reset, by name."""
        return {mujoco.mjtWarning(i).name: int(c) for i, c in enumerate(self._warnings)}

    # --------------------------------------------------------------- pushes
    def push(
        self,
        force: Vec3,
        torque: Vec3 | None = None,
        body: str = names.BASE_BODY,
        point: Vec3 | None = None,
    ) -> None:
        """Apply an external wrench on a body until changed or cleared.

        Args:
            force: Force, world frame, N.
            torque: Torque, world frame, N m, about ``point`` (zero if None).
            body: Body that receives it.
            point: Point of application, world frame, m; the body's CoM if
                None (MuJoCo's ``xfrc_applied`` acts at the CoM).
        """
        f = np.asarray(force, dtype=np.float64)
        tau = np.zeros(3) if torque is None else np.asarray(torque, dtype=np.float64)
        if (
            f.shape != (3,)
            or tau.shape != (3,)
            or not (np.all(np.isfinite(f)) and np.all(np.isfinite(tau)))
        ):
            raise InputError("push force and torque must be 3 finite numbers each", field="push")
        b = description.body_id(self.model, body)
        if point is not None:
            # Moving the force from the point to the CoM adds (point - com) x f.
            tau = tau + np.cross(np.asarray(point, dtype=np.float64) - self.data.xipos[b], f)
        self.data.xfrc_applied[b, :3] = f
        self.data.xfrc_applied[b, 3:] = tau

    def clear_pushes(self) -> None:
        """Remove every external wrench."""
        self.data.xfrc_applied[:] = 0.0

    # -------------------------------------------------------------- reading
    def read(self) -> Measurements:
        """Return the sensors' readings (what a controller may see).

        Every call returns fresh arrays (a controller may keep them): the
        wrenches are rows of one array, the IMU's readings slices of one array.
        """
        return self.read_rows()[0]

    def read_rows(self) -> tuple[Measurements, NDArray[np.float64]]:
        """Return :meth:`read`'s readings and the array their world wrenches view.

        For a loop that records the wrenches: one ``tolist()`` of the array
        gives every force and torque as floats.

        Returns:
            (The readings, whose wrenches are in their sites' frames; the
            same wrenches in world axes (the simulator's rotations: ground
            truth, for the metrics and the log), shape (2n, 3): rows [:n] the
            forces, [n:] the torques, of the n sensors in
            :data:`balance_sim.robot.names.FORCE_SENSORS` order.)
        """
        (
            sd,
            ft_mean,
            imu_idx,
            (quat, gyro, accel),
            site_xmat,
            rot_sites,
            rot,
            ft_idx,
            ft,
            rot_parent,
            parent_out,
            parent,
            site_xpos_flat,
            site_points_idx,
            gathered_sites,
            subtree_com_flat,
            com_lever_idx,
            gathered_com,
            points,
            contact_points,
            lever,
            parent_force,
            force_cols,
            arm_force,
            arm,
            product,
            prod_halves,
            moments,
            minus,
            moment_com,
            rot_local,
            s_names,
            state_meas,
            joint_state_idx,
        ) = self._read_args
        imu_data = sd.take(imu_idx)
        if self._ft_mean_valid:
            sd = ft_mean  # the force/torque sensors' means over the tick
        imu = ImuReading(imu_data[quat], imu_data[gyro], imu_data[accel])
        # All four sensors at once (see the module docstring for the equations),
        # every intermediate in a buffer of its own (views set up once): the
        # same operations on the same layouts as fresh arrays, fewer calls.
        ns = len(s_names)
        site_xmat.take(rot_sites, axis=0, out=rot, mode="clip")
        sd.take(ft_idx, out=ft, mode="clip")
        np.matmul(rot_parent, ft, out=parent_out)
        # parent: [force; torque] the parent exerts, world; levers from the
        # contact site, of the sensor site and of the link's CoM, and the arm
        # they act on: the cross product's permuted columns
        site_xpos_flat.take(site_points_idx, out=gathered_sites, mode="clip")
        subtree_com_flat.take(com_lever_idx, out=gathered_com, mode="clip")
        np.subtract(points, contact_points, out=lever)
        parent_force.take(force_cols, axis=1, out=arm_force, mode="clip")
        np.multiply(lever, arm, out=product)
        # force: -f_parent - weight; torque: -t_parent - lever x f_parent - lever x weight
        np.subtract(*prod_halves, out=moments)
        env = np.negative(parent)
        np.subtract(env, minus, out=env)
        t_env = env[ns:]
        np.subtract(t_env, moment_com, out=t_env)
        local = np.matmul(rot_local, env[..., None])[..., 0]
        wrenches = {name: Wrench(local[i], local[ns + i]) for i, name in enumerate(s_names)}
        joint_state = state_meas.take(joint_state_idx)  # [q; qdot]
        q, qdot = joint_state[:N_JOINTS], joint_state[N_JOINTS:]
        return Measurements(self._t_meas, q, qdot, imu, wrenches), env

    def truth_arrays(self) -> tuple[Vec3, NDArray[np.float64], NDArray[np.float64]]:
        """Return the parts of :meth:`ground_truth` that a loop records, as bare arrays.

        The same values as ``ground_truth().com``, ``.sites`` and
        ``.site_rotations`` (fresh copies), without building the dictionaries.

        Returns:
            (CoM, world, m (3,); the positions of :data:`CONTACT_SITES`,
            world, m (4, 3); their rotation matrices, site to world (4, 3, 3)).
        """
        return (
            self._subtree_com[self._base].copy(),
            self._site_xpos.take(self._cs_idx, axis=0),
            self._site_xmat.take(self._cs_idx, axis=0).reshape(-1, 3, 3),
        )

    def loop_truth(self) -> tuple[Vec3, NDArray[np.float64], list[float]]:
        """Return what a loop records of the truth, in three calls instead of five.

        The same values as :meth:`truth_arrays`, the rotations reduced to what
        a sole's tilt needs.

        Returns:
            (CoM, world, m (3,), a fresh copy; the positions of
            :data:`CONTACT_SITES`, world, m (4, 3), fresh; the z component of
            each one's z axis, its rotation's [2, 2], as floats.)
        """
        return (
            self._subtree_com[self._base].copy(),
            self._site_xpos.take(self._cs_idx, axis=0),
            self._site_xmat_flat.take(self._cs_zz).tolist(),
        )

    def ground_truth(self, with_contacts: bool = True) -> GroundTruth:
        """Return the simulator's truth, consistent with :meth:`read`'s snapshot.

        Args:
            with_contacts: Also list the contacts (about 40 us more per call).
        """
        contacts = self._contacts() if with_contacts else ()
        # one gather per array; each site's entry is a row of it (fresh copies)
        sites = self._site_xpos.take(self._cs_idx, axis=0)
        rotations = self._site_xmat.take(self._cs_idx, axis=0).reshape(-1, 3, 3)
        base = self._base
        # GroundTruth(...) without the frozen dataclass's __init__ (see
        # balance_sim.sim.measurements.make_wrench): the same instance
        truth = _new(GroundTruth)
        truth.__dict__.update(
            t=self._t_meas,
            base_position=self._xpos[base].copy(),
            base_quat=self._xquat[base].copy(),
            base_linear_velocity=self._qvel_meas[0:3].copy(),
            com=self._subtree_com[base].copy(),
            sites=dict(zip(self._cs_names, sites, strict=False)),
            site_rotations=dict(zip(self._cs_names, rotations, strict=False)),
            contacts=contacts,
        )
        return truth

    def _contacts(self) -> tuple[Contact, ...]:
        """Return every robot-world contact of the snapshot."""
        m, d = self.model, self.data
        contacts = []
        f6 = np.zeros(6)
        for i in range(d.ncon):
            con = d.contact[i]
            g1, g2 = int(con.geom1), int(con.geom2)
            r1, r2 = self._robot_geom[g1], self._robot_geom[g2]
            if r1 == r2:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            frame = con.frame.reshape(3, 3)  # rows: normal, tangent 1, tangent 2
            force_on_g2 = frame.T @ f6[:3]
            normal_to_g2 = frame[0].copy()
            robot, world = (g2, g1) if r2 else (g1, g2)
            sign = 1.0 if r2 else -1.0
            contacts.append(
                Contact(
                    robot_geom=mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, robot) or str(robot),
                    world_geom=mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, world) or str(world),
                    position=np.array(con.pos),
                    normal=sign * normal_to_g2,
                    force=sign * force_on_g2,
                    penetration=float(-con.dist),
                )
            )
        return tuple(contacts)
