"""The local backend: jobs over spawned processes on this machine.

By default every job runs alone in a fresh spawned worker process
(``max_tasks_per_child=1``), so that nothing a job leaves in its process can
reach another. With ``reuse=True`` the workers stay alive across jobs: a
worker imports the package and compiles its kernels once. Either way every
worker has one BLAS/OpenMP thread. A worker that dies (or cannot unpickle its
job) raises ``concurrent.futures.process.BrokenProcessPool`` instead of
hanging the batch.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from typing import TypeVar

T = TypeVar("T")
R = TypeVar("R")

#: Environment of the workers: one BLAS/OpenMP thread each (the workers are
#: the parallelism; a BLAS pool per worker would oversubscribe the cores).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def check_order(n: int, first: Sequence[int] | None) -> list[int]:
    """Return the order to start ``n`` jobs in: ``first``, checked, or 0..n-1.

    Raises:
        ValueError: ``first`` does not list every index once.
    """
    order = list(range(n)) if first is None else list(first)
    if sorted(order) != list(range(n)):
        raise ValueError("'first' must list every index of 'items' once")
    return order


def run_local(
    job: Callable[[T], R],
    items: Sequence[T],
    workers: int,
    *,
    order: Sequence[int],
    on_done: Callable[[int, R], None] | None,
    reuse: bool,
) -> list[R]:
    """Run the jobs over ``workers`` spawned processes; see :func:`balance_sim.batch.run_batch`."""
    results: dict[int, R] = {}
    context = multiprocessing.get_context("spawn")
    with (
        worker_environment(),
        ProcessPoolExecutor(
            max_workers=min(workers, len(items)),
            mp_context=context,
            max_tasks_per_child=None if reuse else 1,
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
def worker_environment() -> Iterator[None]:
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
