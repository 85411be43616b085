"""The whole-body IK's per-tick float arithmetic as compiled calls (numba).

:meth:`balance_sim.control.whole_body.WholeBodyIK._velocity_daqp` computes
each frame task's error towards its command on Python floats (about 300
operations, ~15 us of interpreter time), and :meth:`~balance_sim.control.
whole_body.WholeBodyIK.step` bounds the joint command with about a dozen
numpy calls on 30-element arrays (~8 us, mostly dispatch overhead).
:func:`task_errors` and :func:`bound_command` do the same operations in the
same order, compiled by numba without ``fastmath`` (IEEE arithmetic as
Python's and numpy's: the same floats, checked in
tests/control/test_whole_body.py against the Python path).

numba is optional: :func:`load` returns None when it is missing (or cannot
compile), and the IK runs its Python path. The compiled functions are cached
on disk next to this module (``cache=True``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from balance_sim.jit import njit

Array = NDArray[np.float64]


def _rotation_vector(
    trace: float, w0: float, w1: float, w2: float
) -> tuple[bool, float, float, float]:
    """whole_body._rotation_vector: (False, ...) within 1e-3 rad of pi."""
    x = 0.5 * (trace - 1.0)
    y = x if x < 1.0 else 1.0  # Python's min(1.0, x), NaN included
    cos = y if y > -1.0 else -1.0  # max(-1.0, y)
    angle = math.acos(cos)
    if angle < 1e-6:
        return True, 0.5 * w0, 0.5 * w1, 0.5 * w2
    if math.pi - angle < 1e-3:
        return False, 0.0, 0.0, 0.0
    scale = angle / (2.0 * math.sin(angle))
    return True, scale * w0, scale * w1, scale * w2


def _frame_error(
    out: Array,
    row: int,
    k: Array,
    p: Array,
    r: Array,
    c: Array,
    hold: bool,
    cpos: Array,
    feed: NDArray[np.bool_],
    twist: Array,
    ff: Array,
    lin: bool,
    ang: bool,
    dt: float,
    g: float,
) -> int:
    """Write one frame's error (whole_body.WholeBodyIK._frame_error) times ``k``.

    Returns the next row, or -1 near pi (the caller then uses the Python path).
    """
    r00, r01, r02 = r[0], r[1], r[2]
    r10, r11, r12 = r[3], r[4], r[5]
    r20, r21, r22 = r[6], r[7], r[8]
    c00, c01, c02 = c[0, 0], c[0, 1], c[0, 2]
    c10, c11, c12 = c[1, 0], c[1, 1], c[1, 2]
    c20, c21, c22 = c[2, 0], c[2, 1], c[2, 2]
    use_feed = use_ff = False
    if hold:
        dx = dy = dz = 0.0
    else:
        dx, dy, dz = cpos[0] - p[0], cpos[1] - p[1], cpos[2] - p[2]
        for i in range(6):
            if feed[i]:
                use_feed = True
            if ff[i] != 0.0:  # any(): NaN counts
                use_ff = True
    trace = (
        r00 * c00 + r01 * c01 + r02 * c02
        + r10 * c10 + r11 * c11 + r12 * c12
        + r20 * c20 + r21 * c21 + r22 * c22
    )  # fmt: skip
    if not use_feed and not use_ff:
        ok, a0, a1, a2 = _rotation_vector(
            trace,
            (c20 * r10 + c21 * r11 + c22 * r12) - (c10 * r20 + c11 * r21 + c12 * r22),
            (c00 * r20 + c01 * r21 + c02 * r22) - (c20 * r00 + c21 * r01 + c22 * r02),
            (c10 * r00 + c11 * r01 + c12 * r02) - (c00 * r10 + c01 * r11 + c02 * r12),
        )
        if not ok:
            return -1
        if lin:
            out[row], out[row + 1], out[row + 2] = dx * k[row], dy * k[row + 1], dz * k[row + 2]
            row += 3
        if ang:
            out[row], out[row + 1], out[row + 2] = a0 * k[row], a1 * k[row + 1], a2 * k[row + 2]
            row += 3
        return row
    ok, a0, a1, a2 = _rotation_vector(
        trace,
        (r02 * c01 + r12 * c11 + r22 * c21) - (r01 * c02 + r11 * c12 + r21 * c22),
        (r00 * c02 + r10 * c12 + r20 * c22) - (r02 * c00 + r12 * c10 + r22 * c20),
        (r01 * c00 + r11 * c10 + r21 * c20) - (r00 * c01 + r10 * c11 + r20 * c21),
    )
    if not ok:
        return -1
    loc = np.empty(6)
    loc[0] = r00 * dx + r10 * dy + r20 * dz
    loc[1] = r01 * dx + r11 * dy + r21 * dz
    loc[2] = r02 * dx + r12 * dy + r22 * dz
    loc[3], loc[4], loc[5] = a0, a1, a2
    if use_ff:
        for i in range(6):
            loc[i] = loc[i] + ff[i] * dt / g
    if use_feed:
        for i in range(6):
            if feed[i]:
                loc[i] = twist[i] * dt / g
    l0, l1, l2, e0, e1, e2 = loc[0], loc[1], loc[2], loc[3], loc[4], loc[5]
    if lin:
        out[row] = (r00 * l0 + r01 * l1 + r02 * l2) * k[row]
        out[row + 1] = (r10 * l0 + r11 * l1 + r12 * l2) * k[row + 1]
        out[row + 2] = (r20 * l0 + r21 * l1 + r22 * l2) * k[row + 2]
        row += 3
    if ang:
        out[row] = (r00 * e0 + r01 * e1 + r02 * e2) * k[row]
        out[row + 1] = (r10 * e0 + r11 * e1 + r12 * e2) * k[row + 1]
        out[row + 2] = (r20 * e0 + r21 * e1 + r22 * e2) * k[row + 2]
        row += 3
    return row


def task_errors(
    out: Array,
    k: Array,
    site_xpos: Array,
    site_xmat: Array,
    xpos: Array,
    xmat: Array,
    frames: NDArray[np.int64],
    gains: Array,
    dt: float,
    f0: tuple[Array, Array, NDArray[np.bool_], Array, Array],
    f1: tuple[Array, Array, NDArray[np.bool_], Array, Array],
    waist: Array,
    torso: Array,
    palm: tuple[Array, Array, NDArray[np.bool_], Array, Array],
    com_target: Array,
    com_velocity: Array,
    com_k: float,
    com: Array,
    target: Array,
) -> bool:
    """Write ``e`` (the tasks' errors times cost * gain) of the direct IK QP into ``out``.

    Frames in the QP's order: the two feet, the waist and the torso (held:
    no position error, nothing fed), the palm; then the CoM.

    Args:
        out: ``e``, one entry a row of ``W``.
        k: cost * gain of each row.
        site_xpos: MjData's site_xpos (the frames' poses are read there).
        site_xmat: MjData's site_xmat.
        xpos: MjData's xpos.
        xmat: MjData's xmat.
        frames: (5, 4) each frame's (1 for a body else 0 for a site, its id,
            has position rows, has orientation rows).
        gains: (5,) each frame task's gain.
        dt: Control period, s.
        f0: First foot's command (position, rotation, feed, twist, feedforward).
        f1: Second foot's command.
        waist: Waist target rotation (3, 3).
        torso: Torso target rotation (3, 3).
        palm: Palm's command.
        com_target: CoM target, m.
        com_velocity: Its velocity, m/s.
        com_k: dt / the CoM task's gain.
        com: The CoM now, m.
        target: (3,) receives the CoM task's shifted target.

    Returns:
        False near pi (a frame's rotation error needs the Python path).
    """
    no_feed = np.zeros(6, dtype=np.bool_)
    zero = np.zeros(6)
    row = 0
    for i in range(5):
        j = frames[i, 1]
        if frames[i, 0] == 0:
            p, r = site_xpos[j], site_xmat[j]
        else:
            p, r = xpos[j], xmat[j]
        lin, ang, g = frames[i, 2] != 0, frames[i, 3] != 0, gains[i]
        if i == 0:
            row = _frame_error(out, row, k, p, r, f0[1], False, f0[0], f0[2], f0[3], f0[4],
                               lin, ang, dt, g)  # fmt: skip
        elif i == 1:
            row = _frame_error(out, row, k, p, r, f1[1], False, f1[0], f1[2], f1[3], f1[4],
                               lin, ang, dt, g)  # fmt: skip
        elif i == 2:
            row = _frame_error(out, row, k, p, r, waist, True, zero, no_feed, zero, zero,
                               lin, ang, dt, g)  # fmt: skip
        elif i == 3:
            row = _frame_error(out, row, k, p, r, torso, True, zero, no_feed, zero, zero,
                               lin, ang, dt, g)  # fmt: skip
        else:
            row = _frame_error(out, row, k, p, r, palm[1], False, palm[0], palm[2], palm[3],
                               palm[4], lin, ang, dt, g)  # fmt: skip
        if row < 0:
            return False
    for j in range(3):
        t = com_target[j] + com_velocity[j] * com_k
        target[j] = t
        out[row + j] = (t - com[j]) * k[row + j]
    return True


def bound_command(
    x: Array,
    start: int,
    dt: float,
    step_max: float,
    q_cmd: Array,
    q_measured: Array,
    defl: float,
    lo: Array,
    hi: Array,
    q: Array,
) -> bool:
    """Write the bounded joint command (WholeBodyIK.step's closed loop) into ``q``.

    ``dq = (x / dt) dt`` on the joints' dofs (from ``start``), clipped to
    ``step_max``; ``q = q_cmd + dq`` within ``defl`` of the encoders, then
    within the joint range.

    Returns:
        False when a ``dq`` is not finite (``q`` is then not written).
    """
    n = len(q)
    for j in range(n):
        if not math.isfinite(x[start + j] / dt * dt):
            return False
    for j in range(n):
        dq = x[start + j] / dt * dt
        dq = _minimum(_maximum(dq, -step_max), step_max)
        v = q_cmd[j] + dq
        v = _minimum(_maximum(v, q_measured[j] - defl), q_measured[j] + defl)
        q[j] = _minimum(_maximum(v, lo[j]), hi[j])
    return True


def scale_rows(w: Array, cost: Array) -> None:
    """``w *= cost[:, None]`` (np.multiply by the rows' costs), in place."""
    rows, cols = w.shape
    for i in range(rows):
        ci = cost[i]
        for j in range(cols):
            w[i, j] = w[i, j] * ci


def finish_qp(
    h: Array,
    diag_add: Array,
    c: Array,
    post_k: Array,
    post_err: Array,
    bu: Array,
    bl: Array,
    upper: Array,
    lower: Array,
    qpos: Array,
    start: int,
    gain: float,
) -> None:
    """The element-wise rest of the QP's assembly (WholeBodyIK._solve_assembled).

    ``H += diag(diag_add)``, ``c = post_k post_err - c``, and the limited
    dofs' bounds ``bu = (upper - q) gain``, ``bl = (lower - q) gain`` with
    ``q = qpos[start:]`` (the dofs in one run).
    """
    for i in range(len(diag_add)):
        h[i, i] = h[i, i] + diag_add[i]
    for i in range(len(c)):
        c[i] = post_k[i] * post_err[i] - c[i]
    for j in range(len(bu)):
        q = qpos[start + j]
        bu[j] = (upper[j] - q) * gain
        bl[j] = (lower[j] - q) * gain


def _maximum(a: float, b: float) -> float:
    """np.maximum of two floats (a NaN propagates)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


def _minimum(a: float, b: float) -> float:
    """np.minimum of two floats (a NaN propagates)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


#: (task_errors, bound_command, scale_rows, finish_qp), compiled.
Kernels = tuple[Callable[..., bool], Callable[..., bool], Callable[..., None], Callable[..., None]]
_KERNELS: Kernels | None = None
_TRIED = False


def load() -> Kernels | None:
    """Return the four kernels compiled (see :data:`Kernels`), or None without numba."""
    global _KERNELS, _TRIED, _rotation_vector, _frame_error, _maximum, _minimum
    if _TRIED:
        return _KERNELS
    _TRIED = True
    try:
        jitted = njit(
            _rotation_vector,
            _frame_error,
            _maximum,
            _minimum,
            task_errors,
            bound_command,
            scale_rows,
            finish_qp,
        )
        if jitted is None:
            return None
        _rotation_vector, _frame_error, _maximum, _minimum = jitted[:4]
        errors, bound, scale, finish = jitted[4:]
        # compile (or load from the cache) now, on cases whose answers are known
        q = np.zeros(2)
        ok = bound(np.array([9.0, 1.0, -1.0]), 1, 0.5, 0.25, np.zeros(2), np.zeros(2), 1.0,
                   np.full(2, -1.0), np.full(2, 1.0), q)  # fmt: skip
        if not (ok and q[0] == 0.25 and q[1] == -0.25):
            return None
        eye = np.eye(3)
        cmd = (np.array([0.0, 0.0, 1.0]), eye, np.zeros(6, dtype=bool), np.zeros(6), np.zeros(6))
        out, target = np.full(27, np.nan), np.zeros(3)
        frames = np.array([[0, 0, 1, 1], [0, 1, 1, 1], [1, 0, 0, 1], [1, 1, 0, 1], [0, 2, 1, 1]])
        pos, mat = np.zeros((3, 3)), np.tile(eye.ravel(), (3, 1))
        ok = errors(out, np.ones(27), pos, mat, pos, mat, frames.astype(np.int64), np.ones(5),
                    0.005, cmd, cmd, eye, eye, cmd, np.zeros(3), np.zeros(3), 1.0, np.zeros(3),
                    target)  # fmt: skip
        expected = np.zeros(27)
        expected[[2, 8, 20]] = 1.0  # the feet's and the palm's z errors
        if not (ok and np.array_equal(out, expected)):
            return None
        w = np.ones((2, 2))
        scale(w, np.array([2.0, 3.0]))
        h, c, bu, bl = np.eye(2), np.ones(2), np.zeros(1), np.zeros(1)
        finish(h, np.full(2, 0.5), c, np.full(2, 2.0), np.full(2, 3.0), bu, bl, np.ones(1),
               -np.ones(1), np.array([9.0, 0.5]), 1, 2.0)  # fmt: skip
        if not (
            np.array_equal(w, [[2.0, 2.0], [3.0, 3.0]])
            and np.array_equal(h, [[1.5, 0.0], [0.0, 1.5]])
            and np.array_equal(c, [5.0, 5.0])
            and bu[0] == 1.0
            and bl[0] == -3.0
        ):
            return None
        _KERNELS = (errors, bound, scale, finish)
    except Exception:  # a broken numba install or a compile error: the Python path
        _KERNELS = None
    return _KERNELS
