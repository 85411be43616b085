"""The closed-loop benchmark: its JSON's shape and the consistency of its figures (no times)."""

import json
import math

import pytest

from balance_sim.bench import closed_loop
from balance_sim.cli import main
from balance_sim.exceptions import InputError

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
def figures():
    return closed_loop.bench_closed_loop(duration=1.0, physics_repeats=1)


def test_replay_passes_through_the_same_states(figures):
    # the physics alone, driven by the recorded targets, is the closed loop's physics
    assert figures["replay_max_abs_qpos_diff"] == 0.0
    assert figures["status"] == "ok"
    assert figures["ticks"] == 200 and figures["sim_s"] == pytest.approx(1.0)


def test_figures_are_consistent(figures):
    f = figures
    assert f["closed_loop_vs_physics_ratio"] == pytest.approx(
        f["closed_loop_s_per_sim_s"] / f["physics_only_s_per_sim_s"], rel=1e-12
    )
    assert f["realtime_factor"] == pytest.approx(1.0 / f["closed_loop_s_per_sim_s"], rel=1e-12)
    assert f["closed_loop_vs_physics_ratio_cpu"] == pytest.approx(
        f["closed_loop_cpu_s_per_sim_s"] / f["physics_only_cpu_s_per_sim_s"], rel=1e-12
    )
    assert f["physics_only_cpu_s_per_sim_s"] > 0
    period_us = 5000.0
    assert f["closed_loop_us_per_tick"] == pytest.approx(f["closed_loop_s_per_sim_s"] * period_us)
    assert f["physics_us_per_tick"] == pytest.approx(f["physics_only_s_per_sim_s"] * period_us)
    # the loop contains the physics and the controller's step
    assert f["runner_us_per_tick"] == pytest.approx(
        f["closed_loop_us_per_tick"] - f["physics_us_per_tick"] - f["tick_us_mean"]
    )
    assert f["tick_us_p99"] >= f["tick_us_median"] > 0


def test_in_loop_split_adds_up_to_the_loop(figures):
    f = figures
    n = f["in_loop_ticks"]
    assert n == f["ticks"] - 1  # every tick after the first had its Plant.step timed
    parts = (
        f["physics_in_loop_us_per_tick"],
        f["controller_in_loop_us_per_tick"],
        f["runner_bookkeeping_us_per_tick"],
        f["bench_overhead_us_per_tick"],
    )
    assert sum(parts) == pytest.approx(f["loop_in_loop_us_per_tick"], rel=1e-9)
    assert all(p > 0 for p in parts)
    # the timed window (ticks 2..n) lies inside the loop's whole wall time ...
    assert n * f["loop_in_loop_us_per_tick"] < f["ticks"] * f["closed_loop_us_per_tick"]
    # ... and holds every timed step and every controller step
    assert n * (parts[0] + parts[1]) < n * f["loop_in_loop_us_per_tick"]
    assert f["physics_in_loop_vs_replay_ratio"] == pytest.approx(
        f["physics_in_loop_us_per_tick"] / f["physics_us_per_tick"], rel=1e-12
    )
    # the parts of the tick are inside it
    for part in ("observer_us_median", "qp_us_median", "ik_us_median"):
        assert 0 < f[part] < f["tick_us_p99"]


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
        closed_loop.load("scenarios/faults/push.toml")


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
