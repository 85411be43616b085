"""The kernels' rotation conversions against scipy, through every branch of Shepperd's method.

The estimators themselves are checked through the observers
(tests/robot/test_observer.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.robot.observer_kernel import quat_to_rot9, rot9_to_quat

TOL = 1e-12


def random_quats(n: int, seed: int) -> list[np.ndarray]:
    """Random quaternions (w, x, y, z), and some near and at each branch's extreme.

    Shepperd's method picks the largest of trace, r00, r11, r22: near the
    identity and near a half-turn about each axis, and the exact ties of a
    half-turn about a diagonal.
    """
    rng = np.random.default_rng(seed)
    quats = list(rng.normal(size=(n, 4)))
    for axis in range(4):
        q = np.zeros(4)
        q[axis] = 1.0
        quats += [q + 1e-3 * rng.normal(size=4), q]
    quats.append(np.array([0.0, 1.0, 1.0, 0.0]))
    return quats


def scipy_matrix(quat: np.ndarray) -> np.ndarray:
    return Rotation.from_quat(quat, scalar_first=True).as_matrix()


@pytest.mark.parametrize("scale", [1.0, 3.7])
def test_quat_to_rot9_is_the_rotation_of_the_normalised_quaternion(scale):
    for q in random_quats(200, seed=0):
        rot = np.array(quat_to_rot9(*(scale * q).tolist())).reshape(3, 3)
        np.testing.assert_allclose(rot, scipy_matrix(q), rtol=0, atol=TOL)


def test_rot9_to_quat_is_the_unit_quaternion_with_w_nonnegative():
    for q in random_quats(200, seed=1):
        rot = scipy_matrix(q)
        got = np.array(rot9_to_quat(tuple(rot.ravel().tolist())))
        assert got[0] >= 0.0
        assert np.linalg.norm(got) == pytest.approx(1.0, abs=TOL)
        np.testing.assert_allclose(scipy_matrix(got), rot, rtol=0, atol=TOL)
        # q and -q are one rotation: the result is the one with w >= 0
        unit = q / np.linalg.norm(q)
        sign = 1.0 if float(np.dot(got, unit)) >= 0.0 else -1.0
        np.testing.assert_allclose(got, sign * unit, rtol=0, atol=1e-9)
