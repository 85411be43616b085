"""The largest palm force the robot balances: bisection on the probe QP, against statics."""

import itertools
import math

import numpy as np
import pytest

from balance_sim.balance.centroidal import CentroidalQP
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.control.force_limit import ForceLimit, conservative_foot, frictionless_palm
from balance_sim.control.hand import WALL_PALM_ROTATION

M, G = 39.0, 9.81
H = 1.1  # palm height above the soles, m
X_MAX = 0.2  # reachable CoM, m ahead of the soles' centre
MARGIN = 0.03


def feet():
    return [
        Contact(f"foot{i}", np.array([0.0, y, 0.0]), np.eye(3), 0.12, 0.069, 0.5)
        for i, y in enumerate((0.1, -0.1))
    ]


def palm(force=10.0, friction=0.5):
    return Contact(
        "palm",
        np.array([0.5, -0.2, H]),
        WALL_PALM_ROTATION,
        0.04,
        0.03,
        friction,
        mode=ContactMode.PRESCRIBED,
        normal_force=force,
    )


def limiter(x_max=X_MAX):
    qp = CentroidalQP(M, gravity=G, com_bounds=[[-x_max, x_max], [-x_max, x_max]])
    return ForceLimit(qp, cop_margin=MARGIN)


def test_reachable_com_limits_the_force_as_statics_says():
    lim = limiter()
    got = lim.update(feet(), palm(), 300.0)
    # moments about the heel's margin line: the CoM at its bound, the CoP 3 cm
    # inside the heel, the palm's pressure at its lowest edge (half_length 0.04
    # along the palm's x, which is up)
    statics = M * G * (X_MAX - (-0.12 + MARGIN)) / (H - 0.04)
    assert statics - lim.tolerance <= got <= statics + 1e-6
    assert lim.limit == got
    # tracked: the next tick probes at the limit only (one feasible probe)
    before = lim.probes
    assert lim.update(feet(), palm(), 300.0) == got
    assert lim.probes - before <= 1
    # below the limit the target is granted as it is
    assert lim.update(feet(), palm(), 50.0) == 50.0


def test_the_feet_friction_limits_the_force_when_the_com_can_go_anywhere():
    lim = limiter(x_max=5.0)
    got = lim.update(feet(), palm(), 300.0)
    # frictionless palm: the feet carry m g and resist at most mu m g horizontally
    assert 0.5 * M * G - lim.tolerance <= got <= 0.5 * M * G + 1e-6


def test_a_feasible_target_is_not_limited_and_costs_one_probe():
    lim, soles = limiter(), feet()
    assert lim.update(soles, palm(), 60.0) == 60.0
    assert lim.probes == 1 and math.isinf(lim.limit)
    # the same sole objects: 60 N is verified on them, not probed again
    assert lim.update(soles, palm(), 60.0) == 60.0 and lim.probes == 1
    assert lim.update(feet(), palm(), 60.0) == 60.0 and lim.probes == 2  # new soles
    assert lim.update(soles, palm(), 0.0) == 0.0


def test_probe_contacts_are_conservative():
    foot = conservative_foot(feet()[0], MARGIN)
    assert (foot.half_length, foot.half_width) == pytest.approx((0.09, 0.039))
    p = frictionless_palm(palm(friction=0.5), 42.0)
    assert p.friction == 0.0 and p.normal_force == 42.0 and p.mode is ContactMode.PRESCRIBED


def test_a_ramp_costs_a_logarithmic_number_of_probes_and_the_same_limit():
    lim, soles = limiter(), feet()
    ramp = np.linspace(1.0, 300.0, 400)
    got = [lim.update(soles, palm(), f) for f in ramp]
    # every tick below the limit is granted as asked, then the limit holds
    statics = M * G * (X_MAX - (-0.12 + MARGIN)) / (H - 0.04)
    assert all(g == f for g, f in zip(got, ramp, strict=True) if f < statics - lim.tolerance)
    assert statics - lim.tolerance <= got[-1] <= statics + 1e-6
    # the look-ahead: about log(300) / log(1.25) probes to reach the limit,
    # a bisection, then one probe per tick at the tracked limit
    # (without it: one probe per tick of the ramp)
    ticks_at_limit = sum(1 for f in ramp if f >= lim.limit)
    assert lim.probes <= 30 + 12 + ticks_at_limit
    # the same limit as a limiter that sees the final target at once
    once = limiter()
    assert abs(once.update(feet(), palm(), 300.0) - lim.limit) <= lim.tolerance


def _stance(case):
    """Feet and a palm: spacing, sole yaw, palm height and lateral offset, CoM reach."""
    spacing, yaw, height, lateral, reach = case
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    soles = [
        Contact(f"foot{i}", np.array([0.0, y, 0.0]), rot, 0.12, 0.069, 0.5)
        for i, y in enumerate((spacing, -spacing))
    ]
    hand = Contact(
        "palm",
        np.array([0.5, lateral, height]),
        WALL_PALM_ROTATION,
        0.04,
        0.03,
        0.5,
        mode=ContactMode.PRESCRIBED,
        normal_force=10.0,
    )
    return soles, hand, reach


@pytest.mark.parametrize(
    "case",
    [
        (0.1, 0.0, 1.1, -0.2, 0.2),  # the unit tests' stance: the reachable CoM binds
        (0.0785, 0.0, 1.1, -0.2, 0.2),  # push_wall's feet
        (0.1, 0.2, 0.9, 0.1, 0.15),  # turned soles, a lower palm, less reach
        (0.12, -0.1, 1.3, -0.3, 5.0),  # the feet's friction binds
    ],
)
def test_a_ramp_finds_the_limit_a_fresh_probe_confirms(case):
    """A ramp to 300 N: the limit found balances, one tolerance more does not.

    Checked by a fresh probe QP that never saw the ramp (no warm start, no
    active set from earlier probes), and the same limit as a limiter asked
    for 300 N at once.
    """
    soles, hand, reach = _stance(case)
    bounds = [[-reach, reach], [-reach, reach]]

    def make():
        return ForceLimit(CentroidalQP(M, gravity=G, com_bounds=bounds), cop_margin=MARGIN)

    lim = make()
    got = [lim.update(soles, hand, f) for f in np.linspace(1.0, 300.0, 200)]
    assert 10.0 < lim.limit < 300.0 and got[-1] == lim.limit
    fresh = make()
    assert fresh.feasible(soles, hand, lim.limit)
    assert not make().feasible(soles, hand, lim.limit + lim.tolerance)
    assert abs(make().update(soles, hand, 300.0) - lim.limit) <= lim.tolerance


def _palm_at(height, force=10.0):
    c = palm(force)
    return Contact(
        c.name,
        np.array([0.5, -0.2, height]),
        c.rotation,
        c.half_length,
        c.half_width,
        c.friction,
        mode=ContactMode.PRESCRIBED,
        normal_force=force,
    )


def test_a_limit_rises_again_when_more_force_balances():
    lim, soles = limiter(), feet()
    high = lim.update(soles, _palm_at(H), 300.0)
    statics = M * G * (X_MAX - (-0.12 + MARGIN)) / (H - 0.04)
    assert statics - lim.tolerance <= high <= statics + 1e-6
    # the palm 0.3 m lower: a shorter lever, more force balanced (statics again)
    low_h = H - 0.3
    fresh = limiter().update(feet(), _palm_at(low_h), 300.0)
    assert fresh > high + 20.0
    got = [lim.update(soles, _palm_at(low_h), 300.0) for _ in range(5 * lim.recheck_ticks)]
    # one try above the limit every recheck_ticks ticks: up by at most 1.25x each
    assert got[lim.recheck_ticks - 2] == high
    assert got[lim.recheck_ticks - 1] > high
    assert got[-1] == pytest.approx(fresh, abs=lim.tolerance)
    assert all(b >= a for a, b in itertools.pairwise(got))  # it only rises
    # back to the high palm: the tracked limit is infeasible there and drops again
    assert lim.update(soles, _palm_at(H), 300.0) == pytest.approx(high, abs=lim.tolerance)


def test_a_limit_gives_way_to_a_target_that_balances_again():
    lim, soles = limiter(), feet()
    high = lim.update(soles, _palm_at(H), 300.0)
    # the target drops just above the limit, then the palm goes low: the
    # target itself balances, the limiter lets it through unlimited
    target = high + 5.0
    got = [lim.update(soles, _palm_at(H - 0.3), target) for _ in range(lim.recheck_ticks)]
    assert got[-1] == target and math.isinf(lim.limit)


def test_recheck_off_keeps_the_limit():
    lim, soles = limiter(), feet()
    lim.recheck_ticks = 0
    high = lim.update(soles, _palm_at(H), 300.0)
    got = [lim.update(soles, _palm_at(H - 0.3), 300.0) for _ in range(300)]
    assert set(got) == {high}


def test_two_palms_share_the_limit_of_their_total_moment():
    """Two palms scaled together: the limit on their total is statics' with the mean height.

    Palms at y = -0.2 and +0.2 m, heights 1.1 and 0.9 m, pressing 2:1: the
    moment about the heel's margin line is sum_i w_i (h_i - 0.04) F with the
    shares w = (2/3, 1/3); the CoM at its bound balances it.
    """
    from balance_sim.control.contact_set import HandGroup

    def at(y, h, f):
        return Contact(
            f"palm{y}", np.array([0.5, y, h]), WALL_PALM_ROTATION, 0.04, 0.03, 0.5,
            mode=ContactMode.PRESCRIBED, normal_force=f,
        )  # fmt: skip

    group = HandGroup((at(-0.2, 1.1, 40.0), at(0.2, 0.9, 20.0)))
    assert group.weights == pytest.approx((2 / 3, 1 / 3), rel=1e-12)
    lim = limiter()
    got = lim.update(feet(), group, 300.0)
    arm = (2 / 3) * (1.1 - 0.04) + (1 / 3) * (0.9 - 0.04)
    statics = M * G * (X_MAX - (-0.12 + MARGIN)) / arm
    assert statics - lim.tolerance <= got <= statics + 1e-6
    # the same total on one palm at 1.1 m balances less (a longer lever)
    assert limiter().update(feet(), at(-0.2, 1.1, 60.0), 300.0) < got - 5.0
