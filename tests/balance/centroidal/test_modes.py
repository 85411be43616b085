"""Each contact mode's block against the contact mechanics it stands for."""

from __future__ import annotations

import math

import numpy as np
import pytest
from qp_reference import hand

from balance_sim.balance.centroidal.modes import (
    block,
    block_key,
    normal_force_violation,
    tick_parameters,
)
from balance_sim.balance.contact import ContactMode
from balance_sim.balance.wrench_cone import corner_force_span


def mode_block(contact):
    return block(*block_key(contact))


def test_a_fixed_block_is_the_cone_of_corner_forces_with_its_force_bounds():
    c = hand("fixed").with_changes(min_normal_force=5.0, max_normal_force=80.0)
    blk = mode_block(c)
    assert blk.E.shape == (6, 6) and tick_parameters(c) == (0.0, 0.0, 0.0)
    rng = np.random.default_rng(0)
    span = corner_force_span(c.half_length, c.half_width, c.friction)
    for _ in range(50):  # any nonnegative corner-force combination satisfies the rows
        w = span @ rng.exponential(size=span.shape[1])
        w *= 40.0 / w[2]  # f_z = 40 N, inside [5, 80]
        assert np.all(blk.C @ w <= blk.u0 + 1e-9) and np.all(blk.C @ w >= blk.l0 - 1e-9)
    assert blk.l0[-1] == 5.0 and blk.u0[-1] == 80.0
    assert not np.any(blk.l1) and not np.any(blk.u1)


def test_a_prescribed_block_frees_all_but_the_normal_force():
    c = hand("prescribed", 60.0)
    blk = mode_block(c)
    N, r0, r1 = tick_parameters(c)
    assert (N, r0, r1) == (60.0, 0.0, 0.0)
    z = np.array([1.0, -2.0, 0.3, -0.4, 0.5])
    w = blk.E @ z + N * np.array([0, 0, 1.0, 0, 0, 0])
    np.testing.assert_array_equal(w, [1.0, -2.0, 60.0, 0.3, -0.4, 0.5])
    # the rows on z with bounds u0 + N u1 are the cone's rows on the whole wrench
    fixed = mode_block(hand("fixed"))
    np.testing.assert_allclose(blk.C @ z - (blk.u0 + N * blk.u1), fixed.C[:16] @ w, atol=1e-12)


def test_a_sliding_block_has_its_force_fixed_and_its_yaw_from_the_cop():
    rng = np.random.default_rng(3)
    c = hand("sliding", 30.0, s=(0, 0.6, 0.8), mu=0.3)
    X, Y, N = c.half_length, c.half_width, 30.0
    blk = mode_block(c)
    n_, r0, r1 = tick_parameters(c)
    s = c.sliding_direction_local
    assert n_ == N and (r0, r1) == pytest.approx((0.3 * s[0], 0.3 * s[1]))
    corners = np.array([[X, Y, 0], [-X, Y, 0], [-X, -Y, 0], [X, -Y, 0]])
    for _ in range(100):
        # corner normal forces n_j >= 0 summing to N, each with friction -mu n_j s
        n = rng.dirichlet(np.ones(4)) * N
        forces = n[:, None] * (np.array([0, 0, 1.0]) - 0.3 * np.append(s, 0.0))
        tau = np.sum(np.cross(corners, forces), axis=0)
        z = tau[:2]
        E = blk.E.copy()
        E[5] = r0, r1
        w = E @ z + N * np.array([-r0, -r1, 1.0, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(w, np.concatenate([forces.sum(axis=0), tau]), atol=1e-12)
        # the CoP rows hold: |tau_x| <= Y N, |tau_y| <= X N
        assert np.all(blk.C @ z <= blk.u0 + N * blk.u1 + 1e-12)
        assert np.all(blk.C @ z >= blk.l0 + N * blk.l1 - 1e-12)
    assert math.isclose(blk.u1[0], Y) and math.isclose(blk.u1[1], X)


def test_blocks_are_shared_by_contacts_of_one_shape_only():
    a, b = hand("prescribed", 10.0), hand("prescribed", 99.0)
    assert mode_block(a) is mode_block(b)
    assert mode_block(a) is not mode_block(a.with_changes(friction=0.2))
    assert mode_block(a).mode is ContactMode.PRESCRIBED
    assert not mode_block(a).C.flags.writeable


def test_normal_force_violation_names_the_contact_and_its_bounds():
    assert normal_force_violation(hand("prescribed", 60.0)) is None
    assert normal_force_violation(hand("fixed")) is None
    c = hand("sliding", 60.0).with_changes(min_normal_force=1.0, max_normal_force=50.0)
    assert normal_force_violation(c) == (
        "contact 'right_hand': normal_force 60 N is outside its bounds [1, 50] N"
    )
