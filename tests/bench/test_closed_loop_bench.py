"""The closed-loop benchmark: the replay, the units and nesting of its timers (no time bounds)."""

import json
import math
import time

import numpy as np
import pytest

from balance_sim.bench import closed_loop
from balance_sim.cli import main
from balance_sim.exceptions import InputError
from balance_sim.runner import run_scenario

HEADLINE = {
    "tick_us_median",
    "tick_us_p99",
    "physics_only_s_per_sim_s",
    "closed_loop_s_per_sim_s",
    "closed_loop_vs_physics_ratio",
    "closed_loop_vs_physics_ratio_cpu",
    "physics_in_loop_us_per_tick",
    "runner_bookkeeping_us_per_tick",
    "realtime_factor",
    "qp_ratio_vs_best_alternative",
    "csa_speedup_vs_pypoman",
}


@pytest.fixture(scope="module")
def timed():
    """The benchmark's figures over 1 s, and the wall time of the call that made them."""
    t0 = time.perf_counter()
    figures = closed_loop.bench_closed_loop(duration=1.0, block=60)
    return figures, time.perf_counter() - t0


def test_the_replay_reproduces_the_closed_loops_trajectory_exactly():
    """The physics alone, driven block by block by the targets the servos got, passes
    through the same states."""
    loaded = closed_loop.load(duration=0.5)
    targets, states = [], []

    def on_tick(plant, measurements, output):
        targets.append(plant.joint_targets)
        states.append(np.array(plant.data.qpos))

    run_scenario(loaded, log=False, progress=False, on_tick=on_tick)
    assert len(targets) == 100
    replay = closed_loop.PhysicsReplay(loaded)
    replay.play(targets[:30])
    assert replay.qpos.tobytes() == states[29].tobytes()
    replay.play(targets[30:])
    assert replay.qpos.tobytes() == states[-1].tobytes()
    assert np.max(np.abs(states[-1] - states[0])) > 1e-3  # the robot did move


def test_the_json_reports_one_run_of_the_loop_and_its_replay(timed):
    f, call_s = timed
    # 1 s of push_wall: "incomplete", the run ends before its force profile
    assert f["status"] == "incomplete" and f["replay_max_abs_qpos_diff"] == 0.0
    assert f["ticks"] == 200 and f["sim_s"] == pytest.approx(1.0)
    # seconds per simulated second: the loop and its replay ran inside the call
    assert 0 < (f["closed_loop_s_per_sim_s"] + f["physics_only_s_per_sim_s"]) * f["sim_s"] < call_s
    # 199 ticks after the first, replayed in blocks of 60: three full ones and 19 ticks;
    # the run's ratio is a mediant of the blocks' ones
    assert f["replay_blocks"] == 4
    ratio = f["closed_loop_vs_physics_ratio"]
    assert f["block_ratio_min"] * (1 - 1e-12) <= ratio <= f["block_ratio_max"] * (1 + 1e-12)
    assert f["block_ratio_min"] <= f["block_ratio_median"] <= f["block_ratio_max"]
    # us per tick of 5 ms: the same figures in their other unit
    period_us = 5000.0
    assert f["closed_loop_us_per_tick"] == pytest.approx(f["closed_loop_s_per_sim_s"] * period_us)
    assert f["physics_us_per_tick"] == pytest.approx(f["physics_only_s_per_sim_s"] * period_us)
    # the controller's step is part of the loop's tick
    assert 0 < f["tick_us_median"] <= f["tick_us_p99"]
    assert f["tick_us_mean"] < f["closed_loop_us_per_tick"]
    for part in ("observer_us_median", "qp_us_median", "ik_us_median"):
        assert 0 < f[part] < f["tick_us_p99"]


def test_the_in_loop_parts_fit_in_the_loop(timed):
    f, _ = timed
    assert f["in_loop_ticks"] == f["ticks"] - 1  # every tick after the first had its step timed
    measured = (
        f["physics_in_loop_us_per_tick"],
        f["controller_in_loop_us_per_tick"],
        f["bench_overhead_us_per_tick"],
    )
    # each part timed on its own, inside the loop's tick timed whole: the
    # bookkeeping is what remains, so it is positive when the timers nest
    assert all(p > 0 for p in measured)
    assert sum(measured) < f["closed_loop_us_per_tick"]
    assert f["runner_bookkeeping_us_per_tick"] > 0


def test_targets_are_checked_against_their_bounds():
    checked = closed_loop.check_targets(
        {
            "closed_loop_vs_physics_ratio": 2.5,
            "qp_ratio_vs_best_alternative": 1.2,
            "csa_speedup_vs_pypoman": None,
        }
    )
    assert checked["closed_loop_vs_physics_ratio (target)"] == {
        "value": 2.5,
        "bound": "<= 3",
        "met": True,
    }
    assert checked["closed_loop_vs_physics_ratio (moonshot)"]["met"] is False
    assert checked["qp_ratio_vs_best_alternative (target)"]["met"] is False
    assert checked["csa_speedup_vs_pypoman (target)"]["met"] is None


def test_a_scenario_with_faults_is_refused():
    with pytest.raises(InputError, match=r"replays a scenario without faults; this one has 1"):
        closed_loop.load("faults/push")


def test_profile_accounts_for_the_tick():
    p = closed_loop.profile_tick(duration=0.5, top=10)
    assert p["ticks"] == 100 and len(p["functions"]) == 10
    cum = [r["cum_us_per_tick"] for r in p["functions"]]
    assert cum == sorted(cum, reverse=True)
    # the controller's step is the root: its cumulative time is the whole tick's
    root = p["functions"][0]
    assert root["function"].endswith("(step)") and root["calls_per_tick"] == 1.0
    assert root["cum_us_per_tick"] == pytest.approx(p["profiled_tick_us"], rel=0.05)
    assert all(r["self_us_per_tick"] <= r["cum_us_per_tick"] + 1e-9 for r in p["functions"])


def test_bench_json_has_the_issue_figures(capsys):
    assert main(["bench", "--json", "--duration", "0.5", "--ticks", "10"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert HEADLINE <= set(data)
    assert data["tick_us_median"] == data["closed_loop"]["tick_us_median"]
    assert data["qp_ratio_vs_best_alternative"] == data["core"]["qp_ratio_vs_best_alternative"]
    assert data["csa_speedup_vs_pypoman"] == data["core"].get("csa_speedup_vs_pypoman")
    ratio = data["targets"]["closed_loop_vs_physics_ratio (target)"]
    assert ratio["value"] == data["closed_loop_vs_physics_ratio"]
    assert ratio["met"] is (ratio["value"] <= 3.0)
    assert all(v is None or math.isfinite(v) for k, v in data.items() if k in HEADLINE)


def test_bench_duration_must_be_positive(capsys):
    assert main(["bench", "--duration", "-1"]) == 2
    assert "'--duration': must be a positive number of seconds, got -1.0" in capsys.readouterr().err


def test_bench_sets_the_closed_loops_scenario_fields(capsys):
    """--set reaches the benchmarked scenario (its sensing echoed), and is validated."""
    args = ["bench", "--json", "--duration", "0.2", "--ticks", "10"]
    assert main([*args, "--set", "robot.sensors.kind=ideal"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["closed_loop"]["sensing"] == "ideal"
    assert main([*args, "--set", "force.tagret=40"]) == 2
    err = capsys.readouterr().err
    assert "--set force.tagret=40" in err and "Traceback" not in err


def test_bench_core_refuses_scenario_fields(capsys):
    assert main(["bench", "--core", "--set", "force.target=40"]) == 2
    assert (
        "'--set': sets the closed loop's scenario fields; --core runs the balance core only"
        in capsys.readouterr().err
    )


def test_a_run_of_one_tick_times_nothing():
    """The window starts at the first tick's end: one tick gives NaN figures, no error."""
    f = closed_loop.bench_closed_loop(duration=0.005)
    assert f["ticks"] == 1 and f["replay_blocks"] == 0
    assert math.isnan(f["closed_loop_vs_physics_ratio"]) and math.isnan(f["physics_us_per_tick"])
