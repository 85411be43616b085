"""What a run produces: its :class:`RunResult` and the files of its output folder.

A run's folder holds ``metrics.json`` (strict JSON: NaN and infinities as
null), ``series.npz`` (the recorded columns, exact), ``run.rrd`` (written by
the runner's logger) and the PNG plots: ``force.png``, ``com.png``,
``top.png``, for a wiping scenario ``com_y.png`` and ``path.png``, and where a hand
slides or has a schedule ``modes.png`` (each contact's mode in the QP). Every
command writes its folder through :func:`staged_output`: a temporary folder
beside the destination that replaces it only when the block succeeds, so a
run that fails or is interrupted leaves no half-written folder, and each
folder it writes holds the marker :data:`MARKER`. A run's folder also holds
``scenario.toml``, the resolved scenario (every field, no ``extends``): running
it again gives the same ``state_sha256``.

Folders: by default each run gets a new one, ``runs/<variant>-<NNN>``
(:func:`variant_name`, :func:`new_run_dir`), and ``runs/latest`` links to the
newest; ``--out`` may name a new or empty folder or one balance-sim wrote
(:func:`check_out_dir`), never a folder holding other files.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import InputError
from balance_sim.logging.series import SOLE_PREFIX, RunSeries
from balance_sim.scenario import Scenario


@dataclass
class RunResult:
    """What a run produced.

    Attributes:
        scenario: Scenario name.
        controller: Controller kind.
        status: One of :data:`balance_sim.metrics.STATUSES`.
        metrics: The content of metrics.json.
        series: The recorded per-tick series.
        out_dir: Where the outputs were written, or None.
        failed_criteria: Success criteria that failed: name -> reason.
        events: (t, text) of the run's events.
        soles: Initial world position of each sole site, m.
        support_areas: CoM support areas worth drawing: "CSA at rest" and
            "CSA at peak force", vertices (k, 2), m.
        wipe_path: The planned palm path in the wall plane (y, z), (k, 2), m,
            for a wiping scenario; None otherwise.
    """

    scenario: str
    controller: str
    status: str
    metrics: dict[str, Any]
    series: RunSeries
    out_dir: Path | None = None
    failed_criteria: dict[str, str] = field(default_factory=dict)
    events: list[tuple[float, str]] = field(default_factory=list)
    soles: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    support_areas: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    wipe_path: NDArray[np.float64] | None = None


def json_ready(value: Any) -> Any:
    """Return a strict-JSON-ready copy: numpy values to Python, NaN and infinities to None."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


def write_text_atomic(path: Path, text: str) -> Path:
    """Write a file through a temporary one renamed into place (never half-written)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def write_json(path: Path, value: Any, indent: int = 2) -> Path:
    """Write ``value`` as strict JSON (see :func:`json_ready`), atomically."""
    return write_text_atomic(path, json.dumps(json_ready(value), indent=indent) + "\n")


#: The file in every folder balance-sim writes, so that it may replace the folder later.
MARKER = ".balance-sim"

#: Names of the files of a run, regress or sweep folder written before :data:`MARKER` existed.
_LEGACY_OUTPUTS = frozenset(
    {"metrics.json", "series.npz", "run.rrd", "force.png", "com.png", "com_y.png", "top.png"}
    | {"path.png", "regress.json", "regress.md", "cases", "sweep.json", "sweep.md", "sweep.png"}
)


def check_out_dir(out: Path, flag: str = "--out", replaces: bool = True) -> None:
    """Raise InputError unless ``out`` is, or can become, a folder this process may write into.

    A folder the command replaces whole (:func:`staged_output`) must be new,
    empty, or written by balance-sim (it holds :data:`MARKER`, or only the
    files of a run).

    Args:
        out: The output folder.
        flag: The command-line flag that named it, for the message.
        replaces: Whether the command replaces the folder (False: it only
            writes its own files into it, and other files may stay).
    """
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder", field=flag, source=str(out))
    if replaces and out.is_dir() and not (out / MARKER).exists():
        foreign = sorted(p.name for p in out.iterdir() if p.name not in _LEGACY_OUTPUTS)
        if foreign:
            shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
            raise InputError(
                f"holds files balance-sim did not write ({shown}), which a run would replace: "
                "give a new or empty folder, or one a run wrote",
                field=flag,
                source=str(out),
            )
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"cannot write into '{probe}'", field=flag, source=str(out))


@contextlib.contextmanager
def staged_output(out_dir: Path | None) -> Iterator[Path | None]:
    """Yield a temporary folder that replaces ``out_dir`` only if the block succeeds.

    Yields None (and writes nothing) when ``out_dir`` is None.
    """
    if out_dir is None:
        yield None
        return
    out_dir = Path(out_dir)
    if out_dir.is_symlink():  # e.g. runs/latest: replace the folder it links to
        out_dir = out_dir.resolve()
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    (tmp / MARKER).write_text("written by balance-sim; it may replace this folder\n")
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if out_dir.exists():
        shutil.rmtree(out_dir)
    tmp.replace(out_dir)


def write_run_outputs(stage: Path, scenario: Scenario, result: RunResult) -> None:
    """Write metrics.json, series.npz and the plots of a run into ``stage``."""
    write_json(stage / "metrics.json", result.metrics)
    write_text_atomic(stage / "scenario.toml", scenario.to_toml())
    result.series.to_npz(stage / "series.npz")
    write_plots(stage, scenario, result)


def write_plots(stage: Path, scenario: Scenario, result: RunResult) -> None:
    """Write a run's PNG plots (see the module docstring) into ``stage``."""
    from balance_sim.logging import plots

    s, sc = result.series, scenario
    phase_names = result.metrics.get("phases", [])
    labels = [phase_names[int(i)] if i >= 0 else "" for i in s["phase"]]
    phases = plots.phases_from_labels(s.t, labels)
    common = {"scenario": variant_label(sc), "controller": result.controller}
    measured = s["hand_force_measured"]
    names = [h.name for h in sc.hands if f"hand/{h.name}/force_target" in s]
    hands = {n: (s[f"hand/{n}/force_target"], s[f"hand/{n}/force_measured"]) for n in names}
    plots.plot_force(
        stage / "force.png",
        s.t,
        s["hand_force_target"],
        measured,
        phases=phases,
        hands=hands if len(hands) > 1 else None,  # every hand's, when there are several
        **common,
    )
    axes = ("x", "y") if result.wipe_path is not None else ("x",)
    for i, axis in enumerate(axes):  # sideways friction moves the CoM in y: its own plot
        plots.plot_com(
            stage / ("com.png" if axis == "x" else f"com_{axis}.png"),
            s.t,
            measured=s["com_est"][:, i],
            ground_truth=s["com_gt"][:, i],
            target=s["com_target"][:, i],
            qp_target=s[f"ctl/com_raw_{axis}"] if f"ctl/com_raw_{axis}" in s else None,
            force=measured,
            phases=phases,
            axis=axis,
            **common,
        )
    feet = [
        plots.rectangle(result.soles[c.site][:2], [1.0, 0.0], 2 * c.half_length, 2 * c.half_width)
        for c in sc.contact
        if c.site in result.soles
    ]
    traces = {}
    for c in sc.contact:  # a scheduled sole: where it was to go, where it went, where it ends
        if c.site in result.soles and c.phase and f"ctl/{c.name}/path_x" in s:
            pos = np.asarray(s[f"{SOLE_PREFIX[c.site]}_pos"])
            traces[f"{c.name} planned"] = np.column_stack(
                [s[f"ctl/{c.name}/path_x"], s[f"ctl/{c.name}/path_y"]]
            )
            traces[c.name] = pos[:, :2]
            feet.append(
                plots.rectangle(pos[-1, :2], [1.0, 0.0], 2 * c.half_length, 2 * c.half_width)
            )
    plots.plot_top(
        stage / "top.png",
        feet=feet,
        support_areas=result.support_areas or None,
        com=s["com_gt"][:, :2],
        cops={"left sole": s["lf_cop"], "right sole": s["rf_cop"]},
        traces=traces or None,
        **common,
    )
    modes = _contact_modes(sc, result)
    if modes:
        plots.plot_modes(stage / "modes.png", s.t, modes, **common)
    if result.wipe_path is not None:
        # the hand's trace while it presses on the wall (not the reach)
        pressing = np.asarray(measured) >= sc.force.contact_threshold
        plots.plot_path(
            stage / "path.png",
            result.wipe_path,
            np.asarray(s["palm_gt"])[pressing, 1:],
            scenario=variant_label(sc),
            controller=result.controller,
        )


def _contact_modes(sc: Scenario, result: RunResult) -> dict[str, NDArray[np.float64]]:
    """Return each contact's mode code per tick in the QP, when a contact slides or switches.

    A sole is fixed, or as its schedule's load was (``ctl/<contact>/qp_mode``);
    a hand is sliding where its QP contact was (``ctl/<prefix>qp_sliding``),
    else its schedule's mode (fixed or prescribed), else prescribed. Empty
    when no contact slides or has a schedule.
    """
    s = result.series
    hands = sc.hands
    if not any(c.slides or c.phase for c in sc.contact):
        return {}
    out = {
        c.name: np.asarray(s[f"ctl/{c.name}/qp_mode"])
        if f"ctl/{c.name}/qp_mode" in s
        else np.zeros(len(s))
        for c in sc.contact
        if c.site in result.soles
    }
    for i, h in enumerate(hands):
        prefix = "ctl/" if i == 0 else f"ctl/{h.name}/"
        code = np.asarray(s[f"{prefix}mode"]) if f"{prefix}mode" in s else np.ones(len(s))
        if f"{prefix}qp_sliding" in s:
            code = np.where(np.asarray(s[f"{prefix}qp_sliding"]) > 0.5, 2.0, code)
        out[h.name] = code
    return out


def variant_label(scenario: Scenario) -> str:
    """Return the scenario and variant a title names (:meth:`Scenario.variant_label`)."""
    return scenario.variant_label()


def variant_name(scenario: Scenario) -> str:
    """Return a run's variant as a folder name (:meth:`Scenario.variant`)."""
    return scenario.variant()


def new_run_dir(root: Path, variant: str) -> Path:
    """Create and return the next free ``root/<variant>-<NNN>`` (001, 002, ...)."""
    root.mkdir(parents=True, exist_ok=True)
    pattern = re.compile(rf"^{re.escape(variant)}-(\d+)$")
    taken = [int(m.group(1)) for p in root.iterdir() if (m := pattern.match(p.name))]
    n = max(taken, default=0) + 1
    while True:
        out = root / f"{variant}-{n:03d}"
        try:
            out.mkdir()
        except FileExistsError:  # another run took it
            n += 1
            continue
        (out / MARKER).write_text("reserved by balance-sim for a run\n")
        return out


def link_latest(out: Path, name: str = "latest") -> Path | None:
    """Point ``out.parent/latest`` at ``out`` (a relative symlink, replaced atomically).

    Returns the link, or None where the file system has no symlinks.
    """
    link = out.parent / name
    tmp = out.parent / f".{name}.{os.getpid()}"
    try:
        tmp.unlink(missing_ok=True)
        tmp.symlink_to(out.name, target_is_directory=True)
        os.replace(tmp, link)
    except OSError:
        tmp.unlink(missing_ok=True)
        return None
    return link
