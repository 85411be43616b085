"""State observers: what the controller believes the robot's state is.

The controller never reads the simulator. An observer turns
:class:`~balance_sim.sim.measurements.Measurements` (encoders, IMU, force
sensors) into a :class:`RobotState`, as on the real robot:

- :class:`KinematicInertialObserver` (the default) follows mc_rtc's
  KinematicInertial observer: base tilt from the IMU, base position from the
  kinematics of the soles that are in contact, taken as fixed at the world
  poses where they landed.
- :class:`GroundTruthObserver` builds the same state from the simulator's
  ground truth, for debugging only (scenario ``robot.observer =
  "ground-truth"``). It is handed a callable, so the controller's code never
  holds the simulator's data.

Use :func:`make_observer` to build either from a scenario's setting::

    robot = RobotModel()                       # pinocchio over models/hrp4_mjcf
    observer = make_observer(scenario.robot.observer, robot,
                             ground_truth=plant.ground_truth)  # GT kind only
    state = observer.reset(plant.read())      # robot standing: anchors the soles
    state = observer.update(measurements)     # every tick (~0.1 ms)
    state.com, state.frames["r_palm"], state.qpos()  # qpos: mink's convention
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import AssumptionError, InputError, ModelError
from balance_sim.robot import names
from balance_sim.robot.pinocchio_model import BaseFrameKinematics, RobotModel
from balance_sim.robot.pose import (
    Pose,
    cross,
    matrix_to_quat_wxyz,
    quat_wxyz_to_matrix,
    rot_z,
    with_yaw,
    yaw_of,
)
from balance_sim.sim.measurements import Measurements

Vec3 = NDArray[np.float64]

#: Sole site -> the force sensor that carries it.
SOLE_SENSORS: dict[str, str] = {
    names.R_SOLE: names.RIGHT_FOOT_SENSOR,
    names.L_SOLE: names.LEFT_FOOT_SENSOR,
}

#: Frames reported in :attr:`RobotState.frames`.
STATE_FRAMES: tuple[str, ...] = (names.R_SOLE, names.L_SOLE, names.R_PALM, names.L_PALM)
#: Frames whose velocity relative to the base the observer needs.
_SOLES: tuple[str, ...] = tuple(SOLE_SENSORS)

#: Normal force, N, above which a sole counts as in contact. The robot weighs
#: about 383 N, so 20 N (about 5 % of the weight) is far above the force
#: sensors' residue on a foot in the air (its own mass is compensated) and far
#: below the load of a foot that carries the robot. Our choice.
DEFAULT_CONTACT_THRESHOLD_N = 20.0

OBSERVER_KINDS: tuple[str, ...] = ("kinematic-inertial", "ground-truth")


@dataclass(frozen=True)
class RobotState:
    """The robot's state as an observer estimates it, world frame.

    Attributes:
        t: Time of the measurements, s.
        base_position: Origin of the floating base (waist), m.
        base_quat: Base orientation, unit quaternion (w, x, y, z).
        base_rotation: Base orientation, world from base, 3x3.
        base_linear_velocity: Velocity of the base origin, world axes, m/s.
        base_angular_velocity: Angular velocity of the base, world axes, rad/s.
        q: Joint angles, rad, :data:`~balance_sim.robot.names.JOINTS` order.
        qdot: Joint velocities, rad/s, same order.
        com: Centre of mass, m.
        com_velocity: CoM velocity, m/s.
        frames: World pose of each sole and palm site (``r_sole`` ...).
        stance: Soles in contact (normal force above the threshold), sorted.
        sole_forces: Normal force on each sole, N (positive: pressed).
    """

    t: float
    base_position: Vec3
    base_quat: NDArray[np.float64]
    base_rotation: NDArray[np.float64]
    base_linear_velocity: Vec3
    base_angular_velocity: Vec3
    q: NDArray[np.float64]
    qdot: NDArray[np.float64]
    com: Vec3
    com_velocity: Vec3
    frames: dict[str, Pose] = field(default_factory=dict)
    stance: tuple[str, ...] = ()
    sole_forces: dict[str, float] = field(default_factory=dict)

    @property
    def base(self) -> Pose:
        """Return the base pose (world from base)."""
        return Pose(self.base_position, self.base_rotation)

    def qpos(self) -> NDArray[np.float64]:
        """Return the configuration in MuJoCo's convention (mink's Configuration.q)."""
        return np.concatenate([self.base_position, self.base_quat, self.q])

    def qvel(self) -> NDArray[np.float64]:
        """Return the velocity in MuJoCo's convention (base angular velocity in base axes)."""
        return np.concatenate(
            [
                self.base_linear_velocity,
                self.base_rotation.T @ self.base_angular_velocity,
                self.qdot,
            ]
        )

    def is_valid(self) -> bool:
        """Return whether every value is finite and the rotation is a rotation."""
        arrays = (
            self.base_position,
            self.base_quat,
            self.base_linear_velocity,
            self.base_angular_velocity,
            self.q,
            self.qdot,
            self.com,
            self.com_velocity,
        )
        return (
            all(bool(np.all(np.isfinite(a))) for a in arrays)
            and self.base.is_valid(1e-6)
            and all(p.is_valid(1e-6) for p in self.frames.values())
        )


class Observer(Protocol):
    """What the controller calls each tick."""

    model: RobotModel

    def reset(self, measurements: Measurements) -> RobotState:
        """Initialise from the first measurements and return the state."""
        ...

    def update(self, measurements: Measurements) -> RobotState:
        """Return the state estimated from this tick's measurements."""
        ...


@dataclass(frozen=True)
class SoleReading:
    """What a foot force sensor says about its sole's contact.

    Attributes:
        normal_force: Normal force on the sole, N (positive: pressed).
        cop: Centre of pressure in the sole's site frame, m, (x, y, 0); the
            sole centre when the force is too small to locate it.
    """

    normal_force: float
    cop: Vec3


#: Normal force, N, below which the CoP is not computed (the sole centre is used).
_COP_MIN_FORCE_N = 1.0


def read_soles(measurements: Measurements) -> dict[str, SoleReading]:
    """Return each sole's normal force and CoP from the foot force sensors.

    From the contact wrench in the sole's site frame
    (``Measurements.wrenches_local``; the site's z axis is the normal into the
    robot, the torque is about the site): normal force ``f_z`` and CoP
    ``(-tau_y / f_z, tau_x / f_z, 0)``. This is what the sensor itself gives,
    without any orientation estimate. When the local wrench is absent, the
    world wrench of ``Measurements.wrenches`` is used instead (good for a
    sole that is flat on a level floor); a missing sensor reads zero.
    """
    out: dict[str, SoleReading] = {}
    for sole, sensor in SOLE_SENSORS.items():
        w = measurements.wrenches_local.get(sensor) or measurements.wrenches.get(sensor)
        if w is None:
            out[sole] = SoleReading(0.0, np.zeros(3))
            continue
        fz = float(w.force[2])
        cop = np.zeros(3)
        if fz > _COP_MIN_FORCE_N:
            cop[0] = -float(w.torque[1]) / fz
            cop[1] = float(w.torque[0]) / fz
        out[sole] = SoleReading(fz, cop)
    return out


def sole_normal_forces(measurements: Measurements) -> dict[str, float]:
    """Return each sole's normal force, N (see :func:`read_soles`)."""
    return {s: r.normal_force for s, r in read_soles(measurements).items()}


def imu_in_base(model: RobotModel) -> NDArray[np.float64]:
    """Return the rotation base-from-IMU (the IMU site is rigid on the base).

    Raises:
        ModelError: if the model was built without the IMU frame.
    """
    if names.IMU_SITE not in model.frame_ids:
        raise ModelError("frame (site)", names.IMU_SITE, model.frame_ids)
    zeros = np.zeros(len(model.joint_names))
    return model.base_frame_kinematics(zeros, zeros).frames[names.IMU_SITE].rotation.copy()


def _compose_state(
    t: float,
    base: Pose,
    v_base: Vec3,
    omega: Vec3,
    kin: BaseFrameKinematics,
    measurements: Measurements,
    stance: Sequence[str],
    forces: Mapping[str, float],
) -> RobotState:
    """Build a RobotState from a base pose and twist and the base-frame kinematics."""
    rot = base.rotation
    com_rel = rot @ kin.com
    com = base.position + com_rel
    com_velocity = v_base + cross(omega, com_rel) + rot @ kin.com_velocity
    frames = {n: base @ kin.frames[n] for n in STATE_FRAMES if n in kin.frames}
    return RobotState(
        t=t,
        base_position=base.position,
        base_quat=matrix_to_quat_wxyz(rot),
        base_rotation=rot,
        base_linear_velocity=v_base,
        base_angular_velocity=omega,
        q=np.array(measurements.q, dtype=float),
        qdot=np.array(measurements.qdot, dtype=float),
        com=com,
        com_velocity=com_velocity,
        frames=frames,
        stance=tuple(sorted(stance)),
        sole_forces=dict(forces),
    )


class KinematicInertialObserver:
    """Floating-base estimate from the IMU and the stance soles (mc_rtc's KinematicInertial).

    Each update:

    1. Joint kinematics relative to the base (one pinocchio pass).
    2. Orientation: the tilt (roll, pitch) is the IMU's. The yaw, which a real
       IMU observes poorly (it drifts), comes from the anchored stance soles:
       a sole in contact does not turn about the vertical, so the IMU's
       orientation is turned about the world vertical by the angle that gives
       each stance sole (``R @ R_sole_in_base``) its anchor's heading (the
       direction of its x axis seen from above; a sole that tilts about its
       toe, heel or side edge keeps it). The angles of the stance soles are
       averaged with their weights. At reset the yaw is the IMU's (this
       defines the world heading); without any anchored sole the yaw is
       integrated from the gyro.
    3. Position: the point of a stance sole that does not move is its centre
       of pressure c_i (measured by the foot's force sensor, sole frame): for
       a flat sole every point is fixed, and a sole that tilts about an edge
       has its CoP on that edge. Each anchored stance sole gives
       ``p_i = anchor_i * c_i - R (sole_in_base_i * c_i)`` (base = anchor *
       (sole from base)^-1 at the point c_i, with the estimated orientation R);
       the base position is their weighted mean, weights ``w_i = f_i -
       threshold`` (the normal force above the contact threshold): the anchor
       point slides between the feet with the load as in mc_rtc, and a foot's
       weight goes continuously to zero as it unloads.
    4. Velocity: from the gyro and the kinematics, not a finite difference. The
       fixed point does not move, so ``0 = v + w x (R p_ci) + R pdot_ci``
       gives ``v = -w x (R p_ci) - R pdot_ci``, with ``w`` the gyro rate in
       world axes and ``pdot_ci`` the velocity of the sole's point c_i
       relative to the base from the joint rates; weighted like the
       positions. This has no lag and no differentiation noise, and rests on
       the same no-slip assumption as the position. (mc_rtc differentiates the
       pose with a low-pass filter, which lags by the filter's time constant.)
    5. CoM and the sole/palm frames from the estimated configuration.

    Anchors: set at reset for every sole in contact; a sole that becomes loaded
    (lands) is anchored where the current estimate puts it; a sole that
    unloads loses its anchor. Without any anchored stance sole the position is
    propagated with the last velocity.

    At reset, the world frame is fixed by the stance: the midpoint of the
    loaded soles' centres is put at ``origin`` (the scene's world origin is
    the soles' midpoint at half-sitting, on the floor).

    Args:
        model: The controller's robot model.
        contact_threshold_N: Normal force above which a sole is in contact, N.
        origin: World position of the loaded soles' midpoint at reset, m.
    """

    def __init__(
        self,
        model: RobotModel,
        *,
        contact_threshold_N: float = DEFAULT_CONTACT_THRESHOLD_N,
        origin: Sequence[float] = (0.0, 0.0, 0.0),
    ):
        if not contact_threshold_N > 0.0:
            raise InputError(
                f"the contact threshold must be a positive force in N; got {contact_threshold_N}",
                field="robot.contact_threshold_N",
            )
        self.model = model
        self.contact_threshold_N = float(contact_threshold_N)
        self.origin = np.array(origin, dtype=float)
        self.anchors: dict[str, Pose] = {}
        self._imu_in_base = imu_in_base(model)
        self._state: RobotState | None = None

    @property
    def state(self) -> RobotState | None:
        """Return the last estimate (None before reset)."""
        return self._state

    def reset(self, measurements: Measurements) -> RobotState:
        """Anchor the loaded soles and return the initial state.

        Raises:
            AssumptionError: if no sole carries more than the contact threshold
                (the observer needs the robot standing to fix the world frame).
        """
        kin = self.model.base_frame_kinematics(
            measurements.q, measurements.qdot, STATE_FRAMES, _SOLES
        )
        soles = read_soles(measurements)
        forces = {s: r.normal_force for s, r in soles.items()}
        stance = [s for s, f in forces.items() if f > self.contact_threshold_N]
        if not stance:
            raise AssumptionError(
                "the kinematic-inertial observer must be reset with the robot standing: no "
                f"sole's normal force exceeds robot.contact_threshold_N = "
                f"{self.contact_threshold_N} N (got "
                + ", ".join(f"{s}: {f:.1f} N" for s, f in forces.items())
                + ")",
                field="robot.observer",
            )
        imu = measurements.imu
        rot = quat_wxyz_to_matrix(imu.orientation) @ self._imu_in_base.T
        mid = np.mean([rot @ kin.frames[s].position for s in stance], axis=0)
        base = Pose(self.origin - mid, rot)
        self.anchors = {s: base @ kin.frames[s] for s in stance}
        omega = rot @ (self._imu_in_base @ np.asarray(imu.gyro, dtype=float))
        v_base = self._base_velocity(kin, rot, omega, self._weights(stance, forces), soles)
        self._state = _compose_state(
            measurements.t, base, v_base, omega, kin, measurements, stance, forces
        )
        return self._state

    def _weights(self, stance: Sequence[str], forces: Mapping[str, float]) -> dict[str, float]:
        raw = {s: max(forces[s] - self.contact_threshold_N, 0.0) for s in stance}
        total = sum(raw.values())
        if total <= 0.0:
            return {s: 1.0 / len(stance) for s in stance}
        return {s: w / total for s, w in raw.items()}

    @staticmethod
    def _base_velocity(
        kin: BaseFrameKinematics,
        rot: NDArray[np.float64],
        omega: Vec3,
        weights: Mapping[str, float],
        soles: Mapping[str, SoleReading],
    ) -> Vec3:
        """Base velocity that keeps the stance soles' CoP points still (see class doc)."""
        v = np.zeros(3)
        for s, w in weights.items():
            sole = kin.frames[s]
            motion = kin.frame_motions[s]
            arm = sole.rotation @ soles[s].cop  # sole centre -> CoP, base axes
            p_c = sole.position + arm
            pdot_c = motion.linear + cross(motion.angular, arm)
            v -= w * (cross(omega, rot @ p_c) + rot @ pdot_c)
        return v

    def update(self, measurements: Measurements) -> RobotState:
        """Return the state estimated from this tick's measurements."""
        prev = self._state
        if prev is None:
            return self.reset(measurements)
        dt = max(measurements.t - prev.t, 0.0)
        kin = self.model.base_frame_kinematics(
            measurements.q, measurements.qdot, STATE_FRAMES, _SOLES
        )
        soles = read_soles(measurements)
        forces = {s: r.normal_force for s, r in soles.items()}
        threshold = self.contact_threshold_N
        loaded = [s for s, f in forces.items() if f > threshold]
        anchors = self.anchors
        for s in [s for s in anchors if s not in loaded]:
            del anchors[s]  # lifted off: forget where it was
        anchored = [s for s in loaded if s in anchors]

        imu = measurements.imu
        rot_imu = quat_wxyz_to_matrix(imu.orientation) @ self._imu_in_base.T
        if anchored:
            weights = self._weights(anchored, forces)
            sin = cos = 0.0
            for s, w in weights.items():
                # Turn the IMU's orientation about the vertical until the sole's
                # heading (its x axis seen from above) is the anchor's.
                delta = yaw_of(anchors[s].rotation) - yaw_of(rot_imu @ kin.frames[s].rotation)
                sin += w * math.sin(delta)
                cos += w * math.cos(delta)
            rot = rot_z(math.atan2(sin, cos)) @ rot_imu
            position = np.zeros(3)
            for s, w in weights.items():
                cop = soles[s].cop
                fixed_point = anchors[s].apply(cop)  # world, where the CoP point stays
                position += w * (fixed_point - rot @ kin.frames[s].apply(cop))
        else:
            weights = {}
            omega_prev = prev.base_angular_velocity
            rot = with_yaw(rot_imu, yaw_of(prev.base_rotation) + omega_prev[2] * dt)
            position = prev.base_position + prev.base_linear_velocity * dt
        base = Pose(position, rot)
        for s in loaded:
            if s not in anchors:
                anchors[s] = base @ kin.frames[s]  # landed: anchor where it is now
        # The gyro reads the base's angular velocity in IMU axes; rotate it with
        # the estimated orientation (its yaw is ours, not the IMU's).
        omega = rot @ (self._imu_in_base @ np.asarray(imu.gyro, dtype=float))
        if weights:
            v_base = self._base_velocity(kin, rot, omega, weights, soles)
        else:
            v_base = prev.base_linear_velocity
        self._state = _compose_state(
            measurements.t, base, v_base, omega, kin, measurements, loaded, forces
        )
        return self._state


class GroundTruthSource(Protocol):
    """What the ground-truth observer reads (the plant's ``GroundTruth`` has it)."""

    @property
    def base_position(self) -> Vec3:
        """Waist position, world, m."""
        ...

    @property
    def base_quat(self) -> NDArray[np.float64]:
        """Waist orientation (w, x, y, z)."""
        ...

    @property
    def base_linear_velocity(self) -> Vec3:
        """Waist origin velocity, world, m/s."""
        ...


class GroundTruthObserver:
    """The RobotState from the simulator's ground truth, for debugging only.

    The base pose and linear velocity are the simulator's; the joints are the
    encoders (exact in the simulation); the base angular velocity is the gyro
    (noise-free in the simulation) rotated by the true orientation; CoM and
    frames come from the robot model at that configuration (equal to MuJoCo's
    to 1e-15, see tests/robot/test_pinocchio_model.py).

    Args:
        model: The controller's robot model.
        ground_truth: Callable returning the plant's ground truth for the
            snapshot that the measurements come from (the runner passes
            ``plant.ground_truth``); only this observer may hold it.
        contact_threshold_N: Normal force above which a sole is reported in
            stance (from the force sensors, as the other observer).
    """

    def __init__(
        self,
        model: RobotModel,
        ground_truth: Callable[[], GroundTruthSource],
        *,
        contact_threshold_N: float = DEFAULT_CONTACT_THRESHOLD_N,
    ):
        self.model = model
        self._ground_truth = ground_truth
        self.contact_threshold_N = float(contact_threshold_N)
        self._imu_in_base = imu_in_base(model)

    def reset(self, measurements: Measurements) -> RobotState:
        """Return the true state (there is nothing to initialise)."""
        return self.update(measurements)

    def update(self, measurements: Measurements) -> RobotState:
        """Return the true state at this tick."""
        truth = self._ground_truth()
        rot = quat_wxyz_to_matrix(truth.base_quat)
        base = Pose(np.array(truth.base_position, dtype=float), rot)
        kin = self.model.base_frame_kinematics(
            measurements.q, measurements.qdot, STATE_FRAMES, _SOLES
        )
        forces = sole_normal_forces(measurements)
        stance = [s for s, f in forces.items() if f > self.contact_threshold_N]
        omega = rot @ (self._imu_in_base @ np.asarray(measurements.imu.gyro, dtype=float))
        v_base = np.array(truth.base_linear_velocity, dtype=float)
        return _compose_state(
            measurements.t, base, v_base, omega, kin, measurements, stance, forces
        )


def make_observer(
    kind: str,
    model: RobotModel,
    *,
    ground_truth: Callable[[], GroundTruthSource] | None = None,
    contact_threshold_N: float = DEFAULT_CONTACT_THRESHOLD_N,
) -> KinematicInertialObserver | GroundTruthObserver:
    """Build the observer a scenario asks for.

    Args:
        kind: "kinematic-inertial" or "ground-truth" (scenario ``robot.observer``).
        model: The controller's robot model.
        ground_truth: Required for "ground-truth": returns the plant's ground
            truth (``plant.ground_truth``).
        contact_threshold_N: See :class:`KinematicInertialObserver`.

    Raises:
        InputError: unknown kind, or "ground-truth" without a ground-truth source.
    """
    if kind == "kinematic-inertial":
        return KinematicInertialObserver(model, contact_threshold_N=contact_threshold_N)
    if kind == "ground-truth":
        if ground_truth is None:
            raise InputError(
                "the ground-truth observer needs the plant's ground truth; the runner must "
                "pass ground_truth=plant.ground_truth",
                field="robot.observer",
            )
        return GroundTruthObserver(model, ground_truth, contact_threshold_N=contact_threshold_N)
    raise InputError(
        f"unknown observer '{kind}'; allowed values: " + ", ".join(OBSERVER_KINDS),
        field="robot.observer",
    )
