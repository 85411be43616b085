"""The plain-float rotation helpers against numpy, and the numpy helpers' conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_sim.robot.pose import (
    Pose,
    cross3,
    mat_mul9,
    mat_vec9,
    matrix_to_quat_wxyz,
    quat_to_rot9,
    quat_wxyz_to_matrix,
    rot9_to_quat,
    rot_z,
    rot_z9,
    with_yaw,
    yaw_of,
)

TOL = 1e-12


def reference_matrix(quat):
    """Rotation of a quaternion (w, x, y, z) as the product of its Rodrigues terms."""
    q = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    w, v = q[0], q[1:]
    skew = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + 2.0 * w * skew + 2.0 * skew @ skew


def random_quats(n, seed=0):
    rng = np.random.default_rng(seed)
    quats = list(rng.normal(size=(n, 4)))
    # Each branch of Shepperd's method: near the identity and near a half-turn
    # about each axis (the largest diagonal term picks the branch), and the
    # exact ties of a half-turn about a diagonal.
    for axis in range(4):
        q = np.zeros(4)
        q[axis] = 1.0
        quats.append(q + 1e-3 * rng.normal(size=4))
        quats.append(q)
    quats.append(np.array([0.0, 1.0, 1.0, 0.0]))
    return quats


@pytest.mark.parametrize("scale", [1.0, 3.7])
def test_quat_to_rot9_is_the_rotation_of_the_normalised_quaternion(scale):
    for q in random_quats(200):
        rot = np.array(quat_to_rot9(*(scale * q))).reshape(3, 3)
        np.testing.assert_allclose(rot, reference_matrix(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(quat_wxyz_to_matrix(scale * q), rot, rtol=0, atol=0)


def test_rot9_to_quat_inverts_quat_to_rot9_with_w_nonnegative():
    for q in random_quats(200, seed=1):
        unit = q / np.linalg.norm(q)
        got = np.array(rot9_to_quat(quat_to_rot9(*unit)))
        assert got[0] >= 0.0
        assert np.linalg.norm(got) == pytest.approx(1.0, abs=TOL)
        # q and -q are the same rotation: compare up to the sign
        sign = 1.0 if float(np.dot(got, unit)) >= 0.0 else -1.0
        np.testing.assert_allclose(got, sign * unit, rtol=0, atol=1e-9)
        # and exactly the same rotation back
        np.testing.assert_allclose(reference_matrix(got), reference_matrix(unit), rtol=0, atol=TOL)
        rot = reference_matrix(unit)
        np.testing.assert_array_equal(matrix_to_quat_wxyz(rot), rot9_to_quat(rot.ravel()))


def test_products_equal_numpy():
    rng = np.random.default_rng(2)
    for _ in range(100):
        a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        v, u = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(
            np.array(mat_mul9(a.ravel(), b.ravel())).reshape(3, 3), a @ b, rtol=0, atol=TOL
        )
        np.testing.assert_allclose(mat_vec9(a.ravel(), v), a @ v, rtol=0, atol=TOL)
        np.testing.assert_allclose(cross3(v, u), np.cross(v, u), rtol=0, atol=TOL)


def test_yaw_helpers():
    for angle in (-3.0, -0.4, 0.0, 1.2, 3.1):
        rz = np.array(rot_z9(angle)).reshape(3, 3)
        np.testing.assert_array_equal(rot_z(angle), rz)
        assert rz @ np.array([1.0, 0.0, 0.0]) == pytest.approx(
            [math.cos(angle), math.sin(angle), 0]
        )
        assert yaw_of(rz) == pytest.approx(angle, abs=TOL)
    # with_yaw keeps the tilt: the world vertical seen in the frame does not change
    tilted = reference_matrix([0.9, 0.2, -0.3, 0.4])
    turned = with_yaw(tilted, 2.0)
    assert yaw_of(turned) == pytest.approx(2.0, abs=TOL)
    np.testing.assert_allclose(turned.T[:, 2], tilted.T[:, 2], rtol=0, atol=TOL)


def test_make_is_the_dataclass_constructor():
    import dataclasses

    p, r = np.array([1.0, 2.0, 3.0]), rot_z(0.3)
    fast, plain = Pose.make(p, r), Pose(p, r)
    assert type(fast) is Pose
    assert fast.position is p and fast.rotation is r
    assert [f.name for f in dataclasses.fields(fast)] == ["position", "rotation"]
    assert repr(fast) == repr(plain)
    np.testing.assert_array_equal((fast @ plain).position, (plain @ plain).position)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.position = p  # type: ignore[misc]
