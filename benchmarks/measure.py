"""Timing, peak memory and start-up measurements.

* **Time**: :func:`time_calls` runs a callable once as a warm-up (excluded), then
  ``repeats`` times with :func:`time.perf_counter`, collecting garbage before
  each run (the collector stays on during it); it reports the median and the
  spread (min, quartiles, max) of the samples.
* **Peak memory**: :func:`memory_in_subprocess` runs ``python -m benchmarks.measure
  memory CASE`` in a fresh interpreter. There, after the imports and building the
  problem, it resets the kernel's peak-RSS counter (``5`` to ``/proc/self/clear_refs``),
  computes the regions once and reads ``VmHWM`` from ``/proc/self/status``: the
  process's peak resident set size, which counts everything (numpy, GEOS, the
  interpreter), and its growth over the RSS before the call. It then runs the
  computation again under :mod:`tracemalloc` for the peak of Python-level
  allocations (numpy arrays included, GEOS geometries not: shapely allocates
  them in C++).

  ``resource.getrusage(RUSAGE_SELF).ru_maxrss`` is *not* used on Linux: a child
  started by :mod:`subprocess` (vfork, then exec) inherits the parent's
  high-water mark in it, so after a large case every later child reported the
  parent's peak. ``VmHWM`` belongs to the child's own address space. Where
  ``/proc`` is missing, ``ru_maxrss`` is reported, flagged as such.
* **Start-up**: :func:`startup_time` runs ``hexdesign --help`` as a subprocess.
"""

from __future__ import annotations

import gc
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["ROOT", "memory_in_subprocess", "startup_time", "summarise", "time_calls"]

ROOT = Path(__file__).resolve().parents[1]


def summarise(samples: list[float]) -> dict[str, Any]:
    """Median, spread and the raw samples (seconds).

    >>> s = summarise([3.0, 1.0, 2.0])
    >>> s["median"], s["min"], s["max"], s["n"]
    (2.0, 1.0, 3.0, 3)
    """
    xs = sorted(samples)
    if len(xs) >= 4:
        q1, _, q3 = statistics.quantiles(xs, n=4)
    else:
        q1, q3 = xs[0], xs[-1]
    return {
        "median": statistics.median(xs),
        "min": xs[0],
        "q1": q1,
        "q3": q3,
        "max": xs[-1],
        "n": len(xs),
        "samples": samples,
    }


def time_calls(fn: Callable[[], Any], repeats: int, *, warmup: bool = True) -> dict[str, Any]:
    """Time ``fn()``: one warm-up call (excluded), then ``repeats`` timed calls.

    The wall-clock samples are the measure; the median CPU time of the process
    (``time.process_time``) is kept beside them, since on a shared machine the
    wall time also counts the time other processes held the cores.
    """
    if warmup:
        fn()
    samples, cpu = [], []
    for _ in range(repeats):
        gc.collect()
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    out = summarise(samples)
    out["cpu_median"] = statistics.median(cpu)
    return out


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH", "")]))
    return env


def memory_in_subprocess(
    case_id: str, *, timeout: float = 300.0, limit_mb: float = 8192.0
) -> dict[str, Any]:
    """Peak memory of computing one case's regions, in a fresh interpreter (see the module docstring).

    The child also serves as a probe before the in-process timing: its address
    space is limited to ``limit_mb`` (``RLIMIT_AS``) and its run to ``timeout``
    seconds, so that a case far over budget fails here rather than exhaust the
    machine. ``status`` is ``"ok"``, ``"not-implemented"`` (a kind the engine does
    not compute yet, with the reason) or ``"error"`` (with the reason).
    """
    cmd = [sys.executable, "-m", "benchmarks.measure", "memory", case_id, str(limit_mb)]
    try:
        done = subprocess.run(
            cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=timeout, check=False
        )
    except subprocess.TimeoutExpired:
        return {"status": "error", "reason": f"one region computation took over {timeout:g} s"}
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
        return {"status": "error", "reason": " | ".join(tail)}
    return json.loads(lines[-1])


def _memory_main(case_id: str, limit_mb: float) -> int:
    import resource
    import tracemalloc

    from benchmarks.cases import CASES, engine_status
    from hexdesign.regions import allowable_region

    limit = int(limit_mb * 2**20)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    case = next(c for c in CASES if c.id == case_id)
    problem = case.problem()
    gc.collect()
    proc = _proc_status()
    if proc:
        Path("/proc/self/clear_refs").write_text("5")  # peak RSS := current RSS
        before = _proc_status()["VmRSS"]
        method = "VmHWM (peak RSS) of a fresh subprocess, reset before the call"
    else:  # pragma: no cover - not Linux
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        method = "ru_maxrss of a fresh subprocess (may include its parent's peak)"
    t0 = time.perf_counter()
    try:
        _, why = engine_status(case, problem)
    except MemoryError:
        print(json.dumps({"status": "error", "reason": f"MemoryError: over {limit_mb:g} MB"}))
        return 0
    first = time.perf_counter() - t0
    if why:
        print(json.dumps({"status": "not-implemented", "reason": why}))
        return 0
    if proc:
        peak = _proc_status()["VmHWM"]
    else:  # pragma: no cover
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    traced = None
    if first < 20.0:  # tracemalloc slows allocation-heavy code several times
        from hexdesign.constraints.interference.thick import clear_cache

        clear_cache()  # the call from scratch, not from the quadtrees kept by the first
        gc.collect()
        tracemalloc.start()
        allowable_region(problem)
        traced = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    out = {
        "status": "ok",
        "rss_baseline_mb": before,
        "rss_peak_mb": peak,
        "rss_growth_mb": peak - before,
        "tracemalloc_peak_mb": traced,
        "first_call_s": first,
        "method": method + "; tracemalloc peak of Python allocations (not GEOS)",
    }
    print(json.dumps(out))
    return 0


def _proc_status() -> dict[str, float]:
    """``VmRSS`` and ``VmHWM`` of this process in MB, or {} without ``/proc``."""
    out = {}
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            key, _, value = line.partition(":")
            if key in ("VmRSS", "VmHWM"):
                out[key] = int(value.split()[0]) / 1024.0
    except OSError:
        return {}
    return out


def startup_time(repeats: int = 10) -> dict[str, Any]:
    """``hexdesign --help`` as a subprocess: one warm-up run, then ``repeats`` timed runs."""
    exe = shutil.which("hexdesign")
    if exe is not None:
        cmd = [exe, "--help"]
    else:  # the console script is not on PATH: the same entry point through the interpreter
        cmd = [
            sys.executable,
            "-c",
            "import sys; from hexdesign.cli import main; sys.exit(main(['--help']))",
        ]

    def once() -> None:
        subprocess.run(cmd, capture_output=True, check=True, timeout=60)

    result = time_calls(once, repeats)
    result["command"] = " ".join(Path(cmd[0]).name if i == 0 else a for i, a in enumerate(cmd))
    return result


if __name__ == "__main__":
    if len(sys.argv) in (3, 4) and sys.argv[1] == "memory":
        raise SystemExit(
            _memory_main(sys.argv[2], float(sys.argv[3]) if len(sys.argv) == 4 else 8192.0)
        )
    print("usage: python -m benchmarks.measure memory CASE_ID [LIMIT_MB]", file=sys.stderr)
    raise SystemExit(2)
