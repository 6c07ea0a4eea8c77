"""Link interference: the kind module, its degenerate cases, the check, properties and plots.

The grid cross-checks against the brute force are in ``test_crosscheck_interference.py``.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, event, given, seed, settings
from hypothesis import strategies as st

import bruteforce_interference as bf
import hexdesign
from bruteforce import grid
from hexdesign.check import check_design, check_designs
from hexdesign.constraints import Context, kind_module
from hexdesign.constraints import interference as interference_kind
from hexdesign.constraints.interference import (
    FEATURE,
    JOINT_FRACTION,
    KIND,
    clearance_tolerance,
    pair_regions,
    pairs,
    snap_displacement,
    thick,
)
from hexdesign.constraints.interference import common as interference_common
from hexdesign.constraints.interference.common import make_snap, segments_of
from hexdesign.constraints.interference.exact import crossing_pieces
from hexdesign.constraints.interference.thick import thick_regions
from hexdesign.geometry import stacked_geometry
from hexdesign.model.problem import Interference, Leg, Problem, Trajectory, Window
from hexdesign.outputs.geojson import to_geojson
from hexdesign.sets import overlay
from regression_cases import STRIPS_POINT, two_strips_sharing_an_edge

W40 = Window((0.0, 40.0), (0.0, 40.0))
W_ALL = Window((-40.0, 40.0), (-40.0, 40.0))


def _problem(angles, trajectories, *, d=0.0, window=W40, euler="ZXZ") -> Problem:
    legs = tuple(Leg(a, b, 1.0, 100.0) for a, b in angles)
    return Problem(
        legs, tuple(trajectories), euler=euler, interference=Interference(d), window=window
    )


def _context(problem: Problem, bound="plain", eps=1e-4) -> Context:
    window = problem.window.bounds
    return Context(problem, stacked_geometry(problem), window, eps * (window[2] - window[0]), bound)


def _quadrant(sign_R1: float, sign_r1: float, size: float = 40.0) -> shapely.Polygon:
    x = (0.0, size) if sign_R1 > 0 else (-size, 0.0)
    y = (0.0, size) if sign_r1 > 0 else (-size, 0.0)
    return shapely.box(x[0], y[0], x[1], y[1])


# ---------------------------------------------------------------- the kind


def test_kind_module_is_registered():
    module = kind_module("interference")
    assert module is interference_kind
    assert (KIND, FEATURE) == ("interference", "forbidden")
    assert not module.applies(hexdesign.example_problem("demo"))
    assert module.applies(hexdesign.example_problem("merlet-interference"))


@pytest.mark.parametrize(("name", "d"), [("merlet-interference", 0.0), ("thick-links", 3.0)])
def test_examples_ask_for_interference(name, d):
    problem = hexdesign.example_problem(name)
    assert problem.interference == Interference(d)


def test_pairs_find_shared_joints_modulo_360():
    legs = (Leg(0, 10, 1, 2), Leg(360, 50, 1, 2), Leg(120, 410, 1, 2), Leg(120, 90, 1, 2))
    problem = Problem(legs, (Trajectory(((0, 0, 1),)),))
    shared = {(p.i, p.j): p.shared for p in pairs(problem)}
    assert shared == {
        (0, 1): "base",
        (0, 2): "",
        (0, 3): "",
        (1, 2): "platform",
        (1, 3): "",
        (2, 3): "base",
    }


def test_merlet_figure7_forbids_exactly_the_quadrants_where_R1_r1_is_negative():
    # Legs 1 and 2 have parallel base and platform chords (alpha 35/145, beta 85/95; the
    # tilt turns about x): where R1 r1 < 0 the chords point opposite ways and the links
    # always cross; where R1 r1 > 0 no link meets another on trajectory 2.
    regions = hexdesign.allowable_region(hexdesign.example_problem("merlet-interference"))
    forbidden = regions.kinds["interference"].feature_geometry(0)
    crossed = shapely.union(_quadrant(-1, 1, 60.0), _quadrant(1, -1, 60.0))
    assert forbidden.symmetric_difference(crossed).area < 1e-6
    # The other links' pieces lie inside those quadrants (Figure 7's polygons).
    ctx = _context(regions.problem, eps=1e-5)
    with_four = pair_regions(ctx)[[(p.i, p.j) for p in pairs(regions.problem)].index((0, 3))]
    assert with_four.area > 100.0 and crossed.buffer(1e-9).covers(with_four)


def test_zero_thickness_bounds_differ_by_the_snap_offsets_only():
    # The exact polygons are snap-rounded; the inner and outer bounds move them outwards
    # or inwards by offsets of grid cells (see _Snap), far below the error bound.
    problem = hexdesign.example_problem("merlet-interference")
    ctx = _context(problem)
    snap = make_snap(ctx)
    plain, inner, outer = (pair_regions(_context(problem, b)) for b in ("plain", "inner", "outer"))
    reach = 2 * (snap.grow + interference_common._SNAP_OFFSET * snap.grid * np.sqrt(2))
    assert reach < 1e-5 * ctx.eps
    assert sum(not a.is_empty for a in plain) >= 3
    for a, b, c in zip(plain, inner, outer, strict=True):
        if a.is_empty:
            assert b.is_empty and c.is_empty
            continue
        # Regions "inner": the forbidden set from outside; "outer": from inside.
        assert shapely.difference(a, b).area == 0.0
        assert shapely.difference(c, a).area == 0.0
        # (More than reach at sharp corners, where a corner of angle phi moves by up to
        # offset / sin(phi / 2); still far below eps.)
        assert shapely.hausdorff_distance(b, c) < 1e-5 * ctx.eps
        assert b.area - c.area < reach * a.length


def test_snap_grid_is_a_power_of_two_far_below_the_error_bound():
    for lo, hi, eps in [(0.0, 40.0, 4e-4), (-60.0, 60.0, 1.2e-3), (1000.0, 1001.0, 1e-5)]:
        window = Window((lo, hi), (lo, hi))
        problem = _problem([(0.0, 0.0), (120.0, 60.0)], [Trajectory(((0, 0, 20),))], window=window)
        ctx = Context(problem, stacked_geometry(problem), window.bounds, eps, "plain")
        snap = make_snap(ctx)
        mantissa, _ = np.frexp(snap.grid)
        assert mantissa == 0.5
        scale = max(abs(lo), abs(hi), hi - lo)
        assert 2.0**-47 * scale <= snap.grid <= max(1e-8 * eps, 2.0**-46 * scale)
        assert snap.margin > 10 * interference_common._SNAP_OFFSET * snap.grid


def test_error_bound_includes_the_snap_displacement():
    # Regions.error_bound holds the interference kind's own snap rounding (_Snap): far
    # below eps at the default tolerance, but not at a tiny one, where the grid is
    # floored at 2^-46 of the scale and the bounds move by hundreds of its cells.
    problem = hexdesign.example_problem("merlet-interference")
    for tolerance in (1e-5, 1e-10):
        by_bound = {}
        for bound in ("plain", "inner", "outer"):
            regions = hexdesign.allowable_region(problem, tolerance=tolerance, bound=bound)
            by_bound[bound] = regions
        regions = by_bound["plain"]
        eps = tolerance * regions.window.size
        ctx = Context(problem, stacked_geometry(problem), regions.window.bounds, eps)
        moved = snap_displacement(ctx)
        grid = make_snap(ctx).grid
        assert moved >= 64 * (1 + np.sqrt(2)) * grid  # at least the inner bound's offsets
        chain = overlay.snap_depth(len(regions.kinds)) + overlay.snap_depth(len(problem.legs))
        rest = eps + chain * overlay.snap_error(overlay.scale_of(regions.window.bounds))
        assert regions.error_bound == pytest.approx(rest + moved, rel=1e-12)
        # One error bound for the three bounds (as the other kinds).
        assert {r.error_bound for r in by_bound.values()} == {regions.error_bound}
        if tolerance == 1e-10:
            assert moved > 0.01 * eps
        else:
            assert moved < 1e-5 * eps
        # And it holds the bounds: each pair's set from outside and from inside lies
        # within it of the plain one (which is itself displaced, by less).
        plain, inner, outer = (
            pair_regions(dataclasses.replace(ctx, bound=b)) for b in ("plain", "inner", "outer")
        )
        assert sum(not a.is_empty for a in plain) >= 3
        for a, b, c in zip(plain, inner, outer, strict=True):
            if not a.is_empty:
                assert shapely.hausdorff_distance(a, b) <= moved
                assert shapely.hausdorff_distance(a, c) <= moved
    # Thick links: the robust unions' retry, a chain of snapped overlays; none without links.
    thick = hexdesign.example_problem("thick-links")
    window = thick.window.bounds if thick.window else (0.0, 0.0, 60.0, 60.0)
    ctx = Context(thick, stacked_geometry(thick), window, 1e-5 * 60.0)
    assert 0.0 < snap_displacement(ctx) < 1e-8 * overlay.scale_of(window)
    demo = hexdesign.example_problem("demo")
    assert snap_displacement(Context(demo, stacked_geometry(demo), window, 1e-3)) == 0.0


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
def test_strips_sharing_an_edge_up_to_an_ulp_unite(bound):
    problem = two_strips_sharing_an_edge()
    x, y = STRIPS_POINT  # in the second strip
    assert bf.crossing(problem, [x], [y])[0, 0]
    ctx = _context(problem, bound, eps=1e-5)
    (forbidden,) = pair_regions(ctx)
    # One polygon without holes: no sliver left between the strips.
    assert forbidden.geom_type == "Polygon" and not forbidden.interiors
    assert forbidden.contains(shapely.Point(x, y))
    allowed = interference_kind.compute(ctx).legs[0]
    assert not allowed.contains(shapely.Point(x, y))
    # The window minus one polygon that crosses it: two parts, no sliver.
    assert len(shapely.get_parts(allowed)) == 2
    assert allowed.area + forbidden.area == pytest.approx(ctx.window_polygon.area, rel=1e-12)


@seed(2026_12)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    # Whole degrees: attachments nearly, but not, equal (1e-7 degrees apart, say) make links
    # pass within rounding of each other, where the brute force's tolerances decide.
    angles=st.lists(
        st.tuples(st.integers(0, 359).map(float), st.integers(0, 359).map(float)),
        min_size=4,
        max_size=6,
    ),
    points=st.lists(
        st.tuples(st.floats(-15.0, 15.0), st.floats(-15.0, 15.0), st.floats(5.0, 40.0)),
        min_size=2,
        max_size=4,
    ),
    orientation=st.tuples(*(st.integers(-90, 90).map(float) for _ in range(3))),
)
def test_inner_and_outer_bounds_keep_their_side_of_the_boundary(angles, points, orientation):
    # Points near the exact polygons' edges, on either side: the bound that promises a
    # side must keep it (regions "inner": every forbidden design is in the forbidden set;
    # "outer": no allowed design is), a quarter of a grid cell and two cells from the edge,
    # where the snapped plain set may err; and 1e-6 of the window away, the plain set is the brute force's.
    problem = _problem(angles, [Trajectory(tuple(points), orientation)], window=W_ALL)
    ctx = _context(problem, eps=1e-5)
    snap = make_snap(ctx)
    exact = dataclasses.replace(snap, grow=0.0, shrink=0.0, margin=0.0)
    geoms, pk, _ = crossing_pieces(ctx, pairs(problem), segments_of(ctx), exact)
    win = ctx.window_polygon
    plain = pair_regions(ctx)
    from_inside = pair_regions(_context(problem, "outer", eps=1e-5))
    from_outside = pair_regions(_context(problem, "inner", eps=1e-5))
    tested = [0, 0]
    for k in range(len(plain)):
        mine = geoms[pk == k]
        if not len(mine):
            continue
        # The pieces' union, snapped on a far finer grid: the exact polygons, to 1e-14.
        ref = shapely.intersection(shapely.union_all(mine, grid_size=snap.grid / 256), win)
        boundary = ref.boundary
        for ring in shapely.get_parts(shapely.line_merge(boundary)):
            xy = np.asarray(ring.coords)
            a, b = xy[:-1], xy[1:]
            length = np.hypot(*(b - a).T)
            long = length > 1e-3 * 80.0
            mid = (a[long] + b[long]) / 2
            tangent = (b[long] - a[long]) / length[long, None]
            normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
            for step, sign in itertools.product((snap.grid / 4, 2 * snap.grid, 8e-5), (1.0, -1.0)):
                pts = mid + sign * step * normal
                # Away from every other edge, inside the window, and off the axes (where
                # every link meets, and the brute force's tolerances decide).
                far = shapely.distance(boundary, shapely.points(pts)) > 0.9 * step
                far &= np.all((np.abs(pts) < 40.0) & (np.abs(pts) > 1e-4), axis=1)
                pts = pts[far]
                if not len(pts):
                    continue
                if step < 1e-6:
                    inside = shapely.contains_xy(ref, *pts.T)
                    assert np.all(shapely.contains_xy(from_outside[k], *pts[inside].T))
                    assert not np.any(shapely.contains_xy(from_inside[k], *pts[~inside].T))
                    tested[0] += len(pts)
                else:
                    truth = bf.crossing(problem, pts[:, 0], pts[:, 1])[:, k]
                    assert np.array_equal(truth, shapely.contains_xy(plain[k], *pts.T))
                    tested[1] += len(pts)
    event(f"points near the edges: {min(tested[0], 100) // 20 * 20}+")
    event(f"points checked by the brute force: {min(tested[1], 100) // 20 * 20}+")


def test_geojson_feature_shows_the_forbidden_set():
    regions = hexdesign.allowable_region(hexdesign.example_problem("merlet-interference"))
    features = [
        f for f in to_geojson(regions)["features"] if f["properties"]["region"] == "interference"
    ]
    leg1 = next(f for f in features if f["properties"].get("leg") == 1)
    assert leg1["properties"]["area"] == pytest.approx(7200.0, rel=1e-9)
    allowed = regions.kinds["interference"].legs[0]
    assert allowed.area == pytest.approx(7200.0, rel=1e-9)


def test_why_empty_names_the_pair_and_the_trajectory():
    # Chords parallel and opposite: the links cross for every design with R1 r1 > 0.
    problem = _problem(
        [(0.0, 180.0), (180.0, 0.0), (90.0, 90.0)],
        [Trajectory(((0, 0, 20), (3, 2, 24)), name="diagonal")],
        window=Window((1.0, 40.0), (1.0, 40.0)),
    )
    kind = interference_kind.compute(_context(problem))
    assert kind.legs[0].is_empty and kind.legs[1].is_empty and not kind.legs[2].is_empty
    for reason in kind.why_empty[:2]:
        assert "legs 1 and 2" in reason and "'diagonal'" in reason, reason
    regions = hexdesign.allowable_region(problem)
    assert not regions and "legs 1 and 2" in regions.empty_reason


def test_identical_legs_interfere_for_every_design():
    problem = _problem([(10.0, 20.0), (370.0, 20.0), (100.0, 200.0)], [Trajectory(((0, 0, 30),))])
    kind = interference_kind.compute(_context(problem))
    assert kind.legs[0].is_empty and "coincide" in kind.why_empty[0]
    assert not kind.legs[2].is_empty
    verdict = check_design(problem, 10.0, 10.0, kinds=("interference",))
    assert not verdict and verdict.items[0].value < 0


# ---------------------------------------------------------------- degenerate cases


def _agree_with_check(problem: Problem, n: int = 60) -> None:
    """The pair's region against the exact check, at grid designs away from its boundary."""
    ctx = _context(problem, eps=1e-6)
    geom = pair_regions(ctx)[0]
    R1, r1 = grid(problem.window.bounds, n)
    verdicts = check_designs(problem, np.stack([R1, r1], axis=1), kinds=("interference",))
    crossing = np.array([v.items[0].value < 0 for v in verdicts])  # one pair, one segment
    inside = shapely.contains_xy(geom, R1, r1)
    differ = inside != crossing
    if differ.any():
        near = shapely.distance(geom.boundary, shapely.points(R1[differ], r1[differ]))
        assert np.all(near < 1e-6), near.max()
    assert crossing.any() and not crossing.all()


@pytest.mark.parametrize(
    ("angles", "sign"),
    [([(0.0, 180.0), (180.0, 0.0)], 1.0), ([(0.0, 0.0), (180.0, 180.0)], -1.0)],
    ids=["crossed", "open"],
)
def test_parallel_chords_trapezoid(angles, sign):
    # At zero tilt, a_j - a_i and R(b_j - b_i) are parallel: always coplanar (all b = 0).
    problem = _problem(angles, [Trajectory(((0, 0, 20), (5, 3, 24)))], window=W_ALL)
    geom = pair_regions(_context(problem))[0]
    # Crossed where R1 r1 has the sign of -(h . q): quadrants 1 and 3, or 2 and 4.
    expected = shapely.union(_quadrant(1, sign), _quadrant(-1, -sign))
    assert geom.symmetric_difference(expected).area < 1e-9
    _agree_with_check(problem)


def test_legs_in_one_vertical_plane():
    # alpha 0/180 and the platform tilted about y, the path in the plane y = 0: all four
    # joints stay in that vertical plane, where projecting on the base plane collapses
    # everything onto a line. The plane's normal is used instead.
    problem = _problem(
        [(0.0, 180.0), (180.0, 0.0)],
        [Trajectory(((-30, 0, 10), (25, 0, 35)), orientation=(0, 40, 0))],
        window=W_ALL,
        euler="ZYZ",
    )
    geom = pair_regions(_context(problem))[0]
    assert 0.1 < geom.area / (80.0 * 80.0) < 0.9  # a real polygon, not whole quadrants
    _agree_with_check(problem)


def test_coplanar_on_a_line_only_has_no_area_but_is_checked_exactly():
    # A single pose: the links are coplanar only on a line of designs (b1 = 0).
    angles, orientation, centre = (
        [(140.0, 300.0), (200.0, 20.0)],
        (10.0, 15.0, -5.0),
        (0.0, 0.0, 25.0),
    )
    problem = _problem(angles, [Trajectory((centre,), orientation=orientation)], window=W_ALL)
    assert pair_regions(_context(problem))[0].is_empty
    # The line, independently: det[A_j - A_i, u_i, u_j] / (R1 r1) is affine in (R1, r1).
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_euler("ZXZ", orientation, degrees=True).as_matrix()
    unit = [
        np.array([np.cos(np.radians(t)), np.sin(np.radians(t)), 0.0]) for t in (140, 200, 300, 20)
    ]
    A, P = np.stack(unit[:2]), np.stack(unit[2:]) @ rot.T

    def reduced(x: float, y: float) -> float:
        u = np.asarray(centre) + y * P - x * A
        return float(np.dot(x * (A[1] - A[0]), np.cross(u[0], u[1])) / (x * y))

    c0 = reduced(1.0, 1.0)
    gx, gy = reduced(2.0, 1.0) - c0, reduced(1.0, 2.0) - c0
    line = [(t, 1.0 - (c0 + gx * (t - 1.0)) / gy) for t in np.linspace(0.5, 11.5, 23)]
    meets = [xy for xy in line if bf.crossing(problem, [xy[0]], [xy[1]])[0, 0]]
    assert len(meets) > 10
    for x, y in meets[::4]:
        verdict = check_design(problem, x, y, kinds=("interference",))
        assert verdict.items[0].value < 0 and not verdict
    # Off the line the links do not meet.
    x, y = meets[0]
    assert check_design(problem, x, y + 0.01, kinds=("interference",))


# ---------------------------------------------------------------- the check


def _merlet(d: float) -> Problem:
    return dataclasses.replace(
        hexdesign.example_problem("merlet-interference"), interference=Interference(d)
    )


def test_check_items_per_segment_and_pair():
    problem = hexdesign.example_problem("thick-links")
    verdict = check_design(problem, 30.0, 20.0, kinds=("interference",))
    n_seg = sum(max(len(t.path) - 1, 1) for t in problem.trajectories)
    assert len(verdict.items) == n_seg * 15
    assert verdict.kinds == ("interference",)
    item = verdict.items[0]
    assert (item.kind, item.quantity, item.bound, item.limit) == (
        "interference",
        "clearance",
        "lower",
        3.0,
    )
    assert [it.legs for it in verdict.items[:15]] == [
        (i + 1, j + 1) for i, j in itertools.combinations(range(6), 2)
    ]
    assert "legs 1 and 2" in item.label()


def test_check_without_interference_has_no_items():
    verdict = check_design(hexdesign.example_problem("demo"), 20.0, 20.0, kinds=("interference",))
    assert verdict.items == () and verdict


def test_check_zero_thickness_agrees_with_bruteforce():
    problem = hexdesign.example_problem("merlet-interference")
    rng = np.random.default_rng(7)
    designs = rng.uniform(-60, 60, (200, 2))
    verdicts = check_designs(problem, designs, kinds=("interference",))
    meets = bf.crossing(problem, designs[:, 0], designs[:, 1])
    got = np.array([[it.value < 0 for it in v.items] for v in verdicts])
    assert (got == meets).all()
    assert meets.any() and not meets.all()
    # Where they cross: at the coplanarity lambda, the triple product vanishes.
    v = verdicts[int(np.flatnonzero(meets[:, 3])[0])]
    item = v.items[3]
    assert item.legs == (1, 5) and item.failing == ((item.where.lam, item.where.lam),)


def test_check_thick_values_are_certified_minima():
    problem = _merlet(1.0)
    rng = np.random.default_rng(3)
    designs = rng.uniform(0, 60, (60, 2))
    verdicts = check_designs(problem, designs, kinds=("interference",))
    value = np.array([[it.value for it in v.items] for v in verdicts])
    n_lambda = 2001
    G = bf.clearance(problem, designs[:, 0], designs[:, 1], n_lambda)
    assert np.all(value <= G + 1e-9)  # attained: never above a sampled distance
    assert np.all(G - value <= bf.sampling_error(problem, n_lambda) + 1e-9)


def test_check_thick_failing_intervals():
    problem = _merlet(1.0)
    verdict = check_design(problem, 12.0, 3.5, kinds=("interference",))
    failing = [it for it in verdict.items if not it.ok]
    assert failing
    for item in failing:
        i, j = item.legs[0] - 1, item.legs[1] - 1
        k = [(p.i, p.j) for p in bf.leg_pairs(problem)].index((i, j))
        for lam in np.linspace(0, 1, 101):
            single = dataclasses.replace(
                problem,
                trajectories=(Trajectory((tuple(np.array([5.0, 0, 20]) + lam * np.array([-15.0, 10, 0])),),
                                         (0.0, 20.0, 0.0)),),
            )  # fmt: skip
            dist = bf.clearance(single, [12.0], [3.5], 1)[0, k]
            inside = any(lo - 1e-6 <= lam <= hi + 1e-6 for lo, hi in item.failing)
            if dist < 1.0 - 1e-6:
                assert inside, (item.legs, lam, dist, item.failing)
            if dist > 1.0 + 1e-6:
                assert not any(lo + 1e-6 < lam < hi - 1e-6 for lo, hi in item.failing)


def test_check_shared_joint_pairs_use_the_joint_fraction():
    assert JOINT_FRACTION == bf.JOINT_FRACTION
    problem = _problem(
        [(0.0, -40.0), (0.0, 40.0), (120.0, 80.0), (120.0, 160.0)],
        [Trajectory(((0, 0, 30), (4, 3, 34)), orientation=(0, 10, 0))],
        d=2.0,
    )
    designs = np.array([[20.0, 5.0], [20.0, 15.0], [30.0, 30.0]])
    verdicts = check_designs(problem, designs, kinds=("interference",))
    G = bf.clearance(problem, designs[:, 0], designs[:, 1], 2001)
    value = np.array([[it.value for it in v.items] for v in verdicts])
    assert np.allclose(value, G, atol=bf.sampling_error(problem, 2001) + 1e-9)
    assert verdicts[0].items[0].constraint == "link_diameter beyond the shared joint"
    assert not verdicts[0] and verdicts[2]


# ---------------------------------------------------------------- thick-link bound


def test_thick_error_bound_is_met():
    problem = _merlet(1.0)
    problem = dataclasses.replace(problem, window=W40)
    ctx = _context(problem, eps=1e-5)
    _, error = thick_regions(ctx, pairs(problem), segments_of(ctx), 1.0)
    tau = clearance_tolerance(ctx.eps, ctx.window)
    assert 0.0 < error <= tau


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
def test_thick_pieces_form_a_coverage(monkeypatch, bound):
    # The cells' boxes carry a vertex only where a neighbouring cell or band piece has a
    # corner: each fast coverage union must equal GEOS's overlay union of the same pieces
    # (an invalid coverage would not), and the pieces must not overlap.
    plain = shapely.coverage_union_all
    calls = []

    def checked(cover):
        out = plain(cover)
        ref = shapely.union_all(cover)
        calls.append(len(cover))
        assert out.is_valid
        assert shapely.symmetric_difference(out, ref).area <= 1e-12 * max(ref.area, 1.0)
        assert abs(float(np.sum(shapely.area(cover))) - ref.area) <= 1e-9 * max(ref.area, 1.0)
        return out

    thick.clear_cache()  # draw the sets, not take them from an earlier test's call
    monkeypatch.setattr(shapely, "coverage_union_all", checked)
    problem = dataclasses.replace(_merlet(1.0), window=W40)
    ctx = _context(problem, bound, eps=1e-5)
    thick_regions(ctx, pairs(problem), segments_of(ctx), 1.0)
    assert calls and max(calls) > 100


def test_thick_quadtrees_kept_between_calls_give_the_fresh_sets():
    # region --bounds: plain, inner, outer in a row share the quadtrees; each set must be
    # the one a call from scratch draws.
    problem = dataclasses.replace(_merlet(1.0), window=W40)
    kept = {b: pair_regions(_context(problem, b, eps=1e-5)) for b in ("plain", "inner", "outer")}
    for b in ("outer", "inner", "plain"):
        thick.clear_cache()
        fresh = pair_regions(_context(problem, b, eps=1e-5))
        for g, f in zip(kept[b], fresh, strict=True):
            assert g.equals(f)
    assert any(not a.equals(b) for a, b in zip(kept["inner"], kept["outer"], strict=True))


# ---------------------------------------------------------------- properties

_angle = st.floats(0.0, 360.0, allow_nan=False, allow_subnormal=False)


@st.composite
def small_robots(draw) -> Problem:
    legs = tuple(
        Leg(draw(_angle), draw(_angle), 1.0, 100.0) for _ in range(draw(st.integers(2, 3)))
    )
    start = np.array([draw(st.floats(-6, 6)), draw(st.floats(-6, 6)), draw(st.floats(18, 30))])
    end = start + np.array([draw(st.floats(-6, 6)) for _ in range(3)])
    tilt = (draw(st.floats(-90, 90)), draw(st.floats(0, 25)), draw(st.floats(-90, 90)))
    traj = Trajectory((tuple(map(float, start)), tuple(map(float, end))), tilt)
    return Problem(
        legs, (traj,), interference=Interference(0.0), window=Window((0.0, 30.0), (0.0, 30.0))
    )


def _forbidden(problem: Problem, d: float, bound: str) -> list[shapely.Geometry]:
    return pair_regions(_context(dataclasses.replace(problem, interference=Interference(d)), bound))


@seed(20260401)
@settings(
    max_examples=8, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(problem=small_robots(), d1=st.floats(0.3, 1.5), grow=st.floats(0.2, 1.5))
def test_forbidden_set_grows_with_the_diameter(problem, d1, grow):
    d2 = d1 + grow
    zero = _forbidden(problem, 0.0, "plain")
    small = _forbidden(problem, d1, "outer")  # inside the true F(d1)
    large = _forbidden(problem, d2, "inner")  # holds the true F(d2)
    small_cons = _forbidden(problem, d1, "inner")  # holds the true F(d1)
    for f0, fs, fl, fc in zip(zero, small, large, small_cons, strict=True):
        assert shapely.difference(fs, fl.buffer(1e-9)).area <= 1e-9
        assert shapely.difference(f0, fc.buffer(1e-9)).area <= 1e-9
        assert fs.area <= fl.area + 1e-9


def test_thin_links_tend_to_links_of_no_thickness_in_area():
    problem = _problem(
        [(140.0, 300.0), (200.0, 20.0)],
        [Trajectory(((0, 0, 25), (6, -3, 28)), orientation=(10, 15, -5))],
    )
    zero = shapely.union_all(_forbidden(problem, 0.0, "plain")).area
    assert zero > 50.0
    excess = []
    for d in (0.8, 0.2, 0.05):
        area = shapely.union_all(_forbidden(problem, d, "plain")).area
        excess.append(area - zero)
    # Observed: about d^0.65 (578, 215, 85); it never goes below the zero-thickness set.
    assert all(e >= -1e-6 for e in excess)
    assert all(b < 0.7 * a for a, b in itertools.pairwise(excess))
    assert excess[-1] < 0.2 * excess[0]


# ---------------------------------------------------------------- plots


def test_plot_interference_region_draws_figure7():
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_interference_region

    fig, ax = plt.subplots()
    artists = plot_interference_region(
        hexdesign.example_problem("merlet-interference"), leg=0, ax=ax
    )
    assert artists and artists[0].get_label() == "link 1 meets another link"
    labels = {a.get_label() for a in artists}
    assert {"with link 2", "with link 4", "with link 5", "with link 6"} <= labels
    assert "Link 1" in ax.get_title()
    plt.close(fig)


def test_plot_interference_region_needs_interference():
    from hexdesign.outputs.plotting import plot_interference_region

    with pytest.raises(ValueError, match="interference"):
        plot_interference_region(hexdesign.example_problem("demo"))
    with pytest.raises(ValueError, match="leg"):
        plot_interference_region(hexdesign.example_problem("merlet-interference"), leg=6)


@pytest.mark.parametrize("lam", [None, 0.25])
def test_plot_robot_3d_highlights_the_two_closest_links(lam):
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_robot_3d

    artists = plot_robot_3d(hexdesign.example_problem("thick-links"), 4.0, 17.0, lam=lam)
    legs = [a for a in artists if a.get_label().startswith("leg ")]
    assert len(legs) == 6
    thick = [a for a in legs if a.get_linewidth() > 3.0]
    assert len(thick) == 2 and all(a.get_color() == "tab:red" for a in thick)
    title = artists[0].axes.get_title()
    assert "closest" in title and ("worst pose" in title) == (lam is None)
    plt.close(artists[0].figure)
    with pytest.raises(ValueError, match="trajectory"):
        plot_robot_3d(hexdesign.example_problem("thick-links"), 4.0, 17.0, trajectory=5)
