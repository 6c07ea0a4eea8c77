"""Design studies: variants per second on local processes and on Dask, per-task overheads.

Usage::

    python -m benchmarks.studies            # about a minute on two cores
    python -m benchmarks.studies --quick    # a smoke run
    python -m benchmarks.studies --variants 480 --repeats 5 --json out.json
    python -m benchmarks.studies --stages   # where a variant's CPU time goes (in-process)

The study is the demo problem (``hexdesign.example_problem("demo")``) over a grid of
the longest leg length and a lift of every trajectory, each variant computing the
inner allowable region and the deepest design with its verification (what
``hexdesign study`` computes without a criterion). Measured, each as the median
of ``--repeats`` runs after a warm-up run:

* ``inline``: in this process (the serial baseline);
* ``pool-1``, ``pool-2``: a warm local process pool of 1 and 2 workers (started
  once, as ``hexdesign.study`` starts its own: forkserver, one BLAS thread);
* ``dask-2``: a Dask ``LocalCluster`` of 2 worker processes, one thread each;
* ``cold-2``: ``hexdesign.study(workers=2)`` as a user calls it, the pool's start included;
* per-task overheads: empty chunks through the local pool and through Dask.

Parallel efficiency at 2 workers is ``rate(pool-2) / (2 rate(pool-1))``. The
issue's targets: at least 100 variants a second, efficiency at least 80 %.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as ``python benchmarks/studies.py``
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

__all__ = ["main"]

TARGET_RATE = 100.0
TARGET_EFFICIENCY = 0.8
RESULTS = Path(__file__).resolve().parent / "results" / "studies.json"


def demo_study(n_variants: int) -> Any:
    """About ``n_variants`` variants of the demo (mm): strokes 600..700 x lifts -20..20."""
    from hexdesign.studies import parse_study

    lifts = 10
    strokes = max(1, math.ceil(n_variants / lifts))
    return parse_study(
        {
            "name": "benchmark",
            "problem": {"example": "demo"},
            "parameters": {
                "rho_max": {
                    "path": "legs[*].rho_max",
                    "range": [600.0, 700.0],
                    "steps": max(strokes, 2),
                },
                "lift": {
                    "path": "trajectories[*].path[*][2]",
                    "shift": True,
                    "range": [-20.0, 20.0],
                    "steps": lifts,
                },
            },
        }
    )


def _cpu_seconds() -> float:
    """CPU time of this process and of every live descendant (the pool's workers)."""
    import psutil

    me = psutil.Process()
    total = sum(me.cpu_times()[:2])
    for child in me.children(recursive=True):
        try:
            total += sum(child.cpu_times()[:2])
        except psutil.Error:  # pragma: no cover - gone meanwhile
            pass
    return total


def _rate(run: Any, n: int, repeats: int) -> dict[str, Any]:
    run()  # warm-up
    times, cpu, load = [], [], []
    for _ in range(repeats):
        c0 = _cpu_seconds()
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
        cpu.append(_cpu_seconds() - c0)
        load.append(os.getloadavg()[0])
    median = statistics.median(times)
    return {
        "variants": n,
        "seconds_median": median,
        "seconds": times,
        "variants_per_s": n / median,
        # CPU of the caller and the live workers (Dask's are not its descendants when
        # the cluster is remote; here LocalCluster's are)
        "cpu_ms_per_variant": 1e3 * statistics.median(cpu) / n,
        "load_average_1min": load,
    }


def _task_overhead(executor: Any, study: Any, tasks: int) -> dict[str, Any]:
    """Seconds per empty task (submitted ``IN_FLIGHT`` per worker, as a study does)."""
    from hexdesign.studies.evaluate import evaluate_chunk
    from hexdesign.studies.executors import backend_for

    def run() -> float:
        backend = backend_for(executor, evaluate_chunk, study)
        t0 = time.perf_counter()
        sent = done = 0
        limit = 3 * backend.workers
        while done < tasks:
            while sent < tasks and sent - done < limit:
                backend.submit(sent, [])
                sent += 1
            done += len(backend.finished())
        elapsed = time.perf_counter() - t0
        backend.close()
        return elapsed

    run()
    times = [run() for _ in range(3)]
    return {"tasks": tasks, "seconds_per_task": statistics.median(times) / tasks}


#: The parts of a variant's time reported by ``--stages``: (label, module path, function).
STAGES = [
    ("conditioning certificates", "hexdesign/design/indices.py", "condition_classes"),
    # before condition_classes (commit 7359743 and earlier): the same certificates
    ("conditioning certificates", "hexdesign/design/indices.py", "condition_bounds"),
    ("allowable_region (inner)", "hexdesign/regions.py", "allowable_region"),
    ("singularity-free certificates", "hexdesign/design/singularity.py", "covers"),
    ("maximum inscribed circles", "hexdesign/design/choice.py", "design_parts"),
    ("verification (check of the design and its circle)", "hexdesign/design/choice.py", "_verify"),
    ("condition number at the design", "hexdesign/design/choice.py", "_measure"),
    ("singularity polynomials", "hexdesign/design/singularity.py", "__init__"),
    (
        "the variant's problem (mapping, parse_problem)",
        "hexdesign/studies/variants.py",
        "build_problem",
    ),
]


def stages(study: Any) -> dict[str, float]:
    """CPU milliseconds per variant, in this process: the total and the parts of ``STAGES``.

    The parts are cProfile's cumulative shares of a profiled pass, scaled to the
    CPU time of an unprofiled pass (profiling slows Python calls, not the shares
    much). The parts do not call one another; ``other`` is the rest (the zone's
    and the grid's shapely work, the lean path's own code, the row).
    """
    import cProfile
    import pstats

    from hexdesign.design import kernels
    from hexdesign.studies.evaluate import evaluate_variant
    from hexdesign.studies.variants import variants

    kernels.load()  # as every study chunk does
    items = list(enumerate(variants(study)))
    for index, variant in items[:2]:  # warm-up
        evaluate_variant(study, index, variant)
    c0 = time.process_time()
    for index, variant in items:
        evaluate_variant(study, index, variant)
    total = (time.process_time() - c0) / len(items)
    profile = cProfile.Profile()
    profile.enable()
    for index, variant in items:
        evaluate_variant(study, index, variant)
    profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    profiled = sum(v[3] for k, v in stats.items() if k[2] == "evaluate_variant")
    out = {"total": 1e3 * total}
    for label, path, name in STAGES:
        cum = sum(v[3] for k, v in stats.items() if k[0].endswith(path) and k[2] == name)
        out[label] = out.get(label, 0.0) + 1e3 * total * cum / profiled
    out["other"] = out["total"] - sum(v for k, v in out.items() if k != "total")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks.studies", description=__doc__.splitlines()[0]
    )
    p.add_argument("--quick", action="store_true", help="small study, one repeat")
    p.add_argument("--variants", type=int, default=None, help="variants per run (default 300)")
    p.add_argument("--repeats", type=int, default=None, help="timed runs per setting (default 3)")
    p.add_argument("--chunk", type=int, default=None, help="variants per task (default: automatic)")
    p.add_argument("--no-dask", action="store_true", help="skip the Dask measurements")
    p.add_argument("--json", default=str(RESULTS), help=f"write the results here ({RESULTS})")
    p.add_argument(
        "--stages",
        action="store_true",
        help="only where a variant's CPU time goes, in this process (no pools)",
    )
    args = p.parse_args(argv)
    n = args.variants or (40 if args.quick else 300)
    repeats = args.repeats or (1 if args.quick else 3)
    if args.stages:
        parts = stages(demo_study(n))
        print(f"CPU per variant, in-process, {demo_study(n).size} variants of the demo:")
        for label, ms in parts.items():
            print(f"  {ms:7.2f} ms  {label}")
        print(f"  load average {os.getloadavg()[0]:.1f}")
        return 0

    import pandas as pd

    import hexdesign
    from hexdesign.studies.executors import init_worker, pool_context

    study = demo_study(n)
    n = study.size
    results: dict[str, Any] = {
        "environment": {
            "python": platform.python_version(),
            "machine": platform.machine(),
            "cores": os.cpu_count(),
            "hexdesign": hexdesign.__version__,
        },
        "study": {"variants": n, "repeats": repeats, "chunk": args.chunk},
        "rates": {},
    }
    rates = results["rates"]
    reference = hexdesign.study(study, executor="inline")
    ok = int((reference["status"] == "ok").sum())
    results["study"]["ok"] = ok

    def check(table: Any, label: str) -> None:
        pd.testing.assert_frame_equal(table, reference, check_exact=True, obj=label)

    rates["inline"] = _rate(lambda: hexdesign.study(study, executor="inline"), n, repeats)
    print(f"inline: {rates['inline']['variants_per_s']:.1f} variants/s", flush=True)
    context = pool_context()
    for workers in (1, 2):
        with cf.ProcessPoolExecutor(workers, mp_context=context, initializer=init_worker) as pool:

            def run(pool: cf.Executor = pool) -> None:
                check(hexdesign.study(study, executor=pool, chunk_size=args.chunk), "pool")

            rates[f"pool-{workers}"] = _rate(run, n, repeats)
            if workers == 2:
                results["overhead_pool"] = _task_overhead(pool, study, 200 if args.quick else 1000)
        print(
            f"pool-{workers}: {rates[f'pool-{workers}']['variants_per_s']:.1f} variants/s",
            flush=True,
        )

    def cold() -> None:
        check(hexdesign.study(study, workers=2, chunk_size=args.chunk), "cold pool")

    rates["cold-2"] = _rate(cold, n, repeats)
    print(f"cold-2: {rates['cold-2']['variants_per_s']:.1f} variants/s", flush=True)
    if not args.no_dask:
        from distributed import Client, LocalCluster

        with (
            LocalCluster(
                n_workers=2,
                processes=True,
                threads_per_worker=1,
                dashboard_address=":0",
                silence_logs=50,
            ) as cluster,
            Client(cluster) as client,
        ):

            def on_dask() -> None:
                check(hexdesign.study(study, executor=client, chunk_size=args.chunk), "dask")

            rates["dask-2"] = _rate(on_dask, n, repeats)
            results["overhead_dask"] = _task_overhead(client, study, 200 if args.quick else 1000)
        print(f"dask-2: {rates['dask-2']['variants_per_s']:.1f} variants/s", flush=True)

    r1, r2 = rates["pool-1"]["variants_per_s"], rates["pool-2"]["variants_per_s"]
    summary = {
        "variants_per_s_1": r1,
        "variants_per_s_2": r2,
        "efficiency_2": r2 / (2 * r1),
        "ms_per_variant_inline": 1e3 / rates["inline"]["variants_per_s"],
        "rate_target_met": r2 >= TARGET_RATE,
        "efficiency_target_met": r2 / (2 * r1) >= TARGET_EFFICIENCY,
        "pool_ms_per_task": 1e3 * results["overhead_pool"]["seconds_per_task"],
        # What two workers would reach with both cores to themselves: CPU time per
        # variant is far less sensitive to other processes than wall time (an estimate).
        "cpu_ms_per_variant_1": rates["pool-1"]["cpu_ms_per_variant"],
        "cpu_ms_per_variant_2": rates["pool-2"]["cpu_ms_per_variant"],
        "cpu_bound_variants_per_s_2": 2e3 / rates["pool-2"]["cpu_ms_per_variant"],
        "max_load_average": max(max(v["load_average_1min"]) for v in rates.values()),
    }
    if "overhead_dask" in results:
        summary["dask_ms_per_task"] = 1e3 * results["overhead_dask"]["seconds_per_task"]
        summary["dask_variants_per_s_2"] = rates["dask-2"]["variants_per_s"]
    results["summary"] = summary
    results["command"] = "python -m benchmarks.studies " + " ".join(argv or sys.argv[1:])
    print()
    print(f"study: {n} variants of the demo ({ok} with a design), median of {repeats} runs")
    print(
        f"  {'setting':<8} {'variants/s':>11} {'s per run':>10} {'CPU ms/variant':>15} {'load':>6}"
    )
    for key, value in rates.items():
        print(
            f"  {key:<8} {value['variants_per_s']:>11.1f} {value['seconds_median']:>10.3f}"
            f" {value['cpu_ms_per_variant']:>15.1f} {max(value['load_average_1min']):>6.1f}"
        )
    if max(max(v["load_average_1min"]) for v in rates.values()) > 2.5:
        print(
            "  (the machine was busy: a load average above its 2 cores makes rates low and noisy)"
        )
    print(
        f"parallel efficiency at 2 workers: {summary['efficiency_2']:.0%}"
        f" (target {TARGET_EFFICIENCY:.0%}: {'met' if summary['efficiency_target_met'] else 'NOT met'})"
    )
    print(
        f"variants per second at 2 workers: {r2:.1f}"
        f" (target {TARGET_RATE:.0f}: {'met' if summary['rate_target_met'] else 'NOT met'})"
    )
    print(
        f"CPU per variant: {summary['cpu_ms_per_variant_1']:.1f} ms (1 worker),"
        f" {summary['cpu_ms_per_variant_2']:.1f} ms (2 workers): two idle cores would give"
        f" about {summary['cpu_bound_variants_per_s_2']:.0f} variants/s"
    )
    line = f"per-task overhead: local pool {summary['pool_ms_per_task']:.2f} ms"
    if "dask_ms_per_task" in summary:
        line += f", Dask {summary['dask_ms_per_task']:.2f} ms"
    print(line)
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
