"""The push-wall controller in closed loop (shortened pushes), its CoM strategies and faults."""

import dataclasses
import math

import numpy as np
import pytest

from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.support_area import support_area
from balance_sim.control.interface import ControllerStatus, Telemetry
from balance_sim.exceptions import InputError
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.runner import run_scenario, scene_config
from balance_sim.scenario import SCENARIO_DIR, build_controller, load_scenario
from balance_sim.sim.plant import Plant

PUSH_WALL = SCENARIO_DIR / "push_wall.toml"
#: A shortened push: reach 1 s, touch the wall, ramp, a short hold, release.
SHORT = {
    "controller.hand.reach_time": 1.0,
    "force.approach": 3.5,
    "force.ramp_down": 0.5,
    "force.rest": 1.0,
}


def _run(on_tick=None, **overrides):
    loaded = load_scenario(PUSH_WALL, {**SHORT, **overrides})
    res = run_scenario(loaded, out_dir=None, log=False, progress=False, on_tick=on_tick)
    return loaded.scenario, res


#: The 40 N push of :func:`qp_run`.
PUSH_40 = {"force.target": 40.0, "force.ramp_up": 2.0, "force.hold": 2.0}


@pytest.fixture(scope="module")
def qp_run():
    return _run(**PUSH_40)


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
    # the baseline is asked for the full 60 N: statics says it stops near 38 N;
    # each tick's true wrenches and sites are kept for the moment balance
    truths = []
    sc, res = _run(
        on_tick=lambda plant, measured, out: truths.append(plant.ground_truth(False)),
        **{
            "controller.kind": "fixed-com",
            "force.target": 60.0,
            "force.ramp_up": 3.0,
            "force.hold": 1.5,
        },
    )
    return sc, res, truths


def test_centroidal_qp_holds_40_N_with_the_com_shift_statics_asks_for(qp_run):
    sc, res = qp_run
    m = res.metrics
    assert res.status == "ok", res.events
    # measured with the default (realistic) sensing: mean 40.60 N, rmse
    # 1.98 N, ratio 0.995, lag 0.25 s (ideal sensing: 40.38 N, 1.07 N,
    # 0.990); the bounds are those plus a stated margin (0.2 N, 0.4 N, 0.04,
    # 0.05 s)
    assert abs(m["hold_force_mean_N"] - 40.0) <= 0.8
    assert m["hold_force_rmse_N"] <= 2.4
    assert m["max_foot_tilt_deg"] < 0.1
    assert m["max_foot_slip_m"] < 0.001
    # ground-truth CoM shift against h F / (m g)
    predicted = sc.scene.palm_height * 40.0 / (m["mass_kg"] * 9.81)
    assert m["com_shift_at_target_m"] == pytest.approx(predicted, rel=0.05)
    assert m["com_shift_ratio"] == pytest.approx(1.0, abs=0.05)
    # the CoM task's second-order reference lags a ramp by D / K = 0.258 s
    assert 0.2 <= m["com_lag_s"] <= 0.3
    # the IK aims 0.015 s ahead on the reference (ComGains.lead): the body's
    # CoM lags it by 0.03 s over these ramps (0.04 s with lead 0; 0.005 s
    # when the 0.5 s ramp down is 2 s like the ramp up)
    assert m["com_tracking_lag_s"] <= 0.035 + 1e-9
    assert m["observer_com_error_max_m"] < 0.01
    # the real CoM tracked the target: the IK is closed on the observed robot
    assert np.max(np.abs(_hold_com_error(res, 40.0))) < 0.005
    # the state machine went through its phases, each transition an event
    texts = [e for _, e in res.events]
    for step in ("reach -> approach", "approach -> push", "push -> release", "release -> rest"):
        assert any(step in e for e in texts), texts


def test_the_palm_force_error_follows_the_com_s_acceleration(qp_run):
    """At the ramps' corners the CoM accelerates; the wall takes part of m a.

    The centroidal QP is static: the force a CoM acceleration needs is not in
    its plan. Measured over the ramps: error = -k a with k about 20-30 kg
    (of the robot's 39), correlation below -0.8.
    """
    _, res = qp_run
    s = res.series
    t, c = s.t, s["com_gt"][:, 0]
    box = np.ones(10) / 10  # 50 ms
    v = np.gradient(np.convolve(c, box, "same"), t)
    a = np.gradient(np.convolve(v, box, "same"), t)
    target = s["hand_force_target"]
    ramps = (target > 6.0) & (target < 39.9)
    ramps &= t > t[0] + 0.1  # away from the convolution's edge
    e = s["hand_force_measured"] - target
    k, _ = np.polyfit(a[ramps], e[ramps], 1)
    assert -39.0 < k < -10.0
    assert np.corrcoef(a[ramps], e[ramps])[0, 1] < -0.8


def test_fixed_com_fails_the_way_statics_predicts(fixed_run):
    sc, res, _ = fixed_run
    m = res.metrics
    limit = m["predicted_baseline_limit_N"]
    assert 20.0 <= limit <= 40.0  # the default geometry (m g d / h)
    # flat-footed (soles level, CoPs 3 mm inside) up to statics' limit less the
    # margin's share, m g (d - 3 mm) / h = 0.97 limit; measured 37.53 N (0.988;
    # ideal sensing 36.85 N, 0.971)
    assert m["max_flat_footed_force_N"] == pytest.approx(limit, rel=0.05)
    assert m["max_flat_footed_force_N"] < limit
    # the ramp (55 / 3 N/s) passes the limit without a hold: the force held
    # 0.5 s flat-footed is the flat-footed maximum less half a second of ramp
    # (28.36 N), less the force's ripple, which the window's minimum takes
    # and the maximum does not: measured 26.29 N (ideal sensing, a smoother
    # force: 27.51 N against 27.52 N)
    ramp = (60.0 - sc.controller.hand.preload) / 3.0
    held = m["max_flat_footed_force_N"] - 0.5 * ramp
    assert held - 2.5 <= m["max_sustained_force_N"] <= held
    # beyond it the soles rest on their heel edges (CoP at -0.12 m) and hold a
    # plateau a little above statics (measured 39.96 N, 1.052 limit)
    assert limit < m["max_sustained_tilt_only_N"] < 1.1 * limit
    # it never reached the target, and the run still ended with its metrics
    assert m["hold_force_mean_N"] < 0.75 * 60.0
    assert math.isfinite(m["duration_s"]) and m["duration_s"] == pytest.approx(
        sc.sim_duration, abs=0.01
    )
    # the CoM stayed where it was (the baseline's definition), not h F / (m g) forward
    assert abs(m["com_shift_at_target_m"]) < 0.03


def test_the_heel_edge_plateau_is_the_moment_balance_about_the_heel_edge(fixed_run):
    """On its heel edges the baseline pushes past statics' m g d / h: why, from the wrenches.

    About the heel edge (the y axis through the soles' back edge, z = 0) the
    true wrenches balance: m g d_G - x_p f_z + tau_palm + M_soles = h |f_x|
    (d_G: the CoM ahead of the edge; f: the wall's force on the palm, at
    x_p ahead of the edge and h up). Measured over the hold's last second:
    the CoM 15 mm further back than at rest (d_G 0.094 m), but the wall's
    friction pushes the palm down (f_z = -12.4 N) 0.62 m ahead of the edge,
    7.7 N m that the CoM alone would not give; residual 0.1 N m of h |f_x| =
    44.5 N m.
    """
    _, res, truths = fixed_run
    s = res.series
    mg = res.metrics["mass_kg"] * 9.81
    t = s.t
    hold = s["hand_force_target"] == 60.0
    late = hold & (t >= t[hold][-1] - 1.0)
    assert len(truths) == len(s)  # one truth per recorded tick (just after it)
    rows = np.flatnonzero(late)
    heel = min(truths[0].sites[site][0] for site in ("r_sole", "l_sole")) - 0.12
    d0 = truths[0].com[0] - heel
    terms = []
    for k in rows:
        gt = truths[k]
        w, p = gt.wrenches, gt.sites
        f, tau = w["r_palm"].force, w["r_palm"].torque
        soles = sum(
            p[site][2] * w[site].force[0] - (p[site][0] - heel) * w[site].force[2]
            + w[site].torque[1]
            for site in ("r_sole", "l_sole")
        )  # fmt: skip
        terms.append(
            (gt.com[0] - heel, f[0], f[2], p["r_palm"][0] - heel, p["r_palm"][2], tau[1], soles)
        )
    d, fx, fz, xp, zp, tau_y, soles = np.mean(np.array(terms), axis=0)
    residual = mg * d + zp * fx - xp * fz + tau_y + soles
    assert abs(residual) < 2.0  # N m, of h |f_x| = 44.5
    assert fz < -5.0  # the wall pushes the palm down
    assert -xp * fz > 4.0  # and that moment holds the push up
    assert d < d0 - 0.005  # while the CoM drifted back


@pytest.fixture
def standing():
    loaded = load_scenario(PUSH_WALL)
    plant = Plant(HRP4, scene=scene_config(loaded.scenario))
    ctrl = build_controller(loaded, ground_truth=lambda: plant.ground_truth(False))
    ctrl.reset(plant.read())
    return loaded, plant, ctrl


def _plan(ctrl, state, force):
    """The CoM strategy's plan for a hand force (N), with its telemetry."""
    tel = Telemetry()
    palm = lambda f: ctrl.hand.contact(state, f)  # noqa: E731
    return ctrl.strategy.plan(state, ctrl.contacts, palm, force, tel), tel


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
    state = ctrl.observer.update(plant.read())
    plan, _ = _plan(ctrl, state, 40.0)
    assert plan.status is ControllerStatus.OK and plan.hand_force == 40.0
    # 10 kN on the palm: no friction of the feet can balance it
    plan, tel = _plan(ctrl, state, 1e4)
    assert plan.status is ControllerStatus.INFEASIBLE
    limit = plan.hand_force
    # the largest force the probe balances, to the bisection's 1 N
    limiter = ctrl.strategy.limiter
    feet = ctrl.contacts.feet(state)
    palm = ctrl.hand.contact(state, limit)
    assert 0.0 < limit < 1e4
    assert limiter.feasible(feet, palm, limit)
    assert not limiter.feasible(feet, palm, limit + limiter.tolerance)
    assert tel.qp_status == "solved" and tel.scalars["force_limit_N"] == limit
    # the QP balanced the limit: the wall pushes the palm back with it, the CoM in its box
    normal = palm.rotation[:, 2]  # into the robot
    assert plan.wrenches["right_hand"].force @ normal == pytest.approx(limit)
    bounds = ctrl.strategy.com_bounds
    assert np.all(plan.com >= bounds[:, 0] - 1e-9) and np.all(plan.com <= bounds[:, 1] + 1e-9)
    assert any("falling back to the largest force balanced" in e for e in tel.events)


def test_an_infeasible_qp_holds_the_com_target(standing, monkeypatch):
    _, plant, ctrl = standing
    state = ctrl.observer.update(plant.read())
    held, _ = _plan(ctrl, state, 40.0)
    assert held.status is ControllerStatus.OK
    # without the fallback (a limiter that grants every target) the QP is infeasible
    monkeypatch.setattr(ctrl.strategy.limiter, "update", lambda feet, palm, target: target)
    plan, tel = _plan(ctrl, state, 1e4)
    assert plan.status is ControllerStatus.INFEASIBLE
    assert tel.qp_status == "infeasible"
    np.testing.assert_array_equal(plan.com, held.com)
    assert plan.sole_forces == held.sole_forces
    # (10 kN empties the paper's CoM support area before the QP is asked)
    assert tel.events == ["CoM support area empty; CoM target and feet split held"]
    # logged once: the next infeasible tick adds no event
    assert _plan(ctrl, state, 1e4)[1].events == []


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
        plant = Plant(HRP4, scene=scene_config(loaded.scenario))
        ctrl = build_controller(loaded, ground_truth=lambda p=plant: p.ground_truth(False))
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


def test_errors_name_the_file_and_the_field(tmp_path):
    with pytest.raises(InputError) as e:
        load_scenario(PUSH_WALL, {"controller.hand.admittance_push": -1.0})
    # an override's error names the override (issue 16), the file's errors the file
    msg = "override 'controller.hand.admittance_push': field 'controller.hand.admittance_push'"
    assert str(e.value).startswith(msg)
    text = PUSH_WALL.read_text()
    no_palm = text[: text.index("# Palm:")] + text[text.index("[force]") :]
    p = tmp_path / "no_palm.toml"
    p.write_text(no_palm)
    loaded = load_scenario(p)  # a valid file: only this controller needs the palm
    with pytest.raises(
        InputError,
        match=r"'contact'.*needs a hand contact, on r_palm or l_palm; the scenario has none",
    ) as e:
        build_controller(loaded)
    assert str(e.value).startswith(str(p))


def test_a_nan_hand_reading_releases_the_palm_and_balance_goes_on():
    loaded = load_scenario(PUSH_WALL, {**SHORT, "force.target": 40.0, "force.ramp_up": 2.0})
    plant = Plant(HRP4, scene=scene_config(loaded.scenario))
    ctrl = build_controller(loaded, ground_truth=lambda: plant.ground_truth(False))
    ctrl.reset(plant.read())
    events, statuses, palm_x = [], [], []
    for _ in range(int(5.0 / 0.005)):
        m = plant.read()
        if m.t >= 4.5:  # mid-ramp, pressing the wall
            w = m.wrenches["r_palm"]
            nan = type(w)(np.full(3, np.nan), np.full(3, np.nan))
            local = {**m.wrenches, "r_palm": nan}
            m = dataclasses.replace(m, wrenches=local)
        out = ctrl.step(m, m.t)
        plant.apply(out.q_target)
        plant.step(loaded.scenario.substeps)
        events += out.telemetry.events
        if m.t >= 4.5:
            statuses.append(out.status)
            palm_x.append(plant.ground_truth(False).sites["r_palm"][0])
        assert np.all(np.isfinite(out.q_target))
    assert "r_palm force sensor reads non-finite values: its law holds" in events
    assert set(statuses) == {ControllerStatus.SENSOR_FAULT}
    assert plant.status == "ok"
    # the safe behaviour: the palm does not wind into the wall (within a
    # millimetre); the frozen target ramps to 0 and the palm backs off
    assert max(palm_x) - palm_x[0] < 1e-3
    assert palm_x[-1] < palm_x[0] - 0.003
    assert any(e.startswith("sensor fault: r_palm force sensor reads non-finite") for e in events)


def test_the_palm_contact_is_a_freshly_validated_one_at_the_observed_palm(standing):
    _, plant, ctrl = standing
    state = ctrl.observer.update(plant.read())
    spec = ctrl.hand.contact_spec
    frame = state.frames[ctrl.hand.site]
    palm = ctrl.hand.contact(state, 35.0)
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


def test_the_support_area_is_the_one_of_the_contacts_in_use(standing):
    _, plant, ctrl = standing
    state = ctrl.observer.update(plant.read())
    feet = ctrl.contacts.feet(state)
    method = ctrl.config.csa_method
    fresh = support_area(feet, ctrl.mass, ctrl.gravity, method=method)
    first, _ = _plan(ctrl, state, 0.0)
    np.testing.assert_array_equal(first.support, fresh.vertices)
    # the same stance again: the same area and CoM target
    again, _ = _plan(ctrl, state, 0.0)
    np.testing.assert_array_equal(again.support, fresh.vertices)
    np.testing.assert_array_equal(again.com, first.com)
    # the palm pressing: the area of the feet and the palm (the palm's force moves it)
    pushed_plan, _ = _plan(ctrl, state, 40.0)
    palm = ctrl.hand.contact(state, 40.0)
    pushed = support_area([*feet, palm], ctrl.mass, ctrl.gravity, method=method)
    np.testing.assert_allclose(pushed_plan.support, pushed.vertices, atol=1e-12)
    assert not np.allclose(pushed.centroid(), fresh.centroid(), atol=1e-3)
    # back to the feet alone: the feet's area again
    back, _ = _plan(ctrl, state, 0.0)
    np.testing.assert_array_equal(back.support, fresh.vertices)


def test_the_fixed_com_baseline_holds_the_com_and_splits_the_load_evenly():
    loaded = load_scenario(PUSH_WALL, {"controller.kind": "fixed-com"})
    plant = Plant(HRP4, scene=scene_config(loaded.scenario))
    ctrl = build_controller(loaded)
    meas = plant.read()
    ctrl.reset(meas)
    state = ctrl.observer.update(meas)
    plan, tel = _plan(ctrl, state, 30.0)
    np.testing.assert_allclose(plan.com, np.array(state.com)[:2], atol=1e-12)
    total = state.sole_forces["r_sole"] + state.sole_forces["l_sole"]
    assert total > 100.0  # standing on both soles
    assert plan.sole_forces == {"r_sole": 0.5 * total, "l_sole": 0.5 * total}
    assert plan.hand_force == 30.0 and plan.status is ControllerStatus.OK
    assert plan.support is None and plan.wrenches == {} and tel.qp_status == ""


def test_the_first_touch_neither_bounces_nor_hits_the_wall():
    # push_wall up to 0.5 s after the touch (2.72 s). With the preload stepped
    # in (hand.preload_time = 0) the body's reaction to the CoM's start carried
    # the palm 0.8 mm off the wall, the force fell to 0 and the palm came back
    # with a 17 N impact; ramped in, the contact never opens. Measured with
    # the simulator's readings (robot.sensors.kind = "ideal"): under the
    # default realistic sensing the palm still neither hits (5.1 N at most)
    # nor backs off (0.08 mm), but the force falls to the sensor's noise
    # (-0.39 N to 0.6 N from 2.74 s to 2.90 s) before the ramp takes it up.
    loaded = load_scenario(PUSH_WALL, {"duration": 3.25, "robot.sensors.kind": "ideal"})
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


class _WithoutWarmUp:
    """A controller seen without its ``warm_up``: the runner resets it and starts the loop."""

    def __init__(self, controller):
        self._controller = controller

    def reset(self, measurements):
        self._controller.reset(measurements)

    def step(self, measurements, t):
        return self._controller.step(measurements, t)


@pytest.mark.slow
def test_the_warm_up_leaves_the_run_as_it_was_bit_for_bit(qp_run):
    # the runner warms the controller up (one dry tick, then reset): if reset
    # left any part of the dry tick behind, the trajectory would differ
    assert hasattr(build_controller(load_scenario(PUSH_WALL), ground_truth=None), "warm_up")
    loaded = load_scenario(PUSH_WALL, {**SHORT, **PUSH_40})
    res = run_scenario(
        loaded,
        log=False,
        progress=False,
        controller_factory=lambda loaded, ground_truth: _WithoutWarmUp(
            build_controller(loaded, ground_truth=ground_truth)
        ),
    )
    assert res.metrics["state_sha256"] == qp_run[1].metrics["state_sha256"]
    assert res.status == qp_run[1].status
