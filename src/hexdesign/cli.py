"""The ``hexdesign`` command: a thin layer over the library.

The only module that prints or exits.  Results go to stdout, diagnostics to
stderr.  Exit codes (a stable contract): 0 success, 1 a design that fails
``check``, 2 bad input or usage.

Heavy imports (numpy, shapely, scipy, matplotlib) happen inside the handlers,
so that ``hexdesign --help`` starts fast.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:  # pragma: no cover
    from .problem import Problem
    from .regions import Regions

__all__ = ["main"]

EXIT_OK, EXIT_INVALID, EXIT_USAGE = 0, 1, 2

DEMO_EXAMPLE = "demo"

#: Modules that add subcommands: each has ``register(subparsers)`` and imports
#: nothing heavy at module level (``hexdesign --help`` must stay fast).
_COMMAND_MODULES: tuple[str, ...] = ("cli_design", "cli_optimize", "cli_study")


class UsageError(Exception):
    """Bad command-line input (exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message}")


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(
        prog="hexdesign",
        description="Exact allowable regions of the base and platform radii (R1, r1) of a "
        "Gough-Stewart platform that must follow given trajectories.",
        epilog="Exit codes: 0 success, 1 a design fails 'check', 2 bad input or usage.",
    )
    p.add_argument("--version", action="version", version=f"hexdesign {__version__}")
    p.add_argument("--debug", action="store_true", help="show a traceback on errors")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    r = sub.add_parser("region", help="compute the allowable regions of a problem file")
    r.add_argument("problem", help="problem file (YAML or JSON)")
    r.add_argument("--geojson", metavar="FILE", help="write the regions as GeoJSON")
    r.add_argument("--plot", metavar="FILE", help="draw the regions (.png, .svg or .pdf)")
    r.add_argument("--json", action="store_true", help="print the summary as JSON")
    r.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help="boundary error relative to the window size (default 1e-5)",
    )
    r.add_argument(
        "--bounds",
        action="store_true",
        help="also compute the guaranteed inner and outer bounds (GeoJSON features "
        "with 'bound', and their Hausdorff gap in the summary)",
    )
    r.set_defaults(handler=_cmd_region)

    c = sub.add_parser("check", help="verify designs exactly against a problem file")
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

    f = sub.add_parser("figure3", help="draw the paper's Figure 3 for one leg and segment")
    f.add_argument("problem", help="problem file (YAML or JSON)")
    f.add_argument("--leg", type=int, default=1, help="leg number, 1-based (default 1)")
    f.add_argument(
        "--trajectory", type=int, default=0, help="trajectory index, 0-based (default 0)"
    )
    f.add_argument("--segment", type=int, default=1, help="segment number, 1-based (default 1)")
    f.add_argument("--out", required=True, metavar="FILE", help="output image (.png, .svg, .pdf)")
    f.set_defaults(handler=_cmd_figure3)

    d = sub.add_parser("demo", help="run on a built-in example, no file needed")
    d.add_argument(
        "--out",
        default="hexdesign-demo",
        metavar="DIR",
        help="where to write (default ./hexdesign-demo)",
    )
    d.add_argument("--example", default=DEMO_EXAMPLE, help="built-in example name (see 'examples')")
    d.set_defaults(handler=_cmd_demo)

    e = sub.add_parser("examples", help="list the built-in examples, or print one")
    e.add_argument("name", nargs="?", help="print this example's problem file")
    e.set_defaults(handler=_cmd_examples)

    for name in _COMMAND_MODULES:
        importlib.import_module(f".{name}", __package__).register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (the console script exits with it)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    try:
        parser = _parser()
        args = parser.parse_args(args_list)
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        handler: Callable[[argparse.Namespace], int] = args.handler
        return handler(args)
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0)
    except UsageError as exc:
        _error(str(exc), debug)
        return EXIT_USAGE
    except Exception as exc:
        from .errors import HexdesignError

        if isinstance(exc, HexdesignError | OSError):
            _error(str(exc), debug)
            return EXIT_USAGE
        _error(
            f"internal error: {type(exc).__name__}: {exc} (please report it; --debug shows where)",
            debug,
        )
        return 3


#: Diagnostics stay on one screen: one line of at most this many characters (ten
#: lines of a 100-column terminal; the traceback that --debug adds is not counted).
_MAX_MESSAGE = 1000


def _error(message: str, debug: bool) -> None:
    if debug:
        import traceback

        traceback.print_exc()
    print(_one_screen(f"hexdesign: error: {message}"), file=sys.stderr)


def _one_screen(message: str) -> str:
    """``message`` on one line, control characters escaped, its middle cut if too long.

    Messages quote the user's input (file names, keys, values): a newline, a terminal
    escape or a megabyte of it must not reach the terminal as it is.
    """
    if not message.isprintable():
        message = "".join(c if c.isprintable() else repr(c)[1:-1] for c in message)
    if len(message) > _MAX_MESSAGE:
        head, tail = 2 * _MAX_MESSAGE // 3, _MAX_MESSAGE // 3 - 5
        message = f"{message[:head]} ... {message[-tail:]}"
    return message


def _load(path: str) -> Problem:
    from .loading import load_problem

    return load_problem(path)


def _check_writable(*paths: str | None) -> None:
    """Fail before computing (exit 2, nothing written) when an output cannot be written."""
    for path in paths:
        if path is None:
            continue
        parent = Path(path).resolve().parent
        if not parent.is_dir():
            raise UsageError(f"cannot write {path}: directory {parent} does not exist")
        if Path(path).is_dir():
            raise UsageError(f"cannot write {path}: it is a directory")


def _check_plot_suffix(path: str | None) -> None:
    if path is not None and Path(path).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise UsageError(f"--plot {path}: expected a .png, .svg or .pdf file name")


def _use_agg() -> None:
    import matplotlib

    matplotlib.use("Agg")


def _cmd_region(args: argparse.Namespace) -> int:
    _check_plot_suffix(args.plot)
    _check_writable(args.geojson, args.plot)
    if args.tolerance is not None and not (0 < args.tolerance < 0.1):
        raise UsageError(f"--tolerance: expected a number in (0, 0.1), got {args.tolerance}")
    from .regions import DEFAULT_TOLERANCE, allowable_region

    problem = _load(args.problem)
    tolerance = args.tolerance or DEFAULT_TOLERANCE
    regions = allowable_region(problem, tolerance=tolerance)
    bounds = []
    if args.bounds:
        bounds = [
            allowable_region(problem, tolerance=tolerance, bound=b, window=regions.window)
            for b in ("inner", "outer")
        ]
    _write_region_outputs(regions, args.geojson, args.plot, bounds)
    summary = regions.summary()
    if bounds:
        summary["bounds_gap"] = bounds_gap(*bounds)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_summary(regions, sys.stdout)
        if bounds:
            gap = summary["bounds_gap"]
            print(
                f"guaranteed bounds: inner area {gap['inner_area']:.6g}, outer area "
                f"{gap['outer_area']:.6g}, Hausdorff gap {gap['hausdorff']:.3g}"
            )
    return EXIT_OK


def bounds_gap(inner: Regions, outer: Regions) -> dict[str, float]:
    """Areas of the inner and outer common regions and the Hausdorff distance between them."""
    import shapely

    if inner.common.is_empty or outer.common.is_empty:
        gap = 0.0 if inner.common.is_empty and outer.common.is_empty else float("inf")
        if inner.common.is_empty and not outer.common.is_empty:
            # nothing is guaranteed inside: the gap is the size of the outer region
            b = outer.common.bounds
            gap = float(max(b[2] - b[0], b[3] - b[1]))
    else:
        gap = float(shapely.hausdorff_distance(inner.common, outer.common, densify=0.25))
    return {"inner_area": inner.area, "outer_area": outer.area, "hausdorff": gap}


def _write_region_outputs(
    regions: Regions, geojson: str | None, plot: str | None, bounds: Sequence[Regions] = ()
) -> None:
    from .output import to_geojson, write_atomic

    if geojson:
        write_atomic(geojson, json.dumps(to_geojson(regions, bounds=bounds)) + "\n")
    if plot:
        _use_agg()
        import matplotlib.pyplot as plt

        from .plotting import plot_regions, save_figure

        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        plot_regions(regions, ax)
        save_figure(fig, plot)


def _fmt_bounds(b: Sequence[float] | None) -> str:
    if b is None:
        return "-"
    return f"R1 in [{b[0]:.4g}, {b[2]:.4g}], r1 in [{b[1]:.4g}, {b[3]:.4g}]"


def _print_summary(regions: Regions, out: TextIO) -> None:
    s = regions.summary()
    w = regions.window
    print(f"problem: {s['problem']}", file=out)
    print(
        f"window:  R1 in [{w.R1[0]:.4g}, {w.R1[1]:.4g}], r1 in [{w.r1[0]:.4g}, {w.r1[1]:.4g}]"
        f"  (boundary error <= {regions.error_bound:.2g})",
        file=out,
    )
    for leg in s["legs"]:
        state = "empty" if leg["empty"] else f"area {leg['area']:.6g}  {_fmt_bounds(leg['bounds'])}"
        print(f"  leg {leg['leg']}: {state}", file=out)
    if regions.is_empty:
        print("whole robot: EMPTY", file=out)
        print(f"  because {regions.empty_reason}", file=out)
    else:
        print(f"whole robot: area {regions.area:.6g}  {_fmt_bounds(regions.bounds)}", file=out)
        parts = len(getattr(regions.common, "geoms", [regions.common]))
        if parts > 1:
            print(f"  in {parts} separate parts", file=out)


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
    from .check import check_designs
    from .singularity import check_kinds

    problem = _load(args.problem)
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


def _cmd_figure3(args: argparse.Namespace) -> int:
    _check_plot_suffix(args.out)
    _check_writable(args.out)
    problem = _load(args.problem)
    leg, seg = args.leg - 1, args.segment - 1
    if not 0 <= leg < len(problem.legs):
        raise UsageError(f"--leg: expected 1 to {len(problem.legs)}, got {args.leg}")
    if not 0 <= args.trajectory < len(problem.trajectories):
        raise UsageError(
            f"--trajectory: expected 0 to {len(problem.trajectories) - 1}, got {args.trajectory}"
        )
    n_seg = max(len(problem.trajectories[args.trajectory].path) - 1, 1)
    if not 0 <= seg < n_seg:
        raise UsageError(f"--segment: expected 1 to {n_seg}, got {args.segment}")
    _use_agg()
    from .plotting import plot_leg_construction, save_figure

    fig = plot_leg_construction(problem, leg=leg, trajectory=args.trajectory, segment=seg)
    save_figure(fig, args.out)
    print(f"wrote {args.out}")
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    from .loading import example_names, example_problem

    if args.example not in example_names():
        raise UsageError(
            f"--example: unknown example {args.example!r}; expected one of {example_names()}"
        )
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    from .regions import allowable_region

    problem = example_problem(args.example)
    regions = allowable_region(problem)
    out.mkdir(parents=True, exist_ok=True)
    geojson, plot = out / "regions.geojson", out / "regions.png"
    _write_region_outputs(regions, str(geojson), str(plot))
    _print_summary(regions, sys.stdout)
    if regions:
        from .design import best_design

        choice = best_design(problem)
        if choice.found:
            state = "verified by check" if choice.verified else "FAILED the check (a bug)"
            print(
                f"design to build: R1 = {choice.R1:.4g}, r1 = {choice.r1:.4g}, tolerance "
                f"{choice.tolerance:.3g} (every design that close is valid); {state}"
            )
    print(f"wrote {geojson} and {plot}")
    return EXIT_OK


def _cmd_examples(args: argparse.Namespace) -> int:
    from importlib import resources

    from .loading import example_names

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
