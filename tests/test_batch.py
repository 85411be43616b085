"""The batch runner: one spawned process per job, results in submission order."""

import os

import pytest
from doubles import fail_on_two, square_in_a_worker

from balance_sim.batch import run_batch
from balance_sim.exceptions import InputError


def test_results_come_in_submission_order_one_process_per_job():
    before = os.environ.get("OPENBLAS_NUM_THREADS")
    done = []
    results = run_batch(
        square_in_a_worker, [0, 1, 2, 3], 2, first=[3, 2, 1, 0], on_done=lambda i, r: done.append(i)
    )
    assert [r[0] for r in results] == [0, 1, 4, 9]
    assert sorted(done) == [0, 1, 2, 3]
    assert all(r[1] == "1" for r in results)  # one BLAS thread in every worker
    pids = {r[2] for r in results}
    assert len(pids) == 4 and os.getpid() not in pids  # a fresh process per job
    assert os.environ.get("OPENBLAS_NUM_THREADS") == before  # this process's is restored


def test_a_jobs_exception_reaches_the_caller():
    with pytest.raises(ValueError, match="two"):
        run_batch(fail_on_two, [1, 2, 3], 1)


def test_bad_arguments():
    with pytest.raises(InputError, match="'--jobs': must be at least 1, got 0"):
        run_batch(fail_on_two, [1], 0)
    with pytest.raises(ValueError, match="'first' must list every index"):
        run_batch(fail_on_two, [1, 3], 1, first=[0, 0])
    assert run_batch(fail_on_two, [], 3) == []
