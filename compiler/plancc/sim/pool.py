"""One process pool for every batch of trials: the calibration's cells and
`plancc verify`'s trials; `DaskPool` is the same on a Dask cluster.

A worker is a module-level function `worker(context, task)`; the context
(the part, the rig, the trajectory, a simulator: possibly a test's fake) is
handed to each process once, when it starts. Processes are forked, so the
context is inherited rather than pickled. Ctrl-C is the parent's to handle:
the workers ignore SIGINT, and leaving the pool (also on an exception)
terminates them. A worker also ends when its parent dies, even by SIGKILL
(Linux: PR_SET_PDEATHSIG; elsewhere it notices at its next task that its
parent is gone). With one job, the work runs in this process.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
from typing import Any, Callable, Iterable, Iterator

from plancc.errors import ClusterError

# the worker and its context in a worker process (set once, when it starts)
_IN_WORKER: dict = {}


PR_SET_PDEATHSIG = 1   # linux/prctl.h


def _die_with_parent(parent: int) -> None:
    """Have the kernel send SIGKILL to this process when its parent dies."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):   # not Linux: _run checks the parent instead
        pass
    if os.getppid() != parent:          # the parent died before prctl took effect
        os._exit(1)


def _start(worker: Callable, context: Any, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(parent)
    _IN_WORKER.update(worker=worker, context=context, parent=parent)


def _run(task):
    if os.getppid() != _IN_WORKER["parent"]:
        os._exit(1)   # an orphan: nobody reads this result
    return _IN_WORKER["worker"](_IN_WORKER["context"], task)


def _context():
    return mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context()


def default_jobs() -> int:
    return os.cpu_count() or 1


class TrialPool:
    """`with TrialPool(worker, context, jobs) as pool: pool.map(tasks)`."""

    def __init__(self, worker: Callable[[Any, Any], Any], context: Any, jobs: int | None = None):
        self.worker, self.context = worker, context
        self.jobs = max(1, jobs or default_jobs())
        self._pool = None

    def __enter__(self) -> "TrialPool":
        if self.jobs > 1:
            self._pool = _context().Pool(self.jobs, initializer=_start,
                                         initargs=(self.worker, self.context, os.getpid()))
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def map(self, tasks: Iterable, ordered: bool = True) -> Iterator:
        """worker(context, task) for each task, one by one as they finish: in
        task order, or (ordered=False) in the order they finish."""
        if self._pool is None:
            return (self.worker(self.context, t) for t in tasks)
        run = self._pool.imap if ordered else self._pool.imap_unordered
        return run(_run, tasks, chunksize=1)


class DaskPool:
    """The same `map` as TrialPool, on a Dask distributed cluster
    (`scheduler`: its address, e.g. tcp://host:8786, or a Client). The
    context goes to every worker once (scattered); each task is one Dask
    task. Results come back in task order, so a calibration table does not
    depend on the cluster (docs/calibration.md, "On a cluster")."""

    def __init__(self, worker: Callable[[Any, Any], Any], context: Any, scheduler):
        self.worker, self.context, self.scheduler = worker, context, scheduler
        self._client = None
        self._own = False
        self._context = None
        self._futures: list = []

    def __enter__(self) -> "DaskPool":
        from distributed import Client

        if isinstance(self.scheduler, Client):
            self._client = self.scheduler
        else:
            try:
                self._client = Client(self.scheduler, timeout="10s")
            except (OSError, ValueError, TypeError) as e:
                raise ClusterError(f"--scheduler {self.scheduler}: no Dask scheduler answers there "
                                   f"({type(e).__name__}: {e}); start one with `dask scheduler` "
                                   f"(docs/calibration.md, \"On a cluster\"), or leave out --scheduler "
                                   f"for the local processes") from None
            self._own = True
        self._context = self._client.scatter(self.context, broadcast=True)
        return self

    def __exit__(self, *exc) -> None:
        if self._client is not None:
            if self._futures:
                self._client.cancel(self._futures)   # what is left of an interrupted map
            if self._own:
                self._client.close()
        self._client, self._futures = None, []

    def map(self, tasks: Iterable, ordered: bool = True) -> Iterator:
        tasks = list(tasks)
        futures = self._client.map(self.worker, [self._context] * len(tasks), tasks, pure=False)
        self._futures = futures
        if ordered:
            return (f.result() for f in futures)
        from distributed import as_completed

        return (f.result() for f in as_completed(futures))


def trial_pool(worker: Callable[[Any, Any], Any], context: Any, jobs: int | None = None, scheduler=None):
    """A DaskPool on `scheduler` when one is given, else a local TrialPool of `jobs` processes."""
    if scheduler:
        return DaskPool(worker, context, scheduler)
    return TrialPool(worker, context, jobs)
