"""Benchmark of the exact CoM support area against pypoman's Bretl projection.

Three stances from scenarios/stances/: ``push_wall`` and ``wipe`` (two feet
and a hand) and ``feet`` (the same two feet alone). For each, the median
wall-clock time of :func:`support_area` with ``method="exact"``, from the
contacts to the vertices, and the median time, also from the contacts, of
building pypoman's input and running its Bretl and Lall projection
(``pypoman.projection.project_polytope(..., method="bretl")``) on the same
static-equilibrium polytope, written as a user of pypoman would: the CoM and
one world wrench per contact as variables, the Newton-Euler and mode
equalities, the closed-form cone rows. pypoman solves one LP per direction
with GLPK (through cvxopt).

For ``feet`` the exact CSA has a closed form (the hull of the soles, see
:mod:`balance_sim.balance.support_area`); the time of the general projection
on that stance is reported too (``exact_general_us``).

pypoman is GPL: it is imported here only, inside :func:`bench_csa`, and is
an optional dependency (the ``bench`` extra; pycddlib needs
``apt-get install libcdd-dev libgmp-dev`` to build).

Figures: ``csa`` per stance, ``csa_us_median`` and ``pypoman_us_median``
(the medians over the stances' medians) and ``csa_speedup_vs_pypoman``, the
smallest per-stance ratio pypoman / ours (None when pypoman is missing). The
ratio comes from calls timed in alternation (``exact_us_interleaved`` against
``pypoman_us``), so that both see the same load on a shared machine.
"""

from __future__ import annotations

import random
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_sim.balance import polygon
from balance_sim.balance.contact import Contact, ContactMode, skew
from balance_sim.balance.stance import load_stance
from balance_sim.balance.support_area import support_area
from balance_sim.balance.wrench_cone import contact_inequalities_world
from balance_sim.scenario import SCENARIO_DIR

#: Calls per stance: ours is fast, pypoman takes milliseconds per call.
EXACT_REPEATS = 300
PYPOMAN_REPEATS = 21


def _median_us(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def _interleaved(
    ours: Callable[[], object], peer: Callable[[], object], rounds: int, batch: int = 15
) -> tuple[float, float]:
    """Median us of ``ours`` and ``peer``, timed in alternation (batch calls of ours per peer)."""
    t_ours, t_peer = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        peer()
        t_peer.append(time.perf_counter() - t0)
        for _ in range(batch):
            t0 = time.perf_counter()
            ours()
            t_ours.append(time.perf_counter() - t0)
    return statistics.median(t_ours) * 1e6, statistics.median(t_peer) * 1e6


def _exact_call(
    contacts: Sequence[Contact], mass: float, gravity: float, closed_form: bool
) -> Callable[[], object]:
    def call() -> object:
        return support_area(contacts, mass, gravity, method="exact", closed_form=closed_form)

    return call


def _hrep_call(contacts: Sequence[Contact], mass: float, gravity: float) -> Callable[[], object]:
    def call() -> object:
        return equilibrium_hrep(contacts, mass, gravity)

    return call


def equilibrium_hrep(
    contacts: Sequence[Contact], mass: float, gravity: float
) -> tuple[tuple[NDArray, NDArray], tuple[NDArray, NDArray], tuple[NDArray, NDArray]]:
    """Return pypoman's ((E, f), (A, b), (C, d)) for the CoM region of a stance.

    Variables x = [c_x, c_y, W_1 .. W_n] (world wrench about each contact
    point); the projection is y = E x + f = (c_x, c_y).
    """
    mg = mass * gravity
    n = 2 + 6 * len(contacts)
    ne = np.zeros((6, n))
    ne[3, 1] = -mg
    ne[4, 0] = mg
    eqs, eq_rhs, ineqs, ineq_rhs = [ne], [np.array([0, 0, mg, 0, 0, 0.0])], [], []
    for i, c in enumerate(contacts):
        j = 2 + 6 * i
        ne[:3, j : j + 3] = np.eye(3)
        ne[3:, j : j + 3] = skew(c.position)
        ne[3:, j + 3 : j + 6] = np.eye(3)
        T = c.world_to_local()
        G, h = contact_inequalities_world(c)
        if c.mode is ContactMode.SLIDING:
            force = c.sliding_force()
            s = c.sliding_direction_local
            assert force is not None and s is not None
            row = np.zeros((4, n))
            row[:3, j : j + 3] = np.eye(3)
            row[3, j : j + 6] = T[5] - c.friction * (s[0] * T[3] + s[1] * T[4])
            eqs.append(row)
            eq_rhs.append(np.concatenate([force, [0.0]]))
        elif c.mode is ContactMode.PRESCRIBED:
            row = np.zeros((1, n))
            row[0, j : j + 6] = T[2]
            eqs.append(row)
            eq_rhs.append(np.array([float(c.normal_force or 0.0)]))
        row = np.zeros((len(G), n))
        row[:, j : j + 6] = G
        ineqs.append(row)
        ineq_rhs.append(h)
    E = np.zeros((2, n))
    E[0, 0] = E[1, 1] = 1.0
    return (
        (E, np.zeros(2)),
        (np.vstack(ineqs), np.concatenate(ineq_rhs)),
        (np.vstack(eqs), np.concatenate(eq_rhs)),
    )


def _stances() -> dict[str, tuple[list[Contact], float, float]]:
    stance_dir = SCENARIO_DIR / "stances"
    push = load_stance(stance_dir / "push_wall.toml")
    wipe = load_stance(stance_dir / "wipe.toml")
    feet = [c for c in push.contacts if c.mode is ContactMode.FIXED]
    return {
        "push_wall": (list(push.contacts), push.mass, push.gravity),
        "wipe": (list(wipe.contacts), wipe.mass, wipe.gravity),
        "feet": (feet, push.mass, push.gravity),
    }


def bench_csa() -> dict[str, Any]:
    """Run the CSA benchmark; return its figures (see the module docstring)."""
    try:
        from pypoman.projection import project_polytope
    except ImportError:
        project_polytope = None
    out: dict[str, Any] = {}
    for name, (contacts, mass, gravity) in _stances().items():
        area = support_area(contacts, mass, gravity, method="exact")
        entry: dict[str, Any] = {
            "vertices": len(area.vertices),
            "area_m2": area.area,
            "exact_us": _median_us(_exact_call(contacts, mass, gravity, True), EXACT_REPEATS),
        }
        if "closed form" in " ".join(area.notes):
            entry["exact_general_us"] = _median_us(
                _exact_call(contacts, mass, gravity, False), EXACT_REPEATS
            )
        if project_polytope is not None:
            seeds = iter(range(10**6))

            def peer(contacts=contacts, mass=mass, gravity=gravity, seeds=seeds) -> list[NDArray]:
                # from the contacts to the vertices, as for ours
                proj, ineq, eq = equilibrium_hrep(contacts, mass, gravity)
                random.seed(next(seeds))  # pypoman's Bretl starts at a random angle
                return project_polytope(proj, ineq, eq, method="bretl")  # type: ignore[no-any-return]

            verts = np.array(peer())
            # interleaved with ours, so that both see the same load on a shared machine
            ours_t, peer_t = _interleaved(
                _exact_call(contacts, mass, gravity, True), peer, PYPOMAN_REPEATS
            )
            entry["exact_us_interleaved"] = ours_t
            entry["pypoman_us"] = peer_t
            entry["pypoman_build_us"] = _median_us(
                _hrep_call(contacts, mass, gravity), EXACT_REPEATS
            )
            entry["pypoman_vertices"] = len(verts)
            # pypoman merges vertices closer than 1 cm, so some difference is expected
            entry["pypoman_hausdorff_mm"] = 1e3 * polygon.hausdorff(
                area.vertices, polygon.convex_hull(verts)
            )
            entry["speedup"] = peer_t / ours_t
        out[name] = entry
    ours = statistics.median(e["exact_us"] for e in out.values())
    figures: dict[str, Any] = {"csa": out, "csa_us_median": ours}
    if project_polytope is None:
        figures.update(
            pypoman_us_median=None,
            csa_speedup_vs_pypoman=None,
            pypoman="not installed: pip install -e '.[bench]' (after apt-get install "
            "libcdd-dev libgmp-dev)",
        )
    else:
        figures["pypoman_us_median"] = statistics.median(e["pypoman_us"] for e in out.values())
        figures["csa_speedup_vs_pypoman"] = min(e["speedup"] for e in out.values())
    return figures
