"""The paper's theorems on the length conics, as properties, and the exact minimal union."""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from hexdesign.constraints import Context, lengths
from hexdesign.constraints.lengths import _point_sets, _segment_sets, leg_sets
from hexdesign.geometry import stacked_geometry
from hexdesign.model.problem import Leg, Problem, Trajectory

angles = st.floats(0, 360, allow_nan=False)
coords = st.floats(-15, 15, allow_nan=False)
tilts = st.tuples(st.floats(-180, 180), st.floats(-40, 40), st.floats(-180, 180))


def _problem(alpha, beta, p1, p2, orientation, rho=(30.0, 40.0)):
    return Problem(
        legs=(Leg(alpha, beta, *rho),),
        trajectories=(Trajectory(path=(p1, p2), orientation=orientation),),
    )


def _direct_lengths(problem, x, lam):
    """|C(lambda) + r1 R b - R1 a| from the 3-D points, for designs x (n, 2) and lambdas (k,)."""
    from scipy.spatial.transform import Rotation

    leg, traj = problem.legs[0], problem.trajectories[0]
    R = Rotation.from_euler(problem.euler, traj.orientation, degrees=True).as_matrix()
    a = np.array([np.cos(np.radians(leg.alpha)), np.sin(np.radians(leg.alpha)), 0.0])
    b = R @ np.array([np.cos(np.radians(leg.beta)), np.sin(np.radians(leg.beta)), 0.0])
    p1, p2 = np.asarray(traj.path[0]), np.asarray(traj.path[-1])
    C = p1[None] + lam[:, None] * (p2 - p1)[None]
    v = C[None] + x[:, 1, None, None] * b - x[:, 0, None, None] * a
    return np.linalg.norm(v, axis=-1)


def _centres(problem, lam):
    traj = problem.trajectories[0]
    p1, p2 = np.asarray(traj.path[0]), np.asarray(traj.path[-1])
    pts = tuple(tuple(p1 + t * (p2 - p1)) for t in lam)
    many = Problem(problem.legs, (Trajectory(path=pts, orientation=traj.orientation),))
    return _point_sets(stacked_geometry(many), np.array([40.0]))


@settings(max_examples=40, deadline=None)
@given(
    angles,
    angles,
    st.tuples(coords, coords, st.floats(10, 30)),
    st.tuples(coords, coords, st.floats(10, 30)),
    tilts,
)
def test_theorem_3_axes_at_45_degrees_and_centres_on_a_segment(alpha, beta, p1, p2, orientation):
    problem = _problem(alpha, beta, p1, p2, orientation)
    sets = _centres(problem, np.array([0.0, 0.25, 0.5, 1.0]))
    ellipses = sets.kind == 3
    if ellipses.sum() < 4:
        return
    # eigenvectors of [[1, -a.p], [-a.p, 1]] are (1, 1) and (1, -1): axes at pi/4
    cols = np.abs(sets.axes)
    assert np.allclose(cols, np.sqrt(0.5), atol=1e-6)
    c = sets.center
    assert np.allclose(c[1], 0.75 * c[0] + 0.25 * c[3], atol=1e-6 * (1 + np.abs(c).max()))
    assert np.allclose(c[2], 0.5 * (c[0] + c[3]), atol=1e-6 * (1 + np.abs(c).max()))


@settings(max_examples=40, deadline=None)
@given(angles, angles, coords, coords, coords, coords, st.floats(10, 30), st.floats(-180, 180))
def test_theorem_4_constant_dimensions_at_zero_tilt_and_constant_height(
    alpha, beta, x1, y1, x2, y2, z, psi
):
    problem = _problem(alpha, beta, (x1, y1, z), (x2, y2, z), (psi, 0.0, 0.0))
    sets = _centres(problem, np.linspace(0, 1, 7))
    if not np.all(sets.kind == 3):
        return
    assert np.allclose(sets.semi, sets.semi[0], rtol=1e-7, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    angles,
    angles,
    st.tuples(coords, coords, st.floats(10, 30)),
    st.tuples(coords, coords, st.floats(10, 30)),
    tilts,
)
def test_theorem_6_intersection_of_end_ellipses_is_inside_every_maximal_ellipse(
    alpha, beta, p1, p2, orientation
):
    problem = _problem(alpha, beta, p1, p2, orientation)
    geo = stacked_geometry(problem)
    window = (-80.0, -80.0, 80.0, 80.0)
    maximal, _ = leg_sets(Context(problem, geo, window, 1e-4, "inner"))
    inter = shapely.intersection_all(maximal[0])
    if inter.is_empty:
        return
    xy = np.concatenate([np.asarray(p.exterior.coords) for p in shapely.get_parts(inter)])
    rho = _direct_lengths(problem, xy, np.linspace(0, 1, 101))
    assert rho.max() <= 40.0 * (1 + 1e-9)


def test_regression_theorem_6_at_a_tilt_of_6e_8_degrees_inner_and_outer_strips():
    # Found by hypothesis (the test above). alpha = beta = 0 and a tilt of 5.96e-8 degrees
    # leave L^T L singular to 3e-19 of its size: the maximal sets are drawn as strips.
    # The strips dropped the small eigenvalue's terms lam_s t_s^2 + 2 g_s t_s, 1e-9 of
    # rho^2 in the window, and a vertex of the "inner" intersection had a leg
    # 40.0000000418 long. Strips are now fitted to the window from their bound's side.
    tilt = 5.960464477539063e-08
    problem = _problem(0.0, 0.0, (0.0, 0.0, 10.0), (0.0, 13.0, 10.0), (tilt, 0.0, tilt))
    geo = stacked_geometry(problem)
    window = (-80.0, -80.0, 80.0, 80.0)
    lam = np.array([0.0, 1.0])  # the longest leg is at an end (Theorem 6)
    inner = Context(problem, geo, window, 1e-4, "inner")
    maximal, _ = leg_sets(inner)
    assert np.all(_point_sets(geo, np.array([40.0])).kind == 2)  # strips, not ellipses
    inter = shapely.intersection_all(maximal[0])
    assert inter.area > 1e4
    assert _direct_lengths(problem, shapely.get_coordinates(inter), lam).max() <= 40.0
    region = lengths.compute(inner).legs[0]  # the same through intersect_groups
    rho = _direct_lengths(problem, shapely.get_coordinates(region), np.linspace(0, 1, 1001))
    assert rho.max() <= 40.0 and rho.min() >= 30.0 * (1 - 1e-12)
    # "outer": the maximal strips hold every design short enough at both ends.
    maximal, _ = leg_sets(Context(problem, geo, window, 1e-4, "outer"))
    outer = shapely.intersection_all(maximal[0])
    x = np.random.default_rng(1).uniform(-80, 80, (20000, 2))
    x = np.concatenate([x, shapely.get_coordinates(inter)])
    ok = _direct_lengths(problem, x, lam).max(axis=1) <= 40.0
    shapely.prepare(outer)
    assert np.all(shapely.intersects_xy(outer, x[ok, 0], x[ok, 1]))


@settings(max_examples=60, deadline=None)
@given(
    angles,
    angles,
    st.tuples(coords, coords, st.floats(0, 30)),
    st.tuples(coords, coords, st.floats(0, 30)),
    tilts,
    st.integers(0, 2**32 - 1),
)
def test_minimal_union_is_exact(alpha, beta, p1, p2, orientation, seed):
    """x is in E(0) u E(1) u (S n G) iff the leg is shorter than rho_min somewhere on the segment."""
    problem = _problem(alpha, beta, p1, p2, orientation)
    geo = stacked_geometry(problem)
    rng = np.random.default_rng(seed)
    x = rng.uniform(-60, 60, size=(400, 2))
    ends = _point_sets(geo, np.array([30.0])).contains(x).any(axis=0)
    if len(geo.starts):
        G, S, _ = _segment_sets(geo, np.array([30.0]))
        t = x @ S.u[0]
        middle = G.contains(x)[0] & (t > S.lo[0]) & (t < S.hi[0])
    else:
        middle = np.zeros(len(x), bool)
    predicted = ends | middle
    lam = np.linspace(0, 1, 4001)
    rho = _direct_lengths(problem, x, lam)
    dense_min = rho.min(axis=1)
    # dense sampling overestimates the minimum by at most |d| * (step/2) squared terms; keep clear cases
    seg = np.linalg.norm(np.subtract(p2, p1))
    slack = seg * (lam[1] - lam[0]) + 1e-9
    clear = np.abs(dense_min - 30.0) > slack
    assert np.array_equal(predicted[clear], (dense_min < 30.0)[clear])


def test_a_segment_too_short_to_square_is_a_pose():
    # 1e-200 long at the origin: its length squared underflows; it counts as a point
    problem = Problem(
        tuple(Leg(a, b, 30.0, 50.0) for a, b in zip((0, 120, 240), (60, 180, 300), strict=True)),
        (Trajectory(((0.0, 0.0, 0.0), (1e-200, 0.0, 0.0))),),
    )
    geo = stacked_geometry(problem)
    assert len(geo.starts) == 0 and len(geo.points) == 2
