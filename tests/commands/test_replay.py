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

    monkeypatch.setattr(replay.subprocess, "call", fake_call)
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
    assert main(["replay", str(recording)]) == 0
    assert viewer_calls == [[sys.executable, "-m", "rerun_cli", str(recording)]]
    assert main(["replay", "--web", str(recording)]) == 0
    assert viewer_calls[1] == [sys.executable, "-m", "rerun_cli", "--web-viewer", str(recording)]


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
    cmd = [*replay.viewer_command(replay.Path("x.rrd"))[:-1], "--version"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    assert "rerun-cli 0.41" in out.stdout
