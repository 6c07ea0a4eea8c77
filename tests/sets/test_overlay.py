"""The robust overlay layer (hexdesign.sets.overlay): floating GEOS, snap rounding when it fails."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.errors import GEOSException

import hexdesign
from hexdesign.model.problem import Leg, Problem, Trajectory
from hexdesign.sets import overlay

# Complementary half-planes of a window whose shared edge ends at ...167 in one and
# ...166 in the other (tests/test_random_problems.py, test_geos_overlay_of_edges_equal_to_an_ulp):
# GEOS's floating overlay intersects them to all of B and unions them to A alone.
A = shapely.from_wkt(
    "POLYGON ((0 0, 0 19.30232372362575, 19.695112547163536 19.30232372362575, "
    "19.695112547163536 18.883081736268736, 0.7861166892456167 0, 0 0))"
)
B = shapely.from_wkt(
    "POLYGON ((0.7861166892456166 0, 19.695112547163536 18.883081736268736, "
    "19.695112547163536 0, 0.7861166892456166 0))"
)
WINDOW = (0.0, 0.0, 19.695112547163536, 19.30232372362575)
SCALE = overlay.scale_of(WINDOW)
EMPTY = shapely.Polygon()


def test_empty_in_empty_out():
    box = shapely.box(0, 0, 1, 1)
    for out in (
        overlay.intersection_all([box, EMPTY], scale=1.0),
        overlay.intersection_all([EMPTY], scale=1.0),
        overlay.intersection_all([box, shapely.box(2, 2, 3, 3)], scale=3.0),
        overlay.union_all([], scale=1.0),
        overlay.union_all([EMPTY, shapely.GeometryCollection()], scale=1.0),
        overlay.difference(EMPTY, box, scale=1.0),
        overlay.difference(box, shapely.box(-1, -1, 2, 2), scale=2.0),
    ):
        assert out.is_empty and out.geom_type in ("Polygon", "MultiPolygon")
    assert overlay.difference(box, EMPTY, scale=1.0).equals(box)
    assert overlay.union_all([EMPTY, box], scale=1.0).equals(box)
    # The intersection of no set at all is the whole plane: the caller knows its window.
    with pytest.raises(ValueError, match="no geometry"):
        overlay.intersection_all([], scale=1.0)


def test_results_are_polygonal():
    # Touching squares: GEOS leaves their shared edge, a line; only the area is kept.
    a, b = shapely.box(0, 0, 1, 1), shapely.box(1, 0, 2, 1)
    assert shapely.intersection(a, b).geom_type == "LineString"
    assert overlay.intersection(a, b, scale=2.0).is_empty
    c = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(2, 0, 3, 1)])
    out = overlay.intersection_all([c, shapely.box(0.5, -1, 2.5, 2)], scale=3.0)
    assert out.geom_type == "MultiPolygon" and out.area == pytest.approx(1.0)


def test_geometry_collection_of_polygons_and_lines_no_longer_raises():
    # The cause of test_interference_kind_common_overlay_does_not_raise: the
    # intersection of two legs' sets that touch along a segment is a collection of
    # polygons and lines, and GEOS raises when intersecting it with an empty polygon.
    gc = shapely.from_wkt(
        "GEOMETRYCOLLECTION (POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0)), LINESTRING (2 0, 2 1))"
    )
    with pytest.raises(GEOSException, match="overlay result geometry dimension"):
        shapely.intersection(gc, EMPTY)
    assert overlay.intersection_all([gc, EMPTY], scale=2.0).is_empty
    half = shapely.box(0.5, 0, 3, 1)
    assert overlay.intersection_all([gc, half, EMPTY], scale=3.0).is_empty
    assert overlay.intersection_all([gc, half], scale=3.0).area == pytest.approx(0.5)


def test_a_wrong_floating_intersection_is_caught_and_snap_rounded():
    floating = [shapely.intersection(A, B), shapely.intersection(B, A)]
    # GEOS 3.13 and 3.14 get one order wrong (all of B); the layer must not depend on it.
    assert max(g.area for g in floating) > 100.0 or all(g.area < 1e-9 for g in floating)
    for ops in ((A, B), (B, A)):
        out = overlay.intersection_all(ops, scale=SCALE)
        assert out.area < 1e-9
    # And as one operand among others (the window itself).
    window = shapely.box(*WINDOW)
    assert overlay.intersection_all([window, A, B], scale=SCALE).area < 1e-9


def test_a_wrong_floating_union_is_caught():
    # GEOS's floating binary union of the two drops B (A alone comes back) in 3.13 and
    # 3.14; its cascaded union_all, which the layer calls, gets them right. The layer's
    # check must flag the binary one's answer (an interior point of B is not in it).
    wrong = shapely.union(A, B)
    if wrong.area < A.area + B.area - 1.0:
        assert not overlay._union_ok(wrong, [A, B], SCALE)
    assert overlay._union_ok(shapely.box(*WINDOW), [A, B], SCALE)
    for ops in ((A, B), (B, A)):
        out = overlay.union_all(ops, scale=SCALE)
        assert out.area == pytest.approx(A.area + B.area, rel=1e-12)
        assert out.buffer(1e-9).contains(shapely.box(*WINDOW))
    assert overlay.difference(B, A, scale=SCALE).area == pytest.approx(B.area, rel=1e-12)
    assert overlay.difference(A, B, scale=SCALE).area == pytest.approx(A.area, rel=1e-12)


@pytest.mark.parametrize("op", ["intersection", "union", "difference"])
def test_an_exception_of_the_floating_overlay_is_retried_with_snap_rounding(monkeypatch, op):
    calls: list[float] = []
    real = overlay._overlay
    real_union_all = shapely.union_all

    def failing(fn, a, b, grid):
        calls.append(grid)
        if grid == 0.0:
            raise GEOSException("TopologyException: simulated")
        return real(fn, a, b, grid)

    def failing_union_all(geoms, grid_size=None, **kw):
        calls.append(grid_size or 0.0)
        if not grid_size:
            raise GEOSException("TopologyException: simulated")
        return real_union_all(geoms, grid_size=grid_size, **kw)

    monkeypatch.setattr(overlay, "_overlay", failing)
    monkeypatch.setattr(overlay.shapely, "union_all", failing_union_all)
    a, b = shapely.box(0, 0, 2, 2), shapely.box(1, 1, 3, 3)
    if op == "intersection":
        out = overlay.intersection_all([a, b, shapely.box(0, 0, 3, 1.5)], scale=3.0)
        expected = 0.5
    elif op == "union":
        out = overlay.union_all([a, b], scale=3.0)
        expected = 7.0
    else:
        out = overlay.difference(a, b, scale=3.0)
        expected = 3.0
    assert out.area == pytest.approx(expected)
    grid = overlay.snap_grid(3.0)
    assert calls[0] == 0.0 and set(calls[1:]) == {grid}


def test_the_normal_path_does_not_snap(monkeypatch):
    calls: list[float] = []
    real = overlay._overlay

    def spy(fn, a, b, grid):
        calls.append(grid)
        return real(fn, a, b, grid)

    monkeypatch.setattr(overlay, "_overlay", spy)
    a, b = shapely.box(0.1, 0.1, 2.3, 2.3), shapely.box(1.1, 1.1, 3.3, 3.3)
    out = overlay.intersection_all([a, b], scale=3.3)
    assert calls == [0.0] and out.equals(shapely.intersection(a, b))  # exact coordinates


def test_snap_grid_and_the_bound_it_gives():
    for scale in (1e-6, 0.3, 1.0, 66.0, 1401.7, 3e5):
        grid = overlay.snap_grid(scale)
        assert math.frexp(grid)[0] == 0.5  # a power of two
        assert overlay.SNAP_RELATIVE * scale / 2 < grid <= overlay.SNAP_RELATIVE * scale
        assert overlay.snap_error(scale) == pytest.approx(
            overlay.SNAP_RELATIVE * scale * math.sqrt(2) / 2
        )
        assert grid * math.sqrt(2) / 2 <= overlay.snap_error(scale)
    with pytest.raises(ValueError, match="scale"):
        overlay.snap_grid(0.0)
    assert overlay.scale_of((-33.0, -33.0, 33.0, 33.0)) == 66.0
    assert overlay.scale_of((1000.0, 0.0, 1001.0, 1.0)) == 1001.0


def test_snapped_boundaries_move_by_at_most_the_snap_error():
    # Random polygons at awkward coordinates, intersected on the grid: the result's
    # boundary lies within snap_error of the floating one (both nearly exact here).
    rng = np.random.default_rng(3)
    scale = 37.0
    for _ in range(20):
        polys = [
            shapely.convex_hull(shapely.MultiPoint(rng.uniform(0, scale, (12, 2))))
            for _ in range(3)
        ]
        floating = shapely.intersection_all(polys)
        snapped = overlay._reduce_intersection(polys, overlay.snap_grid(scale))
        if floating.is_empty:
            continue
        depth = overlay.snap_depth(len(polys))
        d = shapely.hausdorff_distance(floating.boundary, snapped.boundary)
        assert d <= depth * overlay.snap_error(scale) + 1e-12 * scale


def test_error_bound_allows_for_the_snapping():
    legs = tuple(Leg(a, b, 25.0, 50.0) for a, b in zip((35, 145, 155), (85, 95, 205), strict=True))
    problem = Problem(legs, (Trajectory(((0, 0, 20), (10, 10, 20))),))
    regions = hexdesign.allowable_region(problem, tolerance=1e-5)
    eps = 1e-5 * regions.window.size
    chain = overlay.snap_depth(len(regions.kinds)) + overlay.snap_depth(len(legs))
    snap = overlay.snap_error(overlay.scale_of(regions.window.bounds))
    assert regions.error_bound == pytest.approx(eps + chain * snap, rel=1e-12)
    assert eps < regions.error_bound < eps * (1 + 1e-5)  # negligible, but stated
