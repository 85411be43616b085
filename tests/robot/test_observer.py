"""Observers against ground truth: on the MuJoCo plant, and on an exact synthetic walk."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from balance_sim.exceptions import AssumptionError, InputError
from balance_sim.robot import names
from balance_sim.robot.observer import (
    GroundTruthObserver,
    KinematicInertialObserver,
    make_observer,
)
from balance_sim.robot.pinocchio_model import RobotModel
from balance_sim.robot.pose import (
    Pose,
    matrix_to_quat_wxyz,
    quat_wxyz_to_matrix,
    rot_z,
    rotation_angle,
)
from balance_sim.sim.measurements import ImuReading, Measurements, Wrench
from balance_sim.sim.plant import Plant

#: Control period of the test loop: 2 physics steps of 2 ms (250 Hz).
SUBSTEPS = 2
SITES = (names.R_SOLE, names.L_SOLE, names.R_PALM, names.L_PALM)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def run_against_truth(robot, duration, push=None):
    """Run the plant holding half-sitting; return the worst observer errors.

    Args:
        push: (t_start, t_end, force, body, point_site) or None.

    Returns:
        dict of maxima over the run and the last states.
    """
    plant = Plant()
    obs = KinematicInertialObserver(robot)
    gto = GroundTruthObserver(robot, plant.ground_truth)
    obs.reset(plant.read())
    worst = dict.fromkeys(("pos", "ori_deg", "com", "com_vel", "frames", "gt_com", "moved"), 0.0)
    com0 = None  # CoM when the push starts
    n = round(duration / (SUBSTEPS * plant.timestep))
    pushed = False
    coms, vel_est, vel_gt = [], [], []
    for k in range(n):
        t = k * SUBSTEPS * plant.timestep
        if push is not None:
            t0, t1, force, body, site = push
            if t0 <= t < t1:
                point = plant.ground_truth().sites[site] if site else None
                plant.push(np.asarray(force, dtype=float), body=body, point=point)
                com0 = plant.ground_truth().com if com0 is None else com0
                pushed = True
            else:
                plant.clear_pushes()
        assert plant.step(SUBSTEPS) == "ok", plant.fault
        meas = plant.read()
        est = obs.update(meas)
        gt = plant.ground_truth()
        ref = gto.update(meas)
        assert est.is_valid()
        coms.append(gt.com)
        vel_est.append(est.com_velocity)
        vel_gt.append(ref.com_velocity)
        worst["pos"] = max(worst["pos"], np.linalg.norm(est.base_position - gt.base_position))
        ang = rotation_angle(est.base_rotation, quat_wxyz_to_matrix(gt.base_quat))
        worst["ori_deg"] = max(worst["ori_deg"], math.degrees(ang))
        worst["com"] = max(worst["com"], np.linalg.norm(est.com - gt.com))
        worst["gt_com"] = max(worst["gt_com"], np.linalg.norm(ref.com - gt.com))
        if com0 is not None:
            worst["moved"] = max(worst["moved"], np.linalg.norm(gt.com - com0))
        if t > 0.1:  # after the first landing transient of the keyframe
            worst["com_vel"] = max(
                worst["com_vel"], np.linalg.norm(est.com_velocity - ref.com_velocity)
            )
        for s in SITES:
            worst["frames"] = max(
                worst["frames"], np.linalg.norm(est.frames[s].position - gt.sites[s])
            )
    assert push is None or pushed
    # CoM velocities against a central difference of the true CoM (after 0.1 s).
    dt = SUBSTEPS * plant.timestep
    fd = (np.array(coms[2:]) - np.array(coms[:-2])) / (2 * dt)
    skip = round(0.1 / dt)
    for name, vel in (("com_vel_fd_est", vel_est), ("com_vel_fd_gt", vel_gt)):
        worst[name] = float(np.linalg.norm(fd - np.array(vel[1:-1]), axis=1)[skip:].max())
    return worst, est, gt


def check_errors(worst):
    # Issue 4 tolerances: base position 5 mm, orientation 0.5 deg, CoM 5 mm.
    assert worst["pos"] < 5e-3
    assert worst["ori_deg"] < 0.5
    assert worst["com"] < 5e-3
    assert worst["frames"] < 5e-3
    # CoM velocity from the gyro and the kinematics: within 2 cm/s of the truth.
    assert worst["com_vel"] < 0.02
    # Both observers' CoM velocities match a finite difference of MuJoCo's CoM
    # (the difference over 8 ms itself errs by about 1 mm/s during a push).
    assert worst["com_vel_fd_est"] < 5e-3
    assert worst["com_vel_fd_gt"] < 5e-3
    # The ground-truth observer reproduces MuJoCo's CoM to rounding error.
    assert worst["gt_com"] < 1e-9


def test_standing_two_seconds(robot):
    worst, est, _ = run_against_truth(robot, 2.0)
    check_errors(worst)
    assert est.stance == (names.L_SOLE, names.R_SOLE)
    # Each sole carries about half the weight.
    weight = robot.mass * 9.81
    for f in est.sole_forces.values():
        assert f == pytest.approx(weight / 2, rel=0.1)


def test_push_at_the_waist(robot):
    """A 40 N forward push on the waist for 1 s moves the CoM; the estimate follows."""
    worst, _, _ = run_against_truth(robot, 2.0, (0.5, 1.5, (40.0, 0.0, 0.0), "body", None))
    check_errors(worst)
    # The push did move the robot, by more than the observer's error.
    assert worst["moved"] > 1e-3
    assert worst["com"] < 0.2 * worst["moved"]


def test_force_on_the_palm(robot):
    """A 30 N backward force at the right palm (a wall's reaction) for 1.5 s."""
    push = (0.3, 1.8, (-30.0, 0.0, 0.0), "R_PALM_LINK", names.R_PALM)
    worst, _, _ = run_against_truth(robot, 2.0, push)
    check_errors(worst)
    assert worst["moved"] > 1e-3
    assert worst["com"] < 0.2 * worst["moved"]


# ---------------------------------------------------------------- synthetic walk
class SyntheticWalk:
    """Exact measurements of a robot whose stance sole never moves.

    Phase 1 (0 <= t < 1): left sole fixed, joints swing (the right foot in the
    air). Phase 2 (1 <= t < 1.2): joints still, load moves from left to right.
    Phase 3 (1.2 <= t < 2): right sole fixed where it landed, joints swing.
    The IMU reports the true tilt but a yaw that drifts by 0.2 rad/s.
    """

    def __init__(self):
        self.model = mujoco.MjModel.from_xml_path(str(names.ROBOT_XML))
        self.data = mujoco.MjData(self.model)
        key = self.model.key(names.HALF_SITTING_KEY).id
        self.q0 = self.model.key_qpos[key][7:].copy()
        self.amp = np.zeros(len(names.JOINTS))
        for j, a in (("R_HIP_P", 0.3), ("R_KNEE_P", 0.4), ("L_HIP_Y", 0.2), ("L_KNEE_P", 0.1)):
            self.amp[names.JOINTS.index(j)] = a
        self.amp[names.JOINTS.index("CHEST_Y")] = 0.2
        self.amp[names.JOINTS.index("R_SHOULDER_P")] = 0.5
        self.left0 = Pose(np.array([0.1, 0.1, 0.0]), rot_z(0.3))
        self.right_landing: Pose | None = None

    def joints(self, t):
        tt = min(t, 1.0) + max(t - 1.2, 0.0)  # still during double support
        return self.q0 + self.amp * np.sin(2.0 * tt) * np.array(
            [1.0 if i % 2 else -1.0 for i in range(len(names.JOINTS))]
        )

    def _site_in_base(self, joints, site):
        d = self.data
        d.qpos[:3] = 0.0
        d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[7:] = joints
        mujoco.mj_kinematics(self.model, d)
        i = self.model.site(site).id
        return Pose(d.site_xpos[i].copy(), d.site_xmat[i].reshape(3, 3).copy())

    def base(self, t):
        j = self.joints(t)
        if t < 1.2:
            return self.left0 @ self._site_in_base(j, names.L_SOLE).inverse()
        if self.right_landing is None:
            b = self.base(1.0)
            self.right_landing = b @ self._site_in_base(self.joints(1.0), names.R_SOLE)
        return self.right_landing @ self._site_in_base(j, names.R_SOLE).inverse()

    def truth(self, t):
        """Return (base pose, CoM, site poses) from MuJoCo."""
        b = self.base(t)
        d = self.data
        d.qpos[:3] = b.position
        d.qpos[3:7] = matrix_to_quat_wxyz(b.rotation)
        d.qpos[7:] = self.joints(t)
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        sites = {
            s: Pose(d.site_xpos[i].copy(), d.site_xmat[i].reshape(3, 3).copy())
            for s in SITES
            for i in [self.model.site(s).id]
        }
        return b, d.subtree_com[1].copy(), sites

    def forces(self, t):
        if t < 1.0:
            return 383.0, 0.0
        if t < 1.2:
            s = (t - 1.0) / 0.2
            return 383.0 * (1 - s), 383.0 * s
        return 0.0, 383.0

    def measurements(self, t, h=1e-6):
        b = self.base(t)
        # Gyro: body angular velocity from a central difference of the true rotation.
        r_m, r_p = self.base(t - h).rotation, self.base(t + h).rotation
        w_skew = b.rotation.T @ (r_p - r_m) / (2 * h)
        gyro = np.array([w_skew[2, 1], w_skew[0, 2], w_skew[1, 0]])
        imu_rot = rot_z(0.2 * t) @ b.rotation  # a drifting yaw
        qdot = (self.joints(t + h) - self.joints(t - h)) / (2 * h)
        f_left, f_right = self.forces(t)

        def sole(f):
            return Wrench(np.array([0.0, 0.0, f]), np.zeros(3))

        local = {names.LEFT_FOOT_SENSOR: sole(f_left), names.RIGHT_FOOT_SENSOR: sole(f_right)}
        return Measurements(
            t=t,
            q=self.joints(t),
            qdot=qdot,
            imu=ImuReading(matrix_to_quat_wxyz(imu_rot), gyro, np.array([0.0, 0.0, 9.81])),
            wrenches=dict(local),
            wrenches_local=local,
        )


def test_synthetic_walk_is_exact_and_reanchors(robot):
    walk = SyntheticWalk()
    obs = KinematicInertialObserver(robot, origin=walk.left0.position)
    state = obs.reset(walk.measurements(0.0))
    assert state.stance == (names.L_SOLE,)
    dt = 0.005
    for k in range(1, 400):
        t = k * dt
        state = obs.update(walk.measurements(t))
        b, com, sites = walk.truth(t)
        np.testing.assert_allclose(state.base_position, b.position, rtol=0, atol=1e-9)
        assert rotation_angle(state.base_rotation, b.rotation) < 1e-9
        np.testing.assert_allclose(state.com, com, rtol=0, atol=1e-9)
        for s in SITES:
            np.testing.assert_allclose(state.frames[s].position, sites[s].position, atol=1e-9)
        if k % 10 == 0 and abs(t - 1.0) > 0.01 and abs(t - 1.2) > 0.01:
            # Velocities against central differences of the truth (h = 1e-5 s).
            h = 1e-5
            (b_m, c_m, _), (b_p, c_p, _) = walk.truth(t - h), walk.truth(t + h)
            v_fd = (b_p.position - b_m.position) / (2 * h)
            np.testing.assert_allclose(state.base_linear_velocity, v_fd, rtol=0, atol=1e-6)
            np.testing.assert_allclose(state.com_velocity, (c_p - c_m) / (2 * h), atol=1e-6)
    assert state.stance == (names.R_SOLE,)
    assert set(obs.anchors) == {names.R_SOLE}
    assert walk.right_landing is not None
    # The right sole was anchored where it landed.
    np.testing.assert_allclose(
        obs.anchors[names.R_SOLE].position, walk.right_landing.position, atol=1e-9
    )


def test_sole_tilting_about_its_toe_is_tracked_through_the_cop(robot):
    """The left sole rotates about its toe edge (heel up 3 deg), the right foot in the air.

    The CoP (from the sensor's torque) sits on the toe edge, which does not
    move; the estimate stays exact although the sole centre rises by 6 mm.
    """
    walk = SyntheticWalk()
    joints = walk.q0.copy()
    left_in_base = walk._site_in_base(joints, names.L_SOLE)
    toe = np.array([0.12, 0.0, 0.0])  # the sole's front edge, sole frame

    def left(t):
        theta = 0.1 * t  # rad, heel up
        c, s = math.cos(theta), math.sin(theta)
        tilt = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        about_toe = Pose(toe - tilt @ toe, tilt)
        return walk.left0 @ about_toe

    def base(t):
        return left(t) @ left_in_base.inverse()

    def measurements(t, h=1e-6):
        rot = base(t).rotation
        w_skew = rot.T @ (base(t + h).rotation - base(t - h).rotation) / (2 * h)
        gyro = np.array([w_skew[2, 1], w_skew[0, 2], w_skew[1, 0]])
        fz = 383.0
        loaded = Wrench(np.array([0.0, 0.0, fz]), np.cross(toe, [0.0, 0.0, fz]))
        air = Wrench(np.zeros(3), np.zeros(3))
        local = {names.LEFT_FOOT_SENSOR: loaded, names.RIGHT_FOOT_SENSOR: air}
        imu = ImuReading(matrix_to_quat_wxyz(rot_z(0.1 * t) @ rot), gyro, np.zeros(3))
        return Measurements(t, joints, np.zeros(len(joints)), imu, dict(local), local)

    obs = KinematicInertialObserver(robot, origin=walk.left0.position)
    obs.reset(measurements(0.0))
    for k in range(1, 101):
        t = k * 0.005
        state = obs.update(measurements(t))
        b = base(t)
        np.testing.assert_allclose(state.base_position, b.position, rtol=0, atol=1e-9)
        assert rotation_angle(state.base_rotation, b.rotation) < 1e-9
        np.testing.assert_allclose(
            state.frames[names.L_SOLE].position, left(t).position, rtol=0, atol=1e-9
        )
        h = 1e-5
        v_fd = (base(t + h).position - base(t - h).position) / (2 * h)
        np.testing.assert_allclose(state.base_linear_velocity, v_fd, rtol=0, atol=1e-6)
    # The sole centre did move: anchoring it (not the CoP) would be off by this much.
    assert np.linalg.norm(left(0.5).position - walk.left0.position) > 5e-3


def test_reset_needs_a_loaded_sole(robot):
    walk = SyntheticWalk()
    meas = walk.measurements(0.0)
    meas.wrenches_local[names.LEFT_FOOT_SENSOR] = Wrench(np.array([0.0, 0.0, 5.0]), np.zeros(3))
    with pytest.raises(AssumptionError, match="no sole's normal force exceeds"):
        KinematicInertialObserver(robot).reset(meas)


def test_make_observer_kinds(robot):
    assert isinstance(make_observer("kinematic-inertial", robot), KinematicInertialObserver)
    plant = Plant()
    gto = make_observer("ground-truth", robot, ground_truth=plant.ground_truth)
    assert isinstance(gto, GroundTruthObserver)
    state = gto.reset(plant.read())
    np.testing.assert_allclose(state.com, plant.ground_truth().com, atol=1e-12)
    with pytest.raises(InputError, match="allowed values: kinematic-inertial, ground-truth"):
        make_observer("kalman", robot)
    with pytest.raises(InputError, match="needs the plant's ground truth"):
        make_observer("ground-truth", robot)


def test_state_qpos_round_trip(robot):
    plant = Plant()
    state = KinematicInertialObserver(robot).reset(plant.read())
    qpos = state.qpos()
    assert qpos.shape == (7 + len(names.JOINTS),)
    np.testing.assert_allclose(quat_wxyz_to_matrix(qpos[3:7]), state.base_rotation, atol=1e-12)
    np.testing.assert_array_equal(qpos[7:], state.q)
    qvel = state.qvel()
    np.testing.assert_allclose(
        state.base_rotation @ qvel[3:6], state.base_angular_velocity, atol=1e-12
    )
