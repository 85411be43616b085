"""The controller's sensor processing: gravity compensation of the F/T readings on the plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.balance.wrench import Wrench
from balance_sim.robot import mjcf, sensing_kernel
from balance_sim.robot.description import CONTACT_SITES
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.pinocchio_model import RobotModel
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.robot.sensing import (
    EDGE_LINE_M,
    FLAT_COP_MARGIN_M,
    LinkLoads,
    SensorProcessing,
)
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

#: The scenarios' sole rectangles, (half length, half width), m.
SOLE_SIZES = {"r_sole": (0.12, 0.069), "l_sole": (0.12, 0.069)}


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
    processing = SensorProcessing.of(config, RobotModel.of(HRP4), plant.model, HRP4, SOLE_SIZES)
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
    processing = SensorProcessing.of(config, RobotModel.of(HRP4), plant.model, HRP4, SOLE_SIZES)
    processing.reset(plant.read())
    for _ in range(200):
        plant.step(5)
        processing.process(plant.read())
    assert plant.sensor_model is not None
    bias = plant.sensor_model.gyro_bias
    assert np.linalg.norm(bias) > 0.01  # the draw is large enough to see
    assert np.linalg.norm(processing.gyro_bias - bias) < 0.1 * np.linalg.norm(bias)


# ------------------------------------------------- a body pivoting on its heels
#: The pivot: 3 deg back about the heel edges over 1 s (a smooth cosine), then held.
PIVOT_DEG, PIVOT_S, HOLD_S, DT = 3.0, 1.0, 0.5, 0.005


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class _HeelPivot:
    """A rigid robot (joints at the standing keyframe) tilting back about its heel edge.

    ``R(t) = Ry(theta(t)) R0`` (world from base, ``R0`` the soles level), the
    base placed so that the right heel's midpoint stays where it is; each
    sole carries half of 380 N, its CoP on its heel edge.
    """

    def __init__(self):
        self.model = RobotModel.of(HRP4)
        self.mj = mjcf.load_model(HRP4.robot_mjcf())
        self.loads = LinkLoads.of(self.mj, HRP4)
        self.q = mjcf.standing_targets(self.mj, HRP4)
        zeros = np.zeros_like(self.q)
        kin = self.model.base_frame_kinematics(self.q, zeros, ("r_sole", "l_sole", "imu"), ())
        self.soles = kin.placements[:2]
        self.imu_b = kin.placements[2, :3, 3]
        self.imu_rot_b = kin.placements[2, :3, :3]
        from balance_sim.robot.attitude import level_rotation

        self.r0 = level_rotation(self.soles[:, :3, 2].sum(axis=0))
        self.heel_b = self.soles[0, :3, 3] + self.soles[0, :3, :3] @ np.array([-0.12, 0, 0])

    def angle(self, t: float) -> float:
        s = min(t, PIVOT_S) / PIVOT_S
        return -math.radians(PIVOT_DEG) * 0.5 * (1.0 - math.cos(math.pi * s))

    def rotation(self, t: float) -> np.ndarray:
        return _rot_y(self.angle(t)) @ self.r0

    def imu_position(self, t: float) -> np.ndarray:
        r = self.rotation(t)
        return self.r0 @ self.heel_b + r @ (self.imu_b - self.heel_b)

    def reading(self, t: float, cop_x: float = -0.12) -> Measurements:
        h = 1e-4
        r = self.rotation(t)
        rate = (self.angle(t + h) - self.angle(t - h)) / (2 * h) * np.array([0.0, 1.0, 0.0])
        acc = (
            self.imu_position(t + h) - 2 * self.imu_position(t) + self.imu_position(t - h)
        ) / h**2
        imu_world = r @ self.imu_rot_b
        gyro = imu_world.T @ rate
        accel = imu_world.T @ (acc + np.array([0.0, 0.0, 9.81]))
        wrenches = {}
        for i, s in enumerate(("r_sole", "l_sole")):
            r_c = r @ self.soles[i, :3, :3]
            force = r_c.T @ np.array([0.0, 0.0, 190.0])
            torque = np.cross([cop_x, 0.0, 0.0], force)
            weight = self.loads.mass[i] * (r_c.T @ self.loads.gravity)  # what compensate removes
            wrenches[s] = Wrench(force + weight, torque + np.cross(self.loads.com[i], weight))
        imu = ImuReading(np.full(4, np.nan), gyro, accel)
        return Measurements(t, self.q.copy(), np.zeros_like(self.q), imu, wrenches)


@pytest.fixture(scope="module")
def pivot():
    return _HeelPivot()


def _pivot_errors(pivot: _HeelPivot, processing: SensorProcessing) -> tuple[float, float]:
    """Run the pivot; return the largest and the final tilt error of the estimate, deg."""
    processing.reset(pivot.reading(0.0))
    worst = 0.0
    for k in range(1, round((PIVOT_S + HOLD_S) / DT) + 1):
        t = k * DT
        processing.process(pivot.reading(t))
        up_est = processing.attitude.base_rotation[2]
        up_true = pivot.rotation(t)[2]
        err = math.degrees(math.atan2(np.linalg.norm(np.cross(up_est, up_true)), up_est @ up_true))
        worst = max(worst, err)
    return worst, err


def test_a_body_pivoting_on_its_heels_keeps_its_tilt_estimate(pivot) -> None:
    """3 deg back about the heel edges: the estimate follows within 0.05 deg.

    Measured: 0.025 deg at worst, 0.003 deg at the end. The soles' CoPs sit
    on their heel edges, so neither their normal nor their rate is the
    world's: taken as flat because both are loaded, the estimate stayed with
    the soles (3.2 deg of error); taken as not flat but with the kinematic
    acceleration of still soles (the base turning at minus their rate, i.e.
    not at all), 0.54 deg.
    """
    processing = SensorProcessing(EXACT, pivot.model, pivot.loads, SOLE_SIZES)
    worst, final = _pivot_errors(pivot, processing)
    assert worst < 0.05
    assert final < 0.01


def test_the_heel_pivot_is_not_flat_and_its_acceleration_is_the_rigid_bodys(pivot) -> None:
    """Mid-pivot the soles are not flat, and the stance acceleration is the IMU's true one."""
    processing = SensorProcessing(EXACT, pivot.model, pivot.loads, SOLE_SIZES)
    m = pivot.reading(0.5)
    kin = pivot.model.base_frame_kinematics(m.q, m.qdot, ("r_sole", "l_sole"), ("r_sole", "l_sole"))
    raw = np.array([[m.wrenches[s].force, m.wrenches[s].torque] for s in ("r_sole", "l_sole")])
    cops, flat = processing.sole_contacts(kin, raw, ["r_sole", "l_sole"])
    assert not flat.any()
    assert np.abs(cops - [[-0.12, 0.0], [-0.12, 0.0]]).max() < 0.01  # within the weight's lever
    centred = pivot.reading(0.5, cop_x=0.0)
    raw = np.array([[centred.wrenches[s].force, centred.wrenches[s].torque] for s in SOLE_SIZES])
    assert processing.sole_contacts(kin, raw, list(SOLE_SIZES))[1].all()


def test_two_soles_pivot_only_about_an_edge_of_both(pivot) -> None:
    """Both heels: one line, the body can pivot; a side edge of each, or one heel: it cannot.

    The soles stand side by side (the standing keyframe): their heel edges
    are one line, their +y side edges two parallel lines 0.16 m apart (the
    CoPs of faults/imu_bias while the faulty gyro rolls the body).
    """
    frames, both = pivot.soles, np.array([True, True])
    half_sizes = np.array([SOLE_SIZES[s] for s in SOLE_SIZES])

    def pivot_edges(cops, loaded):
        out = np.empty(len(cops), dtype=bool)
        sensing_kernel.pivot_edges(
            np.ascontiguousarray(frames), cops, loaded, half_sizes,
            FLAT_COP_MARGIN_M, EDGE_LINE_M, out,
        )  # fmt: skip
        return out

    heels = np.array([[-0.12, 0.0], [-0.12, 0.01]])
    assert pivot_edges(heels, both).all()
    sides = np.array([[0.0, 0.069], [0.01, 0.069]])
    assert not pivot_edges(sides, both).any()
    one_heel = np.array([[-0.12, 0.0], [0.0, 0.0]])
    assert not pivot_edges(one_heel, both).any()
    alone = np.array([True, False])  # one sole loaded: any of its edges
    assert pivot_edges(sides, alone).tolist() == [True, False]


def test_the_gyro_bias_is_learnt_against_the_soles_tick_mean_rate(pivot) -> None:
    """A joint rate sampled at the tick that does not move the joint is not learnt as bias.

    Standing still, the ankles' sampled rates read 0.01 rad/s (a servo ripple
    sampled at one phase of the tick: its mean over the tick, what the joint
    angles' difference gives, is 0); the gyro reads its tick mean, the bias
    0.002 rad/s about y. The learnt bias is the gyro's to 1e-6 rad/s; learnt
    against the sampled rates it is 0.01 rad/s off.
    """
    processing = SensorProcessing(EXACT, pivot.model, pivot.loads, SOLE_SIZES)
    names = list(pivot.model.joint_names)
    qdot = np.zeros_like(pivot.q)
    qdot[[names.index("R_ANKLE_P"), names.index("L_ANKLE_P")]] = 0.01
    bias = np.array([0.0, 0.002, 0.0])
    base = pivot.reading(0.0, cop_x=0.0)  # flat: the CoPs at the soles' centres

    def reading(t: float) -> Measurements:
        imu = ImuReading(base.imu.orientation, pivot.imu_rot_b.T @ bias, base.imu.accelerometer)
        return Measurements(t, pivot.q.copy(), qdot.copy(), imu, base.wrenches)

    processing.reset(reading(0.0))
    for k in range(1, 201):
        processing.process(reading(k * DT))
    learnt = pivot.imu_rot_b @ processing.gyro_bias
    assert np.abs(learnt - bias).max() < 1e-6
