"""Property-based cross-checks on whole random problems (tests/strategies.py).

For every drawn problem the engine's regions -- every kind per leg and for the whole
robot, and the combined allowable region -- are sampled on a grid of designs over
``regions.window`` and compared with the in-test brute forces:

* lengths: :mod:`bruteforce` (``length_valid``; ``length_margin / sqrt(2)`` is a
  distance to every boundary, the argument in its docstring);
* joints: :mod:`bruteforce_joints` (``joint_valid``; ``joint_margin`` is that distance,
  with the Lipschitz constants ``sqrt(2)`` and ``sqrt(2) (1 + cos h)``);
* interference: :mod:`bruteforce_interference`; of no thickness the polygons are exact
  and a disagreement needs both classes within the error bound (rings around the
  design, as in ``test_crosscheck_interference.py``); thick links are compared through
  the clearance ``G_bf - d`` against ``tau = clearance_tolerance(...)`` and the brute
  force's sampling error ``e``.

Each kind says, per leg, where the engine *must* classify a design inside and where
it *must* classify it outside (``_Kind.must``): far enough from every boundary for
the stated error bound (``bound="plain"``), or for rounding alone on the side that a
guaranteed bound promises (``"inner"``: no invalid design inside; ``"outer"``: no valid
design outside). The combined region must be inside where every kind must, and
outside where any kind must; the whole robot likewise over the legs. The same margins
and constants as the cross-check tests, reused from the brute-force modules.

Also asserted for every example: valid geometry inside the window, no exception
(empty intersections included), a non-empty reason for every empty region, the
nesting ``inner <= plain <= outer`` up to the error bound, and the loader's round trip.

The default run draws a few hundred problems; ``pytest --run-slow`` and
``HYPOTHESIS_PROFILE=long`` draw thousands (see docs/testing.md).
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections import Counter
from collections.abc import Callable
from typing import Any, Literal

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import event as _hypothesis_event
from hypothesis.control import currently_in_test_context

import bruteforce_interference as bfi
import hexdesign
import strategies
from bruteforce import SQRT2, grid, length_margin, length_valid
from bruteforce_joints import joint_margin, joint_valid
from hexdesign.cli import main
from hexdesign.constraints import KINDS
from hexdesign.constraints.interference import clearance_tolerance
from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.model.loading import parse_problem, problem_to_dict
from hexdesign.model.problem import Cone, Interference, JointLimit, Leg, Problem, Trajectory, Window
from hexdesign.sets import planar
from regression_cases import STRIPS_POINT, two_strips_sharing_an_edge

Bound = Literal["plain", "inner", "outer"]

GRID = 80
TOLERANCES = (1e-5, 1e-4, 1e-3)  # relative; coarse ones make boundary errors visible on the grid
N_LAMBDA = 33  # thick links: lambdas per segment sampled by the brute force

# "long" multiplies the default examples (HYPOTHESIS_PROFILE=long, see conftest.py).
_SCALE = 20 if os.environ.get("HYPOTHESIS_PROFILE") == "long" else 1


def _settings(n: int, **kw: Any) -> settings:
    return settings(
        max_examples=n * _SCALE,
        deadline=None,
        database=None,
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.filter_too_much,
        ],
        **kw,
    )


def event(text: str) -> None:
    """Record a statistic (``--hypothesis-show-statistics``), also callable from plain tests."""
    if currently_in_test_context():
        _hypothesis_event(text)


# ---------------------------------------------------------------- the reference


def _inside(geom: Any, R1: np.ndarray, r1: np.ndarray) -> np.ndarray:
    shapely.prepare(geom)
    return np.asarray(shapely.contains_xy(geom, R1, r1), dtype=bool)


@dataclasses.dataclass
class _Kind:
    """The brute force of one constraint kind on the grid.

    ``truth`` (n, L): the reference's classification. ``must(bound)``: boolean (n, L)
    arrays ``must_in, must_out``, where a disagreement of the engine is a bug.
    ``ambiguous(idx, legs)``: for kinds whose bound cannot be told from a margin
    (links of no thickness), whether designs ``idx`` lie within the bound of the
    boundary for some leg of ``legs``; disagreements there are then allowed.
    """

    name: str
    truth: np.ndarray
    must: Callable[[Bound], tuple[np.ndarray, np.ndarray]]
    ambiguous: Callable[[np.ndarray, list[int]], np.ndarray] | None = None


def _by_distance(name: str, truth: np.ndarray, dist: np.ndarray, regions: Any) -> _Kind:
    """A kind whose reference gives a lower bound ``dist`` of the distance to every boundary."""
    size = regions.window.size
    slack = regions.error_bound * (1 + 1e-9) + 1e-9 * size  # as the cross-check tests
    rounding = 1e-9 * size

    def must(bound: Bound) -> tuple[np.ndarray, np.ndarray]:
        # inner: nothing invalid inside, to rounding; outer: nothing valid outside.
        s_in = rounding if bound == "outer" else slack
        s_out = rounding if bound == "inner" else slack
        return truth & (dist > s_in), ~truth & (dist > s_out)

    return _Kind(name, truth, must)


def _rings(
    problem: Problem, R1: np.ndarray, r1: np.ndarray, legs: list[int], radius: float
) -> np.ndarray:
    """Per design: whether the brute force sees allowed and forbidden designs within ``radius``.

    The sampling of ``test_crosscheck_interference._both_classes_near``: the design and
    rings at a quarter, a half and the whole radius, 24 points each.
    """
    angles = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    rings = np.concatenate([[0.0], np.repeat([0.25, 0.5, 1.0], len(angles))]) * radius
    theta = np.concatenate([[0.0], np.tile(angles, 3)])
    out = np.zeros(len(R1), dtype=bool)
    for i, (x, y) in enumerate(zip(R1, r1, strict=True)):
        forbidden = bfi.per_leg(
            problem, bfi.crossing(problem, x + rings * np.cos(theta), y + rings * np.sin(theta))
        )
        state = forbidden[:, legs].any(axis=1)
        out[i] = bool(state.any() and not state.all())
    return out


def _interference(problem: Problem, regions: Any, R1: np.ndarray, r1: np.ndarray) -> _Kind:
    d = problem.interference.link_diameter
    size = regions.window.size
    if d == 0.0:
        forbidden = bfi.per_leg(problem, bfi.crossing(problem, R1, r1))
        truth = ~forbidden
        slack = max(regions.error_bound, 1e-9 * size)

        def must(bound: Bound) -> tuple[np.ndarray, np.ndarray]:
            return truth, ~truth  # exact polygons: refined lazily by the rings

        def ambiguous(idx: np.ndarray, legs: list[int]) -> np.ndarray:
            return _rings(problem, R1[idx], r1[idx], legs, slack)

        return _Kind("interference", truth, must, ambiguous)
    # Thick links: G <= G_bf <= G + e, classification within tau of the clearance d.
    G = bfi.clearance(problem, R1, r1, N_LAMBDA)
    m = np.full((len(R1), len(problem.legs)), np.inf)
    for k, pair in enumerate(bfi.leg_pairs(problem)):
        m[:, pair.i] = np.minimum(m[:, pair.i], G[:, k])
        m[:, pair.j] = np.minimum(m[:, pair.j], G[:, k])
    m -= d
    tau = clearance_tolerance(regions.error_bound, regions.window.bounds)
    e = bfi.sampling_error(problem, N_LAMBDA)
    tiny = 1e-9 * size

    def must(bound: Bound) -> tuple[np.ndarray, np.ndarray]:
        if bound == "outer":  # every design with clearance >= d is allowed
            return m >= e + tiny, m < -tau - tiny
        return m > tau + e + tiny, m < -tiny  # conservative

    return _Kind("interference", m >= 0.0, must)


def _reference(
    problem: Problem, regions: Any, n: int = GRID
) -> tuple[np.ndarray, np.ndarray, dict[str, _Kind]]:
    R1, r1 = grid(regions.window.bounds, n)
    kinds: dict[str, _Kind] = {}
    per_leg, _ = length_valid(problem, R1, r1)
    kinds["length"] = _by_distance(
        "length", per_leg, length_margin(problem, R1, r1) / SQRT2, regions
    )
    if "joints" in regions.kinds:
        per_leg, _ = joint_valid(problem, R1, r1)
        kinds["joints"] = _by_distance("joints", per_leg, joint_margin(problem, R1, r1), regions)
    if "interference" in regions.kinds:
        kinds["interference"] = _interference(problem, regions, R1, r1)
    return R1, r1, kinds


def _sure(
    must: list[tuple[np.ndarray, np.ndarray]], cols: list[int], rows: Any, skip: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Where the combination of the kinds' ``must`` (over legs ``cols``) is certain.

    Inside where every kind must be inside for every leg; outside where some kind must
    be outside for some leg. Kind ``skip`` is taken as uncertain (inside for no design).
    """
    ins = [mi[rows][:, cols].all(axis=1) for mi, _ in must]
    outs = [mo[rows][:, cols].any(axis=1) for j, (_, mo) in enumerate(must) if j != skip]
    must_in = np.all(ins, axis=0) & (skip is None)
    must_out = np.any(outs, axis=0) if outs else np.zeros_like(must_in)
    return must_in, must_out


def _assert_agrees(
    label: str, legs: tuple[Any, ...], common: Any, kinds: list[_Kind], bound: Bound, R1, r1
) -> int:
    """Assert the engine's ``legs`` and ``common`` within what ``kinds`` allow; count disagreements."""
    n_legs = len(legs)
    must = [k.must(bound) for k in kinds]
    disagreements = 0
    for leg in [*range(n_legs), None]:
        cols = list(range(n_legs)) if leg is None else [leg]
        engine = _inside(common if leg is None else legs[leg], R1, r1)
        truth = np.all([k.truth[:, cols].all(axis=1) for k in kinds], axis=0)
        disagreements += int((engine != truth).sum())
        must_in, must_out = _sure(must, cols, slice(None))
        bad = np.flatnonzero((engine & must_out) | (~engine & must_in))
        for j, kind in enumerate(kinds):
            if len(bad) and kind.ambiguous is not None:
                # Only where this kind is not ambiguous, or another kind is certain.
                loose = bad[kind.ambiguous(bad, cols)]
                m_in, m_out = _sure(must, cols, loose, skip=j)
                still = (engine[loose] & m_out) | (~engine[loose] & m_in)
                bad = np.union1d(np.setdiff1d(bad, loose), loose[still])
        if len(bad):
            i = int(bad[0])
            which = "whole robot" if leg is None else f"leg {leg + 1}"
            pytest.fail(
                f"{label} ({bound}), {which}: {len(bad)} of {len(R1)} designs misclassified beyond "
                f"the error bound; e.g. (R1, r1) = ({R1[i]!r}, {r1[i]!r}): engine says "
                f"{'inside' if engine[i] else 'outside'}, reference "
                f"{'inside' if truth[i] else 'outside'}"
            )
    return disagreements


def _assert_well_formed(problem: Problem, regions: Any) -> None:
    window = regions.window
    assert window.R1[0] < window.R1[1] and window.r1[0] < window.r1[1]
    if problem.window is not None:
        assert window.bounds == problem.window.bounds
    assert np.isfinite(regions.error_bound) and regions.error_bound > 0.0
    assert set(regions.kinds) <= set(KINDS) and "length" in regions.kinds
    assert ("joints" in regions.kinds) == any(
        leg.base_joint or leg.platform_joint for leg in problem.legs
    )
    assert ("interference" in regions.kinds) == (problem.interference is not None)
    box = shapely.box(*window.bounds).buffer(1e-9 * window.size, join_style="mitre")
    groups = [("allowable", regions.legs, regions.common, regions.leg_reasons)]
    groups += [(name, k.legs, k.common, k.why_empty) for name, k in regions.kinds.items()]
    for name, legs, common, reasons in groups:
        assert len(legs) == len(problem.legs) == len(reasons), name
        for where, geom in [*((f"leg {i + 1}", g) for i, g in enumerate(legs)), ("common", common)]:
            assert isinstance(geom, shapely.Geometry), (name, where)
            assert shapely.is_valid(geom), f"{name}, {where}: {shapely.is_valid_reason(geom)}"
            if not geom.is_empty:
                assert geom.geom_type in {"Polygon", "MultiPolygon"}, (name, where, geom.geom_type)
                assert shapely.covers(box, geom), f"{name}, {where} leaves the window"
        for i, (geom, reason) in enumerate(zip(legs, reasons, strict=True)):
            # An empty region always says why; a non-empty one says nothing.
            assert isinstance(reason, str)
            assert bool(reason.strip()) == bool(geom.is_empty), (name, i, reason)
            if geom.is_empty:
                assert f"leg {i + 1}" in reason, reason
    assert bool(regions) == (not regions.common.is_empty)
    assert bool(regions.empty_reason.strip()) == regions.common.is_empty, regions.empty_reason
    summary = regions.summary()  # JSON-ready, for any region
    assert summary["empty"] == regions.is_empty


def _assert_nested(inner: Any, plain: Any, outer: Any) -> None:
    """``inner <= plain <= outer``, per kind and leg and for the robot, up to the error bound."""
    size = plain.window.size
    tiny = 1e-9 * size * size
    slack = 2.0 * plain.error_bound + 1e-9 * size

    def pairs(r: Any) -> list[tuple[str, Any]]:
        out = [
            ("allowable common", r.common),
            *((f"allowable leg {i + 1}", g) for i, g in enumerate(r.legs)),
        ]
        for name, k in r.kinds.items():
            out += [
                (f"{name} common", k.common),
                *((f"{name} leg {i + 1}", g) for i, g in enumerate(k.legs)),
            ]
        return out

    for (where, a), (_, b), (_, c) in zip(pairs(inner), pairs(plain), pairs(outer), strict=True):
        assert shapely.difference(a, b.buffer(slack, join_style="mitre")).area <= tiny, (
            f"inner > plain: {where}"
        )
        assert shapely.difference(b, c.buffer(slack, join_style="mitre")).area <= tiny, (
            f"plain > outer: {where}"
        )


def _round_trip(problem: Problem) -> None:
    again = parse_problem(problem_to_dict(problem), source=problem.source)
    assert again == problem


# ---------------------------------------------------------------- the property


def _run(problem: Problem, tolerance: float, *, bounds: bool, n: int = GRID) -> Any:
    _round_trip(problem)
    regions = hexdesign.allowable_region(problem, tolerance=tolerance)
    _assert_well_formed(problem, regions)
    R1, r1, ref = _reference(problem, regions, n)
    kinds = list(ref.values())
    for name, kind in ref.items():
        k = regions.kinds[name]
        _assert_agrees(f"{name} kind", k.legs, k.common, [kind], "plain", R1, r1)
    found = _assert_agrees("allowable", regions.legs, regions.common, kinds, "plain", R1, r1)
    event(f"disagreements within the bound: {'some' if found else 'none'}")
    event(f"whole robot: {'empty' if not regions else 'some designs'}")
    truth = np.all([k.truth.all(axis=1) for k in kinds], axis=0)
    event(f"grid: {'both classes' if truth.any() and not truth.all() else 'one class'}")
    if bounds:
        inner = hexdesign.allowable_region(
            problem, tolerance=tolerance, bound="inner", window=regions.window
        )
        outer = hexdesign.allowable_region(
            problem, tolerance=tolerance, bound="outer", window=regions.window
        )
        for r in (inner, outer):
            _assert_well_formed(dataclasses.replace(problem, window=regions.window), r)
            assert r.error_bound == regions.error_bound
            for name, kind in ref.items():
                k = r.kinds[name]
                _assert_agrees(f"{name} kind", k.legs, k.common, [kind], r.bound, R1, r1)
            _assert_agrees("allowable", r.legs, r.common, kinds, r.bound, R1, r1)
        _assert_nested(inner, regions, outer)
    return regions


_tolerance = strategies.st.sampled_from(TOLERANCES)


# ---------------------------------------------------------------- regressions found by the long runs


def test_regression_circle_section_with_the_plane_normal_along_the_cone_axis():
    # Found by the long run: a leg with alpha = beta = 0 whose leg plane's normal
    # a x R b is, to rounding, along the axis of its platform cone (XYX (90.125, 22, -90)
    # puts R z nearly orthogonal to x). The section is a circle, but conics built its
    # generators from the rounding noise of n - (n . c) c, not orthogonal to c: every
    # vertex of the polygon was inside the cone, up to 5e-4 (three error bounds) from
    # the boundary. Fixed in conics._Sections.build (e0 orthogonalised again).
    leg = Leg(
        0.0, 0.0, 0.0, 16.0, None, JointLimit(frame="radial", cone=Cone((0.0, 0.0, -1.0), 15.0))
    )
    problem = Problem(
        (leg, *(Leg(0.0, 0.0, 0.0, 16.0),) * 3),
        (Trajectory(((0.0, 0.0, 15.0),), (90.12499999999962, 22.0, -89.99999999999959)),),
        euler="XYX",
        source="<regression>",
    )
    for tolerance in TOLERANCES:
        _run(problem, tolerance, bounds=True)


def test_regression_segment_along_a_for_a_leg_with_R_b_equal_minus_a():
    # Found by the long run (a crash: "negative dimensions are not allowed"). A leg with
    # alpha = 0, beta = 180 at zero tilt (M = [-a, -a], rank one) and a segment along a:
    # the projected P M of the distance-to-line set G is pure rounding (1e-14), yet
    # quadratic_sets called it an ellipse (its two eigenvalues' ratio was fine) of
    # semi-axis 9e16; arccos(1 - eps / s) was 0 and the sub-chord count overflowed.
    # Fixed in planar: rank two needs the absolute threshold too, and the chord angle
    # is computed without cancellation.
    legs = (*(Leg(0.0, 0.0, 7.5, 16.00000000000001),) * 6, Leg(0.0, 180.0, 7.5, 16.00000000000001))
    problem = Problem(
        legs,
        (Trajectory(((0.0, 0.0, 15.0), (1.0, 0.0, 15.00000000000001))),),
        euler="XYX",
        window=Window((93.09988913511879, 124.13318551349172), (0.0, 31.03329637837293)),
        source="<regression>",
    )
    for tolerance in TOLERANCES:
        _run(problem, tolerance, bounds=True)
    # The same leg in a window that sees its regions.
    near = dataclasses.replace(problem, legs=legs[-1:], window=Window((0.0, 40.0), (0.0, 40.0)))
    assert _run(near, 1e-5, bounds=True).legs[0].area > 0.0


def test_regression_tiny_quadratic_forms_are_rank_zero():
    # The planar side of the regression above: |L x + m|^2 <= rho^2 with L of size
    # 1e-14 is the whole plane or nothing, whatever the ratio of its eigenvalues.
    L = np.array([[[0.0, 0.0], [0.0, 1.2e-16], [1.07e-14, 1.07e-14]]] * 2)
    m = np.array([[0.0, 0.0, 15.0]] * 2)
    sets = planar.quadratic_sets(L, m, np.array([7.5**2, 16.0**2]))
    assert sets.kind.tolist() == [planar._EMPTY, planar._ALL]


def test_regression_long_ellipses_meet_the_bound_or_are_refused():
    # eps / s below rounding next to 1: the chord angle must not round to 0 (a crash),
    # and the polygon must still be within eps of the ellipse where it is built.
    sets = planar.quadratic_sets(
        np.array([[[1.0, 0.0], [0.0, 4e-6]]]), np.array([[-1.0, 0.0]]), np.array([1.0])
    )
    assert sets.kind.tolist() == [planar._ELLIPSE] and sets.semi.max() > 2e5
    for bound in ("plain", "outer"):
        # A window of 1e-3 around the vertex (2, 0): eps / s = 4e-14.
        window, eps = (1.9995, -0.0005, 2.0005, 0.0005), 1e-8
        poly = sets.polygons(window, eps, bound)[0]
        assert shapely.is_valid(poly) and poly.area > 0.0
        xy = np.random.default_rng(5).uniform(window[:2], window[2:], (4000, 2))
        truth = sets.contains(xy)[0]
        inside = shapely.contains_xy(poly, xy[:, 0], xy[:, 1])
        # Distance to the ellipse |x - c|^2 / s0^2 + ... = 1 near (2, 0): about |r - 1| s0.
        dist = np.abs(np.sqrt(planar._radius2(sets, xy)[0]) - 1.0) * sets.semi[0].min()
        assert not ((inside != truth) & (dist > 1.01 * eps)).any(), bound
        with pytest.raises(ProblemTooLargeError, match="vertices"):
            sets.polygons((1.9995, -0.0005, 2.0005, 0.0005), 1e-20, bound)


def test_kind_common_of_touching_leg_regions_is_polygonal():
    # Found by the long run (links of no thickness, a window with negative radii): each
    # leg's allowed set is two opposite quadrants, and the four legs' sets meet only on
    # the axes. The whole robot's region is empty (correctly), but the interference
    # kind's common region was a MultiLineString, so summary()["kinds"] said "not empty".
    # Fixed in KindRegion.common (polygonal parts only).
    legs = (
        Leg(270.0, 90.0, 0.0, 16.0),
        Leg(270.0, 0.0, 0.0, 16.0),
        Leg(0.0, 180.0, 0.0, 16.0),
        Leg(120.0, 30.0, 0.0, 16.0),
    )
    problem = Problem(
        legs,
        (Trajectory(((0.0, 0.0, 15.0),)),),
        interference=Interference(0.0),
        window=Window((-31.0, 31.0), (-31.0, 31.0)),
    )
    regions = hexdesign.allowable_region(problem)
    assert regions.common.is_empty
    kind = regions.kinds["interference"]
    assert kind.common.area == 0.0
    assert kind.common.is_empty and kind.common.geom_type in {"Polygon", "MultiPolygon"}
    assert regions.summary()["kinds"]["interference"]["empty"] is True


def test_regression_opposite_pyramid_faces_leave_a_line_not_a_half_plane():
    # Found by the long run: a platform pyramid with the faces +y and -y allows only the
    # directions in the plane y_r = 0, a line of designs: no area. The two half-planes
    # were intersected by GEOS, whose floating overlay got their edges, equal up to an
    # ulp, wrong (one half-plane came back whole: half the window "allowed"). Fixed in
    # joints: parallel and opposite faces are merged into exact strips first.
    limit = JointLimit(frame="platform", pyramid=((0.0, 1.0, 0.0), (0.0, -1.0, 0.0)))
    legs = (*(Leg(0.0, 0.0, 0.0, 16.0, None, limit),) * 3, Leg(90.0, 90.0, 0.0, 16.0, None, limit))
    problem = Problem(
        legs,
        (Trajectory(((0.0, 0.0, 15.0),), (3.0000000000000004, 0.0, 0.0)),),
        euler="XYX",
        source="<regression>",
    )
    for tolerance in TOLERANCES:
        regions = _run(problem, tolerance, bounds=True)
    kind = regions.kinds["joints"]
    assert all(g.is_empty for g in kind.legs)
    assert "platform pyramid face 1 and platform pyramid face 2" in kind.why_empty[3]


@pytest.mark.xfail(
    strict=False,
    reason="GEOS (3.13.1 and 3.14.1 at least) overlays edges that coincide up to an ulp "
    "wrongly, depending on the operands' order; an upstream robustness limit",
)
def test_geos_overlay_of_edges_equal_to_an_ulp():
    # The upstream cause of the regression above and of the next test: complementary
    # half-planes of a window (their shared edge ends at 0.7861166892456167 in one and
    # ...166 in the other) intersect to one of them, whole; in a sampling of 2000 such
    # pairs 1 % were wrong. Snap rounding (grid_size) gets them right. This is GEOS
    # itself, so it stays an expected failure; hexdesign.sets.overlay, which combines the
    # regions, catches the wrong answer and snap-rounds (tests/test_overlay.py).
    a = shapely.from_wkt(
        "POLYGON ((0 0, 0 19.30232372362575, 19.695112547163536 19.30232372362575, "
        "19.695112547163536 18.883081736268736, 0.7861166892456167 0, 0 0))"
    )
    b = shapely.from_wkt(
        "POLYGON ((0.7861166892456166 0, 19.695112547163536 18.883081736268736, "
        "19.695112547163536 0, 0.7861166892456166 0))"
    )
    assert a.is_valid and b.is_valid
    assert shapely.intersection(a, b, grid_size=1e-12).area < 1e-9  # snap rounding: right
    assert shapely.intersection(b, a).area < 1e-9
    assert shapely.intersection(a, b).area < 1e-9  # floating overlay: 178.5, all of b


def test_interference_forbidden_piece_lost_in_the_union():
    # Found by the long run (links of no thickness): links 1 and 2 cross on the second
    # segment (check_design and the brute force agree: clearance -0.031 at lambda 0.32),
    # and pair_regions() has that piece, but the leg's allowed set, the window minus
    # union_all([pair set]), keeps it: GEOS unions the two pieces to the first alone.
    problem = two_strips_sharing_an_edge()
    x, y = STRIPS_POINT
    assert not hexdesign.check_design(problem, x, y, kinds=["interference"])  # they cross
    assert bfi.crossing(problem, np.array([x]), np.array([y])).all()
    allowed = hexdesign.allowable_region(problem).kinds["interference"].legs[0]
    assert not allowed.contains(shapely.Point(x, y))


def test_interference_kind_common_overlay_does_not_raise(tmp_path, capsys):
    # Found by the long run (links of no thickness, legs sharing attachments, a window
    # with negative radii): allowable_region returned, but the interference kind's common
    # region raised a GEOSException, so summary() did, and `hexdesign region` exited 3.
    # GEOS raised on a GeometryCollection of polygons and lines (the intersection of two
    # legs' sets, which touch along segments) intersected with a third, empty, set.
    # Fixed in hexdesign.sets.overlay: area only at every step, snap rounding on failure.
    cone = JointLimit(frame="radial", cone=Cone((0.0, 0.0, 1.0), 15.0))
    legs = (
        Leg(1.0, 1.0, 0.0, 17.0),
        Leg(1.0, 30.0, 0.0, 17.0),
        Leg(0.0, 0.0, 0.0, 17.0),
        Leg(30.0, 0.0, 0.0, 17.0, cone),
        Leg(0.0, 0.0, 0.0, 17.0),
    )
    problem = Problem(
        legs,
        (
            Trajectory(((0.0, 0.0, 15.0),)),
            Trajectory(((0.0, 0.0, 15.0), (0.0, 0.0, 16.0)), (1.0, 0.0, 0.0)),
        ),
        euler="XYX",
        interference=Interference(0.0),
        window=Window((-33.0, 33.0), (-33.0, 33.0)),
    )
    regions = hexdesign.allowable_region(problem)
    assert regions.summary()["kinds"]["interference"]["empty"] is True
    assert regions.common.is_empty and "leg 3" in regions.empty_reason
    # The command line: exit 0, not 3 (an internal error).
    path = tmp_path / "problem.json"
    path.write_text(json.dumps(problem_to_dict(problem)))
    assert main(["region", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["kinds"]["interference"]["empty"] is True


@seed(1995_07)
@_settings(250)
@given(problem=strategies.problems(interference=False), tolerance=_tolerance)
def test_lengths_and_joints_agree_with_bruteforce(problem, tolerance):
    _run(problem, tolerance, bounds=False)


@seed(1995_08)
@_settings(80)
@given(
    problem=strategies.problems(
        interference=False, max_legs=4, windows=("default", "holds", "cuts", "negative")
    ),
    tolerance=_tolerance,
)
def test_guaranteed_bounds_and_nesting(problem, tolerance):
    _run(problem, tolerance, bounds=True)


@seed(1995_09)
@_settings(60)
@given(
    problem=strategies.problems(
        interference="zero", min_legs=2, max_legs=5, max_trajectories=2, max_points=3
    ),
    tolerance=_tolerance,
)
def test_links_of_no_thickness_agree_with_bruteforce(problem, tolerance):
    _run(problem, tolerance, bounds=False)


#: Thick links are slow (a certified quadtree): small problems, coarse tolerances.
_THICK_PROBLEMS = strategies.problems(
    interference="thick",
    min_legs=2,
    max_legs=3,
    max_trajectories=1,
    max_points=2,
    windows=("holds", "cuts"),
)
_THICK_TOLERANCES = strategies.st.sampled_from((1e-4, 1e-3))


@seed(1995_10)
@_settings(10)
@given(problem=_THICK_PROBLEMS, tolerance=_THICK_TOLERANCES)
def test_thick_links_agree_with_bruteforce(problem, tolerance):
    _run(problem, tolerance, bounds=False, n=60)


def test_snapped_attachments_are_a_fixed_point():
    # Snapping one relation after another could undo an earlier one: the second leg's
    # beta, 1.19e-7 degrees from the first's, went to the first's and then back near its
    # own alpha + 180, leaving two links skew within rounding (the engine said empty, the
    # brute force and check_design crossing). Every relation must hold exactly afterwards.
    legs = (Leg(10.0, 100.0, 0.0, 20.0), Leg(280.05, 100.0 + 1.19e-7, 0.0, 20.0))
    snapped = strategies._snap_attachments(legs)
    assert snapped[0].beta == snapped[1].beta == (snapped[1].alpha + 180.0) % 360.0
    assert not strategies._unsnapped(snapped)
    # Equal up to a turn: equal floats (cos 360 and cos 0 differ by an ulp).
    snapped = strategies._snap_attachments((Leg(0.0, 360.0, 0.0, 20.0), Leg(360.0, 0.0, 0.0, 20.0)))
    assert {leg.alpha for leg in snapped} == {leg.beta for leg in snapped} == {0.0}

    near = strategies.st.floats(-0.15, 0.15)
    angle = strategies.st.one_of(
        strategies.st.floats(-5.0, 365.0), strategies.st.sampled_from([0.0, 90.0, 180.0, 360.0])
    )

    @seed(1995_13)
    @_settings(500)
    @given(
        specs=strategies.st.lists(
            strategies.st.tuples(angle, angle, strategies.st.integers(0, 4), near, near),
            min_size=1,
            max_size=8,
        )
    )
    def draw(specs):
        # Chains of attachments within the threshold: of another leg's, or of alpha (+ 180).
        legs: list[Leg] = []
        for i, (a, b, mode, da, db) in enumerate(specs):
            if mode == 1:
                b = a + db
            elif mode == 2:
                b = a + 180.0 + db
            elif mode == 3 and legs:
                a, b = legs[-1].alpha + da, legs[-1].beta + db
            elif mode == 4 and legs:
                b = legs[i // 2].beta + db
            legs.append(Leg(a, b, 0.0, 20.0))
        snapped = strategies._snap_attachments(tuple(legs))
        assert not strategies._unsnapped(snapped)
        for old, new in zip(legs, snapped, strict=True):
            for x, y in ((old.alpha, new.alpha), (old.beta, new.beta)):
                assert strategies._gap(x, y) < 8 * 2 * strategies.SAME_ATTACHMENT
                assert x == y or 0.0 <= y < 360.0

    draw()


def test_the_strategy_draws_non_trivial_problems():
    # The comparisons above are worth something only if most grids cross boundaries.
    seen: Counter[str] = Counter()

    # 200 draws, not 60: hypothesis mixes into its draws the constants it finds in the
    # local source (hexdesign's modules and the tests), so any edit shifts them, and 60
    # correlated draws put the extrinsic share at 63 % or 80 % (the bar), as they came.
    @seed(1995_11)
    @_settings(200)
    @given(problem=strategies.problems(interference=False))
    def draw(problem):
        regions = hexdesign.allowable_region(problem, tolerance=1e-4)
        seen["problems"] += 1
        seen["legs"] += len(problem.legs)
        seen["legs with designs"] += sum(not g.is_empty for g in regions.legs)
        seen["legs not the whole window"] += sum(
            g.area < 0.999 * shapely.box(*regions.window.bounds).area for g in regions.legs
        )
        seen["robots with designs"] += bool(regions)
        seen["with joints"] += "joints" in regions.kinds
        seen["tilted"] += any(
            strategies.tilt_of(problem.euler, t.orientation) > 1.0 for t in problem.trajectories
        )
        seen["extrinsic"] += problem.euler.islower()

    draw()
    n = seen["problems"]
    assert n >= 50
    # a coverage check of the strategy, not of the engine: hypothesis versions draw
    # differently (57 % to 65 % seen), so the bar is a half
    assert seen["legs with designs"] > 0.5 * seen["legs"], seen
    assert seen["legs not the whole window"] > 0.9 * seen["legs"], seen
    assert 0.2 * n < seen["robots with designs"] < 0.9 * n, seen
    assert 0.25 * n < seen["with joints"] < 0.95 * n, seen
    assert 0.3 * n < seen["tilted"] and 0.2 * n < seen["extrinsic"] < 0.8 * n, seen


def test_every_euler_convention_and_tilt_up_to_60_degrees():
    assert len(strategies.EULER_SEQUENCES) == 24
    assert {"ZXZ", "XYZ", "ZYX", "xyz", "zxz"} <= set(strategies.EULER_SEQUENCES)
    tilts: list[float] = []

    @seed(1995_12)
    @_settings(200)
    @given(data=strategies.st.data())
    def draw(data):
        euler = data.draw(strategies.st.sampled_from(strategies.EULER_SEQUENCES))
        angles = data.draw(strategies.orientations(euler))
        tilts.append(strategies.tilt_of(euler, angles))

    draw()
    assert max(tilts) <= strategies.MAX_TILT + 1e-6
    assert max(tilts) > 0.6 * strategies.MAX_TILT


# ---------------------------------------------------------------- the long run


@pytest.mark.slow
@_settings(3000)
@given(problem=strategies.problems(interference=False), tolerance=_tolerance)
def test_long_lengths_and_joints(problem, tolerance):
    _run(problem, tolerance, bounds=False)


@pytest.mark.slow
@_settings(600)
@given(
    problem=strategies.problems(
        interference=False, max_legs=6, windows=("default", "holds", "cuts", "negative")
    ),
    tolerance=_tolerance,
)
def test_long_bounds_and_nesting(problem, tolerance):
    _run(problem, tolerance, bounds=True)


@pytest.mark.slow
@_settings(400)
@given(
    problem=strategies.problems(
        interference="zero", min_legs=2, max_legs=6, max_trajectories=2, max_points=3
    ),
    tolerance=_tolerance,
)
def test_long_links_of_no_thickness(problem, tolerance):
    _run(problem, tolerance, bounds=False)


@pytest.mark.slow
@_settings(60)
@given(problem=_THICK_PROBLEMS, tolerance=_THICK_TOLERANCES)
def test_long_thick_links(problem, tolerance):
    _run(problem, tolerance, bounds=False, n=60)
