"""``hexdesign demo``: run on a built-in example, no file needed."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexdesign.cli.buildable import add_requirement_args, choice_lines, requirements_from
from hexdesign.cli.common import (
    DEMO_EXAMPLE,
    EXIT_INVALID,
    EXIT_OK,
    UsageError,
    check_outputs,
    progress_bar,
)
from hexdesign.cli.region import print_summary, write_region_outputs

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``demo`` subcommand."""
    d = subparsers.add_parser("demo", help="run on a built-in example, no file needed")
    d.add_argument(
        "--out",
        default="hexdesign-demo",
        metavar="DIR",
        help="where to write (default ./hexdesign-demo)",
    )
    d.add_argument("--example", default=DEMO_EXAMPLE, help="built-in example name (see 'examples')")
    add_requirement_args(d)
    d.set_defaults(handler=_cmd_demo)


def _cmd_demo(args: argparse.Namespace) -> int:
    from hexdesign.model.loading import example_names, example_problem

    if args.example not in example_names():
        raise UsageError(
            f"--example: unknown example {args.example!r}; expected one of {example_names()}"
        )
    check_outputs(folders={"--out": args.out})
    out = Path(args.out)
    from hexdesign.regions import allowable_region

    problem = example_problem(args.example)
    with progress_bar(True) as progress:
        if progress is not None:
            progress("allowable regions", 0, 2)
        regions = allowable_region(problem)
        out.mkdir(parents=True, exist_ok=True)
        geojson, plot = out / "regions.geojson", out / "regions.png"
        write_region_outputs(regions, str(geojson), str(plot))
        choice = None
        if regions:
            from hexdesign.design.choice import best_design

            if progress is not None:
                progress("the design to build", 1, 2)
            choice = best_design(problem, requirements=requirements_from(args))
    print_summary(regions, sys.stdout)
    status = EXIT_OK
    if choice is not None:
        choice_lines(choice, sys.stdout)
        if choice.found:
            state = "verified by check" if choice.verified else "FAILED the check (a bug)"
            print(f"  {state}")
        else:
            status = EXIT_INVALID
    print(f"wrote {geojson} and {plot}")
    return status
