"""Link interference over motions that turn: the margin and the inner/outer gap.

Run ``python -m benchmarks.motions_interference`` (about half a minute). For each
case, ``allowable_region`` with ``bound="inner"`` then ``"outer"`` (the second reuses
the first's turning computation), and prints the CPU time, the certified clearance
margin ``Regions.interference_margin``, the interference kind's areas, and the robot's
inner/outer band ``Regions.gap`` (see ``docs/method.md``, "Link interference over
turning motions").
"""

from __future__ import annotations

import time
from dataclasses import replace

import hexdesign
from hexdesign.model.loading import parse_problem
from hexdesign.model.problem import Interference, Problem


def _workspace_case() -> Problem:
    legs = [
        {"alpha": 120 * k + 15 * s, "beta": 120 * k + 60 - 45 * s, "rho_min": 30, "rho_max": 46}
        for k in range(3)
        for s in (-1, 1)
    ]
    ws = {
        "centre": [0, 0, 38],
        "translation": {"x": [-1, 1], "z": [-2, 2]},
        "rotation": {"x": [-5, 5], "y": [-4, 4], "z": [-6, 6]},
        "pivot": [0, 0, 5],
    }
    return parse_problem({"legs": legs, "workspaces": [ws], "interference": {"link_diameter": 2}})


def _cases() -> list[tuple[str, Problem, float]]:
    def example(name: str, d: float) -> Problem:
        return replace(hexdesign.example_problem(name), interference=Interference(d))

    return [
        ("telescope-hexapod, link_diameter 20 mm", example("telescope-hexapod", 20.0), 1e-3),
        ("the tests' workspace, link_diameter 2", _workspace_case(), 3e-3),
        ("motion-base, link_diameter 0.08 m", example("motion-base", 0.08), 1e-3),
    ]


def main() -> None:
    for name, problem, tolerance in _cases():
        t = time.process_time()
        inner = hexdesign.allowable_region(problem, tolerance=tolerance, bound="inner")
        outer = hexdesign.allowable_region(problem, tolerance=tolerance, bound="outer")
        cpu = time.process_time() - t
        ki = inner.kinds["interference"].common.area
        ko = outer.kinds["interference"].common.area
        print(
            f"{name} (tolerance {tolerance:g}): CPU {cpu:.1f} s; margin "
            f"{inner.interference_margin:.3g}; interference kind area inner {ki:.4g} / outer "
            f"{ko:.4g}; robot area inner {inner.area:.4g} / outer {outer.area:.4g}; gap "
            f"{inner.gap:.3g} ({inner.gap / inner.window.size:.2%} of the window)"
        )


if __name__ == "__main__":
    main()
