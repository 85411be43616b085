import math

from balance_sim.control.state_machine import HandStateMachine, State


def test_transitions_are_events():
    sm = HandStateMachine(reach_time=1.0, contact_threshold=3.0, release_time=0.5, t_rest=5.0)
    sm.reset(0.0)
    log = []
    for k in range(700):
        t = k * 0.01
        f = 0.0 if t < 2.0 else (10.0 if t < 5.2 else 0.0)
        if 3.0 <= t < 3.3:
            f = 0.0  # lost for 0.3 s while 10 N are asked
        log += sm.update(t, f, 10.0 if 2.0 <= t < 5.0 else 0.0)
    states = [e.split(" (")[0] for e in log]
    assert states == [
        "reach -> approach",
        "approach -> push",
        "contact lost",
        "contact regained",
        "push -> release",
        "release -> rest",
    ]
    assert sm.state is State.REST
    assert log[1] == "approach -> push (contact detected, 10.0 N)"


def _machine(**kwargs):
    sm = HandStateMachine(reach_time=1.0, contact_threshold=3.0, release_time=0.5, t_rest=9.0)
    for k, v in kwargs.items():
        setattr(sm, k, v)
    sm.reset(0.0)
    sm.update(1.0, 0.0, 0.0)  # reach -> approach
    assert sm.state is State.APPROACH
    return sm


def test_a_force_exactly_at_the_threshold_is_contact():
    sm = _machine()
    assert sm.update(1.5, 3.0 - 1e-12, 0.0) == [] and sm.state is State.APPROACH
    assert sm.update(1.505, 3.0, 0.0) == ["approach -> push (contact detected, 3.0 N)"]
    assert sm.state is State.PUSH and sm.touched == 1.505 and sm.entered == 1.505


def test_the_slide_window_is_half_open():
    sm = _machine(slide_start=4.0, slide_end=6.0)
    sm.update(2.0, 10.0, 10.0)  # approach -> push
    assert sm.update(3.995, 10.0, 10.0) == [] and sm.state is State.PUSH
    assert sm.update(4.0, 10.0, 10.0) == ["push -> slide (sliding starts)"]
    assert sm.update(5.995, 10.0, 10.0) == [] and sm.state is State.SLIDE
    assert sm.update(6.0, 10.0, 10.0) == ["slide -> push (sliding ends)"]
    assert sm.update(6.005, 10.0, 10.0) == [] and sm.state is State.PUSH  # not again


def test_contact_is_lost_after_lost_after_below_half_the_threshold():
    sm = _machine()
    sm.update(2.0, 10.0, 10.0)
    # 1.5 N is half the threshold: not low; just below it, for lost_after = 0.2 s
    assert sm.update(2.1, 1.5, 10.0) == []
    assert sm.update(2.2, 1.49, 10.0) == []
    assert sm.update(2.39, 1.49, 10.0) == [] and not sm.contact_lost
    assert sm.update(2.41, 1.49, 10.0) == ["contact lost (1.5 N)"] and sm.contact_lost
    assert sm.update(2.5, 1.0, 10.0) == []  # reported once
    # regained only at the threshold itself
    assert sm.update(2.6, 2.9, 10.0) == []
    assert sm.update(2.7, 3.0, 10.0) == ["contact regained (3.0 N)"]
    # a low force while none is asked is no loss
    assert sm.update(2.8, 0.0, 3.0) == [] and sm.update(3.5, 0.0, 3.0) == []
    assert not sm.contact_lost and sm.state is State.PUSH


def test_release_starts_at_t_rest_and_lasts_release_time():
    sm = _machine(slide_start=2.5, slide_end=20.0)
    sm.update(2.0, 10.0, 10.0)
    sm.update(2.5, 10.0, 10.0)
    assert sm.state is State.SLIDE
    assert sm.update(9.0, 10.0, 0.0) == ["slide -> release (force profile back to 0)"]
    assert sm.update(9.495, 0.0, 0.0) == [] and sm.state is State.RELEASE
    assert sm.update(9.5, 0.0, 0.0) == ["release -> rest (palm backed off)"]


def test_reach_ends_exactly_at_reach_time():
    sm = HandStateMachine(reach_time=1.0, contact_threshold=3.0, release_time=0.5, t_rest=9.0)
    sm.reset(0.25)
    assert sm.update(1.25 - 1e-9, 50.0, 0.0) == [] and sm.state is State.REACH  # force ignored
    assert sm.update(1.25, 0.0, 0.0) == ["reach -> approach (pre-contact pose reached)"]
    assert sm.entered == 1.25 and math.isnan(sm.touched)


def test_no_loss_while_the_asked_force_is_at_the_threshold_only():
    sm = _machine()
    sm.update(2.0, 10.0, 10.0)
    # f_des = the threshold is not "a force above the threshold asked"
    assert sm.update(2.1, 0.0, 3.0) == [] and sm.update(2.4, 0.0, 3.0) == []
    assert not sm.contact_lost
    # just above it, the 0.2 s count starts at the first low tick
    assert sm.update(2.5, 0.0, 3.0 + 1e-9) == []
    assert sm.update(2.7 - 1e-9, 0.0, 3.01) == [] and not sm.contact_lost
    assert sm.update(2.7, 0.0, 3.01) == ["contact lost (0.0 N)"]


def test_a_brief_recovery_restarts_the_loss_count():
    sm = _machine()
    sm.update(2.0, 10.0, 10.0)
    assert sm.update(2.1, 1.0, 10.0) == []  # low from 2.1 s
    assert sm.update(2.25, 2.0, 10.0) == []  # back above half the threshold: count reset
    assert sm.update(2.3, 1.0, 10.0) == []  # low again from 2.3 s
    assert sm.update(2.45, 1.0, 10.0) == [] and not sm.contact_lost  # 0.35 s since 2.1
    assert sm.update(2.5, 1.0, 10.0) == ["contact lost (1.0 N)"]


def test_contact_is_lost_and_regained_while_sliding_too():
    sm = _machine(slide_start=2.5, slide_end=8.0)
    sm.update(2.0, 10.0, 10.0)
    assert sm.update(2.5, 10.0, 10.0) == ["push -> slide (sliding starts)"]
    assert sm.update(3.0, 0.5, 10.0) == []
    assert sm.update(3.2, 0.5, 10.0) == ["contact lost (0.5 N)"] and sm.state is State.SLIDE
    assert sm.update(3.3, 3.0, 10.0) == ["contact regained (3.0 N)"]
    # the slide still ends on time, and the profile's end wins over it
    assert sm.update(8.0, 10.0, 10.0) == ["slide -> push (sliding ends)"]


def test_the_profile_s_end_wins_over_the_slide_start():
    sm = _machine(slide_start=9.0, slide_end=12.0)  # t_rest = 9 s too
    sm.update(2.0, 10.0, 10.0)
    assert sm.update(9.0, 10.0, 0.0) == ["push -> release (force profile back to 0)"]
    assert sm.update(9.2, 0.0, 0.0) == [] and sm.state is State.RELEASE
