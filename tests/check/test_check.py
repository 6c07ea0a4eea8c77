"""Tests of hexdesign.check: exact verification of designs against the 3-D geometry."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hexdesign.check import CheckItem, Verdict, check_design, check_designs, verdicts_to_table
from hexdesign.model.problem import Leg, Problem, Trajectory
from hexdesign.model.validation import trusted

ANGLES = (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)


def symmetric_problem(
    path: tuple[tuple[float, float, float], ...],
    *,
    rho_min: float = 30.0,
    rho_max: float = 70.0,
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> Problem:
    """Six legs with alpha_i = beta_i: at zero tilt the leg vector is C + (r1 - R1) a_i."""
    legs = tuple(Leg(alpha=a, beta=a, rho_min=rho_min, rho_max=rho_max) for a in ANGLES)
    return Problem(legs=legs, trajectories=(Trajectory(path, orientation, name="T0"),))


def find(
    verdict: Verdict, leg: int, constraint: str, trajectory: int = 0, segment: int = 0
) -> CheckItem:
    (item,) = [
        it
        for it in verdict.items
        if it.legs == (leg,)
        and it.constraint == constraint
        and it.trajectory == trajectory
        and it.segment == segment
    ]
    return item


def segment_ends(problem: Problem, trajectory: int, segment: int) -> tuple[np.ndarray, np.ndarray]:
    path = np.asarray(problem.trajectories[trajectory].path, dtype=float).reshape(-1, 3)
    if len(path) == 1:
        return path[0], path[0]
    return path[segment], path[segment + 1]


def dense_lengths(
    problem: Problem, R1: float, r1: float, trajectory: int, segment: int, lams: np.ndarray
) -> np.ndarray:
    """Leg lengths at the given lambdas, shape (len(lams), n_legs), from A_i and B_i directly."""
    traj = problem.trajectories[trajectory]
    m1, m2 = segment_ends(problem, trajectory, segment)
    rot = Rotation.from_euler(problem.euler, traj.orientation, degrees=True)
    alpha = np.radians([leg.alpha for leg in problem.legs])
    beta = np.radians([leg.beta for leg in problem.legs])
    A = R1 * np.stack([np.cos(alpha), np.sin(alpha), np.zeros_like(alpha)], axis=-1)
    b_local = r1 * np.stack([np.cos(beta), np.sin(beta), np.zeros_like(beta)], axis=-1)
    C = m1 + np.asarray(lams, dtype=float)[:, None] * (m2 - m1)
    B = C[:, None, :] + rot.apply(b_local)[None, :, :]
    return np.linalg.norm(B - A[None, :, :], axis=-1)


# --------------------------------------------------------------------------- analytic cases


def test_symmetric_vertical_lengths_are_analytic() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)))
    verdict = check_design(problem, 15.0, 10.0)
    assert verdict.valid and bool(verdict)
    assert verdict.kinds == ("length",)
    assert len(verdict.items) == 6 * 2
    for leg in range(1, 7):
        lo = find(verdict, leg, "rho_min")
        hi = find(verdict, leg, "rho_max")
        assert lo.value == pytest.approx(math.hypot(5, 40), rel=1e-14)
        assert lo.where.lam == 0.0
        assert lo.where.point == pytest.approx((0, 0, 40))
        assert hi.value == pytest.approx(math.hypot(5, 60), rel=1e-14)
        assert hi.where.lam == 1.0
        assert hi.where.point == pytest.approx((0, 0, 60))
        assert lo.margin == pytest.approx(math.hypot(5, 40) - 30)
        assert hi.margin == pytest.approx(70 - math.hypot(5, 60))
        assert lo.failing == hi.failing == ()
        assert lo.trajectory_name == "T0" and lo.kind == "length" and lo.quantity == "length"
        assert (lo.bound, hi.bound) == ("lower", "upper")
    assert verdict.margin == pytest.approx(min(math.hypot(5, 40) - 30, 70 - math.hypot(5, 60)))
    assert verdict.reasons() == []


def test_rho_max_fails_on_the_end_of_a_segment() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)), rho_max=60.0)
    verdict = check_design(problem, 15.0, 10.0)
    assert not verdict
    start = (math.sqrt(60**2 - 5**2) - 40) / 20
    assert len(verdict.failures) == 6
    for item in verdict.failures:
        assert item.constraint == "rho_max"
        assert item.margin == pytest.approx(60 - math.hypot(5, 60))
        ((lo, hi),) = item.failing
        assert lo == pytest.approx(start, abs=1e-13)
        assert hi == 1.0
    assert verdict.reasons()[0] == (
        f"leg 1, trajectory 'T0' segment 1: length {math.hypot(5, 60):.6g} > rho_max 60"
        f" for lambda in [{start:.6g}, 1]"
    )


def test_rho_min_fails_on_the_start_of_a_segment() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)), rho_min=45.0)
    verdict = check_design(problem, 10.0, 15.0)
    item = find(verdict, 4, "rho_min")
    assert not item.ok
    ((lo, hi),) = item.failing
    assert lo == 0.0
    assert hi == pytest.approx((math.sqrt(45**2 - 5**2) - 40) / 20, abs=1e-13)
    assert find(verdict, 4, "rho_max").ok


def test_rho_max_fails_at_both_ends() -> None:
    # Horizontal path at height 40, x in [-40, 40]; leg 1 (alpha = 0) has
    # rho^2 = (x - 5)^2 + 40^2 for R1 - r1 = 5, so rho > 50 iff |x - 5| > 30.
    problem = symmetric_problem(((-40, 0, 40), (40, 0, 40)), rho_max=50.0)
    verdict = check_design(problem, 15.0, 10.0)
    item = find(verdict, 1, "rho_max")
    (a, b), (c, d) = item.failing
    assert (a, b, c, d) == pytest.approx((0.0, 15 / 80, 75 / 80, 1.0), abs=1e-13)
    assert item.value == pytest.approx(45 * math.sqrt(1 + (40 / 45) ** 2))
    assert item.where.lam == 0.0
    assert "for lambda in [0, 0.1875] and [0.9375, 1]" in item.reason()


def test_min_length_in_the_interior_and_rho_min_fails_inside() -> None:
    problem = symmetric_problem(((-40, 0, 40), (40, 0, 40)), rho_min=40.2)
    verdict = check_design(problem, 15.0, 10.0)
    for leg, alpha in enumerate(np.radians(ANGLES), start=1):
        # rho^2 = (x - 5 cos alpha)^2 + 25 sin^2 alpha + 1600
        x_star = 5 * math.cos(alpha)
        item = find(verdict, leg, "rho_min")
        assert item.where.lam == pytest.approx((x_star + 40) / 80, abs=1e-14)
        assert item.where.point == pytest.approx((x_star, 0, 40), abs=1e-12)
        rest = 25 * math.sin(alpha) ** 2 + 1600
        assert item.value == pytest.approx(math.sqrt(rest), rel=1e-14)
        half = 40.2**2 - rest
        if half > 0:
            ((lo, hi),) = item.failing
            w = math.sqrt(half)
            assert lo == pytest.approx((x_star - w + 40) / 80, abs=1e-13)
            assert hi == pytest.approx((x_star + w + 40) / 80, abs=1e-13)
        else:
            assert item.ok and item.failing == ()
    assert [f.legs for f in verdict.failures] == [(1,), (4,)]


def test_single_pose() -> None:
    problem = symmetric_problem(((3.0, -2.0, 50.0),), rho_max=50.0)
    verdict = check_design(problem, 12.0, 9.0)
    expected = dense_lengths(problem, 12.0, 9.0, 0, 0, np.array([0.0]))[0]
    assert len(verdict.items) == 12
    for leg in range(1, 7):
        lo, hi = find(verdict, leg, "rho_min"), find(verdict, leg, "rho_max")
        assert lo.value == hi.value == pytest.approx(expected[leg - 1], rel=1e-14)
        assert lo.where == hi.where
        assert lo.where.lam == 0.0 and lo.where.point == (3.0, -2.0, 50.0)
        assert hi.failing == (((0.0, 1.0),) if expected[leg - 1] > 50 else ())
    assert not verdict


def test_zero_length_segment_in_a_path() -> None:
    problem = symmetric_problem(((0, 0, 50), (0, 0, 50), (0, 0, 60)), rho_min=51.0)
    verdict = check_design(problem, 10.0, 10.0)
    assert len(verdict.items) == 2 * 6 * 2
    still = find(verdict, 2, "rho_min", segment=0)
    assert still.value == pytest.approx(50.0) and still.where.lam == 0.0
    assert still.failing == ((0.0, 1.0),)
    moving = find(verdict, 2, "rho_min", segment=1)
    ((lo, hi),) = moving.failing
    assert (lo, hi) == pytest.approx((0.0, 0.1), abs=1e-13)
    assert find(verdict, 2, "rho_max", segment=0).value == pytest.approx(50.0)


def test_exactly_on_the_boundary_is_valid() -> None:
    # R1 = r1 and alpha = beta: rho = z exactly.
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)), rho_min=40.0, rho_max=60.0)
    verdict = check_design(problem, 10.0, 10.0)
    assert verdict.valid
    assert verdict.margin == 0.0
    assert all(item.failing == () for item in verdict.items)


# --------------------------------------------------------------------------- general geometry


def tilted_problem(euler: str) -> Problem:
    legs = tuple(
        Leg(alpha=a, beta=b, rho_min=38.0, rho_max=60.0)
        for a, b in [(-10, 50), (10, 70), (110, 170), (130, 190), (230, 290), (250, 310)]
    )
    trajectories = (
        Trajectory(((5, -3, 40), (-8, 6, 55), (2, 2, 45)), (20.0, 15.0, -30.0), name="tilt"),
        Trajectory(((0, 0, 45),), (-5.0, 25.0, 10.0)),
    )
    return Problem(legs=legs, trajectories=trajectories, euler=euler)


@pytest.mark.parametrize("euler", ["ZXZ", "xyz"])
@pytest.mark.parametrize(("R1", "r1"), [(5.0, 5.0), (15.0, 10.0), (25.0, 5.0), (8.0, 20.0)])
def test_tilted_orientation_against_dense_evaluation(euler: str, R1: float, r1: float) -> None:
    problem = tilted_problem(euler)
    verdict = check_design(problem, R1, r1)
    lams = np.linspace(0.0, 1.0, 10001)
    spacing = lams[1] - lams[0]
    for item in verdict.items:
        t, k, leg = item.trajectory, item.segment, item.legs[0] - 1
        m1, m2 = segment_ends(problem, t, k)
        rho = dense_lengths(problem, R1, r1, t, k, lams)[:, leg]
        # rho is |d|-Lipschitz in lambda, and a sample lies within spacing / 2 of any lambda.
        tol = np.linalg.norm(m2 - m1) * spacing / 2 + 1e-9
        at = dense_lengths(problem, R1, r1, t, k, np.array([item.where.lam]))[0, leg]
        assert at == pytest.approx(item.value, rel=1e-12)
        assert item.where.point == pytest.approx(m1 + item.where.lam * (m2 - m1))
        if item.constraint == "rho_max":
            assert item.value == pytest.approx(rho.max(), rel=1e-12)
            fails = rho > item.limit
        else:
            assert -1e-9 <= rho.min() - item.value <= tol
            fails = rho < item.limit
        inside = np.zeros_like(fails)
        for lo, hi in item.failing:
            inside |= (lams >= lo - spacing) & (lams <= hi + spacing)
        assert not np.any(fails & ~inside)
    assert {item.trajectory_name for item in verdict.items} == {"tilt", ""}
    assert {(item.trajectory, item.segment) for item in verdict.items} == {(0, 0), (0, 1), (1, 0)}


def test_check_designs_equals_check_design_per_row() -> None:
    problem = tilted_problem("ZXZ")
    rng = np.random.default_rng(12345)
    designs = rng.uniform([0.0, 0.0], [40.0, 40.0], size=(25, 2)) * 0.5
    verdicts = check_designs(problem, designs)
    assert len(verdicts) == len(designs)
    assert any(verdicts) and not all(verdicts)
    for (R1, r1), verdict in zip(designs, verdicts, strict=True):
        assert verdict == check_design(problem, float(R1), float(r1))
        assert (verdict.R1, verdict.r1) == (R1, r1)


def test_check_designs_chunks_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    import hexdesign.check.verify as check

    problem = tilted_problem("ZXZ")
    designs = np.random.default_rng(7).uniform(0, 40, size=(9, 2))
    whole = check_designs(problem, designs)
    monkeypatch.setattr(check, "CHUNK_ELEMENTS", 1)
    assert check_designs(problem, designs) == whole


# --------------------------------------------------------------------------- the Verdict object


def test_bool_semantics_and_reasons() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)), rho_max=60.0)
    bad = check_design(problem, 15.0, 10.0)
    good = check_design(problem, 10.0, 10.0)
    assert bool(good) is True and good.valid and good.failures == () and good.reasons() == []
    assert bool(bad) is False and not bad.valid
    assert bad.margin < 0 and bad.margin == min(item.margin for item in bad.items)
    assert bad.worst is not None and bad.worst.margin == bad.margin
    assert len(bad.reasons()) == len(bad.failures) == 6
    assert all("> rho_max 60 for lambda in [" in line for line in bad.reasons())
    assert [bool(v) for v in check_designs(problem, [(15, 10), (10, 10)])] == [False, True]


def test_no_kinds_no_items() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)), rho_max=60.0)
    verdict = check_design(problem, 15.0, 10.0, kinds=())
    assert verdict.items == () and verdict.kinds == ()
    assert verdict and verdict.margin == math.inf and verdict.worst is None
    assert verdict.to_dict()["margin"] is None
    assert check_design(problem, 15.0, 10.0, kinds="length") == check_design(problem, 15.0, 10.0)


def test_to_dict_is_json_ready() -> None:
    problem = tilted_problem("ZXZ")
    verdict = check_design(problem, 25.0, 5.0)
    data = verdict.to_dict()
    text = json.dumps(data, allow_nan=False)
    back = json.loads(text)
    assert {"R1", "r1", "valid", "margin", "items"} <= set(back)
    assert back["valid"] is verdict.valid and back["margin"] == verdict.margin
    assert len(back["items"]) == len(verdict.items)
    first = back["items"][0]
    assert set(first) >= {"kind", "constraint", "legs", "trajectory", "segment", "value"}
    assert set(first["where"]) == {"lambda", "point"}
    assert back["reasons"] == verdict.reasons()


def test_verdicts_to_table() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)), rho_max=60.0)
    rows = verdicts_to_table(check_designs(problem, [(15, 10), (10, 10)]))
    assert [row["valid"] for row in rows] == [False, True]
    assert rows[0]["R1"] == 15.0 and rows[0]["r1"] == 10.0
    assert rows[0]["margin"] == pytest.approx(60 - math.hypot(5, 60))
    assert rows[0]["failures"] == 6
    assert (rows[0]["worst_kind"], rows[0]["worst_constraint"]) == ("length", "rho_max")
    assert rows[0]["worst"] == "leg 1, trajectory 'T0' segment 1"
    assert rows[1]["margin"] == 0.0
    json.dumps(rows, allow_nan=False)
    assert verdicts_to_table([]) == []


# --------------------------------------------------------------------------- errors and edges


def test_empty_designs() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)))
    assert check_designs(problem, []) == []
    assert check_designs(problem, np.zeros((0, 2))) == []


@pytest.mark.parametrize(
    ("designs", "match"),
    [
        ([1.0, 2.0, 3.0], r"designs: expected an array of shape \(n, 2\), got shape \(3,\)"),
        ([[1.0, 2.0, 3.0]], r"shape \(1, 3\)"),
        ([[1.0, math.nan]], "expected finite"),
        ([[math.inf, 1.0]], "expected finite"),
    ],
)
def test_bad_designs(designs: object, match: str) -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)))
    with pytest.raises(ValueError, match=match):
        check_designs(problem, designs)  # type: ignore[arg-type]


def test_unknown_kind() -> None:
    problem = symmetric_problem(((0, 0, 40), (0, 0, 60)))
    with pytest.raises(
        ValueError, match=r"kinds: expected names among \('length'.*\), got 'lenght'"
    ):
        check_design(problem, 10.0, 10.0, kinds=["lenght"])


# --------------------------------------------------------------------------- property

coordinate = st.floats(-30.0, 30.0, allow_nan=False)
height = st.floats(10.0, 70.0, allow_nan=False)
angle = st.floats(0.0, 360.0, allow_nan=False)
tilt = st.floats(-60.0, 60.0, allow_nan=False)


@st.composite
def random_case(draw: st.DrawFn) -> tuple[Problem, float, float]:
    n_legs = draw(st.integers(1, 6))
    legs = []
    for _ in range(n_legs):
        rho_min = draw(st.floats(5.0, 60.0))
        # A stroke of 0 (rho_max = rho_min) is not a valid problem (a file refuses it,
        # and so does Leg): built unchecked, as the check should still judge it.
        with trusted():
            leg = Leg(
                alpha=draw(angle),
                beta=draw(angle),
                rho_min=rho_min,
                rho_max=rho_min + draw(st.floats(0.0, 40.0)),
            )
        legs.append(leg)
    m1 = (draw(coordinate), draw(coordinate), draw(height))
    if draw(st.booleans()):
        m2 = (draw(coordinate), draw(coordinate), draw(height))
    else:
        m2 = m1
    orientation = (draw(tilt), draw(tilt), draw(tilt))
    problem = Problem(legs=tuple(legs), trajectories=(Trajectory((m1, m2), orientation),))
    R1 = draw(st.floats(0.0, 40.0))
    r1 = draw(st.floats(0.0, 40.0))
    return problem, R1, r1


def complement(intervals: tuple[tuple[float, float], ...]) -> list[tuple[float, float]]:
    gaps, start = [], 0.0
    for lo, hi in intervals:
        if lo > start:
            gaps.append((start, lo))
        start = max(start, hi)
    if start < 1.0:
        gaps.append((start, 1.0))
    return gaps


def slack(problem: Problem, R1: float, r1: float, item: CheckItem, lams: object) -> np.ndarray:
    """How far the item's constraint is from failing at each lambda (< 0: fails)."""
    rho = dense_lengths(problem, R1, r1, item.trajectory, item.segment, np.asarray(lams))
    at = rho[:, item.legs[0] - 1]
    return item.limit - at if item.bound == "upper" else at - item.limit


@settings(max_examples=150, deadline=None)
@given(random_case())
def test_property_matches_dense_evaluation(case: tuple[Problem, float, float]) -> None:
    problem, R1, r1 = case
    verdict = check_design(problem, R1, r1)
    lams = np.linspace(0.0, 1.0, 2001)
    spacing = lams[1] - lams[0]
    m1, m2 = segment_ends(problem, 0, 0)
    rho = dense_lengths(problem, R1, r1, 0, 0, lams)
    lip = float(np.linalg.norm(m2 - m1))
    for item in verdict.items:
        leg = item.legs[0] - 1
        tol = 1e-9 * (1.0 + item.limit)
        if item.constraint == "rho_max":
            assert item.value == pytest.approx(rho[:, leg].max(), rel=1e-12, abs=1e-12)
        else:
            assert -1e-9 <= rho[:, leg].min() - item.value <= lip * spacing / 2 + 1e-9
        assert item.ok == (item.margin >= 0) and (item.failing == ()) == item.ok
        assert item.failing == tuple(sorted(item.failing))
        if not item.failing:
            assert (slack(problem, R1, r1, item, lams) >= -tol).all()
            continue
        assert all(0.0 <= lo <= hi <= 1.0 for lo, hi in item.failing)
        mids = [(lo + hi) / 2 for lo, hi in item.failing]
        assert (slack(problem, R1, r1, item, mids) <= tol).all()
        gaps = complement(item.failing)
        if gaps:
            assert (slack(problem, R1, r1, item, [(lo + hi) / 2 for lo, hi in gaps]) >= -tol).all()
        inside = np.zeros(len(lams), dtype=bool)
        outside = np.ones(len(lams), dtype=bool)
        for lo, hi in item.failing:
            inside |= (lams > lo) & (lams < hi)
            outside &= (lams < lo) | (lams > hi)
        assert (slack(problem, R1, r1, item, lams[inside]) <= tol).all()
        assert (slack(problem, R1, r1, item, lams[outside]) >= -tol).all()
