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
from balance_sim.robot.sensor_models import STREAM, SensorModel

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


@pytest.mark.parametrize("scale", [0.0, 0.5, 4.0])
def test_noise_scale_multiplies_every_white_noise_and_leaves_the_biases(scale: float) -> None:
    base, scaled = model(seed=11), model(seed=11, noise_scale=scale)
    # the biases are drawn first from the same stream: the same numbers
    assert np.array_equal(scaled.gyro_bias, base.gyro_bias)
    assert np.array_equal(scaled.accel_bias, base.accel_bias)
    assert np.array_equal(scaled.resolution, base.resolution)
    n = 4000
    exact = np.zeros((2, len(CONTACT_SITES), 3))
    imu = np.empty((n, 6))
    wrench = np.empty((n, 2, len(CONTACT_SITES), 3))
    for k in range(n):
        imu[k] = np.r_[scaled.imu(np.zeros(3), np.zeros(3))]
        wrench[k] = scaled.wrenches(exact)
    imu_std = np.r_[np.full(3, ImuSensing().gyro_noise), np.full(3, ImuSensing().accel_noise)]
    ft = ForceTorqueSensing()
    feet, hands = [0, 1], [2, 3]  # CONTACT_SITES: soles first
    wrench_std = np.empty((2, len(CONTACT_SITES), 3))
    wrench_std[0, feet], wrench_std[1, feet] = ft.foot_force_noise, ft.foot_torque_noise
    wrench_std[0, hands], wrench_std[1, hands] = ft.hand_force_noise, ft.hand_torque_noise
    if scale == 0.0:
        assert np.array_equal(imu, np.tile(np.r_[base.gyro_bias, base.accel_bias], (n, 1)))
        assert not np.any(wrench)
        return
    # a sample standard deviation's relative standard error is 1 / sqrt(2 (n - 1)):
    # 1.1 % for n = 4000; within 5 of them
    tol = 5.0 / np.sqrt(2.0 * (n - 1))
    assert imu.std(axis=0) == pytest.approx(scale * imu_std, rel=tol)
    assert wrench.std(axis=0) == pytest.approx(scale * wrench_std, rel=tol)


def test_noise_scale_one_draws_the_unscaled_laws_bit_for_bit() -> None:
    """1.0 is the tables' values as written: the stream of the module doc, unscaled."""
    m = model(seed=5, noise_scale=1.0)
    imu, ft = ImuSensing(), ForceTorqueSensing()
    rng = np.random.default_rng((5, STREAM))
    gyro_bias, accel_bias = rng.normal(0.0, imu.gyro_bias, 3), rng.normal(0.0, imu.accel_bias, 3)
    assert np.array_equal(m.gyro_bias, gyro_bias) and np.array_equal(m.accel_bias, accel_bias)
    g = np.array([0.1, -0.2, 0.3])
    exact = np.ones((2, len(CONTACT_SITES), 3))
    std = np.empty_like(exact)
    std[0, :2], std[1, :2] = ft.foot_force_noise, ft.foot_torque_noise  # soles first
    std[0, 2:], std[1, 2:] = ft.hand_force_noise, ft.hand_torque_noise
    for _ in range(10):
        gyro, accel = m.imu(g, g)
        n = rng.standard_normal(6)
        assert np.array_equal(gyro, g + gyro_bias + n[:3] * imu.gyro_noise)
        assert np.array_equal(accel, g + accel_bias + n[3:] * imu.accel_noise)
        assert np.array_equal(m.wrenches(exact), exact + rng.standard_normal(exact.shape) * std)
