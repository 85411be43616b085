"""Sensor models: noise statistics against the configured ones, bias, quantisation step."""

from __future__ import annotations

import numpy as np
import pytest

from balance_sim.robot.description import CONTACT_SITES
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.robot.sensor_config import (
    DEFAULT_ENCODER_RESOLUTION,
    EncoderSensing,
    ForceTorqueSensing,
    ImuSensing,
    SensorsConfig,
)
from balance_sim.robot.sensor_models import SensorModel

N = 20000


def model(seed: int = 7, **tables) -> SensorModel:
    return SensorModel(SensorsConfig(**tables), HRP4.joints, CONTACT_SITES, seed)


def test_imu_noise_has_the_configured_std_around_the_drawn_bias() -> None:
    imu = ImuSensing(gyro_noise=0.01, gyro_bias=0.003, accel_noise=0.05, accel_bias=0.02)
    m = model(imu=imu)
    gyro = np.empty((N, 3))
    accel = np.empty((N, 3))
    for k in range(N):
        gyro[k], accel[k] = m.imu(np.zeros(3), np.array([0.0, 0.0, 9.81]))
    # the mean is the bias, within 4 standard errors; the spread is the noise, within 3 %
    assert np.abs(gyro.mean(axis=0) - m.gyro_bias).max() < 4 * 0.01 / np.sqrt(N)
    assert np.abs(accel.mean(axis=0) - m.accel_bias - [0, 0, 9.81]).max() < 4 * 0.05 / np.sqrt(N)
    assert gyro.std(axis=0) == pytest.approx(np.full(3, 0.01), rel=0.03)
    assert accel.std(axis=0) == pytest.approx(np.full(3, 0.05), rel=0.03)


def test_biases_are_drawn_with_the_configured_std_across_seeds() -> None:
    biases = np.array([model(seed=s).gyro_bias for s in range(2000)])
    assert biases.std() == pytest.approx(ImuSensing().gyro_bias, rel=0.05)
    assert abs(biases.mean()) < 4 * ImuSensing().gyro_bias / np.sqrt(biases.size)


def test_wrench_noise_differs_for_feet_and_hands() -> None:
    ft = ForceTorqueSensing(
        foot_force_noise=0.5, foot_torque_noise=0.05, hand_force_noise=0.2, hand_torque_noise=0.01
    )
    m = model(force_torque=ft)
    exact = np.zeros((2, len(CONTACT_SITES), 3))
    draws = np.array([m.wrenches(exact) for _ in range(N)])  # (N, 2, n, 3)
    std = draws.std(axis=0)
    feet, hands = [0, 1], [2, 3]  # CONTACT_SITES: soles first
    assert std[0, feet] == pytest.approx(np.full((2, 3), 0.5), rel=0.03)
    assert std[1, feet] == pytest.approx(np.full((2, 3), 0.05), rel=0.03)
    assert std[0, hands] == pytest.approx(np.full((2, 3), 0.2), rel=0.03)
    assert std[1, hands] == pytest.approx(np.full((2, 3), 0.01), rel=0.03)
    assert np.abs(draws.mean(axis=0)[0]).max() < 4 * 0.5 / np.sqrt(N)


def test_same_seed_same_draws_other_seed_other_draws() -> None:
    a, b, c = model(seed=3), model(seed=3), model(seed=4)
    g = np.zeros(3)
    ra, rb, rc = a.imu(g, g)[0], b.imu(g, g)[0], c.imu(g, g)[0]
    assert np.array_equal(ra, rb)
    assert not np.array_equal(ra, rc)


def test_encoders_round_to_their_step() -> None:
    knee = "R_KNEE_P"
    m = model(encoders=EncoderSensing(joints={knee: 1e-3}))
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.0, 1.0, len(HRP4.joints))
    out = m.encoders(q)
    steps = np.array([1e-3 if j == knee else DEFAULT_ENCODER_RESOLUTION for j in HRP4.joints])
    assert np.abs(out - q).max() <= 0.5 * steps.max() + 1e-15
    assert np.all(np.abs(out - q) <= 0.5 * steps + 1e-15)
    assert np.allclose(out / steps, np.round(out / steps), atol=1e-9)  # on the grid
    i = HRP4.joints.index(knee)
    assert m.encoders(np.full(len(q), 0.0014))[i] == pytest.approx(0.001, abs=1e-15)
    assert m.encoders(np.full(len(q), 0.0016))[i] == pytest.approx(0.002, abs=1e-15)


def test_resolution_zero_keeps_the_exact_angle() -> None:
    m = model(encoders=EncoderSensing(resolution=0.0))
    q = np.linspace(-1.0, 1.0, len(HRP4.joints))
    assert np.array_equal(m.encoders(q), q)
