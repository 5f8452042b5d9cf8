"""``--executor dask``: the task graph on Dask distributed (a ``LocalCluster`` or a running scheduler).

Every :class:`~harness.batch.executors.Task` becomes one Dask task; a task's
prerequisites are passed to it as (ignored) arguments, so Dask itself holds
the dependency: the jobs of a scene start only once its reference task has
finished, on whichever worker, and a failed reference fails its jobs.  Tasks
exchange no data through Dask (results travel through the shared run folder
and reference cache); only small JSON-able records come back to the client.

Workers must run one task at a time (``--nthreads 1``; a ``LocalCluster`` is
started with ``threads_per_worker=1``): a worker process keeps one GL context,
current in its task thread, and one Mitsuba variant, created the first time a
task needs them and reused for every later task
(:data:`harness.batch.worker.STATE` is per process and lazily filled).

Faults: when a worker process dies while running a task, the scheduler runs
that task again on another worker (at most ``allowed_failures`` times, Dask's
``distributed.scheduler.allowed-failures``); beyond that the task is yielded
with a :class:`~harness.batch.executors.WorkerLostError`.  Either way every
job that finished keeps its record and a rerun computes only the rest.

``distributed`` is imported only when this executor is created.
"""
from __future__ import annotations

import logging
import os
import uuid

from scenes.errors import ConfigError

from .executors import DependencyError, Executor, WorkerLostError, asset_dirs, check_graph, set_asset_dirs

__all__ = ["DaskExecutor", "CONNECT_TIMEOUT_S", "LOCAL_HOST", "MAX_WORKERS"]

#: Seconds to wait for the scheduler to answer and for at least one worker to join it.
CONNECT_TIMEOUT_S = 30
#: Interface a ``LocalCluster`` listens on: loopback only, nothing is exposed to the network.
LOCAL_HOST = "127.0.0.1"
#: Log level of a ``LocalCluster``'s scheduler and workers: errors only (failed tasks are reported by the runner;
#: Dask's warnings, e.g. a worker that takes more than 4 s to exit at shutdown and is killed, are noise here).
LOCAL_LOG_LEVEL = logging.ERROR
#: Most local worker processes accepted (each holds a GL context and a Mitsuba scene).
MAX_WORKERS = 256


def _call(fn, arg, *_prerequisites):
    """Run ``fn(arg)``; the prerequisites' results are only there to make Dask wait for them."""
    return fn(arg)


def _release_worker_state() -> None:
    """Close this process's renderers and GL context (a Dask worker that is shutting down)."""
    from renderers.gl.context import GLContext

    from .worker import STATE

    STATE.close()
    if GLContext._shared is not None:
        GLContext._shared.release()


def _worker_plugin(distributed, dirs: list[str]):
    """A ``WorkerPlugin``: applies the client's ``--assets`` folders on each worker (also on workers that join
    or are restarted later) and releases the worker's GL context and renderers when the worker closes."""

    class LrsmWorker(distributed.WorkerPlugin):
        name = "lrsm-worker"

        def setup(self, worker):
            set_asset_dirs(dirs)

        def teardown(self, worker):
            _release_worker_state()

    return LrsmWorker()


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ConfigError("--executor", "dask", f"Dask distributed is not installed ({exc})",
                          "pip install 'lrsm[dask]' (or: pip install 'dask[distributed]')") from exc
    return distributed


class DaskExecutor(Executor):
    """Run tasks on a Dask cluster.

    Parameters
    ----------
    scheduler : str, keyword-only, optional
        Address of a running scheduler (``tcp://HOST:PORT``); its workers must have been started
        with ``--nthreads 1``.  Default: start a ``LocalCluster`` on :data:`LOCAL_HOST`.
    workers : int, keyword-only, optional
        Worker processes of the ``LocalCluster`` (1..:data:`MAX_WORKERS`, default ``os.cpu_count()``);
        not allowed with ``scheduler`` (the cluster's workers are whoever joined it).
    allowed_failures : int, keyword-only, optional
        ``LocalCluster`` only: how many worker deaths one task may survive before it fails
        (default: Dask's ``distributed.scheduler.allowed-failures``, 3).
    """

    name = "dask"

    def __init__(self, *, scheduler: str | None = None, workers: int | None = None,
                 allowed_failures: int | None = None):
        distributed = _import_distributed()
        self._cluster = None
        if scheduler is not None:
            if workers is not None or allowed_failures is not None:
                raise ConfigError("--executor dask", "--workers", "--workers applies to the local cluster only, "
                                  f"not to the running scheduler {scheduler}",
                                  "drop --workers (start more 'dask worker' processes instead), or drop --scheduler")
            try:
                self.client = distributed.Client(scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError("--executor dask", "--scheduler", f"cannot reach the Dask scheduler "
                                  f"{scheduler!r} ({type(exc).__name__}: {exc})",
                                  "start it with 'dask scheduler' and pass its tcp://HOST:PORT") from exc
            try:
                self.client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
            except TimeoutError as exc:
                self.close()
                raise ConfigError("--executor dask", "--scheduler", f"no worker joined the scheduler {scheduler} "
                                  f"within {CONNECT_TIMEOUT_S} s", f"start workers: dask worker {scheduler} "
                                  "--nthreads 1") from exc
            threaded = {a: n for a, n in self.client.nthreads().items() if n != 1}
            if threaded:
                self.close()
                raise ConfigError("--executor dask", "--scheduler", f"workers {sorted(threaded)} run "
                                  f"{sorted(set(threaded.values()))} threads; a worker's GL context serves one "
                                  "thread", "start workers with 'dask worker ADDRESS --nthreads 1' (use --nworkers "
                                  "for several per machine)")
        else:
            workers = (os.cpu_count() or 1) if workers is None else workers
            if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
                raise ConfigError("--executor dask", "--workers", f"expected 1..{MAX_WORKERS} worker processes, "
                                  f"got {workers!r}", "pass --workers N with a positive integer N")
            import dask

            settings = {} if allowed_failures is None else {"distributed.scheduler.allowed-failures":
                                                             int(allowed_failures)}
            with dask.config.set(settings):
                self._cluster = distributed.LocalCluster(
                    n_workers=workers, processes=True, threads_per_worker=1, host=LOCAL_HOST,
                    dashboard_address=None, scheduler_port=0, silence_logs=LOCAL_LOG_LEVEL)
            self.client = distributed.Client(self._cluster)
        self.client.register_plugin(_worker_plugin(distributed, asset_dirs()))
        self._token = uuid.uuid4().hex[:8]

    @property
    def address(self) -> str:
        """The scheduler's address."""
        return self.client.scheduler.address

    def worker_pids(self) -> dict[str, int]:
        """``{worker address: process id}`` of the workers now connected."""
        return self.client.run(os.getpid)

    def run(self, tasks):
        check_graph(tasks)
        distributed = _import_distributed()
        futures, task_of = {}, {}
        needed = {d for t in tasks for d in t.deps}
        for t in tasks:
            fut = self.client.submit(_call, t.fn, t.arg, *[futures[d] for d in t.deps],
                                     key=f"lrsm-{t.kind}-{t.key}-{self._token}", pure=False)
            futures[t.key] = fut
            task_of[fut.key] = t
        try:
            for fut in distributed.as_completed(list(futures.values())):
                t = task_of[fut.key]
                if fut.status == "finished":
                    result = fut.result()
                else:
                    bad = next((d for d in t.deps if futures[d].status == "error"), None)
                    try:
                        exc = fut.exception()
                    except distributed.client.FutureCancelledError as cancelled:
                        exc = cancelled
                    if bad is not None:
                        result = DependencyError(t.key, bad, futures[bad].exception())
                    elif isinstance(exc, distributed.KilledWorker):
                        result = WorkerLostError(
                            f"task '{t.key}': Dask workers died while running it ({exc}); finished jobs are "
                            "kept: rerun the same command to resume")
                    else:
                        result = exc if isinstance(exc, BaseException) else RuntimeError(str(exc))
                yield t, result
                if t.key not in needed:  # nothing waits for its result: drop it from the cluster's memory
                    futures.pop(t.key).release()
        except BaseException:
            self.client.cancel(list(futures.values()))
            raise

    def close(self) -> None:
        """Disconnect; shut down the ``LocalCluster`` if this executor started it.  Idempotent."""
        client, self.client = getattr(self, "client", None), None
        if client is not None:
            client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
