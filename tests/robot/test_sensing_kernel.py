"""The sensing kernels: against independent formulas, and one source compiled or interpreted."""

from __future__ import annotations

import numpy as np
from doubles import interpreted
from scipy.spatial.transform import Rotation

from balance_sim.robot import sensing_kernel


def _poses(rng: np.random.Generator, n: int) -> np.ndarray:
    poses = np.zeros((n, 4, 4))
    poses[:, :3, :3] = Rotation.from_rotvec(rng.normal(0.0, 0.5, (n, 3))).as_matrix()
    poses[:, :3, 3] = rng.normal(0.0, 0.3, (n, 3))
    poses[:, 3, 3] = 1.0
    return poses


def test_compensate_removes_each_links_weight_in_its_contact_axes() -> None:
    rng = np.random.default_rng(0)
    poses = _poses(rng, 3)
    world = Rotation.from_rotvec([0.1, -0.2, 0.3]).as_matrix()
    gravity = np.array([0.0, 0.0, -9.81])
    mass, com = np.array([0.5, 1.5, 0.2, 0.7]), rng.normal(0.0, 0.05, (4, 3))
    rows = np.array([3, 0, 2])
    raw = rng.normal(0.0, 10.0, (2, 3, 3))
    out = np.empty((2, 3, 3))
    sensing_kernel.compensate(raw, world, poses, rows, mass, com, gravity, out)
    for i, link in enumerate(rows):
        weight = mass[link] * (world @ poses[i, :3, :3]).T @ gravity
        np.testing.assert_allclose(out[0, i], raw[0, i] - weight, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            out[1, i], raw[1, i] - np.cross(com[link], weight), rtol=0, atol=1e-12
        )


def test_stance_velocities_are_the_imus_velocity_seen_from_the_still_point() -> None:
    """v = w x (p_imu - c) - u: zero when the body turns about c and the sole is still."""
    rng = np.random.default_rng(1)
    poses = _poses(rng, 2)
    cops = np.array([[0.05, -0.02], [0.0, 0.0]])
    motions = np.zeros((2, 6))
    rates = rng.normal(0.0, 1.0, (2, 3))
    imu = np.array([0.0, 0.0, 0.2])
    out = np.empty((2, 3))
    sensing_kernel.stance_velocities(poses, motions, cops, rates, imu, out)
    for i in range(2):
        c = poses[i, :3, 3] + poses[i, :3, :2] @ cops[i]
        np.testing.assert_allclose(out[i], np.cross(rates[i], imu - c), rtol=0, atol=1e-14)
    # the sole turning at w_s about its own origin moves its CoP at w_s x d (d the CoP's offset)
    motions[0, 3:] = [0.0, 0.0, 2.0]
    sensing_kernel.stance_velocities(poses, motions, cops, np.zeros((2, 3)), imu, out)
    d = poses[0, :3, :2] @ cops[0]
    np.testing.assert_allclose(out[0], -np.cross([0.0, 0.0, 2.0], d), rtol=0, atol=1e-14)


def test_hold_frozen_keeps_the_previous_output_of_an_equal_reading_only() -> None:
    raw = np.ones((2, 2, 3))
    last_raw, last_out = np.zeros((3, 2, 3)), np.zeros((2, 3, 3))
    valid = np.zeros(3, dtype=bool)
    rows = np.array([0, 2])
    first = np.full((2, 2, 3), 5.0)
    sensing_kernel.hold_frozen(raw, rows, last_raw, last_out, valid, first)
    assert (first == 5.0).all() and valid.tolist() == [True, False, True]
    again = np.full((2, 2, 3), 7.0)
    raw2 = raw.copy()
    raw2[1, 0, 0] = np.nextafter(1.0, 2.0)  # the second sensor moved by one ulp
    sensing_kernel.hold_frozen(raw2, rows, last_raw, last_out, valid, again)
    assert (again[:, 0] == 5.0).all() and (again[:, 1] == 7.0).all()
    nan = np.full((2, 2, 3), np.nan)
    out = np.full((2, 2, 3), 9.0)
    sensing_kernel.hold_frozen(nan, rows, last_raw, last_out, valid, out)
    sensing_kernel.hold_frozen(nan, rows, last_raw, last_out, valid, out2 := out.copy() + 1)
    assert (out2 == 10.0).all()  # a NaN reading never equals its previous one


def test_sole_contacts_gives_the_cops_of_the_weightless_readings_and_the_flat_soles() -> None:
    """A sole's CoP is (-t_y, t_x) / f_z of its reading without its link's weight."""
    poses = np.tile(np.eye(4), (2, 1, 1))
    mass, com = np.array([0.0, 0.5]), np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.02]])
    gravity = np.array([0.0, 0.0, -9.81])
    raw = np.zeros((2, 2, 3))
    raw[0] = [[0.0, 0.0, 100.0], [1.0, -2.0, 0.0]]  # CoP (0.02, 0.01), inside
    raw[1] = [[0.0, 0.0, 50.0], [0.0, 0.0, 0.0]]
    half = np.array([[0.12, 0.07], [0.12, 0.07]])
    cops, flat = np.empty((2, 2)), np.empty(2, dtype=bool)
    excluded = np.array([False, True])
    rows = np.array([0, 1])
    args = (raw, np.eye(3), poses, rows, mass, com, gravity, 20.0, half, 0.003, 0.01)
    sensing_kernel.sole_contacts(*args, excluded, cops, flat)
    # link 1 weighs 0.5 * 9.81 N: f_z = 50 + 4.905, t = -com x (m g) = (0, -0.04905, 0)
    np.testing.assert_allclose(cops[0], [0.02, 0.01], rtol=0, atol=1e-15)
    np.testing.assert_allclose(cops[1], [0.04905 / 54.905, 0.0], rtol=0, atol=1e-15)
    assert flat.tolist() == [True, False]  # the second sole excluded
    raw[0, 1, 1] = -0.12 * 100.0  # the first sole's CoP on its toe: an edge to pivot about
    sensing_kernel.sole_contacts(*args, np.array([False, True]), cops, flat)
    assert flat.tolist() == [True, False]  # two loaded soles, one on an edge: both stand
    sensing_kernel.sole_contacts(*args, np.array([False, False]), cops, flat)
    assert flat.tolist() == [True, True]
    raw[1, 0, 2] = -10.0  # the second sole unloaded: the first alone, on its edge
    sensing_kernel.sole_contacts(*args, np.array([False, False]), cops, flat)
    assert flat.tolist() == [False, False]


def test_gyro_bias_and_up_learns_the_gap_to_the_flat_soles_rate() -> None:
    """bias += rate (g - B^T w) with w the flat soles' -w_s; the up from their normal."""
    poses = np.tile(np.eye(4), (2, 1, 1))
    motions = np.zeros((2, 6))
    motions[:, 3] = [0.1, 0.3]  # w = -(0.1 + 0.3) / 2 about x
    no_turns = np.zeros((0, 3, 3))
    b = Rotation.from_rotvec([0.0, 0.0, np.pi / 2]).as_matrix()  # IMU x = base y
    gyro, bias = np.array([0.0, 0.05, 0.0]), np.zeros(3)
    moving = np.array([0.5, 0.0, 0.0])
    accel = np.array([0.0, 0.0, 9.81])
    flat = np.array([True, True])
    args = (poses, motions, no_turns, False, 0.005, flat, np.array([0.0, 0.0, 1.0]), gyro, b)
    args = (*args, accel, moving, 0.5)
    up = sensing_kernel.gyro_bias_and_up(*args, False, 9.81, bias)
    # B^T (-0.2, 0, 0) = (0, 0.2, 0) in IMU axes: the gap (0, -0.15, 0), half of it learnt
    np.testing.assert_allclose(bias, [0.0, -0.075, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(up, accel - b.T @ moving, rtol=0, atol=1e-15)
    up = sensing_kernel.gyro_bias_and_up(*args, True, 9.81, bias)
    np.testing.assert_allclose(up, [0.0, 0.0, 9.81], rtol=0, atol=1e-15)
    before = bias.copy()
    up = sensing_kernel.gyro_bias_and_up(*args[:5], ~flat, *args[6:], True, 9.81, bias)
    assert np.array_equal(bias, before)  # no flat sole: nothing learnt, the accelerometer's up
    np.testing.assert_allclose(up, accel - b.T @ moving, rtol=0, atol=1e-15)
    # the soles' mean rates over a tick from their turns: 0.4 rad/s about x for 5 ms
    turns = Rotation.from_rotvec([[0.002, 0.0, 0.0]] * 2).as_matrix()
    bias[:] = 0.0
    sensing_kernel.gyro_bias_and_up(poses, motions, turns, True, *args[4:], False, 9.81, bias)
    tick = np.sin(0.002) / 0.005  # vee(A - A^T) / (2 dt) = sin(theta) / dt
    np.testing.assert_allclose(bias, [0.0, 0.5 * (0.05 - tick), 0.0], rtol=0, atol=1e-15)


def _kernel_outputs() -> list[list[float]]:
    """Every kernel once on seeded inputs (also run by the interpreted copy)."""
    rng = np.random.default_rng(7)
    poses = _poses(rng, 2)
    motions = rng.normal(0.0, 0.3, (2, 6))
    cops = np.array([[-0.118, 0.01], [-0.119, -0.02]])
    outputs = []
    out = np.empty((2, 2, 3))
    sensing_kernel.compensate(
        rng.normal(0.0, 5.0, (2, 2, 3)),
        Rotation.from_rotvec([0.01, 0.02, 0.0]).as_matrix(),
        poses,
        np.array([0, 1]),
        np.array([0.6, 0.6]),
        rng.normal(0.0, 0.02, (2, 3)),
        np.array([0.0, 0.0, -9.81]),
        out,
    )
    outputs.append(out.ravel().tolist())
    previous = rng.normal(0.0, 0.1, (2, 2, 3))
    acc = sensing_kernel.stance_step(
        poses,
        motions,
        cops,
        np.array([True, False]),
        np.array([0.01, -0.02, 0.03]),
        True,
        np.array([0.0, 0.0, 0.3]),
        np.array([150.0, 230.0]),
        20.0,
        0.005,
        previous,
        True,
    )
    outputs.append([*acc, *previous.ravel().tolist()])
    pivot = np.empty(2, dtype=bool)
    sensing_kernel.pivot_edges(
        poses, cops, np.array([True, True]), np.array([[0.12, 0.069]] * 2), 0.003, 10.0, pivot
    )
    outputs.append(pivot.astype(float).tolist())
    up = sensing_kernel.flat_rate_and_up(
        poses, motions[:, 3:], np.array([True, True]), np.array([0.0, 0.0, 1.0])
    )
    outputs.append(list(up))
    rotation, bias = Rotation.from_rotvec([0.05, -0.02, 0.3]).as_matrix(), np.zeros(3)
    sensing_kernel.attitude_step(
        rotation,
        bias,
        np.array([0.1, 0.2, -0.1]),
        np.array([0.3, -0.2, 9.7]),
        10.0,
        25.0,
        9.81,
        0.005,
    )
    outputs.append([*rotation.ravel().tolist(), *bias.tolist()])
    flat = np.empty(2, dtype=bool)
    contacts = np.empty((2, 2))
    sensing_kernel.sole_contacts(
        rng.normal(0.0, 5.0, (2, 2, 3)) + np.array([[0.0, 0.0, 200.0], [0.0, 0.0, 0.0]]),
        Rotation.from_rotvec([0.01, 0.02, 0.0]).as_matrix(),
        poses,
        np.array([0, 1]),
        np.array([0.6, 0.6]),
        rng.normal(0.0, 0.02, (2, 3)),
        np.array([0.0, 0.0, -9.81]),
        20.0,
        np.array([[0.12, 0.069]] * 2),
        0.003,
        0.01,
        np.array([False, False]),
        contacts,
        flat,
    )
    outputs.append([*contacts.ravel().tolist(), *flat.astype(float).tolist()])
    up = sensing_kernel.gyro_bias_and_up(
        poses,
        motions,
        Rotation.from_rotvec([[0.001, 0.002, -0.001], [0.0, 0.001, 0.003]]).as_matrix(),
        True,
        0.005,
        np.array([True, False]),
        np.array([0.0, 0.0, 1.0]),
        np.array([0.01, -0.02, 0.03]),
        Rotation.from_rotvec([0.1, 0.0, 0.2]).as_matrix(),
        np.array([0.3, -0.2, 9.7]),
        np.array([0.1, 0.2, -0.3]),
        0.05,
        True,
        9.81,
        bias,
    )
    outputs.append([*up, *bias.tolist()])
    return outputs


def test_the_same_source_interpreted_gives_the_same_floats() -> None:
    """NUMBA_DISABLE_JIT=1 runs the kernels as plain Python: the same values to the last bit."""
    here = _kernel_outputs()
    assert interpreted(__file__, "_kernel_outputs") == here
    assert here[2] == [1.0, 1.0]  # both heels on one line: the pivot case ran
