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
