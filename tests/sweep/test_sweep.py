"""The sweep: cases, parallel runs, outputs, summary; a posture-holding double."""

import json
from concurrent.futures.process import BrokenProcessPool

import numpy as np
import pytest
from doubles import HoldFactory, standing_scenario

from balance_sim import sweep
from balance_sim.exceptions import InputError

SCENARIO = standing_scenario("sweepme", 1.2)


@pytest.fixture
def base(tmp_path):
    p = tmp_path / "sweepme.toml"
    p.write_text(SCENARIO)
    return p


def runs(result):
    """The rows without their wall-clock time."""
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in result.cases]


def spec(base, **axes):
    return sweep.SweepSpec(scenario=base, axes=axes, push_time=0.3)


def test_grid_and_seeded_sample(base):
    grid = sweep.cases_of(spec(base, push=[0.0, 10.0], floor_friction=[0.3, 1.0, 2.0]))
    assert len(grid) == 6 and grid[1] == {"push": 0.0, "floor_friction": 1.0}
    s = sweep.SweepSpec(base, {"push": (0.0, 100.0), "mass_error": [0.0, 0.1]}, samples=5, seed=3)
    a, b = sweep.cases_of(s), sweep.cases_of(s)
    assert a == b and len(a) == 5
    assert all(0.0 <= c["push"] <= 100.0 and c["mass_error"] in (0.0, 0.1) for c in a)
    s.seed = 4
    assert sweep.cases_of(s) != a


def test_a_case_becomes_overrides_and_faults(base):
    loaded = sweep.case_scenario(
        sweep.SweepSpec(base, {}, seed=7, push_time=0.4),
        {"push": 40.0, "push_duration": 0.1, "floor_friction": 0.4, "mass_error": 0.1},
    )
    sc = loaded.scenario
    assert sc.scene.floor_friction == 0.4
    kinds = {f.kind: f for f in sc.fault}
    assert kinds["push"].force == (-40.0, 0.0, 0.0) and kinds["push"].time == 0.4
    assert kinds["push"].duration == 0.1 and kinds["push"].body is None  # the robot's torso
    assert kinds["mass-error"].scale == 0.1 and kinds["mass-error"].seed == 7
    other = sweep.case_scenario(
        sweep.SweepSpec(base, {}, seed=7), {"mass_error": 0.1, "mass_seed": 3.0}
    )
    assert other.scenario.fault[0].seed == 3
    noisy = sweep.case_scenario(sweep.SweepSpec(base, {}), {"noise": 4.0})
    assert noisy.scenario.robot.sensors.noise_scale == 4.0 and not noisy.scenario.fault


def test_sweep_runs_writes_and_summarises(base, tmp_path):
    """A push of 20 N for 0.2 s is recovered by position control, 600 N is not."""
    s = spec(base, push=[0.0, 20.0, 600.0])
    result = sweep.run_sweep(s, jobs=1, controller_factory=HoldFactory())
    status = [r["status"] for r in result.cases]
    assert status[:2] == ["ok", "ok"] and status[2] == "fell"
    assert result.summary["largest_recovered_push_N"] == 20.0
    assert result.summary["smallest_failed_push_N"] == 600.0
    assert result.summary["largest_push_with_status_ok_N"] == 20.0
    out = tmp_path / "out"
    sweep.write_outputs(out, s, result)
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["summary"]["largest_recovered_push_N"] == 20.0
    assert [c["params"]["push"] for c in doc["cases"]] == [0.0, 20.0, 600.0]
    md = (out / "sweep.md").read_text()
    assert "| 600 | fell | no | no |" in md and "largest_recovered_push_N: 20" in md
    assert "| t=0.304 s: fault[0] push 600 N" in md  # the 600 N row's first event
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "sweepme.toml"]


def test_parallel_workers_give_the_same_table(base):
    # spawned workers unpickle HoldFactory from tests/doubles.py (they inherit sys.path)
    s = spec(base, push=[0.0, 30.0], floor_friction=[0.5])
    one = sweep.run_sweep(s, jobs=1, controller_factory=HoldFactory())
    two = sweep.run_sweep(s, jobs=2, controller_factory=HoldFactory())
    assert runs(one) == runs(two)
    assert one.summary["largest_recovered_push_N_by"] == {"floor_friction=0.5": 30.0}
    assert one.cases[1]["max_foot_slip_m"] > 0 and np.isfinite(one.cases[1]["max_foot_slip_m"])


def test_lowest_friction_holding_60N_from_the_rows():
    def row(mu, holds, target=60.0):
        return {
            "params": {"floor_friction": mu},
            "survived": holds,
            "balanced": holds,
            "holds": holds,
            "target_force_N": target,
        }

    rows = [row(0.1, False), row(0.2, True), row(0.5, True), row(0.05, True, target=40.0)]
    assert sweep.summarise(rows)["lowest_friction_holding_60N"] == {"floor_friction": 0.2}


def test_feet_sliding_away_is_not_balanced_even_when_the_run_is_ok(base):
    s = spec(base, floor_friction=[0.05, 1.0], push=[40.0], push_duration=[0.4])
    result = sweep.run_sweep(s, jobs=1, controller_factory=HoldFactory())
    slippery, dry = result.cases
    assert slippery["status"] == "ok" and slippery["max_foot_slip_m"] > sweep.MAX_SLIP
    assert not slippery["balanced"] and not slippery["survived"]
    assert dry["balanced"] and dry["max_foot_slip_m"] < 1e-3


class BreaksInWorkers:
    """Pickles in the parent; unpickling it in a worker raises (int("x"))."""

    def __reduce__(self):
        return (int, ("not a factory",))


def test_a_worker_that_cannot_start_its_case_fails_the_sweep_instead_of_hanging(base):
    s = spec(base, push=[0.0, 10.0])
    with pytest.raises(BrokenProcessPool):
        sweep.run_sweep(s, jobs=2, controller_factory=BreaksInWorkers())


def test_a_dotted_key_axis_and_set_override_the_scenario(base):
    s = sweep.SweepSpec(
        base,
        {"scene.wall_friction": [0.3, 0.6], "force.target": [0.0]},
        overrides={"scene.floor_friction": 0.7},
    )
    loaded = [sweep.case_scenario(s, c) for c in sweep.cases_of(s)]
    assert [sc.scenario.scene.wall_friction for sc in loaded] == [0.3, 0.6]
    assert all(sc.scenario.scene.floor_friction == 0.7 for sc in loaded)
    keys = {sweep.case_key(sc, None) for sc in loaded}
    assert len(keys) == 2


def test_a_bad_dotted_key_is_refused_naming_it(base):
    s = sweep.SweepSpec(base, {"scene.wall_fricton": [0.3]})
    with pytest.raises(InputError, match="wall_fricton"):
        sweep.case_scenario(s, sweep.cases_of(s)[0])


def test_rows_stream_to_disk_and_a_restarted_sweep_skips_the_done_cases(base, tmp_path):
    stream = tmp_path / "cases.jsonl"
    first = sweep.run_sweep(
        spec(base, push=[0.0, 20.0]), jobs=1, controller_factory=HoldFactory(), stream=stream
    )
    lines = stream.read_text().splitlines()
    assert len(lines) == 2 and first.throughput["runs"] == 2
    with stream.open("a") as f:
        f.write('{"key": "torn')  # a sweep stopped while writing a row
    again = sweep.run_sweep(
        spec(base, push=[0.0, 20.0, 600.0]), jobs=1, controller_factory=HoldFactory(), stream=stream
    )
    assert again.throughput["runs"] == 1  # only the new case ran
    assert again.cases[:2] == first.cases  # the done ones read back, wall time included
    assert [r["status"] for r in again.cases] == ["ok", "ok", "fell"]
    assert len(sweep.read_stream(stream)) == 3


def test_throughput_figures():
    rows = [{"wall_s": 3.0}, {"wall_s": 3.0}, {"wall_s": 3.0}, {"wall_s": 3.0}]
    t = sweep.throughput(rows, wall_s=8.0, jobs=2, backend="local")
    assert t["runs_per_min"] == pytest.approx(30.0) and t["worker_busy"] == pytest.approx(0.75)


def test_a_row_keeps_the_events_that_explain_its_status_not_the_transitions():
    events = [
        "t=1.504 s: reach -> approach (pre-contact pose reached)",
        "t=2.619 s: approach -> push (contact detected, 3.3 N)",
        "t=4.329 s: contact lost (0.3 N)",
        "t=5.014 s: hand force target 101.4 N infeasible (centroidal QP ...): falling back",
        "t=9.504 s: fault[0] sensor-bias: imu offset by gyro [0.05, 0.0, 0.0] until the end",
        "t=15.004 s: push -> release (force profile back to 0)",
    ]
    assert sweep.status_events(events) == [events[2], events[3], events[4]]
    many = [f"t={k}.000 s: contact lost (0.{k} N)" for k in range(9)]
    assert sweep.status_events(many) == many[: sweep.MAX_EVENTS]
