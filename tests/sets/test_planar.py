"""The exact planar sets and their polygons: classification and error bounds."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.sets.planar import Strips, ellipse_chord_count, quadratic_sets, strip_polygons


def _ellipse(center, angle, s1, s2):
    """A quadratic set |L x + m|^2 <= 1 for the ellipse of semi-axes s1, s2 at `angle`."""
    c, s = np.cos(angle), np.sin(angle)
    V = np.array([[c, -s], [s, c]])
    L = np.diag([1 / s1, 1 / s2]) @ V.T
    m = -L @ np.asarray(center, float)
    return L, m


def _boundary(center, angle, s1, s2, n=4000):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    c, s = np.cos(angle), np.sin(angle)
    V = np.array([[c, -s], [s, c]])
    return np.asarray(center) + (np.stack([s1 * np.cos(t), s2 * np.sin(t)], 1) @ V.T)


def test_classification_of_every_rank():
    L = np.array(
        [
            [[1.0, 0.0], [0.0, 1.0]],  # disc
            [[1.0, 0.0], [0.0, 0.0]],  # strip |x - 2| <= 1
            [[0.0, 0.0], [0.0, 0.0]],  # constant |m|^2 = 0 <= 1: everything
            [[0.0, 0.0], [0.0, 0.0]],  # constant 4 > 1: nothing
            [[1.0, 0.0], [0.0, 1.0]],  # negative radius: nothing
        ]
    )
    m = np.array([[0.0, 0.0], [-2.0, 0.0], [0.0, 0.0], [2.0, 0.0], [0.0, 0.0]])
    sets = quadratic_sets(L, m, np.array([1.0, 1.0, 1.0, 1.0, -1.0]))
    assert sets.kind.tolist() == [3, 2, 1, 0, 0]
    polys = sets.polygons((-5, -5, 5, 5), 1e-4)
    assert polys[1].area == pytest.approx(2 * 10)  # exact strip inside the window
    assert polys[2].area == pytest.approx(100)
    assert polys[3].is_empty and polys[4].is_empty


def test_rank_one_from_a_three_row_map_is_a_strip_not_a_parabola():
    # L of rank one with three rows: |l (u . x) + m|^2, l = (1, 2, 2), u = (1, 1)/sqrt(2)
    u = np.array([1.0, 1.0]) / np.sqrt(2)
    row = np.array([1.0, 2.0, 2.0])
    L = np.outer(row, u)[None]
    m = np.array([[0.5, -1.0, 3.0]])
    sets = quadratic_sets(L, m, np.array([16.0]))
    assert sets.kind[0] == 2
    t = np.linspace(-10, 10, 2001)
    pts = t[:, None] * u[None]
    exact = np.sum((row[None] * t[:, None] + m) ** 2, axis=1) <= 16.0
    got = sets.contains(pts)[0]
    assert np.array_equal(got, exact)


@settings(max_examples=30, deadline=None)
@given(
    cx=st.floats(-3, 3),
    cy=st.floats(-3, 3),
    angle=st.floats(0, np.pi),
    s1=st.floats(0.05, 50),
    s2=st.floats(0.05, 50),
    rel_eps=st.sampled_from([1e-3, 1e-4, 1e-5]),
)
def test_inner_and_outer_polygons_bracket_the_ellipse_within_eps(cx, cy, angle, s1, s2, rel_eps):
    window = (-4.0, -4.0, 4.0, 4.0)
    eps = rel_eps * 8
    L, m = _ellipse((cx, cy), angle, s1, s2)
    sets = quadratic_sets(L[None], m[None], np.array([1.0]))
    inner = sets.polygons(window, eps, "inner")[0]
    outer = sets.polygons(window, eps, "outer")[0]
    plain = sets.polygons(window, eps, "plain")[0]
    assert inner.equals(plain)
    win = shapely.box(*window)
    exact = shapely.intersection(shapely.Polygon(_boundary((cx, cy), angle, s1, s2)), win)
    if exact.is_empty:
        assert inner.is_empty
        return
    assert inner.is_valid and outer.is_valid
    # inner inside the ellipse: vertices satisfy the quadratic inequality (to rounding)
    xy = np.asarray(inner.exterior.coords)
    q = np.sum((xy @ L.T + m) ** 2, axis=1)
    assert np.all(q <= 1 + 1e-9)
    # outer holds the ellipse's boundary points within the window
    bnd = _boundary((cx, cy), angle, s1, s2)
    in_win = (np.abs(bnd) <= 4).all(axis=1)
    shapely.prepare(outer)
    assert np.all(shapely.intersects_xy(outer.buffer(1e-9 * 8), bnd[in_win, 0], bnd[in_win, 1]))
    # both within eps of the true clipped ellipse (Hausdorff), up to the dense sampling error
    sample_err = max(s1, s2) * (1 - np.cos(np.pi / 4000))
    assert shapely.hausdorff_distance(inner, exact, densify=0.2) <= eps + sample_err + 1e-12
    assert shapely.hausdorff_distance(outer, exact, densify=0.2) <= eps + sample_err + 1e-12
    assert inner.area <= exact.area + 1e-9 <= outer.area + 2e-9


def test_a_huge_ellipse_is_refined_only_near_the_window():
    # semi-axis 1e6 times the window: the polygon stays small and within eps inside the window
    window = (0.0, 0.0, 1.0, 1.0)
    L, m = _ellipse((1e6, 0.5), 0.0, 1e6 - 0.5, 1e3)  # left end of the ellipse crosses the window
    sets = quadratic_sets(L[None], m[None], np.array([1.0]))
    poly = sets.polygons(window, 1e-5)[0]
    assert len(poly.exterior.coords) < 5000
    # near its end the boundary is x = 0.5 + a (y - 0.5)^2 / (2 b^2) to high order
    a, b = 1e6 - 0.5, 1e3
    assert poly.area == pytest.approx(0.5 - a / (24 * b**2), abs=2e-5)


def test_an_ellipse_holding_the_window_gives_the_window():
    L, m = _ellipse((0.5, 0.5), 0.3, 10, 20)
    poly = quadratic_sets(L[None], m[None], np.array([1.0])).polygons((0, 0, 1, 1), 1e-5)[0]
    assert poly.equals(shapely.box(0, 0, 1, 1))


def test_chord_count_meets_the_bound():
    for s, eps in [(1.0, 1e-4), (100.0, 1e-3), (1.0, 0.5)]:
        n = ellipse_chord_count(s, eps)
        assert s * (1 - np.cos(np.pi / n)) <= eps


def test_strips_and_half_planes_are_exact():
    strips = Strips.from_linear(
        np.array([[1.0, 1.0], [0.0, 2.0], [0.0, 0.0], [0.0, 0.0]]),
        np.array([0.0, -np.inf, -1.0, 1.0]),
        np.array([1.0, 2.0, 1.0, 2.0]),
    )
    polys = strip_polygons(strips, (0, 0, 3, 3))
    # 0 <= x + y <= 1 in the box: a triangle of area 1/2
    assert polys[0].area == pytest.approx(0.5)
    # 2 y <= 2: y <= 1
    assert polys[1].area == pytest.approx(3.0)
    # w = 0 with 0 in [lo, hi]: everything; 0 not in [1, 2]: nothing
    assert polys[2].area == pytest.approx(9.0)
    assert polys[3].is_empty


def _nearly_degenerate(theta, sign, a_angle, n_angle):
    """L = [-a, +-(cos theta a + sin theta n)], (3, 2): a leg whose R b is within theta of +-a."""
    a = np.array([np.cos(a_angle), np.sin(a_angle), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    n = z * np.cos(n_angle) + np.cross(z, a) * np.sin(n_angle)
    return np.stack([-a, sign * (np.cos(theta) * a + np.sin(theta) * n)], axis=1)


def _local(L, m, rho2):
    """The set |L x + m|^2 <= rho2 with L^T L = [[1, c], [c, 1]] in its eigenbasis.

    Returns the unit big and small axes and ``w2(t_s)``: the set is
    ``(t_b - t0)^2 <= w2(t_s)`` with ``t_b = big . x``, ``t_s = small . x``, and ``t0``.
    """
    c = L[:, 0] @ L[:, 1]
    big = np.array([1.0, np.sign(c)]) / np.sqrt(2.0)  # eigenvalue 1 + |c|
    small = np.array([1.0, -np.sign(c)]) / np.sqrt(2.0)
    lam_b = 1.0 + abs(c)
    lam_s = np.sum(np.cross(L[:, 0], L[:, 1]) ** 2) / lam_b  # 1 - |c|, without cancellation
    g = L.T @ m
    gb, gs = big @ g, small @ g

    def w2(ts):
        return (gb**2 - lam_b * (m @ m - rho2 + lam_s * ts**2 + 2 * gs * ts)) / lam_b**2

    return big, small, w2, -gb / lam_b


def _line_distance(L, m, rho2, x):
    """``|L x + m|^2 - rho2`` at x (p, 2), and the distance from x to the set's boundary
    along the big axis: an upper bound of its distance to the boundary (infinite where
    that line misses the set)."""
    big, small, w2, t0 = _local(L, m, rho2)
    value = np.sum((x @ L.T + m) ** 2, axis=1) - rho2
    w = w2(x @ small)
    with np.errstate(invalid="ignore"):
        dist = np.where(w >= 0.0, np.abs(np.abs(x @ big - t0) - np.sqrt(w)), np.inf)
    return value, dist


def _near_boundary(L, m, rho2, window, eps, rng, n=3000):
    """Random points of the window, half of them within 3 eps of the set's boundary."""
    big, small, w2, t0 = _local(L, m, rho2)
    x = rng.uniform(window[:2], window[2:], size=(n, 2))
    corners = np.array([window[:2], [window[2], window[1]], window[2:], [window[0], window[3]]])
    ts = rng.uniform((corners @ small).min(), (corners @ small).max(), size=n)
    with np.errstate(invalid="ignore"):
        side = rng.choice([-1.0, 1.0], n) * np.sqrt(np.maximum(w2(ts), 0.0))
    tb = t0 + side + rng.uniform(-3 * eps, 3 * eps, n)
    y = ts[:, None] * small + tb[:, None] * big
    y = y[np.all((y >= window[:2]) & (y <= window[2:]), axis=1)]
    return np.concatenate([x, y])


def _check_bounds(L, m, rho2, window, eps, bound, seed, *, point_rounding=True):
    """The polygon of the set for ``bound``: one-sided, and its errors within eps.

    With ``point_rounding``, the vertices of a set drawn as its ellipse may be outside
    by the rounding of their construction, a few ulps of ``|c| + s`` in position
    (docs/method.md, *Exact planar sets*); without, only by the window's rounding.
    """
    sets = quadratic_sets(L[None], m[None], np.array([rho2]), window=window, eps=eps, bound=bound)
    poly = sets.polygons(window, eps, bound)[0]
    assert poly.is_empty or poly.is_valid
    far = np.hypot(max(map(abs, window[::2])), max(map(abs, window[1::2])))
    slack = 1e-12 * (np.linalg.norm(m) + 2 * far + np.sqrt(rho2)) ** 2  # rounding of the value
    x = _near_boundary(L, m, rho2, window, eps, np.random.default_rng(seed))
    inside = shapely.contains_xy(poly, x[:, 0], x[:, 1])
    value, dist = _line_distance(L, m, rho2, x)
    if bound == "outer":
        assert not np.any(~inside & (value < -slack)), "outer: a point of the set is outside"
    else:  # vertices and points of the polygon are in the set
        verts = shapely.get_coordinates(poly)
        v_slack = slack
        if point_rounding and sets.kind[0] == 3:
            # a position error delta changes |L x + m|^2 by at most 2 |L x + m| |L| delta
            # + |L|^2 delta^2
            delta = 8 * np.finfo(float).eps * (np.abs(sets.center[0]).max() + sets.semi[0].max())
            norm_l = np.linalg.norm(L, ord=2)
            root = np.sqrt(np.maximum(_line_distance(L, m, rho2, verts)[0] + rho2, 0.0))
            v_slack = slack + 2 * root * norm_l * delta + (norm_l * delta) ** 2
        assert np.all(_line_distance(L, m, rho2, verts)[0] <= v_slack)
        assert not np.any(inside & (value > slack)), f"{bound}: a point outside the set is in"
    wrong = (inside & (value > slack)) | (~inside & (value < -slack))
    assert np.all(dist[wrong] <= eps * (1 + 1e-6)), bound
    return sets, poly


@seed(2026_12_13)  # reproducible: a rounding limit of huge ellipses is known (below)
@settings(max_examples=80, deadline=None)
@given(
    log_theta=st.floats(-17, -6.5),
    sign=st.sampled_from([1.0, -1.0]),
    a_angle=st.floats(0, 2 * np.pi),
    n_angle=st.floats(0, 2 * np.pi),
    m=st.tuples(*(st.floats(-30, 30),) * 3),
    rho=st.floats(1, 60),
    centre=st.tuples(st.floats(-60, 60), st.floats(-60, 60)),
    size=st.floats(1, 200),
    rel_eps=st.sampled_from([1e-4, 1e-5, 1e-7]),
    seed=st.integers(0, 2**32 - 1),
)
def test_strips_of_nearly_degenerate_sets_keep_the_bounds(
    log_theta, sign, a_angle, n_angle, m, rho, centre, size, rel_eps, seed
):
    # A set too long for an ellipse polygon is drawn as a strip: from inside with bound
    # "inner" (and "plain"), from outside with "outer", every design it gets wrong
    # within eps of the set's boundary (regression: the strip dropped the small
    # eigenvalue's terms, and an "inner" polygon poked out of the set).
    L = _nearly_degenerate(10.0**log_theta, sign, a_angle, n_angle)
    m = np.asarray(m)
    half = size / 2
    window = (centre[0] - half, centre[1] - half, centre[0] + half, centre[1] + half)
    for bound in ("plain", "inner", "outer"):
        try:
            _check_bounds(L, m, rho**2, window, rel_eps * size, bound, seed)
        except ProblemTooLargeError:
            # Refused, not wrong: only a sliver ending in the window (its exact
            # ellipse, 1e10 times longer than the window, is the polygon needed).
            _, small, w2, _ = _local(L, m, rho**2)
            ts = np.linspace(-1, 1, 1001) * np.hypot(half, half) + small @ centre
            assert np.any(w2(ts) < 0.0) and np.any(w2(ts) >= 0.0)


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="a set 1e7 times longer than the window drawn as its ellipse: vertices computed "
    "as c + V diag(s) (cos, sin) carry the rounding of |c| + s (about 2e-9 here), so an "
    "inscribed vertex may lie that far outside the set (far below eps, above the window's "
    "rounding); a uniform shrink would move the tips by more than eps",
)
@pytest.mark.parametrize("bound", ["plain", "inner"])
def test_inscribed_polygon_of_a_huge_ellipse_is_inside_up_to_the_windows_rounding(bound):
    # Found by test_strips_of_nearly_degenerate_sets_keep_the_bounds (hypothesis 6.155):
    # theta = 10^-6.5, a = n = x, m = (0, 0, 2), rho = 3, window [-1.5, 1.5]^2, eps 3e-7.
    # The property holds it to its vertices' construction rounding; this asks for the
    # window's rounding.
    L = _nearly_degenerate(10.0**-6.5, 1.0, 0.0, 0.0)
    window = (-1.5, -1.5, 1.5, 1.5)
    _check_bounds(L, np.array([0.0, 0.0, 2.0]), 9.0, window, 3e-7, bound, 0, point_rounding=False)


@pytest.mark.parametrize("bound", ["plain", "inner"])
def test_inscribed_polygon_of_a_huge_ellipse_is_inside_up_to_its_points_rounding(bound):
    # The same set: every vertex within a few ulps of |c| + s (about 3e-8 here) of it.
    L = _nearly_degenerate(10.0**-6.5, 1.0, 0.0, 0.0)
    _check_bounds(L, np.array([0.0, 0.0, 2.0]), 9.0, (-1.5, -1.5, 1.5, 1.5), 3e-7, bound, 0)


@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
@pytest.mark.parametrize("theta", [1e-7, 1e-9])
def test_a_nearly_degenerate_sliver_with_its_tip_in_the_window(theta, bound):
    # |(r1 - R1) a + (10 + theta r1) z|^2 <= (10 + 10 theta)^2: a sliver along R1 = r1,
    # |R1 - r1| <= sqrt(200 theta) at r1 = 0, ending at the tip r1 = 10 inside the window.
    L = _nearly_degenerate(theta, 1.0, 0.0, 0.0)
    m = np.array([0.0, 0.0, 10.0])
    window, eps = (0.0, 0.0, 20.0, 20.0), 1e-3
    sets, poly = _check_bounds(L, m, (10.0 + 10 * theta) ** 2, window, eps, bound, 7)
    if theta == 1e-9 and bound != "outer":
        # Thinner than eps: the strip from inside is empty, and every design of the
        # sliver is within eps of its boundary.
        assert sets.kind.tolist() == [0]
    else:
        # Wider than eps, or an outer strip that would run on past the tip: the set is
        # drawn as its long ellipse, whose polygon ends at the tip.
        assert sets.kind.tolist() == [3] and sets.semi.max() > 1e7
        assert 0.0 < poly.area and poly.bounds[3] < 10.0 + eps
