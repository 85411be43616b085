"""The sensing step's arithmetic: numba kernels on small float64 arrays.

One source: each function is decorated with :func:`balance_sim.jit.kernel`
and runs compiled, or interpreted with ``NUMBA_DISABLE_JIT=1``. The
equations are those of :mod:`balance_sim.robot.sensing` (the links' weight
removed, the soles' centres of pressure) and
:mod:`balance_sim.robot.stance_acceleration` (the IMU's acceleration from
the stance soles); the classes there gather the inputs and keep the state.
The kernels call only kernels of this module (numba's on-disk cache does not
see a change in another file's function) and use no ``fastmath``.

Shapes: ``placements`` (n, 4, 4) homogeneous poses in the base frame,
``motions`` (n, 6) velocities relative to the base (linear, angular; base
axes), wrenches (2, n, 3) (forces, torques about the contact sites).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import kernel

Array = NDArray[np.float64]


@kernel
def compensate(
    raw: Array,
    world_from_base: Array,
    placements: Array,
    rows: NDArray[np.int64],
    mass: Array,
    com: Array,
    gravity: Array,
    out: Array,
) -> None:
    """Write ``raw`` without the links' weight into ``out``, (2, n, 3), contact frames.

    Contact ``i``'s frame is ``R_c = world_from_base @ placements[i, :3, :3]``,
    its link is ``l = rows[i]`` and its weight in the contact's axes is ``m_l
    R_c^T g``: ``f = f_r - m_l R_c^T g``, ``t = t_r - com_l x (m_l R_c^T g)``
    (``com_l`` the link's centre of mass in the contact frame, m).
    """
    # g_c = R_c^T g = P^T (W^T g), P the contact in the base, W the base in the world
    gb0 = world_from_base[0, 0] * gravity[0] + world_from_base[1, 0] * gravity[1]
    gb0 += world_from_base[2, 0] * gravity[2]
    gb1 = world_from_base[0, 1] * gravity[0] + world_from_base[1, 1] * gravity[1]
    gb1 += world_from_base[2, 1] * gravity[2]
    gb2 = world_from_base[0, 2] * gravity[0] + world_from_base[1, 2] * gravity[1]
    gb2 += world_from_base[2, 2] * gravity[2]
    for i in range(out.shape[1]):
        p = placements[i]
        link = rows[i]
        m = mass[link]
        wx = m * (p[0, 0] * gb0 + p[1, 0] * gb1 + p[2, 0] * gb2)
        wy = m * (p[0, 1] * gb0 + p[1, 1] * gb1 + p[2, 1] * gb2)
        wz = m * (p[0, 2] * gb0 + p[1, 2] * gb1 + p[2, 2] * gb2)
        cx, cy, cz = com[link, 0], com[link, 1], com[link, 2]
        out[0, i, 0] = raw[0, i, 0] - wx
        out[0, i, 1] = raw[0, i, 1] - wy
        out[0, i, 2] = raw[0, i, 2] - wz
        out[1, i, 0] = raw[1, i, 0] - (cy * wz - cz * wy)
        out[1, i, 1] = raw[1, i, 1] - (cz * wx - cx * wz)
        out[1, i, 2] = raw[1, i, 2] - (cx * wy - cy * wx)


@kernel
def centres_of_pressure(
    wrenches: Array, threshold: float, cops: Array, loaded: NDArray[np.bool_]
) -> None:
    """Write each sole's CoP ``(-t_y, t_x) / f_z`` (m, its frame) and whether ``f_z > threshold``.

    An unloaded sole's CoP is its origin.
    """
    for i in range(cops.shape[0]):
        fz = wrenches[0, i, 2]
        loaded[i] = fz > threshold
        if loaded[i]:
            cops[i, 0] = -wrenches[1, i, 1] / fz
            cops[i, 1] = wrenches[1, i, 0] / fz
        else:
            cops[i, 0] = 0.0
            cops[i, 1] = 0.0


@kernel
def stance_velocities(
    placements: Array,
    motions: Array,
    cops: Array,
    rates: Array,
    imu_position: Array,
    out: Array,
) -> None:
    """Write each sole's IMU velocity ``v = w x (p_imu - c) - u`` (base axes, m/s), (n, 3).

    ``c`` the sole's point at its CoP ``cops[i]`` (its frame, m; the sole's
    origin for (0, 0)), ``u = pdot_s + w_s x (c - p_s)`` that point's velocity
    relative to the base, ``w = rates[i]`` the base's rate, rad/s.
    """
    for i in range(out.shape[0]):
        p = placements[i]
        lx, ly = cops[i, 0], cops[i, 1]
        # the CoP's offset from the sole's origin, base axes
        dx = p[0, 0] * lx + p[0, 1] * ly
        dy = p[1, 0] * lx + p[1, 1] * ly
        dz = p[2, 0] * lx + p[2, 1] * ly
        sx, sy, sz = motions[i, 3], motions[i, 4], motions[i, 5]
        ux = motions[i, 0] + (sy * dz - sz * dy)
        uy = motions[i, 1] + (sz * dx - sx * dz)
        uz = motions[i, 2] + (sx * dy - sy * dx)
        rx = imu_position[0] - (p[0, 3] + dx)
        ry = imu_position[1] - (p[1, 3] + dy)
        rz = imu_position[2] - (p[2, 3] + dz)
        wx, wy, wz = rates[i, 0], rates[i, 1], rates[i, 2]
        out[i, 0] = (wy * rz - wz * ry) - ux
        out[i, 1] = (wz * rx - wx * rz) - uy
        out[i, 2] = (wx * ry - wy * rx) - uz


@kernel
def stance_acceleration(
    now: Array,
    previous: Array,
    rates: Array,
    weights: Array,
    dt: float,
) -> tuple[float, float, float]:
    """Return ``sum_i weights[i] ((now_i - previous_i) / dt + w_i x now_i)``, base axes, m/s^2.

    ``now``, ``previous``: each sole's IMU velocity this tick and the last
    (n, 3); ``rates``: the base's rate each was taken with, (n, 3), rad/s.
    """
    ax = ay = az = 0.0
    for i in range(now.shape[0]):
        vx, vy, vz = now[i, 0], now[i, 1], now[i, 2]
        wx, wy, wz = rates[i, 0], rates[i, 1], rates[i, 2]
        ax += weights[i] * ((vx - previous[i, 0]) / dt + (wy * vz - wz * vy))
        ay += weights[i] * ((vy - previous[i, 1]) / dt + (wz * vx - wx * vz))
        az += weights[i] * ((vz - previous[i, 2]) / dt + (wx * vy - wy * vx))
    return ax, ay, az


@kernel
def stance_step(
    placements: Array,
    motions: Array,
    cops: Array,
    flat: NDArray[np.bool_],
    gyro: Array,
    has_gyro: bool,
    imu_position: Array,
    forces: Array,
    threshold: float,
    dt: float,
    previous: Array,
    has_previous: bool,
) -> tuple[float, float, float]:
    """Return the stance's ``R^T xddot`` (base axes, m/s^2); write this tick's velocities.

    :mod:`balance_sim.robot.stance_acceleration`'s update: sole ``i`` turns
    the base at ``-w_s`` (its rate relative to the base) when ``flat[i]``, at
    ``gyro`` otherwise (at ``-w_s`` too without ``has_gyro``); ``previous``
    (2, n, 3) holds each sole's IMU velocity with either rate (kinematic
    first) and is overwritten with this tick's.
    The weights are ``max(f_i - threshold, 0)``, normalised; zero is returned
    without a loaded sole, without ``has_previous`` or with ``dt <= 0``.
    """
    n = cops.shape[0]
    kin_rates = np.empty((n, 3))
    gyro_rates = np.empty((n, 3))
    for i in range(n):
        for k in range(3):
            kin_rates[i, k] = -motions[i, 3 + k]
            gyro_rates[i, k] = gyro[k] if has_gyro else -motions[i, 3 + k]
    now = np.empty((2, n, 3))
    stance_velocities(placements, motions, cops, kin_rates, imu_position, now[0])
    stance_velocities(placements, motions, cops, gyro_rates, imu_position, now[1])
    weights = np.empty(n)
    total = 0.0
    for i in range(n):
        weights[i] = max(forces[i] - threshold, 0.0)
        total += weights[i]
    use = total > 0.0 and has_previous and dt > 0.0
    rates = np.empty((n, 3))
    pick_now = np.empty((n, 3))
    pick_previous = np.empty((n, 3))
    for i in range(n):
        j = 0 if flat[i] else 1
        weights[i] = weights[i] / total if total > 0.0 else 0.0
        for k in range(3):
            rates[i, k] = kin_rates[i, k] if flat[i] else gyro_rates[i, k]
            pick_now[i, k] = now[j, i, k]
            pick_previous[i, k] = previous[j, i, k]
    previous[:] = now
    if not use:
        return 0.0, 0.0, 0.0
    return stance_acceleration(pick_now, pick_previous, rates, weights, dt)


@kernel
def pivot_edges(
    placements: Array,
    cops: Array,
    loaded: NDArray[np.bool_],
    half_sizes: Array,
    margin: float,
    line_tolerance: float,
    pivot: NDArray[np.bool_],
) -> None:
    """Write which loaded soles sit on an edge the body can pivot about (``pivot``, (n,)).

    A CoP within ``margin`` of a side of its rectangle (``half_sizes[i]``:
    half length, half width, m) puts its sole on that edge (a line of the
    sole plane). One loaded sole can pivot about any of its edges. Two loaded
    soles are one rigid body with the legs (position-controlled joints): it
    can pivot only about a line that is an edge of both (e.g. both heels, the
    feet side by side: the points of either edge, and that point plus 0.24 m
    along it, within ``line_tolerance`` of the other's line); a CoP on an
    inner or outer side edge, or one sole on an edge and the other not,
    leaves both flat. ``placements``: the soles in the base, (n, 4, 4);
    ``cops``: their CoPs, sole frames, m, (n, 2); ``loaded``: (n,).
    """
    n = cops.shape[0]
    # up to two edges per sole: a point and a unit direction, base frame
    points = np.zeros((n, 2, 3))
    along = np.zeros((n, 2, 3))
    count = np.zeros(n, dtype=np.int64)
    stance = 0
    for i in range(n):
        pivot[i] = False
        if not loaded[i]:
            continue
        stance += 1
        p = placements[i]
        for axis in range(2):
            half = half_sizes[i, axis]
            c = cops[i, axis]
            if abs(c) > half - margin:
                corner = half if c >= 0.0 else -half
                e = count[i]
                for r in range(3):
                    points[i, e, r] = p[r, 3] + p[r, axis] * corner
                    along[i, e, r] = p[r, 1 - axis]
                count[i] += 1
    if stance == 1:
        for i in range(n):
            if loaded[i]:
                pivot[i] = count[i] > 0
    elif stance == 2:
        a, b = -1, -1
        for i in range(n):
            if loaded[i]:
                if a < 0:
                    a = i
                else:
                    b = i
        same = False
        for ea in range(count[a]):
            for eb in range(count[b]):
                ok = True
                for step in range(2):
                    gap = np.empty(3)
                    for r in range(3):
                        gap[r] = points[b, eb, r] + 0.24 * step * along[b, eb, r] - points[a, ea, r]
                    dot = gap[0] * along[a, ea, 0] + gap[1] * along[a, ea, 1]
                    dot += gap[2] * along[a, ea, 2]
                    off = 0.0
                    for r in range(3):
                        d = gap[r] - dot * along[a, ea, r]
                        off += d * d
                    if np.sqrt(off) > line_tolerance:
                        ok = False
                same = same or ok
        pivot[a] = same
        pivot[b] = same


@kernel
def flat_rate_and_up(
    placements: Array,
    rates: Array,
    flat: NDArray[np.bool_],
    up_in_sole: Array,
) -> tuple[float, float, float, float, float, float]:
    """Return the flat soles' mean ``-w_s`` and their unit mean up, both base axes.

    ``w_s = rates[i]`` (rad/s): a sole's angular velocity relative to the
    base, so ``-w_s`` is the base's rate while that sole is flat on the
    floor; the up direction: ``sum_s R_bs u`` normalised (``u`` the floor's
    up in a flat sole's axes). Call with at least one flat sole.
    """
    wx = wy = wz = 0.0
    ux = uy = uz = 0.0
    count = 0
    for i in range(flat.shape[0]):
        if flat[i]:
            count += 1
            wx -= rates[i, 0]
            wy -= rates[i, 1]
            wz -= rates[i, 2]
            p = placements[i]
            ux += p[0, 0] * up_in_sole[0] + p[0, 1] * up_in_sole[1] + p[0, 2] * up_in_sole[2]
            uy += p[1, 0] * up_in_sole[0] + p[1, 1] * up_in_sole[1] + p[1, 2] * up_in_sole[2]
            uz += p[2, 0] * up_in_sole[0] + p[2, 1] * up_in_sole[1] + p[2, 2] * up_in_sole[2]
    norm = np.sqrt(ux * ux + uy * uy + uz * uz)
    return wx / count, wy / count, wz / count, ux / norm, uy / norm, uz / norm


@kernel
def hold_frozen(
    raw: Array,
    rows: NDArray[np.int64],
    last_raw: Array,
    last_out: Array,
    last_valid: NDArray[np.bool_],
    out: Array,
) -> None:
    """Give a reading equal to its sensor's previous one its previous output; remember both.

    ``raw`` (n, 2, 3) the readings of the sensors ``rows``; ``out`` (2, n, 3)
    their outputs; ``last_raw`` (N, 2, 3), ``last_out`` (2, N, 3) and
    ``last_valid`` (N,) each sensor's previous, by sensor index. Equal: every
    component ``==`` (a NaN never equals).
    """
    for i in range(raw.shape[0]):
        s = rows[i]
        same = last_valid[s]
        for a in range(2):
            for k in range(3):
                same = same and raw[i, a, k] == last_raw[s, a, k]
        for a in range(2):
            for k in range(3):
                if same:
                    out[a, i, k] = last_out[a, s, k]
                last_raw[s, a, k] = raw[i, a, k]
                last_out[a, s, k] = out[a, i, k]
        last_valid[s] = True


@kernel
def attitude_step(
    rotation: Array,
    bias: Array,
    gyro: Array,
    accelerometer: Array,
    gain: float,
    bias_gain: float,
    gravity: float,
    dt: float,
) -> None:
    """Advance the complementary filter by ``dt`` s: ``rotation`` and ``bias`` in place.

    :class:`balance_sim.robot.attitude.AttitudeFilter`'s update: ``w = g - b``;
    with ``u`` the accelerometer's direction when its norm is within
    ``(0.5, 2) gravity``, ``e = u x v`` (``v = R^T e_z``, the third row of
    ``R``), ``w += gain e`` and ``b -= bias_gain dt e``; then ``R <- R exp([w]
    dt)`` (Rodrigues). A non-finite gyro leaves both unchanged.
    """
    wx, wy, wz = gyro[0], gyro[1], gyro[2]
    if not (np.isfinite(wx) and np.isfinite(wy) and np.isfinite(wz)):
        return
    wx -= bias[0]
    wy -= bias[1]
    wz -= bias[2]
    ax, ay, az = accelerometer[0], accelerometer[1], accelerometer[2]
    norm = np.sqrt(ax * ax + ay * ay + az * az)
    if 0.5 * gravity < norm < 2.0 * gravity:  # False for a NaN
        ax, ay, az = ax / norm, ay / norm, az / norm
        vx, vy, vz = rotation[2, 0], rotation[2, 1], rotation[2, 2]
        ex, ey, ez = ay * vz - az * vy, az * vx - ax * vz, ax * vy - ay * vx
        wx += gain * ex
        wy += gain * ey
        wz += gain * ez
        bias[0] -= bias_gain * dt * ex
        bias[1] -= bias_gain * dt * ey
        bias[2] -= bias_gain * dt * ez
    x, y, z = wx * dt, wy * dt, wz * dt
    theta = np.sqrt(x * x + y * y + z * z)
    if theta < 1e-9:
        s, c = 1.0, 0.5
    else:
        s, c = np.sin(theta) / theta, (1.0 - np.cos(theta)) / (theta * theta)
    # exp([x]) = I + s K + c K^2, K = [x]x, K^2 = x x^T - theta^2 I
    e = np.empty((3, 3))
    e[0, 0] = 1.0 + c * (x * x - theta * theta)
    e[1, 1] = 1.0 + c * (y * y - theta * theta)
    e[2, 2] = 1.0 + c * (z * z - theta * theta)
    e[0, 1], e[1, 0] = -s * z + c * x * y, s * z + c * x * y
    e[0, 2], e[2, 0] = s * y + c * x * z, -s * y + c * x * z
    e[1, 2], e[2, 1] = -s * x + c * y * z, s * x + c * y * z
    turned = np.empty((3, 3))
    for r in range(3):
        for col in range(3):
            turned[r, col] = (
                rotation[r, 0] * e[0, col] + rotation[r, 1] * e[1, col] + rotation[r, 2] * e[2, col]
            )
    rotation[:] = turned


@kernel
def sole_contacts(
    raw: Array,
    world_from_base: Array,
    placements: Array,
    rows: NDArray[np.int64],
    mass: Array,
    com: Array,
    gravity: Array,
    threshold: float,
    half_sizes: Array,
    margin: float,
    line_tolerance: float,
    excluded: NDArray[np.bool_],
    cops: Array,
    flat: NDArray[np.bool_],
) -> None:
    """Write the soles' CoPs (``cops``, (n, 2), m, their frames) and which stand flat (``flat``).

    ``raw`` (n, 2, 3): the soles' readings (forces, torques), sole ``i`` of
    link ``rows[i]``, without its link's weight as :func:`compensate` (the
    soles' placements the first rows of ``placements``); the CoPs as
    :func:`centres_of_pressure`; a sole is flat when loaded, not on an edge
    (:func:`pivot_edges`, ``half_sizes`` (N, 2) by link) and not ``excluded``.
    """
    n = cops.shape[0]
    readings = np.empty((2, n, 3))
    half = np.empty((n, 2))
    for i in range(n):
        for a in range(2):
            half[i, a] = half_sizes[rows[i], a]
            for k in range(3):
                readings[a, i, k] = raw[i, a, k]
    wrenches = np.empty((2, n, 3))
    compensate(readings, world_from_base, placements, rows, mass, com, gravity, wrenches)
    loaded = np.empty(n, dtype=np.bool_)
    centres_of_pressure(wrenches, threshold, cops, loaded)
    pivot = np.empty(n, dtype=np.bool_)
    pivot_edges(placements, cops, loaded, half, margin, line_tolerance, pivot)
    for i in range(n):
        flat[i] = loaded[i] and not pivot[i] and not excluded[i]


@kernel
def gyro_bias_and_up(
    placements: Array,
    motions: Array,
    turns: Array,
    has_turns: bool,
    dt: float,
    flat: NDArray[np.bool_],
    up_in_sole: Array,
    gyro: Array,
    imu_in_base: Array,
    accelerometer: Array,
    moving: Array,
    rate: float,
    stance_tilt: bool,
    gravity: float,
    bias: Array,
) -> tuple[float, float, float]:
    """Return the attitude filter's up reading (IMU axes, m/s^2); learn the gyro's bias in place.

    :mod:`balance_sim.robot.sensing`'s step 1: the up is ``a - B^T m`` (``a``
    the accelerometer, ``m`` the stance's acceleration in base axes, ``B``
    base from IMU). With a flat sole (:func:`flat_rate_and_up`: ``w`` their
    mean ``-w_s``, ``u`` their mean up, base axes): ``gap = g - B^T w``, when
    finite ``bias += rate (gap - bias)``; with ``stance_tilt`` the up is
    ``gravity B^T u``. A sole's rate ``w_s`` is its mean over the tick,
    ``vee(A - A^T) / (2 dt)`` of its turn ``A = turns[i]`` in the base (n, 3,
    3), or without ``has_turns`` its rate now, ``motions[i, 3:]``.
    """
    n = flat.shape[0]
    rates = np.empty((n, 3))
    two_dt = 2.0 * dt
    for i in range(n):
        if has_turns:
            a = turns[i]
            rates[i, 0] = (a[2, 1] - a[1, 2]) / two_dt
            rates[i, 1] = (a[0, 2] - a[2, 0]) / two_dt
            rates[i, 2] = (a[1, 0] - a[0, 1]) / two_dt
        else:
            for k in range(3):
                rates[i, k] = motions[i, 3 + k]
    b = imu_in_base
    m0, m1, m2 = moving[0], moving[1], moving[2]
    ax = accelerometer[0] - (b[0, 0] * m0 + b[1, 0] * m1 + b[2, 0] * m2)
    ay = accelerometer[1] - (b[0, 1] * m0 + b[1, 1] * m1 + b[2, 1] * m2)
    az = accelerometer[2] - (b[0, 2] * m0 + b[1, 2] * m1 + b[2, 2] * m2)
    any_flat = False
    for i in range(flat.shape[0]):
        any_flat = any_flat or flat[i]
    if not any_flat:
        return ax, ay, az
    wx, wy, wz, ux, uy, uz = flat_rate_and_up(placements, rates, flat, up_in_sole)
    gx = gyro[0] - (b[0, 0] * wx + b[1, 0] * wy + b[2, 0] * wz)
    gy = gyro[1] - (b[0, 1] * wx + b[1, 1] * wy + b[2, 1] * wz)
    gz = gyro[2] - (b[0, 2] * wx + b[1, 2] * wy + b[2, 2] * wz)
    if np.isfinite(gx) and np.isfinite(gy) and np.isfinite(gz):
        bias[0] += rate * (gx - bias[0])
        bias[1] += rate * (gy - bias[1])
        bias[2] += rate * (gz - bias[2])
    if stance_tilt:
        ax = gravity * (b[0, 0] * ux + b[1, 0] * uy + b[2, 0] * uz)
        ay = gravity * (b[0, 1] * ux + b[1, 1] * uy + b[2, 1] * uz)
        az = gravity * (b[0, 2] * ux + b[1, 2] * uy + b[2, 2] * uz)
    return ax, ay, az
