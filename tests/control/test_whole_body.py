import mink
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.control.config import ControllerConfig
from balance_sim.control.ik import solve_ik
from balance_sim.control.tasks.local_frame import FrameCommand
from balance_sim.control.whole_body import WholeBodyIK
from balance_sim.robot import mjcf
from balance_sim.robot.robots import hrp4
from balance_sim.robot.robots.hrp4 import HRP4


@pytest.fixture(scope="module")
def model():
    return mjcf.load_model(hrp4.ROBOT_XML)


def _limits(model):
    jidx = mjcf.joint_index(model, HRP4)
    jnt = model.dof_jntid[np.asarray(jidx.dof)]
    return np.asarray(jidx.qpos), model.jnt_range[jnt, 0], model.jnt_range[jnt, 1]


def _random_case(ik, rng, near_pi=False):
    """A random configuration (some joints next to a limit) and random commands."""
    model = ik.model
    qidx, lo, hi = _limits(model)
    qpos = mjcf.standing_qpos(model, HRP4)
    qpos[:3] = rng.normal(0.0, 0.3, 3)
    qpos[3:7] = Rotation.from_rotvec(rng.normal(0.0, 0.3, 3)).as_quat(scalar_first=True)
    q = rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
    # a few joints 1e-4 rad from a limit: the tasks push them onto their bound
    for j in rng.choice(len(q), 6, replace=False):
        q[j] = hi[j] - 1e-4 if rng.random() < 0.5 else lo[j] + 1e-4
    qpos[qidx] = q
    ik.load(qpos)
    posture = mjcf.standing_qpos(model, HRP4)
    posture[qidx] += rng.normal(0.0, 0.1, len(q))
    ik.posture_task.set_target(posture)

    def command(task, feed_p):
        p, r = ik.frame_pose(task)
        rv = rng.normal(0.0, 0.05, 3)
        if near_pi:
            rv = rv / np.linalg.norm(rv) * (np.pi - 1e-4)
        cmd = FrameCommand.hold(
            p + rng.normal(0.0, 0.01, 3), r @ Rotation.from_rotvec(rv).as_matrix()
        )
        cmd.feed[:] = rng.random(6) < feed_p
        cmd.twist[:] = rng.normal(0.0, 0.05, 6)
        if rng.random() < 0.5:
            cmd.feedforward[:] = rng.normal(0.0, 0.05, 6)
        return cmd

    feet = {s: command(t, 0.3) for s, t in ik.feet.items()}
    palm = {"r_palm": command(ik.palm, 0.3)}
    rot = {}
    for name, task in (("waist", ik.waist), ("torso", ik.torso)):
        rv = rng.normal(0.0, 0.05, 3)
        if near_pi:
            rv = rv / np.linalg.norm(rv) * (np.pi - 2e-4)
        rot[name] = ik.frame_pose(task)[1] @ Rotation.from_rotvec(rv).as_matrix()
    com_target = ik.com() + rng.normal(0.0, 0.01, 3)
    com_velocity = rng.normal(0.0, 0.05, 3)
    return (com_target, com_velocity, feet, rot["waist"], palm, rot["torso"])


ZERO_WEIGHTS = {"waist": {"torso_weight": 0.0}, "hand": {"orientation_weight": 0.0}}


@pytest.mark.parametrize(("near_pi", "overrides"), [(False, {}), (True, {}), (False, ZERO_WEIGHTS)])
def test_the_ik_problem_is_minks(model, near_pi, overrides):
    """build gives mink.build_ik's H and c, and the joint box is its configuration limit.

    Random configurations and commands (fed axes, feed-forward), rotations
    near pi (the rotation log's other branch), and zero-cost axis groups.
    """
    ik = WholeBodyIK(model, HRP4, ControllerConfig.model_validate(overrides), 0.005, ["r_palm"])
    rng = np.random.default_rng(7 if near_pi else 3 + len(overrides))
    limit = mink.ConfigurationLimit(model)
    n_active = 0
    for _ in range(10 if near_pi else 25):
        problem = ik.build(*_random_case(ik, rng, near_pi))
        ref = mink.build_ik(ik.configuration, ik.tasks, ik.dt, ik.config.ik.damping, [limit])
        np.testing.assert_allclose(problem.H, ref.P, rtol=1e-14, atol=1e-9)
        np.testing.assert_allclose(problem.c, ref.q, rtol=1e-14, atol=1e-9)
        # G = [P; -P] on the limited dofs: the same set as the box
        rows = len(ref.h) // 2
        dofs = np.argmax(ref.G[:rows], axis=1)
        np.testing.assert_array_equal(ref.G[:rows], np.eye(model.nv)[dofs])
        np.testing.assert_array_equal(ref.G[rows:], -np.eye(model.nv)[dofs])
        np.testing.assert_allclose(problem.upper[dofs], ref.h[:rows], rtol=0, atol=1e-15)
        np.testing.assert_allclose(problem.lower[dofs], -ref.h[rows:], rtol=0, atol=1e-15)
        free = np.setdiff1d(np.arange(model.nv), dofs)
        assert np.all(np.isinf(problem.upper[free])) and np.all(np.isinf(problem.lower[free]))
        # and the same answer as mink's own solve
        dq = solve_ik(problem)
        v_mink = mink.solve_ik(
            ik.configuration, ik.tasks, ik.dt, "daqp", damping=ik.config.ik.damping, limits=[limit]
        )
        assert dq is not None and np.abs(v_mink).max() > 0.1  # the tasks do move the robot
        # round-off of a QP with entries up to ~1e6 (cost 1000 squared): 1e-8
        # rad/s, relative to the velocity when it exceeds 1 rad/s
        scale = max(1.0, float(np.abs(v_mink).max()))
        np.testing.assert_allclose(dq / ik.dt, v_mink, rtol=0.0, atol=1e-8 * scale)
        n_active += int(np.sum(np.isclose(dq, problem.upper, rtol=0, atol=1e-12)))
        n_active += int(np.sum(np.isclose(dq, problem.lower, rtol=0, atol=1e-12)))
    assert n_active >= 5  # the bounds are exercised, not only the tasks


def test_another_solver_gives_the_same_command(model):
    """daqp (simple bounds) and quadprog (through qpsolvers) agree on the joint command."""
    fast = WholeBodyIK(model, HRP4, ControllerConfig(), 0.005, ["r_palm"])
    config = ControllerConfig.model_validate({"ik": {"solver": "quadprog"}})
    ref = WholeBodyIK(model, HRP4, config, 0.005, ["r_palm"])
    qidx = _limits(model)[0]
    rng = np.random.default_rng(11)
    for _ in range(5):
        args = _random_case(fast, rng)
        ref.load(fast.data.qpos.copy())
        ref.posture_task.set_target(fast.posture_task.target_q)
        q0 = fast.data.qpos[qidx].copy()
        fast.reset(q0)
        ref.reset(q0)
        a, b = fast.step(q0, *args), ref.step(q0, *args)
        assert a.ok and b.ok
        assert np.abs(a.q_target - q0).max() > 1e-4  # the command moves
        np.testing.assert_allclose(a.q_target, b.q_target, rtol=0.0, atol=1e-9)


def test_the_command_stays_within_its_bounds(model):
    """|dq| <= max_joint_speed dt, |q_cmd - q| <= max_deflection, q_cmd in the joint range.

    (Each checked where the command started inside the bounds that come after it.)
    """
    ik = WholeBodyIK(model, HRP4, ControllerConfig(), 0.005, ["r_palm"])
    qidx, lo, hi = _limits(model)
    settings = ik.config.ik
    rng = np.random.default_rng(22)
    clamped = 0
    for _ in range(20):
        args = _random_case(ik, rng)
        q_meas = ik.data.qpos[qidx] + rng.normal(0.0, 0.1, len(lo))
        q0 = q_meas + rng.normal(0.0, 0.2, len(lo))  # some beyond the deflection
        q0[:3] = hi[:3] + 0.01  # some beyond the joint range
        ik.reset(q0)
        res = ik.step(q_meas, *args)
        assert res.ok and np.all(np.isfinite(res.q_target))
        q = res.q_target
        assert np.all(q <= hi) and np.all(q >= lo)
        inside = (q0 > lo) & (q0 < hi) & (np.abs(q0 - q_meas) < settings.max_deflection)
        step = settings.max_joint_speed * ik.dt
        assert np.all(np.abs(q - q0)[inside] <= step + 1e-12)
        # the range wins over the deflection where the two disagree
        defl = settings.max_deflection
        in_range = (q_meas - defl >= lo) & (q_meas + defl <= hi)
        assert np.all(np.abs(q - q_meas)[in_range] <= defl + 1e-12)
        clamped += int(np.sum(np.isclose(np.abs(q - q_meas), settings.max_deflection, atol=1e-12)))
    assert clamped > 0  # the deflection bound was active


def test_a_standing_robot_on_target_is_held_still(model):
    ik = WholeBodyIK(model, HRP4, ControllerConfig(), 0.005, ["r_palm"])
    ik.load(mjcf.standing_qpos(model, HRP4))
    q0 = mjcf.standing_targets(model, HRP4)
    ik.reset(q0)
    feet = {s: FrameCommand.hold(*ik.frame_pose(ik.feet[s])) for s in ik.feet}
    palm = {"r_palm": FrameCommand.hold(*ik.frame_pose(ik.palm))}
    torso = ik.frame_pose(ik.torso)[1]
    res = ik.step(q0, ik.com(), np.zeros(3), feet, np.eye(3), palm, torso)
    assert res.ok
    np.testing.assert_allclose(res.q_target, q0, atol=1e-6)  # every task met already


def test_the_com_target_velocity_is_fed_forward(model):
    """On target, a CoM reference moving at v moves the IK's CoM by about v dt in one tick."""
    ik = WholeBodyIK(model, HRP4, ControllerConfig(), 0.005, ["r_palm"])
    qpos = mjcf.standing_qpos(model, HRP4)
    ik.load(qpos)
    feet = {s: FrameCommand.hold(*ik.frame_pose(ik.feet[s])) for s in ik.feet}
    palm = {"r_palm": FrameCommand.hold(*ik.frame_pose(ik.palm))}
    torso = ik.frame_pose(ik.torso)[1]
    com0, v = ik.com(), np.array([0.04, -0.02, 0.0])
    dq = solve_ik(ik.build(com0, v, feet, np.eye(3), palm, torso))
    assert dq is not None
    ik.configuration.integrate_inplace(dq, 1.0)
    # the CoM task yields a little to the soles, waist and posture: within 5 %
    np.testing.assert_allclose(ik.com() - com0, v * ik.dt, rtol=0.0, atol=0.05 * 0.04 * ik.dt)
