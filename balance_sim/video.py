"""A run's video, ``run.mp4``: the robot rendered offscreen from the states a run records.

:class:`FrameCapture` is a runner tick hook (``run_scenario(on_tick=...)``)
that only reads the plant: every ``1 / fps`` s of simulated time it copies
the joint state ``qpos`` (after the tick's physics steps, at the plant's
time), the controller's phase and the world-frame force of each force sensor
at its contact site (from the plant's ground truth, whose snapshot is the
tick's readings, one control period earlier). A run with or without it has
the same state trajectory. :func:`write_video` renders the frames after the
run with ``mujoco.Renderer`` (offscreen: ``MUJOCO_GL=egl`` on a machine
without display), from a free camera behind the robot's right shoulder that
keeps the robot and the wall in view, each contact force drawn as an arrow
(:data:`FORCE_SCALE` m per N) and the time and phase written in the top-left
corner, then encodes them with the ffmpeg of imageio-ffmpeg (H.264, yuv420p).
:func:`attach_video` adds the file to the run's .rrd as a video asset whose
frames sit on the recording's ``sim`` timeline at their simulated times.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import InputError
from balance_sim.robot.description import CONTACT_SITES

#: Frames per second of simulated time.
DEFAULT_FPS = 30
#: Frame size, pixels (MuJoCo's default offscreen buffer).
WIDTH, HEIGHT = 640, 480
#: Arrow length per force, m/N (the feet's ~190 N each draw 0.38 m).
FORCE_SCALE = 0.002
#: Arrow shaft width, m.
ARROW_WIDTH = 0.02
#: Opacity of the arrows drawn over the robot where a limb hides them (an
#: x-ray: a contact force on the robot starts inside the limb it pushes).
ARROW_XRAY_ALPHA = 0.7
#: The free camera: point looked at (m), distance (m), azimuth and elevation (deg).
CAMERA = {"lookat": (0.2, -0.1, 0.75), "distance": 2.9, "azimuth": 55.0, "elevation": -18.0}


@dataclass
class Frame:
    """What one frame shows: time (s), joint state, phase, arrows (site position, force N)."""

    t: float
    qpos: NDArray[np.float64]
    phase: str
    arrows: list[tuple[NDArray[np.float64], NDArray[np.float64]]]


@dataclass
class FrameCapture:
    """A tick hook keeping a frame every ``1 / fps`` s of simulated time (see the module).

    Attributes:
        fps: Frames per simulated second.
        frames: The frames captured.
        model: The plant's model (set by the first tick).
    """

    fps: int = DEFAULT_FPS
    frames: list[Frame] = field(default_factory=list)
    model: mujoco.MjModel | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.fps, int) and 1 <= self.fps <= 120):
            raise InputError(
                f"must be a whole number of frames per second in [1, 120], got {self.fps}",
                field="--video-fps",
            )

    def __call__(self, plant: Any, measured: Any, out: Any) -> None:
        """Keep a frame when the plant's time reaches the next frame's time."""
        t = float(plant.time)
        if t + 1e-9 < len(self.frames) / self.fps:
            return
        if self.model is None:
            self.model = plant.model
        truth = plant.ground_truth(with_contacts=False)
        arrows = [
            (np.array(truth.sites[site]), np.array(truth.wrenches[site].force))
            for site in CONTACT_SITES
        ]
        phase = str(out.telemetry.phase)
        self.frames.append(Frame(t, np.array(plant.data.qpos), phase, arrows))


@dataclass
class VideoResult:
    """The video written: path, frames, duration (s), size (bytes), render time (s)."""

    path: Path
    frames: int
    duration_s: float
    size_bytes: int
    render_s: float


def _camera() -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = CAMERA["lookat"]
    cam.distance = float(CAMERA["distance"])  # type: ignore[arg-type]
    cam.azimuth = float(CAMERA["azimuth"])  # type: ignore[arg-type]
    cam.elevation = float(CAMERA["elevation"])  # type: ignore[arg-type]
    return cam


def _add_arrow(
    scene: mujoco.MjvScene, start: NDArray[np.float64], force: NDArray[np.float64]
) -> None:
    """Append an arrow from ``start`` along ``force * FORCE_SCALE`` to the scene."""
    end = start + FORCE_SCALE * force
    if scene.ngeom >= scene.maxgeom or np.linalg.norm(end - start) < 1e-4:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom,
        mujoco.mjtGeom.mjGEOM_ARROW,
        np.zeros(3),
        np.zeros(3),
        np.zeros(9),
        np.array([1.0, 0.55, 0.0, 1.0], dtype=np.float32),
    )
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH, start, end)
    # the renderer draws an arrow half as long as the connector's size[2]
    # (tests/test_video.py compares it with a cylinder between the same points)
    geom.size[2] *= 2.0
    scene.ngeom += 1


def _render_with_arrows(
    renderer: mujoco.Renderer,
    data: mujoco.MjData,
    cam: mujoco.MjvCamera,
    arrows: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    hide: mujoco.MjvOption,
) -> NDArray[np.uint8]:
    """Render the robot with its arrows, then the arrows alone over it (:data:`ARROW_XRAY_ALPHA`).

    The second pass draws no model geom and no skybox, so its background is
    black: the pixels it colours are the arrows'.
    """
    renderer.update_scene(data, cam)
    for start, force in arrows:
        _add_arrow(renderer.scene, start, force)
    image = renderer.render().astype(np.float32)
    renderer.update_scene(data, cam, scene_option=hide)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
    for start, force in arrows:
        _add_arrow(renderer.scene, start, force)
    overlay = renderer.render().astype(np.float32)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 1
    alpha = ARROW_XRAY_ALPHA * (overlay.max(axis=2, keepdims=True) > 0)
    return np.asarray((1.0 - alpha) * image + alpha * overlay, dtype=np.uint8)


def _caption(image: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """Write ``text`` in the top-left corner, white on a dark box."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(image)
    draw = ImageDraw.Draw(img)
    box = draw.textbbox((8, 6), text)
    draw.rectangle((box[0] - 4, box[1] - 3, box[2] + 4, box[3] + 3), fill=(0, 0, 0))
    draw.text((8, 6), text, fill=(255, 255, 255))
    return np.asarray(img)


def write_video(
    path: Path, capture: FrameCapture, *, title: str = "", progress: bool | None = None
) -> VideoResult:
    """Render the captured frames and encode them to ``path`` (written whole, then renamed).

    Raises:
        InputError: nothing was captured.
    """
    import imageio_ffmpeg

    if capture.model is None or not capture.frames:
        raise InputError("no frame was captured (a run of no tick?)", field="--video")
    show = progress if progress is not None else os.isatty(2)
    tic = time.perf_counter()
    model = capture.model
    data = mujoco.MjData(model)
    cam = _camera()
    hide = mujoco.MjvOption()
    hide.geomgroup[:] = 0  # the arrows' pass: no model geom
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    writer = imageio_ffmpeg.write_frames(
        str(tmp), (WIDTH, HEIGHT), fps=capture.fps, codec="libx264", macro_block_size=16
    )
    writer.send(None)
    with mujoco.Renderer(model, HEIGHT, WIDTH) as renderer, _bar(len(capture.frames), show) as tick:
        for k, frame in enumerate(capture.frames):
            data.qpos[:] = frame.qpos
            mujoco.mj_kinematics(model, data)
            image = _render_with_arrows(renderer, data, cam, frame.arrows, hide)
            label = f"{title}  t = {frame.t:5.2f} s  phase: {frame.phase or '-'}".strip()
            writer.send(np.ascontiguousarray(_caption(image, label)))
            tick(k)
    writer.close()
    os.replace(tmp, path)
    n = len(capture.frames)
    return VideoResult(path, n, n / capture.fps, path.stat().st_size, time.perf_counter() - tic)


def attach_video(rrd: Path, mp4: Path, capture: FrameCapture) -> None:
    """Add ``mp4`` to the recording ``rrd`` as a video asset on its ``sim`` timeline.

    The recording is read with rerun's reader and written again (same
    application and recording ids) with the video and a blueprint that shows it.
    """
    import rerun as rr
    from rerun.chunk import RrdReader

    from balance_sim.logging.blueprint import PLOTS, TIMELINE, VIDEO, default_blueprint

    reader = RrdReader(rrd)
    store = reader.recordings()[0]
    groups = sorted(
        {
            c.entity_path.split("/")[2]
            for c in reader.stream(store=store).to_chunks()
            if c.entity_path.startswith(f"/{PLOTS}/")
        }
    )
    tmp = rrd.with_name(f".{rrd.stem}.video{rrd.suffix}")
    rec = rr.RecordingStream(store.application_id, recording_id=store.recording_id)
    rec.save(tmp)
    rec.send_chunks(reader.stream(store=store))
    asset = rr.AssetVideo(path=mp4)
    rec.log(VIDEO, asset, static=True)
    stamps = asset.read_frame_timestamps_nanos()
    times = np.array([f.t for f in capture.frames])[: len(stamps)]
    rec.send_columns(
        VIDEO,
        indexes=[rr.TimeColumn(TIMELINE, duration=np.round(times * 1e9).astype("timedelta64[ns]"))],
        columns=rr.VideoFrameReference.columns_nanos(stamps[: len(times)]),
    )
    rec.send_blueprint(default_blueprint(groups, video=True))
    rec.flush()
    rec.disconnect()
    os.replace(tmp, rrd)


class _NoBar:
    def __enter__(self) -> Any:
        return lambda k: None

    def __exit__(self, *exc: object) -> None:
        return None


def _bar(total: int, enabled: bool) -> Any:
    """A rich progress bar over the frames (``tick(k)``), or nothing."""
    if not enabled:
        return _NoBar()
    from rich.progress import Progress

    class _Bar:
        def __enter__(self) -> Any:
            self.progress = Progress(transient=True)
            self.progress.__enter__()
            task = self.progress.add_task("rendering run.mp4", total=total)
            return lambda k: self.progress.update(task, completed=k + 1)

        def __exit__(self, *exc: object) -> None:
            self.progress.__exit__(None, None, None)

    return _Bar()


def frames_expected(duration: float, fps: int) -> int:
    """Return the frames of a run of ``duration`` s: one at 0 s, then one every 1 / fps s."""
    return math.floor(duration * fps + 1e-9) + 1
