"""plancc.sim.pool.TrialPool, the one process pool of the calibration and of
`plancc verify`: results in task order (or as they finish), the context
handed to each worker, errors passed on, and no worker left behind."""

from __future__ import annotations

import multiprocessing as mp
import os

import pytest

from plancc.sim.pool import TrialPool


def square_plus(context, task):
    return task * task + context["add"], os.getpid()


def fail_on_three(context, task):
    if task == 3:
        raise ValueError("task 3")
    return task


@pytest.mark.parametrize("jobs", [1, 2])
def test_results_in_task_order_with_the_context(jobs):
    with TrialPool(square_plus, {"add": 7}, jobs) as pool:
        got = list(pool.map(range(20)))
    assert [v for v, _ in got] == [k * k + 7 for k in range(20)]
    pids = {p for _, p in got}
    assert (pids == {os.getpid()}) == (jobs == 1)   # two jobs: the work runs in worker processes


def test_unordered_gives_every_result_once():
    with TrialPool(square_plus, {"add": 0}, 2) as pool:
        got = sorted(v for v, _ in pool.map(range(30), ordered=False))
    assert got == [k * k for k in range(30)]


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_failing_task_raises_and_leaves_no_worker(jobs):
    with pytest.raises(ValueError, match="task 3"):
        with TrialPool(fail_on_three, None, jobs) as pool:
            list(pool.map(range(10)))
    assert mp.active_children() == []
