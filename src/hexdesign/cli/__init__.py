"""The ``hexdesign`` command: a thin layer over the library.

The only package that prints or exits. Results go to stdout, diagnostics to
stderr. Exit codes (a stable contract): 0 success, 1 a design that fails
``check``, 2 bad input or usage.

One module per command (``region``, ``check``, ...), each with
``register(subparsers)``; :data:`COMMAND_MODULES` lists them in the order of
``hexdesign --help``. Heavy imports (numpy, shapely, scipy, matplotlib) happen
inside the handlers, so that ``hexdesign --help`` starts fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Callable, Sequence

from hexdesign.cli.common import (
    EXIT_BUG,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_PIPE,
    EXIT_USAGE,
    Parser,
    UsageError,
    print_error,
)

__all__ = ["COMMAND_MODULES", "EXIT_INVALID", "EXIT_OK", "EXIT_USAGE", "UsageError", "main"]

#: The command modules, in the order of ``hexdesign --help``: one per command, each
#: with ``register(subparsers)``. The explorer sits above the CLI (it is an app of its
#: own), so its command module lives in its package and is found here by name.
COMMAND_MODULES: tuple[str, ...] = (
    "hexdesign.cli.region",
    "hexdesign.cli.check",
    "hexdesign.cli.figure3",
    "hexdesign.cli.demo",
    "hexdesign.cli.examples",
    "hexdesign.cli.design",
    "hexdesign.cli.report",
    "hexdesign.cli.figures",
    "hexdesign.cli.optimize",
    "hexdesign.cli.study",
    "hexdesign.explore.command",
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command of :data:`COMMAND_MODULES`."""
    from hexdesign import __version__

    p = Parser(
        prog="hexdesign",
        description="Exact allowable regions of the base and platform radii (R1, r1) of a "
        "Gough-Stewart platform that must follow given trajectories.",
        epilog="Exit codes: 0 success, 1 a design fails 'check', 2 bad input or usage.",
    )
    p.add_argument("--version", action="version", version=f"hexdesign {__version__}")
    p.add_argument("--debug", action="store_true", help="show a traceback on errors")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (the console script exits with it)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    try:
        parser = build_parser()
        args = parser.parse_args(args_list)
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        handler: Callable[[argparse.Namespace], int] = args.handler
        return handler(args)
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0)
    except BrokenPipeError:
        # The reader left (`hexdesign design p.yaml | head`): no message, and no
        # second error when Python flushes stdout at exit; the code a program
        # stopped by SIGPIPE has.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
        except (OSError, ValueError):  # a stdout with no descriptor (io.UnsupportedOperation)
            pass
        return EXIT_PIPE
    except UsageError as exc:
        print_error(str(exc), debug)
        return EXIT_USAGE
    except Exception as exc:
        from hexdesign.model.errors import HexdesignError

        if isinstance(exc, HexdesignError | OSError):
            print_error(str(exc), debug)
            return EXIT_USAGE
        print_error(
            f"internal error: {type(exc).__name__}: {exc} (please report it; --debug shows where)",
            debug,
        )
        return EXIT_BUG
