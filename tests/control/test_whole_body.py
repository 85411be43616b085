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


def _random_case(ik, rng, near_pi=False):
    """A random configuration (some joints next to a limit) and random commands."""
    model = ik.model
    qpos = description.half_sitting_qpos(model)
    qpos[:3] = rng.normal(0.0, 0.3, 3)
    qpos[3:7] = Rotation.from_rotvec(rng.normal(0.0, 0.3, 3)).as_quat(scalar_first=True)
    lo, hi = ik._lo, ik._hi
    q = rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
    # a few joints 1e-4 rad from a limit: the tasks push them onto their bound
    for j in rng.choice(len(q), 6, replace=False):
        q[j] = hi[j] - 1e-4 if rng.random() < 0.5 else lo[j] + 1e-4
    qpos[ik._qpos_idx] = q
    ik.load(qpos)
    posture = description.half_sitting_qpos(model)
    posture[ik._qpos_idx] += rng.normal(0.0, 0.1, len(q))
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
    palm = command(ik.palm, 0.3)
    # the waist and torso rotations: world targets near their current ones
    rot = {}
    for name, task in (("waist", ik.waist), ("torso", ik.torso)):
        rv = rng.normal(0.0, 0.05, 3)
        if near_pi:
            rv = rv / np.linalg.norm(rv) * (np.pi - 2e-4)
        rot[name] = ik.frame_pose(task)[1] @ Rotation.from_rotvec(rv).as_matrix()
    com_target = ik.com() + rng.normal(0.0, 0.01, 3)
    com_velocity = rng.normal(0.0, 0.05, 3)
    return (com_target, com_velocity, feet, rot["waist"], palm, rot["torso"])


ZERO_WEIGHTS = {
    "waist": {"torso_weight": 0.0},
    "hand": {"orientation_weight": 0.0},
}


@pytest.mark.parametrize(("near_pi", "overrides"), [(False, {}), (True, {}), (False, ZERO_WEIGHTS)])
def test_the_direct_daqp_qp_gives_minks_answer(model, near_pi, overrides):
    """The directly assembled QP (simple bounds, world axes) solves mink's own IK problem.

    Random configurations and commands (fed axes, feed-forward), rotations
    near pi (the rotation log's other branch), and zero-cost axis groups
    (no rows in the direct QP).
    """
    ik = WholeBodyIK(model, ControllerConfig.model_validate(overrides), 0.005)
    rng = np.random.default_rng(7 if near_pi else 3 + len(overrides))
    n_active = 0
    for _ in range(15 if near_pi else 40):
        args = _random_case(ik, rng, near_pi)
        ik._set_task_commands(*args)
        v_mink = mink.solve_ik(
            ik.configuration,
            ik.tasks,
            ik.dt,
            "daqp",
            damping=ik.config.ik.damping,
            limits=ik.limits,
        )
        v = ik._velocity_daqp(*args)
        assert v is not None
        assert np.abs(v_mink).max() > 0.1  # the tasks do move the robot
        # round-off of a QP with entries up to ~1e6 (cost 1000 squared): 1e-8
        # rad/s, relative to the velocity when it exceeds 1 rad/s (the near-pi
        # commands ask for tens of rad/s)
        scale = max(1.0, float(np.abs(v_mink).max()))
        np.testing.assert_allclose(v, v_mink, rtol=0.0, atol=1e-8 * scale)
        # count the joint-limit bounds the solution sits on
        q = ik.data.qpos[ik._qpos_idx]
        dq = v[ik._dof_idx] * ik.dt
        gain = ik.limits[0].gain
        n_active += int(np.sum(np.isclose(dq, gain * (ik._hi - q), rtol=0, atol=1e-12)))
        n_active += int(np.sum(np.isclose(dq, gain * (ik._lo - q), rtol=0, atol=1e-12)))
    assert n_active >= 5  # the bounds are exercised, not only the tasks


def test_step_with_daqp_gives_the_command_of_step_through_mink(model):
    """step's fast path and its mink path (another solver) agree on the joint command."""
    fast = WholeBodyIK(model, ControllerConfig(), 0.005)
    config = ControllerConfig.model_validate({"ik": {"solver": "quadprog"}})
    ref = WholeBodyIK(model, config, 0.005)
    rng = np.random.default_rng(11)
    for _ in range(5):
        args = _random_case(fast, rng)
        ref.load(fast.data.qpos.copy())
        ref.posture_task.set_target(fast.posture_task.target_q)
        q0 = fast.data.qpos[fast._qpos_idx].copy()
        fast.reset(q0)
        ref.reset(q0)
        a = fast.step(q0, *args)
        b = ref.step(q0, *args)
        assert a.ok and b.ok
        assert np.abs(a.q_target - q0).max() > 1e-4  # the command moves
        # quadprog's and daqp's own tolerances
        np.testing.assert_allclose(a.q_target, b.q_target, rtol=0.0, atol=1e-9)


def test_load_gives_minks_kinematics(model):
    """load runs what mink's Configuration.update runs: the same frames, CoM and Jacobians."""
    ik = WholeBodyIK(model, ControllerConfig(), 0.005)
    qpos = description.half_sitting_qpos(model)
    qpos[7:] += np.random.default_rng(5).normal(0.0, 0.05, model.nq - 7)
    ik.load(qpos)
    conf = mink.Configuration(model)
    conf.update(qpos)
    for field in ("xpos", "xmat", "site_xpos", "site_xmat", "subtree_com", "cdof"):
        np.testing.assert_array_equal(getattr(ik.data, field), getattr(conf.data, field))


def test_bounds_written_in_place_equal_the_indexed_writes(model):
    """The limited dofs' bounds as views of daqp's bounds: the same QP as the indexed path."""
    fast = WholeBodyIK(model, ControllerConfig(), 0.005)
    plain = WholeBodyIK(model, ControllerConfig(), 0.005)
    assert fast._bu_lim is not None and fast._bl_lim is not None  # HRP-4: one run of dofs
    plain._bu_lim = plain._bl_lim = None  # the general path (index arrays)
    rng = np.random.default_rng(2)
    for _ in range(10):
        args = _random_case(fast, rng)
        plain.load(fast.data.qpos.copy())
        plain.posture_task.set_target(fast.posture_task.target_q)
        v_fast, v_plain = fast._velocity_daqp(*args), plain._velocity_daqp(*args)
        assert v_fast is not None and v_plain is not None
        np.testing.assert_array_equal(fast._bu, plain._bu)
        np.testing.assert_array_equal(fast._bl, plain._bl)
        np.testing.assert_array_equal(v_fast, v_plain)
        # the CoM task's target: the feed-forward shift of numpy's arithmetic, bit for bit
        com_target, com_velocity = args[0], args[1]
        expected = com_target + com_velocity * (fast.dt / fast.com_task.gain)
        np.testing.assert_array_equal(fast.com_task.target_com, expected)
        assert np.all(fast._bu[:6] == 1e30) and np.all(fast._bl[:6] == -1e30)  # the free base


@pytest.mark.parametrize("near_pi", [False, True])
def test_compiled_ik_is_the_python_ik_bit_for_bit(model, near_pi):
    """The numba kernels (task errors, command bounds) give the Python path's floats.

    Random configurations and commands (fed axes, feed-forward); near pi the
    kernel hands the errors back to the Python path. The deflection and the
    joint-range bounds are made active.
    """
    from balance_sim.control import ik_kernel

    if ik_kernel.load() is None:
        pytest.skip("numba is not installed: only the Python path exists")
    fast = WholeBodyIK(model, ControllerConfig(), 0.005)
    plain = WholeBodyIK(model, ControllerConfig(), 0.005, compiled=False)
    assert fast._kernels is not None and plain._kernels is None
    rng = np.random.default_rng(21 if near_pi else 22)
    clamped = 0
    for _ in range(8 if near_pi else 25):
        args = _random_case(fast, rng, near_pi)
        plain.load(fast.data.qpos.copy())
        plain.posture_task.set_target(fast.posture_task.target_q)
        np.testing.assert_array_equal(fast._velocity_daqp(*args), plain._velocity_daqp(*args))
        np.testing.assert_array_equal(fast._e, plain._e)
        for name in ("_w", "_h", "_c", "_bu", "_bl"):  # the assembled QP
            np.testing.assert_array_equal(getattr(fast, name), getattr(plain, name), name)
        np.testing.assert_array_equal(fast.com_task.target_com, plain.com_task.target_com)
        q_meas = fast.data.qpos[fast._qpos_idx] + rng.normal(0.0, 0.1, len(fast._lo))
        q0 = q_meas + rng.normal(0.0, 0.2, len(fast._lo))  # some beyond the deflection
        q0[:3] = fast._hi[:3] + 0.01  # some beyond the joint range
        fast.reset(q0)
        plain.reset(q0)
        a, b = fast.step(q_meas, *args), plain.step(q_meas, *args)
        assert a.ok and b.ok
        np.testing.assert_array_equal(a.q_target, b.q_target)
        np.testing.assert_array_equal(fast.q_cmd, plain.q_cmd)
        assert np.all(a.q_target <= fast._hi) and np.all(a.q_target >= fast._lo)
        defl = fast.config.ik.max_deflection
        clamped += int(np.sum(np.isclose(np.abs(a.q_target - q_meas), defl, rtol=0, atol=1e-12)))
    assert clamped > 0  # the deflection bound was active


def test_compiled_bounds_refuse_a_non_finite_step():
    from balance_sim.control import ik_kernel

    kernels = ik_kernel.load()
    if kernels is None:
        pytest.skip("numba is not installed")
    bound = kernels[1]
    q = np.full(2, 7.0)
    ok = bound(np.array([0.0, 0.1, np.nan]), 1, 0.005, 0.015, np.zeros(2), np.zeros(2), 0.15,
               np.full(2, -1.0), np.full(2, 1.0), q)  # fmt: skip
    assert not ok and np.all(q == 7.0)  # nothing written
    # NaN encoders propagate as numpy's maximum/minimum do
    ok = bound(np.array([0.0, 0.001, 0.002]), 1, 0.005, 0.015, np.zeros(2),
               np.array([np.nan, 0.0]), 0.15, np.full(2, -1.0), np.full(2, 1.0), q)  # fmt: skip
    assert ok
    ref = np.minimum(np.maximum(np.array([0.001, 0.002]) / 0.005 * 0.005, -0.015), 0.015)
    enc = np.array([np.nan, 0.0])
    ref = np.minimum(np.maximum(ref, enc - 0.15), enc + 0.15)
    ref = np.minimum(np.maximum(ref, -1.0), 1.0)
    np.testing.assert_array_equal(q, ref)
