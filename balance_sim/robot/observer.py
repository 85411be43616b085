"""State observers: what the controller believes the robot's state is.

The controller never reads the simulator. An observer turns
:class:`~balance_sim.robot.measurements.Measurements` (encoders, IMU, force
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
    state = observer.update(measurements)     # every tick (~21 us compiled, ~40 us not)
    state.com, state.frames["r_palm"], state.qpos()  # qpos: mink's convention
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import AssumptionError, InputError, ModelError
from balance_sim.robot import names
from balance_sim.robot import observer_kernel as kern
from balance_sim.robot.measurements import Measurements
from balance_sim.robot.pinocchio_model import RawBaseKinematics, RobotModel
from balance_sim.robot.pose import (
    Pose,
    Rot9,
    Vec3f,
    mat_mul9,
    mat_vec9,
    quat_to_rot9,
    rot9_to_quat,
    rot_z9,
    yaw_of,
)
from balance_sim.robot.state import STATE_FRAMES, RobotState

Vec3 = NDArray[np.float64]

#: Sole site -> the force sensor that carries it.
SOLE_SENSORS: dict[str, str] = {
    names.R_SOLE: names.RIGHT_FOOT_SENSOR,
    names.L_SOLE: names.LEFT_FOOT_SENSOR,
}

#: Frames whose velocity relative to the base the observer needs.
_SOLES: tuple[str, ...] = tuple(SOLE_SENSORS)

#: Normal force, N, above which a sole counts as in contact. The robot weighs
#: about 383 N, so 20 N (about 5 % of the weight) is far above the force
#: sensors' residue on a foot in the air (its own mass is compensated) and far
#: below the load of a foot that carries the robot. Our choice.
DEFAULT_CONTACT_THRESHOLD_N = 20.0

OBSERVER_KINDS: tuple[str, ...] = ("kinematic-inertial", "ground-truth")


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
    (``Measurements.wrenches``; the site's z axis is the normal into the
    robot, the torque is about the site): normal force ``f_z`` and CoP
    ``(-tau_y / f_z, tau_x / f_z, 0)``. This is what the sensor itself gives,
    without any orientation estimate; a missing sensor reads zero.
    """
    out: dict[str, SoleReading] = {}
    for sole, sensor in SOLE_SENSORS.items():
        w = measurements.wrenches.get(sensor)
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


def _sole_cops(measurements: Measurements) -> tuple[list[float], list[float], list[float]]:
    """Return each sole's normal force and CoP (x, y), :data:`_SOLES` order, as floats.

    :func:`read_soles` without the dataclasses and arrays (the observer's hot path).
    """
    fz_out, cx_out, cy_out = [], [], []
    local = measurements.wrenches
    for sensor in SOLE_SENSORS.values():
        w = local.get(sensor)
        if w is None:
            fz, cx, cy = 0.0, 0.0, 0.0
        else:
            fz = float(w.force[2])
            cx = cy = 0.0
            if fz > _COP_MIN_FORCE_N:
                torque = w.torque
                cx = -float(torque[1]) / fz
                cy = float(torque[0]) / fz
        fz_out.append(fz)
        cx_out.append(cx)
        cy_out.append(cy)
    return fz_out, cx_out, cy_out


def _split(rows: list[list[float]]) -> tuple[Rot9, Vec3f]:
    """Return (rotation 9-tuple, position) of a homogeneous matrix's rows."""
    r0, r1, r2 = rows[0], rows[1], rows[2]
    return (r0[0], r0[1], r0[2], r1[0], r1[1], r1[2], r2[0], r2[1], r2[2]), (r0[3], r1[3], r2[3])


def _compose_state(
    t: float,
    position: Sequence[float],
    rot: Rot9,
    v_base: Sequence[float],
    omega: Sequence[float],
    kin: RawBaseKinematics,
    measurements: Measurements,
    stance: Sequence[str],
    forces: Mapping[str, float],
) -> RobotState:
    """Build a RobotState from a base pose and twist and the base-frame kinematics.

    All on floats; the state's vectors and matrices (the joints' too) are
    views into one array (a few numpy calls instead of about thirty).
    """
    px, py, pz = position
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = rot
    cx, cy, cz = kin.com
    crx = r0 * cx + r1 * cy + r2 * cz  # CoM relative to the base origin, world axes
    cry = r3 * cx + r4 * cy + r5 * cz
    crz = r6 * cx + r7 * cy + r8 * cz
    wx, wy, wz = omega
    dx, dy, dz = kin.com_velocity
    values = [
        px,
        py,
        pz,
        *rot9_to_quat(rot),
        *rot,
        *v_base,
        wx,
        wy,
        wz,
        px + crx,
        py + cry,
        pz + crz,
        v_base[0] + (wy * crz - wz * cry) + (r0 * dx + r1 * dy + r2 * dz),
        v_base[1] + (wz * crx - wx * crz) + (r3 * dx + r4 * dy + r5 * dz),
        v_base[2] + (wx * cry - wy * crx) + (r6 * dx + r7 * dy + r8 * dz),
    ]
    positions: list[float] = []
    rotations: list[float] = []
    for rows in kin.placements:
        (a0, a1, a2, ax), (a3, a4, a5, ay), (a6, a7, a8, az) = rows[0], rows[1], rows[2]
        positions += (
            r0 * ax + r1 * ay + r2 * az + px,
            r3 * ax + r4 * ay + r5 * az + py,
            r6 * ax + r7 * ay + r8 * az + pz,
        )
        rotations += (
            r0 * a0 + r1 * a3 + r2 * a6,
            r0 * a1 + r1 * a4 + r2 * a7,
            r0 * a2 + r1 * a5 + r2 * a8,
            r3 * a0 + r4 * a3 + r5 * a6,
            r3 * a1 + r4 * a4 + r5 * a7,
            r3 * a2 + r4 * a5 + r5 * a8,
            r6 * a0 + r7 * a3 + r8 * a6,
            r6 * a1 + r7 * a4 + r8 * a7,
            r6 * a2 + r7 * a5 + r8 * a8,
        )
    # the frames' positions, then their rotations: one (4, 3) and one (4, 3, 3)
    # view, whose rows are the frames' (cheaper than a slice and a reshape each)
    values += positions
    values += rotations
    n = len(values)
    q, qdot = measurements.q, measurements.qdot
    nj = len(q)
    buf = np.empty(n + 2 * nj)
    buf[:n] = values
    buf[n : n + nj] = q
    buf[n + nj :] = qdot
    return _state_from_buffer(t, buf, len(kin.placements), nj, stance, forces)


def _state_from_buffer(
    t: float,
    buf: NDArray[np.float64],
    nf: int,
    nj: int,
    stance: Sequence[str],
    forces: Mapping[str, float],
) -> RobotState:
    """Return the RobotState whose arrays are views of ``buf`` (:func:`_compose_state`'s layout).

    The layout: base position (3), quaternion (4), rotation (9), linear and
    angular velocity (3 + 3), CoM and its velocity (3 + 3), the ``nf`` frames'
    positions (3 each) then rotations (9 each), the joints (``nj``) and their
    rates (``nj``).
    """
    h = _STATE_HEAD
    n = h + 12 * nf
    pos = buf[h : h + 3 * nf].reshape(nf, 3)
    rots = buf[h + 3 * nf : h + 12 * nf].reshape(nf, 3, 3)
    frames = {name: Pose.make(pos[i], rots[i]) for i, name in enumerate(STATE_FRAMES)}
    # RobotState's generated __init__ sets its thirteen fields one by one through
    # object.__setattr__ (frozen): filling the instance's dict directly is the same
    # object for a third of the cost; _values (not a field) is for is_finite
    state = _new_object(RobotState)
    state.__dict__.update(
        t=t,
        base_position=buf[0:3],
        base_quat=buf[3:7],
        base_rotation=buf[7:16].reshape(3, 3),
        base_linear_velocity=buf[16:19],
        base_angular_velocity=buf[19:22],
        q=buf[n : n + nj],
        qdot=buf[n + nj :],
        com=buf[22:25],
        com_velocity=buf[25:28],
        frames=frames,
        stance=tuple(sorted(stance)),
        sole_forces=dict(forces),
        _values=buf,
    )
    return state


_new_object = object.__new__


#: Number of values before the frames in :func:`_compose_state`'s array.
_STATE_HEAD = 28


class _Frames:
    """Pinocchio ids of the observer's frames, looked up once.

    Raises:
        ModelError: if the model lacks one.
    """

    def __init__(self, model: RobotModel):
        #: Ids of STATE_FRAMES (poses), and of _SOLES (velocities), in those orders.
        self.frames = tuple(model.frame_id(n) for n in STATE_FRAMES)
        self.soles = tuple(model.frame_id(n) for n in _SOLES)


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

    The arithmetic is on Python floats (3-vectors, 3x3 matrices as 9-tuples):
    numpy's per-call overhead made the update twice as slow (~0.1 ms against
    ~40 us). With numba installed, the update's arithmetic runs as one
    compiled call (:mod:`balance_sim.robot.observer_kernel`, ~21 us in all):
    the same operations in the same order, the same floats (checked bit for
    bit against the Python path). ``tests/robot/test_observer.py`` checks
    both against a numpy reference of the same equations to 1e-12.

    Args:
        model: The controller's robot model.
        contact_threshold_N: Normal force above which a sole is in contact, N.
        origin: World position of the loaded soles' midpoint at reset, m.
        compiled: Run :meth:`update`'s arithmetic compiled by numba when it is
            installed (the first observer built pays the kernel's load, ~0.6 s
            of CPU, or its compilation, 2 s, once per installation); False:
            the Python path, same results.

    Raises:
        ModelError: if the model lacks a sole, palm or IMU frame.
    """

    def __init__(
        self,
        model: RobotModel,
        *,
        contact_threshold_N: float = DEFAULT_CONTACT_THRESHOLD_N,
        origin: Sequence[float] = (0.0, 0.0, 0.0),
        compiled: bool = True,
    ):
        if not contact_threshold_N > 0.0:
            raise InputError(
                f"the contact threshold must be a positive force in N; got {contact_threshold_N}",
                field="robot.contact_threshold_N",
            )
        self.model = model
        self.contact_threshold_N = float(contact_threshold_N)
        self.origin = np.array(origin, dtype=float)
        #: World pose of each anchored sole (where it landed).
        self.anchors: dict[str, Pose] = {}
        # anchor -> (its Pose, rotation 9-tuple, position, yaw): floats for the hot path,
        # rebuilt whenever self.anchors holds another Pose object for that sole
        self._anchor_floats: dict[str, tuple[Pose, Rot9, Vec3f, float]] = {}
        self._imu_in_base = imu_in_base(model)
        self._imu_b: Rot9 = _rot9(self._imu_in_base)
        self._imu_b_t: Rot9 = _rot9(self._imu_in_base.T)
        self._ids = _Frames(model)
        self._state: RobotState | None = None
        # the compiled update's input workspace (see observer_kernel), and views of it
        self._kernel = kern.load() if compiled else None
        ws = np.zeros(kern.WS_SIZE)
        ws[kern.WS_IMU_B : kern.WS_IMU_B + 9] = self._imu_b
        ws[kern.WS_IMU_BT : kern.WS_IMU_BT + 9] = self._imu_b_t
        self._ws = ws
        self._ws_placements = ws[kern.WS_P : kern.WS_P + 16 * len(STATE_FRAMES)].reshape(-1, 4, 4)
        self._ws_motions = ws[kern.WS_M : kern.WS_M + 6 * len(_SOLES)].reshape(-1, 6)
        self._ws_com = ws[kern.WS_COM : kern.WS_COM + 3]
        self._ws_vcom = ws[kern.WS_VCOM : kern.WS_VCOM + 3]
        self._last_motions: Sequence[Sequence[float]] | NDArray[np.float64] = ()

    @property
    def state(self) -> RobotState | None:
        """Return the last estimate (None before reset)."""
        return self._state

    def sole_rates(self) -> dict[str, tuple[float, float, float]]:
        """Return each sole's angular velocity relative to the base, base axes, rad/s.

        From the joint rates of the last :meth:`reset` or :meth:`update` (its
        pinocchio pass; empty before the first). A sole fixed on the floor
        turns with the world, so the base turns at minus this rate: what a
        gyro check compares the IMU with
        (:func:`balance_sim.control.sensor_check.gyro_gap`).
        """
        return {
            s: (float(m[3]), float(m[4]), float(m[5]))
            for s, m in zip(_SOLES, self._last_motions, strict=False)
        }

    def _kinematics(self, measurements: Measurements) -> RawBaseKinematics:
        ids = self._ids
        return self.model.base_kinematics_raw(
            measurements.q, measurements.qdot, ids.frames, ids.soles
        )

    def _imu_rotation(self, measurements: Measurements) -> Rot9:
        """Return world-from-base as the IMU reports it (its yaw drifts)."""
        w, x, y, z = np.asarray(measurements.imu.orientation, dtype=float).tolist()
        return mat_mul9(quat_to_rot9(w, x, y, z), self._imu_b_t)

    def _omega(self, rot: Rot9, measurements: Measurements) -> Vec3f:
        """Return the gyro's rate in world axes with the estimated orientation ``rot``."""
        return mat_vec9(
            rot, mat_vec9(self._imu_b, np.asarray(measurements.imu.gyro, dtype=float).tolist())
        )

    def _anchor(self, sole: str) -> tuple[Pose, Rot9, Vec3f, float]:
        pose = self.anchors[sole]
        cached = self._anchor_floats.get(sole)
        if cached is None or cached[0] is not pose:
            rot = _rot9(pose.rotation)
            pos = pose.position.tolist()
            cached = (pose, rot, (pos[0], pos[1], pos[2]), math.atan2(rot[3], rot[0]))
            self._anchor_floats[sole] = cached
            k = kern.WS_ANC + 13 * _SOLE_INDEX[sole]
            self._ws[k : k + 13] = [*rot, *cached[2], cached[3]]
        return cached

    def _set_anchor(self, sole: str, placement: list[list[float]], rot: Rot9, p: Vec3f) -> None:
        """Anchor ``sole`` at base (p, rot) composed with its placement in the base."""
        r_sb, p_sb = _split(placement)
        pos = mat_vec9(rot, p_sb)
        pose = Pose(
            np.array([pos[0] + p[0], pos[1] + p[1], pos[2] + p[2]]),
            np.array(mat_mul9(rot, r_sb)).reshape(3, 3),
        )
        self.anchors[sole] = pose
        self._anchor(sole)

    def reset(self, measurements: Measurements) -> RobotState:
        """Anchor the loaded soles and return the initial state.

        Raises:
            AssumptionError: if no sole carries more than the contact threshold
                (the observer needs the robot standing to fix the world frame).
        """
        kin = self._kinematics(measurements)
        self._last_motions = kin.motions
        fz, cop_x, cop_y = _sole_cops(measurements)
        forces = dict(zip(_SOLES, fz, strict=True))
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
        rot = self._imu_rotation(measurements)
        mx = my = mz = 0.0
        for s in stance:
            x, y, z = mat_vec9(rot, _split(kin.placements[_FRAME_INDEX[s]])[1])
            mx, my, mz = mx + x, my + y, mz + z
        n = len(stance)
        ox, oy, oz = self.origin.tolist()
        position = (ox - mx / n, oy - my / n, oz - mz / n)
        self.anchors = {}
        self._anchor_floats = {}
        for s in stance:
            self._set_anchor(s, kin.placements[_FRAME_INDEX[s]], rot, position)
        omega = self._omega(rot, measurements)
        weights = self._weights(stance, forces)
        _, v_base = self._fixed_points(kin, rot, omega, weights, cop_x, cop_y)
        self._state = _compose_state(
            measurements.t, position, rot, v_base, omega, kin, measurements, stance, forces
        )
        return self._state

    def _fixed_points(
        self,
        kin: RawBaseKinematics,
        rot: Rot9,
        omega: Vec3f,
        weights: Mapping[str, float],
        cop_x: Sequence[float],
        cop_y: Sequence[float],
    ) -> tuple[Vec3f, Vec3f]:
        """Return the base position and velocity that keep the anchored soles' CoPs still.

        Weighted means over the anchored stance soles (see the class doc):
        ``p = sum w_i (anchor_i * c_i - R p_ci)`` and ``v = -sum w_i (w x (R
        p_ci) + R pdot_ci)``.
        """
        px = py = pz = vx = vy = vz = 0.0
        ox, oy, oz = omega
        for s, w in weights.items():
            i = _SOLE_INDEX[s]
            cx, cy = cop_x[i], cop_y[i]
            rp, vp = _cop_point(kin, s, cx, cy, rot)
            _, (b0, b1, _, b3, b4, _, b6, b7, _), (ax, ay, az), _ = self._anchor(s)
            # anchor * c_i: world, where the CoP point stays (the CoP's z is 0)
            px += w * ((b0 * cx + b1 * cy + ax) - rp[0])
            py += w * ((b3 * cx + b4 * cy + ay) - rp[1])
            pz += w * ((b6 * cx + b7 * cy + az) - rp[2])
            vx -= w * ((oy * rp[2] - oz * rp[1]) + vp[0])
            vy -= w * ((oz * rp[0] - ox * rp[2]) + vp[1])
            vz -= w * ((ox * rp[1] - oy * rp[0]) + vp[2])
        return (px, py, pz), (vx, vy, vz)

    def _weights(self, stance: Sequence[str], forces: Mapping[str, float]) -> dict[str, float]:
        raw = {s: max(forces[s] - self.contact_threshold_N, 0.0) for s in stance}
        total = sum(raw.values())
        if total <= 0.0:
            return {s: 1.0 / len(stance) for s in stance}
        return {s: w / total for s, w in raw.items()}

    def _stance(self, fz: Sequence[float]) -> tuple[dict[str, float], list[str]]:
        """Return the soles' normal forces and the loaded soles; unanchor the others.

        A sole whose force fell to the contact threshold has lifted off: its
        anchor (where it stood) is forgotten.
        """
        forces = dict(zip(_SOLES, fz, strict=True))
        threshold = self.contact_threshold_N
        loaded = [s for s, f in forces.items() if f > threshold]
        anchors = self.anchors
        if len(anchors) != len(loaded) or any(s not in loaded for s in anchors):
            for s in [s for s in anchors if s not in loaded]:
                del anchors[s]
                self._anchor_floats.pop(s, None)
        return forces, loaded

    def update(self, measurements: Measurements) -> RobotState:
        """Return the state estimated from this tick's measurements."""
        prev = self._state
        if prev is None:
            return self.reset(measurements)
        kernel = self._kernel
        if kernel is not None and "_values" in prev.__dict__:
            return self._update_compiled(measurements, prev, kernel)
        # The steps of _weights, _fixed_points, _cop_point, _anchor, _imu_rotation
        # and _omega, inlined (the same arithmetic in the same order: the same
        # floats): a Python call costs about as much as the arithmetic it wraps.
        kin = self._kinematics(measurements)
        self._last_motions = kin.motions
        fz, cop_x, cop_y = _sole_cops(measurements)
        forces, loaded = self._stance(fz)
        threshold = self.contact_threshold_N
        anchors = self.anchors
        floats = self._anchor_floats
        anchored = [s for s in loaded if s in anchors]

        w, x, y, z = np.asarray(measurements.imu.orientation, dtype=float).tolist()
        rot_imu = mat_mul9(quat_to_rot9(w, x, y, z), self._imu_b_t)
        gx, gy, gz = mat_vec9(
            self._imu_b, np.asarray(measurements.imu.gyro, dtype=float).tolist()
        )  # the gyro's rate in base axes
        placements = kin.placements
        if anchored:
            cached = []
            raw = []
            for s in anchored:
                a = floats.get(s)
                if a is None or a[0] is not anchors[s]:
                    a = self._anchor(s)
                cached.append(a)
                f = forces[s] - threshold
                raw.append(f if f > 0.0 else 0.0)  # max(f, 0.0)
            total = sum(raw)
            if total <= 0.0:
                weights = [1.0 / len(anchored)] * len(anchored)
            else:
                weights = [f / total for f in raw]
            sin = cos = 0.0
            i0, i1, i2, i3, i4, i5 = rot_imu[:6]
            for s, wt, a in zip(anchored, weights, cached, strict=True):
                # Turn the IMU's orientation about the vertical until the sole's
                # heading (its x axis seen from above) is the anchor's.
                rows = placements[_FRAME_INDEX[s]]
                x0, x1, x2 = rows[0][0], rows[1][0], rows[2][0]  # the sole's x axis, base
                heading = math.atan2(i3 * x0 + i4 * x1 + i5 * x2, i0 * x0 + i1 * x1 + i2 * x2)
                delta = a[3] - heading
                sin += wt * math.sin(delta)
                cos += wt * math.cos(delta)
            rot = mat_mul9(rot_z9(math.atan2(sin, cos)), rot_imu)
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = rot
            # The gyro reads the base's angular velocity in IMU axes; rotate it with
            # the estimated orientation (its yaw is ours, not the IMU's).
            ox = r0 * gx + r1 * gy + r2 * gz
            oy = r3 * gx + r4 * gy + r5 * gz
            oz = r6 * gx + r7 * gy + r8 * gz
            omega = (ox, oy, oz)
            # the fixed points (see _fixed_points), with _cop_point inlined
            px = py = pz = vx = vy = vz = 0.0
            motions = kin.motions
            for s, wt, a in zip(anchored, weights, cached, strict=True):
                i = _SOLE_INDEX[s]
                cx, cy = cop_x[i], cop_y[i]
                rows = placements[_FRAME_INDEX[s]]
                (a0, a1, _, sx), (a3, a4, _, sy), (a6, a7, _, sz) = rows[0], rows[1], rows[2]
                lx, ly, lz, wx, wy, wz = motions[i]
                arm_x = a0 * cx + a1 * cy  # sole centre -> CoP, base axes (the CoP's z is 0)
                arm_y = a3 * cx + a4 * cy
                arm_z = a6 * cx + a7 * cy
                qx, qy, qz = sx + arm_x, sy + arm_y, sz + arm_z
                dx = lx + (wy * arm_z - wz * arm_y)  # pdot_c = linear + angular x arm
                dy = ly + (wz * arm_x - wx * arm_z)
                dz = lz + (wx * arm_y - wy * arm_x)
                rp0 = r0 * qx + r1 * qy + r2 * qz  # R p_c
                rp1 = r3 * qx + r4 * qy + r5 * qz
                rp2 = r6 * qx + r7 * qy + r8 * qz
                vp0 = r0 * dx + r1 * dy + r2 * dz  # R pdot_c
                vp1 = r3 * dx + r4 * dy + r5 * dz
                vp2 = r6 * dx + r7 * dy + r8 * dz
                _, (b0, b1, _, b3, b4, _, b6, b7, _), (ax, ay, az), _ = a
                # anchor * c_i: world, where the CoP point stays (the CoP's z is 0)
                px += wt * ((b0 * cx + b1 * cy + ax) - rp0)
                py += wt * ((b3 * cx + b4 * cy + ay) - rp1)
                pz += wt * ((b6 * cx + b7 * cy + az) - rp2)
                vx -= wt * ((oy * rp2 - oz * rp1) + vp0)
                vy -= wt * ((oz * rp0 - ox * rp2) + vp1)
                vz -= wt * ((ox * rp1 - oy * rp0) + vp2)
            position: Vec3f = (px, py, pz)
            v_base: Vec3f = (vx, vy, vz)
        else:
            dt = max(measurements.t - prev.t, 0.0)
            omega_prev = prev.base_angular_velocity
            yaw = yaw_of(prev.base_rotation) + float(omega_prev[2]) * dt
            rot = mat_mul9(rot_z9(yaw - math.atan2(rot_imu[3], rot_imu[0])), rot_imu)
            omega = mat_vec9(rot, (gx, gy, gz))
            p0, v0 = prev.base_position.tolist(), prev.base_linear_velocity.tolist()
            position = (p0[0] + v0[0] * dt, p0[1] + v0[1] * dt, p0[2] + v0[2] * dt)
            v_base = (v0[0], v0[1], v0[2])
        if len(anchored) != len(loaded):
            for s in loaded:
                if s not in anchors:  # landed: anchor where it is now
                    self._set_anchor(s, placements[_FRAME_INDEX[s]], rot, position)
        self._state = _compose_state(
            measurements.t, position, rot, v_base, omega, kin, measurements, loaded, forces
        )
        return self._state

    def _update_compiled(
        self,
        measurements: Measurements,
        prev: RobotState,
        kernel: Callable[..., None],
    ) -> RobotState:
        """:meth:`update`'s arithmetic in one compiled call (:mod:`observer_kernel`).

        The same steps and the same floats as the Python path; here Python
        only gathers the inputs into the workspace, keeps the anchors and the
        stance, and wraps the kernel's array in the state.
        """
        ids = self._ids
        self.model.base_kinematics_into(
            measurements.q,
            measurements.qdot,
            ids.frames,
            ids.soles,
            self._ws_placements,
            self._ws_motions,
            self._ws_com,
            self._ws_vcom,
        )
        self._last_motions = self._ws_motions
        fz, cop_x, cop_y = _sole_cops(measurements)
        forces, loaded = self._stance(fz)
        threshold = self.contact_threshold_N
        anchors = self.anchors
        floats = self._anchor_floats
        flags = [0.0, 0.0]
        n_anchored = 0
        for s in loaded:
            if s in anchors:
                a = floats.get(s)
                if a is None or a[0] is not anchors[s]:
                    self._anchor(s)  # (re)writes the workspace's anchor row
                flags[_SOLE_INDEX[s]] = 1.0
                n_anchored += 1
        ws = self._ws
        imu = measurements.imu
        ws[kern.WS_QUAT : kern.WS_QUAT + 4] = imu.orientation
        ws[kern.WS_GYRO : kern.WS_GYRO + 3] = imu.gyro
        ws[kern.WS_FZ : kern.WS_DT + 1] = [
            fz[0],
            fz[1],
            cop_x[0],
            cop_y[0],
            cop_x[1],
            cop_y[1],
            flags[0],
            flags[1],
            threshold,
            max(measurements.t - prev.t, 0.0),
        ]
        q = np.asarray(measurements.q, dtype=float)
        qdot = np.asarray(measurements.qdot, dtype=float)
        nf, nj = len(STATE_FRAMES), len(q)
        buf = np.empty(_STATE_HEAD + 12 * nf + 2 * nj)
        kernel(ws, prev.__dict__["_values"], q, qdot, buf)
        if n_anchored != len(loaded):
            for s in loaded:
                if s not in anchors:  # landed: anchored where it is now (its state frame)
                    f = _FRAME_INDEX[s]
                    p, r = _STATE_HEAD + 3 * f, _STATE_HEAD + 3 * nf + 9 * f
                    anchors[s] = Pose(buf[p : p + 3].copy(), buf[r : r + 9].reshape(3, 3).copy())
                    self._anchor(s)
        self._state = _state_from_buffer(measurements.t, buf, nf, nj, loaded, forces)
        return self._state


#: Index of each sole in STATE_FRAMES (RawBaseKinematics.placements).
_FRAME_INDEX: dict[str, int] = {s: STATE_FRAMES.index(s) for s in _SOLES}
#: Index of each sole in _SOLES (RawBaseKinematics.motions, _sole_cops' lists).
_SOLE_INDEX: dict[str, int] = {s: i for i, s in enumerate(_SOLES)}
# the compiled update's layout: the soles are the first frames, in _SOLES order
if [_FRAME_INDEX[s] for s in _SOLES] != list(range(len(_SOLES))) or kern.FRAMES != len(
    STATE_FRAMES
):  # pragma: no cover - a change of STATE_FRAMES must update observer_kernel
    raise AssertionError("observer_kernel assumes STATE_FRAMES = (soles..., palms...)")


def _rot9(rot: NDArray[np.float64]) -> Rot9:
    r = np.asarray(rot, dtype=float).ravel().tolist()
    return (r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8])


def _cop_point(
    kin: RawBaseKinematics, sole: str, cx: float, cy: float, rot: Rot9
) -> tuple[Vec3f, Vec3f]:
    """Return a sole's CoP point seen from the base origin, and its velocity relative to the base.

    Both in world axes, with the base orientation ``rot``: ``(R p_c, R pdot_c)``
    where ``p_c`` is the CoP (``cx``, ``cy``, 0 in the sole frame) in the base
    frame and ``pdot_c`` its velocity due to the joint rates.
    """
    rows = kin.placements[_FRAME_INDEX[sole]]
    (a0, a1, _, x), (a3, a4, _, y), (a6, a7, _, z) = rows[0], rows[1], rows[2]
    lx, ly, lz, wx, wy, wz = kin.motions[_SOLE_INDEX[sole]]
    arm_x = a0 * cx + a1 * cy  # sole centre -> CoP, base axes (the CoP's z is 0)
    arm_y = a3 * cx + a4 * cy
    arm_z = a6 * cx + a7 * cy
    # pdot_c = linear + angular x arm
    pdot_c = (
        lx + (wy * arm_z - wz * arm_y),
        ly + (wz * arm_x - wx * arm_z),
        lz + (wx * arm_y - wy * arm_x),
    )
    return mat_vec9(rot, (x + arm_x, y + arm_y, z + arm_z)), mat_vec9(rot, pdot_c)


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
        self._imu_b: Rot9 = _rot9(self._imu_in_base)
        self._ids = _Frames(model)

    def reset(self, measurements: Measurements) -> RobotState:
        """Return the true state (there is nothing to initialise)."""
        return self.update(measurements)

    def update(self, measurements: Measurements) -> RobotState:
        """Return the true state at this tick."""
        truth = self._ground_truth()
        w, x, y, z = np.asarray(truth.base_quat, dtype=float).tolist()
        rot = quat_to_rot9(w, x, y, z)
        position = np.asarray(truth.base_position, dtype=float).tolist()
        ids = self._ids
        kin = self.model.base_kinematics_raw(
            measurements.q, measurements.qdot, ids.frames, ids.soles
        )
        forces = dict(zip(_SOLES, _sole_cops(measurements)[0], strict=True))
        stance = [s for s, f in forces.items() if f > self.contact_threshold_N]
        omega = mat_vec9(
            rot, mat_vec9(self._imu_b, np.asarray(measurements.imu.gyro, dtype=float).tolist())
        )
        v_base = np.asarray(truth.base_linear_velocity, dtype=float).tolist()
        return _compose_state(
            measurements.t, position, rot, v_base, omega, kin, measurements, stance, forces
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
