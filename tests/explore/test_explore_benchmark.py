"""Smoke test of ``python -m benchmarks.explore``: it runs and reports; no timing is asserted.

The numbers belong to docs/explore.md. Screenshots are not taken here (the docs'
images are rewritten only by ``--screenshots``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def test_benchmark_reports_its_numbers(browser: Any, tmp_path: Path) -> None:
    # ``browser`` only skips this test where chromium or Playwright is missing.
    out = tmp_path / "explore.json"
    cmd = [sys.executable, "-m", "benchmarks.explore", "--repeats", "3", "--json", str(out)]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert "input -> region redrawn" in done.stdout
    report = json.loads(out.read_text())
    for key in ("input_to_region_ms", "server_region_compute_ms", "in_process_region_ms"):
        stats = report[key]
        assert stats["n"] == 3 and 0 < stats["min"] <= stats["median"] <= stats["max"]
    # The page's latency includes the server's compute of the same requests.
    assert report["input_to_region_ms"]["median"] > report["server_region_compute_ms"]["min"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["explore.json"]
