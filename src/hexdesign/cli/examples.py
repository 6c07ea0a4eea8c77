"""``hexdesign examples``: list the built-in examples, or print one."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from hexdesign.cli.common import (
    EXIT_OK,
    UsageError,
)

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``examples`` subcommand."""
    e = subparsers.add_parser("examples", help="list the built-in examples, or print one")
    e.add_argument("name", nargs="?", help="print this example's problem file")
    e.set_defaults(handler=_cmd_examples)


def _cmd_examples(args: argparse.Namespace) -> int:
    from importlib import resources

    from hexdesign.model.loading import example_names

    names = example_names()
    if args.name is None:
        for name in names:
            print(name)
        return EXIT_OK
    if args.name not in names:
        raise UsageError(f"unknown example {args.name!r}; expected one of {names}")
    print(
        (resources.files("hexdesign") / "examples" / f"{args.name}.yaml").read_text(
            encoding="utf-8"
        ),
        end="",
    )
    return EXIT_OK
