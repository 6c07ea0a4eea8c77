"""Shared set-up of the study tests: small studies, a process pool, a Dask cluster.

The Dask cluster is real (``LocalCluster`` with two worker processes, one thread
each, no dashboard), started once per session when a test asks for it.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
from collections.abc import Iterator
from typing import Any

import pytest
from study_helpers import small_study, start_cluster

import hexdesign

pytest.importorskip("pandas")
pytest.importorskip("pyarrow")


@pytest.fixture(scope="session")
def pool() -> Iterator[cf.ProcessPoolExecutor]:
    """Two local worker processes, shared (a pool the caller owns)."""
    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("forkserver")) as ex:
        yield ex


@pytest.fixture(scope="session")
def inline_table() -> Any:
    """The small study's table, computed in this process (the reference)."""
    return hexdesign.study(small_study(), executor="inline")


@pytest.fixture(scope="session")
def dask_client() -> Iterator[Any]:
    from distributed import Client

    cluster = start_cluster()
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()
