"""The observers' arithmetic: numba kernels on float64 scalars and small arrays.

One source: each function below is decorated with
:func:`balance_sim.jit.kernel` and runs compiled, or interpreted with
``NUMBA_DISABLE_JIT=1``. The equations are those of
:mod:`balance_sim.robot.kinematic_inertial` (the estimator) and
:mod:`balance_sim.robot.ground_truth_observer`; the Python classes gather the
inputs, call a kernel and wrap its output in a
:class:`~balance_sim.robot.state.RobotState` (:func:`state_from_values`).

Conventions: a rotation is a row-major 9-tuple ``(r00, r01, r02, r10, ...,
r22)``, a vector a 3-tuple; quaternions are (w, x, y, z). The kernels call
only kernels of this module (numba's on-disk cache does not see a change in
another file's function), and use no ``fastmath``: IEEE arithmetic in the
order written.

Output: the ``values`` array of an estimate, :data:`VALUES_SIZE` floats:
base position (3), quaternion (4, w >= 0), rotation (9, row-major), linear
velocity (3), angular velocity (3, world axes), CoM (3), CoM velocity (3),
then the :data:`~balance_sim.robot.state.STATE_FRAMES`' positions (3 each)
and rotations (9 each), world frame, SI units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import kernel
from balance_sim.robot.pose import Pose
from balance_sim.robot.state import STATE_FRAMES, RobotState

Array = NDArray[np.float64]
Rot9 = tuple[float, float, float, float, float, float, float, float, float]
Vec3 = tuple[float, float, float]

#: Number of values before the frames in an estimate's array.
HEAD = 28
#: Number of frames in an estimate's array.
FRAMES = len(STATE_FRAMES)
#: Length of an estimate's array.
VALUES_SIZE = HEAD + 12 * FRAMES


@kernel
def quat_to_rot9(w: float, x: float, y: float, z: float) -> Rot9:
    """Return the rotation of the quaternion (w, x, y, z), normalised here."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    a, b, c, d = w / n, x / n, y / n, z / n
    return (
        1 - 2 * (c * c + d * d),
        2 * (b * c - a * d),
        2 * (b * d + a * c),
        2 * (b * c + a * d),
        1 - 2 * (b * b + d * d),
        2 * (c * d - a * b),
        2 * (b * d - a * c),
        2 * (c * d + a * b),
        1 - 2 * (b * b + c * c),
    )


@kernel
def rot9_to_quat(r: Rot9) -> tuple[float, float, float, float]:
    """Return the unit quaternion (w, x, y, z), w >= 0, of a rotation.

    Shepperd's method: divide by the largest of the four squared components
    (ties: the first of trace, r00, r11, r22), accurate for every rotation.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    tr = r00 + r11 + r22
    k, best = 0, tr
    if r00 > best:
        k, best = 1, r00
    if r11 > best:
        k, best = 2, r11
    if r22 > best:
        k = 3
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        n = -n
    return w / n, x / n, y / n, z / n


@kernel
def _mul(a: Rot9, b: Rot9) -> Rot9:
    """Return the product a @ b."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = b
    return (
        a0 * b0 + a1 * b3 + a2 * b6,
        a0 * b1 + a1 * b4 + a2 * b7,
        a0 * b2 + a1 * b5 + a2 * b8,
        a3 * b0 + a4 * b3 + a5 * b6,
        a3 * b1 + a4 * b4 + a5 * b7,
        a3 * b2 + a4 * b5 + a5 * b8,
        a6 * b0 + a7 * b3 + a8 * b6,
        a6 * b1 + a7 * b4 + a8 * b7,
        a6 * b2 + a7 * b5 + a8 * b8,
    )


@kernel
def _apply(a: Rot9, v: Vec3) -> Vec3:
    """Return a @ v."""
    x, y, z = v
    return (
        a[0] * x + a[1] * y + a[2] * z,
        a[3] * x + a[4] * y + a[5] * z,
        a[6] * x + a[7] * y + a[8] * z,
    )


@kernel
def _rotation(m: Array) -> Rot9:
    """Return the rotation block of a 3x3 or 4x4 matrix."""
    return (m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])


@kernel
def _transpose(m: Array) -> Rot9:
    """Return the transpose of the rotation block of a 3x3 or 4x4 matrix."""
    return (m[0, 0], m[1, 0], m[2, 0], m[0, 1], m[1, 1], m[2, 1], m[0, 2], m[1, 2], m[2, 2])


@kernel
def _translation(m: Array) -> Vec3:
    """Return the translation of a 4x4 homogeneous matrix."""
    return (m[0, 3], m[1, 3], m[2, 3])


@kernel
def _compose(
    out: Array,
    rot: Rot9,
    position: Vec3,
    velocity: Vec3,
    omega: Vec3,
    placements: Array,
    com: Array,
    com_velocity: Array,
) -> None:
    """Write an estimate's values from the base's pose and twist and the base-frame kinematics.

    With the base pose ``(p, R)`` and twist ``(v, w)``: CoM ``p + R c``, its
    velocity ``v + w x (R c) + R cdot``; each frame ``(p + R t_f, R R_f)``.
    """
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = rot
    px, py, pz = position
    vx, vy, vz = velocity
    ox, oy, oz = omega
    crx, cry, crz = _apply(rot, (com[0], com[1], com[2]))  # the CoM from the base, world axes
    dx, dy, dz = com_velocity[0], com_velocity[1], com_velocity[2]
    out[0], out[1], out[2] = px, py, pz
    out[3], out[4], out[5], out[6] = rot9_to_quat(rot)
    for k in range(9):
        out[7 + k] = rot[k]
    out[16], out[17], out[18] = vx, vy, vz
    out[19], out[20], out[21] = ox, oy, oz
    out[22], out[23], out[24] = px + crx, py + cry, pz + crz
    out[25] = vx + (oy * crz - oz * cry) + (r0 * dx + r1 * dy + r2 * dz)
    out[26] = vy + (oz * crx - ox * crz) + (r3 * dx + r4 * dy + r5 * dz)
    out[27] = vz + (ox * cry - oy * crx) + (r6 * dx + r7 * dy + r8 * dz)
    nf = placements.shape[0]
    for f in range(nf):
        h = placements[f]
        x, y, z = _apply(rot, _translation(h))
        k = HEAD + 3 * f
        out[k], out[k + 1], out[k + 2] = x + px, y + py, z + pz
        frame = _mul(rot, _rotation(h))
        k = HEAD + 3 * nf + 9 * f
        for j in range(9):
            out[k + j] = frame[j]


@kernel
def _cop_point(
    placement: Array, motion: Array, cx: float, cy: float, rot: Rot9
) -> tuple[Vec3, Vec3]:
    """Return ``(R p_c, R pdot_c)`` of a sole's CoP ``(cx, cy, 0)`` (sole frame).

    ``p_c`` is the CoP in the base frame, ``pdot_c`` its velocity relative
    to the base (the sole's ``linear + angular x arm``, base axes).
    """
    a0, a1, _, a3, a4, _, a6, a7, _ = _rotation(placement)
    sx, sy, sz = _translation(placement)
    lx, ly, lz, wx, wy, wz = motion[0], motion[1], motion[2], motion[3], motion[4], motion[5]
    arm_x = a0 * cx + a1 * cy  # sole centre -> CoP, base axes
    arm_y = a3 * cx + a4 * cy
    arm_z = a6 * cx + a7 * cy
    pdot = (
        lx + (wy * arm_z - wz * arm_y),
        ly + (wz * arm_x - wx * arm_z),
        lz + (wx * arm_y - wy * arm_x),
    )
    return _apply(rot, (sx + arm_x, sy + arm_y, sz + arm_z)), _apply(rot, pdot)


@kernel
def _weights(forces: Array, active: NDArray[np.bool_], threshold: float) -> tuple[Array, int]:
    """Return the active soles' weights ``(f_i - threshold) / sum``, and how many are active.

    Every active sole is loaded (``f_i > threshold``): the sum is positive.
    """
    n = forces.shape[0]
    weights = np.zeros(n)
    count = 0
    total = 0.0
    for i in range(n):
        if active[i]:
            count += 1
            weights[i] = forces[i] - threshold
            total += weights[i]
    for i in range(n):
        if active[i]:
            weights[i] = weights[i] / total
    return weights, count


@kernel
def kinematic_inertial(
    placements: Array,
    motions: Array,
    com: Array,
    com_velocity: Array,
    imu_quat: Array,
    gyro: Array,
    imu_in_base: Array,
    forces: Array,
    cops: Array,
    loaded: NDArray[np.bool_],
    threshold: float,
    anchors: Array,
    anchored: NDArray[np.bool_],
    reset: bool,
    origin: Array,
    prev: Array,
    dt: float,
    out: Array,
) -> None:
    """Write the kinematic-inertial estimate into ``out``; update the anchors in place.

    The steps of :class:`~balance_sim.robot.kinematic_inertial.KinematicInertialObserver`.

    World frame, SI units; S soles, F state frames (the soles first).

    Args:
        placements: (F, 4, 4) the state frames in the base frame.
        motions: (S, 6) the soles' velocities relative to the base, base axes.
        com: (3,) the CoM in the base frame.
        com_velocity: (3,) its velocity due to the joints, base axes.
        imu_quat: (4,) the IMU's orientation (w, x, y, z), world from IMU.
        gyro: (3,) the IMU's angular velocity, IMU axes.
        imu_in_base: (3, 3) base from IMU.
        forces: (S,) the soles' normal forces.
        cops: (S, 2) the soles' CoPs in their frames.
        loaded: (S,) whether each sole's force exceeds ``threshold``.
        threshold: The contact threshold.
        anchors: (S, 4, 4) in and out: each anchored sole's world pose.
        anchored: (S,) in and out: whether each sole has an anchor.
        reset: Fix the world frame and anchor the loaded soles afresh.
        origin: (3,) where reset puts the loaded soles' mean centre.
        prev: The previous estimate's values (read only without anchors).
        dt: Time since the previous estimate.
        out: The estimate's values (:data:`VALUES_SIZE`).
    """
    n = forces.shape[0]
    for i in range(n):
        if reset or not loaded[i]:  # a sole that lifted off forgets where it stood
            anchored[i] = False
    active = loaded if reset else anchored
    weights, count = _weights(forces, active, threshold)
    # 1. the orientation the IMU reports, world from base; the gyro in base axes
    imu = _mul(
        quat_to_rot9(imu_quat[0], imu_quat[1], imu_quat[2], imu_quat[3]), _transpose(imu_in_base)
    )
    gyro_base = _apply(_rotation(imu_in_base), (gyro[0], gyro[1], gyro[2]))
    # 2. its yaw replaced: the IMU's at reset, the anchors' through the soles' headings,
    # or the previous one integrated with the previous yaw rate
    if reset:
        rot = imu
    else:
        if count > 0:
            sin = cos = 0.0
            for i in range(n):
                if active[i]:
                    h = placements[i]
                    x, y, _ = _apply(imu, (h[0, 0], h[1, 0], h[2, 0]))  # the sole's x axis
                    delta = math.atan2(anchors[i, 1, 0], anchors[i, 0, 0]) - math.atan2(y, x)
                    sin += weights[i] * math.sin(delta)
                    cos += weights[i] * math.cos(delta)
            angle = math.atan2(sin, cos)
        else:
            angle = math.atan2(prev[10], prev[7]) + prev[21] * dt - math.atan2(imu[3], imu[0])
        c, s = math.cos(angle), math.sin(angle)
        rot = _mul((c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0), imu)
    omega = _apply(rot, gyro_base)
    ox, oy, oz = omega
    # 3.-4. position and velocity that keep the CoPs of the active soles still
    px = py = pz = vx = vy = vz = 0.0
    for i in range(n):
        if active[i]:
            wt = weights[i]
            cx, cy = cops[i, 0], cops[i, 1]
            rp, vp = _cop_point(placements[i], motions[i], cx, cy, rot)
            if not reset:  # anchor * c_i: where the CoP stays, world
                a = anchors[i]
                px += wt * ((a[0, 0] * cx + a[0, 1] * cy + a[0, 3]) - rp[0])
                py += wt * ((a[1, 0] * cx + a[1, 1] * cy + a[1, 3]) - rp[1])
                pz += wt * ((a[2, 0] * cx + a[2, 1] * cy + a[2, 3]) - rp[2])
            vx -= wt * ((oy * rp[2] - oz * rp[1]) + vp[0])
            vy -= wt * ((oz * rp[0] - ox * rp[2]) + vp[1])
            vz -= wt * ((ox * rp[1] - oy * rp[0]) + vp[2])
    if reset:
        mx = my = mz = 0.0
        for i in range(n):
            if active[i]:
                x, y, z = _apply(rot, _translation(placements[i]))
                mx, my, mz = mx + x, my + y, mz + z
        px, py, pz = origin[0] - mx / count, origin[1] - my / count, origin[2] - mz / count
    elif count == 0:  # no anchored sole: propagate with the last velocity
        vx, vy, vz = prev[16], prev[17], prev[18]
        px, py, pz = prev[0] + vx * dt, prev[1] + vy * dt, prev[2] + vz * dt
    # 5. CoM and frames
    _compose(out, rot, (px, py, pz), (vx, vy, vz), omega, placements, com, com_velocity)
    # a loaded sole without an anchor (it landed, or at reset) is anchored where it is now
    for i in range(n):
        if loaded[i] and not anchored[i]:
            k = HEAD + 3 * FRAMES + 9 * i
            for r in range(3):
                for j in range(3):
                    anchors[i, r, j] = out[k + 3 * r + j]
                anchors[i, r, 3] = out[HEAD + 3 * i + r]
            anchored[i] = True


@kernel
def ground_truth(
    base_quat: Array,
    base_position: Array,
    base_velocity: Array,
    gyro: Array,
    imu_in_base: Array,
    placements: Array,
    com: Array,
    com_velocity: Array,
    out: Array,
) -> None:
    """Write the state of a known base pose and velocity into ``out``.

    The base's angular velocity is the gyro's, rotated to world axes with
    the given orientation: ``w = R B g`` (``B`` base from IMU).
    """
    rot = quat_to_rot9(base_quat[0], base_quat[1], base_quat[2], base_quat[3])
    omega = _apply(rot, _apply(_rotation(imu_in_base), (gyro[0], gyro[1], gyro[2])))
    position = (base_position[0], base_position[1], base_position[2])
    velocity = (base_velocity[0], base_velocity[1], base_velocity[2])
    _compose(out, rot, position, velocity, omega, placements, com, com_velocity)


def state_from_values(
    t: float,
    values: Array,
    q: Array,
    qdot: Array,
    stance: tuple[str, ...],
    sole_forces: Mapping[str, float],
) -> RobotState:
    """Return the :class:`RobotState` whose base, CoM and frames are views of ``values``."""
    positions = values[HEAD : HEAD + 3 * FRAMES].reshape(FRAMES, 3)
    rotations = values[HEAD + 3 * FRAMES : VALUES_SIZE].reshape(FRAMES, 3, 3)
    return RobotState(
        t=t,
        base_position=values[0:3],
        base_quat=values[3:7],
        base_rotation=values[7:16].reshape(3, 3),
        base_linear_velocity=values[16:19],
        base_angular_velocity=values[19:22],
        q=np.array(q, dtype=float),
        qdot=np.array(qdot, dtype=float),
        com=values[22:25],
        com_velocity=values[25:28],
        frames={n: Pose(positions[i], rotations[i]) for i, n in enumerate(STATE_FRAMES)},
        stance=stance,
        sole_forces=dict(sole_forces),
    )
