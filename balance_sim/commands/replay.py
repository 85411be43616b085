"""``balance-sim replay FILE.rrd``: open a run's recording in the rerun viewer.

The file is checked first (it exists, is readable, and starts like an .rrd
file), so that a wrong path is one line on stderr and exit status 2 rather
than a viewer window with an error. The viewer is the ``rerun`` command that
comes with the rerun-sdk this project pins (run as ``python -m rerun_cli``,
so the one of this environment is used even when it is not on PATH); the
command waits until the viewer is closed. ``--web`` serves rerun's web viewer
instead, for a machine without a display.
"""

from __future__ import annotations

import argparse
import os
import stat
import subprocess
import sys
from pathlib import Path

from balance_sim.exceptions import BalanceSimError, InputError

NAME = "replay"
HELP = (
    "Open a run's .rrd recording (e.g. runs/push_wall-centroidal-qp/run.rrd) in the rerun viewer."
)

#: First bytes of an .rrd file written by rerun 0.2x and later.
RRD_MAGIC = b"RRF2"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("file", metavar="FILE.rrd", type=Path, help="the recording to open")
    parser.add_argument(
        "--web",
        action="store_true",
        help="open rerun's web viewer in a browser instead of the native viewer",
    )


def check_recording(path: Path) -> Path:
    """Return ``path`` if it is a readable .rrd recording.

    Raises:
        InputError: Missing, a folder, not ending in .rrd, not a regular file
            (a FIFO would block the viewer), unreadable, or not starting with
            the .rrd magic bytes; the message names the path.
    """
    where = str(path)
    if not path.exists() and not path.is_symlink():
        raise InputError("no such file; give the .rrd file a run wrote (run.rrd)", source=where)
    if path.is_dir():
        raise InputError("is a folder; give the .rrd file inside it (run.rrd)", source=where)
    if path.suffix != ".rrd":
        raise InputError(
            f"not a rerun recording: the name must end in .rrd, got '{path.suffix or '(none)'}'",
            source=where,
        )
    try:
        if not stat.S_ISREG(path.stat().st_mode):
            raise InputError("is not a regular file (a pipe, a device, ...)", source=where)
        with path.open("rb") as stream:
            head = stream.read(len(RRD_MAGIC))
    except OSError as exc:
        raise InputError(f"cannot be read ({exc.strerror})", source=where) from None
    if head != RRD_MAGIC:
        raise InputError(
            "not a rerun recording: it does not start with the .rrd header "
            f"{RRD_MAGIC!r} (empty, truncated or another format)",
            source=where,
        )
    return path


def viewer_command(path: Path, web: bool = False) -> list[str]:
    """Return the command line that opens ``path`` in rerun's viewer."""
    return [sys.executable, "-m", "rerun_cli", *(["--web-viewer"] if web else []), str(path)]


def _has_display() -> bool:
    if sys.platform != "linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run(args: argparse.Namespace) -> int:
    """Check the file, then run the viewer on it and return the viewer's exit status."""
    path = check_recording(args.file)
    if not args.web and not _has_display():
        raise BalanceSimError(
            "no display (neither DISPLAY nor WAYLAND_DISPLAY is set) for the native viewer; "
            f"use 'balance-sim replay --web {path}' to open it in a browser, or copy the "
            "file to a machine with a display and run 'rerun' on it"
        )
    return subprocess.call(viewer_command(path, web=args.web))
