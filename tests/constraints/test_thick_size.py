"""Thick links refused up front with the size they would need (issue 15); the
reproducers of issue 15 as named cases of the same certified computation."""

from __future__ import annotations

import tracemalloc
from pathlib import Path
from typing import Any

import pytest

from hexdesign import ProblemTooLargeError, allowable_region, load_problem
from hexdesign.cli import main
from hexdesign.constraints.interference import thick

DATA = Path(__file__).parents[1] / "data"


def test_estimate_grows_with_pairs_segments_and_precision() -> None:
    w = (0.0, 0.0, 40.0, 40.0)

    def e(pairs: int, segments: int, tau: float = 4e-3) -> int:
        return thick.expected_bytes(pairs, segments, 1.0, w, tau)

    # The pairs run one after the other: a pair adds only what it keeps, the same for each.
    kept = e(1, 5) - e(0, 5)
    assert 0 < kept and e(20, 5) - e(10, 5) == 10 * kept
    assert e(20, 5) < 2 * e(10, 5)
    # One pair's working arrays: a part per cell and a part per (cell, segment) row.
    per_segment = e(0, 6) - e(0, 5)
    assert per_segment > 0 and e(0, 10) - e(0, 5) == 5 * per_segment
    assert e(10, 5, 4e-3 / 16) >= 4 * e(10, 5)  # two levels deeper


@pytest.mark.parametrize(
    "name", ["slow_flat_thick.yaml", "slow_thick_links_7legs.yaml", "slow_thick_links_8legs.yaml"]
)
def test_estimate_bounds_the_measured_peak(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # The estimate that decides the refusal is above the peak of the arrays actually
    # allocated (tracemalloc: numpy's included), the whole region's computation at that.
    asked: list[int] = []
    estimate = thick.expected_bytes

    def recorded(*args: Any) -> int:
        asked.append(estimate(*args))
        return asked[-1]

    monkeypatch.setattr(thick, "expected_bytes", recorded)
    problem = load_problem(DATA / name)
    thick.clear_cache()
    tracemalloc.start()
    try:
        allowable_region(problem)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(asked) == 1
    assert peak <= asked[0]


def test_too_large_is_refused_before_any_work(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(thick, "MAX_THICK_BYTES", 1024)
    problem = load_problem(DATA / "slow_thick_links_8legs.yaml")
    with pytest.raises(
        ProblemTooLargeError,
        match=r"thick links would need about .* GiB \(28 link pairs x 2 segments",
    ):
        allowable_region(problem)


def test_too_large_is_exit_2(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(thick, "MAX_THICK_BYTES", 1024)
    assert main(["region", str(DATA / "slow_flat_thick.yaml")]) == 2
    assert "thick links would need about" in capsys.readouterr().err


def test_flat_thick_reproducer() -> None:
    # All links in the base plane: the thick-link computation, with its stated bound.
    regions = allowable_region(load_problem(DATA / "slow_flat_thick.yaml"))
    assert not regions.common.is_empty
    assert regions.error_bound > 0
    assert "interference" in regions.kinds


def test_eight_legs_reproducer_says_why_legs_are_empty() -> None:
    # About 3 s of CPU (was 15 s, behind --run-slow): the thick-link quadtrees of 28 pairs.
    regions = allowable_region(load_problem(DATA / "slow_thick_links_8legs.yaml"))
    empty = [i for i, leg in enumerate(regions.legs) if leg.is_empty]
    assert empty and all(regions.leg_reasons[i] for i in empty)


def test_seven_legs_reproducer_bounds_are_nested_and_explain_the_empty_legs() -> None:
    # `region slow_thick_links_7legs.yaml --bounds` (145 s once; about 2 s now): inner
    # inside outer leg by leg; every design sampled between them has a clearance
    # within tau of the diameter (the brute force, from the 3-D geometry); every
    # empty leg named with the pair that interferes.
    import numpy as np
    import shapely
    from tests import bruteforce_interference as bf

    from hexdesign.constraints.interference import clearance_tolerance

    problem = load_problem(DATA / "slow_thick_links_7legs.yaml")
    inner = allowable_region(problem, bound="inner")
    outer = allowable_region(problem, bound="outer")
    assert len(inner.legs) == len(outer.legs) == 7
    tau = clearance_tolerance(inner.error_bound, inner.window.bounds)
    e = bf.sampling_error(problem, 97)
    d = problem.interference.link_diameter
    rng = np.random.default_rng(7)
    sampled = 0
    for k in range(7):
        a = inner.kinds["interference"].legs[k]
        b = outer.kinds["interference"].legs[k]
        assert a.difference(b).area <= 1e-9 * max(b.area, 1.0)
        band = b.difference(a)
        if band.is_empty or band.area == 0.0:
            continue
        x0, y0, x1, y1 = band.bounds
        xy = rng.uniform((x0, y0), (x1, y1), size=(200_000, 2))
        xy = xy[shapely.contains_xy(band, xy[:, 0], xy[:, 1])][:150]
        mine = [p for p, pair in enumerate(bf.leg_pairs(problem)) if k in (pair.i, pair.j)]
        m = bf.clearance(problem, xy[:, 0], xy[:, 1], 97)[:, mine].min(axis=1) - d
        assert (m >= -tau - 1e-9).all() and (m <= tau + e + 1e-9).all()
        sampled += len(xy)
    assert sampled > 100
    empty = [i for i, leg in enumerate(inner.legs) if leg.is_empty]
    assert empty and len(empty) < 7
    assert all("interfere" in inner.leg_reasons[i] for i in empty)
