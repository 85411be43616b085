"""The Unitree G1 description: pads, frames, standing on its servos, F/T at rest, reach."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from balance_sim.robot.robots import g1

G = 9.81
STAND_TIME = 3.0

#: Palm orientation on a wall whose normal into the robot is -x (the
#: controller's): palm z = -x, palm x = up, y = z x x = +y.
WALL_PALM = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
#: The reach reported for the push-wall: the palm on a wall 0.40 m ahead of
#: the soles' midpoint, 0.95 m high, 0.15 m to the side of the mid-plane.
REACH = (0.40, 0.15, 0.95)


@pytest.fixture(scope="module")
def scene() -> mujoco.MjModel:
    return g1.scene_spec().compile()


def at_stand(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    return data


def test_the_actuated_joints_are_the_g1s_29(scene):
    assert len(g1.JOINTS) == 29
    assert scene.nu == 29
    assert not any("_hand_" in scene.joint(j).name for j in range(scene.njnt))


def test_pads_are_where_the_module_says(scene):
    data = at_stand(scene)
    for s in ("r_sole", "l_sole", "r_palm", "l_palm"):
        site = scene.site(s).id
        geom = scene.geom(f"{s}_geom").id
        rot = data.site_xmat[site].reshape(3, 3)
        # the box is in the site's frame, its face on the site: centre at +t/2 along z
        centre = rot.T @ (data.geom_xpos[geom] - data.site_xpos[site])
        np.testing.assert_allclose(centre, [0.0, 0.0, g1.PAD_THICKNESS / 2], atol=1e-12)
        # the F/T site is on the pad's other face, in the same frame
        ft = scene.site(f"{s}_ft").id
        np.testing.assert_allclose(
            rot.T @ (data.site_xpos[ft] - data.site_xpos[site]),
            [0, 0, g1.PAD_THICKNESS],
            atol=1e-12,
        )
        np.testing.assert_allclose(data.site_xmat[ft], data.site_xmat[site], atol=1e-12)
    half = scene.geom_size[scene.geom("r_sole_geom").id]
    np.testing.assert_allclose(half[:2], g1.SOLE_HALF)
    np.testing.assert_allclose(scene.geom_size[scene.geom("r_palm_geom").id][:2], g1.PALM_HALF)


def test_sole_centres_are_the_feet_separation_apart(scene):
    data = at_stand(scene)
    right, left = (data.site_xpos[scene.site(s).id] for s in ("r_sole", "l_sole"))
    assert left[1] - right[1] == pytest.approx(0.2370, abs=5e-4)
    assert left[0] == pytest.approx(right[0], abs=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_a_push_along_the_palm_normal_loads_no_wrist_joint(scene, seed):
    """The palm pad is centred on the wrist-yaw link's axis: a normal push loads neither the
    wrist pitch nor the wrist yaw (5 N m servos), whatever the arm's angles."""
    rng = np.random.default_rng(seed)
    data = at_stand(scene)
    for joints in (g1.RIGHT_ARM, g1.LEFT_ARM):
        for j in joints:
            jid = scene.joint(j).id
            data.qpos[scene.jnt_qposadr[jid]] = rng.uniform(*scene.jnt_range[jid])
    mujoco.mj_kinematics(scene, data)
    mujoco.mj_comPos(scene, data)
    for palm, joints in (("r_palm", g1.RIGHT_ARM), ("l_palm", g1.LEFT_ARM)):
        site = scene.site(palm).id
        jp = np.zeros((3, scene.nv))
        mujoco.mj_jacSite(scene, data, jp, None, site)
        force = 60.0 * data.site_xmat[site].reshape(3, 3)[:, 2]  # the wall's push, N
        torque = {j: jp[:, scene.jnt_dofadr[scene.joint(j).id]] @ force for j in joints}
        for wrist in joints[-2:]:  # wrist pitch, wrist yaw
            assert abs(torque[wrist]) < 1e-9
        assert abs(torque[joints[3]]) > 0.1  # the elbow carries it


@pytest.fixture(scope="module")
def stood(scene) -> tuple[mujoco.MjData, dict[str, float]]:
    """Stand STAND_TIME s at the world's 2 ms step, the servos holding the standing key."""
    assert scene.opt.timestep == 0.002
    data = at_stand(scene)
    com0 = data.subtree_com[1].copy()
    soles0 = {s: data.site_xpos[scene.site(s).id].copy() for s in ("r_sole", "l_sole")}
    tilt = 0.0
    for _ in range(round(STAND_TIME / scene.opt.timestep)):
        mujoco.mj_step(scene, data)
        tilt = max(tilt, float(np.degrees(np.arccos(min(1.0, data.xmat[1][8])))))
    slip = max(
        float(np.linalg.norm(data.site_xpos[scene.site(s).id, :2] - p[:2]))
        for s, p in soles0.items()
    )
    figures = {
        "com_drift": float(np.linalg.norm(data.subtree_com[1] - com0)),
        "tilt_deg": tilt,
        "slip": slip,
        "sag": float(np.abs(data.qpos[7:] - data.ctrl).max()),
    }
    return data, figures


@pytest.mark.slow
def test_the_g1_stands_on_its_servos(scene, stood):
    data, figures = stood
    assert int(data.warning.number.sum()) == 0
    assert figures["com_drift"] < 2e-3  # m; 1.3 mm measured, the servos' settling
    assert figures["tilt_deg"] < 0.5  # 0.29 deg measured
    assert figures["slip"] < 1e-5  # m
    assert figures["sag"] < 5e-3  # rad; the knees', 0.004 at kp 3000


@pytest.mark.slow
def test_the_feet_sensors_weigh_the_robot_at_rest(scene, stood):
    """Ground reaction = -R f_sensor + the pad's weight, summed over the soles = m g."""
    data, _ = stood
    total = np.zeros(3)
    for s in ("r_sole", "l_sole"):
        ft = scene.site(f"{s}_ft").id
        f = data.sensordata[scene.sensor(f"{s}_ft_force").adr[0] :][:3]
        pad = scene.site_bodyid[ft]
        total += -data.site_xmat[ft].reshape(3, 3) @ f + [0, 0, scene.body_subtreemass[pad] * G]
    weight = float(scene.body_subtreemass[1]) * G
    assert total[2] == pytest.approx(weight, rel=0.01)
    assert np.linalg.norm(total[:2]) < 0.01 * weight


def reach(
    model: mujoco.MjModel, palm: str, arm: tuple[str, ...], target: np.ndarray
) -> mujoco.MjData:
    """Damped least squares on the arm alone (base and legs at the standing key).

    The wall distance grows from 0.2 m to the target's in 2 cm steps, each
    solve starting from the last, the arm seeded forward.
    """
    data = at_stand(model)
    qadr = np.array([model.joint(j).qposadr[0] for j in arm])
    vadr = np.array([model.joint(j).dofadr[0] for j in arm])
    lo, hi = (np.array([model.joint(j).range[k] for j in arm]) for k in (0, 1))
    data.qpos[qadr] = [-1.2, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0]
    site = model.site(palm).id
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    want = np.zeros(4)
    mujoco.mju_mat2Quat(want, WALL_PALM.flatten())
    for x in [*np.arange(0.2, target[0], 0.02), target[0]]:
        goal = np.array([x, *target[1:]])
        for _ in range(300):
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            rot = data.site_xmat[site].reshape(3, 3)
            have, turn = np.zeros(4), np.zeros(3)
            mujoco.mju_mat2Quat(have, rot.flatten())
            mujoco.mju_subQuat(turn, want, have)
            err = np.concatenate([goal - data.site_xpos[site], rot @ turn])
            mujoco.mj_jacSite(model, data, jp, jr, site)
            jac = np.vstack([jp, jr])[:, vadr]
            step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
            data.qpos[qadr] = np.clip(data.qpos[qadr] + step, lo, hi)
    mujoco.mj_kinematics(model, data)
    return data


@pytest.mark.parametrize(("palm", "side"), [("r_palm", -1.0), ("l_palm", 1.0)])
def test_the_standing_palm_reaches_the_wall(scene, palm, side):
    arm = g1.RIGHT_ARM if palm == "r_palm" else g1.LEFT_ARM
    target = np.array([REACH[0], side * REACH[1], REACH[2]])
    data = reach(scene, palm, arm, target)
    site = scene.site(palm).id
    np.testing.assert_allclose(data.site_xpos[site], target, atol=1e-6)
    np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), WALL_PALM, atol=1e-6)
    for j in arm:
        lo, hi = scene.joint(j).range
        assert lo <= data.qpos[scene.joint(j).qposadr[0]] <= hi


def frame_error(want: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Rotation from ``rot`` to ``want`` as a world-axes rotation vector."""
    qw, qh, turn = np.zeros(4), np.zeros(4), np.zeros(3)
    mujoco.mju_mat2Quat(qw, want.flatten())
    mujoco.mju_mat2Quat(qh, rot.flatten())
    mujoco.mju_subQuat(turn, qw, qh)
    return rot @ turn


def test_the_legs_move_the_com_forward_with_the_feet_flat(scene):
    """From the standing key, the legs alone (base free, pelvis upright, soles fixed)
    put the CoM 0.16 m ahead: past the h F / (m g) of a 55 N push at 0.95 m."""
    data = at_stand(scene)
    legs = [j for j in g1.JOINTS if any(k in j for k in ("hip", "knee", "ankle"))]
    dofs = [*range(6), *(scene.joint(j).dofadr[0] for j in legs)]
    soles = {
        s: (
            data.site_xpos[scene.site(s).id].copy(),
            data.site_xmat[scene.site(s).id].reshape(3, 3).copy(),
        )
        for s in ("r_sole", "l_sole")
    }
    target = data.subtree_com[1, :2] + [0.16, 0.0]
    jp, jr, jc = np.zeros((3, scene.nv)), np.zeros((3, scene.nv)), np.zeros((3, scene.nv))
    for _ in range(200):
        mujoco.mj_kinematics(scene, data)
        mujoco.mj_comPos(scene, data)
        rows, errs = [], []
        for s, (pos, rot) in soles.items():
            site = scene.site(s).id
            mujoco.mj_jacSite(scene, data, jp, jr, site)
            rows += [jp.copy(), jr.copy()]
            errs += [
                pos - data.site_xpos[site],
                frame_error(rot, data.site_xmat[site].reshape(3, 3)),
            ]
        mujoco.mj_jacSubtreeCom(scene, data, jc, 1)
        rows.append(jc[:2].copy())
        errs.append(target - data.subtree_com[1, :2])
        mujoco.mj_jacBody(scene, data, None, jr, 1)
        rows.append(jr.copy())
        errs.append(frame_error(np.eye(3), data.xmat[1].reshape(3, 3)))
        jac, err = np.vstack(rows)[:, dofs], np.concatenate(errs)
        dv = np.zeros(scene.nv)
        dv[dofs] = jac.T @ np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(len(err)), err)
        mujoco.mj_integratePos(scene, data.qpos, dv, 1.0)
    assert np.abs(err).max() < 1e-9
    for j in legs:
        lo, hi = scene.joint(j).range
        assert lo < data.qpos[scene.joint(j).qposadr[0]] < hi
