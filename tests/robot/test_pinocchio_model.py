"""Pinocchio's model of the robot against MuJoCo's, at random configurations."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from balance_sim.exceptions import InputError, ModelError
from balance_sim.robot.pinocchio_model import DEFAULT_FRAMES, RobotModel, imu_in_base
from balance_sim.robot.robots import hrp4
from balance_sim.robot.robots.hrp4 import HRP4

TOL = 1e-9


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.of(HRP4)


@pytest.fixture(scope="module")
def mj() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(hrp4.SCENE_XML))
    return model, mujoco.MjData(model)


def random_state(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
    """Random base pose and twist, joints uniform inside their ranges."""
    mujoco.mj_resetData(model, data)
    data.qpos[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    data.qpos[3:7] = quat / np.linalg.norm(quat)
    lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    data.qpos[7:] = rng.uniform(lo, hi)
    data.qvel[:] = rng.normal(size=model.nv)
    mujoco.mj_forward(model, data)


def base_twist(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return MuJoCo's base (position, rotation, linear velocity, angular velocity), world."""
    rot = data.xmat[1].reshape(3, 3).copy()
    # MuJoCo's free joint: qvel[0:3] world linear velocity, qvel[3:6] body angular velocity
    return data.qpos[0:3].copy(), rot, data.qvel[0:3].copy(), rot @ data.qvel[3:6]


def test_joint_order_is_names_joints(mj):
    model, _ = mj
    mj_joints = tuple(model.joint(i).name for i in range(1, model.njnt))
    assert mj_joints == HRP4.joints


def test_total_mass_equals_mujoco(robot, mj):
    model, _ = mj
    assert robot.mass == pytest.approx(float(model.body_subtreemass[1]), abs=TOL)


@pytest.mark.parametrize("seed", range(5))
def test_base_frame_kinematics_composed_with_the_base_give_mujocos_world(robot, mj, seed):
    """CoM and sites: ``p + R x`` of the base-frame values are MuJoCo's world values."""
    model, data = mj
    random_state(model, data, np.random.default_rng(seed))
    p, rot, _, _ = base_twist(data)
    kin = robot.base_frame_kinematics(data.qpos[7:].copy(), data.qvel[6:].copy())
    assert kin.frame_names == DEFAULT_FRAMES
    np.testing.assert_allclose(p + rot @ kin.com, data.subtree_com[1], rtol=0, atol=TOL)
    for name, pose in kin.frames.items():
        sid = model.site(name).id
        np.testing.assert_allclose(p + rot @ pose.position, data.site_xpos[sid], rtol=0, atol=TOL)
        np.testing.assert_allclose(
            rot @ pose.rotation, data.site_xmat[sid].reshape(3, 3), rtol=0, atol=TOL
        )
    for h in kin.placements:
        np.testing.assert_array_equal(h[3], [0.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("seed", range(3))
def test_frame_velocities_composed_with_the_base_twist_give_mujocos(robot, mj, seed):
    """``v + w x (R x) + R xdot`` and ``w + R w_rel``: MuJoCo's site Jacobians times qvel.

    A subset of the frames is placed and other frames' velocities are read:
    each row belongs to the frame it is named after.
    """
    model, data = mj
    random_state(model, data, np.random.default_rng(200 + seed))
    _, rot, v, w = base_twist(data)
    frames = ("l_palm", "r_sole", HRP4.imu.site)
    motions = ("l_sole", "r_palm", HRP4.imu.site)
    kin = robot.base_frame_kinematics(data.qpos[7:].copy(), data.qvel[6:].copy(), frames, motions)
    assert kin.placements.shape == (3, 4, 4) and kin.motions.shape == (3, 6)
    assert set(kin.frames) == set(frames) and set(kin.frame_motions) == set(motions)
    full = robot.base_frame_kinematics(data.qpos[7:].copy(), data.qvel[6:].copy())
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for name, motion in kin.frame_motions.items():
        mujoco.mj_jacSite(model, data, jp, jr, model.site(name).id)
        arm = rot @ full.frames[name].position
        np.testing.assert_allclose(
            v + np.cross(w, arm) + rot @ motion.linear, jp @ data.qvel, rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(w + rot @ motion.angular, jr @ data.qvel, rtol=0, atol=1e-12)
    # the IMU is rigid on the base: no velocity relative to it
    np.testing.assert_allclose(kin.frame_motions[HRP4.imu.site].angular, 0.0, atol=1e-15)


@pytest.mark.parametrize("seed", range(3))
def test_com_velocity_matches_a_finite_difference_of_mujoco(robot, mj, seed):
    model, data = mj
    random_state(model, data, np.random.default_rng(300 + seed))
    _, rot, v, w = base_twist(data)
    kin = robot.base_frame_kinematics(data.qpos[7:].copy(), data.qvel[6:].copy())
    vcom = v + np.cross(w, rot @ kin.com) + rot @ kin.com_velocity
    # central difference of MuJoCo's subtree_com along qvel (integrated on the manifold)
    h = 1e-6
    qpos0, coms = data.qpos.copy(), []
    for sign in (-1.0, 1.0):
        qpos = qpos0.copy()
        mujoco.mj_integratePos(model, qpos, data.qvel, sign * h)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        coms.append(data.subtree_com[1].copy())
    np.testing.assert_allclose(vcom, (coms[1] - coms[0]) / (2 * h), rtol=0, atol=1e-7)


def test_imu_in_base_is_mujocos_imu_site_in_the_base(robot, mj):
    model, data = mj
    random_state(model, data, np.random.default_rng(9))
    imu = data.site_xmat[model.site(HRP4.imu.site).id].reshape(3, 3)
    expected = data.xmat[1].reshape(3, 3).T @ imu
    np.testing.assert_allclose(imu_in_base(robot), expected, rtol=0, atol=1e-12)
    with pytest.raises(ModelError, match=r"frame \(site\) 'imu' does not exist"):
        imu_in_base(RobotModel(hrp4.ROBOT_XML, HRP4.joints, frames=("r_sole",)))


def test_missing_frame_names_the_available_ones():
    with pytest.raises(ModelError, match=r"frame \(site\) 'nose' does not exist.*r_sole"):
        RobotModel(hrp4.ROBOT_XML, HRP4.joints, frames=("r_sole", "nose"))


def test_a_frame_not_looked_up_is_a_model_error():
    robot = RobotModel(hrp4.ROBOT_XML, HRP4.joints, frames=("r_sole",))
    zeros = np.zeros(len(HRP4.joints))
    with pytest.raises(ModelError, match=r"frame \(site\) 'l_palm' does not exist.*r_sole"):
        robot.base_frame_kinematics(zeros, zeros, ("l_palm",))


def test_missing_joint_is_a_model_error():
    with pytest.raises(ModelError, match="joint 'R_TOE_P' does not exist"):
        RobotModel(hrp4.ROBOT_XML, joint_names=(*HRP4.joints[:-1], "R_TOE_P"))


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        RobotModel(tmp_path / "nope.xml", HRP4.joints)
