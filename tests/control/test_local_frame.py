import mink
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.control.tasks.local_frame import FrameCommand, LocalFrameTask
from balance_sim.robot import mjcf
from balance_sim.robot.robots import hrp4
from balance_sim.robot.robots.hrp4 import HRP4


@pytest.fixture(scope="module")
def model():
    return mjcf.load_model(hrp4.ROBOT_XML)


def test_local_frame_task_agrees_with_minks_frame_task(model):
    """mink's FrameTask in world axes: the same Jacobian at the target, error to first order."""
    conf = mink.Configuration(model)
    conf.update(mjcf.standing_qpos(model, HRP4))
    ours = LocalFrameTask(model, "site", "r_palm", 1.0, 1.0, gain=0.5)
    ref = mink.FrameTask("r_palm", "site", position_cost=1.0, orientation_cost=1.0)
    p, r = (np.array(a) for a in ours.pose(conf.data))
    # blockdiag(R, R): mink's local axes -> world axes; mink's error is the twist
    # towards the target (J = minus the body Jacobian), ours its opposite
    world = -np.kron(np.eye(2), r)
    ours.set_command(FrameCommand.hold(p, r), 0.005)
    ref.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(r), p))
    np.testing.assert_allclose(ours.compute_error(conf), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        ours.compute_jacobian(conf), world @ ref.compute_jacobian(conf), atol=1e-10
    )
    # a small offset: the same error to first order (1 mm, 10 mrad)
    dp = np.array([1e-3, -5e-4, 2e-4])
    dr = Rotation.from_rotvec([0.01, 0.0, -0.005]).as_matrix()
    ours.set_command(FrameCommand.hold(p + dp, r @ dr), 0.005)
    ref.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(r @ dr), p + dp))
    np.testing.assert_allclose(ours.compute_error(conf), world @ ref.compute_error(conf), atol=5e-6)


def test_the_jacobian_is_the_derivative_of_the_error_at_the_reference(model):
    """Finite differences of the error along random tangent directions, on the reference.

    (Away from it the Jacobian is the first-order one, as mink's FrameTask near its target.)
    """
    rng = np.random.default_rng(4)
    q0 = mjcf.standing_qpos(model, HRP4)
    conf = mink.Configuration(model, q0)
    for kind, name in (("site", "r_palm"), ("body", HRP4.torso_body)):
        task = LocalFrameTask(model, kind, name, 1.0, 1.0, gain=1.0)
        p, r = (np.array(a) for a in task.pose(conf.data))
        task.set_command(FrameCommand.hold(p, r), 0.005)
        conf.update(q0)
        jac, e0 = task.compute_jacobian(conf), task.compute_error(conf)
        for _ in range(3):
            v = rng.normal(size=model.nv)
            eps = 1e-7
            q = q0.copy()
            conf.integrate_inplace(v, eps)
            e1 = task.compute_error(conf)
            conf.update(q)
            np.testing.assert_allclose((e1 - e0) / eps, jac @ v, rtol=1e-4, atol=1e-5)


def test_a_fed_axis_moves_at_the_fed_velocity(model):
    """With only the palm task, one IK step moves a fed axis by twist * dt."""
    conf = mink.Configuration(model)
    conf.update(mjcf.standing_qpos(model, HRP4))
    task = LocalFrameTask(model, "site", "r_palm", 10.0, 10.0, gain=0.2)
    p, r = (np.array(a) for a in task.pose(conf.data))
    cmd = FrameCommand.hold(p, r)
    cmd.feed[2] = True
    cmd.twist[2] = -0.05  # 5 cm/s along the palm's -z
    dt = 0.005
    task.set_command(cmd, dt)
    v = mink.solve_ik(conf, [task], dt, "daqp", damping=1e-9)
    conf.integrate_inplace(v, dt)
    p1, _ = task.pose(conf.data)
    np.testing.assert_allclose(r.T @ (p1 - p), [0.0, 0.0, -0.05 * dt], atol=2e-6)


def test_a_moving_reference_is_tracked_without_lag(model):
    """A reference moving at u, its velocity fed forward: the frame moves by u dt."""
    conf = mink.Configuration(model)
    conf.update(mjcf.standing_qpos(model, HRP4))
    task = LocalFrameTask(model, "site", "r_palm", 10.0, 10.0, gain=0.2)
    p, r = (np.array(a) for a in task.pose(conf.data))
    cmd = FrameCommand.hold(p, r)  # on the reference now, which moves at 2 cm/s along local y
    cmd.feedforward[1] = 0.02
    dt = 0.005
    task.set_command(cmd, dt)
    v = mink.solve_ik(conf, [task], dt, "daqp", damping=1e-9)
    conf.integrate_inplace(v, dt)
    p1, _ = task.pose(conf.data)
    np.testing.assert_allclose(r.T @ (p1 - p), [0.0, 0.02 * dt, 0.0], atol=2e-6)


_KERNEL_CASE = """
import json, sys
import numpy as np
from scipy.spatial.transform import Rotation
from balance_sim.control.tasks.local_frame import command_error
rng = np.random.default_rng(5)
out = []
for k in range(20):
    rot = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    # the last cases near pi: the rotation log's other branch
    angle = np.pi - 1e-4 if k >= 15 else 0.3
    ref = rot @ Rotation.from_rotvec(rng.normal(size=3) * 0 + [angle, 0.0, 0.0]).as_matrix()
    feed = rng.random(6) < 0.3
    e = np.empty(6)
    command_error(rng.normal(size=3), rot, rng.normal(size=3), ref, feed,
                  rng.normal(size=6), rng.normal(size=6), 0.01, e)
    out.append(e.tolist())
json.dump(out, sys.stdout)
"""


def test_the_compiled_error_is_the_interpreted_one():
    """command_error compiled and under NUMBA_DISABLE_JIT=1: one source, the same floats."""
    import json
    import os
    import subprocess
    import sys

    def run(disable):
        env = {**os.environ, "NUMBA_DISABLE_JIT": "1" if disable else "0"}
        res = subprocess.run(
            [sys.executable, "-c", _KERNEL_CASE],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        return np.array(json.loads(res.stdout))

    compiled, interpreted = run(False), run(True)
    assert np.all(np.isfinite(compiled)) and np.abs(compiled).max() > 0.1
    # numba may contract a multiply-add: round-off
    np.testing.assert_allclose(compiled, interpreted, rtol=1e-12, atol=1e-12)
