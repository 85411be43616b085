from __future__ import annotations

import math

import numpy as np
import pytest

from balance_sim.balance.contact import (
    Contact,
    ContactMode,
    frame_from_normal,
    skew,
)
from balance_sim.exceptions import InputError


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(0)
    for _ in range(20):
        v, u = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(skew(v) @ u, np.cross(v, u), atol=1e-14)


@pytest.mark.parametrize(
    ("normal", "x_axis"),
    [([0, 0, 1], [1, 0, 0]), ([-1, 0, 0], [0, 0, 1]), ([0.2, -0.3, 2.0], [1, 1, 0.5])],
)
def test_frame_is_a_rotation_with_z_the_normal_and_x_in_the_surface(normal, x_axis):
    R = frame_from_normal(normal, x_axis)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    np.testing.assert_allclose(R[:, 2], n, atol=1e-12)
    # x is x_axis with its normal component removed
    xa = np.asarray(x_axis, dtype=float)
    tangent = xa - (xa @ n) * n
    np.testing.assert_allclose(R[:, 0], tangent / np.linalg.norm(tangent), atol=1e-12)


def test_wall_hand_frame_matches_the_reading_notes():
    # hand on a wall at +x: normal (-1, 0, 0), length along z, so y = z x x = (0, 1, 0)
    R = frame_from_normal([-1, 0, 0], [0, 0, 1])
    np.testing.assert_allclose(R[:, 1], np.cross(R[:, 2], R[:, 0]), atol=1e-12)
    np.testing.assert_allclose(R[:, 1], [0, 1, 0], atol=1e-12)


def test_corners_are_ccw_about_the_normal_and_at_the_half_sizes():
    c = Contact.from_normal("foot", [0.1, 0.2, 0.0], [0, 0, 1], [0, 1, 0], 0.12, 0.065, 0.5)
    corners = c.corners()
    local = (corners - c.position) @ c.rotation
    np.testing.assert_allclose(np.abs(local[:, 0]), 0.12, atol=1e-12)
    np.testing.assert_allclose(np.abs(local[:, 1]), 0.065, atol=1e-12)
    np.testing.assert_allclose(local[:, 2], 0.0, atol=1e-12)
    # counter-clockwise seen from the normal: positive signed area
    xy = local[:, :2]
    area = 0.5 * sum(
        xy[i, 0] * xy[(i + 1) % 4, 1] - xy[(i + 1) % 4, 0] * xy[i, 1] for i in range(4)
    )
    assert area == pytest.approx(4 * 0.12 * 0.065)


def test_local_and_world_wrench_maps_are_inverse_rotations():
    c = Contact.from_normal("hand", [0.4, -0.2, 1.0], [-1, 0.2, 0.1], [0, 0, 1], 0.1, 0.05, 0.3)
    w = np.arange(6.0)
    W = c.local_to_world() @ w
    np.testing.assert_allclose(c.world_to_local() @ W, w, atol=1e-12)
    np.testing.assert_allclose(W[:3], c.rotation @ w[:3])
    np.testing.assert_allclose(W[3:], c.rotation @ w[3:])


def test_sliding_force_is_on_the_cone_edge_against_the_motion():
    s = np.array([0.0, 0.6, 0.8])
    c = Contact.from_normal(
        "hand",
        [0.45, -0.2, 1.0],
        [-1, 0, 0],
        [0, 0, 1],
        0.1,
        0.05,
        0.1,
        mode=ContactMode.SLIDING,
        normal_force=30.0,
        sliding_direction=s + 0.3 * np.array([-1.0, 0, 0]),  # normal part removed
    )
    np.testing.assert_allclose(c.sliding_direction, s, atol=1e-12)
    f = c.sliding_force()
    assert f is not None
    assert f @ c.normal == pytest.approx(30.0)
    tangential = f - (f @ c.normal) * c.normal
    assert np.linalg.norm(tangential) == pytest.approx(0.1 * 30.0)
    assert tangential @ s == pytest.approx(-3.0)
    local = c.sliding_direction_local
    assert local is not None and math.hypot(*local) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("kwargs", "field", "text"),
    [
        ({"normal": [0, 0, 0]}, "foot.normal", "not all zero"),
        ({"x_axis": [0, 0, 3]}, "foot.x_axis", "parallel"),
        ({"friction": -0.1}, "foot.friction", ">= 0"),
        ({"half_length": math.nan}, "foot.half_length", "finite"),
        ({"normal_force": 10.0}, "foot.normal_force", "must be absent"),
        ({"mode": ContactMode.PRESCRIBED}, "foot.normal_force", "finite number >= 0"),
        (
            {"mode": ContactMode.SLIDING, "normal_force": 10.0},
            "foot.sliding_direction",
            "is required",
        ),
        (
            {"mode": ContactMode.SLIDING, "normal_force": 10.0, "sliding_direction": [0, 0, 1]},
            "foot.sliding_direction",
            "along the normal",
        ),
        ({"sliding_direction": [1, 0, 0]}, "foot.sliding_direction", "only for mode 'sliding'"),
        ({"max_normal_force": -1.0}, "foot.max_normal_force", ">= min_normal_force"),
    ],
)
def test_bad_contacts_raise_input_errors_naming_the_field(kwargs, field, text):
    args = {
        "name": "foot",
        "position": [0, 0, 0],
        "normal": [0, 0, 1],
        "x_axis": [1, 0, 0],
        "half_length": 0.12,
        "half_width": 0.065,
        "friction": 0.5,
    }
    args.update(kwargs)
    with pytest.raises(InputError) as info:
        Contact.from_normal(**args)  # type: ignore[arg-type]
    assert info.value.field == field
    assert text in str(info.value)


def test_with_changes_validates_again():
    c = Contact.from_normal("foot", [0, 0, 0], [0, 0, 1], [1, 0, 0], 0.12, 0.065, 0.5)
    moved = c.with_changes(position=np.array([0.1, 0.0, 0.0]))
    np.testing.assert_allclose(moved.position, [0.1, 0, 0])
    assert c.position[0] == 0.0
    with pytest.raises(InputError, match="friction"):
        c.with_changes(friction=-1.0)


def test_a_rotation_is_accepted_when_numpys_allclose_of_rt_r_and_the_identity_holds():
    rng = np.random.default_rng(5)
    for scale in (0.0, 1e-8, 3e-7, 1e-6, 3e-6, 1e-5, 1e-3):
        for _ in range(50):
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            rot = q + scale * rng.normal(size=(3, 3))
            expected = bool(np.allclose(rot.T @ rot, np.eye(3), atol=1e-6))
            try:
                Contact("c", np.zeros(3), rot, 0.1, 0.1, 0.5)
                accepted = True
            except InputError as exc:
                assert (
                    str(exc)
                    == "'c.rotation': the rotation of contact 'c' must be a 3x3 rotation matrix"
                )
                accepted = False
            assert accepted is expected
    bad = np.eye(3)
    bad[0, 1] = np.nan
    with pytest.raises(InputError, match="must be a 3x3 rotation matrix"):
        Contact("c", np.zeros(3), bad, 0.1, 0.1, 0.5)


_CONTACT_FIELDS = (
    "name",
    "position",
    "rotation",
    "half_length",
    "half_width",
    "friction",
    "mode",
    "normal_force",
    "sliding_direction",
    "min_normal_force",
    "max_normal_force",
    "sliding_direction_local",
)


def _assert_same_contact(a: Contact, b: Contact) -> None:
    for name in _CONTACT_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=name)
            assert np.asarray(x).dtype == np.asarray(y).dtype, name
        else:
            assert x == y and type(x) is type(y), (name, x, y)


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_moved_equals_a_freshly_validated_contact():
    rng = np.random.default_rng(11)
    palm = Contact(
        "hand", np.zeros(3), np.eye(3), 0.05, 0.04, 0.7, mode="prescribed", normal_force=0.0
    )
    foot = Contact(
        "foot", np.zeros(3), np.eye(3), 0.1, 0.05, 0.8, min_normal_force=5.0, max_normal_force=900.0
    )
    for _ in range(50):
        pos, rot = rng.normal(size=3), _random_rotation(rng)
        fn = float(rng.uniform(0.0, 100.0))
        moved = palm.moved(pos, rot, fn)
        _assert_same_contact(moved, palm.with_changes(position=pos, rotation=rot, normal_force=fn))
        # copies: the caller's arrays may change afterwards
        assert moved.position is not pos and moved.rotation is not rot
        pos[0] += 1.0
        assert moved.position[0] != pos[0]
        _assert_same_contact(
            foot.moved(pos, rot, None), foot.with_changes(position=pos, rotation=rot)
        )
    # a sliding contact takes the full validation (its direction follows the frame)
    slide = palm.with_changes(mode="sliding", sliding_direction=np.array([1.0, 0.0, 0.0]))
    rot = _random_rotation(rng)
    _assert_same_contact(
        slide.moved(np.ones(3), rot, 3.0),
        slide.with_changes(position=np.ones(3), rotation=rot, normal_force=3.0),
    )


def test_moved_rejects_what_the_validation_rejects():
    palm = Contact(
        "hand", np.zeros(3), np.eye(3), 0.05, 0.04, 0.7, mode="prescribed", normal_force=0.0
    )
    with pytest.raises(InputError, match="position of contact 'hand'"):
        palm.moved(np.array([0.0, math.nan, 0.0]), np.eye(3), 1.0)
    with pytest.raises(InputError, match="rotation of contact 'hand'"):
        palm.moved(np.zeros(3), 2.0 * np.eye(3), 1.0)
    with pytest.raises(InputError, match="rotation of contact 'hand'"):
        palm.moved(np.zeros(3), np.eye(2), 1.0)
    with pytest.raises(InputError, match="normal_force must be a finite number >= 0"):
        palm.moved(np.zeros(3), np.eye(3), -1.0)
    with pytest.raises(InputError, match="normal_force must be a finite number >= 0"):
        palm.moved(np.zeros(3), np.eye(3), None)
    foot = Contact("foot", np.zeros(3), np.eye(3), 0.1, 0.05, 0.8)
    with pytest.raises(InputError, match="normal_force must be absent"):
        foot.moved(np.zeros(3), np.eye(3), 10.0)


def test_with_normal_force_equals_a_freshly_validated_contact():
    palm = Contact(
        "hand", np.ones(3), np.eye(3), 0.05, 0.04, 0.7, mode="prescribed", normal_force=40.0
    )
    lower = palm.with_normal_force(25)
    _assert_same_contact(lower, palm.with_changes(normal_force=25.0))
    assert lower.rotation is palm.rotation  # the geometry is shared, not copied
    slide = palm.with_changes(mode="sliding", sliding_direction=np.array([0.0, 1.0, 0.0]))
    _assert_same_contact(slide.with_normal_force(7.0), slide.with_changes(normal_force=7.0))
    with pytest.raises(InputError, match="normal_force must be a finite number >= 0"):
        palm.with_normal_force(math.inf)
    foot = Contact("foot", np.zeros(3), np.eye(3), 0.1, 0.05, 0.8)
    with pytest.raises(InputError, match="normal_force must be absent"):
        foot.with_normal_force(10.0)
