"""Pinocchio's model of the robot against MuJoCo's, at random configurations."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from balance_sim.exceptions import InputError, ModelError
from balance_sim.robot import names
from balance_sim.robot.pinocchio_model import DEFAULT_FRAMES, RobotModel
from balance_sim.robot.pose import Pose, quat_wxyz_to_matrix

TOL = 1e-9


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="module")
def mj() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(names.SCENE_XML))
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


def test_joint_order_is_names_joints(mj):
    model, _ = mj
    mj_joints = tuple(model.joint(i).name for i in range(1, model.njnt))
    assert mj_joints == names.JOINTS


def test_total_mass_equals_mujoco(robot, mj):
    model, _ = mj
    assert robot.mass == pytest.approx(float(model.body_subtreemass[1]), abs=TOL)


@pytest.mark.parametrize("seed", range(5))
def test_com_and_frames_equal_mujoco(robot, mj, seed):
    model, data = mj
    random_state(model, data, np.random.default_rng(seed))
    q = robot.q_from_qpos(data.qpos)
    np.testing.assert_allclose(robot.com(q), data.subtree_com[1], rtol=0, atol=TOL)
    poses = robot.frame_poses(q)
    for name in DEFAULT_FRAMES:
        sid = model.site(name).id
        np.testing.assert_allclose(poses[name].position, data.site_xpos[sid], rtol=0, atol=TOL)
        np.testing.assert_allclose(
            poses[name].rotation, data.site_xmat[sid].reshape(3, 3), rtol=0, atol=TOL
        )
        single = robot.frame_pose(q, name)
        np.testing.assert_allclose(single.position, poses[name].position, rtol=0, atol=0)


@pytest.mark.parametrize("seed", range(3))
def test_qpos_qvel_round_trip(robot, mj, seed):
    model, data = mj
    random_state(model, data, np.random.default_rng(100 + seed))
    q = robot.q_from_qpos(data.qpos)
    v = robot.v_from_qvel(data.qpos, data.qvel)
    # Quaternion order: pinocchio (x, y, z, w), MuJoCo (w, x, y, z).
    np.testing.assert_array_equal(q[3:7], data.qpos[[4, 5, 6, 3]])
    np.testing.assert_allclose(robot.qpos_from_q(q), data.qpos, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.qvel_from_v(q, v), data.qvel, rtol=0, atol=1e-12)
    # configuration() from a Pose gives the same q (up to the quaternion's sign).
    rot = quat_wxyz_to_matrix(data.qpos[3:7])
    q2 = robot.configuration(Pose(data.qpos[0:3].copy(), rot), data.qpos[7:])
    sign = np.sign(q2[6] * q[6])
    np.testing.assert_allclose(q2[3:7] * sign, q[3:7], rtol=0, atol=1e-12)
    np.testing.assert_allclose(q2[7:], q[7:], rtol=0, atol=0)


@pytest.mark.parametrize("seed", range(3))
def test_velocity_conventions_match_mujoco(robot, mj, seed):
    """Frame velocities: pinocchio's J v equals MuJoCo's site Jacobian times qvel.

    This checks the free-joint convention: MuJoCo's qvel[3:6] is the angular
    velocity in the body frame and qvel[0:3] the linear one in the world frame.
    """
    model, data = mj
    random_state(model, data, np.random.default_rng(200 + seed))
    q = robot.q_from_qpos(data.qpos)
    v = robot.v_from_qvel(data.qpos, data.qvel)
    jp = np.zeros((3, model.nv))
    jr = np.zeros((3, model.nv))
    for name in (names.R_SOLE, names.R_PALM, names.IMU_SITE):
        jac = robot.frame_jacobian(q, name)
        mujoco.mj_jacSite(model, data, jp, jr, model.site(name).id)
        np.testing.assert_allclose(jac[:3] @ v, jp @ data.qvel, rtol=0, atol=1e-12)
        np.testing.assert_allclose(jac[3:] @ v, jr @ data.qvel, rtol=0, atol=1e-12)
    # The base's own angular velocity in world axes: R qvel[3:6].
    rot = quat_wxyz_to_matrix(data.qpos[3:7])
    jac_imu = robot.frame_jacobian(q, names.IMU_SITE)
    np.testing.assert_allclose(jac_imu[3:] @ v, rot @ data.qvel[3:6], rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_com_velocity_matches_finite_difference_of_mujoco(robot, mj, seed):
    model, data = mj
    random_state(model, data, np.random.default_rng(300 + seed))
    q = robot.q_from_qpos(data.qpos)
    v = robot.v_from_qvel(data.qpos, data.qvel)
    vcom = robot.com_velocity(q, v)
    # Central difference of MuJoCo's subtree_com along qvel (integrated on the manifold).
    h = 1e-6
    qpos0, coms = data.qpos.copy(), []
    for sign in (-1.0, 1.0):
        qpos = qpos0.copy()
        mujoco.mj_integratePos(model, qpos, data.qvel, sign * h)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        coms.append(data.subtree_com[1].copy())
    fd = (coms[1] - coms[0]) / (2 * h)
    np.testing.assert_allclose(vcom, fd, rtol=0, atol=1e-7)
    np.testing.assert_allclose(robot.com_jacobian(q) @ v, vcom, rtol=0, atol=1e-12)
    # Linear centroidal momentum is m vcom.
    hg = robot.centroidal_momentum(q, v)
    np.testing.assert_allclose(hg[:3], robot.mass * vcom, rtol=0, atol=1e-10)
    # Angular momentum about the CoM: MuJoCo's subtree_angmom of the robot.
    data.qpos[:] = qpos0
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    np.testing.assert_allclose(hg[3:], data.subtree_angmom[1], rtol=0, atol=1e-10)


@pytest.mark.parametrize("seed", range(3))
def test_base_frame_kinematics_composes_to_world(robot, mj, seed):
    """Relative kinematics composed with the base pose and twist give the world values."""
    model, data = mj
    random_state(model, data, np.random.default_rng(400 + seed))
    kin = robot.base_frame_kinematics(data.qpos[7:].copy(), data.qvel[6:].copy())
    rot = quat_wxyz_to_matrix(data.qpos[3:7])
    base = Pose(data.qpos[0:3].copy(), rot)
    omega = rot @ data.qvel[3:6]
    vbase = data.qvel[0:3]
    np.testing.assert_allclose(base.apply(kin.com), data.subtree_com[1], rtol=0, atol=TOL)
    q = robot.q_from_qpos(data.qpos)
    v = robot.v_from_qvel(data.qpos, data.qvel)
    vcom = vbase + np.cross(omega, rot @ kin.com) + rot @ kin.com_velocity
    np.testing.assert_allclose(vcom, robot.com_velocity(q, v), rtol=0, atol=1e-12)
    for name in DEFAULT_FRAMES:
        world = base @ kin.frames[name]
        sid = model.site(name).id
        np.testing.assert_allclose(world.position, data.site_xpos[sid], rtol=0, atol=TOL)
        np.testing.assert_allclose(
            world.rotation, data.site_xmat[sid].reshape(3, 3), rtol=0, atol=TOL
        )
        mo = kin.frame_motions[name]
        vsite = vbase + np.cross(omega, rot @ kin.frames[name].position) + rot @ mo.linear
        jac = robot.frame_jacobian(q, name)
        np.testing.assert_allclose(vsite, jac[:3] @ v, rtol=0, atol=1e-12)


def test_missing_frame_names_the_available_ones():
    with pytest.raises(ModelError, match=r"frame \(site\) 'nose' does not exist.*r_sole"):
        RobotModel(frames=("r_sole", "nose"))


def test_missing_joint_is_a_model_error():
    with pytest.raises(ModelError, match="joint 'R_TOE_P' does not exist"):
        RobotModel(joint_names=(*names.JOINTS[:-1], "R_TOE_P"))


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        RobotModel(tmp_path / "nope.xml")


@pytest.mark.parametrize("seed", range(3))
def test_base_kinematics_raw_equals_the_full_pass(robot, mj, seed):
    """The fast pass (few frames, floats) gives base_frame_kinematics' values."""
    model, data = mj
    random_state(model, data, np.random.default_rng(500 + seed))
    joints, rates = data.qpos[7:].copy(), data.qvel[6:].copy()
    frames = (names.L_PALM, names.R_SOLE, names.IMU_SITE)
    motions = (names.L_SOLE, names.R_PALM)
    raw = robot.base_kinematics_raw(
        joints, rates, [robot.frame_id(n) for n in frames], [robot.frame_id(n) for n in motions]
    )
    full = robot.base_frame_kinematics(joints, rates)
    np.testing.assert_allclose(raw.com, full.com, rtol=0, atol=1e-12)
    np.testing.assert_allclose(raw.com_velocity, full.com_velocity, rtol=0, atol=1e-12)
    assert len(raw.placements) == len(frames)
    for name, rows in zip(frames, raw.placements, strict=True):
        h = np.array(rows)
        np.testing.assert_array_equal(h[3], [0.0, 0.0, 0.0, 1.0])
        np.testing.assert_allclose(h[:3, :3], full.frames[name].rotation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(h[:3, 3], full.frames[name].position, rtol=0, atol=1e-12)
    for name, mo in zip(motions, raw.motions, strict=True):
        np.testing.assert_allclose(mo[:3], full.frame_motions[name].linear, rtol=0, atol=1e-12)
        np.testing.assert_allclose(mo[3:], full.frame_motions[name].angular, rtol=0, atol=1e-12)


def test_frame_id_of_a_missing_frame_is_a_model_error():
    robot = RobotModel(frames=(names.R_SOLE,))
    assert robot.frame_id(names.R_SOLE) == robot.frame_ids[names.R_SOLE]
    with pytest.raises(ModelError, match=r"frame \(site\) 'l_palm' does not exist"):
        robot.frame_id(names.L_PALM)


@pytest.mark.parametrize("seed", range(2))
def test_base_kinematics_into_writes_the_raw_values(robot, mj, seed):
    """The array-writing pass (the compiled observer's) gives base_kinematics_raw's floats."""
    model, data = mj
    random_state(model, data, np.random.default_rng(700 + seed))
    joints, rates = data.qpos[7:].copy(), data.qvel[6:].copy()
    frames = [robot.frame_id(n) for n in (names.R_SOLE, names.L_PALM, names.IMU_SITE)]
    motions = [robot.frame_id(n) for n in (names.L_SOLE, names.R_PALM)]
    raw = robot.base_kinematics_raw(joints, rates, frames, motions)
    placements, mo = np.full((3, 4, 4), np.nan), np.full((2, 6), np.nan)
    com, vcom = np.full(3, np.nan), np.full(3, np.nan)
    robot.base_kinematics_into(joints, rates, frames, motions, placements, mo, com, vcom)
    np.testing.assert_array_equal(placements, np.array(raw.placements))
    np.testing.assert_array_equal(mo, np.array(raw.motions))
    np.testing.assert_array_equal(com, raw.com)
    np.testing.assert_array_equal(vcom, raw.com_velocity)
