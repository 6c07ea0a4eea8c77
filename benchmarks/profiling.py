"""Profile one benchmark case: where the time of ``allowable_region`` goes.

Usage::

    python -m benchmarks.profiling rays64-length               # cProfile, top 20 by own time
    python -m benchmarks.profiling rays10000-length --repeats 3 --sort cumulative
    python -m benchmarks.profiling rays64-length --pyinstrument  # call tree (pip install pyinstrument)
    python -m benchmarks.profiling rays64-length --stages --repeats 300  # wall time per stage
    python -m benchmarks.profiling rays64-length --stages --arc-pairs 0  # polygons every round

One warm-up call (excluded), then ``--repeats`` profiled calls; the statistics
are for all of them together (divide the times by the number of calls). The
numbers quoted in ``docs/performance.md`` come from this command.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as ``python benchmarks/profiling.py``
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.cases import CASES

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks.profiling", description=__doc__.splitlines()[0]
    )
    p.add_argument("case", choices=[c.id for c in CASES])
    p.add_argument("--repeats", type=int, default=10, help="profiled calls (default 10)")
    p.add_argument("--top", type=int, default=20, help="entries to print (default 20)")
    p.add_argument(
        "--sort",
        default="tottime",
        choices=["tottime", "cumulative"],
        help="order (default tottime)",
    )
    p.add_argument(
        "--pyinstrument", action="store_true", help="a pyinstrument call tree instead of cProfile"
    )
    p.add_argument(
        "--stages",
        action="store_true",
        help="wall time per call of the main stages (no profiler overhead; nested stages "
        "are included in their callers)",
    )
    p.add_argument(
        "--arc-pairs",
        type=float,
        default=None,
        help="override hexdesign.sets.planar._ARC_PAIRS (0: polygons every round, 1e9: arcs)",
    )
    args = p.parse_args(argv)
    import hexdesign.sets.planar

    saved = hexdesign.sets.planar._ARC_PAIRS
    if args.arc_pairs is not None:
        hexdesign.sets.planar._ARC_PAIRS = args.arc_pairs  # type: ignore[assignment]
    try:
        return _profile(args)
    finally:
        hexdesign.sets.planar._ARC_PAIRS = saved


def _profile(args: argparse.Namespace) -> int:
    from hexdesign.regions import allowable_region

    case = next(c for c in CASES if c.id == args.case)
    problem = case.problem()
    allowable_region(problem)  # warm-up
    if args.stages:
        return _stages(case.id, problem, args.repeats)
    if args.pyinstrument:
        try:
            from pyinstrument import Profiler
        except ImportError:
            print("pyinstrument is not installed: pip install -e '.[bench]'", file=sys.stderr)
            return 2
        prof = Profiler(interval=0.0005)
        prof.start()
        for _ in range(args.repeats):
            allowable_region(problem)
        prof.stop()
        print(prof.output_text(unicode=False, color=False, show_all=False))
        return 0
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(args.repeats):
        allowable_region(problem)
    profiler.disable()
    out = io.StringIO()
    stats = pstats.Stats(profiler, stream=out)
    stats.strip_dirs().sort_stats(args.sort).print_stats(args.top)
    print(f"{case.id}: {args.repeats} profiled calls of allowable_region")
    print(out.getvalue())
    return 0


#: The stages timed by ``--stages``: (module, function), in the order printed.
STAGES = (
    ("hexdesign.regions", "stacked_geometry"),
    ("hexdesign.regions", "default_window"),
    ("hexdesign.constraints.lengths", "intersect_groups"),
    ("hexdesign.sets.planar", "_support"),
    ("hexdesign.sets.planar", "_arc_round"),
    ("hexdesign.sets.arcs", "_ellipse_crossings"),
    ("hexdesign.sets.arcs", "_segments"),
    ("hexdesign.sets.arcs", "_arc_vertices"),
    ("hexdesign.sets.arcs", "_hulls"),
    ("hexdesign.sets.planar", "_polygon_round"),
    ("hexdesign.sets.planar", "_cutting"),
    ("hexdesign.constraints.lengths", "_minimal_pieces"),
    ("hexdesign.constraints.joints", "compute"),
    ("hexdesign.constraints.interference", "compute"),
    ("hexdesign.sets.overlay", "intersection_all"),
)


def _stages(case_id: str, problem: object, repeats: int) -> int:
    """Median-free totals: the wall time of each stage summed over the calls, per call."""
    import importlib
    import time
    from collections import defaultdict

    from hexdesign.regions import allowable_region

    spent: dict[str, float] = defaultdict(float)
    calls: dict[str, int] = defaultdict(int)
    saved = []
    for mod_name, name in STAGES:
        mod = importlib.import_module(mod_name)
        func = getattr(mod, name)
        label = f"{mod_name.rsplit('.', 1)[-1]}.{name}"

        def timed(*a: object, _f: object = func, _label: str = label, **k: object) -> object:
            t = time.perf_counter()
            try:
                return _f(*a, **k)  # type: ignore[operator]
            finally:
                spent[_label] += time.perf_counter() - t
                calls[_label] += 1

        saved.append((mod, name, func))
        setattr(mod, name, timed)
    try:
        allowable_region(problem)  # type: ignore[arg-type]
        spent.clear()
        calls.clear()
        t0 = time.perf_counter()
        for _ in range(repeats):
            allowable_region(problem)  # type: ignore[arg-type]
        total = (time.perf_counter() - t0) / repeats
    finally:
        for mod, name, func in saved:
            setattr(mod, name, func)
    print(f"{case_id}: {repeats} calls of allowable_region, wall time per call")
    print(f"  {'allowable_region':40s} {total * 1e3:9.3f} ms")
    for mod_name, name in STAGES:
        label = f"{mod_name.rsplit('.', 1)[-1]}.{name}"
        if calls[label]:
            per = spent[label] / repeats * 1e3
            print(f"  {label:40s} {per:9.3f} ms  ({calls[label] / repeats:g} per call)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
