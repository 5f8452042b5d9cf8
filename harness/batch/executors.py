"""Where jobs run: a small executor interface and its in-process implementation.

An executor takes a module-level (picklable) work function and plain-data
items (:class:`~harness.batch.jobs.JobSpec`) and yields ``(item, outcome)``
pairs *as jobs finish* (in any order); ``outcome`` is the function's return
value or the exception it raised.  The runner writes each finished job's
record as soon as it is yielded, so an interrupted batch keeps every job that
finished, whatever the executor.

To add an executor (process pool, Dask), subclass :class:`Executor` and add
it to :data:`EXECUTORS`.  Requirements on implementations:

* the work function and its items are picklable and the run folder is on a
  file system the workers share (workers write the job's images and maps;
  the parent writes the ``job.json`` record);
* each worker process keeps its own GL context and renderer instances (the
  work function caches them per process, see :mod:`harness.batch.worker`);
* ``KeyboardInterrupt`` must propagate (cancel what is queued, then re-raise).
"""
from __future__ import annotations

import abc
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from scenes.errors import ConfigError, suggest

__all__ = ["Executor", "InProcessExecutor", "EXECUTORS", "create_executor"]


class Executor(abc.ABC):
    """Runs a work function over items, yielding ``(item, result_or_exception)`` as each finishes."""

    #: Name used by ``lrsm run --executor``.
    name: str = ""

    @abc.abstractmethod
    def map_unordered(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[tuple[Any, Any]]:
        """Yield ``(item, fn(item))``, or ``(item, exception)`` when ``fn`` raised an ``Exception``."""

    def close(self) -> None:
        """Release workers.  Idempotent."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class InProcessExecutor(Executor):
    """Runs jobs one after another in this process (shares the caller's GL context and caches)."""

    name = "inprocess"

    def map_unordered(self, fn, items):
        for item in items:
            try:
                result = fn(item)
            except Exception as exc:  # recorded as a failed job; KeyboardInterrupt propagates
                result = exc
            yield item, result


#: ``--executor`` name -> class.
EXECUTORS: dict[str, type[Executor]] = {InProcessExecutor.name: InProcessExecutor}


def create_executor(name: str = InProcessExecutor.name, **options) -> Executor:
    """Instantiate the executor called ``name`` (keyword ``options`` go to its constructor)."""
    if name not in EXECUTORS:
        raise ConfigError("--executor", name, f"unknown executor '{name}'{suggest(name, EXECUTORS)}",
                          f"use one of {', '.join(EXECUTORS)}")
    return EXECUTORS[name](**options)
