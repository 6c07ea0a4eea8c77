"""Smoke test of the benchmark command (``python -m benchmarks``).

Runs the quick mode on the smallest case only, in a subprocess as a user would,
and checks the JSON report's structure. No timing is asserted: the numbers
belong to ``docs/performance.md``, not to the test suite.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_quick_benchmark_of_the_smallest_case_writes_its_report(tmp_path: Path) -> None:
    out, png = tmp_path / "latest.json", tmp_path / "scaling.png"
    cmd = [sys.executable, "-m", "benchmarks", "--quick", "--cases", "rays10-length"]
    cmd += ["--json", str(out), "--plot", str(png)]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert "rays10-length" in done.stdout

    report = json.loads(out.read_text())
    assert {"environment", "cases", "scaling", "startup", "summary", "command"} <= report.keys()
    (case,) = report["cases"]
    assert case["id"] == "rays10-length"
    assert case["status"] == "ok"
    assert {"time_s", "region", "bruteforce", "codac", "memory", "checks"} <= case.keys()
    assert {"median", "min", "max", "q1", "q3", "samples", "cpu_median"} <= case["time_s"].keys()
    assert {"rss_peak_mb", "tracemalloc_peak_mb", "method"} <= case["memory"].keys()
    brute = case["bruteforce"]
    assert {"grid_step", "ratio", "disagreements_common", "disagreements_legs"} <= brute.keys()
    # Correctness, not speed: the baseline and the engine agree up to the error bound.
    assert brute["disagreements_unexplained"] == 0
    # Codac is a benchmark-only dependency: either measured or a stated reason.
    assert case["codac"]["status"] in ("ok", "unavailable")
    assert {"median", "command"} <= report["startup"].keys()
    assert png.is_file()


def test_stage_timing_names_the_stages_and_restores_them(capsys) -> None:
    from benchmarks import profiling

    import hexdesign.sets.planar

    before, pairs = hexdesign.sets.planar._cutting, hexdesign.sets.planar._ARC_PAIRS
    assert profiling.main(["rays10-length", "--stages", "--repeats", "2"]) == 0
    out = capsys.readouterr().out
    assert "allowable_region" in out and "planar._cutting" in out and "ms" in out
    assert "arcs._ellipse_crossings" in out  # the default takes the arcs here
    assert hexdesign.sets.planar._cutting is before  # unwrapped again
    # polygons every round: no arcs, and the threshold restored afterwards
    assert profiling.main(["rays10-length", "--stages", "--repeats", "2", "--arc-pairs", "0"]) == 0
    out = capsys.readouterr().out
    assert "planar._polygon_round" in out and "arcs._ellipse_crossings" not in out
    assert hexdesign.sets.planar._ARC_PAIRS == pairs
