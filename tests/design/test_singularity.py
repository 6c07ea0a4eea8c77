"""Singularities: the degree of det J, exact roots, the check kind and the free region.

Every reference here is a dense evaluation of ``det J`` built directly from
``A_i``, ``B_i`` and scipy's rotations, independently of the module's Jacobian.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import hexdesign
from hexdesign.check import check_kinds
from hexdesign.check.singularity import (
    DEGREE,
    analyse_segments,
    det_coefficients,
    segment_table,
    unit_interval_roots,
)
from hexdesign.design.singularity import _design_polynomials, singularity_free_region
from hexdesign.model.errors import ProblemError
from hexdesign.model.problem import Leg, Problem, Trajectory
from hexdesign.outputs.geojson import singularity_features

TRAJECTORIES = (
    Trajectory(((0, 0, 20), (10, 10, 20)), (0, 0, 0), "T0"),
    Trajectory(((5, 0, 20), (-10, 10, 20)), (0, 20, 0), "T2"),
    Trajectory(((0, 0, 25), (0, 0, 35)), (30, 10, -30), "lift"),
)


def singular_problem() -> Problem:
    """Legs in pairs 104 degrees apart on the base and 118 on the platform, the
    demo's motions: its singular designs cross the allowable region."""
    alpha = [k * 120 + s * 52.0 for k in range(3) for s in (-1, 1)]
    beta = [k * 120 + 115.0 + s * 59.0 for k in range(3) for s in (-1, 1)]
    legs = tuple(
        Leg(alpha=a % 360, beta=b % 360, rho_min=25, rho_max=50)
        for a, b in zip(alpha, beta, strict=True)
    )
    return Problem(legs=legs, trajectories=TRAJECTORIES, name="singular")


def dense_det(problem: Problem, R1: float, r1: float, t: int, k: int, lams: np.ndarray):
    """det J and det J~ at ``lams`` on segment ``k`` of trajectory ``t``, from A_i, B_i."""
    traj = problem.trajectories[t]
    path = np.asarray(traj.path, float).reshape(-1, 3)
    m1, m2 = (path[k], path[k + 1]) if len(path) > 1 else (path[0], path[0])
    rot = Rotation.from_euler(problem.euler, traj.orientation, degrees=True).as_matrix()
    al = np.radians([leg.alpha for leg in problem.legs])
    be = np.radians([leg.beta for leg in problem.legs])
    A = R1 * np.stack([np.cos(al), np.sin(al), 0 * al], axis=-1)
    Bp = r1 * np.stack([np.cos(be), np.sin(be), 0 * be], axis=-1) @ rot.T
    C = m1 + lams[:, None] * (m2 - m1)
    B = C[:, None, :] + Bp[None]
    s = B - A[None]
    J = np.concatenate([s, np.cross(B - C[:, None, :], s)], axis=-1)
    det = np.linalg.det(J)
    return det, det / (r1**3 * np.prod(np.linalg.norm(s, axis=-1), axis=-1))


def items_of(problem: Problem):
    for t, traj in enumerate(problem.trajectories):
        for k in range(max(len(traj.path) - 1, 1)):
            yield t, k


# --------------------------------------------------------------------------- the maths


def test_det_has_degree_three_in_lambda_and_two_on_horizontal_segments():
    rng = np.random.default_rng(3)
    lams = np.linspace(0.0, 1.0, 9)
    for _ in range(10):
        legs = tuple(
            Leg(alpha=a, beta=b, rho_min=1, rho_max=100) for a, b in rng.uniform(0, 360, (6, 2))
        )
        m1 = rng.normal(size=3) * 5 + (0, 0, 30)
        d = rng.normal(size=3) * 10
        flat = d * (1, 1, 0)
        for step, degree in ((d, 3), (flat, 2)):
            traj = Trajectory((tuple(m1), tuple(m1 + step)), tuple(rng.uniform(-40, 40, 3)))
            problem = Problem(legs=legs, trajectories=(traj,))
            R1, r1 = rng.uniform(5, 40, 2)
            det, _ = dense_det(problem, R1, r1, 0, 0, lams)
            coef = np.polynomial.polynomial.polyfit(lams, det, 8)
            scale = np.max(np.abs(det))
            assert np.all(np.abs(coef[degree + 1 :]) < 1e-8 * scale)
            assert abs(coef[degree]) > 1e-6 * scale  # and the bound is reached


def test_det_factors_as_R1_cubed_r1_cubed_times_a_cubic_of_total_degree_three():
    problem = singular_problem()
    window = hexdesign.Window(R1=(0.0, 50.0), r1=(0.0, 50.0))
    poly = _design_polynomials(problem, window)
    i, j, k = np.indices((4, 4, 4))
    high = np.abs(poly.coeffs[:, i + j + k > DEGREE])
    assert np.max(high) < 1e-9 * np.max(np.abs(poly.coeffs))
    # The lambda^3 coefficient does not depend on the design: only (0, 0, 3) survives.
    assert np.max(np.abs(poly.coeffs[:, 1:, :, 3])) < 1e-9 * np.max(np.abs(poly.coeffs))
    assert np.max(np.abs(poly.coeffs[:, :, 1:, 3])) < 1e-9 * np.max(np.abs(poly.coeffs))


def test_interpolated_polynomial_equals_det_at_random_lambdas():
    rng = np.random.default_rng(7)
    problem = singular_problem()
    table = segment_table(problem)
    designs = rng.uniform(2, 45, (20, 2))
    coeffs = det_coefficients(
        table.base, table.platform, table.start, table.step, designs[:, 0], designs[:, 1]
    )
    lams = rng.uniform(0, 1, 50)
    for n, (R1, r1) in enumerate(designs):
        for s, (t, k) in enumerate(items_of(problem)):
            det, _ = dense_det(problem, R1, r1, t, k, lams)
            poly = np.polynomial.polynomial.polyval(lams, coeffs[n, s])
            assert np.allclose(poly, det, rtol=1e-9, atol=1e-10 * np.max(np.abs(det)))


# --------------------------------------------------------------------------- exact roots


@pytest.mark.parametrize(
    ("coeffs", "expected"),
    [
        ([1.0, 1.0], []),
        ([-0.25, 0.0, 1.0], [(0.5, 1)]),
        ([0.25, -1.0, 1.0], [(0.5, 2)]),
        ([-0.125, 0.75, -1.5, 1.0], [(0.5, 3)]),
        ([0.0, -1.0, 0.0, 1.0], [(0.0, 1), (1.0, 1)]),
        ([0.0, 0.0, 1.0], [(0.0, 2)]),
        ([3.0], []),
        ([1.0, 0.0, 1.0], []),
    ],
)
def test_unit_interval_roots_of_known_polynomials(coeffs, expected):
    found = unit_interval_roots(coeffs)
    assert [m for _, m in found] == [m for _, m in expected]
    assert np.allclose([x for x, _ in found], [x for x, _ in expected], atol=1e-15)


def test_unit_interval_roots_rejects_the_zero_polynomial():
    with pytest.raises(ValueError, match="nonzero polynomial"):
        unit_interval_roots([0.0, 0.0])


@settings(max_examples=60)
@given(
    roots=st.lists(st.floats(-0.5, 1.5), min_size=1, max_size=3),
    lead=st.floats(0.01, 1e4) | st.floats(-1e4, -0.01),
)
def test_unit_interval_roots_finds_the_roots_it_is_given(roots, lead):
    roots = sorted(roots)
    assume_apart = all(b - a > 1e-3 for a, b in itertools.pairwise(roots))
    if not assume_apart or any(abs(r) < 1e-3 or abs(r - 1) < 1e-3 for r in roots):
        return  # near-multiple or end roots: the float coefficients may move them
    coeffs = lead * np.polynomial.polynomial.polyfromroots(roots)
    found = unit_interval_roots(coeffs)
    inside = [r for r in roots if 0 <= r <= 1]
    assert len(found) == len(inside)
    assert np.allclose([x for x, _ in found], inside, atol=1e-9)
    assert all(m == 1 for _, m in found)


# --------------------------------------------------------------------------- the check


def test_roots_agree_with_sign_changes_of_det_on_10001_lambdas():
    problem = singular_problem()
    table = segment_table(problem)
    grid = np.stack(np.meshgrid(np.linspace(2, 45, 7), np.linspace(2, 45, 7)), -1).reshape(-1, 2)
    result = analyse_segments(table, grid[:, 0], grid[:, 1])
    lams = np.linspace(0.0, 1.0, 10001)
    crossings = 0
    for n, (R1, r1) in enumerate(grid):
        for s, (t, k) in enumerate(items_of(problem)):
            det, _ = dense_det(problem, R1, r1, t, k, lams)
            change = np.nonzero(np.sign(det[:-1]) != np.sign(det[1:]))[0]
            roots = result.roots[n, s][np.isfinite(result.roots[n, s])]
            crossing = roots[result.crossing[n, s][: len(roots)]]
            assert len(change) == len(crossing), (R1, r1, t, k)
            for j, lam in zip(change, crossing, strict=True):
                assert lams[j] - 1e-12 <= lam <= lams[j + 1] + 1e-12
            assert result.singular[n, s] == bool(len(roots))
            crossings += len(change)
    assert crossings >= 5  # the test problem has singular designs


def test_margin_is_a_certified_lower_bound_of_the_smallest_normalised_det():
    problem = hexdesign.example_problem("demo")
    table = segment_table(problem)
    rng = np.random.default_rng(11)
    designs = rng.uniform(5, 45, (15, 2))
    result = analyse_segments(table, designs[:, 0], designs[:, 1])
    lams = np.linspace(0.0, 1.0, 10001)
    for n, (R1, r1) in enumerate(designs):
        for s, (t, k) in enumerate(items_of(problem)):
            assert not result.singular[n, s]
            _, normalised = dense_det(problem, R1, r1, t, k, lams)
            smallest = np.min(np.abs(normalised))
            value = result.value[n, s]
            assert value <= smallest * (1 + 1e-12)
            assert value >= smallest * (1 - 1e-3)
            assert abs(normalised[round(result.lam[n, s] * 10000)]) <= smallest * 1.01


def test_singularity_is_an_opt_in_check_kind():
    problem = singular_problem()
    assert "singularity" not in hexdesign.check_design(problem, 40.0, 10.0).kinds
    verdict = hexdesign.check_design(problem, 40.0, 10.0, kinds=("length", "singularity"))
    assert verdict.kinds == ("length", "singularity")
    items = [it for it in verdict.items if it.kind == "singularity"]
    assert [it.segment for it in items] == [0, 0, 0]
    assert all(it.legs == (1, 2, 3, 4, 5, 6) and it.limit == 0.0 for it in items)
    failing = [it for it in items if not it.ok]
    assert failing and all(it.failing and it.failing[0][0] == it.failing[0][1] for it in failing)
    assert any("det J margin" in line and "lambda in" in line for line in verdict.reasons())
    free = hexdesign.check_design(problem, 20.0, 20.0, kinds=("singularity",))
    assert free and all(it.margin > 0 for it in free.items)
    assert check_kinds(False) is None
    assert check_kinds(True)[-1] == "singularity"
    assert "singularity" not in check_kinds(True)[:-1]


def test_a_zero_radius_is_singular_all_along():
    problem = singular_problem()
    for R1, r1 in ((0.0, 10.0), (20.0, 0.0)):
        verdict = hexdesign.check_design(problem, R1, r1, kinds=("singularity",))
        assert not verdict
        assert all(it.failing == ((0.0, 1.0),) and it.value == -math.inf for it in verdict.items)
        assert verdict.to_dict()["items"][0]["value"] is None


def test_structurally_singular_robot_is_singular_all_along():
    # alpha_i = beta_i, no rotation: every leg meets the vertical axis through C.
    legs = tuple(Leg(alpha=a, beta=a, rho_min=1, rho_max=90) for a in range(0, 360, 60))
    problem = Problem(legs=legs, trajectories=(Trajectory(((0, 0, 30), (5, 0, 30))),))
    verdict = hexdesign.check_design(problem, 20.0, 10.0, kinds=("singularity",))
    assert not verdict and verdict.items[0].failing == ((0.0, 1.0),)


def test_singularity_needs_six_legs():
    legs = tuple(Leg(alpha=a, beta=a + 30, rho_min=1, rho_max=90) for a in range(0, 360, 90))
    problem = Problem(legs=legs, trajectories=(Trajectory(((0, 0, 30), (5, 0, 30))),))
    with pytest.raises(ProblemError, match="expected 6 legs"):
        hexdesign.check_design(problem, 20.0, 10.0, kinds=("singularity",))
    with pytest.raises(ProblemError, match="expected 6 legs"):
        singularity_free_region(problem)


# --------------------------------------------------------------------------- the region


@pytest.fixture(scope="module")
def free_region():
    problem = singular_problem()
    return problem, singularity_free_region(problem, resolution=0.4)


def _dense_singular(problem: Problem, designs: np.ndarray) -> np.ndarray:
    lams = np.linspace(0.0, 1.0, 1001)
    out = np.zeros(len(designs), bool)
    for n, (R1, r1) in enumerate(designs):
        for t, k in items_of(problem):
            det, _ = dense_det(problem, R1, r1, t, k, lams)
            if np.any(np.sign(det[:-1]) != np.sign(det[1:])):
                out[n] = True
                break
    return out


def test_inner_region_holds_no_singular_design(free_region):
    problem, region = free_region
    inner, outer = region
    assert inner.area > 0 and outer.area > inner.area
    assert shapely.contains(outer.buffer(1e-9), inner)
    rng = np.random.default_rng(5)
    w = region.window
    pts = rng.uniform((w.R1[0], w.r1[0]), (w.R1[1], w.r1[1]), (4000, 2))
    pts = pts[shapely.contains_xy(inner, pts[:, 0], pts[:, 1])][:200]
    assert not _dense_singular(problem, pts).any()
    # and the exact check agrees
    assert not analyse_segments(segment_table(problem), pts[:, 0], pts[:, 1]).singular.any()


def test_outer_region_holds_every_singularity_free_grid_design(free_region):
    problem, region = free_region
    w = region.window
    g = np.stack(
        np.meshgrid(np.linspace(*w.R1, 21)[1:], np.linspace(*w.r1, 21)[1:]), axis=-1
    ).reshape(-1, 2)
    singular = _dense_singular(problem, g)
    assert 0 < singular.sum() < len(g)
    outside = ~shapely.intersects_xy(region.outer, g[:, 0], g[:, 1])
    assert not np.any(outside & ~singular)
    # the gap between the bounds is a band of cells of the stated size
    h = region.resolution
    assert 0.2 < h <= 0.4 and region.error_bound == pytest.approx(h * math.sqrt(2))
    assert region.cells["unknown"] > 0
    gap = shapely.difference(region.outer, region.inner)
    assert gap.area <= region.cells["unknown"] * h**2 * (1 + 1e-9)


def test_region_can_be_clipped_to_the_allowable_region(free_region):
    problem, _ = free_region
    regions = hexdesign.allowable_region(problem, bound="inner")
    clipped = singularity_free_region(problem, allowable=regions, resolution=0.4)
    assert clipped.clipped and clipped.cells["skipped"] > 0
    assert clipped.inner.area > 0 and clipped.inner.area < regions.area
    assert shapely.contains(regions.common.buffer(1e-9), clipped.outer)
    assert shapely.contains(clipped.outer.buffer(1e-9), clipped.inner)


def test_features_and_summary(free_region):
    _, region = free_region
    feats = singularity_features(region)
    assert [f["properties"]["bound"] for f in feats] == ["inner", "outer"]
    assert all(f["properties"]["region"] == "singularity_free" for f in feats)
    assert feats[0]["properties"]["area"] == pytest.approx(region.inner.area)
    assert set(region.summary()) >= {"inner_area", "outer_area", "resolution", "cells"}


def test_a_singularity_free_problem_is_free_but_along_R1_0():
    region = singularity_free_region(hexdesign.example_problem("demo"))
    w, h = region.window, region.resolution
    assert region.cells["singular"] == 0
    assert region.outer.equals(shapely.box(*w.bounds).normalize()) or shapely.box(
        *w.bounds
    ).difference(region.outer).area == pytest.approx(0.0, abs=1e-9)
    # det J~ = R1^3 Q / prod rho_i vanishes at R1 = 0: the first column of cells is unknown.
    strip = shapely.box(w.R1[0] + 2 * h, w.r1[0], w.R1[1], w.r1[1])
    assert strip.difference(region.inner).area == pytest.approx(0.0, abs=1e-9)


def test_bad_resolution_is_refused():
    with pytest.raises(ValueError, match="resolution"):
        singularity_free_region(singular_problem(), resolution=-1.0)
