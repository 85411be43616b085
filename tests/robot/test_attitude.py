"""The attitude filter against known rotations: its tilt error bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.robot.attitude import AttitudeFilter, level_rotation

DT = 0.005
G = 9.81


def tilt_deg(est: np.ndarray, true: np.ndarray) -> float:
    """The angle, deg, between the two rotations' up directions R^T e_z."""
    a, b = est[2], true[2]
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), a @ b))


def test_one_step_without_accelerometer_turns_by_the_gyros_rotation_vector() -> None:
    """An accelerometer reading of 0 (outside [0.5, 2] g): R <- R exp([g dt]), as scipy's."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        start = Rotation.from_rotvec(rng.normal(0.0, 1.0, 3)).as_matrix()
        w = rng.normal(0.0, 1.0, 3) / DT
        f = AttitudeFilter(0.2, np.eye(3))
        f.rotation = start.copy()
        f.update(w, np.zeros(3), DT)
        expected = start @ Rotation.from_rotvec(w * DT).as_matrix()
        assert np.abs(f.rotation - expected).max() < 1e-12
        assert np.abs(f.bias).max() == 0.0


def test_level_rotation_has_the_given_up_and_no_yaw() -> None:
    up = np.array([0.1, -0.05, 0.99])
    r = level_rotation(up)
    assert np.abs(r[2] - up / np.linalg.norm(up)).max() < 1e-12
    x = r[:, 0]  # the frame's x axis, seen from above, points along the world's x
    assert abs(math.atan2(x[1], x[0])) < 1e-12


def test_known_rotation_tracked_and_the_bias_learnt() -> None:
    """A base rocking at 0.5 Hz by 5 deg, a gyro bias of 0.002 rad/s (b T = 0.16 deg).

    After 5 T the tilt error stays below half of b T (measured: 0.29 b T,
    where the proportional part alone leaves about b T), and the horizontal
    bias is learnt within 10 % (measured: 4 %).
    """
    bias = np.array([0.002, -0.002, 0.0])
    time_constant = 1.0
    filt = AttitudeFilter(time_constant, np.eye(3))
    filt.reset(np.array([0.0, 0.0, 1.0]))
    amp, freq = math.radians(5.0), 0.5
    worst = 0.0
    rot = np.eye(3)
    for k in range(1, int(20.0 / DT) + 1):
        t = k * DT
        angle = amp * math.sin(2 * math.pi * freq * t)
        before = amp * math.sin(2 * math.pi * freq * (t - DT))
        axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
        rot = Rotation.from_rotvec(angle * axis).as_matrix()
        gyro = (angle - before) / DT * axis + bias  # the step's mean rate, body axes
        accel = G * rot[2]  # specific force of a still point: +g up, in body axes
        filt.update(gyro, accel, DT)
        if t > 5 * time_constant:
            worst = max(worst, tilt_deg(filt.rotation, rot))
    bound = math.degrees(np.linalg.norm(bias) * time_constant)
    assert worst < 0.5 * bound
    assert np.abs(filt.bias[:2] - bias[:2]).max() < 0.1 * np.abs(bias[:2]).max()


def test_initial_tilt_error_decays_with_the_time_constant() -> None:
    """From a 2 deg error, still: (1 - t / T) exp(-t / T) of it, 0 at T, e^-2 at 2 T."""
    filt = AttitudeFilter(0.5, np.eye(3))
    filt.reset(np.array([math.sin(math.radians(2.0)), 0.0, math.cos(math.radians(2.0))]))
    start = tilt_deg(filt.rotation, np.eye(3))
    errors = []
    for _ in range(int(1.0 / DT)):
        filt.update(np.zeros(3), np.array([0.0, 0.0, G]), DT)
        errors.append(tilt_deg(filt.rotation, np.eye(3)))
    assert start == pytest.approx(2.0, rel=1e-9)
    assert errors[round(0.5 / DT) - 1] < 0.02  # deg: through zero at T
    assert errors[-1] == pytest.approx(2.0 * math.exp(-2.0), rel=0.03)


def test_non_finite_gyro_leaves_the_estimate() -> None:
    filt = AttitudeFilter(1.0, np.eye(3))
    filt.reset(np.array([0.0, 0.0, 1.0]))
    before = filt.rotation.copy()
    filt.update(np.array([np.nan, 0.0, 0.0]), np.array([0.0, 0.0, G]), DT)
    assert np.array_equal(filt.rotation, before)


def test_time_constant_must_be_positive() -> None:
    with pytest.raises(ValueError, match="time constant must be > 0"):
        AttitudeFilter(0.0, np.eye(3))


def test_a_sampled_gyro_aliases_a_vibration_the_tick_mean_does_not() -> None:
    """A 190 Hz, 1 mrad vibration read at 200 Hz: once per tick vs the mean of 5 substeps."""
    amp, freq, sub = 1e-3, 190.0, 5
    axis = np.array([0.0, 1.0, 0.0])

    def rate(t: float) -> np.ndarray:
        return amp * 2 * math.pi * freq * math.cos(2 * math.pi * freq * t) * axis

    sampled = AttitudeFilter(1e6, np.eye(3))  # no correction: the gyro's integral alone
    averaged = AttitudeFilter(1e6, np.eye(3))
    for f in (sampled, averaged):
        f.reset(np.array([0.0, 0.0, 1.0]))
    worst = {"sampled": 0.0, "averaged": 0.0}
    for k in range(1, 400):
        t = k * DT
        true = Rotation.from_rotvec(amp * math.sin(2 * math.pi * freq * t) * axis).as_matrix()
        sampled.update(rate(t - DT / sub), np.zeros(3), DT)  # the snapshot's sample
        mean = np.mean([rate(t - DT + (j + 0.5) * DT / sub) for j in range(sub)], axis=0)
        averaged.update(mean, np.zeros(3), DT)
        worst["sampled"] = max(worst["sampled"], tilt_deg(sampled.rotation, true))
        worst["averaged"] = max(worst["averaged"], tilt_deg(averaged.rotation, true))
    assert worst["sampled"] > 0.5  # deg: the vibration aliased to 10 Hz, its integral 20x
    assert worst["averaged"] < 0.1 * worst["sampled"]
