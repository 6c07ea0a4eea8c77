"""``hexdesign region``: the allowable regions of a problem file, with their bounds."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, TextIO

from hexdesign.cli.common import (
    EXIT_OK,
    UsageError,
    check_outputs,
    check_plot_suffix,
    load_problem_arg,
    progress_bar,
    use_agg,
)

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.regions import Regions

__all__ = ["bounds_gap", "print_summary", "register", "write_region_outputs"]


def register(subparsers: Any) -> None:
    """Add the ``region`` subcommand."""
    r = subparsers.add_parser("region", help="compute the allowable regions of a problem file")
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
    r.add_argument(
        "--singularity-free",
        action="store_true",
        help="also compute the certified singularity-free region (6 legs): GeoJSON features "
        "with region 'singularity_free', bound 'inner' (and 'outer' with --bounds)",
    )
    r.set_defaults(handler=_cmd_region)


def _cmd_region(args: argparse.Namespace) -> int:
    check_plot_suffix(args.plot)
    check_outputs(inputs=[args.problem], files={"--geojson": args.geojson, "--plot": args.plot})
    if args.tolerance is not None and not (0 < args.tolerance < 0.1):
        raise UsageError(f"--tolerance: expected a number in (0, 0.1), got {args.tolerance}")
    from hexdesign.regions import DEFAULT_TOLERANCE, allowable_region

    problem = load_problem_arg(args.problem)
    tolerance = args.tolerance or DEFAULT_TOLERANCE
    with progress_bar(not args.json) as progress:
        if progress is not None:
            progress("allowable regions", 0, 3)
        regions = allowable_region(problem, tolerance=tolerance)
        bounds = []
        if args.bounds:
            if progress is not None:
                progress("inner and outer bounds", 1, 3)
            bounds = [
                allowable_region(problem, tolerance=tolerance, bound=b, window=regions.window)
                for b in ("inner", "outer")
            ]
        free = None
        if args.singularity_free:
            from hexdesign.check.singularity import require_six_legs
            from hexdesign.design.singularity import singularity_free_region

            require_six_legs(problem, "--singularity-free")
            if progress is not None:
                progress("singularity-free region", 2, 3)
            free = singularity_free_region(problem, window=regions.window)
    extra = []
    if free is not None:
        from hexdesign.outputs.geojson import singularity_features

        extra = singularity_features(free)[: 2 if args.bounds else 1]
    write_region_outputs(regions, args.geojson, args.plot, bounds, extra)
    summary = regions.summary()
    if bounds:
        summary["bounds_gap"] = bounds_gap(*bounds)
    if free is not None:
        summary["singularity_free"] = free.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print_summary(regions, sys.stdout)
        if bounds:
            gap = summary["bounds_gap"]
            print(
                f"guaranteed bounds: inner area {gap['inner_area']:.6g}, outer area "
                f"{gap['outer_area']:.6g}, Hausdorff gap {gap['hausdorff']:.3g}"
            )
        if free is not None:
            print(
                f"singularity-free (certified): inner area {free.inner.area:.6g}, outer area "
                f"{free.outer.area:.6g}, error bound {free.error_bound:.3g}"
            )
        written = [f for f in (args.geojson, args.plot) if f]
        if written:
            print(f"wrote {' and '.join(written)}")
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


def write_region_outputs(
    regions: Regions,
    geojson: str | None,
    plot: str | None,
    bounds: Sequence[Regions] = (),
    extra: Sequence[dict[str, Any]] = (),
) -> None:
    """Write the regions' GeoJSON (with ``extra`` features appended) and their plot."""
    from hexdesign.outputs.files import write_atomic
    from hexdesign.outputs.geojson import to_geojson

    if geojson:
        collection = to_geojson(regions, bounds=bounds)
        collection["features"] += list(extra)
        write_atomic(geojson, json.dumps(collection) + "\n")
    if plot:
        use_agg()
        import matplotlib.pyplot as plt

        from hexdesign.outputs.plotting import plot_regions, save_figure

        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        plot_regions(regions, ax)
        save_figure(fig, plot)


def _fmt_bounds(b: Sequence[float] | None) -> str:
    if b is None:
        return "-"
    return f"R1 in [{b[0]:.4g}, {b[2]:.4g}], r1 in [{b[1]:.4g}, {b[3]:.4g}]"


def print_summary(regions: Regions, out: TextIO) -> None:
    s = regions.summary()
    w = regions.window
    print(f"problem: {s['problem']}", file=out)
    print(
        f"window:  R1 in [{w.R1[0]:.4g}, {w.R1[1]:.4g}], r1 in [{w.r1[0]:.4g}, {w.r1[1]:.4g}]"
        f"  (boundary error <= {regions.error_bound:.2g})",
        file=out,
    )
    widest = max(regions.leg_error_bounds, default=regions.error_bound)
    if widest > regions.error_bound:
        print(
            f"  (the whole robot's; single legs' up to {widest:.2g}: motions that turn are "
            "refined for the robot first)",
            file=out,
        )
    for leg in s["legs"]:
        state = "empty" if leg["empty"] else f"area {leg['area']:.6g}  {_fmt_bounds(leg['bounds'])}"
        print(f"  leg {leg['leg']}: {state}", file=out)
    if regions.interference_margin > 0.0:
        print(
            "  link interference over turning motions: inner region certified with a "
            f"clearance margin of {regions.interference_margin:.3g} (inner/outer band "
            f"{regions.gap:.3g})",
            file=out,
        )
    if regions.is_empty:
        print("whole robot: EMPTY", file=out)
        print(f"  because {regions.empty_reason}", file=out)
    else:
        print(f"whole robot: area {regions.area:.6g}  {_fmt_bounds(regions.bounds)}", file=out)
        parts = len(getattr(regions.common, "geoms", [regions.common]))
        if parts > 1:
            print(f"  in {parts} separate parts", file=out)
