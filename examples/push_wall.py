"""The push-wall experiment in closed loop, from Python instead of the CLI.

Runs scenarios/push_wall.toml with both controllers at a lower peak force and
a shorter hold, without writing anything, and prints the figures that the
paper's comparison rests on: the force held, the CoM shift against statics,
and where the fixed-CoM baseline gives up.

Run: .venv/bin/python examples/push_wall.py
"""

from balance_sim.runner import run_scenario
from balance_sim.scenario import find_scenario, load_scenario

for kind in ("centroidal-qp", "fixed-com"):
    loaded = load_scenario(
        find_scenario("push_wall"),
        {"controller.kind": kind, "force.target": 50.0, "force.hold": 2.0},
    )
    result = run_scenario(loaded, log=False, progress=False)
    m = result.metrics
    print(
        f"{kind:14s} status {result.status:18s} held {m['hold_force_mean_N']:5.1f} N "
        f"(max sustained {m['max_sustained_force_N']:5.1f} N, statics limit of a fixed CoM "
        f"{m['predicted_baseline_limit_N']:4.1f} N); CoM shift {m['com_shift_at_target_m']:+.3f} m "
        f"vs h F / (m g) = {m['predicted_com_shift_m']:.3f} m"
    )
