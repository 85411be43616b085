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
   A sole stands *flat* while it is loaded and its centre of pressure
   (``(-t_y, t_x) / f_z``, its reading with the link's weight removed with
   the previous estimate) is at least :data:`FLAT_COP_MARGIN_M` inside its
   rectangle. While a sole is flat the base turns at minus its rate (from
   the encoders), so the gyro's bias is learnt against it (a first-order
   filter of ``g - B^T w_kin``, time constant ``imu.bias_time``; ``w_kin``
   the sole's mean rate over the tick, ``vee(R_k R_(k-1)^T - R_(k-1) R_k^T)
   / (2 dt)`` of its orientations in the base at the two ticks, as the gyro
   reads its tick mean: joint rates sampled once a tick alias the body's
   vibrations into a mean rate that the joints' angles do not follow, which
   would be learnt as bias, ``tests/robot/test_sensing.py``) and taken
   out of the gyro before the filter, and its normal corrects the tilt
   (``imu.tilt_reference = "stance"``: the flat soles' mean normal is the
   up direction). A sole on an edge has its CoP on that edge and turns
   with the body: its normal and its rate say nothing about the world, its
   CoP is the point that does not move, and the gyro gives the base's rate;
   with no sole flat the accelerometer and the gyro alone carry the
   estimate. (The fixed-CoM baseline pivots on its heels from 38 N: with
   its loaded soles taken as level there, the estimate followed the tilting
   soles, its error grew with the foot tilt to 26 deg and the robot fell;
   ``tests/robot/test_sensing.py`` pivots a body 3 deg on its heels.)
   A reading bit-identical to the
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

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import ModelError
from balance_sim.robot import mjcf, sensing_kernel
from balance_sim.robot.attitude import GRAVITY, AttitudeFilter
from balance_sim.robot.description import CONTACT_SITES, SOLES, RobotDescription
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.observer_kernel import quat_to_rot9, rot9_to_quat
from balance_sim.robot.pinocchio_model import BaseFrameKinematics, RobotModel, imu_in_base
from balance_sim.robot.sensor_config import SensorsConfig
from balance_sim.robot.soles import DEFAULT_CONTACT_THRESHOLD_N
from balance_sim.robot.stance_acceleration import StanceAcceleration

Array = NDArray[np.float64]

#: How far inside its rectangle a sole's centre of pressure must be for the
#: sole to count as flat on the floor, m: the metrics' flat-footed margin
#: (:data:`balance_sim.metrics.push.COP_MARGIN_M`, a few times the CoP's
#: ripple in a flat-footed hold), about ten times the CoP's noise from the
#: foot sensors' default torque noise (0.05 N m / 190 N = 0.3 mm).
FLAT_COP_MARGIN_M = 0.003

#: Two soles' edges are one line when the points of either edge, within a
#: sole's length along it, are this close to the other's line, m: well under
#: a sole's 0.24 m length and above the stance's placement errors (the feet
#: side by side from the standing keyframe and the stance IK).
EDGE_LINE_M = 0.01

_IDENTITY = np.eye(3)
_NO_TURNS = np.zeros((0, 3, 3))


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
        self,
        wrenches: Array,
        frames: Array,
        rows: Sequence[int] | NDArray[np.int64] | None = None,
        world_from: Array | None = None,
    ) -> Array:
        """Return the wrenches (2, n, 3), contact frames, without their links' weight.

        Args:
            wrenches: The readings, (2, n, 3): forces, torques about the sites.
            frames: Each contact frame's orientation, (n, 3, 3), or its pose,
                (n, 4, 4) (the rotation read): world from contact, or
                ``world_from``'s frame from contact.
            rows: The sensors the n readings are of (indices in ``sites``);
                all of them, in order, if None.
            world_from: The rotation from the frames' reference to the
                world, (3, 3); the identity if None.
        """
        index = np.arange(len(self.sites)) if rows is None else np.asarray(rows, dtype=np.int64)
        out = np.empty((2, len(index), 3))
        sensing_kernel.compensate(
            np.ascontiguousarray(wrenches, dtype=float),
            _IDENTITY if world_from is None else np.ascontiguousarray(world_from),
            np.ascontiguousarray(frames, dtype=float),
            index,
            self.mass,
            self.com,
            self.gravity,
            out,
        )
        return out


class SensorProcessing:
    """The module doc's two steps, each tick before the observer.

    Args:
        config: The sensors' settings.
        model: The controller's robot model (kinematics from the encoders).
        loads: The links between sensors and contacts.
        soles: Each sole's rectangle about its site, (half length, half
            width), m, by sole site: where a flat sole's CoP may be.
        floor_slope_deg: The floor's slope about the world's y axis, deg
            (rising towards +x, :mod:`balance_sim.control.stance`): a sole
            flat on it, facing +x, has the world's up at ``(sin a, 0, cos a)``
            in its axes.

    Attributes:
        attitude: The attitude filter (used when the orientation is estimated).
    """

    def __init__(
        self,
        config: SensorsConfig,
        model: RobotModel,
        loads: LinkLoads,
        soles: Mapping[str, tuple[float, float]],
        floor_slope_deg: float = 0.0,
    ):
        self.config = config
        slope = math.radians(floor_slope_deg)
        #: The world's up direction in a flat sole's axes.
        self.up_in_sole = np.array([math.sin(slope), 0.0, math.cos(slope)])
        self.soles = {s: (float(a), float(b)) for s, a, b in ((s, *soles[s]) for s in SOLES)}
        self.model = model
        self.loads = loads
        self._rows = {s: i for i, s in enumerate(loads.sites)}  # each site's link, loads.sites
        # each link's sole rectangle (half length, half width), m; zeros for the palms
        self._half_sizes = np.array([self.soles.get(s, (0.0, 0.0)) for s in loads.sites])
        self._imu_in_base = imu_in_base(model)
        self.attitude = AttitudeFilter(config.imu.filter_time, self._imu_in_base)
        self.stance = StanceAcceleration(model, DEFAULT_CONTACT_THRESHOLD_N)
        #: The gyro's bias learnt against the stance soles' rate, IMU axes, rad/s.
        self.gyro_bias = np.zeros(3)
        self._t = 0.0
        # each sensor's previous raw reading (n, 2, 3) and output (2, n, 3), loads.sites order
        self._last_raw = np.zeros((len(loads.sites), 2, 3))
        self._last_out = np.zeros((2, len(loads.sites), 3))
        self._last_valid = np.zeros(len(loads.sites), dtype=bool)
        self._sliding: frozenset[str] = frozenset()
        self._sole_rotations: Array | None = None  # the soles in the base at the last tick

    def set_sliding(self, sites: Sequence[str]) -> None:
        """Say which soles slide on purpose (a foot shuffling): never flat, never still.

        A sliding sole's CoP moves and its rate is not the floor's: it neither
        corrects the tilt, nor teaches the gyro's bias, nor anchors the stance
        acceleration.
        """
        self._sliding = frozenset(sites)

    @classmethod
    def of(
        cls,
        config: SensorsConfig,
        model: RobotModel,
        mj_model: mujoco.MjModel,
        robot: RobotDescription,
        soles: Mapping[str, tuple[float, float]],
        floor_slope_deg: float = 0.0,
    ) -> SensorProcessing:
        """Build it for a robot (``mj_model``: the robot's MuJoCo model, for the links)."""
        return cls(config, model, LinkLoads.of(mj_model, robot), soles, floor_slope_deg)

    def sole_contacts(
        self,
        kin: BaseFrameKinematics,
        raw: Array,
        soles: list[str],
        excluded: NDArray[np.bool_] | None = None,
    ) -> tuple[Array, NDArray[np.bool_]]:
        """Return the soles' CoPs and which stand flat (the module doc's test).

        Args:
            kin: This tick's kinematics (the soles' placements the first rows).
            raw: The soles' raw readings, (len(soles), 2, 3): forces, torques.
            soles: Their names.
            excluded: Soles never flat (sliding on purpose); None: none.

        Returns:
            Each sole's CoP in its frame, m, (n, 2) (the origin when unloaded),
            and whether it stands flat, (n,): loaded, not excluded, and not on
            an edge the body can pivot about
            (:func:`~balance_sim.robot.sensing_kernel.pivot_edges`).
        """
        n = len(soles)
        cops = np.empty((n, 2))
        flat = np.empty(n, dtype=bool)
        loads = self.loads
        sensing_kernel.sole_contacts(
            np.ascontiguousarray(raw, dtype=float).reshape(n, 2, 3),
            self.attitude.base_rotation,
            kin.placements,
            np.array([self._rows[s] for s in soles], dtype=np.int64),
            loads.mass,
            loads.com,
            loads.gravity,
            DEFAULT_CONTACT_THRESHOLD_N,
            self._half_sizes,
            FLAT_COP_MARGIN_M,
            EDGE_LINE_M,
            np.zeros(n, dtype=bool) if excluded is None else excluded,
            cops,
            flat,
        )
        return cops, flat

    def _tick_turns(self, rotations: Array, dt: float) -> Array | None:
        """Return each sole's turn in the base over the tick, ``A = R_k R_(k-1)^T``, (n, 3, 3).

        Its mean angular velocity over the tick (base axes, rad/s) is ``vee(A -
        A^T) / (2 dt)``, exact to O(theta^3) for the tick's rotation theta
        (:func:`~balance_sim.robot.sensing_kernel.gyro_bias_and_up`); None
        without a previous tick (or ``dt`` not positive).
        """
        previous = self._sole_rotations
        if previous is None or previous.shape != rotations.shape or not dt > 0.0:
            return None
        return np.matmul(rotations, previous.transpose(0, 2, 1))

    def _up_in_base(self, kin: BaseFrameKinematics, soles: NDArray[np.bool_]) -> Array:
        """Return the world's up in the base's axes (unit) from the given flat soles."""
        rates = kin.motions[: len(soles), 3:]
        up = sensing_kernel.flat_rate_and_up(kin.placements, rates, soles, self.up_in_sole)
        return np.array(up[3:])

    def reset(self, measurements: Measurements) -> Measurements:
        """Start the attitude filter with the robot standing; return the processed reading.

        The soles stand flat on the floor (as the observer's reset assumes):
        the up direction in the base's axes is ``sum_s R_bs u_s``, normalised
        (``R_bs`` each sole in the base from the encoders, ``u_s`` the
        world's up in a flat sole's axes, :attr:`up_in_sole`).
        """
        return self._process(measurements, reset=True)

    def process(self, measurements: Measurements) -> Measurements:
        """Return this tick's reading with the estimated orientation and compensated wrenches."""
        return self._process(measurements, reset=False)

    def _process(self, m: Measurements, *, reset: bool) -> Measurements:
        if self.config.ideal:
            return m
        readings = m.wrenches
        sites = [s for s in self.loads.sites if s in readings]
        soles = [s for s in SOLES if s in readings]  # the first of the sites
        kin = self.model.base_frame_kinematics(m.q, m.qdot, sites, soles)
        raw = np.array([[readings[s].force, readings[s].torque] for s in sites])  # (n, 2, 3)
        rows = np.array([self._rows[s] for s in sites], dtype=np.int64)
        imu = m.imu
        if self.config.estimated_orientation:
            ns = len(soles)
            # a sole that slides on purpose carries no stance (set_sliding)
            sliding = np.array([s in self._sliding for s in soles], dtype=bool)
            forces = np.where(sliding, 0.0, raw[:ns, 0, 2])
            if reset:
                self._last_valid[:] = False
                self._sole_rotations = None
                self.gyro_bias = np.zeros(3)
                self.stance.reset(kin, forces)
                self.attitude.reset(self._up_in_base(kin, np.ones(ns, dtype=bool)))
            else:
                dt = max(float(m.t) - self._t, 0.0)
                gyro = np.asarray(imu.gyro, dtype=float)
                cops, flat_soles = self.sole_contacts(kin, raw[:ns], soles, sliding)
                base_rate = self._imu_in_base @ (gyro - self.gyro_bias)
                turns = self._tick_turns(kin.placements[:ns, :3, :3], dt)
                moving = self.stance.update(kin, forces, dt, cops, flat_soles, base_rate)
                # the base turns at minus a flat sole's rate: the gyro's bias; a flat
                # sole lies on the floor: the floor's up in its axes
                up = sensing_kernel.gyro_bias_and_up(
                    kin.placements,
                    kin.motions,
                    _NO_TURNS if turns is None else turns,
                    turns is not None,
                    dt,
                    flat_soles,
                    self.up_in_sole,
                    gyro,
                    self._imu_in_base,
                    np.asarray(imu.accelerometer, dtype=float),
                    moving,
                    min(1.0, dt / self.config.imu.bias_time),
                    self.config.imu.tilt_reference == "stance",
                    GRAVITY,
                    self.gyro_bias,
                )
                self.attitude.update(gyro - self.gyro_bias, up, dt)
            self._sole_rotations = kin.placements[:ns, :3, :3].copy()
            rot = self.attitude.rotation
            r = rot.ravel().tolist()
            quat = rot9_to_quat((r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]))
            imu = ImuReading(np.array(quat), imu.gyro, imu.accelerometer)
        else:
            q = imu.orientation
            rot = np.array(quat_to_rot9(q[0], q[1], q[2], q[3])).reshape(3, 3)
        self._t = float(m.t)
        w = self.loads.compensate(
            raw.transpose(1, 0, 2), kin.placements, rows, rot @ self._imu_in_base.T
        )
        # a reading equal to the sensor's previous one keeps its previous output:
        # a frozen sensor stays frozen for the monitor's stuck checks
        sensing_kernel.hold_frozen(raw, rows, self._last_raw, self._last_out, self._last_valid, w)
        wrenches = {s: Wrench(w[0, i], w[1, i]) for i, s in enumerate(sites)}
        return Measurements(m.t, m.q, m.qdot, imu, wrenches)
