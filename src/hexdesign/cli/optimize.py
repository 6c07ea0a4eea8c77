"""``hexdesign optimize``: the best design of the allowable region for one criterion.

Registered by :mod:`hexdesign.cli` through ``COMMAND_MODULES``; imports nothing
heavy at module level. Exit codes: 0 a design was found, 1 the search region is
empty, 2 bad input or usage.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING, Any

from hexdesign.cli.common import (
    EXIT_INVALID,
    EXIT_OK,
    UsageError,
    check_outputs,
    check_plot_suffix,
    load_problem_arg,
)

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.design.optimize import Optimum

__all__ = ["register"]

_CRITERIA = ("dexterity", "accuracy", "force", "velocity")


def register(subparsers: Any) -> None:
    """Add the ``optimize`` subcommand."""
    o = subparsers.add_parser(
        "optimize",
        help="find the best design of the allowable region for a performance criterion",
        description="Search the inner allowable region (every point valid) for the design "
        "with the best worst-case criterion over the trajectories, and compare it with the "
        "deepest design (the centre of the largest inscribed circle). Worst cases are "
        "sampled along each segment, not certified.",
        epilog="Exit codes: 0 a design was found, 1 the search region is empty, "
        "2 bad input or usage.",
    )
    o.add_argument("problem", help="problem file (YAML or JSON)")
    o.add_argument("--criterion", required=True, choices=_CRITERIA, help="what to optimise")
    o.add_argument("--load", type=float, metavar="MASS", help="mass carried (for force)")
    o.add_argument(
        "--com",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        default=(0.0, 0.0, 0.0),
        help="centre of mass of the load, platform frame, from the platform centre",
    )
    o.add_argument(
        "--gravity",
        type=float,
        nargs=3,
        metavar=("GX", "GY", "GZ"),
        default=(0.0, 0.0, -9.81),
        help="gravity vector, base frame (default 0 0 -9.81)",
    )
    o.add_argument(
        "--force", type=float, nargs=3, metavar=("FX", "FY", "FZ"), help="extra force at C"
    )
    o.add_argument("--torque", type=float, nargs=3, metavar=("TX", "TY", "TZ"), help="extra torque")
    o.add_argument(
        "--sensor-error",
        type=float,
        default=1.0,
        metavar="E",
        help="leg length sensor error bound (for accuracy; default 1)",
    )
    o.add_argument(
        "--actuator-speed",
        type=float,
        default=1.0,
        metavar="V",
        help="actuator top speed (for velocity; default 1)",
    )
    o.add_argument(
        "--length",
        type=float,
        metavar="L",
        help="characteristic length of the rotations (for dexterity; default (R1 + r1) / 2)",
    )
    o.add_argument(
        "--singularity-free",
        action="store_true",
        help="search only the certified singularity-free designs (the default; kept for "
        "old scripts)",
    )
    o.add_argument(
        "--max-condition",
        type=float,
        default=25.0,
        metavar="K",
        help="search only designs whose worst condition number (moment columns divided by "
        "(R1 + r1) / 2) is at most K (default 25)",
    )
    o.add_argument(
        "--no-buildable",
        action="store_true",
        help="search the whole inner region: near singularities, no conditioning bound, "
        "margin 0 unless --margin is given",
    )
    o.add_argument(
        "--resolution",
        type=float,
        metavar="H",
        help="cell size of the singularity-free region (default window/512)",
    )
    o.add_argument(
        "--margin",
        type=float,
        default=None,
        metavar="M",
        help="keep at least this distance to the region's boundary (default 0.5%% of the "
        "window's larger side: the tolerance floor)",
    )
    o.add_argument("--samples", type=int, default=33, help="lambdas per segment (default 33)")
    o.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    o.add_argument("--maxiter", type=int, default=60, help="differential evolution generations")
    o.add_argument("--json", action="store_true", help="print the result as JSON")
    o.add_argument("--plot", metavar="FILE", help="draw the criterion map (.png, .svg, .pdf)")
    o.add_argument("--geojson", metavar="FILE", help="write the search region and designs")
    o.set_defaults(handler=_cmd_optimize)


def _positive(name: str, value: float | None, *, zero: bool = False) -> None:
    if value is None:
        return
    if not math.isfinite(value) or value < 0 or (value == 0 and not zero):
        relation = ">= 0" if zero else "> 0"
        raise UsageError(f"{name}: expected a number {relation}, got {value}")


def _cmd_optimize(args: argparse.Namespace) -> int:
    check_plot_suffix(args.plot)
    check_outputs(inputs=[args.problem], files={"--plot": args.plot, "--geojson": args.geojson})
    _positive("--load", args.load, zero=True)
    _positive("--sensor-error", args.sensor_error)
    _positive("--actuator-speed", args.actuator_speed)
    _positive("--length", args.length)
    _positive("--resolution", args.resolution)
    _positive("--margin", args.margin, zero=True)
    _positive("--max-condition", args.max_condition)
    if args.samples < 2:
        raise UsageError(f"--samples: expected an integer >= 2, got {args.samples}")
    if args.maxiter < 1:
        raise UsageError(f"--maxiter: expected an integer >= 1, got {args.maxiter}")
    for name in ("com", "gravity", "force", "torque"):
        vec = getattr(args, name)
        if vec is not None and not all(math.isfinite(c) for c in vec):
            raise UsageError(f"--{name}: expected finite numbers, got {list(vec)}")
    if args.criterion == "force" and not (args.load or args.force or args.torque):
        raise UsageError("--criterion force: expected a load: --load MASS, --force or --torque")

    import numpy as np

    from hexdesign.check.singularity import require_six_legs
    from hexdesign.design.indices import Load

    problem = load_problem_arg(args.problem)
    require_six_legs(problem, "hexdesign optimize")
    from hexdesign.cli.common import progress_bar

    if args.criterion == "velocity" and not any(
        len(t.path) > 1 and np.ptp(np.asarray(t.path, float), axis=0).any()
        for t in problem.trajectories
    ):
        raise UsageError(
            "--criterion velocity: the problem has no segment of positive length to follow"
        )
    load = Load(
        mass=args.load or 0.0,
        com=tuple(args.com),
        gravity=tuple(args.gravity),
        force=_vec3(args.force),
        torque=_vec3(args.torque),
    )
    with progress_bar(not args.json) as progress:
        if progress is not None:
            progress(f"searching for the best {args.criterion}", 0, 1)
        best = _optimize(problem, args, load)
    payload = best.to_dict()
    payload["problem"] = problem.name or problem.source
    payload["units"] = problem.units
    written = _write_outputs(problem, best, args, load) if best else []
    if args.json:
        print(json.dumps(payload, indent=2))
    else:
        _print_optimum(payload, best, problem.units)
        if written:
            print(f"wrote {' and '.join(written)}")
    if not best:
        print(f"hexdesign: no design: {best.reason}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def _optimize(problem: Any, args: argparse.Namespace, load: Any) -> Optimum:
    from hexdesign.design.optimize import optimize_design

    return optimize_design(
        problem,
        args.criterion,
        load=load,
        sensor_error=args.sensor_error,
        actuator_speed=args.actuator_speed,
        characteristic_length=args.length,
        samples=args.samples,
        singularity_free=not args.no_buildable,
        max_condition=None if args.no_buildable else args.max_condition,
        resolution=args.resolution,
        margin=0.0 if args.no_buildable and args.margin is None else args.margin,
        seed=args.seed,
        maxiter=args.maxiter,
    )


def _print_optimum(p: dict[str, Any], best: Optimum, units: str | None = None) -> None:
    u = f" {units}" if units else ""
    name = p["criterion"]
    sense = "minimised" if p["sense"] == "min" else "maximised"
    print(f"problem: {p['problem']}")
    print(
        f"criterion: {name}, the {p['description']} ({sense}); worst case over the "
        f"trajectories sampled at {p['samples']} lambdas a segment (not certified)"
    )
    region = p["search_region"]
    what = "inner allowable region, R1, r1 > 0"
    if region["singularity_free"]:
        what += " ∩ singularity-free region (inner)"
    if region["max_condition"] is not None:
        what += f", worst condition number <= {region['max_condition']:g}"
    if region["margin"]:
        what += f", {region['margin']:.4g}{u} from its boundary"
    if not best:
        print(f"search region: {what}: EMPTY")
        print(f"  because {best.reason}")
        return
    print(f"search region: {what}, area {region['area']:.6g} in {region['parts']} part(s)")
    print(
        f"best design:    R1 = {best.R1:.6g}{u}, r1 = {best.r1:.6g}{u}: {name} = {best.value:.6g}"
    )
    print(
        f"  tolerance: {best.tolerance_radius:.4g}{u} (distance to the boundary of the "
        "buildable region before the margin)"
    )
    ind0 = best.indices
    if ind0 is not None:
        print(
            f"  worst condition number: {ind0.dexterity.value:.3g} (L = "
            f"{ind0.characteristic_length:.4g}{u})"
        )
    if (
        math.isfinite(best.tolerance_radius)
        and best.margin
        and (best.tolerance_radius <= best.margin * (1 + 1e-6))
    ):
        print("  binding: the margin (the optimum lies on the eroded region's edge)")
    deep = best.deepest
    if deep is not None:
        print(
            f"deepest design: R1 = {deep.R1:.6g}, r1 = {deep.r1:.6g}: {name} = {deep.value:.6g}"
            f"  (inscribed radius {deep.radius:.4g})"
        )
        rel = best.relative_improvement
        pct = f" ({100 * rel:.3g} % better)" if math.isfinite(rel) else ""
        print(f"improvement over the deepest design: {best.improvement:.6g}{pct}")
    ind = best.indices
    if ind is not None:
        velocity = "-" if ind.velocity is None else f"{ind.velocity.value:.4g}"
        print(
            f"indices at the best design: dexterity {ind.dexterity.value:.4g}, "
            f"accuracy {ind.accuracy.value:.4g} (orientation {ind.accuracy_orientation.value:.4g}"
            f" rad), force {ind.force.value:.4g}, velocity {velocity}"
        )


def _write_outputs(problem: Any, best: Optimum, args: argparse.Namespace, load: Any) -> list[str]:
    """Write the GeoJSON and the plot asked for; return their names."""
    from hexdesign.outputs.files import write_atomic
    from hexdesign.outputs.geojson import geojson_geometry, singularity_features

    if args.geojson:
        feats: list[dict[str, Any]] = [
            {
                "type": "Feature",
                "geometry": geojson_geometry(best.region),
                "properties": {
                    "region": "search",
                    "bound": "inner",
                    "singularity_free": best.singularity_free,
                    "margin": best.margin,
                    "area": float(best.region.area),
                    "empty": bool(best.region.is_empty),
                },
            }
        ]
        if best.singularity_free:
            from hexdesign.design.singularity import singularity_free_region
            from hexdesign.regions import default_window

            window = problem.window or default_window(problem)
            free = singularity_free_region(problem, window=window, resolution=args.resolution)
            feats += singularity_features(free)
        designs = [("best", best.R1, best.r1, best.value, best.tolerance_radius)]
        if best.deepest is not None:
            d = best.deepest
            designs.append(("deepest", d.R1, d.r1, d.value, d.radius))
        for label, x, y, value, radius in designs:
            feats.append(
                {
                    "type": "Feature",
                    "geometry": {"type": "Point", "coordinates": [x, y]},
                    "properties": {
                        "design": label,
                        "criterion": best.criterion,
                        "value": value if math.isfinite(value) else None,
                        "tolerance_radius": radius,
                    },
                }
            )
        from hexdesign import __version__

        collection = {
            "type": "FeatureCollection",
            "features": feats,
            "hexdesign": {
                "version": __version__,
                "problem": problem.name or problem.source,
                "coordinates": ["R1", "r1"],
                "criterion": best.criterion,
            },
        }
        write_atomic(args.geojson, json.dumps(collection) + "\n")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from hexdesign.outputs.plotting import plot_criterion_map, save_figure

        fig, ax = plt.subplots(figsize=(7, 6.5))
        plot_criterion_map(
            problem,
            best.criterion,
            region=best.region,
            ax=ax,
            load=load,
            sensor_error=args.sensor_error,
            actuator_speed=args.actuator_speed,
            characteristic_length=args.length,
            samples=min(args.samples, 17),
            designs={"best": (best.R1, best.r1)}
            | ({"deepest": (best.deepest.R1, best.deepest.r1)} if best.deepest else {}),
        )
        save_figure(fig, args.plot)
    return [f for f in (args.geojson, args.plot) if f]


def _vec3(values: list[float] | None) -> tuple[float, float, float]:
    x, y, z = values or (0.0, 0.0, 0.0)
    return (float(x), float(y), float(z))
