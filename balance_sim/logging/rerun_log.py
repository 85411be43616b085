"""A run's rerun recording (.rrd), written headless.

:class:`RerunLogger` owns one ``rr.RecordingStream`` (never rerun's global
one, so that several runs in one process do not mix) saved to a file. It
logs:

- the static scene of a MuJoCo model (:mod:`balance_sim.logging.scene_geoms`):
  every visible geom under ``world/scene`` for bodies welded to the world
  (floor, wall) and ``world/robot/<body>/<geom>`` for the robot, the geoms
  being static children of their body;
- per tick: each moving body's world pose, the contact wrenches (measured
  and target) as arrows at their points, CoM points and their floor
  projections, named scalars under ``plots/<group>/<name>``, the hand's
  position (``world/hand_trace``: one entity, a point per tick, which the
  blueprint shows from the start up to the time cursor);
- now and then: the support-area polygon (when it changes), a wall path, and
  text events.

Per-tick data are copied into numpy buffers and sent as columns
(``send_columns``) when a buffer fills or at :meth:`RerunLogger.close`: one
``rr.log`` call per entity and tick would cost more than the controller's
tick. Only rare items (events, support-area changes) use ``rr.log``. Labels
are logged but hidden (``show_labels=False``): the viewer shows an entity's
name on selection.

It implements :class:`~balance_sim.logging.run_logger.RunLogger`, the
interface that does nothing (a run with ``--no-log``), see :func:`open_logger`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
from numpy.typing import ArrayLike, NDArray

from balance_sim.exceptions import InputError
from balance_sim.logging.blueprint import (
    EVENTS,
    HAND_TRACE,
    PLOT_GROUPS,
    PLOTS,
    TIMELINE,
    WORLD,
    default_blueprint,
)
from balance_sim.logging.run_logger import RunLogger
from balance_sim.logging.scene_geoms import (
    DEFAULT_GEOM_GROUPS,
    Color,
    GeomShape,
    body_entity,
    geom_shapes,
    moving_bodies,
    primitive,
    rerun_quaternion,
)

#: Default arrow scale, m per N: the feet's ~190 N each draw 0.38 m, a 60 N push 0.12 m.
DEFAULT_FORCE_SCALE = 0.002
#: Ticks buffered per entity before its columns are sent.
DEFAULT_FLUSH_EVERY = 256

#: Colours per kind (RGBA 0-255).
COLORS: dict[str, Color] = {
    "measured": (255, 140, 0, 255),
    "target": (40, 170, 80, 255),
    "ground_truth": (230, 230, 230, 255),
    "support": (30, 120, 255, 255),
    "path": (200, 40, 200, 255),
    "trace": (255, 220, 0, 255),
}


def _durations(times: NDArray[np.float64]) -> NDArray[np.timedelta64]:
    """Return times, s, as integer nanoseconds (rounded: 1.025 s is 1025000000 ns, not ...999)."""
    return np.round(times * 1e9).astype(np.int64).astype("timedelta64[ns]")


class _Track:
    """A per-tick buffer of one entity's values, sent as columns when full."""

    __slots__ = ("data", "entity", "kind", "n", "times")

    def __init__(self, entity: str, kind: str, width: int, capacity: int):
        self.entity = entity
        self.kind = kind
        self.times = np.empty(capacity)
        self.data = np.empty((capacity, width))
        self.n = 0

    def columns(self) -> rr.ComponentColumnList:
        d = self.data[: self.n]
        if self.kind == "transform":
            return rr.Transform3D.columns(translation=d[:, :3], quaternion=d[:, 3:7])
        if self.kind == "arrow":
            return rr.Arrows3D.columns(origins=d[:, :3], vectors=d[:, 3:6])
        if self.kind == "point":
            return rr.Points3D.columns(positions=d[:, :3])
        width = d.shape[1]
        cols = rr.Scalars.columns(scalars=d.reshape(-1))
        return cols.partition(np.full(self.n, width)) if width > 1 else cols


class RerunLogger(RunLogger):
    """Writes a run to an .rrd file, see the module's docstring.

    Attributes:
        enabled: True.
        path: The .rrd file.
        shapes: The geoms logged, one per entity.
        force_scale: Arrow length per force, m/N.
        floor_z: Height of the floor, m, for the CoM projections.
    """

    def __init__(
        self,
        path: str | Path,
        model: mujoco.MjModel | None = None,
        *,
        data: mujoco.MjData | None = None,
        application_id: str = "balance-sim",
        recording_id: str | None = None,
        force_scale: float = DEFAULT_FORCE_SCALE,
        floor_z: float = 0.0,
        geom_groups: Sequence[int] = DEFAULT_GEOM_GROUPS,
        flush_every: int = DEFAULT_FLUSH_EVERY,
        support_tolerance: float = 1e-3,
        title: str | None = None,
    ):
        """Open the file and log the model's static scene.

        Args:
            path: Destination .rrd; its folder is created.
            model: The MuJoCo model whose geoms are drawn (None: no scene).
            data: State whose body poses are logged at the current time (0 s)
                with the scene (default: the model's reference pose qpos0).
            application_id: rerun application id.
            recording_id: rerun recording id (default: a random one).
            force_scale: Arrow length per force, m/N.
            floor_z: Height of the floor, m.
            geom_groups: Geom groups drawn (MuJoCo's viewer default: 0, 1, 2).
            flush_every: Ticks buffered per entity between two sends.
            support_tolerance: A support polygon is re-logged when a vertex
                moved by more than this, m, or the vertex count changed.
            title: Recording name shown in the viewer (scenario, controller).
        """
        path = Path(path)
        if path.suffix != ".rrd":
            raise InputError(f"a rerun recording must end in .rrd, got '{path.name}'")
        if force_scale <= 0 or flush_every < 1:
            raise InputError(
                "force_scale must be > 0 m/N and flush_every >= 1 tick; got "
                f"{force_scale}, {flush_every}"
            )
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.enabled = True
        self.force_scale = float(force_scale)
        self.floor_z = float(floor_z)
        self._flush_every = int(flush_every)
        self._support_tol = float(support_tolerance)
        self._t = 0.0
        self._tracks: dict[str, _Track] = {}
        self._groups: set[str] = set()
        self._support: dict[str, NDArray[np.float64]] = {}
        self._closed = False

        self._rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.application_id = application_id
        self.recording_id = self._rec.get_recording_id()
        # The layout is sent once, by close(), with a panel per plot group logged:
        # two blueprints in one file would leave the viewer's choice to chance.
        self._rec.save(path)
        if title:
            self._rec.send_recording_name(title)

        self.shapes: list[GeomShape] = []
        self._bodies: list[int] = []
        self._body_track: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._body_n = 0
        self._body_entities: list[str] = []
        if model is not None:
            self._log_scene(model, geom_groups, data)

    # -- static scene -------------------------------------------------------------

    def _log_scene(
        self, model: mujoco.MjModel, groups: Sequence[int], state: mujoco.MjData | None
    ) -> None:
        rec = self._rec
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        data = mujoco.MjData(model)  # bodies welded to the world: any state will do
        mujoco.mj_kinematics(model, data)
        self.shapes = geom_shapes(model, groups)
        moving = moving_bodies(model)
        drawn = {s.body_id for s in self.shapes}
        self._bodies = [b for b in moving if b in drawn]
        self._body_entities = [body_entity(model, b) for b in self._bodies]
        for b in sorted(drawn - set(moving)):  # welded to the world: pose logged once
            if b == 0:
                continue
            rec.log(
                body_entity(model, b),
                rr.Transform3D(
                    translation=data.xpos[b], quaternion=rerun_quaternion(data.xquat[b])
                ),
                static=True,
            )
        for shape in self.shapes:
            rec.log(
                shape.entity,
                rr.Transform3D(translation=shape.pos, quaternion=rerun_quaternion(shape.quat)),
                primitive(model, shape),
                static=True,
            )
        cap = self._flush_every
        self._body_track = (np.empty(cap), np.empty((cap, len(self._bodies), 7)))
        self._body_idx = np.array(self._bodies, dtype=np.intp)
        if self._bodies:
            self.log_bodies(data if state is None else state)

    # -- per tick ---------------------------------------------------------------------

    def set_time(self, t: float) -> None:
        """Set the simulation time, s, of what is logged next."""
        self._t = float(t)

    def log_bodies(self, data: mujoco.MjData) -> None:
        """Log the world pose of every moving body that carries a drawn geom.

        The poses are ``data.xpos`` / ``data.xquat``: exact after
        ``mj_forward`` or ``mj_kinematics``; after ``mj_step`` they are those
        of the state the step started from (one physics step old).
        """
        if self._body_track is None or not self._bodies:
            return
        times, poses = self._body_track
        n = self._body_n
        times[n] = self._t
        idx = self._body_idx
        poses[n, :, :3] = data.xpos[idx]
        quat = data.xquat[idx]
        poses[n, :, 3:6] = quat[:, 1:]
        poses[n, :, 6] = quat[:, 0]
        self._body_n = n + 1
        if self._body_n == len(times):
            self._flush_bodies()

    def _flush_bodies(self) -> None:
        if self._body_track is None or self._body_n == 0:
            return
        times, poses = self._body_track
        n = self._body_n
        index = [rr.TimeColumn(TIMELINE, duration=_durations(times[:n]))]
        for k, entity in enumerate(self._body_entities):
            self._rec.send_columns(
                entity,
                indexes=index,
                columns=rr.Transform3D.columns(
                    translation=poses[:n, k, :3], quaternion=poses[:n, k, 3:]
                ),
            )
        self._body_n = 0

    def _track(self, entity: str, kind: str, width: int) -> _Track:
        track = self._tracks.get(entity)
        if track is None:
            track = _Track(entity, kind, width, self._flush_every)
            self._tracks[entity] = track
        return track

    def _row(self, track: _Track) -> NDArray[np.float64]:
        """Return the track's next row (stamped with the current time), to fill then commit."""
        track.times[track.n] = self._t
        return track.data[track.n]

    def _commit(self, track: _Track) -> None:
        track.n += 1
        if track.n == len(track.times):
            self._send(track)

    def _send(self, track: _Track) -> None:
        if track.n == 0:
            return
        self._rec.send_columns(
            track.entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=_durations(track.times[: track.n]))],
            columns=track.columns(),
        )
        track.n = 0

    def log_wrench(
        self, contact: str, point: ArrayLike, force: ArrayLike, kind: str = "measured"
    ) -> None:
        """Log a contact force as an arrow at its point, see :meth:`RunLogger.log_wrench`."""
        if kind not in ("measured", "target"):
            raise InputError(f"wrench kind must be 'measured' or 'target', got '{kind}'")
        entity = f"{WORLD}/contacts/{contact}/{kind}"
        track = self._tracks.get(entity)
        if track is None:
            track = self._track(entity, "arrow", 6)
            self._rec.log(
                entity,
                rr.Arrows3D.from_fields(
                    colors=[COLORS[kind]],
                    radii=[0.006],
                    labels=[f"{contact} {kind}"],
                    show_labels=False,
                ),
                static=True,
            )
        row = self._row(track)
        row[:3] = point
        row[3:] = force
        row[3:] *= self.force_scale
        self._commit(track)

    def log_com(
        self,
        measured: ArrayLike | None = None,
        ground_truth: ArrayLike | None = None,
        target: ArrayLike | None = None,
    ) -> None:
        """Log CoM positions, m, world frame, and their floor projections."""
        for kind, value in (
            ("measured", measured),
            ("ground_truth", ground_truth),
            ("target", target),
        ):
            if value is None:
                continue
            entity = f"{WORLD}/com/{kind}"
            track = self._tracks.get(entity)
            if track is None:
                track = self._track(entity, "point", 3)
                for suffix, radius in (("", 0.02), ("_floor", 0.012)):
                    self._rec.log(
                        entity + suffix,
                        rr.Points3D.from_fields(
                            colors=[COLORS[kind]],
                            radii=[radius],
                            labels=[f"CoM {kind}"],
                            show_labels=False,
                        ),
                        static=True,
                    )
            row = self._row(track)
            row[:] = value
            self._commit(track)
            floor = self._track(entity + "_floor", "point", 3)
            row_floor = self._row(floor)
            row_floor[:2] = row[:2]
            row_floor[2] = self.floor_z
            self._commit(floor)

    def log_scalar(self, name: str, value: float | ArrayLike) -> None:
        """Log a scalar or small vector at ``plots/<name>``."""
        entity = f"{PLOTS}/{name}"
        track = self._tracks.get(entity)
        if track is None:
            width = int(np.size(value))
            track = self._track(entity, "scalar", width)
            self._groups.add(name.split("/", 1)[0])
            leaf = name.rsplit("/", 1)[-1]
            names = [leaf] if width == 1 else [f"{leaf}[{i}]" for i in range(width)]
            self._rec.log(entity, rr.SeriesLines(names=names), static=True)
        self._row(track)[:] = value
        self._commit(track)

    def log_scalars(self, values: Mapping[str, float | ArrayLike]) -> None:
        """Log several scalars, see :meth:`log_scalar`."""
        for name, value in values.items():
            self.log_scalar(name, value)

    # -- rare items -------------------------------------------------------------------

    def _log_now(self, entity: str, archetype: rr.AsComponents, static: bool = False) -> None:
        if not static:
            self._rec.set_time(TIMELINE, duration=np.timedelta64(round(self._t * 1e9), "ns"))
        self._rec.log(entity, archetype, static=static)

    def log_support_area(self, vertices: ArrayLike, name: str = "csa") -> None:
        """Log a floor polygon (vertices (k, 2), m) when it differs from the last one."""
        v = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
        last = self._support.get(name)
        if (
            last is not None
            and last.shape == v.shape
            and np.max(np.abs(last - v), initial=0.0) <= self._support_tol
        ):
            return
        self._support[name] = v.copy()
        closed = np.vstack([v, v[:1]]) if len(v) else v
        strip = np.column_stack([closed, np.full(len(closed), self.floor_z + 1e-3)])
        self._log_now(
            f"{WORLD}/support/{name}",
            rr.LineStrips3D(
                [strip],
                colors=[COLORS["support"]],
                radii=[0.004],
                labels=[name],
                show_labels=False,
            ),
        )

    def log_wall_path(self, points: ArrayLike, hand: str = "") -> None:
        """Log a planned hand path on the wall, (k, 3) m, as a static line.

        The first hand's is ``world/wall_path``, another hand's ``world/wall_path/<hand>``.
        """
        self._static_path(f"{WORLD}/wall_path/{hand}" if hand else f"{WORLD}/wall_path", points)

    def log_floor_path(self, points: ArrayLike, sole: str) -> None:
        """Log a scheduled sole's planned path, (k, 3) m, as ``world/floor_path/<sole>``."""
        self._static_path(f"{WORLD}/floor_path/{sole}", points)

    def _static_path(self, entity: str, points: ArrayLike) -> None:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        self._log_now(
            entity,
            rr.LineStrips3D(
                [p], colors=[COLORS["path"]], radii=[0.003], labels=["path"], show_labels=False
            ),
            static=True,
        )

    def log_hand(self, position: ArrayLike, hand: str = "") -> None:
        """Add a hand's position, m, to its trace (one point per call).

        The first hand's trace is :data:`HAND_TRACE` (``hand`` empty), another
        hand's ``HAND_TRACE/<hand>``.
        """
        path = f"{HAND_TRACE}/{hand}" if hand else HAND_TRACE
        track = self._tracks.get(path)
        if track is None:
            track = self._track(path, "point", 3)
            self._rec.log(
                path,
                rr.Points3D.from_fields(colors=[COLORS["trace"]], radii=[0.003]),
                static=True,
            )
        self._row(track)[:] = np.ravel(position)
        self._commit(track)

    def log_event(self, text: str, level: str = "INFO") -> None:
        """Log a text event (state transition "INFO", fault "WARN"/"ERROR")."""
        self._log_now(EVENTS, rr.TextLog(text, level=level))

    # -- end --------------------------------------------------------------------------

    @property
    def groups(self) -> list[str]:
        """The plot groups logged so far (the standard ones if none)."""
        return sorted(self._groups or PLOT_GROUPS)

    def flush(self) -> None:
        """Send everything buffered (the file stays open)."""
        self._flush_bodies()
        for track in self._tracks.values():
            self._send(track)
        self._rec.flush()

    def close(self) -> None:
        """Send everything buffered and the blueprint, and close the file."""
        if self._closed:
            return
        self.flush()
        self._rec.send_blueprint(default_blueprint(self.groups))
        self._rec.flush()
        self._rec.disconnect()
        self._closed = True


def open_logger(
    path: str | Path | None, model: mujoco.MjModel | None, **kwargs: object
) -> RunLogger:
    """Return a :class:`RerunLogger` writing ``path``, or a do-nothing logger when it is None."""
    if path is None:
        return RunLogger()
    return RerunLogger(path, model, **kwargs)  # type: ignore[arg-type]
