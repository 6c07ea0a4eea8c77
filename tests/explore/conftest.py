"""Shared set-up of the explorer's tests: the app, a real server, the browser.

The browser tests drive Debian's chromium (``/usr/bin/chromium``) with Playwright for
Python; where either is missing they are skipped with the reason.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import hexdesign


@pytest.fixture
def demo() -> dict[str, Any]:
    """The demo's problem mapping (a fresh copy)."""
    return copy.deepcopy(hexdesign.problem_to_dict(hexdesign.example_problem("demo")))


@pytest.fixture
def out_dir(tmp_path: Path) -> Path:
    return tmp_path / "out"


def _client_class() -> Any:
    """Starlette's TestClient (its notice that httpx2 is preferred to httpx silenced)."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*httpx2.*")
        from starlette.testclient import TestClient
    return TestClient


@pytest.fixture
def client_class() -> Any:
    return _client_class()


@pytest.fixture
def client(out_dir: Path) -> Iterator[Any]:
    from hexdesign.explore.server import create_app

    TestClient = _client_class()

    app = create_app(hexdesign.example_problem("demo"), out_dir)
    with TestClient(app) as c:
        yield c


@pytest.fixture(scope="module")
def live_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("explore-out")


@pytest.fixture(scope="module")
def live_server(live_out: Path) -> Iterator[str]:
    """A real explorer (uvicorn on a free loopback port, in a thread) on the demo."""
    from hexdesign.explore.server import create_app, start_in_thread

    app = create_app(
        hexdesign.example_problem("demo"), live_out, allowed_hosts=["127.0.0.1", "localhost"]
    )
    with start_in_thread(app) as running:
        yield running.url


@pytest.fixture
def page(browser: Any, live_server: str) -> Iterator[Any]:
    context = browser.new_context(viewport={"width": 1440, "height": 900}, accept_downloads=True)
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.goto(live_server)
    pg.wait_for_function("window.__explore && window.__explore.detailsDrawn.gen >= 1")
    yield pg
    context.close()
    assert not errors, f"errors in the page: {errors}"
