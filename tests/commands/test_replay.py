import os
import subprocess
import sys

import pytest

from balance_sim.cli import main
from balance_sim.commands import replay
from balance_sim.logging.rerun_log import RerunLogger


@pytest.fixture
def recording(tmp_path):
    path = tmp_path / "run.rrd"
    with RerunLogger(path) as log:
        log.set_time(0.0)
        log.log_scalar("force/measured", 1.0)
    return path


@pytest.fixture
def viewer_calls(monkeypatch):
    """Record the viewer command instead of opening a window."""
    calls = []

    def fake_call(cmd):
        calls.append(cmd)
        return 0

    monkeypatch.setattr(replay, "run_child", fake_call)
    return calls


def _bad_input(capsys, argv, *fragments):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err
    return err


def test_missing_file_exits_2_naming_the_path(tmp_path, capsys, viewer_calls):
    missing = tmp_path / "nowhere" / "run.rrd"
    _bad_input(capsys, ["replay", str(missing)], str(missing), "no such file")
    assert viewer_calls == []


def test_folder_wrong_suffix_and_garbage_exit_2(tmp_path, capsys, viewer_calls):
    _bad_input(capsys, ["replay", str(tmp_path)], str(tmp_path), "is a folder")
    text = tmp_path / "run.txt"
    text.write_text("hello")
    _bad_input(capsys, ["replay", str(text)], str(text), "must end in .rrd, got '.txt'")
    garbage = tmp_path / "fake.rrd"
    garbage.write_bytes(b"not a recording at all")
    _bad_input(
        capsys, ["replay", str(garbage)], str(garbage), "does not start with the .rrd header"
    )
    empty = tmp_path / "empty.rrd"
    empty.write_bytes(b"")
    _bad_input(capsys, ["replay", str(empty)], str(empty), "not a rerun recording")
    assert viewer_calls == []


def test_unreadable_file_exits_2(tmp_path, capsys, viewer_calls):
    # a symbolic link to itself: nobody can read it, root included
    loop = tmp_path / "loop.rrd"
    loop.symlink_to(loop.name)
    _bad_input(
        capsys, ["replay", str(loop)], str(loop), "cannot be read (Too many levels of symbolic"
    )
    assert viewer_calls == []


def test_a_pipe_is_refused_without_blocking(tmp_path, capsys, viewer_calls):
    fifo = tmp_path / "pipe.rrd"
    os.mkfifo(fifo)  # opening it for reading would wait for a writer
    _bad_input(capsys, ["replay", str(fifo)], str(fifo), "is not a regular file")
    assert viewer_calls == []


def test_valid_recording_opens_the_viewer_on_it(recording, monkeypatch, capsys, viewer_calls):
    monkeypatch.setenv("DISPLAY", ":0")
    rerun = replay.rerun_binary()
    assert main(["replay", str(recording)]) == 0
    assert viewer_calls == [[rerun, str(recording)]]
    assert main(["replay", "--web", str(recording)]) == 0
    web = [rerun, "--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", "9090"]
    assert viewer_calls[1] == [*web, "--port", "9876", str(recording)]
    argv = ["replay", "--web", "--bind", "0.0.0.0", "--port", "8000", "--grpc-port", "8001"]
    assert main([*argv, str(recording)]) == 0
    assert viewer_calls[2][2:7] == ["--bind", "0.0.0.0", "--web-viewer-port", "8000", "--port"]


def test_no_display_asks_for_web(recording, monkeypatch, capsys, viewer_calls):
    monkeypatch.setattr(replay.sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["replay", str(recording)]) == 1
    err = capsys.readouterr().err
    assert "no display" in err and f"balance-sim replay --web {recording}" in err
    assert "Traceback" not in err
    assert viewer_calls == []


def test_the_viewer_command_exists_in_this_environment():
    # The first words of viewer_command() must start rerun's CLI of this venv.
    cmd = [replay.rerun_binary(), "--version"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    assert "rerun-cli 0.41" in out.stdout


def _children(pid):
    """Return the pids of a process's children (Linux /proc)."""
    path = f"/proc/{pid}/task/{pid}/children"
    with open(path) as f:
        return [int(p) for p in f.read().split()]


def _listening(port):
    """Return the local addresses listening on a TCP port (Linux /proc/net/tcp), as a.b.c.d."""
    found = []
    with open("/proc/net/tcp") as f:
        for line in f.readlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            host, hexport = local.split(":")
            if state == "0A" and int(hexport, 16) == port:
                found.append(".".join(str(int(host[i : i + 2], 16)) for i in (6, 4, 2, 0)))
    return found


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("signal_name", ["SIGKILL", "SIGTERM"])
def test_the_web_viewer_binds_localhost_and_dies_with_the_command(recording, signal_name):
    import signal
    import socket
    import time

    ports = []
    for _ in range(2):  # two free ports
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            ports.append(s.getsockname()[1])
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    argv = ["--web", "--port", str(ports[0]), "--grpc-port", str(ports[1]), str(recording)]
    cmd = [sys.executable, "-m", "balance_sim.cli", "replay", *argv]
    parent = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not (_listening(ports[0]) and _listening(ports[1])):
            assert parent.poll() is None, "replay ended before its viewer listened"
            assert time.monotonic() < deadline, "the viewer never listened"
            time.sleep(0.2)
        assert _listening(ports[0]) == ["127.0.0.1"] and _listening(ports[1]) == ["127.0.0.1"]
        viewer = _children(parent.pid)
        assert len(viewer) == 1
        parent.send_signal(getattr(signal, signal_name))
        parent.wait(timeout=30)
        deadline = time.monotonic() + 30
        while _alive(viewer[0]) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(viewer[0]), "the viewer outlived the command"
        assert _listening(ports[0]) == [] and _listening(ports[1]) == []
    finally:
        if parent.poll() is None:
            parent.kill()
