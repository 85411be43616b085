"""Faults: validation of [[fault]] tables, the injector's effect on plant and readings."""

import numpy as np
import pytest
from doubles import HoldPosture, standing_scenario

from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.robots import hrp4
from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.runner import run_scenario
from balance_sim.scenario import SCENARIO_DIR, load_scenario
from balance_sim.sim.faults import FaultInjector
from balance_sim.sim.plant import Plant
from balance_sim.sim.scene import SceneConfig

BASE = standing_scenario("faulty", 1.0)

DT = 0.005
SUB = 5
G = 9.81


def scenario(tmp_path, faults, base=BASE):
    p = tmp_path / "faulty.toml"
    p.write_text(base + faults)
    return load_scenario(p)


def hold_factory(box):
    def make(loaded, ground_truth):
        box.append(HoldPosture())
        return box[-1]

    return make


def make_plant():
    return Plant(HRP4, scene=SceneConfig(timestep=DT / SUB))


def run_plant(plant, injector, seconds):
    """Hold the posture for `seconds`, calling the injector as the runner does."""
    q0 = plant.read().q.copy()
    out = []
    for _ in range(round(seconds / DT)):
        meas = plant.read()
        injector.before_step(plant, meas.t)
        seen = injector.filter(meas, meas.t)
        out.append((meas, seen))
        plant.apply(q0)
        plant.step(SUB)
    return out


def feet_force(meas):
    return meas.wrenches["r_sole"].force + meas.wrenches["l_sole"].force


# ----------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("fault", "field", "allowed"),
    [
        (
            "time = 0.5\nkind = 'push'\nforce = [nan, 0, 0]\nduration = 0.2\n",
            "fault[0].force[0]",
            "finite number",
        ),
        ("time = 0.5\nkind = 'shove'\n", "fault[0].kind", "push, sensor-nan, sensor-stuck"),
        ("time = 0.5\nkind = 'push'\nforce = [1, 0, 0]\n", "fault[0].duration", "missing"),
        (
            "time = 0.5\nkind = 'sensor-nan'\nsensor = 'LeftKneeSensor'\n",
            "fault[0].sensor",
            "'r_palm', 'l_palm' or 'imu'",
        ),
        (
            "time = 0.5\nkind = 'sensor-bias'\nsensor = 'imu'\nforce = [1, 0, 0]\n",
            "fault[0]",
            "allowed: gyro, accelerometer",
        ),
        (
            "time = 0.5\nkind = 'sensor-bias'\nsensor = 'r_palm'\n",
            "fault[0]",
            "needs force and/or torque",
        ),
        (
            "time = 0.5\nkind = 'friction'\ngeom = 'wall'\nfriction = -0.1\n",
            "fault[0].friction",
            "greater than or equal to 0",
        ),
        (
            "time = 0.5\nkind = 'friction'\ngeom = 'ceiling'\nfriction = 0.1\n",
            "fault[0].geom",
            "'wall' or 'floor'",
        ),
        ("time = 1.0\nkind = 'mass-error'\nscale = 0.1\n", "fault[0]", "time must be 0"),
        ("kind = 'mass-error'\nscale = 1.5\n", "fault[0].scale", "less than or equal to 0.9"),
        (
            "time = 0.5\nkind = 'push'\nforce = [1, 0, 0]\nduration = 0.1\ncolour = 1\n",
            "fault[0].colour",
            "its fields are: time, kind, force, duration, body, point",
        ),
    ],
)
def test_bad_fault_fields_are_named_with_what_is_allowed(tmp_path, fault, field, allowed):
    with pytest.raises(InputError) as info:
        scenario(tmp_path, "[[fault]]\n" + fault)
    msg = str(info.value)
    assert str(tmp_path / "faulty.toml") in msg
    assert f"field '{field}" in msg
    assert allowed in msg


def test_second_fault_is_numbered_and_fault_after_the_end_refused(tmp_path):
    ok = "[[fault]]\ntime = 0.1\nkind = 'sensor-nan'\nsensor = 'imu'\n"
    with pytest.raises(InputError, match=r"field 'fault\[1\]\.duration'"):
        scenario(
            tmp_path,
            ok + "[[fault]]\ntime = 0.2\nkind = 'sensor-stuck'\nsensor = 'imu'\nduration = -1\n",
        )
    with pytest.raises(InputError, match=r"fault\[0\]\.time \(2\.0 s\) is not before the end"):
        scenario(tmp_path, ok.replace("0.1", "2.0"))


def test_unknown_body_lists_the_bodies(tmp_path):
    loaded = scenario(
        tmp_path,
        "[[fault]]\ntime = 0.1\nkind = 'push'\nforce = [1, 0, 0]\nduration = 0.1\n"
        "body = 'torsoo'\n",
    )
    with pytest.raises(InputError) as info:
        FaultInjector.from_scenario(loaded.scenario, make_plant(), loaded.source)
    msg = str(info.value)
    assert "field 'fault[0].body'" in msg and "no body 'torsoo'" in msg
    assert msg.endswith(", torso") and "R_PALM_LINK" in msg and "world" not in msg


def test_mass_error_cannot_remove_a_body(tmp_path):
    loaded = scenario(tmp_path, "[[fault]]\nkind = 'mass-error'\nadd_mass = { torso = -100.0 }\n")
    with pytest.raises(InputError, match=r"fault\[0\]\.add_mass\.torso.*must stay > 0"):
        FaultInjector.from_scenario(loaded.scenario, make_plant(), loaded.source)


# -------------------------------------------------------------------- pushes
def test_push_is_balanced_by_the_feet_while_it_lasts(tmp_path):
    loaded = scenario(
        tmp_path,
        "[[fault]]\ntime = 0.5\nkind = 'push'\nforce = [15.0, 0, 0]\nduration = 1.5\n",
        BASE.replace("duration = 1.0", "duration = 3.0"),
    )
    plant = make_plant()
    inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
    torso = mjcf.body_id(plant.model, HRP4.torso_body)
    ticks = run_plant(plant, inj, 2.5)
    t = np.array([m.t for m, _ in ticks])
    fx = np.array([feet_force(m)[0] for m, _ in ticks])
    # last 0.8 s of the push (the sway has settled): the floor takes the push back
    during = (t > 1.2) & (t < 2.0 - 1e-9)
    assert np.mean(fx[during]) == pytest.approx(-15.0, abs=1.0)
    assert abs(np.mean(fx[t > 2.3])) < 2.0  # and it stops when the push does
    assert np.all(plant.data.xfrc_applied[torso] == 0.0)
    events = [e for _, e in inj.events]
    assert events[0].startswith("fault[0] push 15 N [15.0, 0.0, 0.0] on the torso for 1.5 s")
    # a fault starts at the first control tick at or after its time
    (t_on, _), (t_off, _) = inj.events
    assert 0.5 <= t_on < 0.5 + DT and t_off - t_on == pytest.approx(1.5, abs=1e-9)


def test_push_at_a_point_adds_the_moment(tmp_path):
    loaded = scenario(
        tmp_path,
        "[[fault]]\ntime = 0.0\nkind = 'push'\nforce = [0, 10.0, 0]\nduration = 0.1\n"
        "point = [0.1, 0, 0.2]\n",
    )
    plant = make_plant()
    inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
    inj.before_step(plant, 0.0)
    d = plant.data
    b = mjcf.body_id(plant.model, HRP4.torso_body)
    p = d.xpos[b] + d.xmat[b].reshape(3, 3) @ np.array([0.1, 0.0, 0.2])
    np.testing.assert_allclose(d.xfrc_applied[b, :3], [0.0, 10.0, 0.0])
    np.testing.assert_allclose(d.xfrc_applied[b, 3:], np.cross(p - d.xipos[b], [0.0, 10.0, 0.0]))


# ------------------------------------------------------------------- sensors
def test_nan_reaches_the_controller_at_its_first_tick_and_not_the_metrics(tmp_path):
    loaded = scenario(tmp_path, "[[fault]]\ntime = 0.5\nkind = 'sensor-nan'\nsensor = 'r_palm'\n")
    box = []
    result = run_scenario(loaded, log=False, controller_factory=hold_factory(box))
    seen = box[0].seen
    t = np.array([m.t for m in seen])
    bad = np.array([not np.all(np.isfinite(m.wrenches["r_palm"].force)) for m in seen])
    # the controller sees it from the first tick at or after the fault's time
    assert np.array_equal(bad, t >= 0.5 - 1e-9)
    assert 0.5 <= t[np.argmax(bad)] < 0.5 + DT
    for m in seen[-3:]:
        assert np.all(np.isnan(m.wrenches["r_palm"].torque))
        assert np.all(np.isfinite(m.wrenches["l_palm"].force))
        assert np.all(np.isfinite(m.imu.gyro))
    # the runner's truth is untouched; the event is in the run's log
    assert np.all(np.isfinite(result.series["rf_fz"]))
    assert np.all(np.isfinite(result.series["hand_force_measured"]))
    assert np.array_equal(np.isnan(result.series["hand_force_seen"]), bad)
    assert result.status == "ok"  # the double does not detect it
    assert any("sensor-nan: r_palm reads NaN until the end" in e for e in result.metrics["events"])
    assert result.series["faults_active"][0] == 0.0 and result.series["faults_active"][-1] == 1.0


def test_stuck_sensor_keeps_its_value_at_the_start_of_the_fault(tmp_path):
    loaded = scenario(
        tmp_path,
        "[[fault]]\ntime = 0.3\nkind = 'push'\nforce = [0, 0, -30.0]\nduration = 0.5\n"
        "[[fault]]\ntime = 0.2\nkind = 'sensor-stuck'\nsensor = 'r_sole'\n"
        "duration = 0.5\n",
    )
    plant = make_plant()
    inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
    ticks = run_plant(plant, inj, 1.0)
    rf = "r_sole"
    t = np.array([m.t for m, _ in ticks])
    true = np.array([m.wrenches[rf].force[2] for m, _ in ticks])
    seen = np.array([s.wrenches[rf].force[2] for _, s in ticks])
    window = (t >= 0.2 - 1e-9) & (t < 0.7 - 1e-9)
    onset = int(np.argmax(window))
    assert np.all(seen[window] == true[onset])
    # the push presses the robot down by 30 N: half of it on the right foot
    assert np.mean(true[(t > 0.5) & (t < 0.7)]) - true[onset] == pytest.approx(15.0, abs=3.0)
    np.testing.assert_array_equal(seen[~window], true[~window])


def test_bias_is_in_the_sensor_frame(tmp_path):
    loaded = scenario(
        tmp_path,
        "[[fault]]\ntime = 0.0\nkind = 'sensor-bias'\nsensor = 'r_palm'\n"
        "force = [0, 0, 10.0]\ntorque = [0.5, 0, 0]\n"
        "[[fault]]\ntime = 0.0\nkind = 'sensor-bias'\nsensor = 'imu'\ngyro = [0.05, 0, 0]\n"
        "accelerometer = [0, 0, 1.0]\n",
    )
    plant = make_plant()
    inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
    meas = plant.read()
    seen = inj.filter(meas, 0.0)
    rh = "r_palm"
    np.testing.assert_allclose(
        seen.wrenches[rh].force - meas.wrenches[rh].force, [0, 0, 10.0], atol=1e-12
    )
    np.testing.assert_allclose(
        seen.wrenches[rh].torque - meas.wrenches[rh].torque, [0.5, 0, 0], atol=1e-12
    )
    np.testing.assert_allclose(seen.imu.gyro - meas.imu.gyro, [0.05, 0, 0], atol=1e-12)
    np.testing.assert_allclose(
        seen.imu.accelerometer - meas.imu.accelerometer, [0, 0, 1.0], atol=1e-12
    )
    assert seen.wrenches["l_sole"] is meas.wrenches["l_sole"]


def test_imu_nan_covers_every_imu_signal(tmp_path):
    loaded = scenario(
        tmp_path, "[[fault]]\ntime = 0.0\nkind = 'sensor-nan'\nsensor = 'imu'\nduration = 0.1\n"
    )
    plant = make_plant()
    inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
    seen = inj.filter(plant.read(), 0.05)
    assert np.all(np.isnan(seen.imu.orientation)) and np.all(np.isnan(seen.imu.gyro))
    assert np.all(np.isnan(seen.imu.accelerometer))
    later = inj.filter(plant.read(), 0.1)
    assert np.all(np.isfinite(later.imu.orientation))


# ------------------------------------------------------------------ friction
def test_slippery_floor_lets_a_push_slide_the_feet(tmp_path):
    def slip(friction_fault):
        loaded = scenario(
            tmp_path,
            "[[fault]]\ntime = 0.1\nkind = 'push'\nforce = [40.0, 0, 0]\nduration = 0.4\n"
            + friction_fault,
        )
        plant = Plant(HRP4, scene=SceneConfig(wall_distance=None, timestep=0.001))
        inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
        sole = mjcf.site_id(plant.model, "r_sole")
        x0 = plant.data.site_xpos[sole].copy()
        run_plant(plant, inj, 0.5)
        return float(np.linalg.norm((plant.data.site_xpos[sole] - x0)[:2])), inj, plant

    dry, _, _ = slip("")
    wet, inj, plant = slip(
        "[[fault]]\ntime = 0.05\nkind = 'friction'\ngeom = 'floor'\nfriction = 0.05\n"
    )
    # 40 N against 0.05 x 39 kg x g = 19 N of friction: the feet slide
    assert dry < 1e-3 and wet > 0.01
    floor = mjcf.geom_id(plant.model, "floor")
    assert plant.model.geom_friction[floor, 0] == 0.05
    assert any("friction of the floor: 1 -> 0.05" in e for _, e in inj.events)


def test_friction_on_a_missing_wall_is_refused(tmp_path):
    loaded = scenario(
        tmp_path, "[[fault]]\ntime = 0.1\nkind = 'friction'\ngeom = 'wall'\nfriction = 0.1\n"
    )
    with pytest.raises(InputError, match=r"fault\[0\]\.geom.*no wall.*allowed: floor"):
        FaultInjector.from_scenario(
            loaded.scenario, Plant(HRP4, scene=SceneConfig(wall_distance=None)), loaded.source
        )


# ---------------------------------------------------------------- mass error
def masses(tmp_path, fault):
    loaded = scenario(tmp_path, "[[fault]]\nkind = 'mass-error'\n" + fault)
    plant = make_plant()
    nominal = plant.model.body_mass.copy()
    inertia = plant.model.body_inertia.copy()
    inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
    return plant, nominal, inertia, inj


def test_mass_error_is_seeded_bounded_and_changes_the_weight_on_the_feet(tmp_path):
    plant, nominal, inertia, inj = masses(tmp_path, "scale = 0.1\nseed = 3\n")
    robot = nominal > 0
    robot[0] = False
    k = plant.model.body_mass[robot] / nominal[robot]
    assert np.all((k >= 0.9) & (k <= 1.1)) and np.std(k) > 0.02
    np.testing.assert_allclose(plant.model.body_inertia[robot], inertia[robot] * k[:, None])
    again, *_ = masses(tmp_path, "scale = 0.1\nseed = 3\n")
    other, *_ = masses(tmp_path, "scale = 0.1\nseed = 4\n")
    assert np.array_equal(again.model.body_mass, plant.model.body_mass)
    assert not np.array_equal(other.model.body_mass, plant.model.body_mass)
    assert plant.mass == pytest.approx(float(np.sum(plant.model.body_mass[robot])))
    # the controller's model (loaded from the file) keeps the nominal mass
    nominal_mass = mjcf.robot_mass(mjcf.load_model(hrp4.ROBOT_XML), HRP4)
    assert nominal_mass == pytest.approx(float(np.sum(nominal[robot])), rel=1e-9)
    assert "robot mass" in inj.events[0][1]


def test_extra_torso_mass_is_carried_by_the_feet(tmp_path):
    plant, nominal, _, inj = masses(tmp_path, "add_mass = { torso = 1.0 }\n")
    torso = mjcf.body_id(plant.model, HRP4.torso_body)
    assert plant.model.body_mass[torso] == pytest.approx(nominal[torso] + 1.0)
    assert plant.model.body_subtreemass[1] == pytest.approx(plant.mass)  # mj_setConst ran
    ticks = run_plant(plant, inj, 1.0)
    fz = np.mean([feet_force(m)[2] for m, _ in ticks[-40:]])
    assert fz == pytest.approx(plant.mass * G, rel=0.01)
    assert fz - (plant.mass - 1.0) * G == pytest.approx(G, abs=0.3 * G)


# --------------------------------------------------------- scenario files
FAULT_FILES = sorted((SCENARIO_DIR / "faults").glob("*.toml"))


def test_a_fault_scenario_for_each_kind():
    kinds = set()
    for path in FAULT_FILES:
        kinds |= {f.kind for f in load_scenario(path).scenario.fault}
    assert kinds == {"push", "sensor-nan", "sensor-stuck", "sensor-bias", "friction", "mass-error"}


@pytest.mark.parametrize("path", FAULT_FILES, ids=lambda p: p.stem)
def test_fault_scenarios_are_push_wall_plus_their_faults(path):
    base = load_scenario(SCENARIO_DIR / "push_wall.toml").scenario.model_dump()
    mine = load_scenario(path).scenario.model_dump()
    assert mine["name"] == f"fault_{path.stem}"
    assert mine["fault"] or path.stem == "infeasible_300N"
    # each fault scenario carries success criteria of its own (issue 16)
    for key in ("name", "description", "fault", "expected_status", "success"):
        base.pop(key)
        mine.pop(key)
    if path.stem == "infeasible_300N":
        assert mine["force"].pop("target") == 300.0
        base["force"].pop("target")
    assert mine == base


def test_extends_merges_tables_and_replaces_the_rest(tmp_path):
    (tmp_path / "base.toml").write_text(
        BASE + "[scene]\nwall_friction = 0.7\nfloor_friction = 0.9\n"
    )
    child = tmp_path / "child.toml"
    child.write_text(
        'name = "child"\nextends = "base.toml"\n[scene]\nfloor_friction = 0.4\n'
        "[[contact]]\nname = 'only'\nsite = 'r_sole'\nhalf_length = 0.1\nhalf_width = 0.05\n"
        "friction = 0.5\n"
    )
    sc = load_scenario(child).scenario
    assert sc.name == "child" and sc.duration == 1.0  # from the base
    assert (sc.scene.wall_friction, sc.scene.floor_friction) == (0.7, 0.4)  # merged table
    assert [c.name for c in sc.contact] == ["only"]  # arrays replaced


def test_bad_extends_names_the_field(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text('extends = "b.toml"\n' + BASE)
    b.write_text('extends = "a.toml"\n' + BASE)
    with pytest.raises(InputError, match=r"field 'extends': the chain of 'extends' loops"):
        load_scenario(a)
    a.write_text('extends = "nope.toml"\n' + BASE)
    with pytest.raises(InputError, match=r"a\.toml: field 'extends': no such file: .*nope\.toml"):
        load_scenario(a)


def test_fault_scenario_runs_in_closed_loop_with_its_events():
    # a short run with the posture-holding double: only the injection is checked here
    path = SCENARIO_DIR / "faults" / "push.toml"
    fault = {"time": 0.1, "kind": "push", "force": [-40.0, 0.0, 0.0], "duration": 0.1}
    short = load_scenario(path, {"duration": 0.3, "fault": [fault]})
    result = run_scenario(short, log=False, controller_factory=hold_factory([]))
    assert [(round(t, 3), e) for t, e in result.events] == [
        (0.104, "fault[0] push 40 N [-40.0, 0.0, 0.0] on the torso for 0.1 s"),
        (0.204, "fault[0] push ended"),
    ]
    assert result.metrics["events"][0].startswith("t=0.104 s: fault[0] push 40 N")


# ------------------------------------- closed loop with the push-wall controller
def run_fault_scenario(stem, duration):
    """Run scenarios/faults/STEM.toml to `duration` s; check every command is finite."""
    loaded = load_scenario(SCENARIO_DIR / "faults" / f"{stem}.toml", {"duration": duration})
    bad = []

    def check(plant, meas, out):
        if not np.all(np.isfinite(out.q_target)):
            bad.append(meas.t)

    result = run_scenario(loaded, log=False, progress=False, on_tick=check)
    return result, bad


@pytest.mark.slow
def test_push_of_40N_during_the_hold_is_survived():
    # the push is at 9.5-9.7 s; 0.8 s of hold after it
    result, bad = run_fault_scenario("push", 10.5)
    assert bad == []
    # "incomplete": the run ends before the profile does; nothing worse happened
    assert result.status == "incomplete", result.metrics["events"]
    m = result.metrics
    assert m["hold_force_mean_N"] == pytest.approx(60.0, abs=2.0)
    assert m["max_foot_slip_m"] < 0.005 and m["max_foot_tilt_deg"] < 1.0
    assert any("push 40 N" in e for e in m["events"])


@pytest.mark.slow
def test_mass_error_of_10_percent_still_holds_60N():
    result, bad = run_fault_scenario("mass_error", 9.0)  # 2 s of the 60 N hold
    assert bad == []
    assert result.status == "incomplete", result.metrics["events"]  # ends before the profile
    assert result.metrics["mass_kg"] != pytest.approx(39.0, abs=0.1)  # the plant's, not nominal
    assert result.metrics["hold_force_mean_N"] == pytest.approx(60.0, abs=2.0)


@pytest.mark.slow
def test_nan_on_the_hand_sensor_is_detected_within_one_tick_and_the_robot_stands():
    loaded = load_scenario(SCENARIO_DIR / "faults" / "sensor_nan.toml", {"duration": 10.0})
    ticks = []

    def record(plant, meas, out):
        waist = float(plant.data.xpos[mjcf.body_id(plant.model, HRP4.base_body), 2])
        ticks.append((meas.t, out.status.value, bool(np.all(np.isfinite(out.q_target))), waist))

    result = run_scenario(loaded, log=False, progress=False, on_tick=record)
    t_fault = next(t for t, e in result.events if e.startswith("fault[0] sensor-nan"))
    first = next(t for t, status, _, _ in ticks if status == "sensor-fault")
    assert 9.5 <= t_fault < 9.5 + DT
    assert first - t_fault < DT - 1e-9  # the controller's answer at the fault's own tick
    assert all(ok for _, _, ok, _ in ticks)
    assert min(w for *_, w in ticks) > 0.7  # half-sitting: 0.73 m
    assert result.status == "sensor-fault"


# ------------------------------------------------------------- per tick
def test_without_faults_the_injector_passes_readings_through_untouched():
    plant = make_plant()
    inj = FaultInjector((), plant)
    before = plant.data.xfrc_applied.copy()
    meas = plant.read()
    inj.before_step(plant, 0.0)
    assert inj.filter(meas, 0.0) is meas  # the same object: the runner relies on it
    assert inj.pop_events() == [] and inj.active(0.0) == []
    np.testing.assert_array_equal(plant.data.xfrc_applied, before)


def test_active_lists_the_active_faults_and_filter_acts_only_inside(tmp_path):
    loaded = scenario(
        tmp_path,
        "[[fault]]\ntime = 0.1\nkind = 'push'\nforce = [5.0, 0, 0]\nduration = 0.2\n"
        "[[fault]]\ntime = 0.2\nkind = 'sensor-bias'\nsensor = 'l_sole'\n"
        "force = [0, 0, 7.0]\nduration = 0.2\n"
        "[[fault]]\ntime = 0.0\nkind = 'mass-error'\nadd_mass = {torso = 0.5}\n",
    )
    plant = make_plant()
    inj = FaultInjector.from_scenario(loaded.scenario, plant, loaded.source)
    counts, same = [], []
    for meas, seen in run_plant(plant, inj, 0.5):
        counts.append((meas.t, len(inj.active(meas.t))))
        same.append(seen is meas)
        lf = "l_sole"
        delta = seen.wrenches[lf].force - meas.wrenches[lf].force
        np.testing.assert_allclose(delta, [0, 0, 7.0] if seen is not meas else 0.0, atol=1e-9)
    t, active = (np.array(c) for c in zip(*counts, strict=True))
    # mass error always; the push over [0.1, 0.3); the bias over [0.2, 0.4)
    expected = 1 + ((t >= 0.1 - 1e-9) & (t < 0.3 - 1e-9)) + ((t >= 0.2 - 1e-9) & (t < 0.4 - 1e-9))
    np.testing.assert_array_equal(active, expected)
    np.testing.assert_array_equal(same, ~((t >= 0.2 - 1e-9) & (t < 0.4 - 1e-9)))
