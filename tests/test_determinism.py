"""Same scenario and seed: identical metrics and state trajectory, in-process or in workers."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from balance_sim import regress
from balance_sim.logging import series as series_mod
from balance_sim.logging.series import RunSeries
from balance_sim.outputs import json_ready
from balance_sim.runner import run_scenario
from balance_sim.scenario import SCENARIO_DIR, load_scenario

PUSH_WALL = SCENARIO_DIR / "push_wall.toml"
FAULT_300N = SCENARIO_DIR / "faults" / "infeasible_300N.toml"
WIPE = SCENARIO_DIR / "wipe.toml"
REPO = Path(__file__).resolve().parents[1]
#: Long enough to reach the wall (contact at ~2.5 s, ramp from 4 s): observer,
#: QP with the hand, IK and admittance all run.
SHORT = {"duration": 4.5}
#: Across processes: reach and approach (observer, feet-only QP, IK).
SHORTER = {"duration": 2.0}


def _deterministic(metrics):
    """The metrics without the wall-clock figures, NaN as None (NaN != NaN)."""
    return json_ready({k: v for k, v in metrics.items() if k not in regress.TIMING_METRICS})


def test_state_hash_sees_every_state_bit_and_ignores_timings():
    def series(com_x, tick_us):
        s = RunSeries(capacity=4)
        for k in range(3):
            s.append(0.005 * k, {"com_gt": [com_x, 0.0, 0.8], "tick_us": tick_us})
        return s

    base = series_mod.state_sha256(series(0.01, 900.0))
    assert series_mod.state_sha256(series(0.01, 1200.0)) == base
    assert series_mod.state_sha256(series(np.nextafter(0.01, 1.0), 900.0)) != base
    # a NaN is a NaN whatever its sign and payload bits
    negative_nan = -np.float64(np.nan)
    assert np.signbit(negative_nan)
    assert series_mod.state_sha256(series(negative_nan, 900.0)) == series_mod.state_sha256(
        series(np.nan, 900.0)
    )
    assert len(base) == 64


def test_same_scenario_and_seed_give_identical_metrics_and_trajectory():
    loaded = load_scenario(PUSH_WALL, SHORT)
    first = run_scenario(loaded, log=False, progress=False)
    second = run_scenario(loaded, log=False, progress=False)
    assert first.metrics["status"] == "incomplete"  # SHORT ends before the profile does
    assert _deterministic(first.metrics) == _deterministic(second.metrics)
    assert first.metrics["state_sha256"] == second.metrics["state_sha256"]
    assert first.metrics["state_sha256"] == series_mod.state_sha256(first.series)
    for name in series_mod.STATE_COLUMNS:
        np.testing.assert_array_equal(first.series[name], second.series[name])
    # what metrics.json records for a post-mortem
    versions = first.metrics["versions"]
    assert {"mujoco", "mink", "proxsuite", "pinocchio"} <= set(versions)
    assert all(versions[k] not in ("", "unknown") for k in ("mujoco", "pinocchio"))
    assert first.metrics["scenario_sha256"] == loaded.scenario.digest()
    assert first.metrics["seed"] == loaded.scenario.seed


@pytest.mark.slow
def test_results_do_not_depend_on_the_number_of_jobs():
    cases = [
        regress.Case("qp", PUSH_WALL, SHORTER),
        regress.Case("fixed", PUSH_WALL, {**SHORTER, "controller.kind": "fixed-com"}),
    ]
    one = regress.run_cases(cases, jobs=1)
    two = regress.run_cases(cases, jobs=2)
    assert [o.error for o in one + two] == [None] * 4
    for a, b in zip(one, two, strict=True):
        assert _deterministic(a.metrics) == _deterministic(b.metrics)
    # a worker's run is this process's run, bit for bit
    here = run_scenario(load_scenario(PUSH_WALL, SHORTER), log=False, progress=False)
    assert one[0].metrics["state_sha256"] == here.metrics["state_sha256"]
    # and the hash tells the two controllers apart
    assert one[0].metrics["state_sha256"] != one[1].metrics["state_sha256"]


#: One run in a fresh interpreter: argv = (scenario, duration, padding). The
#: padding (numpy buffers allocated before anything else) shifts where the
#: solvers' buffers land in memory, so that SIMD alignment, which moves
#: proxsuite's last bits, differs between the two processes.
_RUN_IN_A_PROCESS = """
import sys
import numpy as np
pad = [np.empty(8 * j + 1) for j in range(int(sys.argv[3]))]
from balance_sim.runner import run_scenario
from balance_sim.scenario import load_scenario
loaded = load_scenario(sys.argv[1], {"duration": float(sys.argv[2])})
run = run_scenario(loaded, log=False, progress=False)
print(run.metrics["state_sha256"], run.metrics["status"])
"""


def _hashes_in_separate_processes(scenario, duration, paddings):
    env = {**os.environ, "PYTHONPATH": str(REPO), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _RUN_IN_A_PROCESS, str(scenario), str(duration), str(k)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            cwd=REPO,
        )
        for k in paddings
    ]
    outs = []
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err[-2000:]
        outs.append(out.split()[-2:])
    return outs


def test_the_300n_fault_gives_one_state_hash_in_separate_processes():
    # 5 s covers tick 943, where the CoM presses on its bound and a weakly
    # active friction row used to make the QP's polish fail: proxsuite's raw,
    # alignment-dependent answer then leaked into the trajectory, and these two
    # processes gave different hashes (5d4147.., 951324..) in about half the
    # runs of this test; alignment also varies with address randomisation,
    # hence four processes.
    runs = _hashes_in_separate_processes(FAULT_300N, 5.0, (0, 3, 4, 6))
    assert [status for _, status in runs] == ["incomplete"] * 4  # 5 s of a 17 s profile
    assert len(runs[0][0]) == 64
    assert [h for h, _ in runs] == [runs[0][0]] * 4


def test_the_wipe_press_gives_one_state_hash_in_separate_processes():
    # 3.5 s covers the first touch (2.92 s), where the preload's ramp starts
    # from ~1e-5 N: a palm contact that weak in the centroidal QP made its
    # polish fail, and 6 processes split 3 / 3 between two hashes
    # (80af84.., 967a2a..) before MIN_PALM_QP_FORCE_N kept it out of the QP.
    runs = _hashes_in_separate_processes(WIPE, 3.5, (0, 1, 2, 3))
    assert [h for h, _ in runs] == [runs[0][0]] * 4
