"""The MuJoCo plant: sensors in the project's convention, faults, pushes."""

import math

import mujoco
import numpy as np
import pytest

from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import InputError
from balance_sim.robot import description, names
from balance_sim.sim.plant import Plant, Status
from balance_sim.sim.scene import SceneConfig, build_model

J = names.JOINTS


def settle(plant: Plant, seconds: float, substeps: int = 2) -> None:
    for _ in range(round(seconds / (substeps * plant.timestep))):
        assert plant.step(substeps) is Status.OK, plant.fault


@pytest.fixture
def plant() -> Plant:
    return Plant()


def test_reset_reads_half_sitting(plant):
    meas = plant.read()
    assert meas.t == 0.0
    np.testing.assert_array_equal(meas.q, description.half_sitting_targets(plant.model))
    np.testing.assert_array_equal(meas.qdot, np.zeros(len(J)))
    np.testing.assert_array_equal(plant.joint_targets, meas.q)
    truth = plant.ground_truth()
    np.testing.assert_allclose(truth.base_position, description.half_sitting_qpos(plant.model)[:3])
    # The IMU is aligned with the waist.
    np.testing.assert_allclose(meas.imu.orientation, truth.base_quat, atol=1e-12)


def test_readings_are_one_snapshot(plant):
    plant.step(3)
    meas = plant.read()
    truth = plant.ground_truth()
    assert meas.t == pytest.approx(plant.time - plant.timestep)
    assert truth.t == meas.t
    # The joint angles belong to the same instant as the body positions.
    data = mujoco.MjData(plant.model)
    data.qpos[:] = plant.data.qpos
    data.qpos[7:] = meas.q
    data.qpos[:7] = plant._qpos_meas[:7]
    mujoco.mj_kinematics(plant.model, data)
    np.testing.assert_allclose(data.site_xpos, plant.data.site_xpos, atol=1e-12)


def world_wrenches(plant):
    """The sensors' wrenches in world axes (the simulator's rotations), by sensor."""
    meas, rows = plant.read_rows()
    n = len(names.FORCE_SENSORS)
    world = {s: Wrench(rows[i], rows[n + i]) for i, s in enumerate(names.FORCE_SENSORS)}
    return meas, world


def test_standing_foot_wrenches_are_the_ground_reactions(plant):
    settle(plant, 1.0)
    meas, world = world_wrenches(plant)
    truth = plant.ground_truth()
    weight = plant.mass * 9.81
    total = np.zeros(3)
    for sensor, geom, site in (
        (names.RIGHT_FOOT_SENSOR, "r_sole_geom", names.R_SOLE),
        (names.LEFT_FOOT_SENSOR, "l_sole_geom", names.L_SOLE),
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
    raw = plant.data.sensor(f"{names.RIGHT_FOOT_SENSOR}_force").data
    assert raw[2] == pytest.approx(
        -(meas.wrenches[names.RIGHT_FOOT_SENSOR].force[2] - 0.58 * 9.81), rel=1e-3
    )
    # The accelerometer reads +g upwards when still.
    assert np.linalg.norm(meas.imu.accelerometer) == pytest.approx(9.81, rel=1e-3)
    # The gyro reads the waist's angular velocity in the waist frame (the free
    # joint's angular velocity is in the body frame).
    np.testing.assert_allclose(meas.imu.gyro, plant._qvel_meas[3:6], atol=1e-12)
    assert np.linalg.norm(meas.imu.gyro) < 0.01


def arm_forward_qpos(model: mujoco.MjModel) -> np.ndarray:
    """Half-sitting with the right arm straight forward, the palm pad facing +x."""
    q = description.half_sitting_qpos(model)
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
    return data.site(names.R_PALM).xpos.copy(), data.site(names.R_PALM).xmat.reshape(3, 3).copy()


def test_free_palm_reads_no_contact_wrench():
    plant = Plant(scene=SceneConfig(wall_distance=None))
    plant.reset(arm_forward_qpos(plant.model))
    plant.apply(plant.read().q)
    settle(plant, 1.5)
    meas = plant.read()
    raw = plant.data.sensor(f"{names.RIGHT_HAND_SENSOR}_force").data
    # The sensor carries the palm's weight (0.14 kg) ...
    assert np.linalg.norm(raw) == pytest.approx(0.14 * 9.81, rel=0.02)
    # ... which the compensation removes: no contact, no wrench.
    for sensor in (names.RIGHT_HAND_SENSOR, names.LEFT_HAND_SENSOR):
        assert np.linalg.norm(meas.wrenches[sensor].force) < 0.02
        assert np.linalg.norm(meas.wrenches[sensor].torque) < 0.005


def test_palm_pressed_on_wall_reads_force_along_the_wall_normal():
    model0 = build_model(SceneConfig(wall_distance=None))
    q = arm_forward_qpos(model0)
    pad, rot = palm_pose(model0, q)
    np.testing.assert_allclose(rot[:, 2], [-1, 0, 0], atol=1e-9)  # site z faces the robot
    # Wall 2 mm beyond the palm; a known 40 N push on the torso presses the palm on it.
    plant = Plant(scene=SceneConfig(wall_distance=float(pad[0]) + 0.002, wall_friction=0.5))
    plant.reset(q)
    push = np.array([40.0, 0.0, 0.0])
    plant.push(push, body=names.TORSO_BODY)
    settle(plant, 1.5)
    meas, world = world_wrenches(plant)
    truth = plant.ground_truth()
    w = world[names.RIGHT_HAND_SENSOR]
    # Normal force along the wall normal, into the robot: -x for a wall at +x.
    assert w.force[0] < -20.0  # the floor's friction takes the rest of the push
    assert np.hypot(w.force[1], w.force[2]) < 0.15 * abs(w.force[0])
    # In the palm frame the normal force is along +z (z = normal into the robot).
    local = meas.wrenches[names.RIGHT_HAND_SENSOR]
    assert local.force[2] == pytest.approx(np.linalg.norm(local.force), rel=0.01)
    # Equal to MuJoCo's contact force on the pad, torque about the palm site.
    np.testing.assert_allclose(w.force, truth.contact_force("r_palm_geom"), atol=0.05)
    c = truth.sites[names.R_PALM]
    tau = sum(
        np.cross(k.position - c, k.force) for k in truth.contacts if k.robot_geom == "r_palm_geom"
    )
    np.testing.assert_allclose(w.torque, tau, atol=0.01)
    assert {k.world_geom for k in truth.contacts if k.robot_geom == "r_palm_geom"} == {"wall"}
    # Newton on the whole robot at rest: contact forces + push + weight = 0.
    total = sum(x.force for x in world.values())
    np.testing.assert_allclose(total + push + plant.mass * plant.model.opt.gravity, 0.0, atol=0.1)
    assert np.linalg.norm(meas.wrenches[names.LEFT_HAND_SENSOR].force) < 0.05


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
    for site in (names.R_SOLE, names.L_SOLE):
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
    a, b = Plant(), Plant()
    targets = description.half_sitting_targets(a.model)
    targets[J.index("R_SHOULDER_P")] -= 0.3
    for p in (a, b):
        p.apply(targets)
        p.push([5.0, -3.0, 0.0])
        for _ in range(100):
            p.step(2)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_array_equal(
        a.read().wrenches["RightHandForceSensor"].force,
        b.read().wrenches["RightHandForceSensor"].force,
    )


def test_soles_do_not_creep_under_a_sustained_push(plant):
    # 35 N held for 5 s: MuJoCo's soft friction lets a sole creep at a constant
    # rate (35 um/s with impratio 10); the scene's settings keep it < 10 um/s.
    settle(plant, 0.5)
    before = plant.ground_truth()
    plant.push([35.0, 0.0, 0.0])
    settle(plant, 5.0)
    after = plant.ground_truth()
    for site in (names.R_SOLE, names.L_SOLE):
        assert np.linalg.norm(after.sites[site] - before.sites[site]) < 5 * 10e-6
    # The push was carried by the soles' friction.
    meas = plant.read()
    fx = sum(meas.wrenches[s].force[0] for s in (names.RIGHT_FOOT_SENSOR, names.LEFT_FOOT_SENSOR))
    assert fx == pytest.approx(-35.0, abs=0.5)


# ------------------------------------------------ fast paths vs the plain code
def _reference_read(plant: Plant):
    """read() as first written: one numpy expression per quantity, dataclass __init__s."""
    from balance_sim.balance.wrench import Wrench
    from balance_sim.robot.measurements import ImuReading, Measurements

    d, sd = plant.data, plant.data.sensordata
    imu = ImuReading(
        np.array(sd[plant._quat]), np.array(sd[plant._gyro]), np.array(sd[plant._accel])
    )
    if plant._ft_mean_valid:  # the force/torque sensors' means over the last step
        sd = plant._ft_mean
    r_s = d.site_xmat[plant._s_site].reshape(-1, 3, 3)
    r_c = d.site_xmat[plant._c_site].reshape(-1, 3, 3)
    f_parent = np.matmul(r_s, sd[plant._s_force][..., None])[..., 0]
    t_parent = np.matmul(r_s, sd[plant._s_torque][..., None])[..., 0]
    c = d.site_xpos[plant._c_site]
    lever_sensor = d.site_xpos[plant._s_site] - c
    lever_com = d.subtree_com[plant._s_link] - c
    f_env = -f_parent - plant._s_weight
    t_env = -t_parent - np.cross(lever_sensor, f_parent) - np.cross(lever_com, plant._s_weight)
    r_ct = r_c.transpose(0, 2, 1)
    f_loc = np.matmul(r_ct, f_env[..., None])[..., 0]
    t_loc = np.matmul(r_ct, t_env[..., None])[..., 0]
    sensors = names.FORCE_SENSORS
    return Measurements(
        t=plant._t_meas,
        q=plant._qpos_meas[plant._joints.qpos],
        qdot=plant._qvel_meas[plant._joints.dof],
        imu=imu,
        wrenches={n: Wrench(f_loc[k], t_loc[k]) for k, n in enumerate(sensors)},
    )


def _assert_same_measurements(a, b):
    assert a.t == b.t
    for x, y in ((a.q, b.q), (a.qdot, b.qdot)):
        assert x.dtype == y.dtype and np.array_equal(x, y)
    for f in ("orientation", "gyro", "accelerometer"):
        assert np.array_equal(getattr(a.imu, f), getattr(b.imu, f)), f
    for frame in ("wrenches",):
        wa, wb = getattr(a, frame), getattr(b, frame)
        assert list(wa) == list(wb)
        for n in wa:
            # bit for bit: the controller's trajectory depends on every bit
            assert wa[n].force.tobytes() == wb[n].force.tobytes(), (frame, n)
            assert wa[n].torque.tobytes() == wb[n].torque.tobytes(), (frame, n)


def test_read_is_bit_identical_to_the_plain_computation():
    plant = Plant(scene=SceneConfig(wall_distance=0.45))
    rng = np.random.default_rng(3)
    q0 = plant.joint_targets
    for k in range(60):  # standing, swaying under pushes and moving joints
        if k % 20 == 5:
            plant.push(rng.normal(0.0, 30.0, 3), body=names.TORSO_BODY)
        plant.apply(q0 + rng.normal(0.0, 0.02, q0.size))
        assert plant.step(5) is Status.OK, plant.fault
        _assert_same_measurements(plant.read(), _reference_read(plant))


def test_force_sensors_read_their_mean_over_the_tick():
    """The averaged reading is the mean of the substeps' instantaneous readings."""
    scene = SceneConfig(wall_distance=0.45, timestep=0.001)
    avg, inst = Plant(scene=scene), Plant(scene=scene, force_average=False)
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
            samples.append(np.array(inst.data.sensordata))
        np.testing.assert_array_equal(avg.data.qpos, inst.data.qpos)  # physics unchanged
        span = avg._ft_span
        np.testing.assert_allclose(
            avg._ft_mean[span], np.mean(samples, axis=0)[span], rtol=1e-13, atol=1e-12
        )
    # with one substep per call the mean is the sample
    one = Plant(scene=scene)
    one.step(1)
    np.testing.assert_array_equal(one._ft_mean[one._ft_span], one.data.sensordata[one._ft_span])


def test_the_tick_mean_removes_the_control_rate_aliasing():
    """Joint targets stepping every tick make the contact forces ripple at the tick rate.

    Sampled at one phase, the feet's horizontal force shows a bias that the
    momentum does not have; the tick mean matches the linear momentum's rate.
    """
    scene = SceneConfig(wall_distance=None, timestep=0.001)
    plants = {"mean": Plant(scene=scene), "sample": Plant(scene=scene, force_average=False)}
    mass = plants["mean"].mass
    joint = names.JOINTS.index("R_HIP_P")  # lean: sway the body forward and back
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
            feet_x = sum(
                float(meas.wrenches[s].force[0])
                for s in (names.RIGHT_FOOT_SENSOR, names.LEFT_FOOT_SENSOR)
            )
            gaps.append(feet_x - (p1[0] - p0[0]) / 0.005)  # Newton: sum of forces = dp/dt
        err[key] = float(np.sqrt(np.mean(np.square(gaps[20:]))))
    # the mean over the tick spans the same interval as dp (shifted by one substep)
    assert err["mean"] < 0.5 * err["sample"], err


def test_read_returns_fresh_arrays_each_call(plant):
    settle(plant, 0.05)
    a = plant.read()
    keep = a.wrenches[names.RIGHT_FOOT_SENSOR].force.copy()
    plant.step(5)
    b = plant.read()
    # what a controller kept from the previous tick is not overwritten
    np.testing.assert_array_equal(a.wrenches[names.RIGHT_FOOT_SENSOR].force, keep)
    assert not np.shares_memory(a.wrenches[names.RIGHT_FOOT_SENSOR].force, b.q)
    assert not np.array_equal(b.wrenches[names.RIGHT_FOOT_SENSOR].force, keep)


def test_fast_built_readings_are_the_dataclasses_they_stand_for(plant):
    import dataclasses

    from balance_sim.balance.wrench import Wrench
    from balance_sim.robot.measurements import Measurements

    meas = plant.read()
    w = meas.wrenches[names.LEFT_FOOT_SENSOR]
    assert type(w) is Wrench and type(meas) is Measurements
    assert dataclasses.asdict(w).keys() == {"force", "torque"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.force = np.zeros(3)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        meas.t = 1.0  # type: ignore[misc]
    np.testing.assert_array_equal(w.as_vector(), np.concatenate([w.force, w.torque]))
    copy = dataclasses.replace(meas, t=2.0)  # what the fault injector does
    assert copy.t == 2.0 and copy.wrenches is meas.wrenches


def test_truth_arrays_are_the_ground_truths_values(plant):
    from balance_sim.sim.plant import CONTACT_SITES

    settle(plant, 0.05)
    com, pos, rot = plant.truth_arrays()
    truth = plant.ground_truth(with_contacts=False)
    assert truth.contacts == ()
    assert com.tobytes() == truth.com.tobytes()
    for i, site in enumerate(CONTACT_SITES):
        assert pos[i].tobytes() == truth.sites[site].tobytes()
        assert rot[i].tobytes() == truth.site_rotations[site].tobytes()
        sid = description.site_id(plant.model, site)
        np.testing.assert_array_equal(truth.sites[site], plant.data.site_xpos[sid])
        np.testing.assert_array_equal(
            truth.site_rotations[site], plant.data.site_xmat[sid].reshape(3, 3)
        )
    np.testing.assert_array_equal(truth.com, plant.data.subtree_com[1])
    # copies: stepping does not change what was returned
    before = pos.copy()
    plant.step(5)
    np.testing.assert_array_equal(pos, before)


def test_huge_finite_targets_are_applied(plant):
    for value in (1e200, 1.7e308):  # the second one's sum overflows to inf
        big = np.full(len(J), value)
        with np.errstate(over="ignore"):
            plant.apply(big)
        assert plant.status is Status.OK
        np.testing.assert_array_equal(plant.joint_targets, big)


def test_loop_truth_is_truth_arrays_reduced_to_the_tilts_cosines(plant):
    settle(plant, 0.05)
    com, pos, cos_z = plant.loop_truth()
    com_a, pos_a, rot_a = plant.truth_arrays()
    assert com.tobytes() == com_a.tobytes() and pos.tobytes() == pos_a.tobytes()
    assert all(type(c) is float for c in cos_z)
    assert cos_z == [float(r[2, 2]) for r in rot_a]
    # copies: stepping does not change what was returned
    before = (com.copy(), pos.copy())
    plant.step(5)
    assert not np.array_equal(plant.data.subtree_com[1], before[0])
    np.testing.assert_array_equal(com, before[0])
    np.testing.assert_array_equal(pos, before[1])
