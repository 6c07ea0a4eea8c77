"""Cross-check of the leg-length regions against the brute-force reference.

For each problem the engine's regions are sampled on a grid of designs over
``regions.window`` and compared with :mod:`bruteforce`, which computes the leg
lengths from the 3-D geometry. Wherever the two disagree, the reference margin of
the leg concerned must be at most ``sqrt(2) * regions.error_bound`` (the argument
is in ``bruteforce``'s docstring): a disagreement farther from every boundary is a
bug. The problems here have no joint limits and no interference, so the whole
robot's regions must agree with the length reference too.
"""

from __future__ import annotations

import functools
import re
from typing import Any, NamedTuple

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

import hexdesign
from bruteforce import SQRT2, grid, length_margin, length_valid
from hexdesign.model.problem import Leg, Problem, Trajectory, Window

TOLERANCE = 1e-5  # relative to the window size, as passed to the engine
TARGET = 1e-4  # the product target: error_bound <= TARGET * window.size
GRID = 300
HYPOTHESIS_GRID = 120

# ---------------------------------------------------------------- the problems

MERLET_ALPHA = (35.0, 145.0, 155.0, 265.0, 275.0, 25.0)
MERLET_BETA = (85.0, 95.0, 205.0, 215.0, 325.0, 335.0)

TRAJECTORY_0 = Trajectory(
    path=((0.0, 0.0, 20.0), (10.0, 10.0, 20.0)), orientation=(0.0, 0.0, 0.0), name="trajectory 0"
)
TRAJECTORY_2 = Trajectory(
    path=((5.0, 0.0, 20.0), (-10.0, 10.0, 20.0)), orientation=(0.0, 20.0, 0.0), name="trajectory 2"
)


def _legs(alphas, betas, rho_min, rho_max) -> tuple[Leg, ...]:
    n = len(alphas)
    lows = rho_min if isinstance(rho_min, tuple) else (rho_min,) * n
    highs = rho_max if isinstance(rho_max, tuple) else (rho_max,) * n
    return tuple(
        Leg(alpha=a, beta=b, rho_min=lo, rho_max=hi)
        for a, b, lo, hi in zip(alphas, betas, lows, highs, strict=True)
    )


def _merlet_legs(rho_min=30.0, rho_max=40.0) -> tuple[Leg, ...]:
    return _legs(MERLET_ALPHA, MERLET_BETA, rho_min, rho_max)


def _window(hi: float) -> Window:
    return Window(R1=(0.0, hi), r1=(0.0, hi))


TILTED_ALPHA = (10.0, 110.0, 130.0, 230.0, 250.0, 350.0)
TILTED_BETA = (50.0, 70.0, 170.0, 190.0, 290.0, 310.0)
TILTED_TRAJECTORIES = (
    Trajectory(
        path=((0.0, 0.0, 35.0), (5.0, 3.0, 36.0), (8.0, -2.0, 38.0)),
        orientation=(10.0, 15.0, 5.0),
        name="polyline a",
    ),
    Trajectory(
        path=((-3.0, 2.0, 40.0), (0.0, 6.0, 37.0), (2.0, 8.0, 39.0), (-1.0, 9.0, 41.0)),
        orientation=(30.0, 40.0, 0.0),
        name="polyline b",
    ),
    Trajectory(
        path=((1.0, 1.0, 33.0), (-4.0, -3.0, 36.0)), orientation=(-20.0, 10.0, 25.0), name="c"
    ),
)


# Heights like 20.37 keep the degenerate cases' straight boundaries off the grid's
# diagonals, so that no grid design sits exactly on a boundary.


class Case(NamedTuple):
    """A problem and what its grid must show for the comparison not to be vacuous."""

    problem: Problem
    legs_mixed: bool  # the reference has both classes on the grid for every leg
    common_mixed: bool  # ... and for the whole robot


CASES: dict[str, Case] = {
    # The appendix robot. Trajectory 0's common region is empty while no leg's is
    # (stated in the issue); asserted on its own below.
    "merlet-trajectory0": Case(
        Problem(legs=_merlet_legs(), trajectories=(TRAJECTORY_0,), window=_window(60.0)),
        legs_mixed=True,
        common_mixed=False,
    ),
    # ZXZ, theta = 20; the engine picks the window.
    "merlet-trajectory2-default-window": Case(
        Problem(legs=_merlet_legs(), trajectories=(TRAJECTORY_2,), euler="ZXZ"),
        legs_mixed=True,
        common_mixed=False,
    ),
    "merlet-both-trajectories-wider-limits": Case(
        Problem(
            legs=_merlet_legs(22.0, 48.0),
            trajectories=(TRAJECTORY_0, TRAJECTORY_2),
            window=_window(80.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    "tilted-polylines-xyz": Case(
        Problem(
            legs=_legs(TILTED_ALPHA, TILTED_BETA, 25.0, 55.0),
            trajectories=TILTED_TRAJECTORIES,
            euler="xyz",
            window=_window(100.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    "tilted-polylines-ZYX-per-leg-limits": Case(
        Problem(
            legs=_legs(
                TILTED_ALPHA,
                TILTED_BETA,
                (25.0, 30.0, 28.0, 26.0, 30.0, 27.0),
                (55.0, 52.0, 50.0, 55.0, 53.0, 54.0),
            ),
            trajectories=TILTED_TRAJECTORIES,
            euler="ZYX",
            window=_window(100.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    # alpha_i == beta_i at zero tilt: rho depends on r1 - R1 only, the ellipses are strips.
    "alpha-equals-beta": Case(
        Problem(
            legs=_legs((0.0, 120.0, 240.0), (0.0, 120.0, 240.0), 25.0, 40.0),
            trajectories=(
                Trajectory(path=((0.0, 0.0, 20.37), (3.0, 2.0, 21.0), (6.0, 2.0, 21.0))),
            ),
            window=_window(60.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    # beta_i = alpha_i + 180 at zero tilt: R b = -a, rho depends on R1 + r1 only.
    "antipodal-attachments": Case(
        Problem(
            legs=_legs((0.0, 120.0, 240.0), (180.0, 300.0, 60.0), 25.0, 40.0),
            trajectories=(Trajectory(path=((0.0, 0.0, 20.37), (2.0, -3.0, 22.0))),),
            window=_window(60.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    # Horizontal segment at zero tilt: the distance-to-line conic is a strip.
    "horizontal-segment": Case(
        Problem(
            legs=_merlet_legs(25.0, 40.0),
            trajectories=(Trajectory(path=((-6.0, 0.0, 28.0), (6.0, 0.0, 28.0))),),
            window=_window(60.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    "vertical-segment": Case(
        Problem(
            legs=_merlet_legs(25.0, 45.0),
            trajectories=(Trajectory(path=((2.0, 1.0, 22.0), (2.0, 1.0, 34.0))),),
            window=_window(60.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    "single-pose": Case(
        Problem(
            legs=_merlet_legs(),
            trajectories=(Trajectory(path=((3.0, -2.0, 25.0),), orientation=(0.0, 15.0, 0.0)),),
            window=_window(60.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    "zero-length-segment": Case(
        Problem(
            legs=_merlet_legs(25.0, 40.0),
            trajectories=(
                Trajectory(
                    path=((0.0, 0.0, 25.0), (0.0, 0.0, 25.0), (4.0, 3.0, 27.0)),
                    orientation=(20.0, 10.0, -5.0),
                ),
            ),
            window=_window(60.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    "rho-min-zero": Case(
        Problem(
            legs=_merlet_legs(0.0, 40.0),
            trajectories=(TRAJECTORY_2,),
            window=_window(60.0),
        ),
        legs_mixed=True,
        common_mixed=True,
    ),
    # No design reaches z = 1000 with legs of at most 40: every region is empty.
    "out-of-reach": Case(
        Problem(
            legs=_merlet_legs(),
            trajectories=(
                Trajectory(path=((0.0, 0.0, 1000.0), (5.0, 0.0, 1000.0)), name="far away"),
            ),
            window=_window(60.0),
        ),
        legs_mixed=False,
        common_mixed=False,
    ),
}

IDS = list(CASES)


@functools.cache
def _regions(case_id: str) -> Any:
    return hexdesign.allowable_region(CASES[case_id].problem, tolerance=TOLERANCE)


@functools.cache
def _reference(case_id: str) -> tuple[np.ndarray, ...]:
    """Grid designs, per-leg and common validity and margins, over the engine's window."""
    problem = CASES[case_id].problem
    R1, r1 = grid(_regions(case_id).window.bounds, GRID)
    per_leg, common = length_valid(problem, R1, r1)
    return R1, r1, per_leg, common, length_margin(problem, R1, r1)


# ---------------------------------------------------------------- checks


def _inside(geom: Any, R1: np.ndarray, r1: np.ndarray) -> np.ndarray:
    shapely.prepare(geom)
    return np.asarray(shapely.contains_xy(geom, R1, r1), dtype=bool)


def _slack(regions: Any) -> float:
    return SQRT2 * regions.error_bound * (1 + 1e-9) + 1e-9 * regions.window.size


def _regions_to_compare(regions: Any) -> list[tuple[str, Any, tuple[Any, ...]]]:
    kind = regions.kinds["length"]
    return [("whole robot", regions.common, regions.legs), ("length kind", kind.common, kind.legs)]


def _assert_agrees(problem, regions, R1, r1, per_leg, common, margin) -> int:
    """Assert every disagreement is within the error bound; return how many there were."""
    slack = _slack(regions)
    disagreements = 0
    for label, common_geom, leg_geoms in _regions_to_compare(regions):
        assert len(leg_geoms) == len(problem.legs)
        checks = [
            (f"leg {k}", geom, per_leg[:, k], margin[:, k]) for k, geom in enumerate(leg_geoms)
        ]
        # The whole robot is misclassified only next to a boundary of some leg.
        checks.append(("common", common_geom, common, margin.min(axis=1)))
        for name, geom, truth, leg_margin in checks:
            differ = _inside(geom, R1, r1) != truth
            disagreements += int(differ.sum())
            bad = differ & (leg_margin > slack)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                pytest.fail(
                    f"{label}, {name}: {int(bad.sum())} of {len(R1)} designs misclassified "
                    f"beyond the error bound; e.g. (R1, r1) = ({R1[i]!r}, {r1[i]!r}): "
                    f"reference says {'inside' if truth[i] else 'outside'}, margin "
                    f"{leg_margin[i]!r} > sqrt(2) * error_bound = {slack!r}"
                )
    return disagreements


def _assert_well_formed(problem, regions) -> None:
    window = regions.window
    lo_R1, lo_r1, hi_R1, hi_r1 = window.bounds
    assert lo_R1 < hi_R1 and lo_r1 < hi_r1
    assert np.isfinite(regions.error_bound) and regions.error_bound >= 0.0
    box = shapely.box(*window.bounds).buffer(1e-9 * window.size, join_style="mitre")
    for label, common_geom, leg_geoms in _regions_to_compare(regions):
        assert len(leg_geoms) == len(problem.legs)
        for name, geom in [
            ("common", common_geom),
            *((f"leg {k}", g) for k, g in enumerate(leg_geoms)),
        ]:
            where = f"{label}, {name}"
            assert isinstance(geom, shapely.Geometry), where
            assert shapely.is_valid(geom), f"{where}: {shapely.is_valid_reason(geom)}"
            if geom.is_empty:
                continue
            assert geom.geom_type in {"Polygon", "MultiPolygon"}, where
            assert shapely.covers(box, geom), f"{where} leaves the window {window.bounds}"
    assert bool(regions) == (not regions.common.is_empty)
    if not regions:
        assert isinstance(regions.empty_reason, str) and regions.empty_reason.strip()


# ---------------------------------------------------------------- tests per problem


@pytest.mark.parametrize("case_id", IDS)
def test_regions_are_valid_and_inside_the_window(case_id):
    _assert_well_formed(CASES[case_id].problem, _regions(case_id))


@pytest.mark.parametrize("case_id", IDS)
def test_error_bound_meets_the_target(case_id):
    regions = _regions(case_id)
    assert regions.error_bound <= TARGET * regions.window.size


@pytest.mark.parametrize("case_id", [i for i in IDS if CASES[i].problem.window is not None])
def test_the_problem_window_is_used(case_id):
    assert _regions(case_id).window.bounds == CASES[case_id].problem.window.bounds


@pytest.mark.parametrize("case_id", IDS)
def test_grid_shows_both_classes(case_id):
    # Guards the comparison against passing vacuously: the grid must cross boundaries.
    case = CASES[case_id]
    _, _, per_leg, common, margin = _reference(case_id)
    if case.legs_mixed:
        for k in range(per_leg.shape[1]):
            assert per_leg[:, k].any() and not per_leg[:, k].all(), f"leg {k}"
    if case.common_mixed:
        assert common.any() and not common.all()
    # Most of the grid is far from every boundary, where any disagreement is a bug.
    far = margin.min(axis=1) > _slack(_regions(case_id))
    assert far.mean() > 0.5


@pytest.mark.parametrize("case_id", IDS)
def test_lengths_agree_with_bruteforce(case_id):
    problem = CASES[case_id].problem
    regions = _regions(case_id)
    _assert_agrees(problem, regions, *_reference(case_id))


def test_merlet_trajectory0_common_region_is_empty_but_no_leg_region_is():
    regions = _regions("merlet-trajectory0")
    _, _, per_leg, common, _ = _reference("merlet-trajectory0")
    assert not common.any()
    assert per_leg.any(axis=0).all()
    assert not regions
    assert regions.common.is_empty and regions.kinds["length"].common.is_empty
    assert regions.empty_reason.strip()
    for k, geom in enumerate(regions.legs):
        assert geom.area > 0.0, f"leg {k}"
        assert regions.kinds["length"].legs[k].area > 0.0, f"leg {k}"


def test_out_of_reach_trajectory_gives_an_empty_region_with_a_reason():
    case_id = "out-of-reach"
    regions = _regions(case_id)
    _, _, per_leg, common, _ = _reference(case_id)
    assert not per_leg.any() and not common.any()
    assert bool(regions) is False
    assert regions.common.is_empty
    reason = regions.empty_reason
    assert isinstance(reason, str) and reason.strip()
    assert re.search(r"\bleg|trajector|far away", reason, flags=re.IGNORECASE), reason


# ---------------------------------------------------------------- random robots


_angle = st.floats(0.0, 360.0, allow_nan=False, allow_subnormal=False)
_coordinate = st.floats(-10.0, 10.0, allow_nan=False, allow_subnormal=False)
_step = st.floats(-6.0, 6.0, allow_nan=False, allow_subnormal=False)


@st.composite
def random_problems(draw) -> Problem:
    """1-6 legs with random angles and limits; one trajectory of 1-3 short segments, tilt <= 30.

    The limits are drawn relative to the trajectory's height, so that most legs can
    reach it and the regions are neither empty nor the whole window.
    """
    height = draw(st.floats(5.0, 40.0, allow_subnormal=False))
    point = np.array([draw(_coordinate), draw(_coordinate), height])
    path = [tuple(float(c) for c in point)]
    for _ in range(draw(st.integers(1, 3))):
        point = point + np.array([draw(_step), draw(_step), draw(_step)])
        path.append(tuple(float(c) for c in point))
    legs = []
    for _ in range(draw(st.integers(1, 6))):
        rho_max = height + draw(st.floats(5.0, 30.0, allow_subnormal=False))
        rho_min = draw(st.floats(0.0, rho_max - 5.0, allow_subnormal=False))
        legs.append(Leg(alpha=draw(_angle), beta=draw(_angle), rho_min=rho_min, rho_max=rho_max))
    # ZXZ: the tilt of the platform is theta.
    orientation = (
        draw(st.floats(-180.0, 180.0, allow_subnormal=False)),
        draw(st.floats(0.0, 30.0, allow_subnormal=False)),
        draw(st.floats(-180.0, 180.0, allow_subnormal=False)),
    )
    size = draw(st.floats(30.0, 100.0, allow_subnormal=False))
    # Mostly the given window; sometimes the engine's default.
    window = None if draw(st.integers(0, 3)) == 0 else Window(R1=(0.0, size), r1=(0.0, size))
    return Problem(
        legs=tuple(legs),
        trajectories=(Trajectory(path=tuple(path), orientation=orientation),),
        euler="ZXZ",
        window=window,
    )


@seed(19950401)
@settings(
    max_examples=30,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(problem=random_problems())
def test_random_robots_agree_with_bruteforce(problem):
    regions = hexdesign.allowable_region(problem, tolerance=TOLERANCE)
    _assert_well_formed(problem, regions)
    assert regions.error_bound <= TARGET * regions.window.size
    if problem.window is not None:
        assert regions.window.bounds == problem.window.bounds
    R1, r1 = grid(regions.window.bounds, HYPOTHESIS_GRID)
    per_leg, common = length_valid(problem, R1, r1)
    _assert_agrees(problem, regions, R1, r1, per_leg, common, length_margin(problem, R1, r1))
