"""Independent pieces of work spread over threads.

GEOS (through shapely 2) and numpy release the GIL in their vectorised calls, so
the polygons of independent chunks (of sample poses, of legs) are drawn at once on
as many cores. Each call starts its own pool and joins it before it returns: no
thread outlives the call (nothing idle is left in a process that forks later).

The number of threads is the environment variable ``HEXDESIGN_THREADS`` (a whole
number, 1 for none), by default the cores this process may use, at most
:data:`MAX_DEFAULT`. The results never depend on it: every piece is computed
alone and they are put together in their given order.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

from hexdesign.model.errors import HexdesignError

__all__ = ["ENV", "MAX_DEFAULT", "thread_count", "thread_map"]

#: The environment variable that sets the number of threads.
ENV = "HEXDESIGN_THREADS"

#: The most threads used by default.
MAX_DEFAULT = 4

T = TypeVar("T")
R = TypeVar("R")


def thread_count() -> int:
    """The threads to use: ``HEXDESIGN_THREADS``, or the cores (at most :data:`MAX_DEFAULT`)."""
    raw = os.environ.get(ENV, "").strip()
    if raw:
        try:
            n = int(raw)
        except ValueError:
            raise HexdesignError(f"{ENV}={raw!r}: give a whole number of threads") from None
        if n < 1:
            raise HexdesignError(f"{ENV}={raw!r}: give at least 1 thread")
        return n
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(cores or 1, MAX_DEFAULT))


def thread_map(
    fn: Callable[[T], R], items: Sequence[T], *, cost: Sequence[float] | None = None
) -> list[R]:
    """``[fn(x) for x in items]``, spread over :func:`thread_count` threads.

    ``cost``, optional: each item's expected work; the costly ones start first
    (the threads then finish together). The results are in the order of ``items``.
    """
    n = min(thread_count(), len(items))
    if n <= 1:
        return [fn(x) for x in items]
    order = list(range(len(items)))
    if cost is not None:
        order.sort(key=lambda k: -cost[k])
    out: list[R | None] = [None] * len(items)
    with ThreadPoolExecutor(n, thread_name_prefix="hexdesign") as pool:
        for k, result in zip(order, pool.map(lambda k: fn(items[k]), order), strict=True):
            out[k] = result
    return out  # type: ignore[return-value]
