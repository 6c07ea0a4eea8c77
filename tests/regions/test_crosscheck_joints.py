"""Cross-check of the joint-limit regions against the brute-force reference.

The engine's regions are sampled on a 300 x 300 grid of designs over
``regions.window`` and compared with :mod:`bruteforce_joints`, which computes the
directions of the legs at their joints from the 3-D geometry. Wherever the two
disagree, the reference's distance bound (``min |g| / L`` over the limits, with the
Lipschitz constants ``L = sqrt(2)`` for a face and ``sqrt(2) (1 + cos h)`` for a cone,
see the module docstring there) must be at most ``regions.error_bound``: a
disagreement farther from every boundary is a bug. The whole robot is compared
with lengths and joints together (the length margin divided by its own Lipschitz
constant sqrt(2), see :mod:`bruteforce`).
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import hexdesign
from bruteforce import SQRT2, grid, length_margin, length_valid
from bruteforce_joints import (
    joint_angles_dense,
    joint_items,
    joint_margin,
    joint_valid,
    joint_valid_dense,
)
from hexdesign.model.problem import Cone, JointLimit, Leg, Problem, Trajectory, Window

TOLERANCE = 1e-5
GRID = 300
HYPOTHESIS_GRID = 80

MERLET_ALPHA = (35.0, 145.0, 155.0, 265.0, 275.0, 25.0)
MERLET_BETA = (85.0, 95.0, 205.0, 215.0, 325.0, 335.0)
PYRAMID = ((1.0, 0.0, 0.25), (-1.0, 0.0, -2.0), (0.0, 1.0, -1.0), (0.0, -1.0, -1.0))
TRAJECTORY_2 = Trajectory(
    path=((5.0, 0.0, 20.0), (-10.0, 10.0, 20.0)), orientation=(0.0, 20.0, 0.0), name="trajectory 2"
)
TILTED_TRAJECTORIES = (
    Trajectory(
        path=((0.0, 0.0, 35.0), (5.0, 3.0, 36.0), (8.0, -2.0, 38.0)),
        orientation=(10.0, 15.0, 5.0),
        name="polyline a",
    ),
    Trajectory(path=((-3.0, 2.0, 40.0), (0.0, 6.0, 37.0)), orientation=(30.0, 25.0, 0.0), name="b"),
)


def _rz(angle: float, v: tuple[float, float, float]) -> tuple[float, float, float]:
    out = Rotation.from_euler("z", angle, degrees=True).apply(np.asarray(v, float))
    return (float(out[0]), float(out[1]), float(out[2]))


def _legs(alphas, betas, rho_min, rho_max, **joints) -> tuple[Leg, ...]:
    return tuple(
        Leg(alpha=a, beta=b, rho_min=rho_min, rho_max=rho_max, **joints)
        for a, b in zip(alphas, betas, strict=True)
    )


def _merlet_pyramid(frame: str) -> Problem:
    """The merlet-pyramid example, its pyramid radial or written per leg in the base frame."""
    radial = JointLimit(frame="radial", pyramid=PYRAMID)
    if frame == "radial":
        legs = _legs(MERLET_ALPHA, MERLET_BETA, 22.0, 48.0, base_joint=radial)
    else:
        legs = tuple(
            Leg(
                alpha=a,
                beta=b,
                rho_min=22.0,
                rho_max=48.0,
                base_joint=JointLimit(frame="base", pyramid=tuple(_rz(a, n) for n in PYRAMID)),
            )
            for a, b in zip(MERLET_ALPHA, MERLET_BETA, strict=True)
        )
    return Problem(legs=legs, trajectories=(TRAJECTORY_2,), euler="ZXZ")


def _mixed() -> Problem:
    """Per-leg overrides of every sort: none, frames base/platform, pyramid and cone together."""
    axis = (-0.3, 0.0, 1.0)
    base_cone = JointLimit(frame="radial", cone=Cone(axis=axis, half_angle=40.0))
    platform_pyr = JointLimit(
        frame="platform",
        pyramid=(
            (0.0, 0.0, 1.0),
            (1.0, 0.2, 1.2),
            (-1.0, 0.1, 0.9),
            (0.1, 1.0, 1.0),
            (0.0, -1.0, 0.8),
        ),
    )
    both = JointLimit(
        frame="radial",
        pyramid=((1.0, 0.0, -0.2), (0.0, 1.0, -1.0), (0.0, -1.0, -1.0)),
        cone=Cone(axis=(-0.6, 0.0, 1.0), half_angle=35.0),
    )
    legs = (
        Leg(alpha=10.0, beta=50.0, rho_min=25.0, rho_max=55.0),  # no joint limit at all
        Leg(
            alpha=110.0,
            beta=70.0,
            rho_min=25.0,
            rho_max=55.0,
            base_joint=base_cone,
            platform_joint=platform_pyr,
        ),
        Leg(alpha=130.0, beta=170.0, rho_min=25.0, rho_max=55.0, base_joint=both),
        Leg(
            alpha=230.0,
            beta=190.0,
            rho_min=25.0,
            rho_max=55.0,
            base_joint=JointLimit(frame="base", cone=Cone(axis=(0.3, 0.5, 1.0), half_angle=90.0)),
            platform_joint=JointLimit(
                frame="radial", cone=Cone(axis=(-0.1, 0.4, -1.0), half_angle=32.0)
            ),
        ),
        Leg(
            alpha=250.0,
            beta=290.0,
            rho_min=25.0,
            rho_max=55.0,
            platform_joint=JointLimit(
                frame="platform", cone=Cone(axis=(0.2, -0.1, -1.0), half_angle=50.0)
            ),
        ),
    )
    return Problem(
        legs=legs,
        trajectories=TILTED_TRAJECTORIES,
        euler="xyz",
        window=Window((0.0, 70.0), (0.0, 70.0)),
    )


class Case(NamedTuple):
    problem: Problem
    legs_mixed: bool  # the joints reference has both classes on the grid for every constrained leg
    common_mixed: bool  # ... and for the whole robot (lengths and joints)


CASES: dict[str, Case] = {
    "merlet-pyramid-radial": Case(_merlet_pyramid("radial"), True, True),
    "merlet-pyramid-base-frame": Case(_merlet_pyramid("base"), True, True),
    "platform-pyramid-tilted": Case(
        Problem(
            legs=_legs(
                (10.0, 110.0, 130.0, 230.0, 250.0, 350.0),
                (50.0, 70.0, 170.0, 190.0, 290.0, 310.0),
                25.0,
                55.0,
                platform_joint=JointLimit(
                    frame="radial",
                    pyramid=((1.0, 0.0, 0.9), (-1.0, 0.0, 1.0), (0.0, 1.0, 1.8), (0.0, -1.0, 1.7)),
                ),
            ),
            trajectories=TILTED_TRAJECTORIES,
            euler="xyz",
            window=Window((0.0, 70.0), (0.0, 70.0)),
        ),
        True,
        True,
    ),
    "spherical-robot": Case(hexdesign.example_problem("spherical-robot"), True, True),
    "mixed-overrides": Case(_mixed(), True, True),
    # alpha_i = beta_i at zero tilt: M has rank one, every cone section is a strip.
    "alpha-equals-beta-cones": Case(
        Problem(
            legs=_legs(
                (0.0, 120.0, 240.0),
                (0.0, 120.0, 240.0),
                15.0,
                45.0,
                base_joint=JointLimit(
                    frame="radial", cone=Cone(axis=(-0.2, 0.1, 1.0), half_angle=25.0)
                ),
                platform_joint=JointLimit(
                    frame="radial", pyramid=((1.0, 0.0, 0.3), (-1.0, 0.0, 0.6))
                ),
            ),
            trajectories=(
                Trajectory(path=((0.0, 0.0, 20.37), (3.0, 2.0, 21.0), (6.0, 2.0, 21.0))),
            ),
            window=Window((0.0, 60.0), (0.0, 60.0)),
        ),
        True,
        True,
    ),
    # Wide cones with tilted axes: hyperbola branches; a single pose and a zero-length segment.
    "wide-cones-single-pose": Case(
        Problem(
            legs=_legs(
                MERLET_ALPHA,
                MERLET_BETA,
                20.0,
                50.0,
                base_joint=JointLimit(
                    frame="radial", cone=Cone(axis=(-1.0, 0.3, 0.6), half_angle=70.0)
                ),
                platform_joint=JointLimit(
                    frame="radial", cone=Cone(axis=(1.0, 0.0, -0.2), half_angle=75.0)
                ),
            ),
            trajectories=(
                Trajectory(path=((3.0, -2.0, 25.0),), orientation=(0.0, 15.0, 0.0), name="pose"),
                Trajectory(
                    path=((0.0, 0.0, 25.0), (0.0, 0.0, 25.0), (4.0, 3.0, 27.0)),
                    orientation=(20.0, 10.0, -5.0),
                ),
            ),
            window=Window((0.0, 70.0), (0.0, 70.0)),
        ),
        True,
        True,
    ),
}
IDS = list(CASES)


@functools.cache
def _regions(case_id: str, bound: str = "plain") -> Any:
    return hexdesign.allowable_region(CASES[case_id].problem, tolerance=TOLERANCE, bound=bound)  # type: ignore[arg-type]


@functools.cache
def _reference(case_id: str) -> dict[str, np.ndarray]:
    problem = CASES[case_id].problem
    R1, r1 = grid(_regions(case_id).window.bounds, GRID)
    joints_leg, joints_all = joint_valid(problem, R1, r1)
    lengths_leg, _ = length_valid(problem, R1, r1)
    jm = joint_margin(problem, R1, r1)
    lm = length_margin(problem, R1, r1) / SQRT2
    both_leg = joints_leg & lengths_leg
    return {
        "R1": R1,
        "r1": r1,
        "joints_leg": joints_leg,
        "joints_all": joints_all,
        "joints_margin": jm,
        "both_leg": both_leg,
        "both_all": both_leg.all(axis=1),
        "both_margin": np.minimum(jm, lm),
    }


def _inside(geom: Any, R1: np.ndarray, r1: np.ndarray) -> np.ndarray:
    shapely.prepare(geom)
    return np.asarray(shapely.contains_xy(geom, R1, r1), dtype=bool)


def _slack(regions: Any) -> float:
    # Distance bounds are in (R1, r1) units already; a little room for rounding.
    return regions.error_bound * (1 + 1e-9) + 1e-9 * regions.window.size


def _assert_agrees(label, legs, common, R1, r1, per_leg, whole, margin, slack) -> int:
    disagreements = 0
    checks = [(f"leg {k + 1}", g, per_leg[:, k], margin[:, k]) for k, g in enumerate(legs)]
    checks.append(("common", common, whole, margin.min(axis=1)))
    for name, geom, truth, dist in checks:
        differ = _inside(geom, R1, r1) != truth
        disagreements += int(differ.sum())
        bad = differ & (dist > slack)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            pytest.fail(
                f"{label}, {name}: {int(bad.sum())} of {len(R1)} designs misclassified beyond "
                f"the error bound; e.g. (R1, r1) = ({R1[i]!r}, {r1[i]!r}): reference says "
                f"{'inside' if truth[i] else 'outside'}, distance bound {dist[i]!r} > {slack!r}"
            )
    return disagreements


@pytest.mark.parametrize("case_id", IDS)
def test_regions_are_valid_and_inside_the_window(case_id):
    regions = _regions(case_id)
    kind = regions.kinds["joints"]
    box = shapely.box(*regions.window.bounds).buffer(1e-9 * regions.window.size, join_style="mitre")
    for geom in (*kind.legs, kind.common, *regions.legs, regions.common):
        assert shapely.is_valid(geom), shapely.is_valid_reason(geom)
        if not geom.is_empty:
            assert geom.geom_type in {"Polygon", "MultiPolygon"}
            assert shapely.covers(box, geom)
    assert all(
        reason == "" for reason, g in zip(kind.why_empty, kind.legs, strict=True) if not g.is_empty
    )


@pytest.mark.parametrize("case_id", IDS)
def test_grid_shows_both_classes(case_id):
    case = CASES[case_id]
    ref = _reference(case_id)
    constrained = {it.leg for it in joint_items(case.problem)}
    if case.legs_mixed:
        for k in sorted(constrained):
            col = ref["joints_leg"][:, k]
            assert col.any() and not col.all(), f"leg {k + 1}"
    if case.common_mixed:
        assert ref["both_all"].any() and not ref["both_all"].all()
        assert ref["joints_all"].any() and not ref["joints_all"].all()
    far = ref["both_margin"].min(axis=1) > _slack(_regions(case_id))
    assert far.mean() > 0.5


@pytest.mark.parametrize("case_id", IDS)
def test_joints_agree_with_bruteforce(case_id):
    regions = _regions(case_id)
    kind = regions.kinds["joints"]
    ref = _reference(case_id)
    _assert_agrees(
        "joints kind",
        kind.legs,
        kind.common,
        ref["R1"],
        ref["r1"],
        ref["joints_leg"],
        ref["joints_all"],
        ref["joints_margin"],
        _slack(regions),
    )


@pytest.mark.parametrize("case_id", IDS)
def test_whole_robot_agrees_with_lengths_and_joints(case_id):
    regions = _regions(case_id)
    ref = _reference(case_id)
    _assert_agrees(
        "whole robot",
        regions.legs,
        regions.common,
        ref["R1"],
        ref["r1"],
        ref["both_leg"],
        ref["both_all"],
        ref["both_margin"],
        _slack(regions),
    )


@pytest.mark.parametrize("case_id", IDS)
def test_allowable_region_is_lengths_and_joints(case_id):
    regions = _regions(case_id)
    length, joints = regions.kinds["length"], regions.kinds["joints"]
    assert set(regions.kinds) >= {"length", "joints"}
    tiny = 1e-9 * regions.window.size**2
    for k, leg in enumerate(regions.legs):
        expected = shapely.intersection(length.legs[k], joints.legs[k])
        assert shapely.symmetric_difference(leg, expected).area <= tiny, f"leg {k + 1}"
    expected = shapely.intersection(length.common, joints.common)
    assert shapely.symmetric_difference(regions.common, expected).area <= tiny


@pytest.mark.parametrize(
    "case_id", ["spherical-robot", "mixed-overrides", "wide-cones-single-pose"]
)
@pytest.mark.parametrize("bound", ["inner", "outer"])
def test_bounds_hold_the_bruteforce_valid_set(case_id, bound):
    regions = _regions(case_id, bound)
    ref = _reference(case_id)
    assert regions.bound == bound
    R1, r1 = ref["R1"], ref["r1"]
    # Rounding: designs within 1e-9 of a boundary may fall either way.
    sure = ref["both_margin"] > 1e-9 * regions.window.size
    for k, geom in enumerate(regions.legs):
        inside = _inside(geom, R1, r1)
        truth = ref["both_leg"][:, k]
        wrong = (inside & ~truth) if bound == "inner" else (~inside & truth)
        wrong &= sure[:, k]
        assert not wrong.any(), f"leg {k + 1}: {int(wrong.sum())} designs break the {bound} bound"
        joints_inside = _inside(regions.kinds["joints"].legs[k], R1, r1)
        truth = ref["joints_leg"][:, k]
        wrong = (joints_inside & ~truth) if bound == "inner" else (~joints_inside & truth)
        wrong &= ref["joints_margin"][:, k] > 1e-9 * regions.window.size
        assert not wrong.any(), f"joints, leg {k + 1}"
    inside = _inside(regions.common, R1, r1)
    wrong = (inside & ~ref["both_all"]) if bound == "inner" else (~inside & ref["both_all"])
    assert not (wrong & sure.all(axis=1)).any()


def test_radial_frame_equals_the_same_normals_written_in_the_base_frame():
    a = _regions("merlet-pyramid-radial")
    b = _regions("merlet-pyramid-base-frame")
    assert a.window.bounds == b.window.bounds
    for ga, gb in zip(a.kinds["joints"].legs, b.kinds["joints"].legs, strict=True):
        assert ga.area > 0.0
        assert shapely.symmetric_difference(ga, gb).area <= 1e-9 * ga.area
    # ... and the radial turn matters: without it the legs' regions differ.
    unturned = Problem(
        legs=_legs(
            MERLET_ALPHA,
            MERLET_BETA,
            22.0,
            48.0,
            base_joint=JointLimit(frame="base", pyramid=PYRAMID),
        ),
        trajectories=(TRAJECTORY_2,),
    )
    c = hexdesign.allowable_region(unturned, window=a.window)
    assert (
        shapely.symmetric_difference(a.kinds["joints"].legs[1], c.kinds["joints"].legs[1]).area
        > 1.0
    )


def test_per_leg_override_replaces_the_global_limit():
    problem = hexdesign.example_problem("spherical-robot")
    regions = _regions("spherical-robot")
    # Legs 2, 4, 6 override the global cones with mirrored ones: their regions are
    # those of the global cones mirrored, not those of the global cones.
    glob = problem.joints
    assert problem.legs[0].base_joint == glob.base and problem.legs[1].base_joint != glob.base
    plain = Problem(
        legs=tuple(
            Leg(g.alpha, g.beta, g.rho_min, g.rho_max, glob.base, glob.platform)
            for g in problem.legs
        ),
        trajectories=problem.trajectories,
        euler=problem.euler,
    )
    other = hexdesign.allowable_region(plain, window=regions.window)
    for k in (0, 2, 4):
        assert (
            shapely.symmetric_difference(
                regions.kinds["joints"].legs[k], other.kinds["joints"].legs[k]
            ).area
            < 1e-12
        )
    for k in (1, 3, 5):
        assert (
            shapely.symmetric_difference(
                regions.kinds["joints"].legs[k], other.kinds["joints"].legs[k]
            ).area
            > 1e-3
        )


def test_end_point_argument_matches_dense_sampling():
    # The brute force's exactness argument, checked by sampling lambda densely.
    for case_id in ("mixed-overrides", "spherical-robot", "platform-pyramid-tilted"):
        problem = CASES[case_id].problem
        ref = _reference(case_id)
        pick = np.random.default_rng(7).choice(len(ref["R1"]), 1500, replace=False)
        R1, r1 = ref["R1"][pick], ref["r1"][pick]
        dense_leg, _ = joint_valid_dense(problem, R1, r1, n_lambda=41)
        ends = ref["joints_leg"][pick]
        # Sampling can miss a violation between samples, never invent one.
        assert not (ends & ~dense_leg).any()
        assert (ends == dense_leg).mean() > 0.99


# ---------------------------------------------------------------- properties


def _circumscribed(
    axis: np.ndarray, half: float, k: int, phase: float
) -> tuple[tuple[float, float, float], ...]:
    """Outward normals of a k-faced pyramid whose faces touch the cone along k generators."""
    c = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(c[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(c, helper)
    u /= np.linalg.norm(u)
    v = np.cross(c, u)
    h = math.radians(half)
    normals = []
    for j in range(k):
        t = phase + 2 * math.pi * j / k
        n = -math.sin(h) * c + math.cos(h) * (math.cos(t) * u + math.sin(t) * v)
        normals.append((float(n[0]), float(n[1]), float(n[2])))
    return tuple(normals)


_coordinate = st.floats(-8.0, 8.0, allow_nan=False, allow_subnormal=False)


@seed(19950402)
@settings(
    max_examples=25, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    joint=st.sampled_from(["base", "platform"]),
    frame=st.sampled_from(["radial", "fixed"]),
    tilt=st.floats(0.0, 40.0),
    azimuth=st.floats(0.0, 360.0),
    half=st.floats(10.0, 60.0),
    faces=st.integers(3, 8),
    phase=st.floats(0.0, 6.3),
    orientation=st.tuples(st.floats(-90, 90), st.floats(0, 25), st.floats(-90, 90)),
    start=st.tuples(_coordinate, _coordinate, st.floats(20.0, 40.0)),
    step=st.tuples(_coordinate, _coordinate, _coordinate),
)
def test_circumscribed_pyramid_holds_the_cone_region(
    joint, frame, tilt, azimuth, half, faces, phase, orientation, start, step
):
    t, a = math.radians(tilt), math.radians(azimuth)
    axis = np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t)])
    if joint == "platform":
        axis = -axis
    fixed = "base" if joint == "base" else "platform"
    frame_name = "radial" if frame == "radial" else fixed
    cone = JointLimit(frame=frame_name, cone=Cone(axis=tuple(axis), half_angle=half))  # type: ignore[arg-type]
    pyramid = JointLimit(frame=frame_name, pyramid=_circumscribed(axis, half, faces, phase))  # type: ignore[arg-type]
    end = tuple(s + d for s, d in zip(start, step, strict=True))
    trajectories = (Trajectory(path=(start, end), orientation=orientation),)

    def problem(limit: JointLimit) -> Problem:
        key = "base_joint" if joint == "base" else "platform_joint"
        legs = tuple(
            Leg(alpha=al, beta=be, rho_min=0.0, rho_max=100.0, **{key: limit})
            for al, be in zip(MERLET_ALPHA, MERLET_BETA, strict=True)
        )
        return Problem(
            legs=legs,
            trajectories=trajectories,
            euler="ZXZ",
            window=Window((0.0, 60.0), (0.0, 60.0)),
        )

    inner_cone = hexdesign.allowable_region(problem(cone), bound="inner").kinds["joints"]
    plain_pyramid = hexdesign.allowable_region(problem(pyramid)).kinds["joints"]  # exact
    slack = 1e-9 * 60.0
    for k, (c_leg, p_leg) in enumerate(zip(inner_cone.legs, plain_pyramid.legs, strict=True)):
        assert shapely.difference(c_leg, p_leg.buffer(slack)).area <= 1e-12, f"leg {k + 1}"


@st.composite
def random_joint_problems(draw) -> Problem:
    """1-4 legs with random cones and pyramids (random frames), one short polyline, tilt <= 25."""
    height = draw(st.floats(15.0, 35.0))
    point = np.array([draw(_coordinate), draw(_coordinate), height])
    path = [tuple(float(c) for c in point)]
    for _ in range(draw(st.integers(0, 2))):
        point = point + np.array(
            [draw(st.floats(-5, 5)), draw(st.floats(-5, 5)), draw(st.floats(-4, 4))]
        )
        path.append(tuple(float(c) for c in point))
    legs = []
    for _ in range(draw(st.integers(1, 4))):
        limits = {}
        for key, own, sign in (("base_joint", "base", 1.0), ("platform_joint", "platform", -1.0)):
            if not draw(st.booleans()):
                continue
            frame = draw(st.sampled_from(["radial", own]))
            lean = (draw(st.floats(-0.8, 0.8)), draw(st.floats(-0.8, 0.8)), sign)
            if draw(st.booleans()):
                limits[key] = JointLimit(
                    frame=frame, cone=Cone(axis=lean, half_angle=draw(st.floats(5.0, 90.0)))
                )
            else:
                # A pyramid around the lean direction, 3-5 faces.
                n = draw(st.integers(3, 5))
                normals = _circumscribed(
                    np.array(lean), draw(st.floats(15.0, 60.0)), n, draw(st.floats(0, 6.3))
                )
                limits[key] = JointLimit(frame=frame, pyramid=normals)
        legs.append(
            Leg(
                alpha=draw(st.floats(0.0, 360.0)),
                beta=draw(st.floats(0.0, 360.0)),
                rho_min=0.0,
                rho_max=height + 40.0,
                **limits,
            )
        )
    if not any(leg.base_joint or leg.platform_joint for leg in legs):
        legs[0] = Leg(
            legs[0].alpha,
            legs[0].beta,
            0.0,
            height + 40.0,
            JointLimit(cone=Cone((0.0, 0.0, 1.0), 40.0)),
        )
    orientation = (draw(st.floats(-180, 180)), draw(st.floats(0, 25)), draw(st.floats(-180, 180)))
    return Problem(
        legs=tuple(legs),
        trajectories=(Trajectory(path=tuple(path), orientation=orientation),),
        window=Window((0.0, 60.0), (0.0, 60.0)),
    )


@seed(19950403)
@settings(
    max_examples=25, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(problem=random_joint_problems())
def test_random_joint_limits_agree_with_bruteforce(problem):
    regions = hexdesign.allowable_region(problem, tolerance=TOLERANCE)
    kind = regions.kinds["joints"]
    R1, r1 = grid(regions.window.bounds, HYPOTHESIS_GRID)
    per_leg, whole = joint_valid(problem, R1, r1)
    margin = joint_margin(problem, R1, r1)
    _assert_agrees(
        "joints kind", kind.legs, kind.common, R1, r1, per_leg, whole, margin, _slack(regions)
    )


# ---------------------------------------------------------------- check


def _check_cases() -> list[str]:
    return [
        "mixed-overrides",
        "spherical-robot",
        "platform-pyramid-tilted",
        "wide-cones-single-pose",
    ]


@pytest.mark.parametrize("case_id", _check_cases())
def test_check_design_agrees_with_bruteforce(case_id):
    problem = CASES[case_id].problem
    regions = _regions(case_id)
    window = regions.window.bounds
    rng = np.random.default_rng(1995)
    pool = np.column_stack(
        [rng.uniform(window[0], window[2], 5000), rng.uniform(window[1], window[3], 5000)]
    )
    # Half the designs inside the joints' region, half outside.
    inside = _inside(regions.kinds["joints"].common, pool[:, 0], pool[:, 1])
    designs = np.concatenate([pool[inside][:30], pool[~inside][:30]])
    verdicts = hexdesign.check_designs(problem, designs, kinds=["joints"])
    per_leg, whole = joint_valid(problem, designs[:, 0], designs[:, 1])
    margin = joint_margin(problem, designs[:, 0], designs[:, 1]).min(axis=1)
    assert whole.any() and not whole.all()
    for i, verdict in enumerate(verdicts):
        assert verdict.kinds == ("joints",)
        if margin[i] > 1e-9:
            assert bool(verdict) == bool(whole[i]), (designs[i], verdict.reasons())
        for item in verdict.items:
            if not item.ok:
                leg = item.legs[0] - 1
                assert not per_leg[i, leg] or margin[i] <= 1e-9
    # Worst values against dense sampling of the same angles.
    for i in range(0, 60, 6):
        verdict = verdicts[i]
        traj = problem.trajectories
        for t in range(len(traj)):
            n_seg = max(1, len(traj[t].path) - 1)
            for s in range(n_seg):
                angles, items = joint_angles_dense(problem, designs[i, 0], designs[i, 1], t, s)
                mine = [it for it in verdict.items if it.trajectory == t and it.segment == s]
                assert len(mine) == len(items)
                for j, (item, ref) in enumerate(zip(mine, items, strict=True)):
                    assert item.legs == (ref.leg + 1,)
                    name = (
                        f"{ref.joint} cone"
                        if ref.face < 0
                        else f"{ref.joint} pyramid face {ref.face + 1}"
                    )
                    assert item.constraint == name
                    sampled = angles[:, j].max()
                    # Exact maximum: at least every sample, at most a hair above the densest.
                    assert item.value >= sampled - 1e-9
                    assert item.value <= sampled + 0.05
                    assert item.limit == (ref.half_angle if ref.face < 0 else 0.0)
                    assert item.margin == pytest.approx(item.limit - item.value)
                    # The failing intervals are exact: sampled violations lie in them.
                    lam = np.linspace(0.0, 1.0, len(angles))
                    bad = angles[:, j] > item.limit + 1e-7
                    covered = np.zeros(len(lam), dtype=bool)
                    for lo, hi in item.failing:
                        covered |= (lam >= lo - 1e-9) & (lam <= hi + 1e-9)
                    assert not (bad & ~covered).any()
                    good = angles[:, j] < item.limit - 1e-7
                    assert not (
                        good
                        & covered
                        & ~np.isclose(lam[:, None], np.ravel(item.failing)[None]).any(axis=1)
                    ).any()
