"""Shared test set-up: headless matplotlib, the slow flag, hypothesis profiles.

* ``pytest --run-slow`` also runs the tests marked ``slow`` (long property runs).
* ``HYPOTHESIS_PROFILE=long pytest`` multiplies every property's examples (see docs/testing.md).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib
import pytest
from benchmarks.explore import CHROMIUM, CHROMIUM_ARGS
from hypothesis import settings

matplotlib.use("Agg")

settings.register_profile("default", deadline=None, print_blob=True)
settings.register_profile("long", deadline=None, print_blob=True, max_examples=2000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

DATA = Path(__file__).parent / "data"
BAD = Path(__file__).parent / "bad"
EXAMPLES = Path(__file__).parents[1] / "src" / "hexdesign" / "examples"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--run-slow", action="store_true", help="run the slow property runs too")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def examples_dir() -> Path:
    return EXAMPLES


# --------------------------------------------------------------------------- a real browser
# One chromium for the whole session, shared by every browser test (the explorer's page,
# the study report): Playwright's sync API cannot start twice in one process.

# Debian's chromium and its headless flags: benchmarks.explore's (CHROMIUM, CHROMIUM_ARGS).


def _browser_skip_reason() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright for Python is not installed (pip install -e '.[test]')"
    if shutil.which(CHROMIUM) is None and not Path(CHROMIUM).exists():
        return f"no chromium at {CHROMIUM} (apt-get install chromium; .ci/run does)"
    return None


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    reason = _browser_skip_reason()
    if reason:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()
