"""The balance layer's contacts from the observed frames: soles on the floor, the palm."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from balance_sim.balance.contact import ContactMode
from balance_sim.control.contact_set import FOOT_MOVE_TOL, ContactSet, Slide
from balance_sim.control.hand import WALL_PALM_ROTATION
from balance_sim.control.spec import ContactSpec

FEET = {
    "r_sole": ContactSpec(name="right_foot", site="r_sole", half_length=0.12, half_width=0.069,
                          friction=0.5, min_normal_force=1.0, max_normal_force=500.0),
    "l_sole": ContactSpec(name="left_foot", site="l_sole", half_length=0.12, half_width=0.069,
                          friction=0.5),
}  # fmt: skip
PALM = ContactSpec(
    name="right_hand", site="r_palm", half_length=0.04, half_width=0.03, friction=0.3
)


def _state(right, left, palm=(0.5, -0.2, 1.1), yaw=0.0, tilt=0.0):
    """A stand-in for RobotState: only the frames the contact set reads."""
    sole = Rotation.from_euler("zx", [yaw, tilt]).as_matrix()
    frame = SimpleNamespace
    return SimpleNamespace(
        frames={
            "r_sole": frame(position=np.array(right, float), rotation=sole),
            "l_sole": frame(position=np.array(left, float), rotation=np.eye(3)),
            "r_palm": frame(position=np.array(palm, float), rotation=WALL_PALM_ROTATION),
        }
    )


def test_soles_lie_flat_on_the_floor_at_their_observed_place_and_heading():
    cs = ContactSet(FEET, {"r_palm": PALM})
    cs.reset(_state([0.0, -0.08, 0.002], [0.0, 0.08, 0.004]))
    assert cs.floor_z == pytest.approx(0.003)
    # the right sole observed 2 mm higher, turned by 0.1 rad and tilted by 0.01 rad
    right, left = cs.feet(_state([0.01, -0.09, 0.005], [0.0, 0.08, 0.004], yaw=0.1, tilt=0.01))
    np.testing.assert_allclose(right.position, [0.01, -0.09, 0.003])
    np.testing.assert_allclose(right.rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-15)  # flat
    heading = np.arctan2(right.rotation[1, 0], right.rotation[0, 0])
    assert heading == pytest.approx(0.1, abs=1e-4)  # (the tilt moves the heading by 5e-6 rad)
    assert right.mode is ContactMode.FIXED and (right.name, left.name) == (
        "right_foot",
        "left_foot",
    )
    assert (right.min_normal_force, right.max_normal_force) == (1.0, 500.0)
    assert (right.half_length, right.half_width, right.friction) == (0.12, 0.069, 0.5)


def test_a_sole_keeps_its_contact_until_it_moves_by_the_tolerance():
    cs = ContactSet(FEET, {"r_palm": PALM})
    start = _state([0.0, -0.08, 0.0], [0.0, 0.08, 0.0])
    cs.reset(start)
    first = cs.feet(start)
    tol_p, tol_r = FOOT_MOVE_TOL
    near = cs.feet(_state([0.9 * tol_p, -0.08, 0.0], [0.0, 0.08, 0.0], yaw=0.9 * tol_r))
    assert near[0] is first[0] and near[1] is first[1]  # the very same contacts
    far = cs.feet(_state([1.1 * tol_p, -0.08, 0.0], [0.0, 0.08, 0.0]))
    assert far[0] is not first[0] and far[1] is first[1]
    assert far[0].position[0] == pytest.approx(1.1 * tol_p)
    turned = cs.feet(_state([1.1 * tol_p, -0.08, 0.0], [0.0, 0.08, 0.0], yaw=1.1 * tol_r))
    assert turned[0] is not far[0]


def test_the_hand_is_prescribed_or_slides_against_its_velocity():
    cs = ContactSet(FEET, {"r_palm": PALM})
    state = _state([0.0, -0.08, 0.0], [0.0, 0.08, 0.0])
    pressed = cs.hand("r_palm", state, 30.0)
    assert pressed.mode is ContactMode.PRESCRIBED and pressed.normal_force == 30.0
    assert pressed.friction == 0.3
    np.testing.assert_array_equal(pressed.position, [0.5, -0.2, 1.1])
    slide = Slide(velocity=np.array([0.0, -0.1, 0.0]), friction=0.25, min_speed=0.01)
    sliding = cs.hand("r_palm", state, 30.0, slide)
    assert sliding.mode is ContactMode.SLIDING and sliding.friction == 0.25
    np.testing.assert_allclose(sliding.sliding_direction, [0.0, -1.0, 0.0])
    slow = Slide(velocity=np.array([0.0, 0.005, 0.0]), friction=0.25, min_speed=0.01)
    assert cs.hand("r_palm", state, 30.0, slow).mode is ContactMode.PRESCRIBED


def _sloped_state(slope_deg, right=(0.0, -0.08), left=(0.0, 0.08)):
    """Both soles flat on the plane z = x tan a (rising towards +x), heading +x."""
    a = np.radians(slope_deg)
    sole = Rotation.from_euler("y", -a).as_matrix()
    frame = SimpleNamespace
    return SimpleNamespace(
        frames={
            site: frame(position=np.array([x, y, x * np.tan(a)]), rotation=sole)
            for site, (x, y) in (("r_sole", right), ("l_sole", left))
        }
    )


def test_on_a_slope_the_soles_lie_on_the_sloped_floor():
    cs = ContactSet(FEET, {"r_palm": PALM})
    cs.reset(_sloped_state(10.0))
    a = np.radians(10.0)
    # the right sole observed 3 cm ahead: its contact is on the plane, 3 tan(a) cm up
    right, left = cs.feet(_sloped_state(10.0, right=(0.03, -0.08)))
    np.testing.assert_allclose(right.position, [0.03, -0.08, 0.03 * np.tan(a)], atol=1e-12)
    for c in (right, left):
        np.testing.assert_allclose(c.rotation[:, 2], [-np.sin(a), 0.0, np.cos(a)], atol=1e-12)
        np.testing.assert_allclose(c.rotation[:, 0], [np.cos(a), 0.0, np.sin(a)], atol=1e-12)


def test_a_floor_within_two_degrees_of_level_is_level():
    cs = ContactSet(FEET, {"r_palm": PALM})
    cs.reset(_sloped_state(1.9))
    right, _ = cs.feet(_sloped_state(1.9))
    np.testing.assert_allclose(right.rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-15)
    cs.reset(_sloped_state(2.1))
    right, _ = cs.feet(_sloped_state(2.1))
    assert np.degrees(np.arccos(right.rotation[2, 2])) == pytest.approx(2.1, abs=1e-9)
