"""Every shipped robot description against its own scene and its pinocchio model."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from balance_sim.exceptions import InputError
from balance_sim.robot.description import CONTACT_SITES, PALMS, SOLES, RobotDescription
from balance_sim.robot.robots import ROBOT_NAMES, get_robot

TOL = 1e-9


@pytest.fixture(scope="module", params=ROBOT_NAMES)
def robot(request) -> RobotDescription:
    return get_robot(request.param)


@pytest.fixture(scope="module")
def standing(robot) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The robot's scene at its standing key, kinematics computed."""
    model = robot.scene_spec().compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(robot.standing_key).id)
    mujoco.mj_forward(model, data)
    return model, data


def test_both_robots_are_shipped():
    assert set(ROBOT_NAMES) == {"hrp4", "g1"}


def test_an_unknown_robot_is_refused_with_the_names():
    with pytest.raises(InputError, match="unknown robot 'atlas'; the robots are hrp4, g1"):
        get_robot("atlas")


def test_the_robot_is_body_1_and_its_joints_are_qpos_and_ctrl_order(robot, standing):
    model, _ = standing
    assert model.body(1).name == robot.base_body
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert tuple(model.joint(i).name for i in range(1, model.njnt)) == robot.joints
    assert model.nu == len(robot.joints)
    targets = [model.joint(int(model.actuator_trnid[a, 0])).name for a in range(model.nu)]
    assert tuple(targets) == robot.joints


def test_every_name_of_the_description_is_in_the_scene(robot, standing):
    model, _ = standing
    model.body(robot.torso_body)  # raises KeyError if absent
    for logical in CONTACT_SITES:
        model.site(robot.site(logical))
        for suffix in ("force", "torque"):
            sensor = model.sensor(f"{robot.force_sensors[logical]}_{suffix}")
            assert model.sensor_dim[sensor.id] == 3
    model.site(robot.imu.site)
    for name in (robot.imu.gyro, robot.imu.accel, robot.imu.quat):
        assert model.sensor_objid[model.sensor(name).id] == model.site(robot.imu.site).id
    for palm in PALMS:
        assert set(robot.arms[palm]) <= set(robot.joints)


def test_pinocchio_mass_and_com_equal_mujocos_at_the_standing_key(robot, standing):
    model, data = standing
    pm = pin.buildModelFromMJCF(str(robot.robot_mjcf()))
    q = np.zeros(pm.nq)
    q[0:3] = data.qpos[0:3]
    q[3:7] = [*data.qpos[4:7], data.qpos[3]]  # pinocchio (x, y, z, w), MuJoCo (w, x, y, z)
    for name in robot.joints:
        q[pm.joints[pm.getJointId(name)].idx_q] = data.qpos[model.joint(name).qposadr[0]]
    assert pm.nq == model.nq
    assert pin.computeTotalMass(pm) == pytest.approx(float(model.body_subtreemass[1]), abs=TOL)
    com = pin.centerOfMass(pm, pm.createData(), q)
    np.testing.assert_allclose(com, data.subtree_com[1], rtol=0, atol=TOL)


def test_standing_soles_are_flat_on_the_floor_around_the_origin(robot, standing):
    model, data = standing
    centres = []
    for sole in SOLES:
        site = model.site(robot.site(sole)).id
        rot = data.site_xmat[site].reshape(3, 3)
        np.testing.assert_allclose(rot, np.eye(3), atol=1e-6)  # z up, x forward
        assert abs(data.site_xpos[site, 2]) < 1e-4  # on the floor (static penetration only)
        centres.append(data.site_xpos[site, :2])
    np.testing.assert_allclose(np.mean(centres, axis=0), [0.0, 0.0], atol=1e-5)


def test_palm_z_points_into_the_hand_towards_the_wrist(robot, standing):
    """The palm's normal into the robot: from the palm site towards the last wrist joint."""
    model, data = standing
    for palm in PALMS:
        site = model.site(robot.site(palm)).id
        wrist = model.joint(robot.arms[palm][-1]).id
        to_wrist = data.xanchor[wrist] - data.site_xpos[site]
        z = data.site_xmat[site].reshape(3, 3)[:, 2]
        assert z @ to_wrist / np.linalg.norm(to_wrist) > 0.99


def test_only_soles_and_palms_meet_the_floor_and_the_wall(robot, standing):
    model, _ = standing
    pads = {
        mujoco.mj_id2name(
            model, mujoco.mjtObj.mjOBJ_BODY, model.site_bodyid[model.site(robot.site(s)).id]
        )
        for s in CONTACT_SITES
    }
    for g in range(model.ngeom):
        contype, conaffinity = int(model.geom_contype[g]), int(model.geom_conaffinity[g])
        if model.geom_bodyid[g] == 0:
            assert (contype, conaffinity) == (2, 1), model.geom(g).name
        elif contype or conaffinity:
            assert (contype, conaffinity) == (1, 2), model.geom(g).name
            assert model.body(int(model.geom_bodyid[g])).name in pads, model.geom(g).name
