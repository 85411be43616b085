"""Scene building with MjSpec: wall placement, friction, options."""

import mujoco
import numpy as np
import pytest

from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.sim.scene import SceneConfig, build_model


def wall_face_x(model: mujoco.MjModel) -> float:
    g = mjcf.geom_id(model, "wall")
    return float(model.geom_pos[g, 0] - model.geom_size[g, 0])


@pytest.mark.parametrize("distance", [0.3, 0.62, 1.5])
def test_wall_face_is_where_the_config_says(distance):
    model = build_model(HRP4, SceneConfig(wall_distance=distance))
    assert wall_face_x(model) == pytest.approx(distance, abs=1e-12)
    g = mjcf.geom_id(model, "wall")
    # Vertical wall facing the robot: axis-aligned box, reaching the floor.
    np.testing.assert_allclose(model.geom_quat[g], [1, 0, 0, 0])
    assert model.geom_pos[g, 2] - model.geom_size[g, 2] == pytest.approx(0.0)
    assert model.body(1).name == HRP4.base_body


def test_no_wall():
    model = build_model(HRP4, SceneConfig(wall_distance=None))
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall") == -1
    assert model.body(1).name == HRP4.base_body


def test_frictions_and_stiffness_reach_the_contacts():
    cfg = SceneConfig(floor_friction=0.7, wall_friction=0.25, floor_timeconst=0.006)
    model = build_model(HRP4, cfg)
    assert model.geom_friction[mjcf.geom_id(model, "wall"), 0] == 0.25
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert data.ncon >= 8  # four corners per sole
    for c in data.contact[: data.ncon]:
        # The floor's priority makes its settings those of the contact.
        assert c.friction[0] == pytest.approx(0.7)
        np.testing.assert_allclose(c.solref, [0.006, 1.0])


def test_options_that_keep_the_soles_still():
    model = build_model(HRP4)
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == pytest.approx(100.0)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    # The floor is stiffer than MuJoCo's default contact (0.02 s).
    assert model.geom_solref[mjcf.geom_id(model, "floor"), 0] == pytest.approx(0.005)


@pytest.mark.parametrize(
    ("cfg", "field"),
    [
        (SceneConfig(wall_distance=-0.2), "scene.wall_distance"),
        (SceneConfig(floor_friction=float("nan")), "scene.floor_friction"),
        (SceneConfig(wall_friction=-1.0), "scene.wall_friction"),
        (SceneConfig(timestep=0.05), "scene.timestep"),
        (SceneConfig(floor_timeconst=0.003), "scene.floor_timeconst"),
    ],
)
def test_bad_settings_name_the_field(cfg, field):
    with pytest.raises(InputError) as err:
        build_model(HRP4, cfg)
    assert str(err.value).startswith(f"'{field}': must be a number in [")


@pytest.mark.parametrize("slope", [10.0, -7.5])
def test_the_floor_slope_turns_the_floor_about_y(slope):
    model = build_model(HRP4, SceneConfig(floor_slope_deg=slope))
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    g = mjcf.geom_id(model, "floor")
    a = np.radians(slope)
    normal = d.geom_xmat[g].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(normal, [-np.sin(a), 0.0, np.cos(a)], atol=1e-12)
    np.testing.assert_allclose(d.geom_xpos[g], 0.0, atol=1e-15)


def test_a_slope_out_of_range_is_named():
    with pytest.raises(InputError, match=r"must be a number in \[-15, 15\], got 20"):
        build_model(HRP4, SceneConfig(floor_slope_deg=20.0))
