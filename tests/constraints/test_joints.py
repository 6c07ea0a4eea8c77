"""Passive-joint limits: loading errors, cone sections, the joints kind, check and plots."""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import numpy as np
import pytest
import shapely
from hypothesis import given, seed, settings
from hypothesis import strategies as st

import hexdesign
from hexdesign.check import check_design
from hexdesign.constraints import Context, joints
from hexdesign.geometry import stacked_geometry
from hexdesign.model.problem import Cone, JointLimit, Leg, Problem, Trajectory, Window
from hexdesign.sets.conics import cone_sections, line_in_cone

MINIMAL: dict[str, Any] = {
    "legs": [
        {"alpha": 35, "beta": 85, "rho_min": 30, "rho_max": 40},
        {"alpha": 145, "beta": 95, "rho_min": 30, "rho_max": 40},
    ],
    "trajectories": [{"path": [[0, 0, 20], [10, 10, 20]]}],
}


def with_joints(joints_: dict[str, Any] | None = None, **leg0: Any) -> dict[str, Any]:
    data = copy.deepcopy(MINIMAL)
    if joints_ is not None:
        data["joints"] = joints_
    data["legs"][0].update(leg0)
    return data


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("data", "location", "match"),
    [
        (
            with_joints({"base": {"pyramid": [[1, 0, 0], [0, 0, 0]]}}),
            "joints.base.pyramid[1]",
            r"expected a non-zero vector, got \[0, 0, 0\]",
        ),
        (
            with_joints(platform_joint={"pyramid": [[0, 0, 0]]}),
            "legs[0].platform_joint.pyramid[0]",
            r"expected a non-zero vector",
        ),
        (
            with_joints({"base": {"cone": {"axis": [0, 0, 1], "half_angle": 0}}}),
            "joints.base.cone.half_angle",
            r"expected 0 < half_angle <= 90 degrees, got 0",
        ),
        (
            with_joints({"platform": {"cone": {"axis": [0, 0, -1], "half_angle": 90.5}}}),
            "joints.platform.cone.half_angle",
            r"expected 0 < half_angle <= 90 degrees, got 90.5",
        ),
        (
            with_joints(base_joint={"cone": {"axis": [0, 0, 1], "half_angle": -5}}),
            "legs[0].base_joint.cone.half_angle",
            r"expected 0 < half_angle <= 90 degrees, got -5",
        ),
        (
            with_joints(
                {"base": {"frame": "world", "cone": {"axis": [0, 0, 1], "half_angle": 30}}}
            ),
            "joints.base.frame",
            r"expected one of 'radial', 'base', got string 'world'",
        ),
        (
            with_joints({"base": {"frame": "platform", "pyramid": [[1, 0, 0]]}}),
            "joints.base.frame",
            r"the frame 'platform' is for platform joints",
        ),
        (
            with_joints(platform_joint={"frame": "base", "pyramid": [[1, 0, 0]]}),
            "legs[0].platform_joint.frame",
            r"expected one of 'radial', 'platform' \(the frame 'base' is for base joints\)",
        ),
        (
            with_joints({"platform": {"cone": {"axis": [0, 0, 0], "half_angle": 30}}}),
            "joints.platform.cone.axis",
            r"expected a non-zero vector",
        ),
        (
            with_joints({"base": {"frame": "radial"}}),
            "joints.base",
            r"expected at least one of 'pyramid', 'cone', got neither",
        ),
    ],
)
def test_bad_joint_limits_are_rejected_by_the_loader(data, location, match):
    with pytest.raises(hexdesign.ProblemError, match=match) as info:
        hexdesign.parse_problem(data)
    assert info.value.location == location


def test_conics_reject_bad_input_too():
    M = np.zeros((1, 3, 2))
    with pytest.raises(ValueError, match=r"axis: expected non-zero vectors"):
        cone_sections([[0, 0, 0]], [30.0], [[0, 0, 1]], M)
    with pytest.raises(ValueError, match=r"half_angle: expected degrees in \(0, 90\]"):
        cone_sections([[0, 0, 1]], [95.0], [[0, 0, 1]], M)


# --------------------------------------------------------------------------- cone sections


def _random_sections(rng: np.random.Generator, n: int, *, rank_one: int = 0) -> Any:
    """Random cone sections, with the hard cases in blocks of ``n // 8``.

    Rank one; nearly rank one (``sigma_2`` down to 1e-10); the apex on or near the
    plane (down to 1e-15); a generator nearly parallel to the plane (parabolas and
    long ellipses or thin hyperbolas); half-angles of 90 and a hair below.
    """

    def unit(v: np.ndarray) -> np.ndarray:
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    a = unit(rng.normal(size=(n, 3)))
    b = unit(rng.normal(size=(n, 3)))
    c = unit(rng.normal(size=(n, 3)))
    C = rng.normal(size=(n, 3)) * 3
    h = rng.uniform(1, 90, n)
    q = n // 8
    b[:rank_one] = -a[:rank_one]  # M = [a, -a]: rank one
    near = slice(q, 2 * q)
    b[near] = unit(-a[near] + rng.normal(size=(q, 3)) * 10 ** rng.uniform(-10, -2, (q, 1)))
    M = np.stack([a, b], axis=-1)
    apex = slice(2 * q, 3 * q)
    C[apex] = np.einsum("nij,nj->ni", M[apex], rng.normal(size=(q, 2)) * 3)
    C[apex] += unit(rng.normal(size=(q, 3))) * 10 ** rng.uniform(-15, -1, (q, 1))
    C[2 * q] = M[2 * q] @ np.array([0.5, -0.25])  # exactly on the plane: a wedge
    flat = slice(3 * q, 4 * q)
    normal = unit(np.cross(M[flat, :, 0], M[flat, :, 1]))
    tilt = np.radians(h[flat]) + 10 ** rng.uniform(-12, -1, q) * rng.choice([-1, 1], q)
    c[flat] = unit(np.cos(tilt)[:, None] * normal + np.sin(tilt)[:, None] * unit(M[flat, :, 0]))
    h[-10:] = 90.0
    h[-20:-10] = 90.0 - 10 ** rng.uniform(-9, 0, 10)  # nearly flat
    return cone_sections(c, h, C, M)


def _boundary_distance(line: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance from points to a boundary polyline (NaN rows separate pieces)."""
    parts = [p[~np.isnan(p[:, 0])] for p in np.split(line, np.flatnonzero(np.isnan(line[:, 0])))]
    geom = shapely.MultiLineString([p for p in parts if len(p) > 1])
    return np.asarray(shapely.distance(shapely.points(points), geom))


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
def test_cone_section_polygons_meet_their_bound(bound):
    rng = np.random.default_rng(3)
    sets = _random_sections(rng, 400, rank_one=10)
    window, eps = (-5.0, -5.0, 5.0, 5.0), 1e-2
    polys = sets.polygons(window, eps, bound)
    fine = sets.arcs(window, eps / 100)  # the boundaries, sampled much more finely
    X = rng.uniform(-5, 5, (10000, 2))
    values = sets.values(X)
    truth = values >= 0.0
    kinds = {"empty": 0, "partial": 0}
    for i, poly in enumerate(polys):
        assert shapely.is_valid(poly)
        inside = np.asarray(shapely.contains_xy(poly, X[:, 0], X[:, 1]))
        sure = np.abs(values[i]) > 1e-9  # rounding may put designs on the boundary either way
        if bound in ("plain", "inner"):
            assert not (inside & ~truth[i] & sure).any(), i
        else:
            assert not (~inside & truth[i] & sure).any(), i
        assert len(shapely.get_coordinates(poly)) < 1000
        wrong = inside != truth[i]
        if wrong.any():
            # Every misclassified point is within eps of the set's boundary.
            dist = _boundary_distance(fine[i], X[wrong])
            assert dist.max() <= 1.02 * eps, (i, dist.max())
        kinds["empty" if poly.is_empty else "partial"] += 1
    assert kinds["empty"] > 30 and kinds["partial"] > 150


def test_cone_section_cases_by_hand():
    # w = (x, y, 1): the plane z = 1 cut by cones with a vertical or tilted axis.
    M = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    window = (-10.0, -10.0, 10.0, 10.0)

    def one(axis, half, offset=(0.0, 0.0, 1.0), matrix=M):
        sets = cone_sections([axis], [half], [offset], matrix[None])
        return (
            sets,
            sets.polygons(window, 1e-4, "inner")[0],
            sets.polygons(window, 1e-4, "outer")[0],
        )

    # A circle of radius tan 30.
    _, inner, outer = one((0, 0, 1), 30.0)
    r = math.tan(math.radians(30))
    assert inner.area < math.pi * r * r < outer.area
    assert outer.area - inner.area < 2 * math.pi * r * 2e-4
    # A parabola: a generator is horizontal (lean + half-angle = 90); unbounded, clipped.
    t = math.radians(50)
    _, inner, outer = one((math.sin(t), 0, math.cos(t)), 40.0)
    assert inner.area > 0 and inner.bounds[2] == pytest.approx(10.0)
    # A hyperbola branch: the axis leans beyond the half-angle.
    t = math.radians(70)
    sets, inner, outer = one((math.sin(t), 0, math.cos(t)), 40.0)
    assert inner.area > 0 and inner.within(outer)
    assert (
        sets.contains(np.array([[9.0, 0.0]]))[0, 0]
        and not sets.contains(np.array([[-9.0, 0.0]]))[0, 0]
    )
    # The apex in the plane: w = (x, y, 0) + 0, a wedge, exact from both sides.
    flat = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    _, inner, outer = one((1.0, 0.0, 0.1), 60.0, offset=(0.0, 0.0, 0.0), matrix=flat)
    assert inner.area > 0 and shapely.symmetric_difference(inner, outer).area < 1e-9
    assert shapely.Point(5.0, 0.0).within(inner) and not shapely.Point(-5.0, 0.0).within(outer)
    # The other nappe: the axis points down, nothing is allowed in the plane z = 1.
    _, inner, outer = one((0, 0, -1), 30.0)
    assert inner.is_empty and outer.is_empty
    # A right angle: the half-space z >= 0 holds the whole plane z = 1.
    _, inner, outer = one((0, 0, 1), 90.0)
    assert inner.equals(shapely.box(*window)) and outer.equals(shapely.box(*window))
    # Rank one: w = (x + y, 0, 1) depends on x + y only: a strip.
    rank_one = np.array([[1.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    _, inner, _ = one((0, 0, 1), 45.0, matrix=rank_one)
    expected = shapely.Polygon([(-10, 9), (-10, 10), (-9, 10), (10, -9), (10, -10), (9, -10)])
    assert (
        shapely.symmetric_difference(inner, expected.intersection(shapely.box(*window))).area < 1e-9
    )


def test_huge_nearly_parabolic_ellipse_stays_cheap():
    # Axis leaning just short of the half-angle: an ellipse of semi-axis ~1e6 around the window.
    t = math.radians(50 - 1e-5)
    sets = cone_sections(
        [[math.sin(t), 0, math.cos(t)]], [40.0], [[0, 0, 1]], np.eye(3)[:, :2][None]
    )
    poly = sets.polygons((-10.0, -10.0, 10.0, 10.0), 1e-4, "outer")[0]
    assert 0 < len(poly.exterior.coords) < 2000
    assert sets.contains(np.array([[9.9, 0.0]]))[0, 0]
    assert poly.contains(shapely.Point(9.9, 0.0)) and not poly.contains(shapely.Point(-9.9, 0.0))


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
def test_focused_polygons_meet_their_bound_inside_the_focus(bound):
    # Each set accurate only inside its own polygon F of support lines (a random
    # convex polygon): inner polygons still inside the set everywhere, outer ones
    # holding it inside F, and inside F every misclassified design within eps of the
    # boundary, as without a focus; and no more vertices than without it.
    rng = np.random.default_rng(11)
    sets = _random_sections(rng, 400, rank_one=10)
    window, eps = (-5.0, -5.0, 5.0, 5.0), 1e-2
    dirs = joints._directions(16)
    centres = rng.uniform(-4, 4, (len(sets), 1, 2))
    blobs = centres + rng.normal(size=(len(sets), 6, 2)) * rng.uniform(0.2, 3, (len(sets), 1, 1))
    levels = np.max(np.einsum("npj,kj->npk", blobs, dirs), axis=1)  # (n, k)
    polys = sets.polygons(window, eps, bound, focus=(dirs, levels))
    plain = sets.polygons(window, eps, bound)
    fine = sets.arcs(window, eps / 100)
    X = rng.uniform(-5, 5, (10000, 2))
    values = sets.values(X)
    truth = values >= 0.0
    in_focus = np.all(X @ dirs.T <= levels[:, None, :], axis=2)  # (n, p)
    fewer = 0
    for i, poly in enumerate(polys):
        assert shapely.is_valid(poly)
        inside = np.asarray(shapely.contains_xy(poly, X[:, 0], X[:, 1]))
        sure = np.abs(values[i]) > 1e-9
        if bound in ("plain", "inner"):
            assert not (inside & ~truth[i] & sure).any(), i
        else:
            assert not (~inside & truth[i] & sure & in_focus[i]).any(), i
        wrong = (inside != truth[i]) & in_focus[i]
        if wrong.any():
            dist = _boundary_distance(fine[i], X[wrong])
            assert dist.max() <= 1.02 * eps, (i, dist.max())
        n_focus = len(shapely.get_coordinates(poly))
        n_plain = len(shapely.get_coordinates(plain[i]))
        assert n_focus <= n_plain + 8, i  # (clipping may add a few)
        fewer += n_focus < n_plain
    assert fewer >= 20


def test_a_focus_that_misses_the_set_leaves_it_coarse():
    # A circle of radius 1 and a focus far from it: no refinement at all (the first
    # 32 chords), but still inside the disc.
    M = np.array([[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    sets = cone_sections([[0, 0, 1]], [45.0], [[0, 0, 1]], M)
    window = (-2.0, -2.0, 2.0, 2.0)
    dirs = joints._directions(4)  # the box [1.5, 2] x [1.5, 2]
    levels = np.array([2.0, 2.0, -1.5, -1.5])
    coarse = sets.polygons(window, 1e-6, "inner", focus=(dirs, levels))[0]
    full = sets.polygons(window, 1e-6, "inner")[0]
    assert len(coarse.exterior.coords) == 34  # 33 points (the first twice) and the closing one
    assert len(full.exterior.coords) > 300
    assert coarse.area < np.pi and coarse.difference(full).area < 1e-12


def test_empty_in_empty_out():
    sets = cone_sections(np.zeros((0, 3)), [], np.zeros((0, 3)), np.zeros((0, 3, 2)))
    assert len(sets.polygons((0, 0, 1, 1), 1e-3)) == 0
    assert sets.arcs((0, 0, 1, 1), 1e-3) == []


@seed(1995)
@settings(max_examples=60, deadline=None, database=None)
@given(
    p=st.tuples(*[st.floats(-5, 5)] * 3),
    d=st.tuples(*[st.floats(-5, 5)] * 3),
    c=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: math.hypot(*v) > 0.1),
    half=st.floats(1.0, 90.0),
)
def test_line_in_cone_matches_sampling(p, d, c, half):
    c_unit = np.asarray(c) / np.linalg.norm(c)
    k = 0.0 if half >= 90.0 else math.cos(math.radians(half))
    lo, hi = line_in_cone(np.array([p]), np.array([d]), c_unit[None], np.array([k]))
    t = np.linspace(-50, 50, 20001)
    w = np.asarray(p)[None] + t[:, None] * np.asarray(d)[None]
    ok = w @ c_unit >= k * np.linalg.norm(w, axis=1) - 1e-9
    # Every sample of the interval is in the cone (the interval itself: a sample just
    # past an end, within a slack on t, is outside by up to the slope times the slack,
    # which failed about 1 draw in 5,000 before though the interval was right).
    assert not ((t >= lo[0]) & (t <= hi[0]) & ~ok).any()
    # Every sample well inside the cone is in the interval (grown by a slack on t).
    strict = w @ c_unit >= k * np.linalg.norm(w, axis=1) + 1e-6
    assert not (strict & ~((t >= lo[0] - 1e-6) & (t <= hi[0] + 1e-6))).any()


# --------------------------------------------------------------------------- the kind


def _problem(**legs: Any) -> Problem:
    base = legs.pop("base_joint", None)
    platform = legs.pop("platform_joint", None)
    trajectories = legs.pop(
        "trajectories", (Trajectory(((0.0, 0.0, 30.0), (5.0, 0.0, 30.0)), name="T"),)
    )
    return Problem(
        legs=tuple(
            Leg(
                alpha=a,
                beta=a + 40.0,
                rho_min=20.0,
                rho_max=60.0,
                base_joint=base,
                platform_joint=platform,
            )
            for a in (0.0, 120.0, 240.0)
        ),
        trajectories=trajectories,
        window=Window((0.0, 50.0), (0.0, 50.0)),
    )


def test_applies_only_with_joint_limits():
    assert not joints.applies(_problem())
    assert joints.applies(_problem(base_joint=JointLimit(cone=Cone((0.0, 0.0, 1.0), 30.0))))
    assert "joints" not in hexdesign.allowable_region(_problem()).kinds


def test_a_leg_without_limits_is_free():
    problem = hexdesign.example_problem("spherical-robot")
    legs = list(problem.legs)
    legs[2] = Leg(legs[2].alpha, legs[2].beta, legs[2].rho_min, legs[2].rho_max)
    regions = hexdesign.allowable_region(
        Problem(legs=tuple(legs), trajectories=problem.trajectories)
    )
    kind = regions.kinds["joints"]
    assert kind.legs[2].equals(shapely.box(*regions.window.bounds))
    assert kind.why_empty == ("",) * 6


def _rays_problem(n: int, bound_cone: bool = True) -> Problem:
    """Merlet's robot on ``n`` rays from (0, 0, 50) (like the benchmarks), both cones."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    ends = np.array([0.0, 0.0, 50.0]) + 5.0 * np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)
    base = JointLimit(cone=Cone((0.0, 0.0, 1.0), 30.0))
    platform = JointLimit(cone=Cone((-0.3, 0.0, -1.0), 35.0)) if bound_cone else None
    alpha = (35.0, 145.0, 155.0, 265.0, 275.0, 25.0)
    beta = (85.0, 95.0, 205.0, 215.0, 325.0, 335.0)
    return Problem(
        legs=tuple(
            Leg(a, b, 40.0, 65.0, base_joint=base, platform_joint=platform)
            for a, b in zip(alpha, beta, strict=True)
        ),
        trajectories=tuple(
            Trajectory(((0.0, 0.0, 50.0), tuple(float(v) for v in e))) for e in ends
        ),
    )


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
def test_active_set_matches_every_section_on_a_grid(bound):
    # 150 rays, a base and a platform cone per leg: 300 sections per leg and cone,
    # of which the active set polygonises a few, each only near its leg's region.
    # On a grid, against the exact values of every section: inner regions inside the
    # exact set, outer ones holding it, and each misclassified design within the
    # error bound of a boundary (|g| / L <= eps, L the Lipschitz constant of g).
    problem = _rays_problem(150)
    regions = hexdesign.allowable_region(problem, bound=bound)
    ctx = Context(problem, stacked_geometry(problem), regions.window.bounds, regions.error_bound)
    sets = joints.joint_sets(ctx, cone_polygons=False)
    xs = np.linspace(*regions.window.R1, 101)
    ys = np.linspace(*regions.window.r1, 101)
    X = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    leg_of = sets.leg[sets.cone_rows]
    kind = regions.kinds["joints"]
    for leg in range(len(problem.legs)):
        point = sets.point[sets.cone_rows]  # every ray starts at point 0's place: once
        mine = np.flatnonzero((leg_of == leg) & ((point == 0) | (point % 2 == 1)))
        cones = sets.cones.take(mine)
        values = joints._cone_values(cones, X)[0]  # (sections, points)
        lipschitz = np.sqrt(2.0) * (1.0 + cones.cos_half)[:, None]
        exact = np.all(values >= -1e-9, axis=0)
        inside = np.asarray(shapely.contains_xy(kind.legs[leg], X[:, 0], X[:, 1]))
        near = np.min(np.abs(values) / lipschitz, axis=0) <= 1.01 * regions.error_bound
        on_edge = np.any(
            np.isclose(X, np.array(regions.window.bounds[:2]))
            | np.isclose(X, regions.window.bounds[2:]),
            axis=1,
        )
        wrong = (inside != exact) & ~on_edge
        assert not (wrong & ~near).any(), (leg, int((wrong & ~near).sum()))
        if bound == "inner":
            assert not (inside & ~exact & ~near).any()
        if bound == "outer":
            assert not (exact & ~inside & ~on_edge).any(), leg
        assert 0.2 < exact.mean() < 0.8


def test_active_set_polygonises_few_sections():
    # The point of the active set: of 2 x 201 distinct sections per leg, a few tens
    # are polygonised; the regions are the same (within eps) as intersecting all.
    problem = _rays_problem(200)
    geo = stacked_geometry(problem)
    window = hexdesign.regions.default_window(problem, geo)
    ctx = Context(problem, geo, window.bounds, 1e-5 * window.size)
    calls: list[int] = []
    original = joints.ConeSections.polygons

    def counting(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(len(self))
        return original(self, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(joints.ConeSections, "polygons", counting)
        kind = joints.compute(ctx)
    assert 0 < sum(calls) < 6 * 2 * 201 // 4
    every = joints.joint_sets(ctx)
    for leg, region in enumerate(kind.legs):
        rows = np.flatnonzero(every.leg == leg)
        full = joints._intersect(every.polygons[rows], ctx)
        diff = shapely.symmetric_difference(region, full)
        assert diff.area <= 2 * ctx.eps * full.length, leg
        assert shapely.hausdorff_distance(region, full) <= 2 * ctx.eps, leg


def test_sections_at_equal_points_are_used_once():
    # Two trajectories through the same point at the same orientation: that point's
    # sections once; at another orientation, twice.
    p, q, r = (0.0, 0.0, 30.0), (5.0, 0.0, 30.0), (0.0, 5.0, 30.0)
    problem = _problem(
        trajectories=(
            Trajectory((p, q)),
            Trajectory((p, r)),
            Trajectory((p, r), orientation=(0.0, 10.0, 0.0)),
        )
    )
    geo = stacked_geometry(problem)
    assert joints._distinct_points(geo).tolist() == [0, 1, 3, 4, 5]


def test_fast_screen_agrees_with_the_direct_values():
    # The screen's g = c . w - (cos h - 1e-9) |w| from the expanded |w|^2, against the
    # direct evaluation, within its stated bound e; near the apex it is the direct one.
    rng = np.random.default_rng(5)
    sets = _random_sections(rng, 800, rank_one=20)
    X = rng.uniform(-5, 5, (300, 2))
    screen = joints._Screen(sets)
    g, e = screen.values(np.arange(len(sets)), X)
    v, scale = joints._cone_values(sets, X)
    direct = v + scale
    size = np.linalg.norm(sets.offset, axis=1) + np.linalg.norm(sets.matrix, axis=(1, 2)) * 7.1
    assert np.all(np.abs(g - direct) <= e[:, None] + 1e-13 * size[:, None])
    assert (e == 0.0).sum() >= 10  # the sections with the apex near the points
    assert np.all(e <= 1e-11 * size)
    # Sub-batches and blocks of one section give the same values (to the bound).
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(joints, "_BLOCK", 1)
        g1, e1 = screen.values(np.arange(10, 60), X)
    assert np.allclose(e1, e[10:60], rtol=1e-12, atol=0.0)
    assert np.all(np.abs(g1 - g[10:60]) <= 2 * e1[:, None])


def test_support_polygon_is_valid_at_sharp_corners():
    # Many support lines through one corner of a square: their corners, rounded,
    # can cross; the polygon is their hull, valid, and holds the square.
    square = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]]) + 0.1
    for k in (4, 32, 128, 256):
        dirs = joints._directions(k)
        poly = joints._support_polygon(joints._support_levels(square, dirs), dirs)
        assert poly.is_valid and poly.geom_type == "Polygon"
        assert poly.buffer(1e-12).contains(shapely.Polygon(square))
        assert poly.area <= 6.0 * (1 + 1e-9) + (0 if k > 4 else 1e-9)


def test_face_half_planes_are_the_papers_lines():
    # Base pyramid face n, trajectory at zero tilt: the line L(R1, r1, lambda) = 0 is
    # R1 (-a . n) + r1 (b . n) + OC(lambda) . n = 0 (equation 7), at lambda = 0 and 1.
    n = (0.0, 1.0, -0.5)
    problem = _problem(base_joint=JointLimit(frame="base", pyramid=(n,)))
    geo = stacked_geometry(problem)
    ctx = Context(problem, geo, problem.window.bounds, 1e-4)  # type: ignore[union-attr]
    sets = joints.joint_sets(ctx)
    assert [sets.limits.label(0)] == ["base pyramid face 1"]
    nn = np.asarray(n) / np.linalg.norm(n)
    for row in range(2):  # leg 1 at both ends
        leg = problem.legs[0]
        a = np.array([math.cos(math.radians(leg.alpha)), math.sin(math.radians(leg.alpha)), 0.0])
        b = np.array([math.cos(math.radians(leg.beta)), math.sin(math.radians(leg.beta)), 0.0])
        w = np.array([-a @ nn, b @ nn])
        level = -(np.asarray(problem.trajectories[0].path[row]) @ nn)
        ux, uy, hi = sets.lines[row]
        assert np.allclose(np.array([ux, uy]) * np.linalg.norm(w), w)
        assert hi * np.linalg.norm(w) == pytest.approx(level)


def test_why_empty_names_leg_joint_face_and_trajectory():
    # A face that forbids every upward leg: face 2 normal (0, 0, 1) at the base.
    problem = _problem(base_joint=JointLimit(pyramid=((1.0, 0.0, -3.0), (0.0, 0.0, 1.0))))
    regions = hexdesign.allowable_region(problem)
    assert not regions
    reason = regions.kinds["joints"].why_empty[0]
    assert reason.startswith("leg 1: its base pyramid face 2 admits no design")
    assert "trajectories[0] ('T')" in reason
    assert "leg 1" in regions.empty_reason
    # Two faces each satisfiable, never together (dy <= -0.2 |dz| and dy >= 0.2 |dz|).
    problem = _problem(
        platform_joint=JointLimit(frame="platform", pyramid=((0.0, 1.0, -0.2), (0.0, -1.0, -0.2))),
        trajectories=(Trajectory(((0.0, 0.0, 30.0), (0.0, 0.0, 31.0)), name="lift"),),
    )
    reason = hexdesign.allowable_region(problem).kinds["joints"].why_empty[1]
    assert reason == (
        "leg 2: no design in the window satisfies its platform pyramid face 1 and "
        "platform pyramid face 2 together all along trajectories[0] ('lift')"
    )
    # A cone that cannot follow the whole trajectory, though each end alone can.
    problem = _problem(
        base_joint=JointLimit(frame="base", cone=Cone((0.0, 0.0, 1.0), 8.0)),
        trajectories=(Trajectory(((-5.0, 0.0, 30.0), (5.0, 0.0, 30.0)), name="wide"),),
    )
    kind = hexdesign.allowable_region(problem).kinds["joints"]
    assert kind.why_empty[0] == (
        "leg 1: no design in the window keeps it within its base cone all along trajectories[0] ('wide')"
    )


def test_reasons_come_from_the_empty_legs_polygons_alone():
    # compute() polygonises every section of the empty legs only, for their reasons:
    # the same reasons as from every polygon. Legs 2 and 3 empty, leg 1 not.
    problem = _problem(
        base_joint=JointLimit(frame="radial", cone=Cone((0.3, 0.0, 1.0), 20.0)),
        trajectories=(Trajectory(((-5.0, 0.0, 30.0), (5.0, 3.0, 30.0)), name="wide"),),
    )
    ctx = Context(problem, stacked_geometry(problem), problem.window.bounds, 1e-3)  # type: ignore[union-attr]
    kind = joints.compute(ctx)
    every = joints.joint_sets(ctx)
    empty = [g.is_empty for g in kind.legs]
    assert any(empty) and not all(empty)
    for i, geom in enumerate(kind.legs):
        assert kind.why_empty[i] == (joints._why_empty(ctx, every, i) if geom.is_empty else "")


def test_geojson_has_a_joints_feature():
    regions = hexdesign.allowable_region(hexdesign.example_problem("merlet-pyramid"))
    data = hexdesign.to_geojson(regions)
    feats = [f for f in data["features"] if f["properties"]["region"] == "joints"]
    assert len(feats) == 1 + 6
    whole = next(f for f in feats if "leg" not in f["properties"])
    assert whole["properties"]["area"] == pytest.approx(regions.kinds["joints"].common.area)
    json.dumps(data)


@pytest.mark.parametrize("name", ["merlet-pyramid", "spherical-robot"])
def test_examples_have_sensible_regions(name):
    problem = hexdesign.example_problem(name)
    assert joints.applies(problem)
    regions = hexdesign.allowable_region(problem)
    assert regions and regions.area > 0
    kind = regions.kinds["joints"]
    length = regions.kinds["length"]
    # The joints bite: the robot's region is smaller than the lengths' alone.
    assert regions.area < 0.9 * length.common.area
    assert all(g.area > 0 for g in kind.legs)
    point = regions.common.representative_point()
    verdict = check_design(problem, point.x, point.y)
    assert verdict, verdict.reasons()
    assert "joints" in verdict.kinds


# --------------------------------------------------------------------------- check


def _vertical_robot(half: float, tilt: float) -> Problem:
    """alpha_i = beta_i, R1 = r1, zero orientation: every leg vertical. Cone axes lean by ``tilt``."""
    t = math.radians(tilt)
    axis = (math.sin(t), 0.0, math.cos(t))
    return Problem(
        legs=tuple(
            Leg(
                alpha=a,
                beta=a,
                rho_min=10.0,
                rho_max=80.0,
                base_joint=JointLimit(frame="radial", cone=Cone(axis, half)),
                platform_joint=JointLimit(
                    frame="radial", pyramid=((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
                ),
            )
            for a in (0.0, 120.0, 240.0)
        ),
        trajectories=(Trajectory(((0.0, 0.0, 40.0), (0.0, 0.0, 60.0)), name="lift"),),
    )


def test_check_angles_are_analytic_for_vertical_legs():
    verdict = check_design(_vertical_robot(12.0, 10.0), 20.0, 20.0)
    assert verdict
    cones = [it for it in verdict.items if it.constraint == "base cone"]
    assert len(cones) == 3
    for item in cones:
        assert item.kind == "joints" and item.quantity == "angle" and item.bound == "upper"
        assert (
            item.value == pytest.approx(10.0)
            and item.limit == 12.0
            and item.margin == pytest.approx(2.0)
        )
    # Platform: direction B -> A is straight down; face (1, 0, 0) holds it on its plane
    # (angle 0, margin 0: valid), face (0, 0, 1) 90 degrees inside.
    face1 = [it for it in verdict.items if it.constraint == "platform pyramid face 1"]
    face2 = [it for it in verdict.items if it.constraint == "platform pyramid face 2"]
    assert all(it.value == pytest.approx(0.0, abs=1e-9) for it in face1)
    assert all(
        it.value == pytest.approx(-90.0) and it.margin == pytest.approx(90.0) for it in face2
    )
    failing = check_design(_vertical_robot(8.0, 10.0), 20.0, 20.0)
    assert not failing
    reasons = failing.reasons()
    assert len(reasons) == 3
    assert reasons[0] == (
        "leg 1, trajectory 'lift' segment 1: angle 10 > base cone 8 for lambda in [0, 1]"
    )


def test_check_failing_intervals_are_exact():
    # A base face whose plane the leg crosses mid-segment: the leg vector is
    # (x(lambda), 0, 40) with x = -10 + 20 lambda for R1 = r1 (alpha = beta = 0, path along x);
    # face n = (1, 0, 0) fails where x > 0, for lambda in (0.5, 1].
    problem = Problem(
        legs=(
            Leg(
                0.0,
                0.0,
                10.0,
                80.0,
                base_joint=JointLimit(frame="base", pyramid=((1.0, 0.0, 0.0),)),
            ),
        ),
        trajectories=(Trajectory(((-10.0, 0.0, 40.0), (10.0, 0.0, 40.0)), name="x"),),
    )
    verdict = check_design(problem, 15.0, 15.0, kinds=["joints"])
    (item,) = verdict.items
    assert not item.ok
    assert item.failing == ((0.5, 1.0),)
    assert item.value == pytest.approx(math.degrees(math.atan2(10.0, 40.0)))
    assert item.where.lam == 1.0
    # A cone around z of 10 degrees: fails where |x| > 40 tan 10.
    problem = Problem(
        legs=(
            Leg(
                0.0,
                0.0,
                10.0,
                80.0,
                base_joint=JointLimit(frame="base", cone=Cone((0.0, 0.0, 1.0), 10.0)),
            ),
        ),
        trajectories=problem.trajectories,
    )
    (item,) = check_design(problem, 15.0, 15.0, kinds=["joints"]).items
    edge = 40.0 * math.tan(math.radians(10.0))
    lo, hi = (10.0 - edge) / 20.0, (10.0 + edge) / 20.0
    assert item.failing == (pytest.approx((0.0, lo)), pytest.approx((hi, 1.0)))
    assert item.value == pytest.approx(math.degrees(math.atan2(10.0, 40.0)))
    # The worst angle can be inside the segment, where the leg passes closest to the
    # face's normal: here at lambda = 1/3, w = (-10, 0, 10).
    problem = Problem(
        legs=(
            Leg(
                0.0,
                0.0,
                10.0,
                80.0,
                base_joint=JointLimit(frame="base", pyramid=((-1.0, 1.0, 1.0),)),
            ),
        ),
        trajectories=(Trajectory(((-30.0, 0.0, 10.0), (30.0, 0.0, 10.0)), name="swing"),),
    )
    (item,) = check_design(problem, 15.0, 15.0, kinds=["joints"]).items
    lam = np.linspace(0, 1, 200001)
    w = np.stack([-30 + 60 * lam, np.zeros_like(lam), np.full_like(lam, 10.0)], axis=1)
    n = np.array([-1.0, 1.0, 1.0]) / math.sqrt(3)
    sampled = np.degrees(np.arcsin(w @ n / np.linalg.norm(w, axis=1)))
    assert item.value == pytest.approx(sampled.max(), abs=1e-6)
    assert item.value == pytest.approx(math.degrees(math.asin(math.sqrt(2 / 3))))
    assert item.where.lam == pytest.approx(1 / 3)


def test_check_names_and_order_of_items():
    problem = hexdesign.example_problem("merlet-pyramid")
    verdict = check_design(problem, 25.0, 5.0, kinds=["joints"])
    names = [it.constraint for it in verdict.items]
    assert names == [f"base pyramid face {j}" for j in (1, 2, 3, 4)] * 6
    assert [it.legs for it in verdict.items] == [(i,) for i in range(1, 7) for _ in range(4)]
    d = verdict.to_dict()
    assert d["kinds"] == ["joints"]
    json.dumps(d)
    # No joint limits: no joint items.
    assert check_design(_problem(), 20.0, 20.0, kinds=["joints"]).items == ()


# --------------------------------------------------------------------------- plots


def test_plot_joint_construction_draws_the_pencil_and_the_region():
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import PathPatch

    from hexdesign.outputs.plotting import plot_joint_construction

    problem = hexdesign.example_problem("merlet-pyramid")
    artists = plot_joint_construction(problem, leg=0)
    lines = [a for a in artists if isinstance(a, Line2D)]
    patches = [a for a in artists if isinstance(a, PathPatch)]
    assert len(lines) == 8  # 4 faces x (L0, L1)
    assert {line.get_linestyle() for line in lines} == {"-", "--"}
    assert patches and patches[0].get_linewidth() > 2
    ax = lines[0].axes
    assert "base joint" in ax.get_title()
    # Each face's two lines are parallel (the paper's pencil of constant slope).
    for first, second in zip(lines[::2], lines[1::2], strict=True):
        (x0, x1), (y0, y1) = first.get_data()
        (u0, u1), (v0, v1) = second.get_data()
        assert (x1 - x0) * (v1 - v0) - (y1 - y0) * (u1 - u0) == pytest.approx(
            0.0, abs=1e-6 * (x1 - x0) ** 2
        )
    plt.close("all")

    cones = hexdesign.example_problem("spherical-robot")
    _, axes = plt.subplots(1, 2)
    base = plot_joint_construction(cones, leg=1, trajectory=2, segment=1, ax=axes[0])
    top = plot_joint_construction(
        cones, leg=1, trajectory=2, segment=1, joint="platform", ax=axes[1]
    )
    for drawn in (base, top):
        curves = [a for a in drawn if isinstance(a, Line2D)]
        assert len(curves) == 2 and all(len(c.get_xdata()) > 20 for c in curves)
    with pytest.raises(ValueError, match=r"joint: expected 'base' or 'platform', got 'top'"):
        plot_joint_construction(cones, joint="top")
    plt.close("all")


def test_plot_joint_region():
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_joint_region

    regions = hexdesign.allowable_region(hexdesign.example_problem("spherical-robot"))
    artists = plot_joint_region(regions)
    labels = {a.get_label() for a in artists}
    assert {"leg 1", "leg 6", "all legs"} <= labels
    plt.close("all")
    none = plot_joint_region(hexdesign.allowable_region(_problem()))
    assert none == []
    plt.close("all")
