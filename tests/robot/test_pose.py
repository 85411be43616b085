"""Pose algebra against homogeneous matrices; the heading helpers against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.robot.pose import Pose, rot_z, yaw_of

TOL = 1e-12


def random_pose(rng: np.random.Generator) -> Pose:
    return Pose(rng.normal(size=3), Rotation.random(random_state=rng).as_matrix())


def homogeneous(p: Pose) -> np.ndarray:
    h = np.eye(4)
    h[:3, :3], h[:3, 3] = p.rotation, p.position
    return h


def test_compose_inverse_and_apply_are_the_homogeneous_matrices():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b = random_pose(rng), random_pose(rng)
        x = rng.normal(size=3)
        np.testing.assert_allclose(
            homogeneous(a @ b), homogeneous(a) @ homogeneous(b), rtol=0, atol=TOL
        )
        np.testing.assert_allclose(
            homogeneous(a.inverse()), np.linalg.inv(homogeneous(a)), rtol=0, atol=TOL
        )
        np.testing.assert_allclose(a.apply(x), (homogeneous(a) @ [*x, 1.0])[:3], rtol=0, atol=TOL)


def test_is_valid_rejects_non_rotations_and_non_finite_values():
    rng = np.random.default_rng(1)
    good = random_pose(rng)
    assert good.is_valid()
    mirror = good.rotation @ np.diag([1.0, 1.0, -1.0])  # orthonormal, det -1
    assert not Pose(good.position, mirror).is_valid()
    assert not Pose(good.position, 1.01 * good.rotation).is_valid()
    assert not Pose(np.array([0.0, np.nan, 0.0]), good.rotation).is_valid()
    assert not Pose(good.position, np.full((3, 3), np.inf)).is_valid()


@pytest.mark.parametrize("angle", [-3.0, -0.4, 0.0, 1.2, 3.1])
def test_rot_z_is_scipys_rotation_about_z(angle):
    expected = Rotation.from_euler("z", angle).as_matrix()
    np.testing.assert_allclose(rot_z(angle), expected, rtol=0, atol=TOL)


def test_yaw_of_is_the_first_angle_of_the_zyx_decomposition():
    rng = np.random.default_rng(2)
    for _ in range(100):
        yaw, pitch, roll = rng.uniform(-3.1, 3.1), rng.uniform(-1.4, 1.4), rng.uniform(-3.1, 3.1)
        rot = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
        assert yaw_of(rot) == pytest.approx(yaw, abs=1e-9)
        # a rotation about the vertical adds to the heading
        turned = yaw_of(rot_z(0.5) @ rot)
        assert np.angle(np.exp(1j * (turned - yaw - 0.5))) == pytest.approx(0.0, abs=1e-9)
