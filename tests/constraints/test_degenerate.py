"""Numerical degeneracies of the length regions, each named, each against the brute force."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import hexdesign
from bruteforce import SQRT2, grid, length_margin, length_valid
from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.model.problem import Leg, Problem, Trajectory, Window

ALPHA = (35.0, 145.0, 155.0, 265.0, 275.0, 25.0)
BETA = (85.0, 95.0, 205.0, 215.0, 325.0, 335.0)


def _agree(problem: Problem, n: int = 200, *, tolerance: float = 1e-5) -> hexdesign.Regions:
    """Assert the regions match the brute force away from the boundaries; return them."""
    regions = hexdesign.allowable_region(problem, tolerance=tolerance)
    for geom in (regions.common, *regions.legs):
        assert geom.is_valid
    R1, r1 = grid(regions.window.bounds, n)
    per_leg, common = length_valid(problem, R1, r1)
    margin = length_margin(problem, R1, r1)
    slack = SQRT2 * regions.error_bound * (1 + 1e-9) + 1e-9 * regions.window.size
    for k, geom in enumerate(regions.legs):
        shapely.prepare(geom)
        got = shapely.contains_xy(geom, R1, r1)
        bad = got != per_leg[:, k]
        assert np.all(margin[bad, k] <= slack), f"leg {k + 1}: {bad.sum()} designs disagree"
    got = shapely.contains_xy(regions.common, R1, r1)
    bad = got != common
    assert np.all(margin[bad].min(axis=1) <= slack)
    return regions


def _robot(alpha=ALPHA, beta=BETA, rho=(25.0, 50.0)) -> tuple[Leg, ...]:
    return tuple(Leg(a, b, *rho) for a, b in zip(alpha, beta, strict=True))


def test_tangent_minimal_and_maximal_ellipses():
    # rho_min very close to rho_max: the allowed ring is a sliver between tangent-like conics
    problem = Problem(_robot(rho=(39.99, 40.0)), (Trajectory(((0, 0, 20),)),))
    _agree(problem, 300)


def test_maximal_ellipse_shrunk_to_a_point():
    # the pose is exactly rho_max away from the plane of a and R b: the ellipse is one point
    leg = Leg(0.0, 90.0, 0.0, 20.0)
    problem = Problem((leg,), (Trajectory(((0, 0, 20),)),), window=Window((0, 10), (0, 10)))
    regions = hexdesign.allowable_region(problem)
    assert regions.is_empty and regions.empty_reason


def test_alpha_equals_beta_at_zero_tilt_is_a_strip():
    problem = Problem(
        _robot(alpha=(0, 120, 240), beta=(0, 120, 240), rho=(20.0, 30.0)),
        (Trajectory(((1, 2, 22), (3, -1, 24))),),
        window=Window((0, 40), (0, 40)),
    )
    regions = _agree(problem)
    # the leg region is a band along R1 = r1, unbounded but clipped to the window
    b = regions.legs[0].bounds
    assert b[2] - b[0] > 30 and b[3] - b[1] > 30


def _bounds_hold(problem: Problem, n: int = 200, *, tolerance: float = 1e-5) -> None:
    """Assert the inner regions hold only valid designs and the outer ones every valid one."""
    inner = hexdesign.allowable_region(problem, tolerance=tolerance, bound="inner")
    outer = hexdesign.allowable_region(problem, tolerance=tolerance, bound="outer")
    R1, r1 = grid(inner.window.bounds, n)
    verts = shapely.get_coordinates(shapely.GeometryCollection([inner.common, *inner.legs]))
    R1, r1 = np.concatenate([R1, verts[:, 0]]), np.concatenate([r1, verts[:, 1]])
    per_leg, common = length_valid(problem, R1, r1)
    margin = length_margin(problem, R1, r1)
    rounding = 1e-9 * inner.window.size
    for k in range(len(problem.legs)):
        got = shapely.intersects_xy(inner.legs[k], R1, r1)
        assert np.all(margin[got & ~per_leg[:, k], k] <= rounding), f"inner, leg {k + 1}"
        got = shapely.intersects_xy(outer.legs[k], R1, r1)
        assert np.all(margin[~got & per_leg[:, k], k] <= rounding), f"outer, leg {k + 1}"
    got = shapely.intersects_xy(inner.common, R1, r1)
    assert np.all(margin[got & ~common].min(axis=1) <= rounding), "inner"
    got = shapely.intersects_xy(outer.common, R1, r1)
    assert np.all(margin[~got & common].min(axis=1) <= rounding), "outer"


@pytest.mark.parametrize("tilt", [5.960464477539063e-08, 1e-5])
def test_alpha_equals_beta_at_a_tiny_tilt_keeps_every_bound(tilt):
    # L^T L singular to 1e-19 (or 3e-14) of its size: the length sets are strips,
    # fitted to the window from each bound's side (the lam_small terms they leave
    # out reach 1e-9 of rho^2 in the window).
    problem = Problem(
        _robot(alpha=(0, 120, 240), beta=(0, 120, 240), rho=(20.0, 30.0)),
        (Trajectory(((1, 2, 22), (3, -1, 24)), (tilt, 0.0, tilt)),),
        window=Window((0, 40), (0, 40)),
    )
    _agree(problem)
    _bounds_hold(problem)


@pytest.mark.parametrize("tilt", [5.960464477539063e-08, -1e-11])
def test_a_tangent_minimal_sliver_at_a_tiny_tilt(tilt):
    # The pose is rho_min away from the line of the near-strips: the minimal sets are
    # slivers ending in the window, which an outer strip would run past. Drawn as long
    # ellipses (or dropped, when thinner than rounding), not refused.
    problem = Problem(
        _robot(alpha=(0, 120, 240), beta=(0, 120, 240), rho=(30.0, 40.0)),
        (Trajectory(((0.0, 0.0, 30.0), (0.0, 5.0, 30.0)), (tilt, tilt, tilt)),),
    )
    _agree(problem)
    _bounds_hold(problem)


def test_opposite_attachments_R_b_equals_minus_a():
    problem = Problem(
        _robot(alpha=(0, 120, 240), beta=(180, 300, 60), rho=(20.0, 40.0)),
        (Trajectory(((0, 0, 25), (2, 2, 27))),),
        window=Window((0, 40), (0, 40)),
    )
    _agree(problem)


def test_vertical_and_zero_length_segments_and_repeated_points():
    problem = Problem(
        _robot(),
        (
            Trajectory(((0, 0, 20), (0, 0, 30))),
            Trajectory(((2, 1, 25), (2, 1, 25), (4, 1, 25), (4, 1, 25))),
        ),
    )
    _agree(problem)


def test_designs_on_the_axes_R1_zero_and_r1_zero():
    problem = Problem(_robot(), (Trajectory(((0, 0, 30), (3, 0, 31))),))
    regions = _agree(problem)
    R1 = np.array([0.0, 0.0, 10.0, 20.0])
    r1 = np.array([10.0, 20.0, 0.0, 0.0])
    verdicts = hexdesign.check_designs(problem, np.column_stack([R1, r1]))
    for v, x, y in zip(verdicts, R1, r1, strict=True):
        inside = regions.common.buffer(regions.error_bound).contains(shapely.Point(x, y))
        outside = not regions.common.buffer(-regions.error_bound).contains(shapely.Point(x, y))
        assert inside or not v
        assert outside or v


def test_a_sliver_thinner_than_the_tolerance_is_not_invalid_geometry():
    # the minimal ellipse nearly fills the maximal one: what is left is thinner than 1e-6
    problem = Problem(_robot(rho=(40.0 - 1e-7, 40.0)), (Trajectory(((0, 0, 20),)),))
    regions = hexdesign.allowable_region(problem)
    for geom in (regions.common, *regions.legs):
        assert geom.is_valid
        assert geom.area < 1e-4


@pytest.mark.parametrize("scale", [1e-3, 1e4])
def test_relative_accuracy_holds_at_micrometre_and_metre_scales(scale):
    base = Problem(
        _robot(),
        (
            Trajectory(((0, 0, 20), (10, 10, 20))),
            Trajectory(((5, 0, 20), (-10, 10, 20)), (0, 20, 0)),
        ),
    )
    scaled = Problem(
        tuple(Leg(g.alpha, g.beta, g.rho_min * scale, g.rho_max * scale) for g in base.legs),
        tuple(
            Trajectory(tuple(tuple(c * scale for c in p) for p in t.path), t.orientation)
            for t in base.trajectories
        ),
    )
    a = hexdesign.allowable_region(base)
    b = hexdesign.allowable_region(scaled)
    assert b.error_bound == pytest.approx(a.error_bound * scale, rel=1e-9)
    for ga, gb in zip(a.legs, b.legs, strict=True):
        back = shapely.affinity.scale(gb, 1 / scale, 1 / scale, origin=(0, 0))
        assert back.symmetric_difference(ga).area <= 4 * a.error_bound * max(ga.length, 1e-12)
    _agree(scaled, 150)


def test_too_large_a_problem_is_refused_up_front():
    many = tuple(Trajectory(((0, 0, 20 + i * 1e-3), (1, 0, 20 + i * 1e-3))) for i in range(2))
    problem = Problem(_robot(), many)
    with pytest.raises(ProblemTooLargeError, match="exceeds"):
        hexdesign.allowable_region(problem, max_sets=10)
