"""The sliding palm contact: friction against the path's velocity, in the contact and the QP."""

import numpy as np
import pytest

from balance_sim.balance.centroidal import CentroidalQP
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.support_area import support_area
from balance_sim.control.hand import WALL_PALM_ROTATION
from balance_sim.control.sliding import FrictionEstimator, palm_contact
from balance_sim.control.spec import WipeSpec
from balance_sim.control.wipe_path import WipePath

MASS = 39.0
MU = 0.3
FN = 30.0
PALM = np.array([0.5, -0.2, 1.1])


def _feet():
    return [
        Contact("right_foot", np.array([0.0, -0.08, 0.0]), np.eye(3), 0.12, 0.069, 0.5),
        Contact("left_foot", np.array([0.0, 0.08, 0.0]), np.eye(3), 0.12, 0.069, 0.5),
    ]


def _hand(velocity, min_speed=0.01):
    return palm_contact(
        "right_hand", PALM, WALL_PALM_ROTATION, 0.04, 0.03, MU, FN, velocity, min_speed
    )


def _solve(hand):
    """Solve as the controller does: the CoM desired at the CSA's centroid."""
    contacts = [*_feet(), hand]
    com_des = support_area(contacts, MASS, 9.81, method="paper").centroid()
    qp = CentroidalQP(MASS, com_height=0.78)
    res = qp.solve_contacts(contacts, com_des)
    assert res.ok, res.message
    return res


def test_sliding_force_opposes_the_velocity_and_flips_with_the_stroke():
    path = WipePath(WipeSpec(strokes=2), np.array([-0.3, 1.1]), 0.0)
    seg = path.spec.segment_time
    out = path.sample(0.5 * seg)  # first stroke: +y at cruise speed
    back = path.sample(1.5 * seg)  # second stroke: -y
    assert out.velocity[0] == pytest.approx(0.1) and back.velocity[0] == pytest.approx(-0.1)
    forces = []
    for sample in (out, back):
        hand = _hand(np.array([0.0, *sample.velocity]))
        assert hand.mode is ContactMode.SLIDING
        f = _solve(hand).wrenches["right_hand"].force
        # the QP's hand force: normal N along -x, friction mu N against the velocity
        assert f[0] == pytest.approx(-FN, abs=1e-6)
        assert f[1] == pytest.approx(-MU * FN * np.sign(sample.velocity[0]), abs=1e-6)
        assert f[2] == pytest.approx(0.0, abs=1e-6)
        forces.append(f)
    assert np.sign(forces[0][1]) == -np.sign(forces[1][1]) != 0


def test_friction_moves_the_qp_com_against_the_friction():
    """Friction f_y on the palm at height h moves the CoM by -h f_y / (m g) in y.

    Wiping towards +y, the wall drags the palm towards -y: the CoM leans to +y
    (as it leans forward, against the push, in push-wall).
    """
    left = _solve(_hand(np.array([0.0, 0.1, 0.0]))).com
    right = _solve(_hand(np.array([0.0, -0.1, 0.0]))).com
    expected = 2 * PALM[2] * MU * FN / (MASS * 9.81)
    assert left[1] - right[1] == pytest.approx(expected, rel=0.05)


def test_a_vertical_velocity_gives_a_vertical_friction():
    f = _solve(_hand(np.array([0.0, 0.0, 0.1]))).wrenches["right_hand"].force
    assert f[2] == pytest.approx(-MU * FN, abs=1e-6)
    assert f[1] == pytest.approx(0.0, abs=1e-6)


def test_below_min_speed_the_palm_sticks():
    hand = _hand(np.array([0.0, 0.005, 0.0]))
    assert hand.mode is ContactMode.PRESCRIBED
    assert _hand(None).mode is ContactMode.PRESCRIBED
    # a velocity along the normal is no sliding either
    assert _hand(np.array([0.2, 0.0, 0.0])).mode is ContactMode.PRESCRIBED


def test_friction_estimator_converges_to_the_measured_ratio():
    est = FrictionEstimator(value=0.1, time_constant=0.5)
    for _ in range(1000):  # 5 s at 200 Hz
        est.update(np.array([1.8, -8.7, 30.0]), sliding=True, dt=0.005)
    assert est.value == pytest.approx(np.hypot(1.8, 8.7) / 30.0, rel=1e-3)
    before = est.value
    est.update(np.array([20.0, 0.0, 30.0]), sliding=False, dt=0.005)
    est.update(np.array([5.0, 0.0, 1.0]), sliding=True, dt=0.005)  # too light to trust
    est.update(np.array([np.nan, 0.0, 30.0]), sliding=True, dt=0.005)
    assert est.value == before


@pytest.mark.parametrize(("source", "expected"), [("configured", 0.5), ("estimated", 0.27)])
def test_the_qp_friction_is_a_scenario_setting(source, expected):
    from balance_sim.control.contact_set import ContactSet
    from balance_sim.control.hand import Hand
    from balance_sim.scenario import SCENARIO_DIR, controller_spec, load_scenario

    loaded = load_scenario(SCENARIO_DIR / "wipe.toml", {"wipe.friction_source": source})
    spec = controller_spec(loaded)
    hand = Hand(spec, spec.hands[0], ContactSet({}, {"r_palm": spec.contact_on("r_palm")}))
    hand.friction.value = 0.27  # what the online estimate would have reached
    # configured: the palm contact's friction in wipe.toml (0.5, the guess)
    assert hand.qp_friction == pytest.approx(expected)
