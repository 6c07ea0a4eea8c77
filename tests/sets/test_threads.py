"""The work spread over threads: the same answers whatever the number of threads."""

from __future__ import annotations

import threading

import pytest

from hexdesign.model.errors import HexdesignError
from hexdesign.sets import threads


def test_results_keep_the_order_of_the_items(monkeypatch) -> None:
    monkeypatch.setenv(threads.ENV, "3")
    seen: set[str] = set()

    def work(x: int) -> int:
        seen.add(threading.current_thread().name)
        return x * x

    items = list(range(40))
    assert threads.thread_map(work, items, cost=items) == [x * x for x in items]
    assert all(name.startswith("hexdesign") for name in seen)
    # the pool is joined before the call returns
    assert not any(t.name.startswith("hexdesign") for t in threading.enumerate())


def test_one_thread_runs_in_the_caller(monkeypatch) -> None:
    monkeypatch.setenv(threads.ENV, "1")
    names = threads.thread_map(lambda _: threading.current_thread().name, [0, 1, 2])
    assert names == [threading.current_thread().name] * 3


@pytest.mark.parametrize("raw", ["two", "0", "-1", "1.5"])
def test_a_bad_thread_count_is_refused(monkeypatch, raw) -> None:
    monkeypatch.setenv(threads.ENV, raw)
    with pytest.raises(HexdesignError, match=threads.ENV):
        threads.thread_count()


@pytest.mark.parametrize(("cores", "expected"), [(1, 1), (2, 2), (3, 3), (16, 4)])
def test_the_default_is_the_cores_at_most_four(monkeypatch, cores, expected) -> None:
    monkeypatch.delenv(threads.ENV, raising=False)
    monkeypatch.setattr(threads.os, "sched_getaffinity", lambda pid: set(range(cores)))
    assert threads.thread_count() == expected
