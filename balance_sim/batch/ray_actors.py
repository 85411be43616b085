"""The Ray backend: jobs over Ray actors that stay alive across jobs.

``ray.init()`` joins the cluster named by RAY_ADDRESS when it is set, and
otherwise starts a local one with ``workers`` CPUs. One actor per worker (one
CPU each, :data:`~balance_sim.batch.local.WORKER_ENV` in its environment)
runs its jobs one after the other, so a worker imports the package and
compiles its kernels once; the jobs go to whichever actor is free. On a
remote cluster every node needs balance-sim installed (the same version).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from balance_sim.batch.local import WORKER_ENV
from balance_sim.exceptions import InputError

T = TypeVar("T")
R = TypeVar("R")


class _Worker:
    """A Ray actor's body: runs jobs in its own process."""

    def run(self, job: Callable[[Any], Any], index: int, item: Any) -> tuple[int, Any]:
        return index, job(item)


def start_ray(workers: int) -> Any:
    """Return the ``ray`` module, connected (RAY_ADDRESS, or a local cluster of ``workers`` CPUs).

    Raises:
        InputError: Ray is not installed.
    """
    try:
        import ray
    except ImportError:
        raise InputError(
            "needs Ray: pip install 'balance-sim[ray]'", field="--backend ray"
        ) from None
    if not ray.is_initialized():
        if os.environ.get("RAY_ADDRESS"):
            ray.init(log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    return ray


def run_ray(
    job: Callable[[T], R],
    items: Sequence[T],
    workers: int,
    *,
    order: Sequence[int],
    on_done: Callable[[int, R], None] | None,
) -> list[R]:
    """Run the jobs over at most ``workers`` actors; see :func:`balance_sim.batch.run_batch`."""
    ray = start_ray(workers)
    cpus = int(ray.cluster_resources().get("CPU", 1))
    n = max(1, min(workers, len(items), cpus))
    actor = ray.remote(num_cpus=1, runtime_env={"env_vars": dict(WORKER_ENV)})(_Worker)
    actors = [actor.remote() for _ in range(n)]
    results: dict[int, R] = {}
    pending = list(order)
    running: dict[Any, Any] = {}  # object ref -> its actor
    try:
        for a in actors:
            if pending:
                i = pending.pop(0)
                running[a.run.remote(job, i, items[i])] = a
        while running:
            (ref,), _ = ray.wait(list(running), num_returns=1)
            a = running.pop(ref)
            i, result = ray.get(ref)
            results[i] = result
            if on_done is not None:
                on_done(i, result)
            if pending:
                j = pending.pop(0)
                running[a.run.remote(job, j, items[j])] = a
    finally:
        for a in actors:
            ray.kill(a)
    return [results[i] for i in range(len(items))]
