"""Where jobs run: a small task-graph executor interface and its in-process implementation.

The runner hands an executor a list of :class:`Task` (a module-level, picklable
function, its plain-data argument, and the keys of the tasks it must wait for)
and the executor yields ``(task, outcome)`` pairs *as tasks finish* (in any
order); ``outcome`` is the function's return value or the exception it raised.
A task runs only after every task it depends on succeeded; when a prerequisite
failed, the task is not run and is yielded with a :class:`DependencyError`.
The runner writes each finished job's record as soon as it is yielded, so an
interrupted batch keeps every job that finished, whatever the executor.

A run's graph is small: per scene one ``reference`` task (render or fetch the
Mitsuba reference, write ``references/<scene>/``), one ``curve`` task (the
equal-quality spp curve) and the scene's ``job`` tasks, which depend on the
reference task, so a reference is rendered once, never raced by two workers.
Results pass between tasks through the shared file system (reference cache,
run folder), never through the executor.

Implementations (``lrsm run --executor NAME``, looked up lazily in
:data:`EXECUTORS`, so that choosing ``inprocess`` imports neither
multiprocessing pools nor Dask):

* ``inprocess`` -- :class:`InProcessExecutor`, the default: tasks in list order in this process;
* ``pool`` -- :class:`harness.batch.executors_pool.PoolExecutor`, a local process pool;
* ``dask`` -- :class:`harness.batch.executors_dask.DaskExecutor`, Dask distributed (a
  ``LocalCluster`` or a running scheduler).

Requirements on implementations:

* the work functions and their arguments are picklable and the run folder is on a
  file system the workers share (workers write the job's images and maps and the
  scene's reference folder; the parent writes the ``job.json`` record);
* each worker process keeps its own GL context and renderer instances (the
  work functions cache them per process, see :mod:`harness.batch.worker`);
* ``KeyboardInterrupt`` must propagate (cancel what is queued, then re-raise).
"""
from __future__ import annotations

import abc
import importlib
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from scenes.errors import ConfigError, LrsmError, suggest

__all__ = ["Task", "DependencyError", "WorkerLostError", "Executor", "InProcessExecutor", "EXECUTORS",
           "executor_class", "create_executor", "check_graph", "asset_dirs", "set_asset_dirs"]


@dataclass(frozen=True)
class Task:
    """One node of a run's task graph.

    Attributes
    ----------
    key : str
        Unique within the graph (``reference/<scene>``, ``curve/<scene>`` or the job id).
    fn : callable
        Module-level (picklable) function called as ``fn(arg)``.
    arg : object
        Plain, picklable data.
    deps : tuple of str
        Keys of the tasks that must succeed before this one runs; they come earlier in the list.
    kind : str
        ``'reference'``, ``'curve'`` or ``'job'`` (what the runner does with the outcome).
    """

    key: str
    fn: Callable[[Any], Any]
    arg: Any
    deps: tuple[str, ...] = ()
    kind: str = "job"


class DependencyError(LrsmError):
    """A task was not run because a task it depends on failed."""

    exit_code = 1

    def __init__(self, key: str, dep: str, cause: BaseException):
        self.key, self.dep, self.cause = key, dep, cause
        super().__init__(f"task '{key}' not run: its prerequisite '{dep}' failed "
                         f"({type(cause).__name__}: {cause})")


class WorkerLostError(LrsmError):
    """A worker process died while running a task (killed, out of memory, crashed in native code)."""

    exit_code = 1


def check_graph(tasks: Sequence[Task]) -> None:
    """Raise ``ValueError`` unless keys are unique and every dependency names an earlier task."""
    seen: set[str] = set()
    for t in tasks:
        if t.key in seen:
            raise ValueError(f"duplicate task key '{t.key}'")
        missing = [d for d in t.deps if d not in seen]
        if missing:
            raise ValueError(f"task '{t.key}' depends on {missing}, which are not earlier in the list")
        seen.add(t.key)


def asset_dirs() -> list[str]:
    """The ``--assets`` folders set in this process (:func:`scenes.assets.set_extra_asset_dirs`), as strings.

    Executors hand them to their worker processes (which do not inherit in-memory settings), so a scene's
    assets resolve there as they do here; ``$LRSM_ASSETS`` travels in the environment by itself.
    """
    from scenes import assets

    return [str(p) for p in assets.extra_asset_dirs()]


def set_asset_dirs(dirs: list[str]) -> None:
    """Apply :func:`asset_dirs` of the parent in a worker process (a pool initializer, a Dask worker plugin)."""
    from scenes.assets import set_extra_asset_dirs

    set_extra_asset_dirs(dirs)


class Executor(abc.ABC):
    """Runs a task graph, yielding ``(task, result_or_exception)`` as each task finishes."""

    #: Name used by ``lrsm run --executor``.
    name: str = ""

    @abc.abstractmethod
    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[Task, Any]]:
        """Yield ``(task, fn(arg))``, or ``(task, exception)`` when it raised or a prerequisite failed.

        Every task is yielded exactly once.  ``tasks`` is in dependency order (see :func:`check_graph`).
        """

    def map_unordered(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[tuple[Any, Any]]:
        """Independent tasks: yield ``(item, fn(item))`` or ``(item, exception)`` as each finishes."""
        tasks = [Task(key=f"item-{i}", fn=fn, arg=item) for i, item in enumerate(items)]
        for task, outcome in self.run(tasks):
            yield task.arg, outcome

    def close(self) -> None:
        """Release workers.  Idempotent."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class InProcessExecutor(Executor):
    """Runs tasks one after another, in list order, in this process (shares the caller's GL context and caches)."""

    name = "inprocess"

    def run(self, tasks):
        check_graph(tasks)
        failed: dict[str, BaseException] = {}
        for task in tasks:
            bad = next((d for d in task.deps if d in failed), None)
            if bad is not None:
                result = DependencyError(task.key, bad, failed[bad])
            else:
                try:
                    result = task.fn(task.arg)
                except Exception as exc:  # recorded as a failed task; KeyboardInterrupt propagates
                    result = exc
            if isinstance(result, BaseException):
                failed[task.key] = result
            yield task, result


#: ``--executor`` name -> ``"module:Class"`` (imported only when chosen).
EXECUTORS: dict[str, str] = {
    InProcessExecutor.name: f"{__name__}:InProcessExecutor",
    "pool": "harness.batch.executors_pool:PoolExecutor",
    "dask": "harness.batch.executors_dask:DaskExecutor",
}


def executor_class(name: str) -> type[Executor]:
    """The executor class registered as ``name`` (imports its module)."""
    if name not in EXECUTORS:
        raise ConfigError("--executor", name, f"unknown executor '{name}'{suggest(name, EXECUTORS)}",
                          f"use one of {', '.join(EXECUTORS)}")
    module, _, cls = EXECUTORS[name].partition(":")
    return getattr(importlib.import_module(module), cls)


def create_executor(name: str = InProcessExecutor.name, **options) -> Executor:
    """Instantiate the executor called ``name``; keyword ``options`` (``workers``, ``scheduler``) go to its
    constructor, ``None`` values are dropped, and an option it does not take is a :class:`ConfigError`."""
    import inspect

    cls = executor_class(name)
    options = {k: v for k, v in options.items() if v is not None}
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self"}
    for k in options:
        if k not in accepted:
            raise ConfigError("--executor", f"--{k}", f"option --{k} does not apply to the '{name}' executor",
                              f"drop --{k}, or choose an executor that takes it (pool: --workers; "
                              f"dask: --workers, --scheduler)")
    return cls(**options)
