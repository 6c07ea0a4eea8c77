"""``hexdesign check``: exact verification of one design or a CSV of designs."""

from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from hexdesign.cli.common import (
    EXIT_INVALID,
    EXIT_OK,
    STDIN,
    UsageError,
    check_outputs,
    load_problem_arg,
    progress_bar,
)

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``check`` subcommand."""
    c = subparsers.add_parser("check", help="verify designs exactly against a problem file")
    c.add_argument("problem", help="problem file (YAML or JSON; - reads standard input)")
    c.add_argument("--R1", type=float, help="base radius")
    c.add_argument("--r1", type=float, help="platform radius")
    c.add_argument(
        "--designs",
        metavar="FILE.csv",
        help="CSV with columns R1,r1: many designs (- reads standard input)",
    )
    c.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    c.add_argument("--verbose", "-v", action="store_true", help="list every leg and segment")
    c.add_argument(
        "--singularity",
        action="store_true",
        help="also check that no trajectory meets a singularity (exact)",
    )
    c.set_defaults(handler=_cmd_check)


def _read_designs(path: str) -> NDArray[np.float64]:
    """The designs of a CSV file (``-``: standard input) as an (n, 2) array, all checked.

    Read as a stream into a compact array (16 bytes a design), so that a million
    rows cost little memory; every row is checked before any verdict is printed.
    A UTF-8 byte-order mark (Excel's "CSV UTF-8") is skipped.
    """
    import csv
    import io
    from array import array

    import numpy as np

    try:
        if path == STDIN:
            stream: io.TextIOBase = io.TextIOWrapper(
                sys.stdin.buffer, encoding="utf-8-sig", newline=""
            )
        else:
            stream = open(path, encoding="utf-8-sig", newline="")
    except OSError as exc:
        raise UsageError(f"--designs {path}: cannot read: {exc.strerror or exc}") from None
    shown = "<stdin>" if path == STDIN else path
    values = array("d")
    try:
        with stream:
            rows = csv.reader(stream)
            header = [h.strip() for h in next(rows, [])]
            if not header:
                raise UsageError(f"{shown}: empty file, expected a header line 'R1,r1'")
            if "R1" not in header or "r1" not in header:
                raise UsageError(
                    f"{shown}:1: expected columns R1 and r1 in the header, got {header}"
                )
            i, j = header.index("R1"), header.index("r1")
            for row in rows:
                if not row or all(not c.strip() for c in row):
                    continue
                try:
                    x, y = float(row[i]), float(row[j])
                except (ValueError, IndexError):
                    raise UsageError(
                        f"{shown}:{rows.line_num}: expected two numbers R1, r1, got {row}"
                    ) from None
                if not (abs(x) <= MAX_RADIUS and abs(y) <= MAX_RADIUS):
                    raise UsageError(
                        f"{shown}:{rows.line_num}: expected finite numbers of magnitude at most"
                        f" 1e12, got {row}"
                    )
                values.append(x)
                values.append(y)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise UsageError(f"--designs {shown}: cannot read: {exc}") from None
    if not values:
        raise UsageError(f"{shown}: no designs after the header")
    return np.frombuffer(values, dtype=float).reshape(-1, 2)


#: The largest radius accepted, as for every number of a problem file.
MAX_RADIUS = 1e12


def _radius(flag: str, value: float | None) -> float | None:
    if value is not None and not (math.isfinite(value) and abs(value) <= MAX_RADIUS):
        raise UsageError(
            f"{flag}: expected a finite number of magnitude at most 1e12, got {value:g}"
        )
    return value


def _cmd_check(args: argparse.Namespace) -> int:
    _radius("--R1", args.R1)
    _radius("--r1", args.r1)
    check_outputs(inputs=[args.problem, args.designs])
    if args.designs is not None:
        if args.R1 is not None or args.r1 is not None:
            raise UsageError("check: give either --R1 and --r1, or --designs, not both")
        if args.designs == STDIN and args.problem == STDIN:
            raise UsageError("check: the problem and --designs cannot both be standard input (-)")
        designs = _read_designs(args.designs)
    elif args.R1 is None or args.r1 is None:
        raise UsageError("check: expected --R1 X --r1 Y, or --designs FILE.csv")
    else:
        import numpy as np

        designs = np.array([[args.R1, args.r1]])
    problem = load_problem_arg(args.problem)
    with warnings.catch_warnings():
        # A huge radius overflows to inf: the verdict says so, the warning would not help.
        warnings.simplefilter("ignore", RuntimeWarning)
        return _stream_verdicts(problem, designs, args)


#: Designs checked (and printed) at a time: the memory of a run is that of one chunk.
STREAM_CHUNK = 4096


def _stream_verdicts(problem: Any, designs: NDArray[np.float64], args: argparse.Namespace) -> int:
    """Check and print the designs chunk by chunk (bounded memory, linear time)."""
    from hexdesign.check import check_designs, check_kinds, check_table

    kinds = check_kinds(args.singularity, problem)
    many = args.designs is not None
    detailed = args.verbose or not many
    all_valid = True
    out = sys.stdout
    first = True
    if args.json and many:
        out.write("[")
    with progress_bar(many and len(designs) > STREAM_CHUNK) as progress:
        for start in range(0, len(designs), STREAM_CHUNK):
            chunk = designs[start : start + STREAM_CHUNK]
            if progress is not None:
                progress("checking designs", start, len(designs))
            if args.json or detailed:
                verdicts: Sequence[Any] = check_designs(problem, chunk, kinds=kinds)
            else:
                table = check_table(problem, chunk, kinds=kinds)
                verdicts = [_Row(*row, kinds=table.kinds) for row in zip(
                    table.R1.tolist(), table.r1.tolist(), table.valid.tolist(), table.margin.tolist(),
                    strict=True,
                )]  # fmt: skip
            for v in verdicts:
                all_valid = all_valid and bool(v)
                if args.json:
                    text = json.dumps(_verdict_json(problem, v), indent=2)
                    if many:
                        text = ("\n" if first else ",\n") + textwrap.indent(text, "  ")
                    out.write(text)
                    first = False
                else:
                    _print_verdict(problem, v, detailed, args.verbose)
    if args.json:
        out.write(("\n]\n" if not first else "]\n") if many else "\n")
    return EXIT_OK if all_valid else EXIT_INVALID


@dataclass(frozen=True)
class _Row:
    """One design of :func:`hexdesign.check.check_table`, read as :func:`_print_verdict` reads a verdict."""

    R1: float
    r1: float
    valid: bool
    margin: float
    kinds: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return self.valid

    def reasons(self) -> list[str]:  # pragma: no cover - only the detailed output lists them
        return []


#: The unit of each kind's margins, for people (length kinds take the problem's unit).
_KIND_UNITS = {"joints": "deg", "singularity": "(normalised det J)"}


def _unit(problem: Any, kind: str) -> str:
    if kind in _KIND_UNITS:
        return _KIND_UNITS[kind]
    return problem.units or "length units"


def _position(problem: Any, item: Any, lam: float) -> tuple[float, float, float]:
    """The platform centre at ``lam`` on the item's segment, base frame."""
    path = problem.trajectories[item.trajectory].path
    m1 = path[item.segment]
    m2 = path[item.segment + 1] if item.segment + 1 < len(path) else m1
    return tuple(a + lam * (b - a) for a, b in zip(m1, m2, strict=True))


def _pose(pose: tuple[float, ...]) -> str:
    """``(t_x, t_y, t_z, u, v, w) = (...)`` (angles in degrees), or ``lambda = ...``."""
    if len(pose) == 1:
        return f"lambda = {pose[0]:.6g}"
    return "(t_x, t_y, t_z, u, v, w) = (" + ", ".join(f"{c:.4g}" for c in pose) + ")"


def _xyz(p: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{c:.4g}" for c in p) + ")"


def _legs(item: Any) -> str:
    if len(item.legs) > 2 and list(item.legs) == list(range(1, len(item.legs) + 1)):
        return f"1-{len(item.legs)}"
    return " and ".join(str(leg) for leg in item.legs)


def _where(item: Any) -> str:
    """``"leg 3 on trajectory 'sweep' (segment 1)"``: names and 1-based numbers."""
    legs = _legs(item)
    which = "leg" if len(item.legs) == 1 else "legs"
    if getattr(item, "motion", ""):
        return f"{which} {legs} over {item.motion}"
    name = repr(item.trajectory_name) if item.trajectory_name else str(item.trajectory + 1)
    return f"{which} {legs} on trajectory {name} (segment {item.segment + 1})"


def _print_verdict(problem: Any, v: Any, detailed: bool, table: bool) -> None:
    u = f" {problem.units}" if problem.units else ""
    state = "VALID" if v else "INVALID"
    kinds = ", ".join(v.kinds) or "none"
    print(f"R1 = {v.R1:.6g}{u}, r1 = {v.r1:.6g}{u}: {state} (kinds checked: {kinds})")
    if not detailed:
        return
    for note in _radius_notes(v):
        print(f"  note: {note}")
    for kind in v.kinds:
        items = [item for item in v.items if item.kind == kind]
        if not items:
            continue
        worst = min(items, key=lambda item: item.margin)
        unit = _unit(problem, kind)
        print(
            f"  {kind}: worst margin {worst.margin:.4g} {unit}: {worst.constraint} of "
            f"{_where(worst)}, {worst.quantity} {worst.value:.6g} against {worst.limit:.6g} "
            f"{unit}, at (x, y, z) = {_xyz(worst.where.point)}"
        )
    for item in v.failures:
        unit = _unit(problem, item.kind)
        relation = ">" if item.bound == "upper" else "<"
        if getattr(item, "motion", ""):  # a turning motion: the witness pose
            spans = f"at the pose {_pose(item.pose)}, (x, y, z) = {_xyz(item.where.point)}"
        else:
            spans = "; ".join(
                f"for lambda in [{lo:.4g}, {hi:.4g}], from (x, y, z) = "
                f"{_xyz(_position(problem, item, lo))} to {_xyz(_position(problem, item, hi))}"
                for lo, hi in item.failing
            )
        print(
            f"  FAILS: {item.constraint} of {_where(item)}: {item.quantity} {item.value:.6g} "
            f"{relation} {item.limit:.6g} {unit}" + (f", {spans}" if spans else "")
        )
    if table:
        _print_table(problem, v)


def _radius_notes(v: Any) -> list[str]:
    """What a design of non-positive radii is, in words."""
    notes = []
    turned = [
        f"{name} -> {-value:.6g} with {angle} + 180"
        for name, value, angle in (("R1", v.R1, "alpha"), ("r1", v.r1, "beta"))
        if value < 0
    ]
    if turned:
        notes.append(
            "negative radii are the paper's Figure 7 convention: this robot is built as "
            + " and ".join(turned)
            + " (every attachment turned by 180 degrees)"
        )
    if v.R1 == 0 or v.r1 == 0:
        notes.append("a radius of 0 puts every leg through one point: singular throughout")
    return notes


def _print_table(problem: Any, v: Any) -> None:
    """Every item: one row per kind, constraint, leg(s) and segment."""
    header = ("kind", "constraint", "legs", "trajectory", "segment", "worst", "limit", "margin", "")
    rows = []
    for item in v.items:
        name = item.trajectory_name or str(item.trajectory + 1)
        rows.append(
            (
                item.kind,
                item.constraint,
                _legs(item),
                name,
                str(item.segment + 1),
                f"{item.value:.6g}",
                f"{item.limit:.6g}",
                f"{item.margin:.4g}",
                "ok" if item.ok else "FAILS",
            )
        )
    widths = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(header)]
    units = {kind: _unit(problem, kind) for kind in v.kinds}
    print(
        "  per leg and segment (values and margins in "
        + ", ".join(f"{kind}: {unit}" for kind, unit in units.items())
        + "):"
    )
    for row in (header, *rows):
        print("    " + "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())


def _verdict_json(problem: Any, v: Any) -> dict[str, Any]:
    """The verdict's mapping, numbers for people 1-based: trajectories and segments count
    from 1, and each failing lambda interval gets the positions where it starts and ends."""
    data: dict[str, Any] = v.to_dict()
    data["units"] = problem.units
    for item, entry in zip(v.items, data["items"], strict=True):
        entry["trajectory"] = item.trajectory + 1
        entry["segment"] = item.segment + 1
        entry["failing_positions"] = [
            [list(_position(problem, item, lo)), list(_position(problem, item, hi))]
            for lo, hi in item.failing
        ]
    return data
