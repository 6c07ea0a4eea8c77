"""What every command shares: exit codes, usage errors, loading, output checks, progress.

The CLI is the only part of hexdesign that prints or exits; every command module
in this package has ``register(subparsers)`` and handlers that return an exit
code. Nothing heavy is imported at module level (``hexdesign --help`` stays fast).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.model.problem import Problem

__all__ = [
    "DEMO_EXAMPLE",
    "EXIT_BUG",
    "EXIT_INVALID",
    "EXIT_OK",
    "EXIT_USAGE",
    "MAX_MESSAGE",
    "TOLERANCE_HELP",
    "Parser",
    "UsageError",
    "check_plot_suffix",
    "check_writable",
    "load_problem_arg",
    "one_screen",
    "out_dir",
    "print_error",
    "progress_bar",
    "tolerance_arg",
    "use_agg",
]

#: Exit codes (a stable contract): 0 success, 1 a design that fails ``check``,
#: 2 bad input or usage.
EXIT_OK, EXIT_INVALID, EXIT_USAGE = 0, 1, 2

#: Exit code when a chosen design fails its independent check (a bug in hexdesign),
#: or an internal error.
EXIT_BUG = 3

DEMO_EXAMPLE = "demo"

TOLERANCE_HELP = "boundary error relative to the window size (default 1e-5)"

#: Diagnostics stay on one screen: one line of at most this many characters (ten
#: lines of a 100-column terminal; the traceback that --debug adds is not counted).
MAX_MESSAGE = 1000


class UsageError(Exception):
    """Bad command-line input (exit 2)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors raise :class:`UsageError` (exit 2, one screen)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message}")


def print_error(message: str, debug: bool) -> None:
    """``hexdesign: error: message`` on stderr, on one screen; the traceback with ``debug``."""
    if debug:
        import traceback

        traceback.print_exc()
    print(one_screen(f"hexdesign: error: {message}"), file=sys.stderr)


def one_screen(message: str) -> str:
    """``message`` on one line, control characters escaped, its middle cut if too long.

    Messages quote the user's input (file names, keys, values): a newline, a terminal
    escape or a megabyte of it must not reach the terminal as it is.
    """
    if not message.isprintable():
        message = "".join(c if c.isprintable() else repr(c)[1:-1] for c in message)
    if len(message) > MAX_MESSAGE:
        head, tail = 2 * MAX_MESSAGE // 3, MAX_MESSAGE // 3 - 5
        message = f"{message[:head]} ... {message[-tail:]}"
    return message


def load_problem_arg(path: str) -> Problem:
    """The problem file a command was given (:func:`hexdesign.load_problem`)."""
    from hexdesign.model.loading import load_problem

    return load_problem(path)


def check_writable(*paths: str | None) -> None:
    """Fail before computing (exit 2, nothing written) when an output cannot be written."""
    for path in paths:
        if path is None:
            continue
        parent = Path(path).resolve().parent
        if not parent.is_dir():
            raise UsageError(f"cannot write {path}: directory {parent} does not exist")
        if Path(path).is_dir():
            raise UsageError(f"cannot write {path}: it is a directory")


def check_plot_suffix(path: str | None) -> None:
    """Refuse a figure file name matplotlib would not know how to write (exit 2)."""
    if path is not None and Path(path).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise UsageError(f"--plot {path}: expected a .png, .svg or .pdf file name")


def use_agg() -> None:
    """Draw without a display (matplotlib's Agg backend), before pyplot is imported."""
    import matplotlib

    matplotlib.use("Agg")


def tolerance_arg(value: float | None) -> float | None:
    """``--tolerance``, checked: a boundary error in (0, 0.1) of the window, or None."""
    if value is not None and not (0 < value < 0.1):
        raise UsageError(f"--tolerance: expected a number in (0, 0.1), got {value}")
    return value


def out_dir(path: str) -> Path:
    """Refuse (exit 2, nothing written) an output that cannot be a directory."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    parent = out.resolve().parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise UsageError(f"--out {out}: {probe} is not a directory")
    return out


@contextmanager
def progress_bar(enabled: bool) -> Iterator[Callable[[str, int, int], None] | None]:
    """A rich progress bar on stderr, only when ``enabled`` and stderr is a terminal."""
    if not (enabled and sys.stderr.isatty()):
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        task = bar.add_task("starting", total=None)

        def advance(description: str, step: int, total: int) -> None:
            bar.update(task, description=description, completed=step, total=total)

        yield advance
        bar.update(task, completed=bar.tasks[0].total or 0)
