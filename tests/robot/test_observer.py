"""Observers against ground truth: on the MuJoCo plant, and on an exact synthetic walk."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import AssumptionError, InputError
from balance_sim.robot.measurements import ImuReading, Measurements
from balance_sim.robot.observer import (
    GroundTruthObserver,
    KinematicInertialObserver,
    make_observer,
)
from balance_sim.robot.pinocchio_model import RobotModel
from balance_sim.robot.pose import Pose, rot_z, yaw_of
from balance_sim.robot.robots import hrp4
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.sim.plant import Plant

#: Control period of the test loop: 2 physics steps of 2 ms (250 Hz).
SUBSTEPS = 2
SITES = ("r_sole", "l_sole", "r_palm", "l_palm")


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.of(HRP4)


def quat_wxyz_to_matrix(quat):
    return Rotation.from_quat(np.asarray(quat, dtype=float), scalar_first=True).as_matrix()


def matrix_to_quat_wxyz(rot):
    return Rotation.from_matrix(rot).as_quat(scalar_first=True, canonical=True)


def rotation_angle(rot_a, rot_b):
    """The angle, rad, of the rotation from one orientation to the other."""
    return Rotation.from_matrix(rot_a.T @ rot_b).magnitude()


def run_against_truth(robot, duration, push=None):
    """Run the plant holding half-sitting; return the worst observer errors.

    Args:
        push: (t_start, t_end, force, body, point_site) or None.

    Returns:
        dict of maxima over the run and the last states.
    """
    plant = Plant(HRP4)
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
    assert est.stance == ("l_sole", "r_sole")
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
    push = (0.3, 1.8, (-30.0, 0.0, 0.0), "R_PALM_LINK", "r_palm")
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
        self.model = mujoco.MjModel.from_xml_path(str(hrp4.ROBOT_XML))
        self.data = mujoco.MjData(self.model)
        key = self.model.key(HRP4.standing_key).id
        self.q0 = self.model.key_qpos[key][7:].copy()
        self.amp = np.zeros(len(HRP4.joints))
        for j, a in (("R_HIP_P", 0.3), ("R_KNEE_P", 0.4), ("L_HIP_Y", 0.2), ("L_KNEE_P", 0.1)):
            self.amp[HRP4.joints.index(j)] = a
        self.amp[HRP4.joints.index("CHEST_Y")] = 0.2
        self.amp[HRP4.joints.index("R_SHOULDER_P")] = 0.5
        self.left0 = Pose(np.array([0.1, 0.1, 0.0]), rot_z(0.3))
        self.right_landing: Pose | None = None

    def joints(self, t):
        tt = min(t, 1.0) + max(t - 1.2, 0.0)  # still during double support
        return self.q0 + self.amp * np.sin(2.0 * tt) * np.array(
            [1.0 if i % 2 else -1.0 for i in range(len(HRP4.joints))]
        )

    def site_in_base(self, joints, site):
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
            return self.left0 @ self.site_in_base(j, "l_sole").inverse()
        if self.right_landing is None:
            b = self.base(1.0)
            self.right_landing = b @ self.site_in_base(self.joints(1.0), "r_sole")
        return self.right_landing @ self.site_in_base(j, "r_sole").inverse()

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

        local = {"l_sole": sole(f_left), "r_sole": sole(f_right)}
        return Measurements(
            t=t,
            q=self.joints(t),
            qdot=qdot,
            imu=ImuReading(matrix_to_quat_wxyz(imu_rot), gyro, np.array([0.0, 0.0, 9.81])),
            wrenches=local,
        )


def test_synthetic_walk_is_exact_and_reanchors(robot):
    walk = SyntheticWalk()
    obs = KinematicInertialObserver(robot, origin=walk.left0.position)
    state = obs.reset(walk.measurements(0.0))
    assert state.stance == ("l_sole",)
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
    assert state.stance == ("r_sole",)
    assert set(obs.anchors) == {"r_sole"}
    assert walk.right_landing is not None
    # The right sole was anchored where it landed.
    np.testing.assert_allclose(
        obs.anchors["r_sole"].position, walk.right_landing.position, atol=1e-9
    )


def test_sole_tilting_about_its_toe_is_tracked_through_the_cop(robot):
    """The left sole rotates about its toe edge (heel up 3 deg), the right foot in the air.

    The CoP (from the sensor's torque) sits on the toe edge, which does not
    move; the estimate stays exact although the sole centre rises by 6 mm.
    """
    walk = SyntheticWalk()
    joints = walk.q0.copy()
    left_in_base = walk.site_in_base(joints, "l_sole")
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
        local = {"l_sole": loaded, "r_sole": air}
        imu = ImuReading(matrix_to_quat_wxyz(rot_z(0.1 * t) @ rot), gyro, np.zeros(3))
        return Measurements(t, joints, np.zeros(len(joints)), imu, local)

    obs = KinematicInertialObserver(robot, origin=walk.left0.position)
    obs.reset(measurements(0.0))
    for k in range(1, 101):
        t = k * 0.005
        state = obs.update(measurements(t))
        b = base(t)
        np.testing.assert_allclose(state.base_position, b.position, rtol=0, atol=1e-9)
        assert rotation_angle(state.base_rotation, b.rotation) < 1e-9
        np.testing.assert_allclose(
            state.frames["l_sole"].position, left(t).position, rtol=0, atol=1e-9
        )
        h = 1e-5
        v_fd = (base(t + h).position - base(t - h).position) / (2 * h)
        np.testing.assert_allclose(state.base_linear_velocity, v_fd, rtol=0, atol=1e-6)
    # The sole centre did move: anchoring it (not the CoP) would be off by this much.
    assert np.linalg.norm(left(0.5).position - walk.left0.position) > 5e-3


def test_reset_needs_a_loaded_sole(robot):
    walk = SyntheticWalk()
    meas = walk.measurements(0.0)
    meas.wrenches["l_sole"] = Wrench(np.array([0.0, 0.0, 5.0]), np.zeros(3))
    with pytest.raises(AssumptionError, match="no sole's normal force exceeds"):
        KinematicInertialObserver(robot).reset(meas)


def test_make_observer_kinds(robot):
    assert isinstance(make_observer("kinematic-inertial", robot), KinematicInertialObserver)
    plant = Plant(HRP4)
    gto = make_observer("ground-truth", robot, ground_truth=plant.ground_truth)
    assert isinstance(gto, GroundTruthObserver)
    state = gto.reset(plant.read())
    np.testing.assert_allclose(state.com, plant.ground_truth().com, atol=1e-12)
    with pytest.raises(InputError, match="allowed values: kinematic-inertial, ground-truth"):
        make_observer("kalman", robot)
    with pytest.raises(InputError, match="needs the plant's ground truth"):
        make_observer("ground-truth", robot)


def test_state_qpos_round_trip(robot):
    plant = Plant(HRP4)
    state = KinematicInertialObserver(robot).reset(plant.read())
    qpos = state.qpos()
    assert qpos.shape == (7 + len(HRP4.joints),)
    np.testing.assert_allclose(quat_wxyz_to_matrix(qpos[3:7]), state.base_rotation, atol=1e-12)
    np.testing.assert_array_equal(qpos[7:], state.q)
    qvel = state.qvel()
    np.testing.assert_allclose(
        state.base_rotation @ qvel[3:6], state.base_angular_velocity, atol=1e-12
    )


def test_is_finite_sees_a_nan_in_any_array_or_frame(robot):
    import dataclasses

    state = KinematicInertialObserver(robot).reset(Plant(HRP4).read())
    assert state.is_finite()
    for field in ("base_position", "base_quat", "base_rotation", "q", "qdot", "com_velocity"):
        bad = np.array(getattr(state, field), dtype=float)
        bad.flat[-1] = np.nan if field != "qdot" else np.inf
        assert not dataclasses.replace(state, **{field: bad}).is_finite(), field
    frames = dict(state.frames)
    p = frames["l_palm"]
    rot = np.array(p.rotation)
    rot[2, 1] = -np.inf
    frames["l_palm"] = type(p)(p.position, rot)
    assert not dataclasses.replace(state, frames=frames).is_finite()


# ------------------------------------------------------ against a numpy reference
class ReferenceObserver:
    """The kinematic-inertial observer's equations written plainly with numpy and Pose.

    The same estimate (see balance_sim.robot.kinematic_inertial's docstring),
    written independently of the observer's kernel, from the full pinocchio
    pass, to check it to rounding error.
    """

    def __init__(self, robot, threshold=20.0):
        self.robot = robot
        self.threshold = threshold
        kin0 = robot.base_frame_kinematics(np.zeros(len(HRP4.joints)), np.zeros(len(HRP4.joints)))
        self.imu_in_base = kin0.frames[HRP4.imu.site].rotation
        self.anchors = {}
        self.prev = None

    def soles(self, meas):
        out = {}
        for sole, sensor in (
            ("r_sole", "r_sole"),
            ("l_sole", "l_sole"),
        ):
            w = meas.wrenches.get(sensor)
            fz = 0.0 if w is None else float(w.force[2])
            cop = np.zeros(3)
            if w is not None and fz > 1.0:
                cop[:2] = -w.torque[1] / fz, w.torque[0] / fz
            out[sole] = (fz, cop)
        return out

    def weights(self, stance, soles):
        raw = {s: soles[s][0] - self.threshold for s in stance}
        assert all(w > 0.0 for w in raw.values())  # the stance soles are loaded
        total = sum(raw.values())
        return {s: w / total for s, w in raw.items()}

    def velocity(self, kin, rot, omega, weights, soles):
        v = np.zeros(3)
        for s, w in weights.items():
            arm = kin.frames[s].rotation @ soles[s][1]
            p_c = kin.frames[s].position + arm
            pdot_c = kin.frame_motions[s].linear + np.cross(kin.frame_motions[s].angular, arm)
            v -= w * (np.cross(omega, rot @ p_c) + rot @ pdot_c)
        return v

    def state(self, meas, position, rot, v, omega, kin, stance, soles):
        base = Pose(position, rot)
        com_rel = rot @ kin.com
        self.prev = dict(
            t=meas.t,
            base_position=position,
            base_quat=matrix_to_quat_wxyz(rot),
            base_rotation=rot,
            base_linear_velocity=v,
            base_angular_velocity=omega,
            q=np.array(meas.q),
            qdot=np.array(meas.qdot),
            com=position + com_rel,
            com_velocity=v + np.cross(omega, com_rel) + rot @ kin.com_velocity,
            frames={n: base @ kin.frames[n] for n in SITES},
            stance=tuple(sorted(stance)),
            sole_forces={s: f for s, (f, _) in soles.items()},
        )
        return self.prev

    def reset(self, meas):
        kin = self.robot.base_frame_kinematics(meas.q, meas.qdot)
        soles = self.soles(meas)
        stance = [s for s, (f, _) in soles.items() if f > self.threshold]
        rot = quat_wxyz_to_matrix(meas.imu.orientation) @ self.imu_in_base.T
        base = Pose(-np.mean([rot @ kin.frames[s].position for s in stance], axis=0), rot)
        self.anchors = {s: base @ kin.frames[s] for s in stance}
        omega = rot @ self.imu_in_base @ meas.imu.gyro
        v = self.velocity(kin, rot, omega, self.weights(stance, soles), soles)
        return self.state(meas, base.position, rot, v, omega, kin, stance, soles)

    def update(self, meas):
        kin = self.robot.base_frame_kinematics(meas.q, meas.qdot)
        soles = self.soles(meas)
        loaded = [s for s, (f, _) in soles.items() if f > self.threshold]
        self.anchors = {s: a for s, a in self.anchors.items() if s in loaded}
        anchored = [s for s in loaded if s in self.anchors]
        rot_imu = quat_wxyz_to_matrix(meas.imu.orientation) @ self.imu_in_base.T
        prev = self.prev
        weights = self.weights(anchored, soles) if anchored else {}
        if weights:
            turn = 0.0j
            for s, w in weights.items():
                delta = yaw_of(self.anchors[s].rotation) - yaw_of(rot_imu @ kin.frames[s].rotation)
                turn += w * complex(math.cos(delta), math.sin(delta))
            rot = rot_z(math.atan2(turn.imag, turn.real)) @ rot_imu
            position = sum(
                w * (self.anchors[s].apply(soles[s][1]) - rot @ kin.frames[s].apply(soles[s][1]))
                for s, w in weights.items()
            )
        else:
            dt = meas.t - prev["t"]
            yaw = yaw_of(prev["base_rotation"]) + prev["base_angular_velocity"][2] * dt
            rot = rot_z(yaw - yaw_of(rot_imu)) @ rot_imu  # the IMU's tilt, this yaw
            position = prev["base_position"] + prev["base_linear_velocity"] * dt
        for s in loaded:
            self.anchors.setdefault(s, Pose(position, rot) @ kin.frames[s])
        omega = rot @ self.imu_in_base @ meas.imu.gyro
        v = (
            self.velocity(kin, rot, omega, weights, soles)
            if weights
            else prev["base_linear_velocity"]
        )
        return self.state(meas, position, rot, v, omega, kin, loaded, soles)


def random_measurements(n, seed, dt=0.005):
    """A sequence of random but continuous measurements through every contact case.

    Joints, IMU and gyro are random smooth signals; the soles go through
    double support, single support on each foot, a flight phase (no anchor),
    a light touch (below the CoP's 1 N), a sensor that only gives its world
    wrench, and a missing sensor.
    """
    rng = np.random.default_rng(seed)
    nj = len(HRP4.joints)
    amp, freq, phase = rng.uniform(0, 0.4, nj), rng.uniform(0.5, 3.0, nj), rng.uniform(0, 6, nj)
    tilt_axis = rng.normal(size=3)
    out = []
    for k in range(n):
        t = k * dt
        q = amp * np.sin(freq * t + phase)
        qdot = amp * freq * np.cos(freq * t + phase)
        angle = 0.2 * math.sin(1.3 * t) + 0.1
        axis = tilt_axis / np.linalg.norm(tilt_axis)
        quat = np.array([math.cos(angle / 2), *(math.sin(angle / 2) * axis)])
        imu = ImuReading(quat, rng.normal(scale=0.3, size=3), np.array([0.0, 0.0, 9.81]))

        def wrench(fz):
            return Wrench(np.array([*rng.normal(size=2), fz]), rng.normal(scale=5.0, size=3))

        phase_k = (k // 10) % 8
        f_r, f_l = rng.uniform(50, 300, 2)
        if phase_k == 1:
            f_l = rng.uniform(-2, 15)  # left foot in the air
        elif phase_k == 2:
            f_r = rng.uniform(-2, 15)
        elif phase_k == 3:
            f_r, f_l = 0.5, 10.0  # flight: no sole loaded, light touches
        local = {"r_sole": wrench(f_r), "l_sole": wrench(f_l)}
        if phase_k == 5:
            del local["l_sole"]  # no sensor
        elif phase_k == 6:
            del local["r_sole"]  # no sensor
        elif phase_k == 7:
            f_r = 20.0 + 1e-9  # a load barely above the threshold: tiny weight
            local["r_sole"] = wrench(f_r)
            local["l_sole"] = wrench(20.0 + 1e-9)
        out.append(Measurements(t, q, qdot, imu, local))
    return out


STATE_ARRAYS = (
    "base_position",
    "base_quat",
    "base_rotation",
    "base_linear_velocity",
    "base_angular_velocity",
    "q",
    "qdot",
    "com",
    "com_velocity",
)


def assert_same_state(state, ref, tol=1e-12):
    assert state.t == ref["t"]
    for f in STATE_ARRAYS:
        got = getattr(state, f)
        assert got.shape == np.shape(ref[f]), f
        np.testing.assert_allclose(got, ref[f], rtol=0, atol=tol, err_msg=f)
    assert state.stance == ref["stance"]
    assert state.sole_forces == ref["sole_forces"]
    assert list(state.frames) == list(SITES)
    for n in SITES:
        np.testing.assert_allclose(state.frames[n].position, ref["frames"][n].position, atol=tol)
        np.testing.assert_allclose(state.frames[n].rotation, ref["frames"][n].rotation, atol=tol)
    assert state.is_valid()


@pytest.mark.parametrize("seed", range(3))
def test_kinematic_inertial_equals_the_numpy_reference(robot, seed):
    seq = random_measurements(400, seed)
    obs, ref = KinematicInertialObserver(robot), ReferenceObserver(robot)
    stances = set()
    for k, meas in enumerate(seq):
        if k in (0, 200):  # a second reset re-anchors mid-run
            state, expected = obs.reset(meas), ref.reset(meas)
        else:
            state, expected = obs.update(meas), ref.update(meas)
        assert_same_state(state, expected)
        assert set(obs.anchors) == set(ref.anchors)
        for s, pose in ref.anchors.items():
            np.testing.assert_allclose(obs.anchors[s].position, pose.position, atol=1e-12)
            np.testing.assert_allclose(obs.anchors[s].rotation, pose.rotation, atol=1e-12)
        stances.add(state.stance)
    # every contact case was met
    assert stances == {(), ("l_sole",), ("r_sole",), ("l_sole", "r_sole")}


def test_ground_truth_observer_equals_the_numpy_reference(robot):
    rng = np.random.default_rng(7)
    seq = random_measurements(80, 11)

    class Truth:
        base_position = rng.normal(size=3)
        base_quat = rng.normal(size=4)  # normalised by the observer
        base_linear_velocity = rng.normal(size=3)

    truth = Truth()
    obs, ref = GroundTruthObserver(robot, lambda: truth), ReferenceObserver(robot)
    for meas in seq:
        truth.base_position = truth.base_position + 0.01 * rng.normal(size=3)
        rot = quat_wxyz_to_matrix(truth.base_quat)
        kin = robot.base_frame_kinematics(meas.q, meas.qdot)
        soles = ref.soles(meas)
        stance = [s for s, (f, _) in soles.items() if f > ref.threshold]
        omega = rot @ ref.imu_in_base @ meas.imu.gyro
        expected = ref.state(
            meas, truth.base_position, rot, truth.base_linear_velocity, omega, kin, stance, soles
        )
        assert_same_state(obs.update(meas), expected)


@pytest.mark.parametrize("kind", ["kinematic-inertial", "ground-truth"])
def test_sole_rates_are_the_soles_angular_velocity_in_the_base(robot, kind):
    """Against MuJoCo's site Jacobians with the base at the identity, at rest."""
    model = mujoco.MjModel.from_xml_path(str(hrp4.ROBOT_XML))
    data = mujoco.MjData(model)
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    seq = random_measurements(30, seed=7)
    truth = Plant(HRP4).ground_truth()
    obs = make_observer(kind, robot, ground_truth=lambda: truth)
    assert obs.sole_rates() == {}
    obs.reset(seq[0])
    for meas in seq[1:]:
        obs.update(meas)
        data.qpos[:7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        data.qpos[7:] = meas.q
        qvel = np.concatenate([np.zeros(6), meas.qdot])
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)  # the Jacobians' motion axes
        rates = obs.sole_rates()
        assert set(rates) == {"r_sole", "l_sole"}
        for s, w in rates.items():
            mujoco.mj_jacSite(model, data, jp, jr, model.site(s).id)
            np.testing.assert_allclose(w, jr @ qvel, rtol=0, atol=1e-12)
