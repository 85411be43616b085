"""Test doubles and scenario texts shared by the tests (on pytest's pythonpath)."""

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from balance_sim.control.interface import ControlOutput, Telemetry

#: The repository's root (the package's parent folder).
REPO = Path(__file__).resolve().parents[1]


def interpreted(test_file: str, function: str) -> Any:
    """Return ``function()`` of a test module run in a fresh interpreter with NUMBA_DISABLE_JIT=1.

    The kernels then run as plain Python, the same source: a test compares
    the value (returned through JSON, so lists, floats and bools) with the
    compiled one. ``test_file``: the module's ``__file__``.
    """
    module = Path(test_file).resolve()
    script = (
        "import json, sys\n"
        f"sys.path[:0] = [{str(module.parent)!r}, {str(Path(__file__).parent)!r}]\n"
        f"from {module.stem} import {function}\n"
        f"print(json.dumps({function}()))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": str(REPO)}
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    return json.loads(out.stdout)


#: Both soles as fixed contacts, the model's sole size, the authors' foot friction.
FEET = """
[[contact]]
name = "right_foot"
site = "r_sole"
half_length = 0.12
half_width = 0.069
friction = 0.5
[[contact]]
name = "left_foot"
site = "l_sole"
half_length = 0.12
half_width = 0.069
friction = 0.5
"""

#: A stance file's right foot (world coordinates) and a hand sliding on a wall at +x.
STANCE_FOOT = """
[[contact]]
name = "right_foot"
position = [0.0, -0.1, 0.0]
normal = [0, 0, 1]
x_axis = [1, 0, 0]
half_length = 0.12
half_width = 0.065
friction = 0.5
"""
STANCE_SLIDING_HAND = """
[[contact]]
name = "right_hand"
position = [0.45, -0.2, 1.0]
normal = [-1, 0, 0]
x_axis = [0, 0, 1]
half_length = 0.1
half_width = 0.05
friction = 0.1
mode = "sliding"
normal_force = 30.0
sliding_direction = [0, 1, 0]
"""


def standing_scenario(name: str, duration: float, extra: str = "") -> str:
    """Return the TOML of a scenario that only stands on both feet (no hand force)."""
    return f'name = "{name}"\nduration = {duration}\n[force]\ntarget = 0.0\n' + FEET + extra


class HoldPosture:
    """Sends the initial joint angles back (position control alone).

    It reports the hand force it is shown, as the push-wall controllers do,
    keeps every measurement it saw, and raises at ``fail_at`` (s) if given.
    """

    def __init__(self, fail_at=None):
        self.q0 = None
        self.fail_at = fail_at
        self.seen = []

    def reset(self, measurements):
        self.q0 = measurements.q.copy()

    def step(self, measurements, t):
        if self.fail_at is not None and t >= self.fail_at:
            raise RuntimeError("boom")
        self.seen.append(measurements)
        f_n = float(measurements.wrenches["r_palm"].force[2])
        return ControlOutput(
            self.q0.copy(), telemetry=Telemetry(phase="stand", hand_force_measured=f_n)
        )


class HoldFactory:
    """Builds a :class:`HoldPosture`; a module-level class, so spawned workers can pickle it."""

    def __call__(self, loaded, ground_truth=None):
        return HoldPosture()


def square_in_a_worker(x):
    """A batch job: (x squared, the worker's BLAS thread setting, its process id).

    Jobs with a smaller x sleep longer, so that they finish out of order.
    """
    import os
    import time

    time.sleep(0.05 * (3 - x) if x < 3 else 0.0)
    return x * x, os.environ.get("OPENBLAS_NUM_THREADS"), os.getpid()


def fail_on_two(x):
    """A batch job that raises for x == 2."""
    if x == 2:
        raise ValueError("two")
    return x


def command_args(module, *argv):
    """Parse ``argv`` with a command module's own arguments (no abbreviated flags)."""
    import argparse

    parser = argparse.ArgumentParser(allow_abbrev=False)
    module.add_arguments(parser)
    return parser.parse_args(list(argv))
