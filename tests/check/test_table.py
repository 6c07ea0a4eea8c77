"""check_table: the verdicts of many designs as arrays (issue 15)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from hexdesign import check_designs, check_table, example_problem, load_problem

DATA = Path(__file__).parents[1] / "data"


@pytest.mark.parametrize("name", ["demo", "merlet-both", "merlet-interference", "thick-links"])
def test_check_table_equals_check_designs(name: str) -> None:
    problem = example_problem(name)
    rng = np.random.default_rng(11)
    n = 12 if name == "thick-links" else 300  # the thick-link check costs ~0.1 s a design
    designs = rng.uniform(0, 60, size=(n, 2))
    table = check_table(problem, designs)
    verdicts = check_designs(problem, designs)
    assert table.valid.tolist() == [bool(v) for v in verdicts]
    assert table.margin.tolist() == [v.margin for v in verdicts]
    assert table.kinds == verdicts[0].kinds
    assert len(table) == n


def test_check_table_empty_and_bad_input() -> None:
    problem = load_problem(DATA / "base.yaml")
    assert len(check_table(problem, np.zeros((0, 2)))) == 0
    with pytest.raises(ValueError, match="finite"):
        check_table(problem, [(np.nan, 1.0)])


@pytest.mark.slow
def test_a_million_designs_in_bounded_memory() -> None:
    """One million designs through check_table, peak memory measured in a fresh process."""
    script = textwrap.dedent(
        f"""
        import json
        import numpy as np
        from hexdesign import check_table, load_problem
        problem = load_problem({str(DATA / "base.yaml")!r})
        designs = np.random.default_rng(0).uniform(0, 70, size=(1_000_000, 2))
        def high_water_mb():  # this process's peak resident memory (ru_maxrss survives exec)
            for line in open("/proc/self/status"):
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
        before = high_water_mb()
        table = check_table(problem, designs)
        print(json.dumps({{"n": len(table), "valid": int(table.valid.sum()),
                          "before_mb": before, "peak_mb": high_water_mb()}}))
        """
    )
    res = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=1800
    )
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    assert got["n"] == 1_000_000 and 0 < got["valid"] < 1_000_000
    assert got["peak_mb"] < 400, got  # a few hundred MB at most, whatever n
