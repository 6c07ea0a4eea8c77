"""Executors: where the chunks of a study run.

A study hands chunks of variants to a *backend* and collects their rows as they
finish. Three backends, chosen by :func:`backend_for`:

* ``None`` (the default): a :class:`concurrent.futures.ProcessPoolExecutor` of
  ``workers`` processes (all cores by default), started by *forkserver* (*spawn*
  where there is none) so that no thread of the caller is forked; the forkserver
  preloads :mod:`hexdesign.studies.worker` (one BLAS thread, the engine imported
  once), so workers start fast. A worker process that
  dies (killed, out of memory) breaks the pool: it is restarted and the
  unfinished chunks are submitted again, at most :data:`RETRIES` times each.
* any other :class:`concurrent.futures.Executor` (a pool the caller owns);
* a :class:`dask.distributed.Client`: chunks are submitted as tasks
  (``pure=False``), each with the study (a few kB); Dask itself reruns the tasks
  of a worker that dies.
* ``"inline"``: in the calling process, one chunk at a time (debugging, tests).

Only the calling process writes the table, once per finished chunk, so that a
chunk that runs twice (a worker died after finishing it) cannot give two rows.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib
import multiprocessing
import multiprocessing.context
import os
import sys
from collections.abc import Callable, Iterable
from typing import Any

__all__ = [
    "RETRIES",
    "Backend",
    "backend_for",
    "chunks",
    "default_workers",
    "init_worker",
    "pool_context",
]

#: How often a chunk whose worker process died is submitted again (local pools).
RETRIES = 2


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def init_worker() -> None:
    """Run once in each local worker process: one BLAS thread, hexdesign imported.

    A no-op in workers forked from the preloaded forkserver (see :func:`pool_context`).
    """
    importlib.import_module("hexdesign.studies.worker")


def pool_context() -> multiprocessing.context.BaseContext:
    """The start method of local pools: forkserver, preloaded with the engine; else spawn."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    # no effect once the forkserver runs (then it has what it had)
    context.set_forkserver_preload(["__main__", "hexdesign.studies.worker"])
    return context


def _run_chunk(function: Callable[..., Any], study: Any, chunk: Any) -> Any:
    return function(study, chunk)


class Backend:
    """Submits chunks, yields finished ones; see the module notes.

    ``submit(key, chunk)`` starts a chunk; ``finished()`` blocks until at least one
    is done and returns ``[(key, rows or exception)]``; ``close()`` stops.
    """

    workers: int = 1

    def submit(self, key: int, chunk: list[Any]) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def finished(self) -> list[tuple[int, Any]]:  # pragma: no cover - abstract
        raise NotImplementedError

    def pending(self) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    def close(self) -> None:
        pass


class _Inline(Backend):
    def __init__(self, function: Callable[..., Any], study: Any) -> None:
        self.function, self.study = function, study
        self._done: list[tuple[int, Any]] = []

    def submit(self, key: int, chunk: list[Any]) -> None:
        self._done.append((key, self.function(self.study, chunk)))

    def finished(self) -> list[tuple[int, Any]]:
        done, self._done = self._done, []
        return done

    def pending(self) -> int:
        return len(self._done)


class _Futures(Backend):
    """concurrent.futures: a pool of ours (restarted when broken) or the caller's."""

    def __init__(
        self,
        function: Callable[..., Any],
        study: Any,
        *,
        executor: cf.Executor | None = None,
        workers: int | None = None,
    ) -> None:
        self.function, self.study = function, study
        self.own = executor is None
        self.workers = (workers or default_workers()) if self.own else _executor_workers(executor)
        self.executor = executor if executor is not None else self._new_pool()
        self._futures: dict[cf.Future[Any], tuple[int, list[Any]]] = {}
        self._tries: dict[int, int] = {}
        self._succeeded = False

    def _new_pool(self) -> cf.Executor:
        method = (
            "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
        )
        return cf.ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context(method),
            initializer=init_worker,
        )

    def submit(self, key: int, chunk: list[Any]) -> None:
        try:
            future = self.executor.submit(_run_chunk, self.function, self.study, chunk)
        except cf.process.BrokenProcessPool as exc:
            # A worker died since the last results were read: the chunk fails like
            # those in flight, and finished() restarts the pool and sends it again.
            if not self.own:
                raise
            future = cf.Future()
            future.set_exception(exc)
        self._futures[future] = (key, chunk)

    def pending(self) -> int:
        return len(self._futures)

    def finished(self) -> list[tuple[int, Any]]:
        done, _ = cf.wait(list(self._futures), return_when=cf.FIRST_COMPLETED)
        out: list[tuple[int, Any]] = []
        broken: list[tuple[int, list[Any]]] = []
        for future in done:
            key, chunk = self._futures.pop(future)
            exc = future.exception()
            if isinstance(exc, cf.process.BrokenProcessPool) and self.own:
                broken.append((key, chunk))
            else:
                self._succeeded = self._succeeded or exc is None
                out.append((key, exc if exc is not None else future.result()))
        if broken and not self._succeeded:
            raise RuntimeError(
                "the local worker processes died before finishing any chunk (cannot they start?"
                " run from a file, not from standard input)"
            )
        if broken:
            # the pool is dead: every unfinished chunk goes to a new one
            for future, item in list(self._futures.items()):
                if future.done() and future.exception() is None:
                    out.append((item[0], future.result()))
                else:
                    broken.append(item)
                del self._futures[future]
            self.executor.shutdown(wait=False, cancel_futures=True)
            self.executor = self._new_pool()
            for key, chunk in broken:
                tries = self._tries.get(key, 0) + 1
                self._tries[key] = tries
                if tries > RETRIES:
                    out.append(
                        (key, RuntimeError(f"the worker process died {tries} times on this chunk"))
                    )
                else:
                    self.submit(key, chunk)
        return out

    def close(self) -> None:
        for future in self._futures:
            future.cancel()
        self._futures.clear()
        if self.own:
            self.executor.shutdown(wait=True, cancel_futures=True)


def _executor_workers(executor: Any) -> int:
    return int(getattr(executor, "_max_workers", 0) or default_workers())


class _Dask(Backend):
    def __init__(self, function: Callable[..., Any], study: Any, client: Any) -> None:
        self.client, self.function = client, function
        self.workers = max(1, sum(client.nthreads().values()))
        # The study travels with each task (a few kB): scattered data would be lost
        # with the workers that hold it, a task's arguments are not.
        self.study = study
        self._futures: dict[Any, int] = {}

    def submit(self, key: int, chunk: list[Any]) -> None:
        future = self.client.submit(_run_chunk, self.function, self.study, chunk, pure=False)
        self._futures[future] = key

    def pending(self) -> int:
        return len(self._futures)

    def finished(self) -> list[tuple[int, Any]]:
        from distributed import wait

        done, _ = wait(list(self._futures), return_when="FIRST_COMPLETED")
        out = []
        for future in done:
            key = self._futures.pop(future)
            if future.status == "error":
                out.append((key, future.exception()))
            elif future.status == "cancelled":
                out.append((key, RuntimeError("the Dask task was cancelled")))
            else:
                out.append((key, future.result()))
            future.release()
        return out

    def close(self) -> None:
        if self._futures:
            self.client.cancel(list(self._futures))
        self._futures.clear()


def _is_dask_client(executor: object) -> bool:
    if "distributed" not in sys.modules:
        return False
    from distributed import Client

    return isinstance(executor, Client)


def backend_for(
    executor: Any, function: Callable[..., Any], study: Any, *, workers: int | None = None
) -> Backend:
    """The backend of ``executor`` (see the module notes) running ``function(study, chunk)``."""
    if executor == "inline":
        return _Inline(function, study)
    if executor is None:
        if workers is not None and workers < 1:
            raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
        return _Futures(function, study, workers=workers)
    if _is_dask_client(executor):
        return _Dask(function, study, executor)
    if isinstance(executor, cf.Executor):
        return _Futures(function, study, executor=executor)
    raise TypeError(
        "executor: expected None (a local process pool), 'inline', a concurrent.futures.Executor"
        f" or a dask.distributed.Client, got {type(executor).__name__}"
    )


def chunks(items: Iterable[Any], size: int) -> Iterable[list[Any]]:
    """``items`` in lists of ``size`` (the last one shorter)."""
    chunk: list[Any] = []
    for item in items:
        chunk.append(item)
        if len(chunk) == size:
            yield chunk
            chunk = []
    if chunk:
        yield chunk
