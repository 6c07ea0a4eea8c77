"""Cross-check of the link-interference regions against the brute-force reference.

The engine's ``kinds["interference"]`` (per leg and for the whole robot) is sampled on a
grid of designs and compared with :mod:`bruteforce_interference`, which builds the 3-D
robot for every design.

* **No thickness.** The engine's polygons are exact (straight edges), so a design may
  be classified differently only next to the boundary of the forbidden set: the brute
  force must find designs of *both* classes within ``error_bound`` of it (sampled on
  rings around it). Sets of zero area (a line of designs where two links are coplanar
  for every pose) are not polygons; a grid design never lies on one.
* **Thickness d.** The engine resolves the clearance ``G`` (the smallest distance
  between two axes over the trajectories) to ``tau = clearance_tolerance(...)``:
  ``bound="plain"`` and ``"inner"`` count the designs with ``|G - d| <= tau`` as
  interfering (conservative), ``"outer"`` as allowed. The brute force samples lambda,
  so its clearance ``G_bf`` satisfies ``G <= G_bf <= G + e`` (``e`` from
  :func:`bruteforce_interference.sampling_error`). Hence, strictly: every design with
  ``G_bf < d`` is forbidden by the conservative bounds, every design with
  ``G_bf >= d + e`` is allowed by ``"outer"``; and a disagreement needs
  ``-tau <= G_bf - d <= tau + e``.

Each problem's grid must show both classes (the test cannot pass vacuously).
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np
import pytest
import shapely

import bruteforce_interference as bf
import hexdesign
from bruteforce import grid
from hexdesign.constraints import Context
from hexdesign.constraints.interference import clearance_tolerance, pair_regions, pairs
from hexdesign.geometry import stacked_geometry
from hexdesign.model.problem import Interference, Leg, Problem, Trajectory, Window

MERLET_ALPHA = (35.0, 145.0, 155.0, 265.0, 275.0, 25.0)
MERLET_BETA = (85.0, 95.0, 205.0, 215.0, 325.0, 335.0)
TRAJECTORY_2 = Trajectory(((5.0, 0.0, 20.0), (-10.0, 10.0, 20.0)), (0.0, 20.0, 0.0), "trajectory 2")


def _legs(alpha, beta, lo=20.0, hi=60.0) -> tuple[Leg, ...]:
    return tuple(Leg(a, b, lo, hi) for a, b in zip(alpha, beta, strict=True))


class Case(NamedTuple):
    problem: Problem
    n: int  # grid cells per side


ZERO: dict[str, Case] = {
    "merlet-interference": Case(hexdesign.example_problem("merlet-interference"), 200),
    # Crossed legs in the first quadrant: each leg's platform joint is on the far side.
    "crossed-tilted-polylines": Case(
        Problem(
            _legs((0.0, 70.0, 140.0, 200.0), (160.0, 250.0, 300.0, 20.0)),
            (
                Trajectory(
                    ((0.0, 0.0, 25.0), (6.0, -3.0, 28.0), (9.0, 4.0, 24.0)), (10.0, 15.0, -5.0)
                ),
                Trajectory(((-4.0, 2.0, 30.0), (3.0, 5.0, 22.0)), (-20.0, 25.0, 10.0), "b"),
            ),
            interference=Interference(0.0),
            window=Window((-5.0, 45.0), (-5.0, 45.0)),
        ),
        160,
    ),
    # A 3-6 platform: pairs sharing a base joint never count.
    "three-six": Case(
        Problem(
            _legs((0.0, 0.0, 120.0, 120.0, 240.0, 240.0), (170.0, 250.0, 290.0, 10.0, 50.0, 130.0)),
            (Trajectory(((0.0, 0.0, 30.0), (5.0, 2.0, 33.0)), (0.0, 10.0, 0.0)),),
            interference=Interference(0.0),
            window=Window((0.0, 40.0), (0.0, 40.0)),
        ),
        160,
    ),
    # A 3-3 (octahedral) platform: pairs share base or platform joints.
    "three-three": Case(
        Problem(
            _legs((0.0, 0.0, 120.0, 120.0, 240.0, 240.0), (60.0, 180.0, 180.0, 300.0, 300.0, 60.0)),
            (Trajectory(((0.0, 0.0, 30.0), (5.0, 2.0, 33.0)), (0.0, 10.0, 0.0)),),
            interference=Interference(0.0),
            window=Window((0.0, 40.0), (0.0, 40.0)),
        ),
        160,
    ),
}

THICK: dict[str, Case] = {
    "merlet-d1.5": Case(
        Problem(
            _legs(MERLET_ALPHA, MERLET_BETA, 25.0, 50.0),
            (TRAJECTORY_2,),
            interference=Interference(1.5),
            window=Window((0.0, 40.0), (0.0, 40.0)),
        ),
        70,
    ),
    # 3-6 with thick links: shared-joint pairs are measured beyond JOINT_FRACTION.
    "three-six-d2": Case(
        Problem(
            _legs((0.0, 0.0, 120.0, 120.0, 240.0, 240.0), (-40.0, 40.0, 80.0, 160.0, 200.0, 280.0)),
            (Trajectory(((0.0, 0.0, 30.0), (4.0, 3.0, 34.0)), (0.0, 10.0, 0.0)),),
            interference=Interference(2.0),
            window=Window((0.0, 40.0), (0.0, 40.0)),
        ),
        70,
    ),
}

N_LAMBDA = 97


@functools.cache
def _regions(case: str, bound: str = "plain") -> Any:
    problem = {**ZERO, **THICK}[case].problem
    return hexdesign.allowable_region(problem, bound=bound)  # type: ignore[arg-type]


@functools.cache
def _zero_reference(case: str) -> tuple[np.ndarray, ...]:
    problem, n = ZERO[case]
    R1, r1 = grid(_regions(case).window.bounds, n)
    per_pair = bf.crossing(problem, R1, r1)
    return R1, r1, bf.per_leg(problem, per_pair)


@functools.cache
def _thick_reference(case: str) -> tuple[np.ndarray, ...]:
    problem, n = THICK[case]
    R1, r1 = grid(_regions(case).window.bounds, n)
    G = bf.clearance(problem, R1, r1, N_LAMBDA)
    d = problem.interference.link_diameter
    # Per leg: the smallest clearance over the pairs it belongs to.
    per_leg = np.full((len(R1), len(problem.legs)), np.inf)
    for k, pair in enumerate(bf.leg_pairs(problem)):
        per_leg[:, pair.i] = np.minimum(per_leg[:, pair.i], G[:, k])
        per_leg[:, pair.j] = np.minimum(per_leg[:, pair.j], G[:, k])
    return R1, r1, per_leg - d


def _inside(geom: Any, R1: np.ndarray, r1: np.ndarray) -> np.ndarray:
    shapely.prepare(geom)
    return np.asarray(shapely.contains_xy(geom, R1, r1), dtype=bool)


def _both_classes_near(
    problem: Problem, x: float, y: float, legs: list[int], radius: float
) -> bool:
    """Whether the brute force finds allowed and forbidden designs within ``radius`` of (x, y)."""
    angles = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    rings = np.concatenate([[0.0], np.repeat([0.25, 0.5, 1.0], len(angles))]) * radius
    theta = np.concatenate([[0.0], np.tile(angles, 3)])
    forbidden = bf.per_leg(
        problem, bf.crossing(problem, x + rings * np.cos(theta), y + rings * np.sin(theta))
    )
    state = forbidden[:, legs].any(axis=1)
    return bool(state.any() and not state.all())


# ---------------------------------------------------------------- no thickness


@pytest.mark.parametrize("case", list(ZERO))
def test_zero_thickness_grid_shows_both_classes(case):
    _, _, forbidden = _zero_reference(case)
    assert forbidden.any(axis=1).any() and not forbidden.any(axis=1).all()
    assert forbidden.any()


@pytest.mark.parametrize("case", list(ZERO))
def test_zero_thickness_regions_agree_with_bruteforce(case):
    problem = ZERO[case].problem
    regions = _regions(case)
    kind = regions.kinds["interference"]
    assert kind.feature == "forbidden"
    R1, r1, forbidden = _zero_reference(case)
    slack = max(regions.error_bound, 1e-9 * regions.window.size)
    checks = [([k], kind.legs[k], ~forbidden[:, k]) for k in range(len(problem.legs))]
    checks.append((list(range(len(problem.legs))), kind.common, ~forbidden.any(axis=1)))
    for legs, geom, allowed in checks:
        differ = np.flatnonzero(_inside(geom, R1, r1) != allowed)
        for i in differ:
            assert _both_classes_near(problem, R1[i], r1[i], legs, slack), (
                f"{case}, legs {legs}: design ({R1[i]!r}, {r1[i]!r}) classified "
                f"{'allowed' if allowed[i] else 'forbidden'} by the brute force, the other way "
                f"by the engine, and no boundary within {slack!r}"
            )


@pytest.mark.parametrize(("case", "base", "platform"), [("three-six", 3, 0), ("three-three", 3, 3)])
def test_zero_thickness_shared_joints_add_nothing(case, base, platform):
    problem = ZERO[case].problem
    regions = _regions(case)
    found = pairs(problem)
    assert [p.shared for p in found].count("base") == base
    assert [p.shared for p in found].count("platform") == platform
    ctx = Context(problem, stacked_geometry(problem), regions.window.bounds, regions.error_bound)
    for p, geom in zip(found, pair_regions(ctx), strict=True):
        if p.shared:
            assert geom.is_empty, p


# ---------------------------------------------------------------- thickness


@pytest.mark.parametrize("case", list(THICK))
def test_thick_grid_shows_both_classes(case):
    _, _, margin = _thick_reference(case)
    worst = margin.min(axis=1)
    assert (worst < 0).any() and (worst > 0).any()


@pytest.mark.parametrize("case", list(THICK))
@pytest.mark.parametrize("bound", ["plain", "inner", "outer"])
def test_thick_regions_agree_with_bruteforce(case, bound):
    problem = THICK[case].problem
    regions = _regions(case, bound)
    kind = regions.kinds["interference"]
    R1, r1, margin = _thick_reference(case)
    tau = clearance_tolerance(regions.error_bound, regions.window.bounds)
    e = bf.sampling_error(problem, N_LAMBDA)
    tiny = 1e-9 * regions.window.size
    checks = [(f"leg {k + 1}", kind.legs[k], margin[:, k]) for k in range(len(problem.legs))]
    checks.append(("common", kind.common, margin.min(axis=1)))
    for name, geom, m in checks:
        allowed = _inside(geom, R1, r1)
        if bound in ("plain", "inner"):
            # Conservative: no design closer than d is allowed.
            bad = allowed & (m < -tiny)
            assert not bad.any(), (
                f"{case} {bound} {name}: {bad.sum()} designs allowed with clearance < d"
            )
            far = ~allowed & (m > tau + e + tiny)
        else:
            # Outer: every design with clearance >= d is allowed.
            bad = ~allowed & (m >= e + tiny)
            assert not bad.any(), f"{case} {bound} {name}: {bad.sum()} valid designs left out"
            far = allowed & (m < -tau - tiny)
        assert not far.any(), (
            f"{case} {bound} {name}: {far.sum()} designs misclassified beyond tau = {tau!r}"
        )


@pytest.mark.parametrize("case", list(THICK))
def test_thick_bounds_are_nested(case):
    inner = _regions(case, "inner").kinds["interference"]
    outer = _regions(case, "outer").kinds["interference"]
    size = _regions(case).window.size
    for a, b in zip(inner.legs, outer.legs, strict=True):
        assert shapely.difference(a, b.buffer(1e-9 * size)).area <= 1e-9 * size**2


def _near_boundary(geom: Any, n: int, spread: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` designs scattered within ``spread`` of the boundary of ``geom``: (n, 2)."""
    line = geom.boundary
    along = shapely.line_interpolate_point(line, rng.uniform(0.0, 1.0, n), normalized=True)
    xy = shapely.get_coordinates(along)
    return xy + rng.uniform(-spread, spread, (n, 2))


@pytest.mark.parametrize("case", list(THICK))
def test_thick_gap_between_the_bounds_is_within_tau(case):
    # The certified bound of the band (a gap e <= tau (2 d - tau) between the linear
    # lower and upper bounds of G^2): every design in the outer region but not in the
    # inner one has |G - d| <= tau; next to the boundary, the inner region keeps no
    # design closer than d and the outer one leaves out none at d or more. Sampled
    # where it can fail: on both bounds' boundaries, within a few tau.
    problem = THICK[case].problem
    inner, outer = _regions(case, "inner"), _regions(case, "outer")
    tau = clearance_tolerance(inner.error_bound, inner.window.bounds)
    e = bf.sampling_error(problem, N_LAMBDA)
    tiny = 1e-9 * inner.window.size
    rng = np.random.default_rng(15)
    in_gap = 0
    for k in range(len(problem.legs)):
        a, b = inner.kinds["interference"].legs[k], outer.kinds["interference"].legs[k]
        if b.is_empty:
            continue
        xy = np.concatenate(
            [_near_boundary(g, 600, 3 * tau, rng) for g in (a, b) if not g.is_empty]
        )
        x0, y0, x1, y1 = inner.window.bounds
        xy = xy[(xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1)]
        G = bf.clearance(problem, xy[:, 0], xy[:, 1], N_LAMBDA)
        mine = [p for p, pair in enumerate(bf.leg_pairs(problem)) if k in (pair.i, pair.j)]
        m = G[:, mine].min(axis=1) - problem.interference.link_diameter
        keep_in, keep_out = _inside(a, xy[:, 0], xy[:, 1]), _inside(b, xy[:, 0], xy[:, 1])
        assert not (keep_in & (m < -tiny)).any(), f"{case} leg {k + 1}: inner keeps G < d"
        assert not (~keep_out & (m >= e + tiny)).any(), f"{case} leg {k + 1}: outer drops G >= d"
        gap = keep_out & ~keep_in
        in_gap += int(gap.sum())
        assert (m[gap] >= -tau - tiny).all() and (m[gap] <= tau + e + tiny).all(), (
            f"{case} leg {k + 1}: a design between the bounds has |G - d| > tau = {tau!r}: "
            f"{m[gap].min()!r} .. {m[gap].max()!r}"
        )
    assert in_gap > 20  # the sample reaches the gap
