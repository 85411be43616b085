"""The batch runner of regress and sweep: one job per spawned process, results in order.

Every job runs alone in a fresh spawned worker process (``max_tasks_per_child=1``)
with one BLAS/OpenMP thread, so its result depends only on the job: never on
the number of workers, on the order the jobs finish in, or on a job that ran
before it. A worker that dies (or cannot unpickle its job) raises
``concurrent.futures.process.BrokenProcessPool`` instead of hanging the batch.
The job function and its arguments must be picklable (module-level).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from typing import TypeVar

from balance_sim.exceptions import InputError

T = TypeVar("T")
R = TypeVar("R")

#: Environment of the workers: one BLAS/OpenMP thread each (the workers are
#: the parallelism; a BLAS pool per worker would oversubscribe the cores).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_batch(
    job: Callable[[T], R],
    items: Sequence[T],
    workers: int,
    *,
    first: Sequence[int] | None = None,
    on_done: Callable[[int, R], None] | None = None,
) -> list[R]:
    """Run ``job(item)`` for every item over ``workers`` spawned processes.

    Args:
        job: A module-level function.
        items: Its arguments, one job each.
        workers: Processes at most (at least 1).
        first: The order in which to start the jobs (indices into ``items``),
            e.g. the longest first; default: their order.
        on_done: Called in this process with (index, result) as each job ends.

    Returns:
        The results, in the order of ``items``.

    Raises:
        InputError: ``workers`` < 1.
        BrokenProcessPool: A worker died.
        Exception: The first job's exception, re-raised here.
    """
    if workers < 1:
        raise InputError(f"must be at least 1, got {workers}", field="--jobs")
    if not items:
        return []
    order = list(range(len(items))) if first is None else list(first)
    if sorted(order) != list(range(len(items))):
        raise ValueError("'first' must list every index of 'items' once")
    results: dict[int, R] = {}
    context = multiprocessing.get_context("spawn")
    with (
        _worker_environment(),
        ProcessPoolExecutor(
            max_workers=min(workers, len(items)), mp_context=context, max_tasks_per_child=1
        ) as pool,
    ):
        futures: dict[Future[R], int] = {pool.submit(job, items[i]): i for i in order}
        try:
            for future in as_completed(futures):
                i = futures[future]
                results[i] = future.result()
                if on_done is not None:
                    on_done(i, results[i])
        except BaseException:
            for future in futures:  # the jobs not started yet never start
                future.cancel()
            raise
    return [results[i] for i in range(len(items))]


@contextmanager
def _worker_environment() -> Iterator[None]:
    """Set :data:`WORKER_ENV` in this process while workers are spawned (they inherit it)."""
    saved = {k: os.environ.get(k) for k in WORKER_ENV}
    os.environ.update(WORKER_ENV)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
