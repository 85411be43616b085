"""``balance-sim run SCENARIO.toml``: run any scenario file in closed loop.

Also holds what every scenario command shares (push-wall, wipe): the common
flags, the overrides they map to, the run itself and the summary table.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from balance_sim.commands import EXIT_FAILED, EXIT_OK
from balance_sim.exceptions import InputError
from balance_sim.outputs import (
    MARKER,
    check_out_dir,
    link_latest,
    new_run_dir,
    variant_label,
    variant_name,
)
from balance_sim.overrides import Override, parse_set
from balance_sim.robot.robots import ROBOT_NAMES
from balance_sim.scenario import find_scenario, load_scenario, shipped_scenarios

NAME = "run"
HELP = "Run a scenario file in closed loop; write run.rrd, metrics.json and plots to DIR."

#: Metrics shown in the summary table, in order, when present.
SUMMARY = (
    "status",
    "target_force_N",
    "hold_force_mean_N",
    "hold_force_rmse_N",
    "max_sustained_force_N",
    "max_flat_footed_force_N",
    "predicted_baseline_limit_N",
    "com_shift_at_target_m",
    "predicted_com_shift_m",
    "com_shift_ratio",
    "com_force_correlation",
    "com_lag_s",
    "com_tracking_lag_s",
    "com_hysteresis_m",
    "sliding_force_mean_N",
    "sliding_force_rmse_N",
    "onset_force_error_max_N",
    "path_rmse_m",
    "friction_ratio_measured",
    "friction_ratio_model",
    "friction_estimate_final",
    "friction_estimate_error",
    "sliding_direction_error_p95_deg",
    "com_y_range_m",
    "csa_width_y_m",
    "csa_margin_min_m",
    "max_foot_tilt_deg",
    "max_foot_slip_m",
    "observer_com_error_max_m",
    "realtime_factor",
    "tick_us_median",
    "qp_us_median",
)


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flags every scenario command takes."""
    parser.add_argument("--out", type=Path, metavar="DIR", help="output folder (default: runs/)")
    parser.add_argument("--seed", type=int, metavar="K", help="override the scenario's seed")
    parser.add_argument("--duration", type=float, metavar="S", help="override the duration, s")
    parser.add_argument("--no-log", action="store_true", help="do not write run.rrd")
    parser.add_argument(
        "--viewer", action="store_true", help="show the run in MuJoCo's viewer (needs a display)"
    )
    parser.add_argument(
        "--video",
        action="store_true",
        help="also render run.mp4 after the run (offscreen, MUJOCO_GL=egl) and add it to run.rrd",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="exit 1 when the run misses a success criterion of the scenario",
    )
    parser.add_argument(
        "--com-target",
        choices=COM_TARGETS,
        help="the centroidal QP's CoM: the support area's centroid (the paper) or the "
        "Chebyshev centre, the largest ball of balanced CoM positions (default: the scenario's)",
    )
    add_set_argument(parser)


#: The CoM targets of ``--com-target`` (controller.com_target).
COM_TARGETS = ("centroid", "chebyshev")


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--set KEY=VALUE`` (repeatable): any scenario field (:mod:`balance_sim.overrides`)."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="set_fields",
        help="set any scenario field, e.g. --set force.target=40 --set "
        "contact.right_hand.friction=0.3 (repeatable; validated like the file)",
    )


#: Controller variants an experiment command can ask for.
CONTROLLERS = ("centroidal-qp", "fixed-com")


def add_experiment_arguments(
    parser: argparse.ArgumentParser, scenario: str, force_help: str
) -> None:
    """Add the flags of an experiment command (push-wall, wipe), then the common ones.

    Args:
        parser: The subcommand's parser.
        scenario: The default scenario file's name.
        force_help: What ``--force`` sets, for the help text.
    """
    parser.add_argument(
        "--controller", choices=CONTROLLERS, help="controller variant (default: the scenario's)"
    )
    parser.add_argument("--force", type=float, metavar="N", help=force_help)
    parser.add_argument(
        "--scenario", default=scenario, metavar="FILE", help=f"scenario file ({scenario})"
    )
    parser.add_argument(
        "--robot",
        choices=ROBOT_NAMES,
        help=f"the robot (default: the scenario's); with the default scenario, its "
        f"version for that robot when one is shipped ({scenario}_NAME)",
    )
    add_common_arguments(parser)


def experiment_scenario(args: argparse.Namespace, default: str) -> Path:
    """Return the scenario file of an experiment command.

    ``--robot NAME`` with the command's default scenario picks the shipped
    ``<default>_<NAME>`` (the experiment in that robot's geometry) when there
    is one; otherwise :func:`experiment_overrides` sets ``robot.model``.
    """
    name = args.scenario
    if (
        args.robot is not None
        and name == default
        and f"{default}_{args.robot}" in set(shipped_scenarios())
    ):
        name = f"{default}_{args.robot}"
    return find_scenario(name)


def experiment_overrides(
    args: argparse.Namespace, extra: dict[str, Override] | None = None
) -> dict[str, Override]:
    """Map an experiment command's flags (and the common ones) to scenario overrides.

    Args:
        args: The parsed flags.
        extra: The command's own flag overrides (e.g. wipe's ``--pattern``),
            applied before ``--set``.
    """
    flags = dict(extra or {})
    if args.robot is not None:
        flags["robot.model"] = Override("robot.model", args.robot, "--robot")
    if args.controller is not None:
        flags["controller.kind"] = Override("controller.kind", args.controller, "--controller")
    if args.force is not None:
        if not math.isfinite(args.force) or args.force < 0:
            raise InputError(f"must be a finite force >= 0 N, got {args.force}", field="--force")
        flags["force.target"] = Override("force.target", args.force, "--force")
    return common_overrides(args, flags)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``run``'s arguments."""
    parser.add_argument("scenario", metavar="SCENARIO.toml", help="scenario file or name")
    add_common_arguments(parser)


def common_overrides(
    args: argparse.Namespace, flags: dict[str, Override] | None = None
) -> dict[str, Override]:
    """Map the common flags, then ``--set``, to scenario overrides (validated with the file).

    Args:
        args: The parsed flags.
        flags: Overrides from the command's own flags, applied before ``--set``.
    """
    overrides: dict[str, Override] = dict(flags or {})
    if getattr(args, "com_target", None) is not None:
        overrides["controller.com_target"] = Override(
            "controller.com_target", args.com_target, "--com-target"
        )
    if args.seed is not None:
        overrides["seed"] = Override("seed", args.seed, "--seed")
    if args.duration is not None:
        if not math.isfinite(args.duration) or args.duration <= 0:
            raise InputError(
                f"must be a positive number of seconds, got {args.duration}", field="--duration"
            )
        overrides["duration"] = Override("duration", args.duration, "--duration")
    for key, ov in parse_set(args.set_fields).items():
        overrides.pop(key, None)
        overrides[key] = ov
    return overrides


def execute(path: Path, overrides: Mapping[str, Any], args: argparse.Namespace) -> int:
    """Load, run, write the outputs and print the summary; return the exit code.

    The outputs go to ``--out`` (checked first, see
    :func:`balance_sim.outputs.check_out_dir`), or to a new folder
    ``runs/<variant>-<NNN>`` that ``runs/latest`` then links to.
    """
    from balance_sim.runner import run_scenario

    loaded = load_scenario(path, overrides)
    sc = loaded.scenario
    if args.out is not None:
        check_out_dir(args.out)
    hooks = [_viewer_hook()] if args.viewer else []
    capture = None
    if getattr(args, "video", False):
        from balance_sim.video import FrameCapture

        capture = FrameCapture()
        hooks.append(capture)
    on_tick = _chain(hooks)
    out = args.out if args.out is not None else new_run_dir(Path("runs"), variant_name(sc))
    try:
        result = run_scenario(loaded, out_dir=out, log=not args.no_log, on_tick=on_tick)
    except BaseException:
        if args.out is None and [p.name for p in out.iterdir()] == [MARKER]:
            shutil.rmtree(out)  # the folder reserved for this run, still empty
        raise
    if args.out is None:
        link_latest(out)
    print_summary(result.metrics, out, result.failed_criteria, variant_label(sc))
    if capture is not None:
        _write_video(out, capture, variant_label(sc), log=not args.no_log)
    if args.check and result.failed_criteria:
        return EXIT_FAILED
    return EXIT_OK


def print_summary(
    metrics: dict[str, Any], out: Path, failed: dict[str, str], title: str | None = None
) -> None:
    """Print the run's main figures as a table, then where the outputs are."""
    from rich.console import Console
    from rich.table import Table

    title = title or str(metrics.get("scenario"))
    table = Table(title=f"{title} / {metrics.get('controller')}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key in SUMMARY:
        if key in metrics:
            value = metrics[key]
            text = f"{value:.4g}" if isinstance(value, float) else str(value)
            unmeasured = value is None or (isinstance(value, float) and not math.isfinite(value))
            table.add_row(key, "n/a" if unmeasured else text)
    console = Console(file=sys.stdout)
    console.print(table, markup=False)
    for note in metrics.get("notes", []):
        console.print(note, markup=False, highlight=False)
    if failed:
        console.print("missed criteria: " + "; ".join(failed.values()), markup=False)
    files = (
        sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) if out.is_dir() else []
    )
    console.print(f"outputs: {out}/ ({', '.join(files)})", markup=False, highlight=False)


def _chain(hooks: list[Callable[[Any, Any, Any], None]]) -> Callable[[Any, Any, Any], None] | None:
    """Return one tick hook calling each of ``hooks`` (None without any)."""
    if not hooks:
        return None
    if len(hooks) == 1:
        return hooks[0]

    def hook(plant: Any, measurements: Any, output: Any) -> None:
        for h in hooks:
            h(plant, measurements, output)

    return hook


def _write_video(out: Path, capture: Any, title: str, log: bool) -> None:
    """Render run.mp4 into ``out``, add it to run.rrd, and say so."""
    from balance_sim.video import attach_video, write_video

    video = write_video(out / "run.mp4", capture, title=title)
    if log and (out / "run.rrd").is_file():
        attach_video(out / "run.rrd", video.path, capture)
    print(
        f"video: {video.path} ({video.frames} frames, {video.duration_s:.2f} s, "
        f"{video.size_bytes / 1e6:.1f} MB, rendered in {video.render_s:.1f} s)"
    )


def _viewer_hook() -> Callable[[Any, Any, Any], None]:
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        raise InputError(
            "needs a display (DISPLAY is not set); run headless without it and open "
            "run.rrd with 'balance-sim replay'",
            field="--viewer",
        )
    import mujoco.viewer

    state: dict[str, Any] = {}

    def hook(plant: Any, measurements: Any, output: Any) -> None:
        if "viewer" not in state:
            state["viewer"] = mujoco.viewer.launch_passive(plant.model, plant.data)
        state["viewer"].sync()

    return hook


def run(args: argparse.Namespace) -> int:
    """Run ``balance-sim run``."""
    return execute(find_scenario(args.scenario), common_overrides(args), args)
