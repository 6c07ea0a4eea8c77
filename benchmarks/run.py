"""The benchmark command: every case, its baselines in the same run, a table, JSON and a plot.

Usage::

    python -m benchmarks                 # everything (a few minutes on two cores)
    python -m benchmarks --quick         # a smoke run: small cases, few repeats
    python -m benchmarks --cases rays64-length --no-codac
    python benchmarks/run.py --help      # the same, as a script

For each case: one warm-up call of :func:`hexdesign.allowable_region` (excluded),
then ``repeats`` timed calls (median and spread); the brute-force grid baseline
(:mod:`benchmarks.baseline_grid`) and the Codac paving
(:mod:`benchmarks.baseline_codac`) on the same problem and window; the peak
memory in a fresh subprocess (:mod:`benchmarks.measure`). A case that asks for
a constraint kind the engine does not implement yet (``allowable_region``
raises, or leaves the kind out of ``Regions.kinds``) is reported as skipped
with the reason, and is measured as soon as the kind works.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as ``python benchmarks/run.py``
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.cases import CASES, Case, engine_status
from benchmarks.measure import ROOT, memory_in_subprocess, startup_time, summarise, time_calls

__all__ = ["main"]

RESULTS = ROOT / "benchmarks" / "results" / "latest.json"
PLOT = ROOT / "docs" / "images" / "scaling.png"
QUICK_PLOT = ROOT / "benchmarks" / "results" / "scaling.png"

#: The issue's targets that are not per case.
TARGET_RATIO_BRUTE = 300.0
TARGET_STARTUP_S = 0.3
TARGET_SCALING_EXPONENT = 1.1  # "no worse than linear", with 10 % for noise

QUICK_CASES = ("rays64-length", "rays10-length", "rays100-length", "rays10-length-joints")


# ----------------------------------------------------------------------------- one case


def _region_info(regions: Any) -> dict[str, Any]:
    return {
        "area": regions.area,
        "empty": regions.is_empty,
        "error_bound": regions.error_bound,
        "window": list(regions.window.bounds),
        "leg_areas": [float(g.area) for g in regions.legs],
        "kinds": list(regions.kinds),
    }


def _bruteforce(problem: Any, regions: Any, grid: int, max_repeats: int) -> dict[str, Any]:
    import shapely

    from benchmarks.baseline_grid import GridBaseline, explained_by_error_bound

    bounds = regions.window.bounds
    try:
        GridBaseline(problem, bounds, 4).classify()  # warm-up, excluded
    except NotImplementedError as exc:
        return {"status": "unsupported", "reason": str(exc)}
    samples: list[float] = []
    result = None
    while len(samples) < max_repeats:
        t0 = time.perf_counter()
        result = GridBaseline(problem, bounds, grid).classify()
        samples.append(time.perf_counter() - t0)
        if sum(samples) > 20.0:  # an expensive baseline is timed fewer times
            break
    assert result is not None
    common = shapely.contains_xy(regions.common, result.R1, result.r1)
    out: dict[str, Any] = {
        "status": "ok",
        "grid": grid,
        "grid_step": result.step,
        "time_s": summarise(samples),
        "fraction_allowed": float(result.common.mean()),
        "disagreements_common": int(np.sum(common != result.common)),
    }
    k_design = list(np.flatnonzero(common != result.common))
    k_leg = [-1] * len(k_design)
    if problem.interference is None:  # per-leg interference has no region to compare with
        legs = np.stack(
            [shapely.contains_xy(g, result.R1, result.r1) for g in regions.legs], axis=1
        )
        out["disagreements_legs"] = int(np.sum(legs != result.per_leg))
        rows, cols = np.nonzero(legs != result.per_leg)
        k_design += list(rows)
        k_leg += list(cols)
    # Every disagreement must lie within the region's error bound of a boundary.
    if k_design:
        idx = np.array(k_design[:200])
        ok = explained_by_error_bound(
            problem,
            result.R1[idx],
            result.r1[idx],
            np.array(k_leg[:200]),
            1.01 * regions.error_bound,
        )
        out["disagreements_checked"] = len(idx)
        out["disagreements_unexplained"] = int(np.sum(~ok))
    else:
        out["disagreements_checked"] = out["disagreements_unexplained"] = 0
    return out


def run_case(case: Case, args: argparse.Namespace) -> dict[str, Any]:
    """Measure one case; see the module docstring."""

    res: dict[str, Any] = {
        "id": case.id,
        "description": case.description,
        "kinds": list(case.kinds),
        "n_segments": case.n,
        "targets": {
            "time_s": case.target_time,
            "memory_mb": case.target_memory_mb,
            "ratio_bruteforce": TARGET_RATIO_BRUTE if case.target_time else None,
        },
    }
    problem = case.problem()
    if args.memory:  # a probe in a subprocess first: memory, and whether the case runs at all
        mem = memory_in_subprocess(case.id, timeout=args.case_timeout, limit_mb=args.memory_limit)
        if mem["status"] == "not-implemented":
            res.update(status="skipped", reason=mem["reason"], checks=[])
            return res
        res["memory"] = mem
        if mem["status"] != "ok":
            res.update(status="failed", reason=f"probe subprocess: {mem['reason']}")
            res["checks"] = [{"name": "runs", "value": None, "target": None, "pass": False}]
            return res
    t0 = time.perf_counter()
    regions, why = engine_status(case, problem)  # the warm-up call, excluded
    warm = time.perf_counter() - t0
    if regions is None:
        res.update(status="skipped", reason=why, checks=[])
        return res
    repeats = args.repeats or (case.quick_repeats if args.quick else case.repeats)
    if not args.repeats:  # a slow case is timed fewer times (at least 3) within the budget
        repeats = min(repeats, max(3, int(args.case_budget / max(warm, 1e-9))))
    res["status"] = "ok"
    res["warmup_s"] = warm
    res["time_s"] = time_calls(lambda: case.compute(problem), repeats, warmup=False)
    res["region"] = _region_info(regions)
    median = res["time_s"]["median"]
    if args.bruteforce and (not args.quick or case.n <= 100):
        bf = _bruteforce(problem, regions, args.grid, 2 if args.quick else 3)
        if bf["status"] == "ok":
            bf["ratio"] = bf["time_s"]["median"] / median
            # A grid as fine as the region's error bound: the cost grows with the cells.
            scale = (bf["grid_step"] / regions.error_bound) ** 2
            bf["time_at_matched_precision_s"] = bf["time_s"]["median"] * scale
            bf["ratio_at_matched_precision"] = bf["time_at_matched_precision_s"] / median
        res["bruteforce"] = bf
    if args.codac and case.codac:
        from benchmarks.baseline_codac import run_codac

        eps = (4.0,) if args.quick else tuple(2.0 / 2**k for k in range(12))
        cod = run_codac(
            problem,
            regions.window.bounds,
            target_eps=regions.error_bound,
            eps_list=eps,
            budget_s=(args.codac_budget or case.codac) if not args.quick else 5.0,
            region_area=regions.area,
        )
        if cod["status"] == "ok":
            cod["ratio"] = cod["time_at_target_s"] / median
        res["codac"] = cod
    res["checks"] = _checks(res)
    return res


def _checks(res: dict[str, Any]) -> list[dict[str, Any]]:
    t = res["targets"]
    checks = []
    if t["time_s"] is not None:
        m = res["time_s"]["median"]
        checks.append({"name": "time", "value": m, "target": t["time_s"], "pass": m <= t["time_s"]})
    mem = res.get("memory", {})
    if t["memory_mb"] is not None and mem.get("status") == "ok":
        v = mem["rss_peak_mb"]
        checks.append(
            {"name": "memory", "value": v, "target": t["memory_mb"], "pass": v <= t["memory_mb"]}
        )
    bf = res.get("bruteforce", {})
    if bf.get("status") == "ok":  # correctness: disagreements must be within the error bound
        bad = bf["disagreements_unexplained"]
        checks.append({"name": "agree", "value": bad, "target": 0, "pass": bad == 0})
    if t["ratio_bruteforce"] is not None and bf.get("status") == "ok":
        r = bf["ratio"]
        checks.append(
            {"name": "vs-brute", "value": r, "target": t["ratio_bruteforce"], "pass": r >= 300.0}
        )
    return checks


# ----------------------------------------------------------------------------- scaling


def _slope(n: list[int], t: list[float]) -> float:
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def scaling(results: list[dict[str, Any]], plot: Path | None) -> dict[str, Any]:
    """Fit ``time ~ n^k`` per series, and draw the log-log plot."""
    from benchmarks.cases import CASES as ALL

    by_id = {c.id: c for c in ALL}
    series: dict[str, dict[str, Any]] = {}
    for res in results:
        case = by_id[res["id"]]
        if not case.scaling or res["status"] != "ok":
            continue
        s = series.setdefault(
            case.scaling, {"n": [], "time_s": [], "cpu_s": [], "bruteforce_s": [], "agrees": []}
        )
        s["n"].append(case.n)
        s["time_s"].append(res["time_s"]["median"])
        s["cpu_s"].append(res["time_s"]["cpu_median"])
        bf = res.get("bruteforce", {})
        ok = bf.get("status") == "ok"
        s["bruteforce_s"].append(bf["time_s"]["median"] if ok else None)
        s["agrees"].append(bf["disagreements_unexplained"] == 0 if ok else None)
    for s in series.values():
        order = np.argsort(s["n"])
        for key in ("n", "time_s", "cpu_s", "bruteforce_s", "agrees"):
            s[key] = [s[key][i] for i in order]
        if len(s["n"]) >= 2:
            s["exponent_fit"] = _slope(s["n"], s["time_s"])
            s["exponent_last_decade"] = _slope(s["n"][-2:], s["time_s"][-2:])
            s["exponent_fit_cpu"] = _slope(s["n"], s["cpu_s"])
            s["exponent_last_decade_cpu"] = _slope(s["n"][-2:], s["cpu_s"][-2:])
            s["last_decade"] = [s["n"][-2], s["n"][-1]]
            # The cost is the CPU time: on a shared machine the wall time also
            # counts waiting for a core, which says nothing about the algorithm.
            s["pass"] = s["exponent_last_decade_cpu"] <= TARGET_SCALING_EXPONENT
    out: dict[str, Any] = {
        "series": series,
        "target_exponent": TARGET_SCALING_EXPONENT,
        "plot": None,
    }
    if plot is not None and any(s["n"] for s in series.values()):
        _plot(series, plot)
        out["plot"] = str(plot.relative_to(ROOT) if plot.is_relative_to(ROOT) else plot)
    return out


def _plot(series: dict[str, dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    labels = {"length": "leg lengths", "length-joints": "leg lengths + joint limits"}
    colours = {"length": "tab:blue", "length-joints": "tab:orange"}
    for name, s in series.items():
        n, t = np.array(s["n"], float), np.array(s["time_s"])
        k = s.get("exponent_fit")
        label = f"hexdesign, {labels.get(name, name)}" + (f" (slope {k:.2f})" if k else "")
        ax.loglog(n, t, "o-", color=colours.get(name), label=label)
        wrong = [
            (m, v) for m, v, a in zip(s["n"], s["time_s"], s["agrees"], strict=True) if a is False
        ]
        if wrong:
            m, v = np.array(wrong).T
            ax.loglog(
                m,
                v,
                "x",
                color="tab:red",
                markersize=11,
                mew=2.5,
                label="result outside its error bound (vs brute force)",
            )
        bf = [(m, b) for m, b in zip(s["n"], s["bruteforce_s"], strict=True) if b]
        if bf:
            m, b = np.array(bf).T
            ax.loglog(
                m,
                b,
                "s--",
                color=colours.get(name),
                alpha=0.5,
                label=f"brute force 200², {labels.get(name, name)}",
            )
    ax.loglog(
        [10_000],
        [1.5],
        "*",
        color="tab:red",
        markersize=12,
        label="target: 10,000 segments in 1.5 s",
    )
    longest = series.get("length") or max(series.values(), key=lambda s: len(s["n"]))
    if longest["n"]:
        n_ref = np.array([min(longest["n"]), max(longest["n"])], float)
        t_ref = longest["time_s"][-1] * n_ref / n_ref[-1]
        ax.loglog(n_ref, t_ref, ":", color="grey", label="linear (slope 1)")
    ax.set_xlabel("segments (trajectories)")
    ax.set_ylabel("median time per region computation [s]")
    ax.set_title("Allowable-region cost against the number of segments")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7.5)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


# ----------------------------------------------------------------------------- output


def environment() -> dict[str, Any]:
    """What the numbers were measured on."""
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for name in ("hexdesign", "numpy", "scipy", "shapely", "codac"):
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = None
    try:
        import shapely

        versions["geos"] = shapely.geos_version_string
    except Exception:  # pragma: no cover
        pass
    git: dict[str, Any] = {}
    try:
        git["commit"] = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "src"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        git["src_modified"] = bool(dirty)
    except Exception:
        git["commit"] = None
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "versions": versions,
        "git": git,
    }


def _t(x: float | None) -> str:
    """A duration with its unit: ``10.6 ms``, ``1.45 s``."""
    if x is None:
        return "-"
    if x < 1.0:
        return f"{x * 1e3:.3g} ms" if x < 0.01 else f"{x * 1e3:.1f} ms"
    return f"{x:.3g} s"


def _ratio(d: dict[str, Any] | None) -> str:
    if not d:
        return "-"
    if d.get("status") != "ok":
        return "n/a"
    r = d["ratio"]
    txt = f"{r:,.0f}x" if r >= 10 else f"{r:.1f}x"
    return ("~" + txt) if d.get("extrapolated") else txt


def table(results: list[dict[str, Any]]) -> str:
    """The results table, as text."""
    head = (
        "case",
        "segs",
        "median",
        "spread (min - max)",
        "cpu (median)",
        "peak RSS MB",
        "vs brute",
        "vs Codac",
        "target",
        "result",
    )
    rows = []
    for r in results:
        if r["status"] != "ok":
            rows.append(
                (r["id"], str(r["n_segments"]), "skipped", "", "", "", "", "", _target(r), "SKIP")
            )
            continue
        t = r["time_s"]
        mem = r.get("memory", {})
        rss = f"{mem['rss_peak_mb']:.0f}" if mem.get("status") == "ok" else "-"
        checks = r["checks"]
        verdict = " ".join(f"{c['name']}:{'ok' if c['pass'] else 'FAIL'}" for c in checks) or "info"
        rows.append(
            (
                r["id"],
                str(r["n_segments"]),
                _t(t["median"]),
                f"{_t(t['min'])} - {_t(t['max'])} (n={t['n']})",
                _t(t["cpu_median"]),
                rss,
                _ratio(r.get("bruteforce")),
                _ratio(r.get("codac")),
                _target(r),
                verdict,
            )
        )
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(head)]
    line = "  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))
    out = [line, "-" * len(line)]
    out += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in rows]
    return "\n".join(out)


def _target(r: dict[str, Any]) -> str:
    t = r["targets"]
    parts = []
    if t["time_s"] is not None:
        parts.append(f"<={_t(t['time_s'])}")
    if t["memory_mb"] is not None:
        parts.append(f"<={t['memory_mb']:.0f}MB")
    if t["ratio_bruteforce"] is not None:
        parts.append(f">={t['ratio_bruteforce']:.0f}x")
    return ", ".join(parts) or "-"


def details(results: list[dict[str, Any]], scal: dict[str, Any], start: dict[str, Any]) -> str:
    """Precision, agreement, memory and skip notes under the table."""
    out = []
    for r in results:
        if r["status"] != "ok":
            out.append(f"{r['id']}: {r['status'].upper()}: {r['reason']}")
            continue
        reg = r["region"]
        line = [f"{r['id']}: region area {reg['area']:.2f}, error_bound {reg['error_bound']:.2e}"]
        bf = r.get("bruteforce")
        if bf and bf.get("status") == "ok":
            dis = f"{bf['disagreements_common']} common"
            if "disagreements_legs" in bf:
                dis += f", {bf['disagreements_legs']} per-leg"
            unexplained = bf["disagreements_unexplained"]
            if not bf["disagreements_checked"]:
                dis = "every grid design classified alike"
            else:
                dis += " grid designs classified differently, " + (
                    "each within error_bound of a boundary"
                    if not unexplained
                    else f"{unexplained} of {bf['disagreements_checked']} NOT within error_bound "
                    "of a boundary: a bug in the engine or the baseline"
                )
            line.append(
                f"brute force {bf['grid']}x{bf['grid']} step {bf['grid_step']:.3g} "
                f"({bf['grid_step'] / reg['error_bound']:,.0f}x coarser), {_t(bf['time_s']['median'])} "
                f"median of {bf['time_s']['n']}; {dis}; a grid with step = error_bound would take "
                f"~{bf['time_at_matched_precision_s']:,.0f} s (x cells; "
                f"~{bf['ratio_at_matched_precision']:,.0f}x the region)"
            )
        elif bf:
            line.append(f"brute force: {bf.get('reason')}")
        cod = r.get("codac")
        if cod and cod.get("status") == "ok":
            pts = ", ".join(f"eps {p['eps']:g}: {p['seconds']:.2f} s" for p in cod["points"])
            how = "extrapolated" if cod["extrapolated"] else "measured"
            line.append(
                f"Codac {cod['version']} ({cod['n_constraints']} separators, {cod['threads']} thread): {pts}; "
                f"time ~ eps^-{cod['exponent']:.2f} ({cod['exponent_note']}); at eps = error_bound "
                f"{cod['target_eps']:.2e}: {cod['time_at_target_s']:,.0f} s ({how}); "
                f"pavings enclose the region's area: {cod['encloses_region_area']}"
            )
        elif cod:
            line.append(f"Codac: {cod.get('reason')}")
        mem = r.get("memory")
        if mem and mem.get("status") == "ok":
            traced = mem["tracemalloc_peak_mb"]
            line.append(
                f"memory: peak RSS {mem['rss_peak_mb']:.0f} MB (+{mem['rss_growth_mb']:.0f} MB over "
                f"{mem['rss_baseline_mb']:.0f} MB after imports), tracemalloc peak "
                + (f"{traced:.1f} MB" if traced is not None else "not measured (slow case)")
                + f"; one cold call {mem['first_call_s']:.2f} s"
            )
        elif mem:
            line.append(f"memory: {mem.get('reason')}")
        out.append("\n    ".join(line))
    for name, s in scal["series"].items():
        if "exponent_fit" in s:
            lo, hi = s["last_decade"]
            out.append(
                f"scaling {name}: n = {s['n']}: CPU time ~ n^{s['exponent_fit_cpu']:.2f} (fit), "
                f"n^{s['exponent_last_decade_cpu']:.2f} from {lo} to {hi} "
                f"(target <= {scal['target_exponent']}: {'ok' if s['pass'] else 'FAIL'}); "
                f"wall time ~ n^{s['exponent_fit']:.2f} (fit), n^{s['exponent_last_decade']:.2f} "
                f"from {lo} to {hi}"
            )
    if scal.get("plot"):
        out.append(f"scaling plot: {scal['plot']}")
    if start:
        ok = start["median"] < TARGET_STARTUP_S
        out.append(
            f"start-up: `{start['command']}` median {start['median'] * 1e3:.0f} ms of {start['n']} "
            f"(min {start['min'] * 1e3:.0f}, max {start['max'] * 1e3:.0f}); target < "
            f"{TARGET_STARTUP_S * 1e3:.0f} ms: {'ok' if ok else 'FAIL'}"
        )
    return "\n".join(out)


# ----------------------------------------------------------------------------- main


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description="Benchmark hexdesign's allowable regions against a brute-force grid and a Codac paving.",
    )
    ids = [c.id for c in CASES]
    p.add_argument("--quick", action="store_true", help="small cases, few repeats (a smoke run)")
    p.add_argument(
        "--cases", nargs="+", metavar="ID", choices=ids, help=f"cases to run: {', '.join(ids)}"
    )
    p.add_argument(
        "--repeats", type=int, default=None, help="timed runs per case (default: per case)"
    )
    p.add_argument(
        "--grid", type=int, default=200, help="brute-force grid cells per side (default 200)"
    )
    p.add_argument(
        "--codac-budget",
        type=float,
        default=None,
        help="seconds of Codac paving per case (default: per case, 90 s for rays64-length)",
    )
    p.add_argument(
        "--case-budget",
        type=float,
        default=60.0,
        help="seconds of timed runs per case before fewer repeats are made (default 60)",
    )
    p.add_argument(
        "--case-timeout",
        type=float,
        default=300.0,
        help="seconds allowed for the probe subprocess of a case (default 300)",
    )
    p.add_argument(
        "--memory-limit",
        type=float,
        default=8192.0,
        help="address-space limit of the probe subprocess, MB (default 8192)",
    )
    p.add_argument(
        "--no-bruteforce", dest="bruteforce", action="store_false", help="skip the grid baseline"
    )
    p.add_argument("--no-codac", dest="codac", action="store_false", help="skip the Codac baseline")
    p.add_argument(
        "--no-memory", dest="memory", action="store_false", help="skip the memory subprocesses"
    )
    p.add_argument(
        "--no-startup", dest="startup", action="store_false", help="skip the start-up timing"
    )
    p.add_argument(
        "--json",
        type=Path,
        default=RESULTS,
        help=f"JSON output (default {RESULTS.relative_to(ROOT)})",
    )
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help=f"scaling plot (default {PLOT.relative_to(ROOT)}; with --quick {QUICK_PLOT.relative_to(ROOT)})",
    )
    p.add_argument("--strict", action="store_true", help="exit 1 when a target is missed")
    p.add_argument(
        "--replot",
        type=Path,
        metavar="JSON",
        help="only redraw the scaling plot from a saved report (no measurement)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.replot:
        saved = json.loads(args.replot.read_text())
        target = (args.plot or PLOT).resolve()
        scaling(saved["cases"], target)
        print(f"written: {target}")
        return 0
    wanted = args.cases or ([c.id for c in CASES] if not args.quick else list(QUICK_CASES))
    cases = [c for c in CASES if c.id in wanted]
    plot = args.plot or (QUICK_PLOT if args.quick else PLOT)
    started = time.perf_counter()
    load_start = os.getloadavg()[0]
    results = []
    for case in cases:
        t0 = time.perf_counter()
        res = run_case(case, args)
        results.append(res)
        note = res["status"] if res["status"] != "ok" else f"median {_t(res['time_s']['median'])}"
        print(f"[{time.perf_counter() - t0:6.1f} s] {case.id}: {note}", file=sys.stderr, flush=True)
    scal = scaling(results, plot.resolve())
    start = startup_time(3 if args.quick else 10) if args.startup else {}
    env = environment()
    env["load_average_1min_at_start"] = load_start
    report = {
        "schema": 1,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "command": "python -m benchmarks " + " ".join(argv if argv is not None else sys.argv[1:]),
        "quick": args.quick,
        "environment": env,
        "cases": results,
        "scaling": scal,
        "startup": {**start, "target_s": TARGET_STARTUP_S} if start else {},
        "wall_time_s": time.perf_counter() - started,
    }
    failed = [c for r in results for c in r.get("checks", []) if not c["pass"]]
    failed += [s for s in scal["series"].values() if s.get("pass") is False]
    if start and start["median"] >= TARGET_STARTUP_S:
        failed.append(start)
    report["summary"] = {
        "cases": len(results),
        "skipped": sum(r["status"] != "ok" for r in results),
        "failed_checks": len(failed),
    }
    v = env["versions"]
    print(
        f"hexdesign {v['hexdesign']} (git {env['git'].get('commit')}"
        f"{', src modified' if env['git'].get('src_modified') else ''}), Python {env['python']}, "
        f"numpy {v['numpy']}, shapely {v['shapely']} (GEOS {v.get('geos')}), codac {v['codac']}, "
        f"{env['cpus']} CPUs, load average {load_start:.1f} at start, "
        f"{env['load_average_1min']:.1f} at end"
    )
    print(table(results))
    print()
    print(details(results, scal, start))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=1, default=_json_default) + "\n")
    print(f"\nwritten: {args.json}  ({report['wall_time_s']:.0f} s)")
    return 1 if (args.strict and failed) else 0


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


if __name__ == "__main__":
    raise SystemExit(main())
