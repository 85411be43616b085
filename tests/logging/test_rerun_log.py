import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader

from balance_sim.exceptions import InputError
from balance_sim.logging.blueprint import PLOT_GROUPS, ordered_groups
from balance_sim.logging.rerun_log import RerunLogger, open_logger
from balance_sim.logging.run_logger import RunLogger
from balance_sim.logging.scene_geoms import (
    INFINITE_PLANE_HALF_SIZE,
    PLANE_THICKNESS,
    geom_shapes,
    moving_bodies,
)
from balance_sim.robot.robots import hrp4

# A small robot: a free-floating torso with a hinged arm, every drawable geom
# type, one collision-only geom (group 3, not drawn), a material colour, and a
# world made of a plane and a wall body welded to the world.
MJCF = """
<mujoco model="logtest">
  <asset>
    <material name="red" rgba="0.9 0.1 0.1 1"/>
    <mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.8 0.8 0.8 1"/>
    <body name="wall" pos="0.6 0 1">
      <geom name="wall_box" type="box" size="0.05 1 1" rgba="0.3 0.3 0.5 1"/>
    </body>
    <body name="torso" pos="0 0 0.9">
      <freejoint/>
      <geom name="chest" type="box" size="0.1 0.15 0.2" material="red"/>
      <geom name="head" type="sphere" size="0.08" pos="0 0 0.3"/>
      <geom name="belly" type="ellipsoid" size="0.05 0.06 0.07" pos="0 0 -0.25"/>
      <geom name="hidden" type="box" size="0.2 0.2 0.2" group="3"/>
      <body name="arm" pos="0 -0.2 0.1">
        <joint name="shoulder" type="hinge" axis="0 1 0"/>
        <geom name="upper" type="capsule" size="0.03 0.12" pos="0.12 0 0" euler="0 90 0"/>
        <geom name="fore" type="cylinder" size="0.025 0.1" pos="0.3 0 0" euler="0 90 0"/>
        <geom name="hand" type="mesh" mesh="tet" pos="0.4 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(MJCF)


def _chunks(path: Path) -> dict[str, list]:
    """Record batches of the recording, keyed by entity path."""
    by_entity: dict[str, list] = defaultdict(list)
    for chunk in RrdReader(path).stream().to_chunks():
        by_entity[chunk.entity_path].append((chunk.is_static, chunk.to_record_batch()))
    return by_entity


def _column(batches: list, name: str) -> list:
    values: list = []
    for _static, batch in batches:
        if name in batch.schema.names:
            values.extend(batch.column(name).to_pylist())
    return values


def _times_ns(batches: list) -> np.ndarray:
    return np.concatenate(
        [b.column("sim").cast("int64").to_numpy() for s, b in batches if "sim" in b.schema.names]
    )


def test_geom_shapes_are_the_drawable_geoms_with_their_sizes(model):
    shapes = geom_shapes(model)
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, s.geom_id) for s in shapes}
    drawable = {
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
        for g in range(model.ngeom)
        if model.geom_group[g] <= 2
    }
    assert names == drawable
    assert len(shapes) == model.ngeom - 1  # only "hidden" (group 3) is left out
    for s in shapes:
        np.testing.assert_array_equal(s.size, model.geom_size[s.geom_id])
    kinds = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, s.geom_id): s for s in shapes}
    red = model.mat_rgba[model.material("red").id]
    assert kinds["chest"].rgba == tuple(round(255 * float(c)) for c in red)  # the material's
    assert kinds["head"].rgba == (128, 128, 128, 255)  # MuJoCo's default grey
    assert kinds["floor"].entity == "world/scene/floor"
    assert kinds["wall_box"].entity == "world/scene/wall/wall_box"
    assert kinds["upper"].entity == "world/robot/arm/upper"
    assert kinds["hand"].kind == "mesh"
    assert moving_bodies(model) == [model.body("torso").id, model.body("arm").id]


def test_recording_is_valid_and_round_trips(model, tmp_path):
    path = tmp_path / "run.rrd"
    data = mujoco.MjData(model)
    n_ticks = 600  # more than one buffer (256) so that several sends happen
    dt = 0.005
    force = 60.0 + np.sin(np.arange(n_ticks) * 0.01)
    arm_x = np.empty(n_ticks)
    with RerunLogger(path, model, title="test run") as log:
        for i in range(n_ticks):
            t = i * dt
            data.qpos[:3] = [0.001 * i, 0.0, 0.9]
            data.qpos[7] = np.sin(t)
            mujoco.mj_kinematics(model, data)
            arm_x[i] = data.xpos[model.body("arm").id][0]
            log.set_time(t)
            log.log_bodies(data)
            log.log_wrench("palm", [0.55, -0.2, 1.0], [-force[i], 0.0, 0.0], "measured")
            log.log_wrench("palm", [0.55, -0.2, 1.0], [-60.0, 0.0, 0.0], "target")
            log.log_com(measured=[0.01, 0.0, 0.7], target=[0.02, 0.0, 0.7])
            log.log_scalars({"force/measured": force[i], "feet/fz": [200.0, 180.0 + i]})
            log.log_support_area([[0.0, 0.0], [0.1, 0.0], [0.1, 0.2]])
            log.log_hand([0.55, -0.2 + 0.001 * i, 1.0])
            if i == 100:
                log.log_event("approach -> push")

    verify = subprocess.run(
        [sys.executable, "-m", "rerun", "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert verify.returncode == 0, verify.stderr

    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    assert len(reader.blueprints()) >= 1
    chunks = _chunks(path)

    # Static scene: one entity per drawn geom, sizes as in the model.
    for shape in geom_shapes(model):
        assert "/" + shape.entity in chunks, shape.entity
    chest = _column(chunks["/world/robot/torso/chest"], "Boxes3D:half_sizes")
    np.testing.assert_array_equal(chest, [[model.geom("chest").size.astype(np.float32)]])
    floor = _column(chunks["/world/scene/floor"], "Boxes3D:half_sizes")
    np.testing.assert_allclose(
        floor, [[[INFINITE_PLANE_HALF_SIZE, INFINITE_PLANE_HALF_SIZE, PLANE_THICKNESS / 2]]]
    )
    lengths = _column(chunks["/world/robot/arm/upper"], "Capsules3D:lengths")
    np.testing.assert_allclose(lengths, [[2 * model.geom("upper").size[1]]], rtol=1e-7)
    assert "/world/robot/torso/hidden" not in chunks

    # Body poses: every tick, plus the initial pose logged at t = 0.
    arm = chunks["/world/robot/arm"]
    times = _times_ns(arm)
    translations = np.array([row[0] for row in _column(arm, "Transform3D:translation")])
    order = np.argsort(times, kind="stable")
    last_per_tick = {t: translations[k] for t, k in zip(times[order], order, strict=True)}
    assert sorted(last_per_tick) == [round(i * dt * 1e9) for i in range(n_ticks)]
    x_logged = np.array([last_per_tick[round(i * dt * 1e9)][0] for i in range(n_ticks)])
    np.testing.assert_array_equal(x_logged, arm_x.astype(np.float32))

    # Scalars: exact float64 round trip, one row per tick.
    measured = chunks["/plots/force/measured"]
    np.testing.assert_array_equal(_times_ns(measured), np.round(np.arange(n_ticks) * dt * 1e9))
    values = np.array([row[0] for row in _column(measured, "Scalars:scalars")])
    np.testing.assert_array_equal(values, force)
    feet = [row for row in _column(chunks["/plots/feet/fz"], "Scalars:scalars")]
    assert feet[0] == [200.0, 180.0] and feet[-1] == [200.0, 180.0 + n_ticks - 1]

    # Arrows: origin at the point, vector = scale * force.
    vectors = _column(chunks["/world/contacts/palm/measured"], "Arrows3D:vectors")
    assert len(vectors) == n_ticks
    assert vectors[0][0][0] == pytest.approx(-log.force_scale * force[0], rel=1e-6)
    assert len(_column(chunks["/world/com/target_floor"], "Points3D:positions")) == n_ticks
    assert _column(chunks["/world/com/measured_floor"], "Points3D:positions")[0][0][2] == 0.0

    # The unchanged support polygon is logged once; the event once.
    assert len(_column(chunks["/world/support/csa"], "LineStrips3D:strips")) == 1
    assert _column(chunks["/events"], "TextLog:text") == [["approach -> push"]]
    assert _times_ns(chunks["/events"]).tolist() == [round(100 * dt * 1e9)]

    # The hand trace: one entity, a point per tick.
    assert not [k for k in chunks if k.startswith("/world/hand_trace/")]
    trace = np.array([row[0] for row in _column(chunks["/world/hand_trace"], "Points3D:positions")])
    assert len(trace) == n_ticks
    np.testing.assert_allclose(trace[:, 1], -0.2 + 0.001 * np.arange(n_ticks), atol=1e-6)


def test_support_area_is_relogged_only_when_it_changes(model, tmp_path):
    path = tmp_path / "csa.rrd"
    square = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
    with RerunLogger(path, None, support_tolerance=1e-3) as log:
        for i, shift in enumerate([0.0, 0.0005, 0.0009, 0.002, 0.002]):
            log.set_time(0.1 * i)
            log.log_support_area(square + shift)
        log.log_support_area(square[:3])  # fewer vertices: a change
    strips = _column(_chunks(path)["/world/support/csa"], "LineStrips3D:strips")
    assert len(strips) == 3
    assert strips[1][0][0] == [pytest.approx(v, abs=1e-8) for v in [0.002, 0.002, 0.001]]
    assert len(strips[2][0]) == 4  # closed: 3 vertices and the first again


def test_two_loggers_in_one_process_do_not_mix(model, tmp_path):
    a = RerunLogger(tmp_path / "a.rrd", model)
    b = RerunLogger(tmp_path / "b.rrd", None)
    for i in range(10):
        a.set_time(i * 0.01)
        b.set_time(i * 0.01)
        a.log_scalar("force/a", float(i))
        b.log_scalar("force/b", -float(i))
    a.close()
    b.close()
    chunks_a, chunks_b = _chunks(tmp_path / "a.rrd"), _chunks(tmp_path / "b.rrd")
    assert "/plots/force/a" in chunks_a and "/plots/force/b" not in chunks_a
    assert "/plots/force/b" in chunks_b and "/plots/force/a" not in chunks_b
    assert not any(k.startswith("/world/robot") for k in chunks_b)


def test_disabled_logger_writes_nothing(model, tmp_path):
    log = open_logger(None, model)
    assert type(log) is RunLogger
    log.set_time(0.0)
    log.log_scalar("force/x", 1.0)
    log.log_com(measured=[0, 0, 1])
    log.close()
    assert list(tmp_path.iterdir()) == []
    assert isinstance(open_logger(tmp_path / "x.rrd", None), RerunLogger)


def test_bad_arguments_are_input_errors(tmp_path):
    with pytest.raises(InputError, match=r"must end in \.rrd, got 'run\.txt'"):
        RerunLogger(tmp_path / "run.txt")
    with pytest.raises(InputError, match="force_scale must be > 0"):
        RerunLogger(tmp_path / "run.rrd", force_scale=0.0)
    log = RerunLogger(tmp_path / "ok.rrd")
    with pytest.raises(InputError, match="wrench kind must be 'measured' or 'target'"):
        log.log_wrench("palm", [0, 0, 0], [0, 0, 1], kind="desired")
    log.close()


def _blueprint_views(path: Path) -> list[dict[str, str]]:
    """(name, origin) of every view of the last blueprint in the file."""
    reader = RrdReader(path)
    views = []
    for chunk in reader.stream(store=reader.blueprints()[-1]).to_chunks():
        batch = chunk.to_record_batch()
        if "ViewBlueprint:space_origin" in batch.schema.names:
            name = batch.column("ViewBlueprint:display_name").to_pylist()[0][0]
            origin = batch.column("ViewBlueprint:space_origin").to_pylist()[0][0]
            views.append((name, origin))
    return views


def test_blueprint_has_scene_standard_panels_and_events(tmp_path):
    path = tmp_path / "std.rrd"
    with RerunLogger(path) as log:
        for name in ("timing/qp_us", "force/target", "com_x/target", "feet_fz/left"):
            log.log_scalar(name, 1.0)
    assert len(RrdReader(path).blueprints()) == 1
    views = dict(_blueprint_views(path))
    assert sorted(views.values()) == [
        "events",
        "plots/com_x",
        "plots/feet_fz",
        "plots/force",
        "plots/timing",
        "world",
    ]
    assert views["QP solve time [us]"] == "plots/timing"  # the runner logs qp_us
    assert views["CoM x [m]"] == "plots/com_x"
    assert ordered_groups(["zeta", "timing", "force", "alpha"]) == [
        "force",
        "timing",
        "alpha",
        "zeta",
    ]


def test_blueprint_follows_the_groups_logged(tmp_path):
    path = tmp_path / "wipe.rrd"
    with RerunLogger(path) as log:
        log.log_scalar("force/target", 30.0)
        log.log_scalar("friction/ratio_measured", 0.3)
    assert len(RrdReader(path).blueprints()) == 1
    views = dict(_blueprint_views(path))
    assert views[PLOT_GROUPS["force"]] == "plots/force"
    assert views["Wall friction coefficient [-]"] == "plots/friction"
    assert "plots/qp" not in views.values()


def test_hrp4_scene_is_logged_geom_for_geom(tmp_path):
    model = mujoco.MjModel.from_xml_path(str(hrp4.SCENE_XML))
    path = tmp_path / "hrp4.rrd"
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with RerunLogger(path, model) as log:
        log.set_time(0.0)
        log.log_bodies(data)
    shapes = geom_shapes(model)
    assert shapes, "no drawable geom"
    chunks = _chunks(path)
    assert all("/" + s.entity in chunks for s in shapes)
    assert len({s.entity for s in shapes}) == len(shapes)


def test_initial_pose_comes_from_the_given_state(model, tmp_path):
    data = mujoco.MjData(model)
    data.qpos[:3] = [1.0, 2.0, 3.0]
    mujoco.mj_kinematics(model, data)
    path = tmp_path / "init.rrd"
    RerunLogger(path, model, data=data).close()
    torso = _chunks(path)["/world/robot/torso"]
    assert _column(torso, "Transform3D:translation") == [[[1.0, 2.0, 3.0]]]
    wall = _chunks(path)["/world/scene/wall"]
    np.testing.assert_array_equal(
        _column(wall, "Transform3D:translation"), [[np.float32([0.6, 0, 1])]]
    )


def test_each_hand_has_its_own_trace(model, tmp_path):
    path = tmp_path / "hands.rrd"
    n_ticks = 300  # more than one buffer
    with RerunLogger(path, model, title="two hands") as log:
        for i in range(n_ticks):
            log.set_time(i * 0.005)
            log.log_hand([0.55, -0.2, 1.0 + 0.001 * i])
            log.log_hand([0.55, 0.2, 1.0 - 0.001 * i], "l_palm")
    chunks = _chunks(path)
    first = np.array([r[0] for r in _column(chunks["/world/hand_trace"], "Points3D:positions")])
    other = np.array(
        [r[0] for r in _column(chunks["/world/hand_trace/l_palm"], "Points3D:positions")]
    )
    assert len(first) == len(other) == n_ticks
    np.testing.assert_allclose(
        first[:, 1:], np.c_[np.full(n_ticks, -0.2), 1.0 + 0.001 * np.arange(n_ticks)], atol=1e-6
    )
    np.testing.assert_allclose(
        other[:, 1:], np.c_[np.full(n_ticks, 0.2), 1.0 - 0.001 * np.arange(n_ticks)], atol=1e-6
    )
