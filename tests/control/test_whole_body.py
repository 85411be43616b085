import mink
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.control.config import ControllerConfig
from balance_sim.control.whole_body import FrameCommand, LocalFrameTask, WholeBodyIK, rotation_log
from balance_sim.robot import description, names


@pytest.fixture(scope="module")
def model():
    return description.load_model(names.ROBOT_XML)


def test_rotation_log_matches_scipy_including_near_pi():
    rng = np.random.default_rng(0)
    vecs = list(rng.normal(size=(20, 3)))
    vecs += [
        np.array([1e-9, 0, 0]),
        np.array([0, 0, np.pi - 1e-6]),
        np.array([0.6, -0.8, 0.0]) * (np.pi - 1e-4),
        np.array([0.3, -0.2, 0.1]),
    ]
    for v in vecs:
        if np.linalg.norm(v) > np.pi:
            v = v / np.linalg.norm(v) * (np.pi - 0.1)
        rot = Rotation.from_rotvec(v).as_matrix()
        np.testing.assert_allclose(rotation_log(rot), v, atol=1e-6)


def test_local_frame_task_agrees_with_minks_frame_task(model):
    """Same error (to first order) and same Jacobian at the target as mink's FrameTask."""
    conf = mink.Configuration(model)
    conf.update(description.half_sitting_qpos(model))
    ours = LocalFrameTask(model, "site", names.R_PALM, 1.0, 1.0, gain=0.5)
    ref = mink.FrameTask(names.R_PALM, "site", position_cost=1.0, orientation_cost=1.0)
    p, r = ours.pose(conf.data)
    # at the target: zero error, identical Jacobians
    ours.set_command(model, conf.data, FrameCommand.hold(p.copy(), r.copy()), 0.005)
    ref.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(r), p))
    np.testing.assert_allclose(ours.compute_error(conf), 0.0, atol=1e-12)
    np.testing.assert_allclose(ours.compute_jacobian(conf), ref.compute_jacobian(conf), atol=1e-10)
    # a small offset: the same twist to first order (1 mm, 10 mrad)
    dp = np.array([1e-3, -5e-4, 2e-4])
    dr = Rotation.from_rotvec([0.01, 0.0, -0.005]).as_matrix()
    ours.set_command(model, conf.data, FrameCommand.hold(p + dp, r @ dr), 0.005)
    ref.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(r @ dr), p + dp))
    np.testing.assert_allclose(ours.compute_error(conf), ref.compute_error(conf), atol=5e-6)


def test_fed_axis_moves_at_the_fed_velocity(model):
    """With only the palm task, one IK step moves a fed axis by twist * dt."""
    conf = mink.Configuration(model)
    conf.update(description.half_sitting_qpos(model))
    task = LocalFrameTask(model, "site", names.R_PALM, 10.0, 10.0, gain=0.2)
    p, r = task.pose(conf.data)
    p, r = p.copy(), r.copy()
    cmd = FrameCommand.hold(p, r)
    cmd.feed[2] = True
    cmd.twist[2] = -0.05  # 5 cm/s along the palm's -z
    dt = 0.005
    task.set_command(model, conf.data, cmd, dt)
    v = mink.solve_ik(conf, [task], dt, "daqp", damping=1e-9)
    conf.integrate_inplace(v, dt)
    p1, _ = task.pose(conf.data)
    np.testing.assert_allclose(r.T @ (p1 - p), [0.0, 0.0, -0.05 * dt], atol=2e-6)


def test_ik_holds_a_standing_robot_still_and_keeps_the_command_finite(model):
    ik = WholeBodyIK(model, ControllerConfig(), 0.005)
    qpos = description.half_sitting_qpos(model)
    ik.load(qpos)
    q0 = description.half_sitting_targets(model)
    ik.reset(q0)
    feet = {s: FrameCommand.hold(*ik.frame_pose(ik.feet[s])) for s in ik.feet}
    palm = FrameCommand.hold(*ik.frame_pose(ik.palm))
    torso = ik.frame_pose(ik.torso)[1]
    res = ik.step(q0, ik.com(), np.zeros(3), feet, np.eye(3), palm, torso)
    assert res.ok
    # every task met already: the command does not move
    np.testing.assert_allclose(res.q_target, q0, atol=1e-6)


def test_the_direct_daqp_qp_gives_minks_answer_bit_for_bit(model):
    ik = WholeBodyIK(model, ControllerConfig(), 0.005)
    qpos = description.half_sitting_qpos(model)
    qpos[7:] += np.random.default_rng(0).normal(0.0, 0.02, model.nq - 7)
    ik.load(qpos)
    m, d, dt = ik.model, ik.data, ik.dt
    ik.com_task.set_target(ik.com() + 0.01)
    for task in ik.feet.values():
        cmd = FrameCommand.hold(*ik.frame_pose(task))
        cmd.position += 0.01
        task.set_command(m, d, cmd, dt)
    ik.waist.set_command(m, d, FrameCommand.hold(d.xpos[ik.waist.id], np.eye(3)), dt)
    ik.torso.set_command(m, d, FrameCommand.hold(*ik.frame_pose(ik.torso)), dt)
    palm = FrameCommand.hold(*ik.frame_pose(ik.palm))
    palm.position += 0.02
    palm.feed[2] = True
    palm.twist[2] = -0.05
    ik.palm.set_command(m, d, palm, dt)
    v_mink = mink.solve_ik(
        ik.configuration, ik.tasks, dt, "daqp", damping=ik.config.ik.damping, limits=ik.limits
    )
    v = ik._solve_direct()
    assert v is not None
    assert np.abs(v_mink).max() > 0.1  # the tasks do move the robot
    np.testing.assert_array_equal(v, v_mink)
