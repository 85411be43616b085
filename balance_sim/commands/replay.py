"""``balance-sim replay FILE.rrd``: open a run's recording in the rerun viewer.

The file is checked first (it exists, is readable, and starts like an .rrd
file), so that a wrong path is one line on stderr and exit status 2 rather
than a viewer window with an error. The viewer is the ``rerun`` command that
comes with the rerun-sdk this project pins (run as ``python -m rerun_cli``,
so the one of this environment is used even when it is not on PATH); the
command waits until the viewer is closed. ``--web`` serves rerun's web viewer
instead, for a machine without a display: on ``--bind`` (default 127.0.0.1,
this machine only) at ``--port`` (HTTP, 9090) and ``--grpc-port`` (9876).

The viewer is this command's child and ends with it: on SIGINT or SIGTERM the
command stops it and waits for it, and on Linux the kernel sends it SIGTERM
when the command dies any other way (``PR_SET_PDEATHSIG``), so no server is
left listening.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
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
    parser.add_argument(
        "--bind",
        default="127.0.0.1",
        metavar="ADDR",
        help="address the web viewer listens on (default 127.0.0.1: this machine only; "
        "0.0.0.0: every interface)",
    )
    parser.add_argument(
        "--port", type=int, default=9090, metavar="P", help="the web viewer's HTTP port (9090)"
    )
    parser.add_argument(
        "--grpc-port",
        type=int,
        default=9876,
        metavar="P",
        help="the port of the viewer's data server (9876)",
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


def rerun_binary() -> str:
    """Return the path of the pinned rerun-sdk's ``rerun`` executable (as rerun_cli finds it)."""
    import rerun_cli

    override = os.environ.get("RERUN_CLI_PATH")
    suffix = ".exe" if sys.platform.startswith("win") else ""
    return override or os.path.join(os.path.dirname(rerun_cli.__file__), "rerun" + suffix)


def viewer_command(
    path: Path,
    web: bool = False,
    bind: str = "127.0.0.1",
    port: int = 9090,
    grpc_port: int = 9876,
) -> list[str]:
    """Return the command line that opens ``path`` in rerun's viewer (the binary itself).

    With ``web``, the web viewer listens on ``bind``, HTTP on ``port``, its
    data server on ``grpc_port``.
    """
    if not web:
        return [rerun_binary(), str(path)]
    ports = ["--web-viewer-port", str(port), "--port", str(grpc_port)]
    return [rerun_binary(), "--web-viewer", "--bind", bind, *ports, str(path)]


def _check_port(port: int, flag: str) -> None:
    if not 1 <= port <= 65535:
        raise InputError(f"must be a port number from 1 to 65535, got {port}", field=flag)


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Ask the kernel to send this process SIGTERM when its parent dies (Linux)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    pr_set_pdeathsig = 1
    libc.prctl(pr_set_pdeathsig, signal.SIGTERM)


def run_child(cmd: list[str]) -> int:
    """Run ``cmd`` as a child that ends with this process; return its exit status.

    The child runs in a process group of its own; SIGINT and SIGTERM, and
    the child's own end, stop that group (SIGTERM, then SIGKILL after 5 s);
    a signal returns 130 or 143.
    """
    linux = sys.platform.startswith("linux")
    env = dict(os.environ)
    if not _has_display():
        env["BROWSER"] = "true"  # no display: print the address, open no browser
    child = subprocess.Popen(
        cmd, preexec_fn=_die_with_parent if linux else None, env=env, start_new_session=True
    )
    caught: list[int] = []

    def stop(signum: int, frame: object) -> None:
        caught.append(signum)
        _stop_group(child, signal.SIGTERM)

    old = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            code = child.wait()
        finally:
            _stop_group(child, signal.SIGTERM)
            try:
                child.wait(timeout=5)
            except subprocess.TimeoutExpired:
                _stop_group(child, signal.SIGKILL)
                child.wait()
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return 128 + caught[0] if caught else code


def _stop_group(child: subprocess.Popen[bytes], sig: int) -> None:
    """Send ``sig`` to the child's process group (the viewer and what it started)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(child.pid, sig)


def _has_display() -> bool:
    if sys.platform != "linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run(args: argparse.Namespace) -> int:
    """Check the file, then run the viewer on it and return the viewer's exit status."""
    path = check_recording(args.file)
    _check_port(args.port, "--port")
    _check_port(args.grpc_port, "--grpc-port")
    if not args.web and not _has_display():
        raise BalanceSimError(
            "no display (neither DISPLAY nor WAYLAND_DISPLAY is set) for the native viewer; "
            f"use 'balance-sim replay --web {path}' to open it in a browser, or copy the "
            "file to a machine with a display and run 'rerun' on it"
        )
    cmd = viewer_command(path, args.web, args.bind, args.port, args.grpc_port)
    if args.web:
        print(f"web viewer: http://{args.bind}:{args.port} (Ctrl-C stops it)", flush=True)
    return run_child(cmd)
