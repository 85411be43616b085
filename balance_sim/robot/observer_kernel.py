"""The kinematic-inertial observer's per-tick arithmetic as one compiled call (numba).

:meth:`balance_sim.robot.observer.KinematicInertialObserver.update` turns the
base-frame kinematics, the IMU, the soles' forces and CoPs and the anchors into
the state's values: about 400 floating-point operations, which on Python
floats cost ~25 us of interpreter time. :func:`update_values` does the same
operations, in the same order, in plain code compiled by numba (no
``fastmath``: IEEE arithmetic as Python's, so the same floats; checked in
tests/robot/test_observer.py against the Python path).

Inputs are packed in one array (one argument to unbox instead of a dozen),
laid out by the ``WS_*`` offsets below; the output is the state's array in
:func:`balance_sim.robot.observer._compose_state`'s layout.

numba is optional: :func:`load` returns None when it is missing (or cannot
compile), and the observer then runs its Python path. The compiled function
is cached on disk next to this module (``cache=True``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import njit
from balance_sim.robot.pose import rot9_to_quat

Array = NDArray[np.float64]

#: Offsets in the input workspace: the four frames' placements in the base
#: (4 x 4 homogeneous each, STATE_FRAMES order; the soles first), the soles'
#: velocities relative to the base (2 x 6: linear then angular, base axes),
#: CoM and its velocity in the base, the IMU quaternion (w, x, y, z) and gyro,
#: base-from-IMU and its transpose (row-major 9 each), the anchors (2 x 13:
#: rotation 9, position 3, yaw), the soles' normal forces (2), CoPs (2 x 2:
#: x, y in the sole frame), anchored flags (2: 1.0 or 0.0), the contact
#: threshold and the time step since the previous state.
WS_P, WS_M, WS_COM, WS_VCOM, WS_QUAT, WS_GYRO = 0, 64, 76, 79, 82, 86
WS_IMU_B, WS_IMU_BT, WS_ANC, WS_FZ, WS_COP, WS_ANCHORED = 89, 98, 107, 133, 135, 139
WS_THR, WS_DT = 141, 142
WS_SIZE = 143
#: Values before the frames in the state's array, and the number of frames.
HEAD, FRAMES = 28, 4


def update_values(ws: Array, prev: Array, q: Array, qdot: Array, out: Array) -> None:
    """Write the state's values into ``out`` (see the module doc).

    The equations of :class:`~balance_sim.robot.observer.KinematicInertialObserver`
    (its update, with the anchored soles, or the propagation without any).

    Args:
        ws: The input workspace (``WS_*`` layout).
        prev: The previous state's array (for the propagation without anchors).
        q: Joint angles, rad.
        qdot: Joint velocities, rad/s.
        out: The new state's array, ``HEAD + 12 * FRAMES + 2 * len(q)`` long.
    """
    # the IMU's rotation (quat_to_rot9, normalised), then world-from-base
    w, x, y, z = ws[WS_QUAT], ws[WS_QUAT + 1], ws[WS_QUAT + 2], ws[WS_QUAT + 3]
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    q0 = 1 - 2 * (y * y + z * z)
    q1 = 2 * (x * y - w * z)
    q2 = 2 * (x * z + w * y)
    q3 = 2 * (x * y + w * z)
    q4 = 1 - 2 * (x * x + z * z)
    q5 = 2 * (y * z - w * x)
    q6 = 2 * (x * z - w * y)
    q7 = 2 * (y * z + w * x)
    q8 = 1 - 2 * (x * x + y * y)
    b = WS_IMU_BT
    t0, t1, t2 = ws[b], ws[b + 1], ws[b + 2]
    t3, t4, t5 = ws[b + 3], ws[b + 4], ws[b + 5]
    t6, t7, t8 = ws[b + 6], ws[b + 7], ws[b + 8]
    i0 = q0 * t0 + q1 * t3 + q2 * t6
    i1 = q0 * t1 + q1 * t4 + q2 * t7
    i2 = q0 * t2 + q1 * t5 + q2 * t8
    i3 = q3 * t0 + q4 * t3 + q5 * t6
    i4 = q3 * t1 + q4 * t4 + q5 * t7
    i5 = q3 * t2 + q4 * t5 + q5 * t8
    i6 = q6 * t0 + q7 * t3 + q8 * t6
    i7 = q6 * t1 + q7 * t4 + q8 * t7
    i8 = q6 * t2 + q7 * t5 + q8 * t8
    # the gyro's rate in base axes
    b = WS_IMU_B
    ga, gb, gc = ws[WS_GYRO], ws[WS_GYRO + 1], ws[WS_GYRO + 2]
    gx = ws[b] * ga + ws[b + 1] * gb + ws[b + 2] * gc
    gy = ws[b + 3] * ga + ws[b + 4] * gb + ws[b + 5] * gc
    gz = ws[b + 6] * ga + ws[b + 7] * gb + ws[b + 8] * gc

    w0 = w1 = 0.0
    n_anchored = 0
    for i in range(2):
        if ws[WS_ANCHORED + i] != 0.0:
            n_anchored += 1
    if n_anchored > 0:
        thr = ws[WS_THR]
        raw0 = raw1 = 0.0
        total = 0.0
        if ws[WS_ANCHORED] != 0.0:
            f = ws[WS_FZ] - thr
            raw0 = f if f > 0.0 else 0.0
            total += raw0
        if ws[WS_ANCHORED + 1] != 0.0:
            f = ws[WS_FZ + 1] - thr
            raw1 = f if f > 0.0 else 0.0
            total += raw1
        if total <= 0.0:
            w0 = w1 = 1.0 / n_anchored
        else:
            w0, w1 = raw0 / total, raw1 / total
        sin = cos = 0.0
        for i in range(2):
            if ws[WS_ANCHORED + i] == 0.0:
                continue
            wt = w0 if i == 0 else w1
            p = WS_P + 16 * i  # the sole's placement (frame i)
            x0, x1, x2 = ws[p], ws[p + 4], ws[p + 8]  # its x axis, base
            heading = math.atan2(i3 * x0 + i4 * x1 + i5 * x2, i0 * x0 + i1 * x1 + i2 * x2)
            delta = ws[WS_ANC + 13 * i + 12] - heading
            sin += wt * math.sin(delta)
            cos += wt * math.cos(delta)
        angle = math.atan2(sin, cos)
    else:
        dt = ws[WS_DT]
        yaw = math.atan2(prev[10], prev[7]) + prev[21] * dt
        angle = yaw - math.atan2(i3, i0)
    c, s = math.cos(angle), math.sin(angle)
    z0, z1, z2, z3, z4, z5, z6, z7, z8 = c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0
    r0 = z0 * i0 + z1 * i3 + z2 * i6
    r1 = z0 * i1 + z1 * i4 + z2 * i7
    r2 = z0 * i2 + z1 * i5 + z2 * i8
    r3 = z3 * i0 + z4 * i3 + z5 * i6
    r4 = z3 * i1 + z4 * i4 + z5 * i7
    r5 = z3 * i2 + z4 * i5 + z5 * i8
    r6 = z6 * i0 + z7 * i3 + z8 * i6
    r7 = z6 * i1 + z7 * i4 + z8 * i7
    r8 = z6 * i2 + z7 * i5 + z8 * i8
    ox = r0 * gx + r1 * gy + r2 * gz
    oy = r3 * gx + r4 * gy + r5 * gz
    oz = r6 * gx + r7 * gy + r8 * gz
    if n_anchored > 0:
        px = py = pz = vx = vy = vz = 0.0
        for i in range(2):
            if ws[WS_ANCHORED + i] == 0.0:
                continue
            wt = w0 if i == 0 else w1
            cx, cy = ws[WS_COP + 2 * i], ws[WS_COP + 2 * i + 1]
            p = WS_P + 16 * i
            a0, a1, sx = ws[p], ws[p + 1], ws[p + 3]
            a3, a4, sy = ws[p + 4], ws[p + 5], ws[p + 7]
            a6, a7, sz = ws[p + 8], ws[p + 9], ws[p + 11]
            m = WS_M + 6 * i
            lx, ly, lz = ws[m], ws[m + 1], ws[m + 2]
            wx, wy, wz = ws[m + 3], ws[m + 4], ws[m + 5]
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
            k = WS_ANC + 13 * i  # anchor * c_i: world, where the CoP point stays
            b0, b1, b3, b4, b6, b7 = ws[k], ws[k + 1], ws[k + 3], ws[k + 4], ws[k + 6], ws[k + 7]
            ax, ay, az = ws[k + 9], ws[k + 10], ws[k + 11]
            px += wt * ((b0 * cx + b1 * cy + ax) - rp0)
            py += wt * ((b3 * cx + b4 * cy + ay) - rp1)
            pz += wt * ((b6 * cx + b7 * cy + az) - rp2)
            vx -= wt * ((oy * rp2 - oz * rp1) + vp0)
            vy -= wt * ((oz * rp0 - ox * rp2) + vp1)
            vz -= wt * ((ox * rp1 - oy * rp0) + vp2)
    else:
        dt = ws[WS_DT]
        vx, vy, vz = prev[16], prev[17], prev[18]
        px, py, pz = prev[0] + vx * dt, prev[1] + vy * dt, prev[2] + vz * dt

    # the state (_compose_state's values, same order of operations)
    cx, cy, cz = ws[WS_COM], ws[WS_COM + 1], ws[WS_COM + 2]
    crx = r0 * cx + r1 * cy + r2 * cz
    cry = r3 * cx + r4 * cy + r5 * cz
    crz = r6 * cx + r7 * cy + r8 * cz
    dx, dy, dz = ws[WS_VCOM], ws[WS_VCOM + 1], ws[WS_VCOM + 2]
    out[0], out[1], out[2] = px, py, pz
    out[3], out[4], out[5], out[6] = _rot9_to_quat((r0, r1, r2, r3, r4, r5, r6, r7, r8))
    out[7], out[8], out[9] = r0, r1, r2
    out[10], out[11], out[12] = r3, r4, r5
    out[13], out[14], out[15] = r6, r7, r8
    out[16], out[17], out[18] = vx, vy, vz
    out[19], out[20], out[21] = ox, oy, oz
    out[22], out[23], out[24] = px + crx, py + cry, pz + crz
    out[25] = vx + (oy * crz - oz * cry) + (r0 * dx + r1 * dy + r2 * dz)
    out[26] = vy + (oz * crx - ox * crz) + (r3 * dx + r4 * dy + r5 * dz)
    out[27] = vz + (ox * cry - oy * crx) + (r6 * dx + r7 * dy + r8 * dz)
    for f in range(FRAMES):
        p = WS_P + 16 * f
        a0, a1, a2, ax = ws[p], ws[p + 1], ws[p + 2], ws[p + 3]
        a3, a4, a5, ay = ws[p + 4], ws[p + 5], ws[p + 6], ws[p + 7]
        a6, a7, a8, az = ws[p + 8], ws[p + 9], ws[p + 10], ws[p + 11]
        k = HEAD + 3 * f
        out[k] = r0 * ax + r1 * ay + r2 * az + px
        out[k + 1] = r3 * ax + r4 * ay + r5 * az + py
        out[k + 2] = r6 * ax + r7 * ay + r8 * az + pz
        k = HEAD + 3 * FRAMES + 9 * f
        out[k] = r0 * a0 + r1 * a3 + r2 * a6
        out[k + 1] = r0 * a1 + r1 * a4 + r2 * a7
        out[k + 2] = r0 * a2 + r1 * a5 + r2 * a8
        out[k + 3] = r3 * a0 + r4 * a3 + r5 * a6
        out[k + 4] = r3 * a1 + r4 * a4 + r5 * a7
        out[k + 5] = r3 * a2 + r4 * a5 + r5 * a8
        out[k + 6] = r6 * a0 + r7 * a3 + r8 * a6
        out[k + 7] = r6 * a1 + r7 * a4 + r8 * a7
        out[k + 8] = r6 * a2 + r7 * a5 + r8 * a8
    k = HEAD + 12 * FRAMES
    nj = len(q)
    for j in range(nj):
        out[k + j] = q[j]
        out[k + nj + j] = qdot[j]


#: What :func:`update_values` calls for the base's quaternion: the pose module's
#: own float function, or its compiled form once :func:`load` has compiled it
#: (numba binds globals when it compiles).
_rot9_to_quat = rot9_to_quat


_KERNEL: Callable[[Array, Array, Array, Array, Array], None] | None = None
_TRIED = False


def load() -> Callable[[Array, Array, Array, Array, Array], None] | None:
    """Return :func:`update_values` compiled by numba, or None (no numba, or it failed)."""
    global _KERNEL, _TRIED, _rot9_to_quat
    if _TRIED:
        return _KERNEL
    _TRIED = True
    try:
        jitted = njit(rot9_to_quat, update_values)
        if jitted is None:
            return None
        _rot9_to_quat, kernel = jitted
        # compile (or load from the cache) now, on a case whose answer is known: the
        # base at rest at the identity, one anchored sole at the origin, all frames there
        ws = np.zeros(WS_SIZE)
        for f in range(FRAMES):
            ws[WS_P + 16 * f : WS_P + 16 * f + 16] = np.eye(4).ravel()
        ws[WS_QUAT] = 1.0
        ws[WS_IMU_B : WS_IMU_B + 9] = ws[WS_IMU_BT : WS_IMU_BT + 9] = np.eye(3).ravel()
        ws[WS_ANC : WS_ANC + 9] = np.eye(3).ravel()
        ws[WS_FZ], ws[WS_ANCHORED], ws[WS_THR] = 100.0, 1.0, 20.0
        out = np.full(HEAD + 12 * FRAMES + 2, np.nan)
        kernel(ws, np.zeros(HEAD), np.ones(1), np.zeros(1), out)
        expected = np.zeros_like(out)
        expected[3] = 1.0  # the quaternion's w
        expected[[7, 11, 15]] = 1.0  # the base rotation
        for f in range(FRAMES):
            expected[HEAD + 3 * FRAMES + 9 * f : HEAD + 3 * FRAMES + 9 * f + 9] = np.eye(3).ravel()
        expected[-2] = 1.0  # q
        if not np.array_equal(out, expected):
            return None
        _KERNEL = kernel
    except Exception:  # a broken numba install or a compile error: the Python path
        _KERNEL = None
    return _KERNEL
