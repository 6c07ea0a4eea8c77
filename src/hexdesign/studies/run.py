"""Running a study: :func:`study`."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from .evaluate import columns, evaluate_chunk, failed_rows
from .executors import backend_for, chunks
from .model import Study, load_study, parse_study
from .table import ResultStore, to_frame
from .variants import variants

__all__ = ["as_study", "study"]

#: Chunks in flight per worker: enough to keep each busy, few enough to stop fast.
IN_FLIGHT = 3
#: The largest automatic chunk (variants per task): a few seconds of work, so that on a
#: large cluster the scheduler handles thousands of tasks, not millions.
MAX_CHUNK = 256

Progress = Callable[[int, int], None]


def as_study(value: Study | str | os.PathLike[str] | Mapping[str, Any]) -> Study:
    """A :class:`Study` from itself, a study file's name, or a study mapping."""
    if isinstance(value, Study):
        return value
    if isinstance(value, str | os.PathLike):
        return load_study(value)
    if isinstance(value, Mapping):
        return parse_study(value)
    raise TypeError(
        f"study: expected a Study, a file name or a mapping, got {type(value).__name__}"
    )


def _require(*modules: str) -> None:
    import importlib.util

    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise ImportError(
            f"hexdesign.study needs {', '.join(missing)}: pip install 'hexdesign[study]'"
        )


def auto_chunk(remaining: int, workers: int) -> int:
    """Variants per task: about ``IN_FLIGHT`` tasks per worker, 1 to :data:`MAX_CHUNK`.

    >>> auto_chunk(10, 2), auto_chunk(1000, 2), auto_chunk(10**6, 200), auto_chunk(0, 4)
    (1, 42, 256, 1)
    """
    return max(1, min(MAX_CHUNK, math.ceil(remaining / (4 * IN_FLIGHT * max(workers, 1)))))


def study(
    spec: Study | str | os.PathLike[str] | Mapping[str, Any],
    *,
    out: str | os.PathLike[str] | None = None,
    executor: Any = None,
    workers: int | None = None,
    chunk_size: int | None = None,
    progress: Progress | None = None,
) -> Any:
    """Run a design study: every variant's regions, deepest design and criteria.

    Parameters
    ----------
    spec
        A :class:`Study`, a study file (:func:`load_study`) or a study mapping.
    out
        A folder for the table (``results.parquet``, ``results.csv``, see
        :mod:`hexdesign.studies.table`): rows are appended as variants finish, and a
        rerun into the same folder resumes (finished variants are not recomputed).
        None: nothing is written.
    executor
        None: a local pool of ``workers`` processes (default: every core);
        a :class:`concurrent.futures.Executor`; a :class:`dask.distributed.Client`;
        or ``"inline"`` (this process).
    workers
        Processes of the default pool.
    chunk_size
        Variants per task (default: :func:`auto_chunk`).
    progress
        Called as ``progress(done, total)`` at the start and after each finished
        chunk. An exception it raises stops the study: what is finished stays in
        ``out``, and the exception propagates.

    Returns
    -------
    pandas.DataFrame
        One row per variant, sorted by ``variant`` (see
        :mod:`hexdesign.studies.evaluate` for the columns).

    Raises
    ------
    StudyError
        When the study is malformed.
    ResultsMismatchError
        When ``out`` holds another study's results (nothing is written).
    """
    _require("pandas", "pyarrow")
    the_study = as_study(spec)
    if chunk_size is not None and chunk_size < 1:
        raise ValueError(f"chunk_size: expected an integer >= 1, got {chunk_size!r}")
    cols = columns(the_study)
    items = variants(the_study)
    store = None
    rows: list[dict[str, Any]] = []  # kept only without ``out`` (else they are on disk)
    done: set[int] = set()
    if out is not None:
        store = ResultStore(
            out,
            fingerprint=the_study.fingerprint(),
            size=len(items),
            columns=cols,
            name=the_study.name,
        )
        store.check()
        done = store.existing_ids()
    todo = [(i, v) for i, v in enumerate(items) if i not in done]
    total, finished = len(items), len(done)
    if store is not None:
        if not todo and store.complete():
            if progress is not None:
                progress(total, total)
            return store.frame()
        store.open(source=str(Path(the_study.source)))
    if progress is not None:
        progress(finished, total)
    backend = None
    try:
        if todo:
            backend = backend_for(executor, evaluate_chunk, the_study, workers=workers)
            size = chunk_size or auto_chunk(len(todo), backend.workers)
            queue = iter(enumerate(chunks(todo, size)))
            sent: dict[int, list[tuple[int, Any]]] = {}
            limit = IN_FLIGHT * backend.workers

            def fill() -> None:
                while len(sent) < limit:
                    item = next(queue, None)
                    if item is None:
                        return
                    key, chunk = item
                    sent[key] = chunk
                    backend.submit(key, chunk)

            fill()
            while sent:
                for key, result in backend.finished():
                    chunk = sent.pop(key)
                    new = result if isinstance(result, list) else _failed(the_study, chunk, result)
                    finished += len(new)
                    if store is not None:
                        store.add(new)
                    else:
                        rows.extend(new)
                    if progress is not None:
                        progress(finished, total)
                fill()
    finally:
        if backend is not None:
            backend.close()
        if store is not None:
            store.close()
    if store is not None:
        return store.finish()
    return to_frame(rows, cols)


def _failed(
    the_study: Study, chunk: list[tuple[int, Any]], exc: BaseException
) -> list[dict[str, Any]]:
    """Rows for a chunk whose task failed as a whole (its worker died, ...)."""
    return failed_rows(the_study, chunk, f"task failed: {type(exc).__name__}: {exc}")
