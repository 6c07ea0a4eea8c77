"""The intersection of ellipses and strips drawn from its exact arcs (hexdesign.sets.arcs).

Checked against a brute force that tests the quadratic inequalities ``|L x + m|^2
<= rho^2`` directly at sample points, and against the polygon path of
``intersect_groups``.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from hexdesign.sets import arcs as _arcs
from hexdesign.sets import planar
from hexdesign.sets.planar import Strips, intersect_groups, quadratic_sets

WINDOW = (-3.0, -3.0, 3.0, 3.0)


def _ellipse_rows(centers, angles, semis):
    """L (n, 2, 2), m (n, 2), rho2 (n,) of the ellipses ``|diag(1/s) V^T (x - c)| <= 1``."""
    L, m = [], []
    for c, a, (s1, s2) in zip(centers, angles, semis, strict=True):
        V = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        Li = np.diag([1 / s1, 1 / s2]) @ V.T
        L.append(Li)
        m.append(-Li @ np.asarray(c, float))
    return np.array(L), np.array(m), np.ones(len(L))


def _groups(draw, rng, n_groups):
    """L, m, rho2 and the group of each ellipse, ``draw(rng)`` giving one group's
    (centers, angles, semis)."""
    rows = [_ellipse_rows(*draw(rng))[:2] for _ in range(n_groups)]
    L = np.concatenate([r[0] for r in rows])
    m = np.concatenate([r[1] for r in rows])
    groups = np.repeat(np.arange(n_groups), [len(r[0]) for r in rows])
    return L, m, np.ones(len(L)), groups


def _random_groups(rng, n_groups, k_max=8):
    def draw(rng):
        k = int(rng.integers(2, k_max + 1))
        centers = rng.normal(scale=0.6, size=(k, 2))
        angles = rng.uniform(0, np.pi, k)
        return centers, angles, rng.uniform(0.8, 3.0, (k, 2))

    return _groups(draw, rng, n_groups)


def _margins(L, m, rho2, pts):
    """Per set and point: ``(|L x + m| - rho) / sigma_max(L)``, a lower bound on the signed
    distance to the set's boundary (negative inside): ``|L x + m|`` is
    ``sigma_max``-Lipschitz."""
    val = np.linalg.norm(np.einsum("nij,pj->npi", L, pts) + m[:, None, :], axis=2)
    sigma = np.linalg.norm(L, ord=2, axis=(1, 2))
    return (val - np.sqrt(rho2)[:, None]) / sigma[:, None]


def _grid(window, n):
    x = np.linspace(window[0], window[2], n)
    y = np.linspace(window[1], window[3], n)
    X, Y = np.meshgrid(x, y)
    return np.column_stack([X.ravel(), Y.ravel()])


def _check_against_bruteforce(L, m, rho2, groups, n_groups, eps, bound, regions, n=160):
    pts = _grid(WINDOW, n)
    margin = _margins(L, m, rho2, pts)
    rounding = 1e-9 * 6
    for g in range(n_groups):
        mine = groups == g
        worst = margin[mine].max(axis=0)  # > 0: outside some set of the group
        exact_in = worst <= 0.0
        got = shapely.intersects_xy(regions[g], pts[:, 0], pts[:, 1])
        # distance from a misclassified point to a boundary: at most eps
        near = np.abs(margin[mine]).min(axis=0)
        bad = got != exact_in
        assert np.all(near[bad] <= eps * (1 + 1e-9) + rounding), f"group {g}"
        if bound == "inner":
            assert np.all(worst[got] <= rounding), f"inner, group {g}"
        if bound == "outer":
            assert np.all(got[worst <= -rounding]), f"outer, group {g}"
        if not regions[g].is_empty:
            assert regions[g].is_valid
            verts = shapely.get_coordinates(regions[g])
            vm = _margins(L[mine], m[mine], rho2[mine], verts).max(axis=0)
            if bound == "outer":
                assert np.all(vm <= eps * (1 + 1e-9) + rounding)
            else:
                assert np.all(vm <= rounding), f"{bound}: a vertex outside, group {g}"


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
@pytest.mark.parametrize("seed", range(4))
def test_random_intersections_agree_with_the_bruteforce(bound, seed):
    rng = np.random.default_rng(seed)
    n_groups = 5
    L, m, rho2, groups = _random_groups(rng, n_groups)
    sets = quadratic_sets(L, m, rho2)
    eps = 1e-3
    regions = intersect_groups(sets, groups, n_groups, WINDOW, eps, bound)
    _check_against_bruteforce(L, m, rho2, groups, n_groups, eps, bound, regions)
    # the polygon path agrees within the error bounds of both
    polys = intersect_groups(sets, groups, n_groups, WINDOW, eps, bound, method="polygons")
    for a, b in zip(regions, polys, strict=True):
        assert a.is_empty == b.is_empty
        if not a.is_empty:
            assert shapely.hausdorff_distance(a, b) <= 2 * eps + 1e-12


def _convex(sets, groups, n_groups, eps=1e-3, bound="plain"):
    """The arcs of ``sets`` (ellipses and strips) in the window, straight from _arcs."""
    ell = sets.kind == 3
    st = np.flatnonzero(sets.kind == 2)
    xmin, ymin, xmax, ymax = WINDOW
    wn = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    wl = np.array([xmax, -xmin, ymax, -ymin])
    u = sets.strips.u[st]
    normal = np.concatenate([np.tile(wn, (n_groups, 1)), u, -u])
    level = np.concatenate([np.tile(wl, n_groups), sets.strips.hi[st], -sets.strips.lo[st]])
    hgroup = np.concatenate([np.repeat(np.arange(n_groups), 4), groups[st], groups[st]])
    ok = np.isfinite(level)
    outer = (wn, np.tile(wl, (n_groups, 1)))
    return _arcs.intersect_convex(
        sets.center[ell],
        sets.axes[ell],
        sets.semi[ell],
        groups[ell],
        normal[ok],
        level[ok],
        hgroup[ok],
        n_groups,
        eps,
        bound,
        outer,
        6.0,
        WINDOW,
    )


def test_generic_groups_take_the_arcs_not_the_polygons():
    rng = np.random.default_rng(7)
    L, m, rho2, groups = _random_groups(rng, 6)
    sets = quadratic_sets(L, m, rho2)
    regions = _convex(sets, groups, 6)
    assert regions is not None
    _check_against_bruteforce(L, m, rho2, groups, 6, 1e-3, "plain", regions)


def test_two_ellipses_crossing_four_times():
    # a cross: the intersection has four arcs of each
    L, m, rho2 = _ellipse_rows([(0, 0), (0, 0)], [0.0, np.pi / 2], [(2.5, 0.7), (2.5, 0.7)])
    sets = quadratic_sets(L, m, rho2)
    groups = np.zeros(2, np.intp)
    regions = _convex(sets, groups, 1)
    assert regions is not None
    _check_against_bruteforce(L, m, rho2, groups, 1, 1e-3, "plain", regions)
    # the area of the overlap of the two ellipses, from its polar form
    t = np.linspace(0, 2 * np.pi, 200_001)
    r = np.min(
        [
            1 / np.sqrt((np.cos(t) / 2.5) ** 2 + (np.sin(t) / 0.7) ** 2),
            1 / np.sqrt((np.sin(t) / 2.5) ** 2 + (np.cos(t) / 0.7) ** 2),
        ],
        axis=0,
    )
    exact = 0.5 * np.trapezoid(r**2, t)
    # inscribed: short of the exact area by at most eps times the perimeter
    area, perimeter = regions[0].area, regions[0].length
    assert exact - 1e-3 * perimeter <= area <= exact + 1e-9
    assert len(shapely.get_coordinates(regions[0])) > 8


def test_a_lens_narrower_than_the_chords_is_found():
    # two unit circles 2 - 1e-4 apart: a lens 1e-4 wide, 0.02 long, between samples
    L, m, rho2 = _ellipse_rows([(-1, 0.3), (1 - 1e-4, 0.3)], [0.0, 0.0], [(1, 1), (1, 1)])
    sets = quadratic_sets(L, m, rho2)
    regions = _convex(sets, np.zeros(2, np.intp), 1, eps=1e-6)
    assert regions is not None and not regions[0].is_empty
    d, r = 2 - 1e-4, 1.0
    exact = 2 * r**2 * np.arccos(d / (2 * r)) - 0.5 * d * np.sqrt(4 * r**2 - d**2)
    area, perimeter = regions[0].area, regions[0].length
    assert exact - 1e-6 * perimeter <= area <= exact * (1 + 1e-9)
    b = regions[0].bounds
    assert b[3] - b[1] == pytest.approx(2 * np.sqrt(1 - (d / 2) ** 2), rel=1e-3)


def test_equal_ellipses_in_a_group_are_one():
    L, m, rho2 = _ellipse_rows([(0.2, 0.1)] * 3, [0.4] * 3, [(2.0, 1.0)] * 3)
    sets = quadratic_sets(L, m, rho2)
    three = _convex(sets, np.zeros(3, np.intp), 1)
    one = _convex(sets.take(np.array([0])), np.zeros(1, np.intp), 1)
    assert three is not None and one is not None
    assert shapely.symmetric_difference(three[0], one[0]).area <= 1e-9


def test_a_tangency_is_left_to_the_polygons():
    # circles touching at one point: g has a double root there, which no interval
    # decides (|g| and |g'| vanish together); the polygons find no area
    L, m, rho2 = _ellipse_rows([(-1, 0), (1, 0)], [0.0, 0.0], [(1, 1), (1, 1)])
    sets = quadratic_sets(L, m, rho2)
    groups = np.zeros(2, np.intp)
    assert _convex(sets, groups, 1) is None
    region = intersect_groups(sets, groups, 1, WINDOW, 1e-3)[0]
    assert region.area <= 1e-12
    _check_against_bruteforce(L, m, rho2, groups, 1, 1e-3, "plain", [region])


def test_a_lens_1e13_wide_is_resolved_by_splitting():
    # circles overlapping by 1e-13: the two crossings are 6e-7 rad apart; the
    # intervals are split until they are told apart (w down to 2e-11 rad)
    L, m, rho2 = _ellipse_rows([(-1, 0), (1 - 1e-13, 0)], [0.0, 0.0], [(1, 1), (1, 1)])
    sets = quadratic_sets(L, m, rho2)
    region = _convex(sets, np.zeros(2, np.intp), 1, eps=1e-9)[0]
    b = region.bounds
    assert b[3] - b[1] == pytest.approx(2 * np.sqrt(1e-13), rel=1e-3)
    assert b[2] - b[0] <= 1.1e-13
    verts = shapely.get_coordinates(region)
    assert np.all(_margins(L, m, rho2, verts) <= 1e-15)


def test_a_long_ellipse_cut_by_the_window_has_its_ends_on_the_sides():
    # 8e5 long: its points round to 1e-10, far above the window's rounding; the ends
    # of its arc on the window's sides are put on them
    theta, s = 0.09227, 809201.0
    tip = -(s - 1.5) * np.array([np.cos(theta), np.sin(theta)])  # its tip 1.5 past the origin
    L, m, rho2 = _ellipse_rows([tip], [theta], [(s, 9.05)])
    sets = quadratic_sets(L, m, rho2, window=WINDOW, eps=1e-5, bound="plain")
    region = _convex(sets, np.zeros(1, np.intp), 1, eps=1e-5)[0]
    assert not region.is_empty
    x = shapely.get_coordinates(region)[:, 0]
    on_sides = np.abs(np.abs(x) - 3.0) <= 1e-8
    assert on_sides.sum() >= 2 and np.all(np.abs(x[on_sides]) == 3.0)
    _check_against_bruteforce(L, m, rho2, np.zeros(1, np.intp), 1, 1e-5, "plain", [region])


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
def test_strips_and_parallel_copies(bound):
    # an ellipse cut by a strip given twice (to rounding) and by the window
    L, m, rho2 = _ellipse_rows([(0.5, 0.0)], [0.3], [(4.0, 1.5)])
    u = np.array([[1.0, 1.0], [1.0, 1.0 + 1e-15]])
    strips = Strips.from_linear(u, np.array([-1.0, -1.0]), np.array([2.0, 2.0]))
    ell = quadratic_sets(L, m, rho2)
    sets = planar._concat_sets([ell, ell.take(np.array([0, 0]))])
    kind = sets.kind.copy()
    kind[1:] = 2
    sets = planar.QuadraticSets(
        kind,
        sets.center,
        sets.axes,
        sets.semi,
        Strips(
            np.concatenate([sets.strips.u[:1], strips.u]),
            np.concatenate([sets.strips.lo[:1], strips.lo]),
            np.concatenate([sets.strips.hi[:1], strips.hi]),
        ),
    )
    groups = np.zeros(3, np.intp)
    regions = _convex(sets, groups, 1, bound=bound)
    assert regions is not None
    # brute force: the ellipse, the strip and the window
    pts = _grid(WINDOW, 200)
    t = pts @ strips.u[0]
    inside = (_margins(L, m, rho2, pts)[0] <= 0) & (t >= strips.lo[0]) & (t <= strips.hi[0])
    got = shapely.intersects_xy(regions[0], pts[:, 0], pts[:, 1])
    dist = shapely.distance(regions[0].boundary, shapely.points(pts))
    assert np.all(dist[got != inside] <= 2e-3)
    assert regions[0].area == pytest.approx(
        intersect_groups(sets, groups, 1, WINDOW, 1e-3, bound, method="polygons")[0].area,
        rel=1e-3,
    )


def test_outer_polygons_hold_the_arcs_cut_by_the_window_and_stay_in_it():
    # coarse eps: tangent corners next to the window's sides stick out by up to eps
    L, m, rho2 = _ellipse_rows([(0.4, -1.9)], [0.3], [(2.5, 1.6)])
    sets = quadratic_sets(L, m, rho2)
    eps = 0.05
    region = _convex(sets, np.zeros(1, np.intp), 1, eps=eps, bound="outer")[0]
    xmin, ymin, xmax, ymax = WINDOW
    b = region.bounds
    assert xmin <= b[0] and ymin <= b[1] and b[2] <= xmax and b[3] <= ymax
    # the exact boundary inside the window, densely: covered (up to rounding)
    t = np.linspace(0, 2 * np.pi, 20_001)
    V = np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
    pts = np.array([0.4, -1.9]) + (np.stack([2.5 * np.cos(t), 1.6 * np.sin(t)], 1) @ V.T)
    inside = (pts[:, 1] >= ymin) & (pts[:, 0] <= xmax) & (pts[:, 0] >= xmin)
    dist = shapely.distance(region, shapely.points(pts[inside]))
    assert np.all(dist <= 1e-12)
    # and within eps of the exact set: the window's side cuts it straight
    assert region.area <= sets.polygons(WINDOW, eps, "outer")[0].area + 1e-12


def _stress_groups(rng, n_groups=4):
    """Groups of 1 to 9 ellipses from 0.05 to 20 across, a third of them up to 1e6 long
    with their tips in the window, and now and then two equal but for rounding."""

    def draw(rng):
        k = int(rng.integers(1, 10))
        centers = rng.normal(scale=rng.choice([0.1, 0.6, 2.0]), size=(k, 2))
        angles = rng.uniform(0, np.pi, k)
        semis = np.exp(rng.uniform(np.log(0.05), np.log(20), (k, 2)))
        long_ = rng.random(k) < 0.3
        semis[long_, 0] = np.exp(rng.uniform(np.log(10), np.log(1e6), long_.sum()))
        towards = np.stack([np.cos(angles), np.sin(angles)], 1)
        reach = semis[long_, 0:1] - rng.uniform(-2, 2, (long_.sum(), 1))
        centers[long_] = -towards[long_] * reach
        if k > 1 and rng.random() < 0.3:
            centers[1] = centers[0] + rng.normal(scale=1e-9, size=2)
            angles[1], semis[1] = angles[0], semis[0] * (1 + 1e-10)
        return centers, angles, semis

    return _groups(draw, rng, n_groups)


def _stress(seeds):
    for seed in seeds:
        rng = np.random.default_rng(1000 + seed)
        L, m, rho2, groups = _stress_groups(rng)
        for bound in ("plain", "inner", "outer"):
            eps = float(rng.choice([1e-2, 1e-3, 1e-5]))
            sets = quadratic_sets(L, m, rho2, window=WINDOW, eps=eps, bound=bound)
            regions = intersect_groups(sets, groups, 4, WINDOW, eps, bound)
            _check_against_bruteforce(L, m, rho2, groups, 4, eps, bound, regions, n=80)


def test_long_thin_and_equal_ellipses_agree_with_the_bruteforce():
    _stress(range(12))


@pytest.mark.slow
def test_long_thin_and_equal_ellipses_agree_with_the_bruteforce_long():
    _stress(range(12, 600))
