"""Contact schedules: sampling across switches, and every refusal with its field named."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from balance_sim.control.schedule import ContactPhase, check_schedule
from balance_sim.exceptions import InputError


def _stop_and_go():
    return [
        ContactPhase(start=8.0, mode="sliding", displacement=(0.0, 0.2, 0.0), speed=0.1),
        ContactPhase(start=11.0, mode="fixed"),
        ContactPhase(start=12.0, mode="sliding", displacement=(0.0, -0.2, 0.0), speed=0.1),
        ContactPhase(start=15.0, mode="fixed"),
    ]


def test_a_sliding_phase_moves_rest_to_rest_by_its_displacement():
    s = check_schedule("right_hand", "prescribed", _stop_and_go())
    p = s.phases[0]
    assert p.duration == pytest.approx(0.2 / 0.1 + 2 * 0.5 * (1 - 2 / math.pi))
    assert s.sample(7.9).mode == "prescribed" and s.sample(7.9).phase == -1
    start, mid, end = s.sample(8.0), s.sample(9.0), s.sample(8.0 + p.duration)
    assert start.mode == "sliding" and np.allclose(start.velocity, 0.0)
    assert mid.velocity[1] == pytest.approx(0.1) and mid.velocity[0] == 0.0
    assert end.offset == pytest.approx([0.0, 0.2, 0.0], abs=1e-12)
    assert np.allclose(end.velocity, 0.0, atol=1e-12)
    assert s.sample(11.5).mode == "fixed" and np.allclose(s.sample(11.5).velocity, 0.0)
    assert s.sample(11.5).offset == pytest.approx([0.0, 0.2, 0.0], abs=1e-12)  # stays there
    # the offset is the moves so far: out 0.2 m, then back 0.2 m to the start
    back = 2 * 0.1 * 0.5 / math.pi + 0.1 * (1.0 - 0.5)  # 1 s in: the quarter sine, then cruise
    assert s.sample(13.0).offset[1] == pytest.approx(0.2 - back, abs=1e-12)
    assert s.sample(12.0 + p.duration).offset == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_the_planned_velocity_is_continuous_and_integrates_to_the_offset():
    s = check_schedule("right_hand", "prescribed", _stop_and_go())
    t = np.arange(7.5, 16.0, 0.001)
    v = np.array([s.sample(float(x)).velocity[1] for x in t])
    assert np.max(np.abs(np.diff(v))) < 0.001  # no jump: a quarter sine per accel_time
    moved = np.sum(v[t < 11.0]) * 0.001
    assert moved == pytest.approx(0.2, abs=1e-3)


def test_the_mode_switches_are_listed():
    s = check_schedule("right_hand", "prescribed", _stop_and_go())
    assert s.switch_times() == [8.0, 11.0, 12.0, 15.0]


def test_phases_out_of_order_are_refused_naming_the_phase():
    phases = [ContactPhase(start=5.0, mode="fixed"), ContactPhase(start=4.0, mode="prescribed")]
    with pytest.raises(InputError) as e:
        check_schedule("right_hand", "prescribed", phases)
    assert e.value.field == "contact.right_hand.phase.1.start"
    assert "not after phase 0 (5 s)" in str(e.value)


def test_a_move_overrunning_the_next_phase_is_refused():
    phases = [
        ContactPhase(start=8.0, mode="sliding", displacement=(0.0, 0.3, 0.0), speed=0.1),
        ContactPhase(start=10.0, mode="fixed"),
    ]
    with pytest.raises(InputError) as e:
        check_schedule("right_hand", "prescribed", phases)
    assert e.value.field == "contact.right_hand.phase.0"
    assert "after phase 1 starts (10 s)" in str(e.value)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"mode": "sliding"}, "a sliding phase needs a displacement"),
        ({"mode": "sliding", "displacement": (0.0, 0.0, 0.0)}, "a finite, non-zero move"),
        ({"mode": "sliding", "displacement": (0.0, 0.01, 0.0)}, "too short to reach 0.05 m/s"),
        ({"mode": "fixed", "displacement": (0.0, 0.1, 0.0)}, "a fixed phase does not move"),
    ],
)
def test_a_bad_phase_is_refused_with_the_reason(fields, message):
    with pytest.raises(ValidationError) as e:
        ContactPhase(start=1.0, **fields)
    assert message in str(e.value)


def test_both_feet_off_fixed_at_once_is_refused():
    from balance_sim.control.sole_schedule import check_feet_apart

    def sole(name, start):
        phases = [
            ContactPhase(start=start, mode="prescribed", normal_force=30.0),
            ContactPhase(
                start=start + 1.0,
                mode="sliding",
                displacement=(0.06, 0.0, 0.0),
                speed=0.02,
                normal_force=30.0,
            ),
            ContactPhase(start=start + 5.0, mode="fixed"),
        ]
        return check_schedule(name, "fixed", phases)

    right = sole("right_foot", 5.0)  # off fixed from 5 s to 11 s (its reload ramp's end)
    with pytest.raises(InputError) as e:
        check_feet_apart({"right_foot": right, "left_foot": sole("left_foot", 10.5)})
    assert e.value.field == "contact.left_foot.phase.0"
    assert "while right_foot is unloaded or sliding (until 11 s)" in str(e.value)
    check_feet_apart({"right_foot": right, "left_foot": sole("left_foot", 11.0)})


def test_a_moves_friction_in_the_qp_ramps_to_zero_at_each_switch():
    s = check_schedule("right_hand", "prescribed", _stop_and_go())
    min_speed, dt = 0.01, 0.005  # wipe.min_speed; the control tick
    t = np.arange(7.5, 16.0, dt)
    share = np.array([s.friction_share(float(x), min_speed) for x in t])
    speed = np.array([np.linalg.norm(s.sample(float(x)).velocity) for x in t])
    moving = np.array([s.sample(float(x)).mode == "sliding" for x in t]) & (speed > min_speed)
    assert np.all(share[(t > 8.6) & (t < 9.8)] == 1.0)  # at cruise: the whole friction
    # where the QP switches the contact (the speed crosses min_speed) its friction is ~0 ...
    edges = np.flatnonzero(np.diff(moving.astype(int)) != 0)
    assert len(edges) == 4
    for i in edges:
        assert max(share[i], share[i + 1]) < 0.02  # one tick of the ramp
    # ... and no tick changes it by more than the quarter-sine's step (a step would be 1)
    assert np.max(np.abs(np.diff(share))) < 0.02
    # the ramp follows the speed: (v - v0) / (v_c - v0)
    k = np.flatnonzero(moving & (share < 1.0))[5]
    assert share[k] == pytest.approx((speed[k] - min_speed) / (0.1 - min_speed), rel=1e-12)


def test_a_hand_schedule_outside_its_hold_or_off_the_wall_is_refused():
    from balance_sim.control.schedule import check_hand

    ok = check_schedule("right_hand", "prescribed", _stop_and_go())
    check_hand("right_hand", ok, (7.0, 23.5), 0.01)
    with pytest.raises(InputError) as e:
        check_hand("right_hand", ok, (8.5, 23.5), 0.01)
    assert e.value.field == "contact.right_hand.phase.0.start"
    with pytest.raises(InputError) as e:
        check_hand("right_hand", ok, (7.0, 14.0), 0.01)
    assert e.value.field == "contact.right_hand.phase.2"  # its move ends at 14.4 s
    assert "its move ends at 14.4 s" in str(e.value)
