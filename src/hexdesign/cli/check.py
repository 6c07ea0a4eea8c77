"""``hexdesign check``: exact verification of one design or a CSV of designs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexdesign.cli.common import (
    EXIT_INVALID,
    EXIT_OK,
    UsageError,
    load_problem_arg,
)

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``check`` subcommand."""
    c = subparsers.add_parser("check", help="verify designs exactly against a problem file")
    c.add_argument("problem", help="problem file (YAML or JSON)")
    c.add_argument("--R1", type=float, help="base radius")
    c.add_argument("--r1", type=float, help="platform radius")
    c.add_argument("--designs", metavar="FILE.csv", help="CSV with columns R1,r1: many designs")
    c.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    c.add_argument("--verbose", "-v", action="store_true", help="list every leg and segment")
    c.add_argument(
        "--singularity",
        action="store_true",
        help="also check that no trajectory meets a singularity (exact)",
    )
    c.set_defaults(handler=_cmd_check)


def _read_designs(path: str) -> list[tuple[float, float]]:
    import csv
    import math

    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"--designs {path}: cannot read: {exc}") from None
    rows = list(csv.reader(text.splitlines()))
    if not rows:
        raise UsageError(f"{path}: empty file, expected a header line 'R1,r1'")
    header = [h.strip() for h in rows[0]]
    if "R1" not in header or "r1" not in header:
        raise UsageError(f"{path}:1: expected columns R1 and r1 in the header, got {header}")
    i, j = header.index("R1"), header.index("r1")
    designs = []
    for n, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            x, y = float(row[i]), float(row[j])
        except (ValueError, IndexError):
            raise UsageError(f"{path}:{n}: expected two numbers R1, r1, got {row}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise UsageError(f"{path}:{n}: expected finite numbers, got {row}")
        designs.append((x, y))
    if not designs:
        raise UsageError(f"{path}: no designs after the header")
    return designs


def _cmd_check(args: argparse.Namespace) -> int:
    if args.designs is not None:
        if args.R1 is not None or args.r1 is not None:
            raise UsageError("check: give either --R1 and --r1, or --designs, not both")
        designs = _read_designs(args.designs)
    elif args.R1 is None or args.r1 is None:
        raise UsageError("check: expected --R1 X --r1 Y, or --designs FILE.csv")
    else:
        designs = [(args.R1, args.r1)]
    from hexdesign.check import check_designs, check_kinds

    problem = load_problem_arg(args.problem)
    verdicts = check_designs(problem, designs, kinds=check_kinds(args.singularity, problem))
    if args.json:
        payload: Any = [v.to_dict() for v in verdicts]
        if args.designs is None:
            payload = payload[0]
        print(json.dumps(payload, indent=2))
    else:
        for v in verdicts:
            _print_verdict(v, args.verbose or len(verdicts) == 1)
    return EXIT_OK if all(verdicts) else EXIT_INVALID


def _print_verdict(v: Any, detailed: bool) -> None:
    state = "VALID" if v else "INVALID"
    print(f"R1 = {v.R1:.6g}, r1 = {v.r1:.6g}: {state} (worst margin {v.margin:.4g})")
    if not detailed:
        return
    for line in v.reasons():
        print(f"  {line}")
