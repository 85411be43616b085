"""The per-tick sensor verdict on a standing robot's readings."""

import dataclasses

import numpy as np
import pytest

from balance_sim.balance.wrench import Wrench
from balance_sim.control.state_machine import State
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.runner import scene_config
from balance_sim.scenario import SCENARIO_DIR, build_controller, load_scenario
from balance_sim.sim.plant import Plant


@pytest.fixture(scope="module")
def standing():
    loaded = load_scenario(SCENARIO_DIR / "push_wall.toml")
    plant = Plant(HRP4, scene=scene_config(loaded.scenario))
    ctrl = build_controller(loaded)
    ctrl.reset(plant.read())
    plant.step(200)  # settled on the floor
    meas = plant.read()
    return ctrl, meas, ctrl.observer.update(meas)


def _with(meas, sensor, force):
    w = Wrench(np.asarray(force, dtype=float), np.zeros(3))
    return dataclasses.replace(meas, wrenches={**meas.wrenches, sensor: w})


def test_good_readings_are_trusted(standing):
    ctrl, meas, state = standing
    monitor = ctrl.monitor
    monitor.reset()
    v = monitor.check(meas, state, None, 0.0, {"r_palm": State.REACH}, {"r_palm": 0.0})
    assert v.trusted and v.readings_finite and v.feet_trusted and v.palm_ok
    assert v.hand_fault is None and v.events == []
    # the soles carry the weight, in world axes
    total = v.sole_fz["r_sole"] + v.sole_fz["l_sole"]
    assert total == pytest.approx(ctrl.mass * ctrl.gravity, rel=0.02)


def test_a_nan_sole_reading_is_logged_when_it_starts_and_ends(standing):
    ctrl, meas, state = standing
    monitor = ctrl.monitor
    monitor.reset()
    bad = _with(meas, "l_sole", [np.nan, 0.0, 0.0])
    v = monitor.check(bad, state, None, 0.0, {"r_palm": State.REACH}, {"r_palm": 0.0})
    assert v.events == ["l_sole force sensor reads non-finite values: its law holds"]
    assert not v.readings_finite and not v.trusted
    assert v.feet_trusted  # not a latched fault: it recovers
    assert (
        monitor.check(bad, state, None, 0.005, {"r_palm": State.REACH}, {"r_palm": 0.0}).events
        == []
    )
    v = monitor.check(meas, state, None, 0.01, {"r_palm": State.REACH}, {"r_palm": 0.0})
    assert v.events == ["l_sole force sensor reads finite values again"] and v.trusted


def test_a_nan_palm_reading_while_approaching_latches_a_hand_fault(standing):
    ctrl, meas, state = standing
    monitor = ctrl.monitor
    monitor.reset()
    bad = _with(meas, "r_palm", [0.0, 0.0, np.nan])
    # reaching: a palm reading is not judged yet
    v = monitor.check(bad, state, None, 0.0, {"r_palm": State.REACH}, {"r_palm": 0.0})
    assert v.hand_fault is None and not v.palm_ok
    v = monitor.check(bad, state, None, 1.0, {"r_palm": State.APPROACH}, {"r_palm": 0.0})
    assert v.hand_fault is not None and v.hand_fault.time == 1.0 and v.hand_fault.frozen == 0.0
    assert any(e.startswith("sensor fault: r_palm force sensor reads non-finite") for e in v.events)
    # the palm's law now runs on the feet's estimate: finite, normal only
    assert v.palm_ok and np.isfinite(v.palm_force) and not v.trusted
    np.testing.assert_array_equal(v.palm_wrench.force[:2], 0.0)
    # latched: a good reading does not clear it
    assert (
        monitor.check(
            meas, state, None, 1.005, {"r_palm": State.APPROACH}, {"r_palm": 0.0}
        ).hand_fault
        is v.hand_fault
    )


def test_the_safe_force_ramps_down_from_the_frozen_one():
    from balance_sim.control.hand_sensor import HandFault

    fault = HandFault(time=2.0, frozen=40.0, reason="")
    assert fault.force_at(2.0, 20.0) == 40.0
    assert fault.force_at(3.0, 20.0) == pytest.approx(20.0)
    assert fault.force_at(4.5, 20.0) == 0.0
