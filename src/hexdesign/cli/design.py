"""``hexdesign design``: the design deepest inside the allowable region, with its tolerance.

Exit codes: 0 a verified design exists, 1 the region is empty (no design), 2 bad
input, 3 the chosen design failed its verification (a bug: reported on stderr).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Any

from hexdesign.cli.buildable import (
    add_requirement_args,
    choice_lines,
    describe_requirements,
    requirements_from,
)
from hexdesign.cli.common import (
    EXIT_BUG,
    EXIT_INVALID,
    EXIT_OK,
    TOLERANCE_HELP,
    check_outputs,
    load_problem_arg,
    progress_bar,
    tolerance_arg,
)

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.design.choice import DesignChoice

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``design`` subcommand."""
    d = subparsers.add_parser(
        "design",
        help="choose the design to build: deepest inside the allowable region, buildable",
        description="Choose the design (R1, r1) deepest inside the inner allowable region "
        "among the buildable ones (positive radii, a tolerance of at least 0.5%% of the "
        "window, certified singularity-free, worst condition number <= 25): the centre of "
        "their largest inscribed circle, whose radius is the manufacturing tolerance. The "
        "design is verified by 'check'. Exit 0: a verified design; 1: no design (the region "
        "is empty, or no design meets the requirements); 2: bad input; 3: the verification "
        "failed (a bug, please report it).",
    )
    d.add_argument("problem", help="problem file (YAML or JSON)")
    d.add_argument("--json", action="store_true", help="print the result as JSON")
    d.add_argument("--tolerance", type=float, default=None, help=TOLERANCE_HELP)
    add_requirement_args(d)
    d.set_defaults(handler=_cmd_design)


def _cmd_design(args: argparse.Namespace) -> int:
    tolerance = tolerance_arg(args.tolerance)
    requirements = requirements_from(args)
    import warnings

    from hexdesign.design.choice import best_design

    check_outputs(inputs=[args.problem])
    problem = load_problem_arg(args.problem)
    with progress_bar(not args.json) as progress, warnings.catch_warnings():
        # The failure is reported below, on stderr and in the exit code.
        warnings.simplefilter("ignore", RuntimeWarning)
        if progress is not None:
            progress("regions, singularity-free region, conditioning", 0, 1)
        choice = best_design(problem, tolerance=tolerance, requirements=requirements)
    if args.json:
        print(json.dumps(choice.to_dict(), indent=2, allow_nan=False))
    else:
        _print_choice(choice)
    return _design_exit(choice)


def _design_exit(choice: DesignChoice) -> int:
    if not choice.found:
        return EXIT_INVALID
    if not choice.verified:
        print(
            "hexdesign: error: BUG: a design inside the inner allowable region fails the "
            "independent check; please report it with the problem file:",
            file=sys.stderr,
        )
        for line in choice.reasons():
            print(f"  {line}", file=sys.stderr)
        return EXIT_BUG
    return EXIT_OK


def _print_choice(choice: DesignChoice) -> None:
    regions = choice.regions
    print(f"problem: {regions.problem.name or regions.problem.source}")
    print(describe_requirements(choice))
    choice_lines(choice, sys.stdout)
    if not choice.parts:
        return
    u = f" {choice.problem.units}^2" if choice.problem.units else ""
    n = len(choice.parts)
    print(
        f"region:    inner bound, area {regions.area:.6g}{u}, boundary error <= "
        f"{regions.error_bound:.2g}; chosen among {n} part{'s' if n > 1 else ''} that meet "
        "the requirements"
    )
    if n > 1:
        print("parts (best first):")
        for k, part in enumerate(choice.parts, start=1):
            state = "valid" if part.verified else "INVALID"
            print(
                f"  {k}. R1 = {part.R1:.6g}, r1 = {part.r1:.6g}, tolerance {part.tolerance:.4g}, "
                f"area {part.area:.4g}: {state}"
            )
    verdict = choice.verdict
    assert verdict is not None
    state = "VALID" if verdict else "INVALID"
    kinds = ", ".join(verdict.kinds) or "none"
    print(
        f"verification (check, independent of the regions): {state}, worst margin "
        f"{verdict.margin:.4g} (kinds checked: {kinds})"
    )
    circle = choice.circle
    if circle is not None:
        state = "all valid" if circle.valid else "SOME INVALID"
        print(
            f"  tolerance circle: {circle.points} points checked, {state} "
            f"(worst margin {circle.margin:.4g})"
        )
    if choice.built_verdict is not None:
        state = "VALID" if choice.built_verdict else "INVALID"
        print(f"  the design with turned attachments, checked as built: {state}")
    missing = [k for k in choice.kinds_modelled if k not in choice.kinds_verified]
    if missing:
        print(f"  not independently verified: {', '.join(missing)} (check does not check them)")
