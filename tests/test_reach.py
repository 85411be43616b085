"""The reach check: a palm target the arm cannot reach from the standing posture."""

import mujoco
import numpy as np
import pytest

from balance_sim import reach


def test_the_shipped_press_points_are_reached():
    # push_wall (wall 0.5 m, palm y -0.2 m at 1.1 m) and wipe's first stroke start (y -0.4 m)
    assert reach.reaches("hrp4", "r_palm", 0.5, -0.2, 1.1)
    assert reach.reaches("hrp4", "r_palm", 0.5, -0.4, 1.1)


def test_the_reached_pose_is_on_the_target_with_the_palm_flat_and_in_the_limits():
    arm = reach._arm("hrp4", "r_palm")
    target = np.array([0.5, -0.2, 1.1])
    assert arm.reaches(target)
    m, d = arm.model, arm.data
    mujoco.mj_kinematics(m, d)
    assert np.linalg.norm(d.site_xpos[arm.site] - target) < reach.POSITION_TOL
    normal = d.site_xmat[arm.site].reshape(3, 3)[:, 2]
    assert np.degrees(np.arccos(-normal[0])) < reach.ANGLE_TOL_DEG
    q = d.qpos[arm.qadr]
    assert np.all(q >= arm.lo - 1e-12) and np.all(q <= arm.hi + 1e-12)
    others = np.setdiff1d(np.arange(7, m.nq), arm.qadr)
    assert np.array_equal(d.qpos[others], arm.q0[others])  # only the arm moved


def test_the_reachable_range_brackets_its_edges():
    r = reach.reach_range("hrp4", "r_palm", -0.2, 1.1)
    assert r.nearest is not None and r.farthest is not None
    assert r.nearest < 0.5 < r.farthest
    assert reach.reaches("hrp4", "r_palm", r.farthest, -0.2, 1.1)
    assert not reach.reaches("hrp4", "r_palm", r.farthest + 2 * reach._RESOLUTION, -0.2, 1.1)
    assert not reach.reaches("hrp4", "r_palm", 0.9, -0.2, 1.1)  # issue 16's lunge


def test_the_left_arm_mirrors_the_right():
    right = reach.reach_range("hrp4", "r_palm", -0.2, 1.1)
    left = reach.reach_range("hrp4", "l_palm", 0.2, 1.1)
    assert left.farthest == pytest.approx(right.farthest, abs=2 * reach._RESOLUTION)


def test_a_height_out_of_reach_has_no_range():
    r = reach.reach_range("hrp4", "r_palm", -0.2, 3.0)
    assert r.nearest is None and r.farthest is None
