import numpy as np
from scipy.spatial.transform import Rotation

from balance_sim.control.rotations import rotation_exp, rotation_log


def test_rotation_log_matches_scipy_including_near_pi():
    rng = np.random.default_rng(0)
    vecs = list(rng.normal(size=(20, 3)))
    vecs += [
        np.array([1e-9, 0, 0]),
        np.array([0, 0, np.pi - 1e-6]),
        np.array([0.6, -0.8, 0.0]) * (np.pi - 1e-4),
        np.array([0.3, -0.2, 0.1]),
    ]
    for v in vecs:
        if np.linalg.norm(v) > np.pi:
            v = v / np.linalg.norm(v) * (np.pi - 0.1)
        rot = Rotation.from_rotvec(v).as_matrix()
        np.testing.assert_allclose(rotation_log(rot), v, atol=1e-6)


def test_rotation_exp_matches_scipy_and_inverts_the_log():
    rng = np.random.default_rng(8)
    for _ in range(200):
        w = rng.normal(size=3) * 10 ** rng.uniform(-6, 0.4)
        np.testing.assert_allclose(rotation_exp(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-14)
        if np.linalg.norm(w) < np.pi - 1e-2:
            np.testing.assert_allclose(rotation_log(rotation_exp(w)), w, atol=1e-12)
    np.testing.assert_array_equal(rotation_exp(np.zeros(3)), np.eye(3))
    # the identity it adds to is not altered by a caller
    r = rotation_exp(np.array([0.0, 0.0, 0.5]))
    r[:] = 0.0
    np.testing.assert_allclose(rotation_exp(np.array([0.0, 0.0, 1e-3]))[2], [0.0, 0.0, 1.0])
