"""Numerical degeneracies of the joint-limit regions, each named, each against the brute force.

The companion of ``test_degenerate.py`` (leg lengths). Every case is a whole problem
through :func:`hexdesign.allowable_region`, for the three bounds, compared on a grid
with :mod:`bruteforce_joints` as ``test_crosscheck_joints.py`` does: a disagreement is
allowed only where ``joint_margin`` (a lower bound of the distance to every boundary,
from the Lipschitz constants ``sqrt(2)`` and ``sqrt(2) (1 + cos h)``) is within the error
bound, and the guaranteed bounds may not err on their side beyond rounding.

Notation: ``a`` and ``R b`` span the *leg plane*: the leg vector is ``w = C + M x`` with
``M = [-a, R b]``, so the designs map onto the plane ``{C + M x}`` (normal ``a x R b``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.spatial.transform import Rotation

import hexdesign
from bruteforce import grid
from bruteforce_joints import joint_margin, joint_valid
from hexdesign.model.problem import Cone, JointLimit, Leg, Problem, Trajectory, Window

W = Window((0.0, 40.0), (0.0, 40.0))
BOUNDS = ("plain", "inner", "outer")


def _unit(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg)), 0.0])


def _rb(problem: Problem, leg: int, trajectory: int = 0) -> np.ndarray:
    """``R b_i`` of leg ``leg`` on a trajectory, base frame."""
    t = problem.trajectories[trajectory]
    R = Rotation.from_euler(problem.euler, t.orientation, degrees=True).as_matrix()
    return R @ _unit(problem.legs[leg].beta)


def _vec(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _agree(problem: Problem, n: int = 160) -> dict[str, hexdesign.Regions]:
    """Assert the joints kind matches the brute force for every bound; return the regions."""
    out = {}
    for bound in BOUNDS:
        regions = hexdesign.allowable_region(problem, bound=bound)  # type: ignore[arg-type]
        kind = regions.kinds["joints"]
        size = regions.window.size
        slack = regions.error_bound * (1 + 1e-9) + 1e-9 * size
        R1, r1 = grid(regions.window.bounds, n)
        per_leg, whole = joint_valid(problem, R1, r1)
        margin = joint_margin(problem, R1, r1)
        checks = [(f"leg {k + 1}", g, per_leg[:, k], margin[:, k]) for k, g in enumerate(kind.legs)]
        checks.append(("common", kind.common, whole, margin.min(axis=1)))
        for name, geom, truth, dist in checks:
            assert shapely.is_valid(geom), (bound, name, shapely.is_valid_reason(geom))
            shapely.prepare(geom)
            inside = np.asarray(shapely.contains_xy(geom, R1, r1))
            wrong = (inside != truth) & (dist > slack)
            assert not wrong.any(), f"{bound}, {name}: {wrong.sum()} designs beyond the bound"
            sure = dist > 1e-9 * size
            if bound == "inner":
                assert not (inside & ~truth & sure).any(), f"inner, {name}: invalid designs inside"
            if bound == "outer":
                assert not (~inside & truth & sure).any(), f"outer, {name}: valid designs outside"
        for geom, reason in zip(kind.legs, kind.why_empty, strict=True):
            assert bool(reason) == geom.is_empty, reason
        out[bound] = regions
    return out


def _one_leg(
    limit: JointLimit,
    path,
    *,
    orientation=(0.0, 0.0, 0.0),
    alpha=30.0,
    beta=100.0,
    joint="base",
    window=W,
):
    key = "base_joint" if joint == "base" else "platform_joint"
    leg = Leg(alpha=alpha, beta=beta, rho_min=0.0, rho_max=400.0, **{key: limit})
    return Problem((leg,), (Trajectory(tuple(path), orientation),), window=window)


# ---------------------------------------------------------------- a cone axis parallel to the leg plane


@pytest.mark.parametrize("half", [30.0, 60.0, 89.0])
@pytest.mark.parametrize("tilt", [0.0, 35.0])
def test_cone_axis_parallel_to_the_leg_plane(half, tilt):
    # n . c = 0: the section is a hyperbola branch whose centre is where the apex projects
    # (alpha = cos h (n . c) = 0 in conics' terms), for every half-angle below 90.
    problem = _one_leg(
        JointLimit(frame="base", cone=Cone((1.0, 0.0, 0.0), 45.0)),
        [(2.0, 1.0, 20.0), (6.0, -3.0, 24.0)],
        orientation=(10.0, tilt, 0.0),
    )
    a, rb = _unit(problem.legs[0].alpha), _rb(problem, 0)
    axis = -a + 0.5 * rb  # in the leg plane, pointing where w goes as R1 grows
    limit = JointLimit(frame="base", cone=Cone(_vec(axis), half))
    # A narrow cone about a horizontal axis needs long horizontal legs: a wide window.
    wide = Window((0.0, 150.0), (0.0, 150.0))
    problem = _one_leg(
        limit, problem.trajectories[0].path, orientation=(10.0, tilt, 0.0), window=wide
    )
    normal = np.cross(a, rb)
    assert abs(np.dot(normal, axis)) < 1e-12
    regions = _agree(problem)
    assert regions["plain"].kinds["joints"].legs[0].area > 0.0


def test_platform_cone_axis_parallel_to_the_leg_plane():
    # The same for a platform joint: its axis is carried to the base frame by -R.
    orientation = (0.0, 25.0, 15.0)
    probe = _one_leg(
        JointLimit(cone=Cone((0, 0, -1), 40.0)),
        [(0, 0, 25)],
        orientation=orientation,
        joint="platform",
    )
    a, rb = _unit(probe.legs[0].alpha), _rb(probe, 0)
    R = Rotation.from_euler("ZXZ", orientation, degrees=True).as_matrix()
    # -R p lies in span(a, R b): p = -R^T (a - 0.3 R b), in the platform frame.
    p = -R.T @ (a - 0.3 * rb)
    problem = _one_leg(
        JointLimit(frame="platform", cone=Cone(_vec(p), 70.0)),
        [(0.0, 0.0, 25.0), (4.0, 2.0, 27.0)],
        orientation=orientation,
        joint="platform",
    )
    assert abs(np.dot(np.cross(a, rb), R @ p)) < 1e-12
    _agree(problem)


# ---------------------------------------------------------------- half_angle = 90


@pytest.mark.parametrize(
    ("axis", "expect"),
    [
        ((0.0, 0.0, 1.0), "everything"),  # c . w = z > 0 whatever the design, at zero tilt
        ((0.0, 0.0, -1.0), "nothing"),
        ((1.0, 0.3, 0.4), "half-plane"),
    ],
)
def test_half_angle_90_is_a_half_plane(axis, expect):
    problem = _one_leg(
        JointLimit(frame="base", cone=Cone(axis, 90.0)), [(0.0, 0.0, 20.0), (5.0, 5.0, 22.0)]
    )
    regions = _agree(problem)
    geoms = [r.kinds["joints"].legs[0] for r in regions.values()]
    # Exact whatever the bound: straight edges.
    for g in geoms[1:]:
        assert shapely.symmetric_difference(g, geoms[0]).area <= 1e-9 * W.size**2
    if expect == "everything":
        assert geoms[0].equals(shapely.box(*W.bounds))
    elif expect == "nothing":
        assert geoms[0].is_empty
        reason = regions["plain"].kinds["joints"].why_empty[0]
        assert "leg 1" in reason and "base cone" in reason, reason
        assert regions["plain"].empty_reason
    else:
        assert 0.0 < geoms[0].area < W.size**2
        assert len(shapely.get_coordinates(geoms[0])) <= 8  # a clipped half-plane or two


@pytest.mark.parametrize("below", [1e-12, 1e-9, 1e-6])
def test_half_angle_a_hair_below_90(below):
    # cos h is tiny: the section is a hyperbola so flat that it is taken as two
    # half-planes less than eps / 2 apart, or sampled; either way within the bound.
    problem = _one_leg(
        JointLimit(frame="base", cone=Cone((1.0, 0.3, 0.4), 90.0 - below)),
        [(0.0, 0.0, 20.0), (5.0, 5.0, 22.0)],
    )
    regions = _agree(problem)
    exact = (
        hexdesign.allowable_region(
            _one_leg(
                JointLimit(frame="base", cone=Cone((1.0, 0.3, 0.4), 90.0)),
                problem.trajectories[0].path,
            )
        )
        .kinds["joints"]
        .legs[0]
    )
    got = regions["plain"].kinds["joints"].legs[0]
    assert got.within(exact.buffer(1e-9))
    assert shapely.hausdorff_distance(got, exact) < 1e-3 * W.size


# ---------------------------------------------------------------- a face normal orthogonal to a and R b


@pytest.mark.parametrize("tilt", [0.0, 30.0])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_face_normal_orthogonal_to_the_leg_plane(tilt, side):
    # w . n = C . n for every design: the face holds everywhere or nowhere.
    path = [(1.0, 2.0, 20.0), (4.0, -1.0, 23.0)]
    probe = _one_leg(JointLimit(pyramid=((0.0, 0.0, 1.0),)), path, orientation=(20.0, tilt, -10.0))
    a, rb = _unit(probe.legs[0].alpha), _rb(probe, 0)
    n = np.cross(a, rb)
    n = side * n * np.sign(np.dot(n, path[0]))  # side 1: C . n > 0 on the path, the face fails
    assert all(side * np.dot(n, p) > 0 for p in path)
    problem = _one_leg(
        JointLimit(frame="base", pyramid=(_vec(n),)), path, orientation=(20.0, tilt, -10.0)
    )
    regions = _agree(problem)
    geom = regions["plain"].kinds["joints"].legs[0]
    if side > 0:
        assert geom.is_empty
        reason = regions["plain"].kinds["joints"].why_empty[0]
        assert "base pyramid face 1" in reason and "trajectories[0]" in reason, reason
    else:
        assert geom.equals(shapely.box(*W.bounds))


def test_face_normal_orthogonal_to_the_leg_plane_on_a_crossing_path():
    # C . n changes sign along the segment: no design keeps the face on both ends.
    probe = _one_leg(
        JointLimit(pyramid=((0.0, 0.0, 1.0),)), [(0, 0, 20)], orientation=(0.0, 30.0, 0.0)
    )
    n = np.cross(_unit(probe.legs[0].alpha), _rb(probe, 0))
    # Two ends on opposite sides of the plane n . C = 0 (both above the base).
    unit = n / np.linalg.norm(n)
    foot = np.array([0.0, 0.0, 20.0]) - np.dot(unit, [0.0, 0.0, 20.0]) * unit
    start, end = foot + 3.0 * unit, foot - 3.0 * unit
    assert np.dot(n, start) * np.dot(n, end) < 0 and min(start[2], end[2]) > 0
    problem = _one_leg(
        JointLimit(frame="base", pyramid=(_vec(n),)),
        [_vec(start), _vec(end)],
        orientation=(0.0, 30.0, 0.0),
    )
    regions = _agree(problem)
    assert regions["plain"].kinds["joints"].legs[0].is_empty
    assert not regions["plain"] and regions["plain"].empty_reason


# ---------------------------------------------------------------- the apex in the section plane


def _apex_in_plane(tilt: float, axis_of, half: float) -> Problem:
    """A pose where the leg plane passes through the cone's apex: w = 0 at the design (12, 8)."""
    orientation = (0.0, tilt, 0.0)
    probe = _one_leg(
        JointLimit(pyramid=((0.0, 0.0, 1.0),)),
        [(0, 0, 20)],
        orientation=orientation,
        alpha=30.0,
        beta=250.0,
    )
    a, rb = _unit(30.0), _rb(probe, 0)
    C = 12.0 * a - 8.0 * rb  # w = C - R1 a + r1 R b vanishes at (R1, r1) = (12, 8)
    assert C[2] > 0.0, "the platform centre must be above the base"
    axis = axis_of(a, rb)
    limit = JointLimit(frame="base", cone=Cone(_vec(axis), half))
    return _one_leg(limit, [_vec(C)], orientation=orientation, alpha=30.0, beta=250.0)


@pytest.mark.parametrize("half", [20.0, 45.0, 80.0])
def test_cone_apex_in_the_section_plane_gives_a_wedge(half):
    # The axis in the leg plane: the section is a wedge with its tip at (12, 8), exact.
    problem = _apex_in_plane(40.0, lambda a, rb: -a + 0.2 * rb, half)
    regions = _agree(problem)
    geoms = [r.kinds["joints"].legs[0] for r in regions.values()]
    assert geoms[0].area > 0.0
    for g in geoms[1:]:
        assert shapely.symmetric_difference(g, geoms[0]).area <= 1e-9 * W.size**2
    # The tip is a vertex of the wedge.
    tip = shapely.Point(12.0, 8.0)
    assert geoms[0].distance(tip) < 1e-6
    assert shapely.get_coordinates(geoms[0]).shape[0] <= 10


def test_cone_apex_in_the_section_plane_steep_axis_leaves_only_the_apex():
    # The axis far from the plane (more than the half-angle): the section is the apex
    # alone, a set of zero area; the region is empty and says why.
    problem = _apex_in_plane(
        40.0, lambda a, rb: np.cross(a, rb) * np.sign(np.cross(a, rb)[2]), 30.0
    )
    regions = _agree(problem)
    for r in regions.values():
        assert r.kinds["joints"].legs[0].is_empty
        assert "base cone" in r.kinds["joints"].why_empty[0]
        assert not r and r.empty_reason


def test_cone_apex_in_the_section_plane_on_a_segment():
    # Only one end of the segment has the apex in its plane: a wedge at that end,
    # an ordinary conic at the other; their intersection.
    problem = _apex_in_plane(40.0, lambda a, rb: -a + 0.2 * rb, 45.0)
    start = problem.trajectories[0].path[0]
    end = (start[0] + 1.0, start[1] + 2.0, start[2] + 3.0)
    problem = _one_leg(
        problem.legs[0].base_joint,
        [start, end],
        orientation=(0.0, 40.0, 0.0),
        alpha=30.0,
        beta=250.0,
    )
    regions = _agree(problem)
    assert regions["plain"].kinds["joints"].legs[0].area > 0.0


# ---------------------------------------------------------------- rank one and zero-length legs


def test_rank_one_cone_alpha_equals_beta_at_zero_tilt():
    # M = [-a, a]: w depends on r1 - R1 only; the cone section is a strip along R1 = r1.
    problem = _one_leg(
        JointLimit(frame="radial", cone=Cone((-0.3, 0.0, 1.0), 25.0)),
        [(0.0, 0.0, 20.37), (3.0, 2.0, 21.0)],
        alpha=40.0,
        beta=40.0,
    )
    regions = _agree(problem)
    geom = regions["plain"].kinds["joints"].legs[0]
    assert geom.area > 0.0
    b = geom.bounds
    assert b[2] - b[0] > 30.0 and b[3] - b[1] > 30.0


def test_a_design_with_a_zero_length_leg_is_allowed_for_the_cone():
    # At the apex the direction is undefined: skipped, allowed (docs/joints.md); the
    # region is a wedge whose tip is that design, and check agrees.
    problem = _apex_in_plane(40.0, lambda a, rb: -a + 0.2 * rb, 45.0)
    verdict = hexdesign.check_design(problem, 12.0, 8.0, kinds=["joints"])
    assert verdict, verdict.reasons()


# ---------------------------------------------------------------- the leg plane's normal along the cone axis


@pytest.mark.parametrize(
    ("euler", "orientation", "beta", "joint"),
    [
        # a x R b is -R z exactly: a tilt about x, beta = 270 (a base cone about R z).
        ("xyz", (22.0, 0.0, 0.0), 270.0, "base"),
        # Found by the long random run: R z orthogonal to x only to rounding, so the part of
        # the normal across the axis is pure rounding (a platform cone about -z).
        ("XYX", (90.12499999999962, 22.0, -89.99999999999959), 0.0, "platform"),
    ],
)
def test_leg_plane_normal_along_the_cone_axis(euler, orientation, beta, joint):
    # The section is a circle in the leg plane: every generator meets the plane at the
    # same distance, and conics must take any e0 orthogonal to the axis, exactly.
    R = Rotation.from_euler(euler, orientation, degrees=True).as_matrix()
    axis = (0.0, 0.0, -1.0) if joint == "platform" else _vec(R[:, 2])
    frame = "radial" if joint == "platform" else "base"
    limit = JointLimit(frame=frame, cone=Cone(axis, 15.0))  # type: ignore[arg-type]
    problem = _one_leg(
        limit, [(0.0, 0.0, 15.0)], orientation=orientation, alpha=0.0, beta=beta, joint=joint
    )
    problem = Problem(
        problem.legs, problem.trajectories, euler=euler, window=Window((0.0, 15.0), (0.0, 15.0))
    )
    a, rb = _unit(0.0), R @ _unit(beta)
    n = np.cross(a, rb)
    assert np.linalg.norm(np.cross(n / np.linalg.norm(n), R[:, 2])) < 1e-3
    regions = _agree(problem, n=200)
    geom = regions["plain"].kinds["joints"].legs[0]
    assert geom.area > 0.0
    # The plain polygon's vertices inside the window lie on the boundary of the set.
    from hexdesign.constraints import Context
    from hexdesign.constraints.joints import joint_sets
    from hexdesign.geometry import stacked_geometry

    window = problem.window.bounds
    cones = joint_sets(Context(problem, stacked_geometry(problem), window, 1e-4)).cones
    xy = shapely.get_coordinates(geom)
    inner = (xy[:, 0] > window[0] + 1e-9) & (xy[:, 0] < window[2] - 1e-9)
    inner &= (xy[:, 1] > window[1] + 1e-9) & (xy[:, 1] < window[3] - 1e-9)
    assert inner.sum() > 10
    assert np.abs(cones.values(xy[inner])).max() < 1e-9 * 15.0


# ---------------------------------------------------------------- opposite faces


@pytest.mark.parametrize("tilt", [0.0, 3.0, 40.0])
@pytest.mark.parametrize("joint", ["base", "platform"])
def test_opposite_faces_allow_a_plane_of_directions_only(tilt, joint):
    # n and -n: the direction must lie in the face plane, a line of designs with no
    # area. Their edges coincide up to an ulp, which GEOS's overlay may get wrong; the
    # faces are merged into one (empty) strip before any overlay.
    frame = "base" if joint == "base" else "platform"
    n = (0.3, 1.0, 0.2)
    limit = JointLimit(frame=frame, pyramid=(n, (-n[0], -n[1], -n[2])))  # type: ignore[arg-type]
    problem = _one_leg(
        limit, [(1.0, -2.0, 20.0), (3.0, 1.0, 22.0)], orientation=(0.0, tilt, 0.0), joint=joint
    )
    regions = _agree(problem)
    for r in regions.values():
        assert r.kinds["joints"].legs[0].is_empty
        reason = r.kinds["joints"].why_empty[0]
        assert f"{joint} pyramid face 1 and {joint} pyramid face 2" in reason, reason
    # A hair apart (the strip between them has area), they leave a thin band.
    wide = JointLimit(frame=frame, pyramid=(n, (-n[0], -n[1], -n[2] + 0.05)))  # type: ignore[arg-type]
    _agree(_with_limit(problem, wide, joint))


def _with_limit(problem: Problem, limit: JointLimit, joint: str) -> Problem:
    leg = problem.legs[0]
    key = "base_joint" if joint == "base" else "platform_joint"
    fields = {"base_joint": leg.base_joint, "platform_joint": leg.platform_joint, key: limit}
    return Problem(
        (Leg(leg.alpha, leg.beta, leg.rho_min, leg.rho_max, **fields),),
        problem.trajectories,
        euler=problem.euler,
        window=problem.window,
    )


def test_rank_one_cone_with_an_axis_a_hair_off_the_vertical_does_not_overflow():
    # Found by the long random run: alpha = beta (M of rank one) and a cone axis with a
    # component of 1.8e-158; the line's candidate ends reach 1e160, where |w| overflowed
    # and inf >= inf decided a piece. The test is homogeneous: scaled, it is exact.
    import warnings

    problem = _one_leg(
        JointLimit(frame="radial", cone=Cone((1.7620415509927747e-158, 0.0, -1.0), 15.0)),
        [(0.0, 0.0, 15.0)],
        alpha=0.0,
        beta=0.0,
        joint="platform",
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        _agree(problem)


def test_roots_of_a_quadratic_with_a_middle_term_of_rounding_size():
    # Found by the long random run: B = -2e-308 made the unused linear branch overflow.
    import warnings

    from hexdesign.sets.conics import _roots

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        r1, r2 = _roots(np.array([-0.9330127]), np.array([-2.07602217e-308]), np.array([15.0]))
    assert sorted([r1[0], r2[0]]) == pytest.approx(
        [-np.sqrt(15 / 0.9330127), np.sqrt(15 / 0.9330127)]
    )
