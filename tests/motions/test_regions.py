"""Regions over motions that turn, against the independent brute force."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import hexdesign
from hexdesign.model.loading import parse_problem

from . import bruteforce as bf
from .cases import joints_problem, legs, lengths_problem, workspace

TOL = 3e-3


@pytest.fixture(scope="module")
def bounds():
    problem = joints_problem()
    inner = hexdesign.allowable_region(problem, tolerance=TOL, bound="inner")
    outer = hexdesign.allowable_region(problem, tolerance=TOL, bound="outer")
    return problem, inner, outer


def _points_in(geom: shapely.Geometry, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = geom.bounds
    pts = np.column_stack([rng.uniform(xmin, xmax, 40 * n), rng.uniform(ymin, ymax, 40 * n)])
    inside = shapely.contains_xy(geom, pts[:, 0], pts[:, 1])
    # Also points right on the boundary's vertices, where a bound binds.
    verts = shapely.get_coordinates(geom.boundary)
    verts = verts[
        np.random.default_rng(seed + 1).choice(len(verts), min(n, len(verts)), replace=False)
    ]
    return np.concatenate([pts[inside][:n], verts])


def _selected(found, leg=None, kind=None):
    out = []
    for (i, name), (value, where) in found.items():
        if leg is not None and i != leg:
            continue
        is_length = name.startswith("rho_")
        if (kind == "length" and not is_length) or (kind == "joints" and is_length):
            continue
        out.append((value, i, name, where))
    return max(out, default=(-np.inf, None, None, None))


def test_bounds_are_nested_and_the_gap_is_stated(bounds) -> None:
    _, inner, outer = bounds
    assert not inner.common.is_empty
    assert inner.common.difference(outer.common).area <= 1e-9 * outer.common.area
    assert inner.common.area < outer.common.area
    assert 0 < inner.gap == outer.gap <= 0.05 * inner.window.size
    assert outer.error_bound >= outer.gap
    assert inner.bound == "inner" and outer.bound == "outer"


@pytest.mark.parametrize("scope", ["common", "leg", "kind"])
def test_inner_holds_no_failing_design(bounds, scope) -> None:
    problem, inner, _ = bounds
    if scope == "common":
        cases = [(inner.common, None, None)]
    elif scope == "leg":
        cases = [(inner.legs[i], i, None) for i in (0, 3)]
    else:
        cases = [(inner.kinds[k].legs[2], 2, k) for k in ("length", "joints")]
    for geom, leg, kind in cases:
        assert not geom.is_empty
        for R1, r1 in _points_in(geom, 6, seed=1):
            found = bf.worst(problem, R1, r1, k=5, n_random=150, refine=2)
            value, i, name, where = _selected(found, leg, kind)
            assert value <= 1e-9, (R1, r1, i, name, value, where)


def test_outer_holds_every_valid_design_outside_the_band(bounds) -> None:
    problem, _, outer = bounds
    xmin, ymin, xmax, ymax = outer.window.bounds
    rng = np.random.default_rng(5)
    # Designs around the outer region, most of them near its boundary.
    box = outer.common.buffer(0.05 * outer.window.size).bounds
    box = (max(box[0], xmin), max(box[1], ymin), min(box[2], xmax), min(box[3], ymax))
    designs = np.column_stack([rng.uniform(box[0], box[2], 60), rng.uniform(box[1], box[3], 60)])
    valid_seen = 0
    for R1, r1 in designs:
        found = bf.worst(problem, R1, r1, k=5, n_random=100, refine=1)
        if max(v for v, _ in found.values()) > 0:
            continue
        valid_seen += 1
        p = shapely.Point(R1, r1)
        assert outer.common.contains(p) or outer.common.boundary.distance(p) <= outer.error_bound
    assert valid_seen > 0


def test_equal_orientations_give_todays_regions() -> None:
    base = {"legs": legs()}
    path = [[0, 0, 36], [2, 1, 40], [0, 1, 39]]
    same = parse_problem(
        {**base, "trajectories": [{"path": path, "orientation": [[10, 5, -10]] * 3}]}
    )
    const = parse_problem({**base, "trajectories": [{"path": path, "orientation": [10, 5, -10]}]})
    a = hexdesign.allowable_region(same, tolerance=1e-4)
    b = hexdesign.allowable_region(const, tolerance=1e-4)
    assert a.common.symmetric_difference(b.common).area <= 1e-12 * b.common.area
    assert a.gap == 0.0


def test_a_workspace_of_one_pose_is_todays_pose() -> None:
    ws = workspace(translation={}, rotation={}, orientation=[20, 7, -20], pivot=[1, 2, 9])
    one = lengths_problem(workspaces=[ws])
    pose = parse_problem(
        {"legs": legs(), "trajectories": [{"path": [ws["centre"]], "orientation": [20, 7, -20]}]}
    )
    for bound in ("inner", "outer"):
        a = hexdesign.allowable_region(one, tolerance=1e-4, bound=bound)
        b = hexdesign.allowable_region(pose, tolerance=1e-4, bound=bound, window=a.window)
        assert a.common.symmetric_difference(b.common).area <= 1e-6 * b.common.area, bound
        assert a.gap <= 2.5 * a.tolerance * a.window.size  # the polygons alone: inner vs outer


@pytest.mark.parametrize(
    "ws",
    [
        workspace(pivot=[0, 0, 0]),  # the pivot at the platform centre
        workspace(rotation={"z": [-10, 10]}),  # about one axis only
        workspace(rotation={"x": [3, 3], "y": [-2, 2]}, translation={"y": [0, 0]}),  # zero widths
    ],
)
def test_degenerate_workspaces_inner_is_safe(ws) -> None:
    problem = lengths_problem(workspaces=[ws])
    inner = hexdesign.allowable_region(problem, tolerance=1e-2, bound="inner")
    assert not inner.common.is_empty
    for R1, r1 in _points_in(inner.common, 5, seed=3):
        found = bf.worst(problem, R1, r1, k=5, n_random=100, refine=2)
        assert max(v for v, _ in found.values()) <= 1e-9


def test_design_and_indices_accept_turning_problems() -> None:
    from hexdesign.design.choice import best_design
    from hexdesign.design.indices import performance, poses

    problem = hexdesign.example_problem("telescope-hexapod")
    inner = hexdesign.allowable_region(problem, tolerance=2e-3, bound="inner")
    choice = best_design(problem, regions=inner)
    assert choice.found and choice.verified
    assert choice.circle is not None and choice.circle.valid
    # The indices are sampled over the box: its corners among the poses.
    ps = poses(problem, samples=3)
    assert len(ps.centre) == 4 * 4 * 3 * 8  # cells (3, 3, 2): z turns less; 8 corners
    assert performance(problem, choice.R1, choice.r1).dexterity.value > 0


def _random_inner_is_safe(spread: float, angles: list[float], pivot: float, heave: float) -> None:
    rot = {axis: [-a, a] for axis, a in zip("xyz", angles, strict=True)}
    ws = workspace(rotation=rot, pivot=[0, 0, pivot], translation={"z": [-heave, heave]})
    data = {"legs": legs(rho_min=30 - spread / 4, rho_max=46 + spread / 4), "workspaces": [ws]}
    problem = parse_problem(data)
    inner = hexdesign.allowable_region(problem, tolerance=1e-2, bound="inner")
    if inner.common.is_empty:
        return
    for R1, r1 in _points_in(inner.common, 3, seed=7):
        found = bf.worst(problem, R1, r1, k=4, n_random=80, refine=1)
        assert max(v for v, _ in found.values()) <= 1e-9, (R1, r1)


_RANDOM = {
    "spread": st.floats(0, 20),
    "angles": st.lists(st.floats(0, 8), min_size=3, max_size=3),
    "pivot": st.floats(-20, 20),
    "heave": st.floats(0, 2),
}


@settings(max_examples=3)
@given(**_RANDOM)
def test_random_problems_inner_is_safe(spread, angles, pivot, heave) -> None:
    _random_inner_is_safe(spread, angles, pivot, heave)


@pytest.mark.slow
@settings(max_examples=40)
@given(**_RANDOM)
def test_random_problems_inner_is_safe_long(spread, angles, pivot, heave) -> None:
    _random_inner_is_safe(spread, angles, pivot, heave)


@pytest.mark.parametrize("bound", ["inner", "outer"])
def test_convex_hulls_of_a_nodes_minimal_pieces_change_no_set_beyond_eps(bound, monkeypatch):
    """Each node's minimal-length pieces are replaced by their convex hull (the node's
    forbidden set is convex): the sets are those of the plain union, up to the
    polygons' eps, and never larger (the hull holds the union)."""
    from dataclasses import replace

    from hexdesign.motions import sample_geometry
    from hexdesign.motions import sets as motion_sets
    from hexdesign.motions.poses import grid, turning_motions
    from hexdesign.regions import default_window

    box = {"x": [-1.5, 1.5], "y": [-1, 1], "z": [-2, 2]}
    # rho_min 34: the minimal length binds (leg 2's set is 0.56 of its set without it).
    problem = lengths_problem(legs=legs(34.0, 46.0), workspaces=[workspace(translation=box)])
    g = grid(problem, turning_motions(problem)[0], 3, (60.0, 60.0))
    window = default_window(problem, sample_geometry(problem)).bounds
    eps = 1e-4 * max(window[2] - window[0], window[3] - window[1])
    hulls = motion_sets.length_region(problem, [g], window, eps, bound)
    free = replace(problem, legs=tuple(replace(leg, rho_min=0.0) for leg in problem.legs))
    no_min = motion_sets.length_region(free, [g], window, eps, bound)
    assert hulls.legs[1].area < 0.7 * no_min.legs[1].area
    plain = motion_sets.pose_geometry
    monkeypatch.setattr(
        motion_sets,
        "pose_geometry",
        lambda *a: (lambda geo, names: (replace(geo, convex_groups=None), names))(*plain(*a)),
    )
    union = motion_sets.length_region(problem, [g], window, eps, bound)
    for with_hulls, without in zip(hulls.legs, union.legs, strict=True):
        assert with_hulls.area > 0.0
        assert with_hulls.difference(without).area <= 1e-9 * without.area
        lost = without.difference(with_hulls)
        if not lost.is_empty:
            assert lost.buffer(-2.0 * eps).is_empty
