"""The fast builders of the measurement dataclasses against their constructors."""

import dataclasses

import numpy as np
import pytest

from balance_sim.sim.measurements import (
    ImuReading,
    Measurements,
    Wrench,
    make_imu,
    make_measurements,
    make_wrench,
    make_wrench_frames,
    make_wrenches,
)


def test_make_wrenches_is_the_dict_of_wrenches_in_order():
    rng = np.random.default_rng(2)
    names = ("right_foot", "left_foot", "right_hand", "left_hand")
    forces, torques = list(rng.normal(size=(4, 3))), list(rng.normal(size=(4, 3)))
    got = make_wrenches(names, forces, torques)
    want = {n: Wrench(f, t) for n, f, t in zip(names, forces, torques, strict=True)}
    assert list(got) == list(want)
    for n in names:
        assert type(got[n]) is Wrench and vars(got[n]) == vars(want[n])
        assert got[n].force is want[n].force and got[n].torque is want[n].torque  # no copy
    with pytest.raises(dataclasses.FrozenInstanceError):
        got["left_foot"].force = np.zeros(3)  # type: ignore[misc]
    with pytest.raises(ValueError, match="zip"):
        make_wrenches(names, forces[:3], torques)


def test_fast_builders_fill_every_field_as_the_constructors_do():
    f, t = np.array([1.0, 2.0, 3.0]), np.array([-1.0, 0.5, 0.0])
    w = make_wrench(f, t)
    assert type(w) is Wrench and vars(w) == vars(Wrench(f, t))
    assert list(vars(w)) == [x.name for x in dataclasses.fields(Wrench)]
    imu = make_imu(np.array([1.0, 0, 0, 0]), f, t)
    assert list(vars(imu)) == [x.name for x in dataclasses.fields(ImuReading)]
    assert imu.gyro is f and imu.accelerometer is t
    world, local = {"a": w}, {"a": make_wrench(t, f)}
    meas = make_measurements(0.25, f, t, imu, world, local)
    ref = Measurements(0.25, f, t, imu, world, local)
    assert list(vars(meas)) == [x.name for x in dataclasses.fields(Measurements)]
    assert vars(meas) == vars(ref) and meas.t == 0.25
    assert all(vars(meas)[k] is vars(ref)[k] for k in ("q", "qdot", "imu", "wrenches"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        meas.t = 1.0  # type: ignore[misc]


def test_make_wrench_frames_is_make_wrenches_on_both_frames():
    rng = np.random.default_rng(3)
    names = ("right_foot", "left_foot", "right_hand", "left_hand")
    world, local = rng.normal(size=(8, 3)), rng.normal(size=(8, 3))
    got_w, got_l = make_wrench_frames(names, world, local)
    for got, rows in ((got_w, world), (got_l, local)):
        want = make_wrenches(names, list(rows[:4]), list(rows[4:]))
        assert list(got) == list(names)
        for i, n in enumerate(names):
            assert type(got[n]) is Wrench
            assert got[n].force.tobytes() == want[n].force.tobytes()
            assert got[n].torque.tobytes() == want[n].torque.tobytes()
            assert np.shares_memory(got[n].force, rows) and got[n].force.base is rows  # views
            np.testing.assert_array_equal(got[n].torque, rows[4 + i])
    with pytest.raises(ValueError, match="4 sensors need 2 x 4 rows, got 8 and 6"):
        make_wrench_frames(names, world, local[:6])
