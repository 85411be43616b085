"""A real run's .rrd, read back with rerun's reader: what the viewer opens on."""

import subprocess
import sys

import numpy as np
import pytest
from rerun.chunk import RrdReader

from balance_sim.logging.blueprint import EYE, LOOK_AT
from balance_sim.runner import run_scenario
from balance_sim.scenario import find_scenario, load_scenario


@pytest.fixture(scope="module")
def push_wall_rrd(tmp_path_factory):
    out = tmp_path_factory.mktemp("rrd") / "run"
    loaded = load_scenario(find_scenario("push_wall"), {"duration": 3.0})
    run_scenario(loaded, out_dir=out, progress=False)
    return out / "run.rrd", loaded.scenario


def _by_entity(path):
    chunks = {}
    for chunk in RrdReader(path).stream().to_chunks():
        chunks.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return chunks


def _values(batches, column):
    return [v for b in batches if column in b.schema.names for v in b.column(column).to_pylist()]


@pytest.mark.slow
def test_the_recording_has_every_contact_one_hand_trace_and_no_label_shown(push_wall_rrd):
    path, sc = push_wall_rrd
    chunks = _by_entity(path)
    for contact in sc.contact:  # every contact's measured and target forces
        for kind in ("measured", "target"):
            entity = f"/world/contacts/{contact.site}/{kind}"
            assert entity in chunks, entity
            assert _values(chunks[entity], "Arrows3D:show_labels") == [[False]]
    assert "/world/contacts/r_palm/measured" in chunks
    trace = _values(chunks["/world/hand_trace"], "Points3D:positions")
    n_ticks = round(3.0 / sc.control_period)
    assert len(trace) == n_ticks and not [k for k in chunks if k.startswith("/world/hand_trace/")]
    assert "/world/scene/floor" in chunks and "/world/scene/world/floor" not in chunks
    for kind in ("measured", "ground_truth", "target"):
        assert _values(chunks[f"/world/com/{kind}"], "Points3D:show_labels") == [[False]]
    times = [b for b in chunks["/plots/force/measured"] if "sim" in b.schema.names]
    assert times, "the scalars are on the 'sim' timeline"
    verify = subprocess.run(
        [sys.executable, "-m", "rerun", "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert verify.returncode == 0, verify.stderr


@pytest.mark.slow
def test_the_blueprint_camera_stands_on_the_robots_side_of_the_wall(push_wall_rrd):
    path, sc = push_wall_rrd
    reader = RrdReader(path)
    assert len(reader.blueprints()) == 1
    eye = look = None
    titles = []
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        batch = chunk.to_record_batch()
        if "EyeControls3D:position" in batch.schema.names:
            eye = batch.column("EyeControls3D:position").to_pylist()[0][0]
            look = batch.column("EyeControls3D:look_target").to_pylist()[0][0]
        if "ViewBlueprint:display_name" in batch.schema.names:
            titles.append(batch.column("ViewBlueprint:display_name").to_pylist()[0][0])
    np.testing.assert_allclose(eye, EYE, atol=1e-6)
    np.testing.assert_allclose(look, LOOK_AT, atol=1e-6)
    assert eye[0] < sc.scene.wall_distance  # in front of the wall, where the robot is
    assert {"Hand normal force [N]", "CoM x [m]", "Feet vertical forces [N]"} <= set(titles)
    assert "QP solve time [us]" in titles


@pytest.mark.slow
def test_a_shuffle_recording_has_the_soles_planned_path_and_each_scheduled_mode(tmp_path):
    out = tmp_path / "run"
    loaded = load_scenario(find_scenario("shuffle"), {"duration": 1.0})
    run_scenario(loaded, out_dir=out, progress=False)
    chunks = _by_entity(out / "run.rrd")
    (strips,) = _values(chunks["/world/floor_path/left_foot"], "LineStrips3D:strips")
    (line,) = np.asarray(strips)  # one strip of points (k, 3)
    # from where the left sole stands, 6 cm outwards (+y) along the floor
    np.testing.assert_allclose(line[-1] - line[0], [0.0, 0.06, 0.0], atol=1e-6)  # float32
    assert abs(line[0][1] - 0.08) < 0.03 and abs(line[0][2]) < 0.01
    for contact in ("left_foot",):  # the scheduled sole's mode: fixed during the first second
        modes = _values(chunks[f"/plots/mode/{contact}"], "Scalars:scalars")
        assert len(modes) == round(1.0 / loaded.scenario.control_period)
        assert {float(np.ravel(m)[0]) for m in modes} == {0.0}
