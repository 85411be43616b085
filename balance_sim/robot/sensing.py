"""The controller's first step: the base orientation estimated, the F/T link weight removed.

The plant reports (:class:`~balance_sim.robot.measurements.Measurements`)
the force/torque sensors' readings moved to their contact sites (a rigid
transform: sensor and contact site are on one body) with the weight of the
link between sensor and contact still in them. :class:`SensorProcessing`
turns that into what the rest of the controller reads, as a robot's own
estimator would:

1. the IMU's orientation: the attitude filter's estimate
   (:class:`~balance_sim.robot.attitude.AttitudeFilter`) from the gyro and
   the accelerometer, the IMU's own acceleration (from the stance soles'
   kinematics, :mod:`balance_sim.robot.stance_acceleration`) taken out of
   the latter; or the reading's own (``imu.orientation = "simulator"``).
   While both soles are loaded the base turns at minus their rate (from the
   encoders), so the gyro's bias is learnt against it (a first-order filter
   of ``g - B^T w_kin``, time constant ``imu.bias_time``) and taken out of
   the gyro before the filter, and the soles' normal corrects the tilt
   (``imu.tilt_reference = "stance"``). A reading bit-identical to the
   sensor's previous one gets its previous output (step 2 would turn a
   frozen sensor into a live-looking one as the estimate moves);
2. each contact frame's orientation ``R_c = R B^T R_bc(q)`` (``R`` the IMU's
   estimate, ``B`` base from IMU, ``R_bc`` the contact frame in the base from
   the encoders), the gravity ``g_c = R_c^T g`` in its axes, and the link's
   weight removed: ``f = f_r - m_l g_c``, ``t = t_r - l_c x (m_l g_c)``, with
   ``m_l`` the link's mass and ``l_c`` its centre of mass in the contact
   frame (constants of the model).

With ``kind = "ideal"`` the plant already compensated the weight with the
true orientation and the measurements pass unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import ModelError
from balance_sim.robot import mjcf
from balance_sim.robot.attitude import GRAVITY, AttitudeFilter, cross
from balance_sim.robot.description import CONTACT_SITES, SOLES, RobotDescription
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.observer_kernel import quat_to_rot9, rot9_to_quat
from balance_sim.robot.pinocchio_model import RobotModel, imu_in_base
from balance_sim.robot.sensor_config import SensorsConfig
from balance_sim.robot.soles import DEFAULT_CONTACT_THRESHOLD_N
from balance_sim.robot.stance_acceleration import StanceAcceleration

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LinkLoads:
    """The links between the force/torque sensors and their contacts.

    Attributes:
        sites: The contact sites, in the arrays' order.
        mass: Each link's mass (its subtree), kg, (n,).
        com: Its centre of mass in its contact site's frame, m, (n, 3).
        gravity: The world's gravity, m/s^2, (3,).
    """

    sites: tuple[str, ...]
    mass: Array
    com: Array
    gravity: Array

    @classmethod
    def of(cls, model: mujoco.MjModel, robot: RobotDescription) -> LinkLoads:
        """Read them from a model of the robot (at its standing keyframe).

        Raises:
            ModelError: a sensor's site and its contact site are on different bodies.
        """
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(
            model, data, mjcf.element_id(model, "keyframe", robot.standing_key)
        )
        mujoco.mj_forward(model, data)
        mass, com = [], []
        for site in CONTACT_SITES:
            name = f"{robot.force_sensors[site]}_force"
            sensor_site = int(model.sensor_objid[mjcf.element_id(model, "sensor", name)])
            contact = mjcf.site_id(model, robot.site(site))
            body = int(model.site_bodyid[sensor_site])
            if int(model.site_bodyid[contact]) != body:
                raise ModelError(
                    "contact site on the force sensor's body", robot.site(site), [name]
                )
            r_c = data.site_xmat[contact].reshape(3, 3)
            mass.append(float(model.body_subtreemass[body]))
            com.append(r_c.T @ (data.subtree_com[body] - data.site_xpos[contact]))
        return cls(CONTACT_SITES, np.array(mass), np.array(com), np.array(model.opt.gravity))

    def compensate(
        self, wrenches: Array, contact_rotations: Array, rows: list[int] | None = None
    ) -> Array:
        """Return the wrenches (2, n, 3), contact frames, without their links' weight.

        Args:
            wrenches: The readings, (2, n, 3): forces, torques about the sites.
            contact_rotations: Each contact frame's orientation, world from
                contact, (n, 3, 3).
            rows: The sensors the n readings are of (indices in ``sites``);
                all of them, in order, if None.
        """
        mass, com = (self.mass, self.com) if rows is None else (self.mass[rows], self.com[rows])
        weight = mass[:, None] * np.matmul(self.gravity, contact_rotations)  # R_c^T g, rows
        out = np.array(wrenches, dtype=float)
        out[0] -= weight
        out[1] -= cross(com, weight)
        return out


class SensorProcessing:
    """The module doc's two steps, each tick before the observer.

    Args:
        config: The sensors' settings.
        model: The controller's robot model (kinematics from the encoders).
        loads: The links between sensors and contacts.

    Attributes:
        attitude: The attitude filter (used when the orientation is estimated).
    """

    def __init__(self, config: SensorsConfig, model: RobotModel, loads: LinkLoads):
        self.config = config
        self.model = model
        self.loads = loads
        self._imu_in_base = imu_in_base(model)
        self.attitude = AttitudeFilter(config.imu.filter_time, self._imu_in_base)
        self.stance = StanceAcceleration(model, DEFAULT_CONTACT_THRESHOLD_N)
        #: The gyro's bias learnt against the stance soles' rate, IMU axes, rad/s.
        self.gyro_bias = np.zeros(3)
        self._t = 0.0
        self._last: dict[str, tuple[Array, Array]] = {}  # each sensor's raw and processed

    @classmethod
    def of(
        cls,
        config: SensorsConfig,
        model: RobotModel,
        mj_model: mujoco.MjModel,
        robot: RobotDescription,
    ) -> SensorProcessing:
        """Build it for a robot (``mj_model``: the robot's MuJoCo model, for the links)."""
        return cls(config, model, LinkLoads.of(mj_model, robot))

    def reset(self, measurements: Measurements) -> Measurements:
        """Start the attitude filter with the robot standing; return the processed reading.

        The soles stand flat on the level floor (as the observer's reset
        assumes): the up direction in the base's axes is their mean normal
        ``(R_bs_r + R_bs_l) e_z``, from the encoders.
        """
        return self._process(measurements, reset=True)

    def process(self, measurements: Measurements) -> Measurements:
        """Return this tick's reading with the estimated orientation and compensated wrenches."""
        return self._process(measurements, reset=False)

    def _process(self, m: Measurements, *, reset: bool) -> Measurements:
        if self.config.ideal:
            return m
        sites = [s for s in self.loads.sites if s in m.wrenches]
        soles = [s for s in SOLES if s in m.wrenches]
        kin = self.model.base_frame_kinematics(m.q, m.qdot, sites, soles)  # soles first
        imu = m.imu
        if self.config.estimated_orientation:
            forces = np.array([m.wrenches[s].force[2] for s in soles])
            if reset:
                self._last = {}
                self.gyro_bias = np.zeros(3)
                self.stance.reset(kin, forces)
                self.attitude.reset(kin.placements[: len(soles), :3, 2].sum(axis=0))
            else:
                dt = max(float(m.t) - self._t, 0.0)
                moving = self._imu_in_base.T @ self.stance.update(kin, forces, dt)
                up = np.asarray(imu.accelerometer) - moving
                gyro = np.asarray(imu.gyro, dtype=float)
                double = len(soles) == 2 and bool(np.all(forces > DEFAULT_CONTACT_THRESHOLD_N))
                if double:  # the base turns at minus the soles' rate: the gyro's bias
                    rate = self._imu_in_base.T @ (-kin.motions[:, 3:].mean(axis=0))
                    gap = gyro - rate
                    if np.isfinite(gap).all():
                        self.gyro_bias += min(1.0, dt / self.config.imu.bias_time) * (
                            gap - self.gyro_bias
                        )
                if double and self.config.imu.tilt_reference == "stance":
                    # both soles flat on the level floor: their normal is the up direction
                    normals = kin.placements[: len(soles), :3, 2].sum(axis=0)
                    up = GRAVITY * (self._imu_in_base.T @ normals) / np.linalg.norm(normals)
                self.attitude.update(gyro - self.gyro_bias, up, dt)
            rot = self.attitude.rotation
            r = rot.ravel().tolist()
            quat = rot9_to_quat((r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]))
            imu = ImuReading(np.array(list(quat)), imu.gyro, imu.accelerometer)
        else:
            q = imu.orientation
            rot = np.array(quat_to_rot9(q[0], q[1], q[2], q[3])).reshape(3, 3)
        self._t = float(m.t)
        every = len(sites) == len(self.loads.sites)
        rows = None if every else [self.loads.sites.index(s) for s in sites]
        contact_rot = np.matmul(rot @ self._imu_in_base.T, kin.placements[:, :3, :3])
        raw = np.array([[m.wrenches[s].force, m.wrenches[s].torque] for s in sites])
        w = self.loads.compensate(raw.transpose(1, 0, 2), contact_rot, rows)
        # a reading bit-identical to the sensor's previous one keeps its previous
        # output: a frozen sensor stays frozen for the monitor's stuck checks
        for i, s in enumerate(sites):
            previous = self._last.get(s)
            if previous is not None and np.array_equal(previous[0], raw[i]):
                w[:, i] = previous[1]
            self._last[s] = (raw[i], w[:, i].copy())
        wrenches = {s: Wrench(w[0, i], w[1, i]) for i, s in enumerate(sites)}
        return replace(m, imu=imu, wrenches=wrenches)
