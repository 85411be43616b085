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

Fresh, same and moved stances. A control loop builds new Contact objects
every tick, so the headline figures are timed on fresh stances: every call
gets newly constructed contacts (``exact_us``), and pypoman is timed on the
same fresh stances. ``exact_same_us`` is the median over repeated calls on
one list of Contact objects, for comparison (what a cache of per-object
results would gain; the projection caches only the contacts' per-shape
local generators, which a fresh contact of the same size reuses). The
``*_moved`` entries time the same stances with every contact moved by up to
FRESH_SHIFT in x and y, different at each call: the stance files are
symmetric, and a generic stance (as the controller sees) has more vertices
(about 20 instead of 14 for push_wall) and takes more pivots.

Figures: ``csa`` per stance, ``csa_us_median`` and ``pypoman_us_median``
(the medians over the stances' medians) and ``csa_speedup_vs_pypoman``, the
smallest per-stance ratio pypoman / ours on fresh stances (None when
pypoman is missing). The ratio comes from calls timed in alternation
(``exact_us_interleaved`` against ``pypoman_us``), so that both see the same
load on a shared machine.
"""

from __future__ import annotations

import itertools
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


#: Largest shift of a fresh stance's contacts in x and y, m.
FRESH_SHIFT = 1e-3


def fresh_stances(
    contacts: Sequence[Contact], count: int, seed: int, shift: float
) -> Callable[[], list[Contact]]:
    """Return a function giving, at each call, the next of ``count`` newly built stances.

    Each stance is new Contact objects, each moved by up to ``shift`` (m) in
    x and y (a stance of flat feet stays one of flat feet on one floor). The
    stances are built before timing; they cycle after ``count`` calls.
    """
    rng = np.random.default_rng(seed)
    pool = [
        [
            c.with_changes(position=c.position + np.append(rng.uniform(-shift, shift, 2), 0.0))
            for c in contacts
        ]
        for _ in range(count)
    ]
    it = itertools.cycle(pool)
    return lambda: next(it)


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
    stance: Callable[[], Sequence[Contact]], mass: float, gravity: float, closed_form: bool
) -> Callable[[], object]:
    def call() -> object:
        contacts = stance()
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


def stances() -> dict[str, tuple[list[Contact], float, float]]:
    """Return the benchmark's stances by name: (contacts, mass, gravity)."""
    stance_dir = SCENARIO_DIR / "stances"
    push = load_stance(stance_dir / "push_wall.toml")
    wipe = load_stance(stance_dir / "wipe.toml")
    feet = [c for c in push.contacts if c.mode is ContactMode.FIXED]
    return {
        "push_wall": (list(push.contacts), push.mass, push.gravity),
        "wipe": (list(wipe.contacts), wipe.mass, wipe.gravity),
        "feet": (feet, push.mass, push.gravity),
    }


def _entry(
    contacts: Sequence[Contact],
    mass: float,
    gravity: float,
    shift: float,
    seed: int,
    project_polytope: Callable[..., list[NDArray]] | None,
) -> dict[str, Any]:
    """Return one stance's figures; ``shift`` > 0 times moved copies of the stance."""
    fresh = fresh_stances(contacts, EXACT_REPEATS + 16 * PYPOMAN_REPEATS, seed, shift)
    first = fresh()  # the stance the vertex counts and the comparison are taken on
    area = support_area(first, mass, gravity, method="exact")
    same = lambda: first  # noqa: E731
    entry: dict[str, Any] = {
        "vertices": len(area.vertices),
        "area_m2": area.area,
        "exact_us": _median_us(_exact_call(fresh, mass, gravity, True), EXACT_REPEATS),
        "exact_same_us": _median_us(_exact_call(same, mass, gravity, True), EXACT_REPEATS),
    }
    if "closed form" in " ".join(area.notes):
        entry["exact_general_us"] = _median_us(
            _exact_call(fresh, mass, gravity, False), EXACT_REPEATS
        )
    if project_polytope is None:
        return entry
    seeds = iter(range(10**6))

    def peer() -> list[NDArray]:
        # from the contacts to the vertices, as for ours
        proj, ineq, eq = equilibrium_hrep(fresh(), mass, gravity)
        random.seed(next(seeds))  # pypoman's Bretl starts at a random angle
        return project_polytope(proj, ineq, eq, method="bretl")

    verts = np.array(project_polytope(*equilibrium_hrep(first, mass, gravity), method="bretl"))
    # interleaved with ours, so that both see the same load on a shared machine
    ours_t, peer_t = _interleaved(_exact_call(fresh, mass, gravity, True), peer, PYPOMAN_REPEATS)
    entry["exact_us_interleaved"] = ours_t
    entry["pypoman_us"] = peer_t
    entry["pypoman_build_us"] = _median_us(_hrep_call(first, mass, gravity), EXACT_REPEATS)
    entry["pypoman_vertices"] = len(verts)
    # pypoman merges vertices closer than 1 cm, so some difference is expected
    entry["pypoman_hausdorff_mm"] = 1e3 * polygon.hausdorff(
        area.vertices, polygon.convex_hull(verts)
    )
    entry["speedup"] = peer_t / ours_t
    return entry


def bench_csa() -> dict[str, Any]:
    """Run the CSA benchmark; return its figures (see the module docstring)."""
    try:
        from pypoman.projection import project_polytope
    except ImportError:
        project_polytope = None
    out: dict[str, Any] = {}
    for index, (name, (contacts, mass, gravity)) in enumerate(stances().items()):
        out[name] = _entry(contacts, mass, gravity, 0.0, index, project_polytope)
        out[f"{name}_moved"] = _entry(
            contacts, mass, gravity, FRESH_SHIFT, 100 + index, project_polytope
        )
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
