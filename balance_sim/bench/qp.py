"""Benchmark of the centroidal QP: our build+solve per tick against other solvers.

Two stances from scenarios/stances/ run as a control loop would (200 Hz),
with the stance changing slightly every tick:

- ``push_wall``: the palm's normal force follows a ramp with a ripple
  (60 N +- 3 N) and the palm's contact point jitters by 0.2 mm along the wall
  normal (the admittance moving the hand), so the QP's matrices change every
  tick;
- ``wipe``: the palm slides on a circle of radius 0.1 m on the wall at
  0.3 m/s, so its position and sliding direction change every tick (the
  sliding rows are rebuilt every tick);
- ``push_wall_force_only``: the push-wall loop with the palm held still, so
  that only the normal force changes (the vectors of the QP, not its
  matrices).

The feet are the same Contact objects every tick (they do not move); the
palm is a new one. Every tick's problem is built from scratch.

For each stance the median time of ``CentroidalQP.solve_contacts`` (build and
solve, one object kept alive: the call a controller makes, from the
contacts to the certified solution point; the result's CoM and wrench
objects are read off that point when first asked for, as the alternatives'
figures stop at their solution vector) is compared with the solve time alone
of daqp, quadprog and osqp through qpsolvers, on the very problem our build
produced at the same tick (its one-sided rows formed outside the timed
call), timed in alternation with ours on the same ticks.
``ratio_vs_best_alternative`` = our build+solve / the fastest alternative's
solve; ``qp_ratio_vs_best_alternative`` is the largest of the push-wall and
wipe ratios (the worst case). ``ours_paths`` gives the fraction of ticks
that each path of :class:`CentroidalQP` answered (``active-set``: the
previous tick's active set, certified; ``proxsuite``: the solver of record),
and ``proxsuite_only_*`` the same loop with the active-set path off (every
tick through proxsuite, polished), in the same run.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from balance_sim.balance.centroidal import CentroidalProblem, CentroidalQP
from balance_sim.balance.contact import Contact
from balance_sim.balance.stance import Stance, load_stance
from balance_sim.balance.support_area import desired_com
from balance_sim.scenario import SCENARIO_DIR

#: Other solvers, through qpsolvers (a dev dependency).
ALTERNATIVES = ("daqp", "quadprog", "osqp")
#: Control period of the loop the benchmark imitates, s (HRP-4: 200 Hz).
DT = 0.005


def _push_wall_ticks(stance: Stance, n: int, seed: int, move: bool) -> list[list[Contact]]:
    rng = np.random.default_rng(seed)
    hand = next(c for c in stance.contacts if c.name == "right_hand")
    others = [c for c in stance.contacts if c.name != "right_hand"]
    ticks = []
    for i in range(n):
        t = i * DT
        force = float(hand.normal_force or 0.0) * min(1.0, 0.5 + t / 2.0)
        force += 3.0 * math.sin(2 * math.pi * t) + rng.normal(0.0, 0.1)
        changes: dict[str, object] = {"normal_force": max(0.0, force)}
        if move:
            changes["position"] = hand.position + hand.normal * rng.normal(0.0, 2e-4)
        ticks.append([*others, hand.with_changes(**changes)])
    return ticks


def _wipe_ticks(stance: Stance, n: int, seed: int) -> list[list[Contact]]:
    rng = np.random.default_rng(seed)
    hand = next(c for c in stance.contacts if c.name == "right_hand")
    others = [c for c in stance.contacts if c.name != "right_hand"]
    u, v = hand.rotation[:, 0], hand.rotation[:, 1]  # in the wall's plane
    radius, speed = 0.1, 0.3
    ticks = []
    for i in range(n):
        phase = speed * i * DT / radius
        centre = hand.position
        position = centre + radius * (math.cos(phase) * u + math.sin(phase) * v)
        direction = -math.sin(phase) * u + math.cos(phase) * v
        force = float(hand.normal_force or 0.0) + rng.normal(0.0, 0.1)
        ticks.append(
            [
                *others,
                hand.with_changes(
                    position=position, sliding_direction=direction, normal_force=force
                ),
            ]
        )
    return ticks


def _median_us(samples: Sequence[float]) -> float:
    return float(np.median(np.asarray(samples)) * 1e6)


def _solve_alternative(solver: str, problem: CentroidalProblem) -> tuple[float, np.ndarray | None]:
    """Return (solve time, s; x) of one qpsolvers backend on a problem (G, h formed untimed)."""
    import qpsolvers

    G, h = problem.one_sided()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        x = qpsolvers.solve_qp(problem.P, problem.q, G, h, problem.A, problem.b, solver=solver)
        return time.perf_counter() - t0, x


def bench_stance(
    name: str,
    ticks: Sequence[Sequence[Contact]],
    stance: Stance,
    com_des: np.ndarray,
    alternatives_every: int = 4,
    solvers: Sequence[str] = ALTERNATIVES,
) -> dict[str, Any]:
    """Run the loop on ``ticks``; time the alternatives on every k-th tick, in alternation.

    Each tick runs our QP, then (every ``alternatives_every`` ticks) each
    alternative on the problem our QP built, then the proxsuite-only QP:
    every figure sees the same load on a shared machine. osqp runs on a
    quarter of those ticks (it takes milliseconds).
    """
    qp = CentroidalQP(stance.mass, gravity=stance.gravity, com_height=stance.com_height)
    # the same loop with every tick through proxsuite (the active-set path off)
    ref_qp = CentroidalQP(
        stance.mass, gravity=stance.gravity, com_height=stance.com_height, active_set=False
    )
    for warm in (qp, ref_qp):  # the first (cold) solve is not a tick of the loop
        warm.solve_contacts(ticks[0], com_des)
    totals, builds, solves, iterations = [], [], [], []
    ref_totals, ref_builds, ref_solves = [], [], []
    alt_times: dict[str, list[float]] = {s: [] for s in solvers}
    agreement = dict.fromkeys(solvers, 0.0)
    paths: dict[str, int] = {}
    failures, variables, rows = 0, 0, 0
    for i, contacts in enumerate(ticks):
        t0 = time.perf_counter()
        result = qp.solve_contacts(contacts, com_des)
        totals.append(time.perf_counter() - t0)
        builds.append(result.build_time_us * 1e-6)
        solves.append(result.solve_time_us * 1e-6)
        iterations.append(result.iterations)
        paths[result.solver] = paths.get(result.solver, 0) + 1
        if not result.ok:
            failures += 1
        elif i % alternatives_every == 0:
            assert result.problem is not None and result.solution is not None
            variables, rows = result.problem.n, result.problem.C.shape[0]
            for solver in solvers:
                if solver == "osqp" and i % (4 * alternatives_every):
                    continue
                dt, x = _solve_alternative(solver, result.problem)
                alt_times[solver].append(dt)
                diff = math.inf if x is None else float(np.max(np.abs(x - result.solution.x)))
                agreement[solver] = max(agreement[solver], diff)
        t0 = time.perf_counter()
        ref = ref_qp.solve_contacts(contacts, com_des)
        ref_totals.append(time.perf_counter() - t0)
        ref_builds.append(ref.build_time_us * 1e-6)
        ref_solves.append(ref.solve_time_us * 1e-6)
    ours = _median_us(totals)
    alt = {s: _median_us(t) for s, t in alt_times.items() if t}
    best = min(alt, key=lambda s: alt[s]) if alt else None
    return {
        "stance": name,
        "ticks": len(ticks),
        "failures": failures,
        "variables": variables,
        "inequality_rows": rows,
        "ours_build_solve_us": ours,
        "ours_build_us": _median_us(builds),
        "ours_solve_us": _median_us(solves),
        "ours_iterations_median": float(np.median(iterations)),
        "ours_paths": {k: v / len(ticks) for k, v in sorted(paths.items())},
        "proxsuite_only_build_solve_us": _median_us(ref_totals),
        "proxsuite_only_build_us": _median_us(ref_builds),
        "proxsuite_only_solve_us": _median_us(ref_solves),
        "alternatives_solve_us": alt,
        "alternatives_max_abs_diff": agreement,
        "best_alternative": best,
        "ratio_vs_best_alternative": ours / alt[best] if best else math.nan,
    }


def bench_qp(n_ticks: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Run the centroidal-QP benchmark; return its figures (see the module docstring)."""
    stance_dir = SCENARIO_DIR / "stances"
    push = load_stance(stance_dir / "push_wall.toml")
    wipe = load_stance(stance_dir / "wipe.toml")
    cases: list[tuple[str, Stance, Callable[[], list[list[Contact]]]]] = [
        ("push_wall", push, lambda: _push_wall_ticks(push, n_ticks, seed, move=True)),
        ("wipe", wipe, lambda: _wipe_ticks(wipe, n_ticks, seed)),
        (
            "push_wall_force_only",
            push,
            lambda: _push_wall_ticks(push, n_ticks, seed, move=False),
        ),
    ]
    out: dict[str, Any] = {}
    for name, stance, make in cases:
        target = desired_com(stance.contacts, stance.mass, stance.gravity)
        assert target is not None, f"stance {name} has no static equilibrium"
        out[name] = bench_stance(name, make(), stance, target)
    ratios = [out[k]["ratio_vs_best_alternative"] for k in ("push_wall", "wipe")]
    return {"qp": out, "qp_ratio_vs_best_alternative": max(ratios)}
