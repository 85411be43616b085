"""A scheduled sole: its QP load is continuous at each switch, its friction opposes its motion."""

from __future__ import annotations

import numpy as np
import pytest

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.control.contact_set import sole_contact
from balance_sim.control.schedule import ContactPhase, check_schedule
from balance_sim.control.sole_schedule import ScheduledSole, check_sole
from balance_sim.control.spec import ContactSpec
from balance_sim.exceptions import InputError

WEIGHT = 383.0
MOVE = {"mode": "sliding", "displacement": (0.0, 0.06, 0.0), "speed": 0.02, "normal_force": 30.0}


def _shuffle():
    return check_schedule(
        "left_foot",
        "fixed",
        [
            ContactPhase(start=8.0, mode="prescribed", normal_force=30.0, ramp_time=1.0),
            ContactPhase(start=10.0, **MOVE),
            ContactPhase(start=13.5, mode="fixed", ramp_time=2.0),
        ],
    )


def _loads(dt=0.005):
    sole = ScheduledSole(_shuffle(), WEIGHT, 0.01)
    t = np.arange(7.0, 17.0, dt)
    planned, out = 190.0, []
    for x in t:
        load = sole.load(float(x), planned)
        planned = load.normal_force if load.normal_force is not None else 190.0
        out.append(load)
    return t, out


def test_the_soles_normal_force_is_given_and_continuous_through_every_switch():
    t, loads = _loads()
    given = np.array([np.nan if x.normal_force is None else x.normal_force for x in loads])
    modes = [x.mode for x in loads]

    def at(x):
        return int(np.argmin(np.abs(t - x)))

    # fixed (QP's choice, 190 N here) until 8 s, then given: 190 -> 30 N over 1 s
    assert modes[at(7.9)] is ContactMode.FIXED
    assert given[at(8.5)] == pytest.approx(190.0 + 0.5 * (30.0 - 190.0))
    assert np.all(given[(t >= 9.0) & (t < 13.5)] == pytest.approx(30.0))
    # back to what it carried standing over the fixed phase's 2 s, then the QP's again
    assert given[at(14.5)] == pytest.approx(30.0 + 0.5 * (190.0 - 30.0))
    assert modes[at(15.6)] is ContactMode.FIXED
    on = (t >= 8.0) & (t < 15.5)
    assert np.all(np.isfinite(given[on]))
    assert np.max(np.abs(np.diff(given[on]))) <= 160.0 / 1.0 * 0.005 + 1e-9  # one tick of a ramp
    # it slides only while its move is faster than the sticking speed, with a ramped mu
    sliding = np.array([m is ContactMode.SLIDING for m in modes])
    assert t[sliding][0] > 10.0 and t[sliding][-1] < 13.37
    share = np.array([x.friction_share for x in loads])
    assert np.max(np.abs(np.diff(share))) < 0.05 and np.max(share) == 1.0


def test_a_sliding_soles_friction_opposes_its_velocity_in_the_qp():
    from balance_sim.balance.centroidal import CentroidalQP

    t, loads = _loads()
    load = loads[int(np.searchsorted(t, 11.5))]
    assert load.mode is ContactMode.SLIDING and load.friction_share == 1.0
    spec = ContactSpec(
        name="left_foot", site="l_sole", half_length=0.12, half_width=0.069, friction=0.5
    )
    sole = sole_contact(spec, np.array([0.0, 0.08, 0.0]), 0.0, load)
    stance = Contact("right_foot", np.array([0.0, -0.08, 0.0]), np.eye(3), 0.12, 0.069, 0.5)
    res = CentroidalQP(39.0, com_height=0.78).solve_contacts([stance, sole], np.array([0.0, -0.08]))
    assert res.ok, res.message
    f = res.wrenches["left_foot"].force
    assert f[2] == pytest.approx(30.0, abs=1e-6)
    # kinetic friction mu N against +y, the sole's planned velocity
    assert f[1] == pytest.approx(-0.5 * 30.0, abs=1e-6) and abs(f[0]) < 1e-6


@pytest.mark.parametrize(
    ("initial", "phases", "field", "message"),
    [
        ("prescribed", [{"start": 8.0, "mode": "fixed"}], "mode", "starts 'fixed'"),
        ("fixed", [{"start": 8.0, "mode": "prescribed"}], "phase.0.normal_force", "is missing"),
        (
            "fixed",
            [{"start": 8.0, "mode": "fixed", "normal_force": 30.0}],
            "phase.0.normal_force",
            "the QP distributes a fixed sole's force",
        ),
        ("fixed", [{"start": 8.0, **MOVE}], "phase.0.mode", "unload the sole first"),
        (
            "fixed",
            [{"start": 8.0, "mode": "prescribed", "normal_force": 30.0}, {"start": 8.5, **MOVE}],
            "phase.1.start",
            "shorter than its ramp_time (1 s)",
        ),
        (
            "fixed",
            [
                {"start": 8.0, "mode": "prescribed", "normal_force": 30.0},
                {"start": 9.0, **MOVE, "displacement": (0.0, 0.06, 0.01)},
            ],
            "phase.1.displacement",
            "a sole slides on the floor",
        ),
    ],
    ids=["not-fixed", "no-force", "force-on-fixed", "no-unload", "too-early", "off-floor"],
)
def test_a_bad_sole_schedule_is_refused_with_its_field_named(initial, phases, field, message):
    schedule = check_schedule("left_foot", initial, [ContactPhase(**p) for p in phases])
    with pytest.raises(InputError) as e:
        check_sole("left_foot", schedule)
    assert e.value.field == f"contact.left_foot.{field}"
    assert message in str(e.value)
