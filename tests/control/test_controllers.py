"""The push-wall controllers in closed loop (shortened pushes) and their fault handling."""

import dataclasses
import math

import numpy as np
import pytest

from balance_sim.control.factory import make_controller
from balance_sim.control.interface import ControllerStatus, Telemetry
from balance_sim.exceptions import InputError
from balance_sim.robot import names
from balance_sim.runner import run_scenario, scene_config
from balance_sim.scenario import SCENARIO_DIR, load_scenario
from balance_sim.sim.plant import Plant

PUSH_WALL = SCENARIO_DIR / "push_wall.toml"
#: A shortened push: reach 1 s, touch the wall, ramp, a short hold, release.
SHORT = {
    "controller.hand.reach_time": 1.0,
    "force.approach": 3.5,
    "force.ramp_down": 0.5,
    "force.rest": 1.0,
}


def _run(**overrides):
    loaded = load_scenario(PUSH_WALL, {**SHORT, **overrides})
    return loaded.scenario, run_scenario(loaded, out_dir=None, log=False, progress=False)


@pytest.fixture(scope="module")
def qp_run():
    return _run(**{"force.target": 40.0, "force.ramp_up": 2.0, "force.hold": 2.0})


def _hold_com_error(res, force):
    """Ground-truth CoM x minus its target over the last second of the hold, m."""
    s = res.series
    hold = s["hand_force_target"] == force
    late = hold & (s.t >= s.t[hold][-1] - 1.0)
    return s["com_gt"][late, 0] - s["com_target"][late, 0]


def test_the_closed_loop_removes_the_servo_sag_of_the_open_loop_ik(qp_run):
    _, closed = qp_run
    _, open_loop = _run(
        **{
            "force.target": 40.0,
            "force.ramp_up": 2.0,
            "force.hold": 2.0,
            "controller.ik.closed_loop": False,
        }
    )
    e_closed = np.mean(np.abs(_hold_com_error(closed, 40.0)))
    e_open = np.mean(np.abs(_hold_com_error(open_loop, 40.0)))
    # the open-loop IK believes its CoM is on target while the sagging body is
    # about 1.5 mm behind (stiff servos: kp 3000); closed, a few tenths of a mm
    assert e_open > 1e-3
    assert e_closed < e_open / 4


@pytest.fixture(scope="module")
def fixed_run():
    # the baseline is asked for the full 60 N: statics says it stops near 38 N
    return _run(
        **{
            "controller.kind": "fixed-com",
            "force.target": 60.0,
            "force.ramp_up": 3.0,
            "force.hold": 1.5,
        }
    )


def test_centroidal_qp_holds_40_N_with_the_com_shift_statics_asks_for(qp_run):
    sc, res = qp_run
    m = res.metrics
    assert res.status == "ok", res.events
    assert abs(m["hold_force_mean_N"] - 40.0) <= 2.0
    assert m["hold_force_rmse_N"] <= 3.0
    assert m["max_foot_tilt_deg"] < 1.0
    assert m["max_foot_slip_m"] < 0.005
    # ground-truth CoM shift against h F / (m g)
    predicted = sc.scene.palm_height * 40.0 / (m["mass_kg"] * 9.81)
    assert m["com_shift_at_target_m"] == pytest.approx(predicted, rel=0.15)
    assert m["observer_com_error_max_m"] < 0.01
    # the real CoM tracked the target: the IK is closed on the observed robot
    assert np.max(np.abs(_hold_com_error(res, 40.0))) < 0.005
    # the state machine went through its phases, each transition an event
    texts = [e for _, e in res.events]
    for step in ("reach -> approach", "approach -> push", "push -> release", "release -> rest"):
        assert any(step in e for e in texts), texts


def test_fixed_com_fails_the_way_statics_predicts(fixed_run):
    sc, res = fixed_run
    m = res.metrics
    limit = m["predicted_baseline_limit_N"]
    assert 20.0 <= limit <= 40.0  # the default geometry (m g d / h)
    assert m["max_sustained_force_N"] == pytest.approx(limit, rel=0.35)
    assert m["max_sustained_force_N"] < 0.7 * 60.0
    # it never reached the target, and the run still ended with its metrics
    assert m["hold_force_mean_N"] < 0.75 * 60.0
    assert math.isfinite(m["duration_s"]) and m["duration_s"] == pytest.approx(
        sc.sim_duration, abs=0.01
    )
    # the CoM stayed where it was (the baseline's definition), not h F / (m g) forward
    assert abs(m["com_shift_at_target_m"]) < 0.03


@pytest.fixture
def standing():
    loaded = load_scenario(PUSH_WALL)
    plant = Plant(scene=scene_config(loaded.scenario))
    ctrl = make_controller(
        loaded.scenario, loaded.source, ground_truth=lambda: plant.ground_truth(False)
    )
    ctrl.reset(plant.read())
    return loaded, plant, ctrl


def test_a_nan_reading_holds_the_last_command(standing):
    _, plant, ctrl = standing
    meas = plant.read()
    good = ctrl.step(meas, meas.t)
    bad = dataclasses.replace(meas, q=np.full_like(meas.q, np.nan))
    out = ctrl.step(bad, meas.t + 0.005)
    assert out.status is ControllerStatus.SENSOR_FAULT
    assert np.all(np.isfinite(out.q_target))
    np.testing.assert_array_equal(out.q_target, good.q_target)
    assert out.telemetry.events


def test_an_infeasible_target_falls_back_to_the_largest_force_balanced(standing):
    _, plant, ctrl = standing
    meas = plant.read()
    state = ctrl.observer.update(meas)
    tel = Telemetry()
    ctrl._f_applied = 40.0
    assert ctrl._com_and_split(state, 40.0, tel) is ControllerStatus.OK
    assert ctrl._f_applied == 40.0
    # 10 kN on the palm: no friction of the feet can balance it
    tel = Telemetry()
    ctrl._f_applied = 1e4
    assert ctrl._com_and_split(state, 1e4, tel) is ControllerStatus.INFEASIBLE
    limit = ctrl._f_applied
    # the largest force the probe balances, to the bisection's 1 N
    feet = ctrl.foot_contacts(state)
    palm = ctrl.palm_contact(state, limit)
    assert 0.0 < limit < 1e4
    assert ctrl.limiter.feasible(feet, palm, limit)
    assert not ctrl.limiter.feasible(feet, palm, limit + ctrl.limiter.tolerance)
    assert tel.qp_status == "solved" and tel.scalars["force_limit_N"] == limit
    assert np.all(ctrl._com_raw <= ctrl.com_bounds[:, 1] + 1e-9)
    assert any("falling back to the largest force balanced" in e for e in tel.events)


def test_an_infeasible_qp_holds_the_com_target(standing, monkeypatch):
    _, plant, ctrl = standing
    meas = plant.read()
    state = ctrl.observer.update(meas)
    tel = Telemetry()
    assert ctrl._com_and_split(state, 40.0, tel) is ControllerStatus.OK
    held = ctrl._com_raw.copy()
    # without the fallback (a limiter that grants every target) the QP is infeasible
    monkeypatch.setattr(ctrl.limiter, "update", lambda feet, palm, target: target)
    tel = Telemetry()
    assert ctrl._com_and_split(state, 1e4, tel) is ControllerStatus.INFEASIBLE
    assert tel.qp_status == "infeasible"
    np.testing.assert_array_equal(ctrl._com_raw, held)
    assert any("held" in e for e in tel.events)


def test_the_fault_is_logged_once_and_the_controller_recovers(standing):
    _, plant, ctrl = standing
    meas = plant.read()
    bad = dataclasses.replace(meas, q=np.full_like(meas.q, np.nan))
    first = ctrl.step(bad, meas.t)
    second = ctrl.step(bad, meas.t + 0.005)
    assert first.telemetry.events == ["state estimate not finite; joint command held"]
    assert second.telemetry.events == []
    again = ctrl.step(meas, meas.t + 0.01)
    assert again.status is ControllerStatus.OK
    assert again.telemetry.events == ["state estimate valid again"]


def test_same_inputs_same_commands():
    """Two controllers on two plants from the same scenario command the same joints."""
    outs = []
    for _ in range(2):
        loaded = load_scenario(PUSH_WALL)
        plant = Plant(scene=scene_config(loaded.scenario))
        ctrl = make_controller(
            loaded.scenario, loaded.source, ground_truth=lambda p=plant: p.ground_truth(False)
        )
        ctrl.reset(plant.read())
        qs = []
        for _ in range(100):
            m = plant.read()
            out = ctrl.step(m, m.t)
            plant.apply(out.q_target)
            plant.step(loaded.scenario.substeps)
            qs.append(out.q_target)
        outs.append(np.array(qs))
    np.testing.assert_array_equal(outs[0], outs[1])


def test_factory_errors_name_the_file_and_the_field(tmp_path):
    loaded = load_scenario(PUSH_WALL, {"controller.hand.admittance_push": -1.0})
    with pytest.raises(InputError) as e:
        make_controller(loaded.scenario, loaded.source)
    assert str(e.value).startswith(f"{PUSH_WALL}: field 'controller.hand.admittance_push'")
    text = PUSH_WALL.read_text()
    no_palm = text[: text.index("# Palm:")] + text[text.index("[force]") :]
    p = tmp_path / "no_palm.toml"
    p.write_text(no_palm)
    loaded = load_scenario(p)
    with pytest.raises(InputError, match=r"'contact'.*no contact on site 'r_palm'"):
        make_controller(loaded.scenario, loaded.source)


def test_a_nan_hand_reading_releases_the_palm_and_balance_goes_on():
    loaded = load_scenario(PUSH_WALL, {**SHORT, "force.target": 40.0, "force.ramp_up": 2.0})
    plant = Plant(scene=scene_config(loaded.scenario))
    ctrl = make_controller(
        loaded.scenario, loaded.source, ground_truth=lambda: plant.ground_truth(False)
    )
    ctrl.reset(plant.read())
    events, statuses, palm_x = [], [], []
    for _ in range(int(5.0 / 0.005)):
        m = plant.read()
        if m.t >= 4.5:  # mid-ramp, pressing the wall
            w = m.wrenches["RightHandForceSensor"]
            nan = type(w)(np.full(3, np.nan), np.full(3, np.nan))
            local = {**m.wrenches, "RightHandForceSensor": nan}
            m = dataclasses.replace(m, wrenches=local)
        out = ctrl.step(m, m.t)
        plant.apply(out.q_target)
        plant.step(loaded.scenario.substeps)
        events += out.telemetry.events
        if m.t >= 4.5:
            statuses.append(out.status)
            palm_x.append(plant.ground_truth(False).sites["r_palm"][0])
        assert np.all(np.isfinite(out.q_target))
    assert "RightHandForceSensor reads non-finite values: its law holds" in events
    assert set(statuses) == {ControllerStatus.SENSOR_FAULT}
    assert plant.status == "ok"
    # the safe behaviour: the palm does not wind into the wall (within a
    # millimetre); the frozen target ramps to 0 and the palm backs off
    assert max(palm_x) - palm_x[0] < 1e-3
    assert palm_x[-1] < palm_x[0] - 0.003
    assert any(e.startswith("sensor fault: RightHandForceSensor reads non-finite") for e in events)


def test_com_smoother_slew_limits_then_filters():
    from balance_sim.control.controllers import ComSmoother

    dt, speed, tau = 0.005, 0.1, 0.05
    sm = ComSmoother(speed, tau, dt, np.zeros(2), np.zeros(2))
    sm.reset(np.array([0.01, -0.02]))
    target = np.array([0.11, 0.08])  # 0.1 m away along (1, 1)/sqrt(2)
    slewed, value = np.array([0.01, -0.02]), np.array([0.01, -0.02])
    a = dt / (tau + dt)
    for _ in range(600):  # 0.14 m at 0.1 m/s: 1.4 s, then the filter settles
        step = target - slewed
        norm = np.linalg.norm(step)
        if norm > speed * dt:
            step = step * (speed * dt / norm)
        slewed = slewed + step
        value = value + a * (slewed - value)
        out = sm.update(target)
        np.testing.assert_allclose(out, value, rtol=0, atol=1e-15)
        # the slew limit: never faster than max_speed
        assert np.linalg.norm(sm.slewed - (slewed - step)) <= speed * dt * (1 + 1e-12)
    np.testing.assert_allclose(sm.value, target, atol=1e-9)  # settled


def test_the_palm_contact_is_the_freshly_validated_one_and_the_feet_hold_their_anchors(
    standing,
):
    from balance_sim.balance.contact import Contact, ContactMode

    _, plant, ctrl = standing
    meas = plant.read()
    state = ctrl.observer.update(meas)
    spec = ctrl.palm_spec
    frame = state.frames[ctrl.palm_site]
    palm = ctrl.palm_contact(state, 35.0)
    fresh = Contact(
        name=spec.name,
        position=np.array(frame.position),
        rotation=np.array(frame.rotation),
        half_length=spec.half_length,
        half_width=spec.half_width,
        friction=spec.friction,
        mode=ContactMode.PRESCRIBED,
        normal_force=35.0,
    )
    for name in ("name", "half_length", "half_width", "friction", "mode", "normal_force"):
        assert getattr(palm, name) == getattr(fresh, name), name
    np.testing.assert_array_equal(palm.position, fresh.position)
    np.testing.assert_array_equal(palm.rotation, fresh.rotation)
    assert palm.sliding_direction is None and palm.max_normal_force is None
    # its own copies of the frame: the observer may reuse its arrays
    assert palm.position is not frame.position and palm.rotation is not frame.rotation
    # the sole commands are built once; each tick sets only their vertical velocity
    cmds = {site: cmd for site, cmd in ctrl._feet_cmds.items()}
    for k in range(3):
        ctrl.step(plant.read(), meas.t + 0.005 * (k + 1))
        z_dot = ctrl.foot_force.z_dot
        assert z_dot != 0.0
        for site, (pos, rot) in ctrl._anchors.items():
            cmd = ctrl._feet_cmds[site]
            assert cmd is cmds[site]
            np.testing.assert_array_equal(cmd.position, pos)
            np.testing.assert_array_equal(cmd.rotation, rot)
            np.testing.assert_array_equal(cmd.feed, [False, False, True, False, False, False])
            sign = -1.0 if site == names.L_SOLE else 1.0
            np.testing.assert_array_equal(cmd.twist, [0.0, 0.0, sign * z_dot, 0.0, 0.0, 0.0])
            np.testing.assert_array_equal(cmd.feedforward, 0.0)


def test_the_same_contacts_reuse_their_support_area_and_new_ones_recompute_it(standing):
    from balance_sim.balance.support_area import support_area

    _, plant, ctrl = standing
    state = ctrl.observer.update(plant.read())
    feet = ctrl.foot_contacts(state)
    fresh = support_area(feet, ctrl.mass, ctrl.gravity, method=ctrl.config.csa_method)
    assert ctrl._com_and_split(state, 0.0, Telemetry()) is ControllerStatus.OK
    first_com = ctrl._com_raw.copy()
    # the feet alone, the same objects: the area is the memo's, equal to a fresh one
    assert ctrl._com_and_split(state, 0.0, Telemetry()) is ControllerStatus.OK
    assert ctrl._csa_memo[0] == tuple(feet)
    np.testing.assert_array_equal(ctrl._support, fresh.vertices)
    np.testing.assert_array_equal(ctrl._com_raw, first_com)
    # the palm pressing: new contacts, a new area (the palm's force moves it)
    assert ctrl._com_and_split(state, 40.0, Telemetry()) is ControllerStatus.OK
    palm = ctrl.palm_contact(state, 40.0)
    pushed = support_area([*feet, palm], ctrl.mass, ctrl.gravity, method=ctrl.config.csa_method)
    np.testing.assert_allclose(ctrl._support, pushed.vertices, atol=1e-12)
    assert not np.allclose(pushed.centroid(), fresh.centroid(), atol=1e-3)
    # back to the feet alone: recomputed (the memo held the palm's stance), the same area
    assert ctrl._com_and_split(state, 0.0, Telemetry()) is ControllerStatus.OK
    np.testing.assert_array_equal(ctrl._support, fresh.vertices)


def test_rot_exp_is_the_rotation_of_the_rotation_vector():
    from scipy.spatial.transform import Rotation

    from balance_sim.control.controllers import _rot_exp

    rng = np.random.default_rng(8)
    for _ in range(200):
        w = rng.normal(size=3) * 10 ** rng.uniform(-6, 0.4)
        np.testing.assert_allclose(_rot_exp(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-14)
    np.testing.assert_array_equal(_rot_exp(np.zeros(3)), np.eye(3))
    # the identity it adds to is not altered by a caller
    r = _rot_exp(np.array([0.0, 0.0, 0.5]))
    r[:] = 0.0
    np.testing.assert_allclose(_rot_exp(np.array([0.0, 0.0, 1e-3]))[2], [0.0, 0.0, 1.0])


def test_the_first_touch_neither_bounces_nor_hits_the_wall():
    # push_wall up to 0.5 s after the touch (2.72 s). With the preload stepped
    # in (hand.preload_time = 0) the body's reaction to the CoM's start carried
    # the palm 0.8 mm off the wall, the force fell to 0 and the palm came back
    # with a 17 N impact; ramped in, the contact never opens.
    loaded = load_scenario(PUSH_WALL, {"duration": 3.25})
    res = run_scenario(loaded, out_dir=None, log=False, progress=False)
    s = res.series
    t, f = s.t, s["hand_force_measured"]
    touch = int(np.argmax(s["phase"] == 2.0))  # approach -> push
    assert 2.5 < t[touch] < 2.9
    after = (t > t[touch]) & (t <= t[touch] + 0.45)
    assert np.nanmax(f[after]) < 10.0  # no impact
    assert np.nanmin(f[after]) > 0.5  # the contact stays closed
    palm_x = s["palm_gt"][:, 0]
    assert palm_x[touch] - palm_x[after].min() < 1e-4  # the palm does not back off
    # the preload is all in by 0.5 s and the QP's CoM moved to balance it
    # (h F / (m g) = 1.1 m * 5 N / (39 kg * 9.81 m/s^2) = 14 mm)
    end = t >= t[touch] + 0.5
    assert s["hand_force_target"][end] == pytest.approx(5.0)
    com_raw = s["ctl/com_raw_x"][end] - s["ctl/com_raw_x"][touch - 1]
    assert com_raw == pytest.approx(0.0144, abs=0.002)
