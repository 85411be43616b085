"""The batch runner of regress and sweep: jobs over worker processes, results in order.

Two backends run the same jobs and give the same results:

- ``local`` (:mod:`~balance_sim.batch.local`): a pool of spawned processes on
  this machine, either a fresh process per job (regress) or workers that stay
  alive across jobs (sweep);
- ``ray`` (:mod:`~balance_sim.batch.ray_actors`): one Ray actor per worker on
  the cluster that ``ray.init()`` finds (RAY_ADDRESS when set, otherwise a
  local one); needs the ``ray`` extra.

Every worker runs with one BLAS/OpenMP thread (:data:`WORKER_ENV`): the
workers are the parallelism. The job function and its arguments must be
picklable (module-level).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeVar

from balance_sim.batch.local import WORKER_ENV, check_order, run_local
from balance_sim.exceptions import InputError

T = TypeVar("T")
R = TypeVar("R")

#: The backends of :func:`run_batch`.
BACKENDS = ("local", "ray")


def run_batch(
    job: Callable[[T], R],
    items: Sequence[T],
    workers: int,
    *,
    first: Sequence[int] | None = None,
    on_done: Callable[[int, R], None] | None = None,
    backend: str = "local",
    reuse_workers: bool = False,
) -> list[R]:
    """Run ``job(item)`` for every item over ``workers`` processes.

    Args:
        job: A module-level function.
        items: Its arguments, one job each.
        workers: Processes at most (at least 1).
        first: The order in which to start the jobs (indices into ``items``),
            e.g. the longest first; default: their order.
        on_done: Called in this process with (index, result) as each job ends.
        backend: One of :data:`BACKENDS`.
        reuse_workers: Local backend: keep each worker alive across jobs
            (imports and compiled kernels once per worker) instead of a fresh
            process per job. Ray's actors always stay alive.

    Returns:
        The results, in the order of ``items``.

    Raises:
        InputError: ``workers`` < 1, an unknown backend, or Ray not installed.
        BrokenProcessPool: A local worker died.
        Exception: The first job's exception, re-raised here.
    """
    if workers < 1:
        raise InputError(f"must be at least 1, got {workers}", field="--jobs")
    if backend not in BACKENDS:
        raise InputError(
            f"unknown backend '{backend}'; allowed: {', '.join(BACKENDS)}", field="--backend"
        )
    if not items:
        return []
    order = check_order(len(items), first)
    if backend == "ray":
        from balance_sim.batch.ray_actors import run_ray

        return run_ray(job, items, workers, order=order, on_done=on_done)
    return run_local(job, items, workers, order=order, on_done=on_done, reuse=reuse_workers)


__all__ = ["BACKENDS", "WORKER_ENV", "run_batch"]
