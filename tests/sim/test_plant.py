"""The MuJoCo plant: sensors in the project's convention, faults, pushes."""

import math

import mujoco
import numpy as np
import pytest

from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.description import CONTACT_SITES
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.sim.plant import Plant, Status
from balance_sim.sim.scene import SceneConfig, build_model

J = HRP4.joints


def settle(plant: Plant, seconds: float, substeps: int = 2) -> None:
    for _ in range(round(seconds / (substeps * plant.timestep))):
        assert plant.step(substeps) is Status.OK, plant.fault


@pytest.fixture
def plant() -> Plant:
    return Plant(HRP4)


def test_reset_reads_half_sitting(plant):
    meas = plant.read()
    assert meas.t == 0.0
    np.testing.assert_array_equal(meas.q, mjcf.standing_targets(plant.model, HRP4))
    np.testing.assert_array_equal(meas.qdot, np.zeros(len(J)))
    np.testing.assert_array_equal(plant.joint_targets, meas.q)
    truth = plant.ground_truth()
    np.testing.assert_allclose(truth.base_position, mjcf.standing_qpos(plant.model, HRP4)[:3])
    # The IMU is aligned with the waist.
    np.testing.assert_allclose(meas.imu.orientation, truth.base_quat, atol=1e-12)


def test_readings_are_one_snapshot(plant):
    targets = plant.joint_targets
    targets[J.index("R_SHOULDER_P")] -= 0.5  # the arm moves: every step changes the state
    plant.apply(targets)
    plant.step(3)
    meas = plant.read()
    truth = plant.ground_truth()
    assert meas.t == pytest.approx(plant.time - plant.timestep)
    assert truth.t == meas.t
    assert np.linalg.norm(meas.qdot) > 0.1
    # The encoders and the true base pose of that instant give its sites.
    data = mujoco.MjData(plant.model)
    data.qpos[:3], data.qpos[3:7] = truth.base_position, truth.base_quat
    data.qpos[7:] = meas.q
    mujoco.mj_kinematics(plant.model, data)
    for site, position in truth.sites.items():
        sid = mjcf.site_id(plant.model, site)
        np.testing.assert_allclose(data.site_xpos[sid], position, atol=1e-12)
        rotation = data.site_xmat[sid].reshape(3, 3)
        np.testing.assert_allclose(rotation, truth.site_rotations[site], atol=1e-12)
    # ... while MuJoCo's state has moved on by one step
    mujoco.mj_kinematics(plant.model, plant.data)
    assert np.linalg.norm(plant.data.site_xpos - data.site_xpos) > 1e-7


def world_wrenches(plant):
    """The readings, and the sensors' wrenches in world axes (ground truth), by sensor."""
    return plant.read(), plant.ground_truth(with_contacts=False).wrenches


def test_standing_foot_wrenches_are_the_ground_reactions(plant):
    settle(plant, 1.0)
    meas, world = world_wrenches(plant)
    truth = plant.ground_truth()
    weight = plant.mass * 9.81
    total = np.zeros(3)
    for sensor, geom, site in (
        ("r_sole", "r_sole_geom", "r_sole"),
        ("l_sole", "l_sole_geom", "l_sole"),
    ):
        w = world[sensor]
        contact = truth.contact_force(geom)
        # Environment on the robot, world frame: equals MuJoCo's contact force up to
        # the foot's own inertia (0.58 kg), which the quasi-static compensation neglects.
        np.testing.assert_allclose(w.force, contact, atol=0.1)
        # Torque about the sole centre = sum of (p - c) x f over the contact points.
        c = truth.sites[site]
        tau = sum(np.cross(k.position - c, k.force) for k in truth.contacts if k.robot_geom == geom)
        np.testing.assert_allclose(w.torque, tau, atol=0.01)
        # The local wrench is the same in the sole frame (z up: about flat).
        rot = truth.site_rotations[site]
        np.testing.assert_allclose(meas.wrenches[sensor].force, rot.T @ w.force, atol=1e-9)
        np.testing.assert_allclose(meas.wrenches[sensor].torque, rot.T @ w.torque, atol=1e-9)
        assert rot[2, 2] > math.cos(1e-3)
        total += w.force
    assert total[2] == pytest.approx(weight, rel=1e-3)
    # The raw sensor reads minus the load from above, in its frame (about 185 N down).
    raw = plant.data.sensor(f"{HRP4.force_sensors['r_sole']}_force").data
    assert raw[2] == pytest.approx(-(meas.wrenches["r_sole"].force[2] - 0.58 * 9.81), rel=1e-3)
    # The accelerometer reads +g upwards when still.
    assert np.linalg.norm(meas.imu.accelerometer) == pytest.approx(9.81, rel=1e-3)
    assert np.linalg.norm(meas.imu.gyro) < 0.01


def arm_forward_qpos(model: mujoco.MjModel) -> np.ndarray:
    """Half-sitting with the right arm straight forward, the palm pad facing +x."""
    q = mjcf.standing_qpos(model, HRP4)
    # The torso leans by CHEST_P (8 deg): lift the arm by as much more.
    chest = q[7 + J.index("CHEST_P")]
    q[7 + J.index("R_SHOULDER_P")] = -math.pi / 2 - chest
    q[7 + J.index("R_SHOULDER_R")] = 0.0
    q[7 + J.index("R_ELBOW_P")] = 0.0
    return q


def palm_pose(model, qpos):
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return data.site("r_palm").xpos.copy(), data.site("r_palm").xmat.reshape(3, 3).copy()


def test_free_palm_reads_no_contact_wrench():
    plant = Plant(HRP4, scene=SceneConfig(wall_distance=None))
    plant.reset(arm_forward_qpos(plant.model))
    plant.apply(plant.read().q)
    settle(plant, 1.5)
    meas = plant.read()
    raw = plant.data.sensor(f"{HRP4.force_sensors['r_palm']}_force").data
    # The sensor carries the palm's weight (0.14 kg) ...
    assert np.linalg.norm(raw) == pytest.approx(0.14 * 9.81, rel=0.02)
    # ... which the compensation removes: no contact, no wrench.
    for sensor in ("r_palm", "l_palm"):
        assert np.linalg.norm(meas.wrenches[sensor].force) < 0.02
        assert np.linalg.norm(meas.wrenches[sensor].torque) < 0.005


def test_palm_pressed_on_wall_reads_force_along_the_wall_normal():
    model0 = build_model(HRP4, SceneConfig(wall_distance=None))
    q = arm_forward_qpos(model0)
    pad, rot = palm_pose(model0, q)
    np.testing.assert_allclose(rot[:, 2], [-1, 0, 0], atol=1e-9)  # site z faces the robot
    # Wall 2 mm beyond the palm; a known 40 N push on the torso presses the palm on it.
    plant = Plant(HRP4, scene=SceneConfig(wall_distance=float(pad[0]) + 0.002, wall_friction=0.5))
    plant.reset(q)
    push = np.array([40.0, 0.0, 0.0])
    plant.push(push, body=HRP4.torso_body)
    settle(plant, 1.5)
    meas, world = world_wrenches(plant)
    truth = plant.ground_truth()
    w = world["r_palm"]
    # Normal force along the wall normal, into the robot: -x for a wall at +x.
    assert w.force[0] < -20.0  # the floor's friction takes the rest of the push
    assert np.hypot(w.force[1], w.force[2]) < 0.15 * abs(w.force[0])
    # In the palm frame the normal force is along +z (z = normal into the robot).
    local = meas.wrenches["r_palm"]
    assert local.force[2] == pytest.approx(np.linalg.norm(local.force), rel=0.01)
    # Equal to MuJoCo's contact force on the pad, torque about the palm site.
    np.testing.assert_allclose(w.force, truth.contact_force("r_palm_geom"), atol=0.05)
    c = truth.sites["r_palm"]
    tau = sum(
        np.cross(k.position - c, k.force) for k in truth.contacts if k.robot_geom == "r_palm_geom"
    )
    np.testing.assert_allclose(w.torque, tau, atol=0.01)
    assert {k.world_geom for k in truth.contacts if k.robot_geom == "r_palm_geom"} == {"wall"}
    # Newton on the whole robot at rest: contact forces + push + weight = 0.
    total = sum(x.force for x in world.values())
    np.testing.assert_allclose(total + push + plant.mass * plant.model.opt.gravity, 0.0, atol=0.1)
    assert np.linalg.norm(meas.wrenches["l_palm"].force) < 0.05


@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.0, 1.0)])
def test_20N_push_on_the_waist_moves_no_sole(plant, direction):
    settle(plant, 0.5)
    before = plant.ground_truth()
    plant.push(20.0 * np.array([*direction, 0.0]))
    settle(plant, 2.0)
    during = plant.ground_truth()
    plant.clear_pushes()
    settle(plant, 0.5)
    after = plant.ground_truth()
    for site in ("r_sole", "l_sole"):
        for later in (during, after):
            assert np.linalg.norm(later.sites[site] - before.sites[site]) < 1e-3
    # The push did reach the robot: the soles' friction took it.
    assert plant.warning_counts() == dict.fromkeys(plant.warning_counts(), 0)


def test_nan_target_never_reaches_ctrl(plant):
    before = plant.data.ctrl.copy()
    targets = plant.read().q.copy()
    targets[J.index("R_KNEE_P")] = np.nan
    plant.apply(targets)
    np.testing.assert_array_equal(plant.data.ctrl, before)
    assert plant.status is Status.DIVERGED
    assert "non-finite joint targets for R_KNEE_P" in (plant.fault or "")
    t = plant.time
    assert plant.step(5) is Status.DIVERGED
    assert plant.time == t  # no stepping after a fault


def test_wrong_target_shape_is_an_input_error(plant):
    with pytest.raises(InputError, match=r"joint targets must have shape \(30,\)"):
        plant.apply(np.zeros(29))


def test_mujoco_warning_is_divergence_and_nothing_is_reset(plant, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warnings to ./MUJOCO_LOG.TXT
    plant.data.qvel[10] = 1e12  # beyond MuJoCo's bound on velocities
    assert plant.step(1) is Status.DIVERGED
    assert "mjWARN_BADQVEL" in (plant.fault or "")
    assert plant.warning_counts()["mjWARN_BADQVEL"] >= 1
    # With autoreset disabled the bad state is still there to see.
    assert plant.data.qvel[10] != 0.0 or not np.all(np.isfinite(plant.data.qvel))


def test_a_hard_push_is_a_fall(plant):
    plant.push([250.0, 0.0, 0.0])
    status = Status.OK
    for _ in range(750):  # 3 s
        status = plant.step(2)
        if status is not Status.OK:
            break
        if plant.time > 0.4:
            plant.clear_pushes()
    assert status is Status.FELL
    assert "waist" in (plant.fault or "")


def test_same_inputs_same_trajectory():
    a, b = Plant(HRP4), Plant(HRP4)
    targets = mjcf.standing_targets(a.model, HRP4)
    targets[J.index("R_SHOULDER_P")] -= 0.3
    for p in (a, b):
        p.apply(targets)
        p.push([5.0, -3.0, 0.0])
        for _ in range(100):
            p.step(2)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_array_equal(
        a.read().wrenches["r_palm"].force,
        b.read().wrenches["r_palm"].force,
    )


def test_soles_do_not_creep_under_a_sustained_push(plant):
    # 35 N held for 5 s: MuJoCo's soft friction lets a sole creep at a constant
    # rate (35 um/s with impratio 10); the scene's settings keep it < 10 um/s.
    settle(plant, 0.5)
    before = plant.ground_truth()
    plant.push([35.0, 0.0, 0.0])
    settle(plant, 5.0)
    after = plant.ground_truth()
    for site in ("r_sole", "l_sole"):
        assert np.linalg.norm(after.sites[site] - before.sites[site]) < 5 * 10e-6
    # The push was carried by the soles' friction.
    meas = plant.read()
    fx = sum(meas.wrenches[s].force[0] for s in ("r_sole", "l_sole"))
    assert fx == pytest.approx(-35.0, abs=0.5)


def test_imu_reads_the_waists_motion():
    """Swaying on the hips: the gyro is the waist's rotation rate, the accelerometer
    the IMU site's acceleration minus gravity, both in the waist's frame."""
    plant = Plant(HRP4, scene=SceneConfig(wall_distance=None, timestep=0.001))
    m = plant.model
    imu = mjcf.site_id(m, HRP4.imu.site)
    assert m.site_bodyid[imu] == mjcf.body_id(m, HRP4.base_body)
    offset = m.site_pos[imu]  # in the waist's frame (the IMU is aligned with the waist)
    q0 = plant.joint_targets
    hips = [J.index("R_HIP_P"), J.index("L_HIP_P")]
    quats, sites, gyro, accel = [], [], [], []
    for k in range(1400):  # 1.4 s at 1 kHz, one step per reading
        q = q0.copy()
        q[hips] += 0.08 * math.sin(2 * math.pi * 1.5 * k * 0.001)
        plant.apply(q)
        assert plant.step(1) is Status.OK, plant.fault
        meas, truth = plant.read(), plant.ground_truth(with_contacts=False)
        np.testing.assert_array_equal(meas.imu.orientation, truth.base_quat)
        rot = _rotation(truth.base_quat)
        quats.append(rot)
        sites.append(truth.base_position + rot @ offset)
        gyro.append(meas.imu.gyro)
        accel.append(rot @ meas.imu.accelerometer)  # world axes
    h = 0.001
    rates, mid = [], []
    for k in range(200, len(quats) - 1):  # the rotation between two readings over their time
        rates.append(_rotation_vector(quats[k].T @ quats[k + 1]) / h)
        mid.append(0.5 * (gyro[k] + gyro[k + 1]))
    assert np.max(np.abs(mid)) > 0.3  # rad/s: it did sway
    np.testing.assert_allclose(rates, mid, atol=0.02)
    # over 50 ms windows: the mean specific force is the velocity change plus g
    p = np.array(sites)
    v = (p[1:] - p[:-1]) / h  # between readings k and k + 1
    gravity = np.array([0.0, 0.0, 9.81])
    window = 50
    moved = 0.0
    for k0 in range(200, len(p) - window - 1, window):
        dv = (v[k0 + window] - v[k0]) / (window * h)
        mean_f = np.mean(accel[k0 + 1 : k0 + window + 1], axis=0)
        np.testing.assert_allclose(mean_f, dv + gravity, atol=0.1)
        moved = max(moved, float(np.max(np.abs(dv))))
    assert moved > 1.0  # m/s^2: more than the tolerance


def _rotation(wxyz):
    data = np.zeros(9)
    mujoco.mju_quat2Mat(data, np.asarray(wxyz, dtype=np.float64))
    return data.reshape(3, 3)


def _rotation_vector(rot):
    angle = math.acos(max(-1.0, min(1.0, (np.trace(rot) - 1.0) / 2.0)))
    axis = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    return axis * (0.5 if angle < 1e-9 else angle / (2.0 * math.sin(angle)))


def test_force_sensors_read_their_mean_over_the_tick():
    """The averaged reading is the mean of the substeps' instantaneous readings."""
    scene = SceneConfig(wall_distance=0.45, timestep=0.001)
    avg, inst = Plant(HRP4, scene=scene), Plant(HRP4, scene=scene, force_average=False)
    rng = np.random.default_rng(5)
    q0 = avg.joint_targets
    for _ in range(20):
        q = q0 + rng.normal(0.0, 0.02, q0.size)
        avg.apply(q)
        inst.apply(q)
        assert avg.step(5) is Status.OK
        samples = []
        for _ in range(5):  # the same physics, one substep at a time
            assert inst.step(1) is Status.OK
            samples.append(inst.read().wrenches)
        np.testing.assert_array_equal(avg.data.qpos, inst.data.qpos)  # physics unchanged
        mean = avg.read().wrenches
        for sensor in CONTACT_SITES:
            # each sample is rotated by its own substep's pose, the mean by the last one's
            f = np.mean([w[sensor].force for w in samples], axis=0)
            tau = np.mean([w[sensor].torque for w in samples], axis=0)
            np.testing.assert_allclose(mean[sensor].force, f, atol=0.05)
            np.testing.assert_allclose(mean[sensor].torque, tau, atol=0.005)
    # with one substep per call the mean is the sample, bit for bit
    one, sample = Plant(HRP4, scene=scene), Plant(HRP4, scene=scene, force_average=False)
    for p in (one, sample):
        p.step(1)
    for sensor in CONTACT_SITES:
        a, b = one.read().wrenches[sensor], sample.read().wrenches[sensor]
        assert a.force.tobytes() == b.force.tobytes()
        assert a.torque.tobytes() == b.torque.tobytes()


def test_the_tick_mean_removes_the_control_rate_aliasing():
    """Joint targets stepping every tick make the contact forces ripple at the tick rate.

    Sampled at one phase, the feet's horizontal force shows a bias that the
    momentum does not have; the tick mean matches the linear momentum's rate.
    """
    scene = SceneConfig(wall_distance=None, timestep=0.001)
    plants = {
        "mean": Plant(HRP4, scene=scene),
        "sample": Plant(HRP4, scene=scene, force_average=False),
    }
    mass = plants["mean"].mass
    joint = HRP4.joints.index("R_HIP_P")  # lean: sway the body forward and back
    err = {}
    for key, plant in plants.items():
        q0 = plant.joint_targets
        gaps = []
        for k in range(200):  # 1 s: a sine of the hip pitch target, held per 5 ms tick
            q = q0.copy()
            q[joint] += 0.05 * math.sin(2 * math.pi * k * 0.005)
            plant.apply(q)
            mujoco.mj_subtreeVel(plant.model, plant.data)
            p0 = mass * np.array(plant.data.subtree_linvel[1])
            assert plant.step(5) is Status.OK
            mujoco.mj_subtreeVel(plant.model, plant.data)
            p1 = mass * np.array(plant.data.subtree_linvel[1])
            meas = plant.read()
            feet_x = sum(float(meas.wrenches[s].force[0]) for s in ("r_sole", "l_sole"))
            gaps.append(feet_x - (p1[0] - p0[0]) / 0.005)  # Newton: sum of forces = dp/dt
        err[key] = float(np.sqrt(np.mean(np.square(gaps[20:]))))
    # the mean over the tick spans the same interval as dp (shifted by one substep)
    assert err["mean"] < 0.5 * err["sample"], err


def test_readings_and_truth_are_fresh_arrays_each_call(plant):
    settle(plant, 0.05)
    a, truth = plant.read(), plant.ground_truth()
    keep = a.wrenches["r_sole"].force.copy()
    kept = {k: v.copy() for k, v in truth.sites.items()}
    plant.step(5)
    b = plant.read()
    # what a controller kept from the previous tick is not overwritten
    np.testing.assert_array_equal(a.wrenches["r_sole"].force, keep)
    assert not np.shares_memory(a.wrenches["r_sole"].force, b.q)
    assert not np.array_equal(b.wrenches["r_sole"].force, keep)
    later = plant.ground_truth()
    for site, position in kept.items():
        np.testing.assert_array_equal(truth.sites[site], position)
        assert not np.array_equal(later.sites[site], position)


def test_huge_finite_targets_are_applied(plant):
    for value in (1e200, 1.7e308):
        big = np.full(len(J), value)
        plant.apply(big)
        assert plant.status is Status.OK
        np.testing.assert_array_equal(plant.joint_targets, big)
