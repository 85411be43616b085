"""The Ray backend on a local Ray: the same rows as the local pool."""

import pytest

from balance_sim import sweep
from balance_sim.scenario import find_scenario

pytest.importorskip("ray")


@pytest.mark.slow
def test_ray_and_the_local_pool_give_the_same_rows():
    # one local worker runs both cases in turn; on Ray each has its own actor
    s = sweep.SweepSpec(find_scenario("push_wall"), {"floor_friction": [0.5, 1.0]}, duration=1.0)
    local = sweep.run_sweep(s, jobs=1, backend="local")
    ray = sweep.run_sweep(s, jobs=2, backend="ray")
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in local.cases]
    assert strip == [{k: v for k, v in r.items() if k != "wall_s"} for r in ray.cases]
    assert len({r["state_sha256"] for r in ray.cases}) == 2  # two different runs
    assert ray.throughput["backend"] == "ray" and ray.throughput["workers"] == 2
