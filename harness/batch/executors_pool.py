"""``--executor pool``: the task graph on a local pool of worker processes.

Each worker is a fresh (``spawn``-started) Python process: nothing of the
parent's GL context, Dr.Jit threads or caches is inherited, and each worker
creates its own GL context and Mitsuba variant the first time a task needs
them (:data:`harness.batch.worker.STATE` is per process) and reuses them for
every later task it runs.

A task is submitted as soon as all its prerequisites have succeeded.  When a
worker process dies (killed, out of memory, a crash in native code) the
standard library marks the whole pool broken: the tasks then unfinished are
yielded with a :class:`~harness.batch.executors.WorkerLostError` that says to
rerun, and a rerun computes only the jobs without a record.  For retries of a
lost worker's task, use the ``dask`` executor.
"""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from scenes.errors import ConfigError

from .executors import DependencyError, Executor, WorkerLostError, asset_dirs, check_graph, set_asset_dirs

__all__ = ["PoolExecutor", "START_METHOD", "MAX_WORKERS"]

#: ``multiprocessing`` start method: ``spawn``, because forking a process that holds an EGL context or
#: Dr.Jit's thread pool is undefined behaviour.
START_METHOD = "spawn"
#: Most worker processes accepted (each holds a GL context and a Mitsuba scene; more is surely a typo).
MAX_WORKERS = 256


class PoolExecutor(Executor):
    """Run tasks on ``workers`` local processes.

    Parameters
    ----------
    workers : int, keyword-only, optional
        Number of worker processes, 1..:data:`MAX_WORKERS`; default ``os.cpu_count()``.
    """

    name = "pool"

    def __init__(self, *, workers: int | None = None):
        workers = (os.cpu_count() or 1) if workers is None else workers
        if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
            raise ConfigError("--executor pool", "--workers", f"expected 1..{MAX_WORKERS} worker processes, "
                              f"got {workers!r}", "pass --workers N with a positive integer N")
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             mp_context=multiprocessing.get_context(START_METHOD),
                                             initializer=set_asset_dirs, initargs=(asset_dirs(),))
        return self._pool

    def run(self, tasks):
        check_graph(tasks)
        pool = self._get_pool()
        waiting = list(tasks)  # not submitted yet, in list order
        ok: set[str] = set()
        failed: dict[str, BaseException] = {}
        running: dict = {}  # future -> task
        broken: BaseException | None = None
        try:
            while waiting or running:
                still = []
                for t in waiting:  # submit what is ready, fail what can never run
                    bad = next((d for d in t.deps if d in failed), None)
                    if bad is not None:
                        failed[t.key] = DependencyError(t.key, bad, failed[bad])
                        yield t, failed[t.key]
                    elif broken is not None:
                        failed[t.key] = WorkerLostError(f"task '{t.key}' not run: {broken}")
                        yield t, failed[t.key]
                    elif all(d in ok for d in t.deps):
                        running[pool.submit(t.fn, t.arg)] = t
                    else:
                        still.append(t)
                waiting = still
                if not running:
                    continue
                done, _ = wait(list(running), return_when=FIRST_COMPLETED)
                for fut in done:
                    t = running.pop(fut)
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        broken = WorkerLostError(
                            f"a worker process of the pool died while task '{t.key}' ran (killed, out of "
                            "memory or crashed); finished jobs are kept: rerun the same command to resume")
                        result = broken
                    except Exception as exc:
                        result = exc
                    if isinstance(result, BaseException):
                        failed[t.key] = result
                    else:
                        ok.add(t.key)
                    yield t, result
        except BaseException:
            self.close(cancel=True)
            raise

    def close(self, *, cancel: bool = False) -> None:
        """Shut the pool down (``cancel``: drop queued tasks).  Idempotent."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=cancel)
            self._pool = None
