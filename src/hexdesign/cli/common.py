"""What every command shares: exit codes, usage errors, loading, output checks, progress.

The CLI is the only part of hexdesign that prints or exits; every command module
in this package has ``register(subparsers)`` and handlers that return an exit
code. Nothing heavy is imported at module level (``hexdesign --help`` stays fast).
"""

from __future__ import annotations

import argparse
import os
import stat
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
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
    "EXIT_PIPE",
    "EXIT_USAGE",
    "MAX_MESSAGE",
    "STDIN",
    "TOLERANCE_HELP",
    "Parser",
    "UsageError",
    "check_outputs",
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

#: Exit code when the reader of standard output closed it (``| head``): 128 + SIGPIPE,
#: as for a program the signal stops; nothing is printed.
EXIT_PIPE = 141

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


#: The name standing for standard input, for the problem and for ``--designs``.
STDIN = "-"


def load_problem_arg(path: str) -> Problem:
    """The problem file of a command; ``-`` reads it from standard input."""
    if path == STDIN:
        from hexdesign.model.loading import load_problem_stream

        return load_problem_stream(sys.stdin.buffer, source="<stdin>")
    from hexdesign.model.loading import example_names, load_problem

    if not Path(path).exists() and path in example_names():
        raise UsageError(
            f"{path}: no such file; '{path}' is the name of a built-in example: write it to a "
            f"file with 'hexdesign examples {path} > {path}.yaml', or run "
            f"'hexdesign demo --example {path}'"
        )
    return load_problem(path)


def check_outputs(
    *,
    inputs: Iterable[str | None] = (),
    files: Mapping[str, str | None] | None = None,
    dirs: Mapping[str, str | None] | None = None,
    folders: Mapping[str, str | None] | None = None,
    dir_accepts: Callable[[str], bool] | None = None,
) -> None:
    """Refuse, before computing (exit 2, nothing written), outputs that would do harm.

    Every command that writes calls this once, with its inputs and its outputs
    (option name to path, None when not given): ``files`` single files, ``dirs``
    folders written whole (replacing an earlier run's, whose file names
    ``dir_accepts``), ``folders`` folders that files are added to. Refused: an output
    on the same file as an input (``region base.yaml --geojson base.yaml``) or a
    folder holding an input, two outputs on one path, an output file that is a
    directory or whose parent is missing or a file, a folder that is a file, and a
    whole folder that would replace files hexdesign did not write. Devices and FIFOs
    are written through, symbolic links followed (``docs/files.md``).
    """
    from hexdesign.outputs.files import (
        OutputError,
        check_output_dir,
        check_output_file,
        check_output_folder,
    )

    given = [(flag, path, "file") for flag, path in (files or {}).items()]
    given += [(flag, path, "dir") for flag, path in (dirs or {}).items()]
    given += [(flag, path, "folder") for flag, path in (folders or {}).items()]
    sources = [p for p in inputs if p is not None and p != STDIN]
    seen: dict[str, str] = {}
    for flag, path, kind in given:
        if path is None:
            continue
        try:
            if kind == "dir":
                check_output_dir(path, accept=dir_accepts)
            elif kind == "folder":
                check_output_folder(path)
            else:
                check_output_file(path)
        except OutputError as exc:
            raise UsageError(str(exc) if flag == path else f"{flag}: {exc}") from None
        key = _identity(path)
        shown = path if flag == path else f"{flag} {path}"
        if key in seen:
            raise UsageError(
                f"{shown}: the same file as {seen[key]}; give each output its own path"
            )
        seen[key] = shown
        for source in sources:
            if _identity(source) == key:
                raise UsageError(f"{shown}: it is the input {source}; it would be overwritten")
            if kind == "dir" and _inside(source, path):
                raise UsageError(f"{shown}: it holds the input {source}; it would be replaced")


def _identity(path: str) -> str:
    """The file a path names: symbolic links followed, hard links seen through."""
    real = os.path.realpath(path)
    try:
        info = os.stat(real)
    except OSError:
        return real
    if stat.S_ISREG(info.st_mode):
        return f"inode:{info.st_dev}:{info.st_ino}"
    return real


def _inside(source: str, folder: str) -> bool:
    real, top = os.path.realpath(source), os.path.realpath(folder)
    return os.path.commonpath([real, top]) == top


def check_writable(*paths: str | None) -> None:
    """Fail before computing (exit 2, nothing written) when an output cannot be written.

    Kept for commands that have no input to compare with; prefer :func:`check_outputs`.
    """
    check_outputs(files={str(path): path for path in paths if path is not None})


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
    """Refuse (exit 2, nothing written) an output folder that cannot be a directory."""
    check_outputs(folders={"--out": path})
    return Path(path)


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
