"""Initial stance with the feet apart."""

import mujoco
import numpy as np
import pytest

from balance_sim.control.stance import stance_qpos
from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.robots import hrp4
from balance_sim.robot.robots.hrp4 import HRP4


@pytest.fixture(scope="module")
def model():
    return mjcf.load_model(hrp4.ROBOT_XML)


def test_soles_are_flat_on_the_floor_and_apart(model):
    d = mujoco.MjData(model)
    d.qpos[:] = mjcf.standing_qpos(model, HRP4)
    mujoco.mj_forward(model, d)
    ids = [mjcf.site_id(model, s) for s in ("r_sole", "l_sole")]
    z0 = [float(d.site_xpos[i][2]) for i in ids]
    d.qpos[:] = stance_qpos(model, HRP4, 0.45)
    mujoco.mj_forward(model, d)
    (pr, pl) = (d.site_xpos[i] for i in ids)
    assert pl[1] - pr[1] == pytest.approx(0.45, abs=1e-6)
    for i, z in zip(ids, z0, strict=True):
        assert d.site_xpos[i][2] == pytest.approx(z, abs=1e-6)
        assert d.site_xmat[i].reshape(3, 3)[2, 2] == pytest.approx(1.0, abs=1e-9)
    # the waist stays centred and upright
    base = mjcf.body_id(model, HRP4.base_body)
    assert d.xpos[base][1] == pytest.approx(0.0, abs=1e-6)
    assert d.xmat[base].reshape(3, 3)[2, 2] == pytest.approx(1.0, abs=1e-6)


def test_out_of_reach_names_the_field(model):
    with pytest.raises(InputError, match=r"stance\.feet_width"):
        stance_qpos(model, HRP4, 1.5, iterations=50)


@pytest.mark.parametrize("slope", [10.0, -10.0])
def test_on_a_slope_the_soles_lie_flat_on_it_the_waist_upright(model, slope):
    d = mujoco.MjData(model)
    d.qpos[:] = stance_qpos(model, HRP4, None, slope)
    mujoco.mj_forward(model, d)
    a = np.radians(slope)
    for s in ("r_sole", "l_sole"):
        i = mjcf.site_id(model, s)
        x, _, z = d.site_xpos[i]
        assert z == pytest.approx(x * np.tan(a), abs=1e-4)  # on z = x tan a (keyframe: -40 um)
        normal = d.site_xmat[i].reshape(3, 3)[:, 2]
        np.testing.assert_allclose(normal, [-np.sin(a), 0.0, np.cos(a)], atol=1e-6)
    base = mjcf.body_id(model, HRP4.base_body)
    assert d.xmat[base].reshape(3, 3)[2, 2] == pytest.approx(1.0, abs=1e-6)
    # within the joint ranges (the IK's limits); the ankles more than 20 deg inside
    lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    q = d.qpos[7:]
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    for name in ("R_ANKLE_P", "L_ANKLE_P"):
        j = model.joint(name)
        angle = d.qpos[j.qposadr[0]]
        assert min(angle - j.range[0], j.range[1] - angle) > np.radians(20.0)
