"""The controller's sensor processing: gravity compensation of the F/T readings on the plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.robot import mjcf
from balance_sim.robot.description import CONTACT_SITES
from balance_sim.robot.pinocchio_model import RobotModel
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.robot.sensing import LinkLoads, SensorProcessing
from balance_sim.robot.sensor_config import (
    EncoderSensing,
    ForceTorqueSensing,
    ImuSensing,
    SensorsConfig,
)
from balance_sim.sim.plant import Plant

#: Realistic readings without noise, bias or quantisation (the link weight left in).
EXACT = SensorsConfig(
    kind="realistic",
    imu=ImuSensing(gyro_noise=0, gyro_bias=0, accel_noise=0, accel_bias=0),
    force_torque=ForceTorqueSensing(
        foot_force_noise=0, foot_torque_noise=0, hand_force_noise=0, hand_torque_noise=0
    ),
    encoders=EncoderSensing(resolution=0.0),
)


@pytest.fixture(scope="module")
def standing():
    """A plant after 0.2 s standing, its realistic reading and its ground truth."""
    config = EXACT.model_copy(
        update={"imu": EXACT.imu.model_copy(update={"orientation": "simulator"})}
    )
    plant = Plant(HRP4, sensing=config)
    for _ in range(40):
        plant.step(5)
    return plant, config


def truth_in_contact_frames(plant):
    gt = plant.ground_truth(with_contacts=False)
    out = {}
    for i, s in enumerate(gt.sensor_names):
        r_c = gt.site_matrices[gt.site_names.index(s)]
        out[s] = (r_c.T @ gt.sensor_wrenches[0][i], r_c.T @ gt.sensor_wrenches[1][i])
    return out


def test_the_plant_leaves_the_link_weight_in_and_the_controller_removes_it(standing) -> None:
    plant, config = standing
    processing = SensorProcessing.of(config, RobotModel.of(HRP4), plant.model, HRP4)
    raw = plant.read()
    done = processing.reset(raw)
    truth = truth_in_contact_frames(plant)
    loads = LinkLoads.of(plant.model, HRP4)
    for i, s in enumerate(CONTACT_SITES):
        weight = loads.mass[i] * 9.81
        # the raw force carries the link's weight (a sole's frame is level: along -z)
        gap = raw.wrenches[s].force - truth[s][0]
        assert np.linalg.norm(gap) == pytest.approx(weight, rel=1e-9)
        if s.endswith("sole"):
            assert gap[2] == pytest.approx(-weight, abs=1e-3 * weight)
        # compensated with the true orientation: the plant's ground truth to round-off
        assert np.abs(done.wrenches[s].force - truth[s][0]).max() < 1e-9
        assert np.abs(done.wrenches[s].torque - truth[s][1]).max() < 1e-9


def test_residual_of_an_orientation_error_is_the_weight_times_its_angle(standing) -> None:
    """Compensating with a base orientation off by 2 deg leaves |m_l g| * 2 sin(1 deg)."""
    plant, _ = standing
    loads = LinkLoads.of(plant.model, HRP4)
    truth = truth_in_contact_frames(plant)
    raw = plant.read()
    gt = plant.ground_truth(with_contacts=False)
    r_true = np.array([gt.site_matrices[gt.site_names.index(s)] for s in CONTACT_SITES])
    tilt = Rotation.from_rotvec([0.0, math.radians(2.0), 0.0]).as_matrix()
    wrenches = np.array(
        [
            [raw.wrenches[s].force for s in CONTACT_SITES],
            [raw.wrenches[s].torque for s in CONTACT_SITES],
        ]
    )
    est = loads.compensate(wrenches, tilt @ r_true)
    for i, s in enumerate(CONTACT_SITES):
        residual = np.linalg.norm(est[0, i] - truth[s][0])
        expected = loads.mass[i] * 9.81 * 2 * math.sin(math.radians(1.0))
        assert residual == pytest.approx(expected, rel=1e-6)


def test_link_loads_are_the_models_links() -> None:
    model = mjcf.load_model(HRP4.robot_mjcf())
    loads = LinkLoads.of(model, HRP4)
    assert loads.sites == CONTACT_SITES
    assert loads.mass == pytest.approx([0.58, 0.58, 0.14, 0.14])
    assert np.abs(loads.gravity - [0.0, 0.0, -9.81]).max() < 1e-12


def test_the_gyro_bias_is_learnt_against_the_standing_soles() -> None:
    """Standing, the learnt bias is the drawn one (0.02 rad/s std) within 10 % of its norm."""
    config = SensorsConfig(kind="realistic", imu=ImuSensing(gyro_bias=0.02))
    plant = Plant(HRP4, sensing=config, seed=5)
    processing = SensorProcessing.of(config, RobotModel.of(HRP4), plant.model, HRP4)
    processing.reset(plant.read())
    for _ in range(200):
        plant.step(5)
        processing.process(plant.read())
    assert plant.sensor_model is not None
    bias = plant.sensor_model.gyro_bias
    assert np.linalg.norm(bias) > 0.01  # the draw is large enough to see
    assert np.linalg.norm(processing.gyro_bias - bias) < 0.1 * np.linalg.norm(bias)
