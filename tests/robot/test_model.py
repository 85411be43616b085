"""The MJCF model against the published HRP-4 figures (HRP4-FACTS)."""

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from balance_sim.exceptions import ModelError
from balance_sim.robot import mjcf, names
from balance_sim.sim.scene import build_model

G = 9.81

# Published ranges, deg (right side; the left mirrors, L_SHOULDER_R is -10 .. 89).
PUBLISHED_RANGES_DEG = {
    "HIP_Y": (-45, 45),
    "HIP_R": (-25, 25),
    "HIP_P": (-77, 24),
    "KNEE_P": (0.7, 124.7),
    "ANKLE_P": (-56.7, 15.3),
    "ANKLE_R": (-34, 34),
    "CHEST_P": (-12, 30),
    "CHEST_Y": (-35, 35),
    "NECK_Y": (-70, 70),
    "NECK_P": (-30, 25),
    "SHOULDER_P": (-147, 60),
    "SHOULDER_Y": (-92, 92),
    "ELBOW_P": (-123, 2),
    "WRIST_Y": (-92, 92),
    "WRIST_P": (-41, 41),
    "WRIST_R": (-92, 92),
}


def published_range(joint: str) -> tuple[float, float]:
    if joint == "R_SHOULDER_R":
        return (-89, 10)
    if joint == "L_SHOULDER_R":
        return (-10, 89)
    key = joint[2:] if joint[:2] in ("R_", "L_") else joint
    return PUBLISHED_RANGES_DEG[key]


@pytest.fixture(scope="module")
def robot() -> mujoco.MjModel:
    return mjcf.load_model()


@pytest.fixture(scope="module")
def scene() -> mujoco.MjModel:
    return build_model()


def test_mass_is_published_39kg(robot):
    # Published 39 kg; tolerance 0.5 kg (issue 2).
    assert mjcf.robot_mass(robot) == pytest.approx(39.0, abs=0.5)


def test_height_is_published_151m(robot):
    # Published 1.51 m, top of the head above the soles standing straight; tolerance 2 cm.
    assert mjcf.standing_height(robot) == pytest.approx(1.51, abs=0.02)


def test_joints_in_contract_order(robot):
    assert robot.njnt == 31
    assert robot.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert tuple(robot.joint(i).name for i in range(1, robot.njnt)) == names.JOINTS
    assert tuple(robot.actuator(i).name for i in range(robot.nu)) == names.JOINTS
    index = mjcf.joint_index(robot)
    assert index.contiguous
    np.testing.assert_array_equal(index.qpos, np.arange(7, 37))


@pytest.mark.parametrize("joint", names.JOINTS)
def test_joint_range_is_published(robot, joint):
    lo, hi = published_range(joint)
    jid = mjcf.element_id(robot, "joint", joint)
    assert robot.jnt_limited[jid]
    # The file stores radians with 6 decimals: 1e-3 deg is far below that rounding.
    np.testing.assert_allclose(np.degrees(robot.jnt_range[jid]), [lo, hi], atol=1e-3)
    # The servo cannot be sent outside the range either.
    aid = index_of_actuator(robot, joint)
    np.testing.assert_allclose(robot.actuator_ctrlrange[aid], robot.jnt_range[jid])


def index_of_actuator(model, joint):
    return mjcf.joint_index(model).actuator[names.JOINTS.index(joint)]


def test_every_joint_has_armature_damping_and_torque_limit(robot):
    dofs = mjcf.joint_index(robot).dof
    assert np.all(robot.dof_armature[dofs] > 0)
    assert np.all(robot.dof_damping[dofs] > 0)
    assert np.all(robot.actuator_forcelimited == 1)
    assert np.all(robot.actuator_forcerange[:, 0] < 0)
    assert np.all(robot.actuator_forcerange[:, 1] > 0)
    # Position servos: gain kp and bias -kp on the position, -kv on the velocity.
    np.testing.assert_array_equal(robot.actuator_biasprm[:, 1], -robot.actuator_gainprm[:, 0])
    assert np.all(robot.actuator_biasprm[:, 2] < 0)


def test_every_body_has_an_explicit_inertial():
    root = ET.parse(names.ROBOT_XML).getroot()
    compiler = root.find("compiler")
    assert compiler is not None and compiler.get("inertiafromgeom") == "false"
    bodies = root.iter("body")
    missing = [b.get("name") for b in bodies if b.find("inertial") is None]
    assert missing == []


def test_robot_is_body_one_of_the_scene(scene):
    assert scene.body(1).name == names.BASE_BODY
    assert scene.body_parentid[1] == 0
    assert mjcf.robot_mass(scene) == pytest.approx(mjcf.robot_mass(mjcf.load_model()))
    # Floor and wall are world geoms, not bodies.
    assert scene.geom_bodyid[mjcf.geom_id(scene, "floor")] == 0
    assert scene.geom_bodyid[mjcf.geom_id(scene, "wall")] == 0


def _can_collide(m, g1, g2) -> bool:
    return bool(
        (m.geom_contype[g1] & m.geom_conaffinity[g2])
        or (m.geom_contype[g2] & m.geom_conaffinity[g1])
    )


def test_only_soles_and_palms_collide_with_the_world(scene):
    contact_geoms = {"r_sole_geom", "l_sole_geom", "r_palm_geom", "l_palm_geom"}
    world = [mjcf.geom_id(scene, "floor"), mjcf.geom_id(scene, "wall")]
    robot_geoms = mjcf.robot_geoms(scene)
    colliding = {
        scene.geom(g).name for g in robot_geoms if any(_can_collide(scene, g, w) for w in world)
    }
    assert colliding == contact_geoms
    # Every one of them can touch both the floor and the wall.
    for name in contact_geoms:
        g = mjcf.geom_id(scene, name)
        assert all(_can_collide(scene, g, w) for w in world)
    # No self-collision between robot geoms.
    assert not any(_can_collide(scene, a, b) for a in robot_geoms for b in robot_geoms if a < b)


@pytest.mark.parametrize("side", ["r", "l"])
def test_sole_has_published_size_and_place(robot, side):
    g = mjcf.geom_id(robot, f"{side}_sole_geom")
    assert robot.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    # Published about 0.24 x 0.138 m; 1 mm tolerance.
    np.testing.assert_allclose(2 * robot.geom_size[g, :2], [0.24, 0.138], atol=1e-3)
    data = mujoco.MjData(robot)
    mujoco.mj_kinematics(robot, data)  # qpos0: every joint at 0
    ankle = data.xpos[mjcf.body_id(robot, f"{side.upper()}_ANKLE_R_LINK")]
    sole = data.site(f"{side}_sole").xpos
    outward = -1.0 if side == "r" else 1.0
    # Centred ~0.015 m ahead and ~0.01 m outward of the ankle, 0.093 m below it.
    np.testing.assert_allclose(sole - ankle, [0.015, 0.01 * outward, -0.093], atol=1e-6)
    # The sole site is on the box's bottom face.
    assert data.geom_xpos[g][2] - robot.geom_size[g, 2] == pytest.approx(sole[2], abs=1e-9)


@pytest.mark.parametrize("side", ["R", "L"])
def test_hand_sensor_and_palm_below_the_wrist(robot, side):
    data = mujoco.MjData(robot)
    mujoco.mj_kinematics(robot, data)
    wrist = data.xpos[mjcf.body_id(robot, f"{side}_WRIST_R_LINK")]
    sensor = data.site(f"{'Right' if side == 'R' else 'Left'}HandForceSensor").xpos
    palm = data.site(f"{side.lower()}_palm").xpos
    np.testing.assert_allclose(sensor - wrist, [0, 0, -0.04435], atol=1e-9)
    np.testing.assert_allclose(palm - wrist, [0, 0, -0.09], atol=1e-9)


def test_sensors_and_sites_exist(robot):
    for s in names.FORCE_SENSORS:
        for kind in ("force", "torque"):
            assert robot.sensor_dim[mjcf.element_id(robot, "sensor", f"{s}_{kind}")] == 3
    assert robot.sensor(names.IMU_QUAT).type == mujoco.mjtSensor.mjSENS_FRAMEQUAT
    assert robot.sensor(names.IMU_GYRO).type == mujoco.mjtSensor.mjSENS_GYRO
    assert robot.sensor(names.IMU_ACCEL).type == mujoco.mjtSensor.mjSENS_ACCELEROMETER
    imu = mjcf.site_id(robot, names.IMU_SITE)
    assert robot.site_bodyid[imu] == mjcf.body_id(robot, names.BASE_BODY)
    np.testing.assert_allclose(robot.site_pos[imu], [-0.0325, 0, 0.1095])  # published


def test_half_sitting_stands_flat_on_the_floor(robot):
    data = mujoco.MjData(robot)
    data.qpos[:] = mjcf.half_sitting_qpos(robot)
    mujoco.mj_kinematics(robot, data)
    mujoco.mj_comPos(robot, data)
    for side in ("r_sole", "l_sole"):
        z_axis = data.site(side).xmat.reshape(3, 3)[:, 2]
        assert z_axis[2] == pytest.approx(1.0, abs=1e-9)  # flat
        assert data.site(side).xpos[2] == pytest.approx(-4e-5, abs=1e-6)  # static penetration
    midpoint = (data.site("r_sole").xpos + data.site("l_sole").xpos) / 2
    np.testing.assert_allclose(midpoint[:2], [0, 0], atol=1e-6)
    # Facts sheet: waist about 0.745 m, CoM about 0.78 m above the soles (our CoM
    # estimates put it at 0.768: tolerance 2 cm).
    assert data.xpos[1][2] == pytest.approx(0.745, abs=0.005)
    assert data.subtree_com[1][2] == pytest.approx(0.78, abs=0.02)
    # The CoM is over the support area (between the soles, within their length).
    assert abs(data.subtree_com[1][0]) < 0.05
    assert abs(data.subtree_com[1][1]) < 1e-9
    # ctrl of the keyframe = its joint angles.
    k = mjcf.element_id(robot, "keyframe", names.HALF_SITTING_KEY)
    np.testing.assert_allclose(robot.key_ctrl[k], robot.key_qpos[k][7:])
    assert math.degrees(mjcf.half_sitting_targets(robot)[3]) == pytest.approx(41.25)


def test_unknown_name_lists_the_available_ones(robot):
    with pytest.raises(ModelError) as err:
        mjcf.site_id(robot, "r_sol")
    assert str(err.value).startswith("site 'r_sol' does not exist in the model; available: ")
    assert "r_sole" in str(err.value)
    with pytest.raises(ModelError, match="body 'waist' does not exist"):
        mjcf.body_id(robot, "waist")
