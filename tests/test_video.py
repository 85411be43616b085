"""run.mp4: frames and duration against simulated time, the recording's video, the state hash."""

import imageio_ffmpeg
import numpy as np
import pytest
from rerun.chunk import RrdReader

from balance_sim.logging.series import state_sha256
from balance_sim.runner import run_scenario
from balance_sim.scenario import find_scenario, load_scenario
from balance_sim.video import FrameCapture, attach_video, frames_expected, write_video

DURATION = 1.0


@pytest.mark.slow
def test_video_frames_duration_recording_and_unchanged_state(tmp_path):
    loaded = load_scenario(find_scenario("push_wall"), {"duration": DURATION})
    capture = FrameCapture(fps=10)
    out = tmp_path / "run"
    with_video = run_scenario(loaded, out_dir=out, progress=False, on_tick=capture)
    without = run_scenario(loaded, log=False, progress=False)
    assert state_sha256(with_video.series) == state_sha256(without.series)

    video = write_video(out / "run.mp4", capture, progress=False)
    n = frames_expected(DURATION, 10)
    assert video.frames == n == 11
    times = np.array([f.t for f in capture.frames])
    np.testing.assert_allclose(times, np.arange(n) / 10, atol=loaded.scenario.control_period)
    reader = imageio_ffmpeg.read_frames(str(video.path))
    meta = next(reader)
    decoded = list(reader)
    assert meta["size"] == (640, 480) and meta["fps"] == 10
    assert len(decoded) == n
    assert abs(meta["duration"] - DURATION) <= 1.5 / 10  # one frame at most past the run

    attach_video(out / "run.rrd", video.path, capture)
    r = RrdReader(out / "run.rrd")
    chunks = {c.entity_path: c for c in r.stream().to_chunks()}
    assert "/video" in chunks and "/world/hand_trace" in chunks  # the run's data kept
    frames = [
        c.to_record_batch()
        for c in r.stream().to_chunks()
        if c.entity_path == "/video" and "sim" in c.to_record_batch().schema.names
    ]
    sim_ns = np.concatenate([b.column("sim").cast("int64").to_numpy() for b in frames])
    np.testing.assert_array_equal(sim_ns, np.round(times * 1e9).astype(np.int64))
    names = []
    for c in r.stream(store=r.blueprints()[0]).to_chunks():
        b = c.to_record_batch()
        if "ViewBlueprint:display_name" in b.schema.names:
            names.append(b.column("ViewBlueprint:display_name").to_pylist()[0][0])
    assert len(r.blueprints()) == 1 and "Video (run.mp4)" in names


def _drawn_rows(kind, add):
    """Rows of a 240 x 320 image that a geom between (0, 0, 0) and (0, 0, 1) m colours."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><light pos='0 0 3'/></worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = (0.0, 0.0, 0.5)
    cam.distance, cam.azimuth, cam.elevation = 3.0, 90.0, 0.0
    with mujoco.Renderer(model, 240, 320) as renderer:
        renderer.update_scene(data, cam)
        add(renderer.scene, kind)
        image = renderer.render().max(axis=2)
    rows = np.flatnonzero(image.max(axis=1) > 40)
    return int(rows.max() - rows.min())


def test_a_force_arrow_is_drawn_as_long_as_its_force_times_the_scale():
    import mujoco

    from balance_sim.video import FORCE_SCALE, _add_arrow

    def cylinder(scene, _):
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom,
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            np.zeros(3),
            np.zeros(3),
            np.eye(3).ravel(),
            np.ones(4, dtype=np.float32),
        )
        mujoco.mjv_connector(
            geom, mujoco.mjtGeom.mjGEOM_CYLINDER, 0.02, np.zeros(3), np.array([0.0, 0.0, 1.0])
        )
        scene.ngeom += 1

    def arrow(scene, _):
        _add_arrow(scene, np.zeros(3), np.array([0.0, 0.0, 1.0 / FORCE_SCALE]))

    reference = _drawn_rows(None, cylinder)
    assert reference > 80  # a 1 m cylinder spans most of the image's height
    # the arrow's tapered tip loses a few rows to the threshold
    assert _drawn_rows(None, arrow) == pytest.approx(reference, rel=0.08)
