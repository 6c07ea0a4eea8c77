"""Thick links refused up front with the size they would need (issue 15); the
reproducers of issue 15 as named cases of the same certified computation."""

from __future__ import annotations

from pathlib import Path

import pytest

from hexdesign import ProblemTooLargeError, allowable_region, load_problem
from hexdesign.cli import main
from hexdesign.constraints.interference import thick

DATA = Path(__file__).parents[1] / "data"


def test_estimate_grows_with_pairs_segments_and_precision() -> None:
    w = (0.0, 0.0, 40.0, 40.0)
    base = thick.expected_bytes(10, 5, 1.0, w, 4e-3)
    assert thick.expected_bytes(20, 5, 1.0, w, 4e-3) == 2 * base
    assert thick.expected_bytes(10, 10, 1.0, w, 4e-3) == 2 * base
    assert thick.expected_bytes(10, 5, 1.0, w, 4e-3 / 16) >= 4 * base  # two levels deeper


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
