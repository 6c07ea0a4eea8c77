"""Regions as a whole: bounds against the brute force, windows, empty causes, GeoJSON, plots."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely

import hexdesign
from bruteforce import grid, length_valid
from hexdesign.model.problem import Leg, Problem, Trajectory, Window
from hexdesign.outputs.files import write_atomic
from hexdesign.outputs.geojson import to_geojson

ALPHA = (35, 145, 155, 265, 275, 25)
BETA = (85, 95, 205, 215, 325, 335)


def _paper(rho=(25.0, 50.0), trajectories=None):
    trajs = trajectories or (
        Trajectory(((0, 0, 20), (10, 10, 20)), (0, 0, 0), "T0"),
        Trajectory(((5, 0, 20), (-10, 10, 20)), (0, 20, 0), "T2"),
    )
    return Problem(tuple(Leg(a, b, *rho) for a, b in zip(ALPHA, BETA, strict=True)), trajs)


@pytest.mark.parametrize(
    "problem",
    [
        _paper(),
        _paper((30.0, 40.0)),
        _paper((20.0, 45.0), (Trajectory(((0, 0, 25), (3, -4, 32), (0, 0, 36)), (10, 15, -5)),)),
    ],
    ids=["demo-like", "paper-limits", "tilted-polyline"],
)
def test_inner_and_outer_bounds_bracket_the_brute_force(problem):
    inner = hexdesign.allowable_region(problem, bound="inner", tolerance=1e-3)
    outer = hexdesign.allowable_region(problem, bound="outer", tolerance=1e-3)
    R1, r1 = grid(inner.window.bounds, 250)
    per_leg, common = length_valid(problem, R1, r1)
    for k in range(len(problem.legs)):
        shapely.prepare(inner.legs[k])
        shapely.prepare(outer.legs[k])
        in_inner = shapely.contains_xy(inner.legs[k], R1, r1)
        in_outer = shapely.contains_xy(outer.legs[k], R1, r1)
        assert per_leg[in_inner, k].all(), f"leg {k + 1}: an inner point is invalid"
        assert in_outer[per_leg[:, k]].all(), (
            f"leg {k + 1}: a valid design is outside the outer bound"
        )
        assert inner.legs[k].difference(outer.legs[k]).area <= 1e-9
    assert common[shapely.contains_xy(inner.common, R1, r1)].all()
    assert shapely.contains_xy(outer.common, R1, r1)[common].all()
    # the gap is of the order of the tolerance: the areas differ by a thin band
    perimeter = outer.common.length
    assert outer.area - inner.area <= 2 * perimeter * outer.error_bound + 1e-12


def test_gap_shrinks_with_the_tolerance():
    problem = _paper()
    gaps = []
    for tol in (1e-2, 1e-3, 1e-4):
        inner = hexdesign.allowable_region(problem, bound="inner", tolerance=tol)
        outer = hexdesign.allowable_region(problem, bound="outer", tolerance=tol)
        gaps.append(shapely.hausdorff_distance(inner.common, outer.common))
    # Each boundary moves by at most eps, but a corner where two boundaries meet at an
    # angle phi moves by up to eps / sin(phi / 2), and where they are tangent (a cusp)
    # by O(sqrt(eps)): the gap shrinks at least like the square root of the tolerance.
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] <= 0.1 * gaps[0]


def test_plain_region_lies_between_the_bounds():
    problem = _paper()
    plain = hexdesign.allowable_region(problem)
    inner = hexdesign.allowable_region(problem, bound="inner")
    outer = hexdesign.allowable_region(problem, bound="outer")
    assert inner.common.difference(plain.common).area <= 1e-9
    assert plain.common.difference(outer.common).area <= 1e-9


def test_default_window_holds_every_leg_region_and_given_window_is_used():
    problem = _paper()
    regions = hexdesign.allowable_region(problem)
    w = regions.window
    assert w.R1[0] >= 0 and w.r1[0] >= 0
    for leg in regions.legs:
        b = leg.bounds
        assert w.R1[0] <= b[0] and b[2] < w.R1[1] and w.r1[0] <= b[1] and b[3] < w.r1[1]
    fixed = Window(R1=(10.0, 30.0), r1=(0.0, 15.0))
    clipped = hexdesign.allowable_region(problem, window=fixed)
    assert clipped.window == fixed
    assert shapely.box(*fixed.bounds).buffer(1e-9).contains(clipped.common)


def test_empty_region_names_the_leg_and_trajectory():
    far = Trajectory(((0, 0, 20), (0, 0, 200)), (0, 0, 0), "too tall")
    problem = _paper(trajectories=(far,))
    regions = hexdesign.allowable_region(problem)
    assert not regions and regions.is_empty and regions.area == 0.0 and regions.bounds is None
    assert "leg 1" in regions.empty_reason and "too tall" in regions.empty_reason
    assert regions.summary()["legs"][0]["empty_reason"]


def test_empty_common_with_feasible_legs_says_so():
    regions = hexdesign.allowable_region(hexdesign.example_problem("merlet-trajectory0"))
    assert not regions
    assert all(not g.is_empty for g in regions.legs)
    assert "none in common" in regions.empty_reason


def test_bad_arguments_raise():
    problem = _paper()
    with pytest.raises(ValueError, match="tolerance"):
        hexdesign.allowable_region(problem, tolerance=0.0)
    with pytest.raises(ValueError, match="bound"):
        hexdesign.allowable_region(problem, bound="middle")  # type: ignore[arg-type]


def test_geojson_schema_and_bounds():
    problem = _paper()
    plain = hexdesign.allowable_region(problem)
    inner = hexdesign.allowable_region(problem, bound="inner")
    fc = to_geojson(plain, bounds=[inner])
    json.dumps(fc, allow_nan=False)
    props = [f["properties"] for f in fc["features"]]
    plain_props = [p for p in props if "bound" not in p]
    inner_props = [p for p in props if p.get("bound") == "inner"]
    assert len(plain_props) == len(inner_props) == 2 * (1 + len(problem.legs))
    assert {p["region"] for p in props} == {"allowable", "length"}
    assert fc["hexdesign"]["coordinates"] == ["R1", "r1"]
    for f in fc["features"]:
        g = shapely.geometry.shape(f["geometry"])
        assert g.is_valid and g.area == pytest.approx(f["properties"]["area"])


def test_geojson_of_an_empty_region():
    regions = hexdesign.allowable_region(hexdesign.example_problem("merlet-trajectory0"))
    first = to_geojson(regions)["features"][0]
    assert first["geometry"] == {"type": "MultiPolygon", "coordinates": []}
    assert first["properties"]["empty"] is True


def test_write_atomic_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.json"
    write_atomic(target, "one")
    write_atomic(target, "two")
    assert target.read_text() == "two"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_plots_return_their_artists():
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_leg_construction, plot_regions

    regions = hexdesign.allowable_region(_paper())
    fig, ax = plt.subplots()
    artists = plot_regions(regions, ax)
    labels = [a.get_label() for a in artists]
    assert "all legs" in labels and "leg 6" in labels
    common = next(a for a in artists if a.get_label() == "all legs")
    verts = common.get_path().vertices
    assert shapely.box(*regions.window.bounds).buffer(1e-9).contains(shapely.MultiPoint(verts))
    assert ax.get_xlim() == pytest.approx(regions.window.R1)
    plt.close(fig)
    fig3 = plot_leg_construction(_paper(), leg=0)
    assert len(fig3.axes) == 4
    # the last panel holds the leg's region for that segment: one or more patches
    assert len(fig3.axes[3].patches) >= 1
    assert np.isfinite(fig3.axes[0].patches[0].get_path().vertices).all()
    plt.close(fig3)
