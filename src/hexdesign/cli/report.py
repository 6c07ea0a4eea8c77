"""``hexdesign report``: the HTML report, its figures and report.json.

Exit codes: 0 the report was written (also for an empty region: the report says
why), 1 the report was written but no design meets the requirements (it says
which requirement, by how much), 2 bad input (nothing written), 3 a verification failure
(the report is written and says so).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexdesign.cli.buildable import add_requirement_args, choice_lines, requirements_from
from hexdesign.cli.common import (
    EXIT_BUG,
    EXIT_INVALID,
    EXIT_OK,
    TOLERANCE_HELP,
    UsageError,
    check_outputs,
    load_problem_arg,
    progress_bar,
    tolerance_arg,
    use_agg,
)

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``report`` subcommand."""
    r = subparsers.add_parser(
        "report",
        help="write an HTML report (regions, design, verification, workspace, figures)",
        description="Write DIR/report.html (self-contained: images embedded, no network), "
        "every figure as PNG and SVG, and the numbers as DIR/report.json.",
    )
    r.add_argument("problem", help="problem file (YAML or JSON)")
    r.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    r.add_argument("--tolerance", type=float, default=None, help=TOLERANCE_HELP)
    r.add_argument("--leg", type=int, default=1, help="leg of the Figure 3 panel, 1-based")
    r.add_argument("--json", action="store_true", help="print report.json to stdout too")
    add_requirement_args(r)
    r.set_defaults(handler=_cmd_report)


def _cmd_report(args: argparse.Namespace) -> int:
    tolerance = tolerance_arg(args.tolerance)
    from hexdesign.outputs.report import is_report_file

    check_outputs(inputs=[args.problem], dirs={"--out": args.out}, dir_accepts=is_report_file)
    out = Path(args.out)
    problem = load_problem_arg(args.problem)
    if not 1 <= args.leg <= len(problem.legs):
        raise UsageError(f"--leg: expected 1 to {len(problem.legs)}, got {args.leg}")
    use_agg()
    import warnings

    from hexdesign.outputs.report import make_report, write_report

    with progress_bar(not args.json) as progress, warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        report = make_report(
            problem,
            tolerance=tolerance,
            leg=args.leg - 1,
            progress=progress,
            requirements=requirements_from(args),
        )
    written = write_report(report, out)
    design = report.data["design"]
    if args.json:
        print(report.to_json(), end="")
    else:
        if report.choice is not None:
            choice_lines(report.choice, sys.stdout)
        if design["found"]:
            print("  " + ("verified by check" if design["verified"] else "VERIFICATION FAILED"))
        print(f"wrote {', '.join(str(p.name) for p in written)} in {out}")
    if design["found"] and not design["verified"]:
        print(
            "hexdesign: error: BUG: the chosen design fails the independent check (see the report)",
            file=sys.stderr,
        )
        return EXIT_BUG
    return EXIT_INVALID if design["requirement"] else EXIT_OK
