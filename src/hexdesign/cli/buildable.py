"""What ``design``, ``demo`` and ``report`` share: the requirements of a buildable design.

The options that set :class:`hexdesign.design.choice.Requirements` and the lines
that say what a chosen design is (tolerance, conditioning, singularity margin,
binding constraint, warnings). Imports nothing heavy at module level.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any, TextIO

from hexdesign.cli.common import UsageError

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.design.choice import DesignChoice, Requirements

__all__ = [
    "add_requirement_args",
    "choice_lines",
    "describe_requirements",
    "requirements_from",
    "unit_suffix",
]


def add_requirement_args(parser: Any) -> None:
    """Add ``--min-tolerance``, ``--max-condition``, ``--length`` and ``--no-buildable``."""
    parser.add_argument(
        "--min-tolerance",
        type=float,
        metavar="T",
        help="smallest tolerance accepted, in length units (default 0.5%% of the window's "
        "larger side)",
    )
    parser.add_argument(
        "--max-condition",
        type=float,
        default=25.0,
        metavar="K",
        help="largest worst condition number accepted (moment columns divided by L; default 25)",
    )
    parser.add_argument(
        "--length",
        type=float,
        metavar="L",
        help="length dividing the Jacobian's moment columns (default (R1 + r1) / 2)",
    )
    parser.add_argument(
        "--no-buildable",
        action="store_true",
        help="choose in the whole inner region: negative radii, any tolerance, near "
        "singularities (the paper's choice; warnings still say what the design is)",
    )


def requirements_from(args: argparse.Namespace) -> Requirements:
    """The requirements the options ask for (exit 2 on a bad value)."""
    from hexdesign.design.choice import Requirements

    if args.no_buildable:
        return Requirements.none()
    for name, value, low in (
        ("--min-tolerance", args.min_tolerance, 0.0),
        ("--max-condition", args.max_condition, 1.0),
        ("--length", args.length, 0.0),
    ):
        if value is not None and not (math.isfinite(value) and value >= low):
            raise UsageError(f"{name}: expected a number >= {low:g}, got {value}")
    if args.length is not None and args.length == 0:
        raise UsageError("--length: expected a length > 0, got 0")
    return Requirements(
        tolerance_floor=args.min_tolerance, max_condition=args.max_condition, length=args.length
    )


def unit_suffix(units: str | None) -> str:
    """``" mm"`` for ``"mm"``, ``""`` for no unit."""
    return f" {units}" if units else ""


def choice_lines(choice: DesignChoice, out: TextIO) -> None:
    """What the chosen design is, or why there is none, one fact a line."""
    u = unit_suffix(choice.problem.units)
    if not choice.found:
        if choice.requirement:
            print(
                f"no design to build: the requirement '{choice.requirement}' empties the choice",
                file=out,
            )
        else:
            print("no design: the allowable region is empty", file=out)
        print(f"  because {choice.empty_reason}", file=out)
        return
    best = choice.parts[0]
    what = "design to build" if choice.buildable else "design (NOT buildable as required)"
    print(f"{what}: R1 = {choice.R1:.6g}{u}, r1 = {choice.r1:.6g}{u}", file=out)
    if any(choice.turned):
        turned = [
            n
            for n, t in zip(
                ("base (alpha + 180)", "platform (beta + 180)"), choice.turned, strict=True
            )
            if t
        ]
        print(
            f"  attachments turned by 180 degrees: {' and '.join(turned)}; the region's design "
            f"is R1 = {best.R1:.6g}, r1 = {best.r1:.6g} (negative radii, the paper's Figure 7 "
            "convention)",
            file=out,
        )
    print(
        f"tolerance: {best.tolerance:.4g}{u}: every design that close meets every requirement "
        f"(R1 and r1 each +-{best.tolerance_each:.4g}{u}; floor {choice.floor:.4g}{u})",
        file=out,
    )
    if math.isfinite(choice.length) or not math.isnan(choice.condition):
        print(
            f"worst condition number: {choice.condition:.3g} (moment columns divided by "
            f"L = {choice.length:.4g}{u}; sampled along the trajectories)",
            file=out,
        )
    if not math.isnan(choice.singularity_margin):
        print(
            f"singularity margin: {choice.singularity_margin:.4g}{u} to the nearest design not "
            "certified singularity-free",
            file=out,
        )
    print(f"binding: {choice.binding}", file=out)
    for note in choice.notes:
        print(f"warning: {note}", file=out)


def describe_requirements(choice: DesignChoice) -> str:
    """One line: the requirements the design was chosen under."""
    req = choice.requirements
    u = unit_suffix(choice.problem.units)
    if not (req.positive or req.singularity_free or req.max_condition):
        return "requirements: none (--no-buildable)"
    kmax = "no bound" if req.max_condition is None else f"<= {req.max_condition:g}"
    return (
        f"requirements: positive radii, tolerance >= {choice.floor:.4g}{u}, certified "
        f"singularity-free, worst condition number {kmax}"
    )
