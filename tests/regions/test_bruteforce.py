"""Self-tests of the brute-force reference (tests/bruteforce.py).

The cross-checks trust the reference, so it is checked here against cases worked
out by hand and against dense sampling written independently of it.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import bruteforce
from bruteforce import SQRT2, grid, length_extremes, length_margin, length_valid, segment_table
from hexdesign.model.problem import Leg, Problem, Trajectory

RNG_SEED = 20240613


def _legs(pairs, rho_min=10.0, rho_max=40.0):
    return tuple(Leg(alpha=a, beta=b, rho_min=rho_min, rho_max=rho_max) for a, b in pairs)


def _random_designs(rng, n, lo=-30.0, hi=60.0):
    return rng.uniform(lo, hi, n), rng.uniform(lo, hi, n)


# ---------------------------------------------------------------- hand-computed cases


def test_alpha_equals_beta_vertical_segment_is_analytic():
    # alpha_i == beta_i, no tilt, C = (0, 0, z): A_iB_i = (r1 - R1) a_i + (0, 0, z),
    # so rho^2 = (r1 - R1)^2 + z^2 whatever the leg.
    rng = np.random.default_rng(RNG_SEED)
    R1, r1 = _random_designs(rng, 500)
    legs = _legs([(0, 0), (37, 37), (200, 200)])
    problem = Problem(
        legs=legs,
        trajectories=(
            Trajectory(path=((0, 0, 10), (0, 0, 25))),
            Trajectory(path=((0, 0, -5), (0, 0, 8))),  # crosses z = 0
        ),
    )
    shortest, longest = length_extremes(problem, R1, r1)
    assert shortest.shape == longest.shape == (500, 3, 2)
    gap2 = np.broadcast_to(((r1 - R1) ** 2)[:, None], (500, 3))
    np.testing.assert_allclose(shortest[:, :, 0], np.sqrt(gap2 + 10.0**2), rtol=1e-12)
    np.testing.assert_allclose(longest[:, :, 0], np.sqrt(gap2 + 25.0**2), rtol=1e-12)
    np.testing.assert_allclose(shortest[:, :, 1], np.sqrt(gap2), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(longest[:, :, 1], np.sqrt(gap2 + 8.0**2), rtol=1e-12)


def test_antipodal_attachment_is_analytic():
    # beta_i = alpha_i + 180 at zero tilt: R b_i = -a_i, so A_iB_i = C - (R1 + r1) a_i.
    rng = np.random.default_rng(RNG_SEED + 1)
    R1, r1 = _random_designs(rng, 300)
    alphas = [15.0, 100.0, 250.0]
    problem = Problem(
        legs=_legs([(a, a + 180.0) for a in alphas]),
        trajectories=(Trajectory(path=((3.0, -2.0, 30.0),)),),
    )
    shortest, longest = length_extremes(problem, R1, r1)
    centre = np.array([3.0, -2.0, 30.0])
    for k, alpha in enumerate(alphas):
        a = np.array([math.cos(math.radians(alpha)), math.sin(math.radians(alpha)), 0.0])
        expected = np.linalg.norm(centre[None] - (R1 + r1)[:, None] * a[None], axis=1)
        np.testing.assert_allclose(shortest[:, k, 0], expected, rtol=1e-12)
        np.testing.assert_allclose(longest[:, k, 0], expected, rtol=1e-12)


def test_horizontal_segment_is_analytic():
    # alpha = 0, beta = 90, no tilt, C = (x, 0, h) with x in [x1, x2]:
    # A B = (x - R1, r1, h), shortest at the point of [x1, x2] nearest R1.
    rng = np.random.default_rng(RNG_SEED + 2)
    R1, r1 = _random_designs(rng, 400)
    x1, x2, h = -5.0, 12.0, 20.0
    problem = Problem(
        legs=_legs([(0, 90)]), trajectories=(Trajectory(path=((x1, 0, h), (x2, 0, h))),)
    )
    shortest, longest = length_extremes(problem, R1, r1)
    rest = r1**2 + h**2
    nearest = np.clip(R1, x1, x2)
    np.testing.assert_allclose(shortest[:, 0, 0], np.sqrt((nearest - R1) ** 2 + rest), rtol=1e-12)
    far = np.maximum((x1 - R1) ** 2, (x2 - R1) ** 2)
    np.testing.assert_allclose(longest[:, 0, 0], np.sqrt(far + rest), rtol=1e-12)
    # Both branches of the clamp occur among the designs.
    assert np.any((R1 > x1) & (R1 < x2)) and np.any(R1 < x1) and np.any(R1 > x2)


@pytest.mark.parametrize(
    ("euler", "orientation"),
    [("ZXZ", (0.0, 90.0, 0.0)), ("xyz", (90.0, 0.0, 0.0)), ("XYZ", (90.0, 0.0, 0.0))],
)
def test_tilted_platform_by_hand(euler, orientation):
    # A quarter turn about x takes b = (0, 1, 0) (beta = 90) to (0, 0, 1); with
    # alpha = 0 and C = (0, 0, h): A B = (-R1, 0, h + r1).
    R1 = np.array([0.0, 10.0, 3.0, 25.0])
    r1 = np.array([0.0, 5.0, 7.0, -4.0])
    h = 20.0
    problem = Problem(
        legs=_legs([(0, 90)]),
        trajectories=(Trajectory(path=((0, 0, h),), orientation=orientation),),
        euler=euler,
    )
    shortest, longest = length_extremes(problem, R1, r1)
    expected = np.sqrt(R1**2 + (h + r1) ** 2)
    np.testing.assert_allclose(shortest[:, 0, 0], expected, rtol=1e-12)
    np.testing.assert_allclose(longest[:, 0, 0], expected, rtol=1e-12)


def test_yaw_turns_the_platform_attachment():
    # ZXZ (90, 0, 0) is a quarter turn about z: b = (1, 0, 0) (beta = 0) goes to (0, 1, 0).
    # With alpha = 0 and C = (0, 0, h): A B = (-R1, r1, h).
    R1 = np.array([4.0, 12.0])
    r1 = np.array([9.0, 1.0])
    h = 15.0
    problem = Problem(
        legs=_legs([(0, 0)]),
        trajectories=(Trajectory(path=((0, 0, h),), orientation=(90.0, 0.0, 0.0)),),
    )
    shortest, _ = length_extremes(problem, R1, r1)
    np.testing.assert_allclose(shortest[:, 0, 0], np.sqrt(R1**2 + r1**2 + h**2), rtol=1e-12)


def test_zero_length_segment_and_single_pose():
    rng = np.random.default_rng(RNG_SEED + 3)
    R1, r1 = _random_designs(rng, 50)
    problem = Problem(
        legs=_legs([(10, 70), (190, 250)]),
        trajectories=(
            Trajectory(path=((1, 2, 30), (1, 2, 30), (4, -1, 33)), orientation=(5, 20, -10)),
            Trajectory(path=((-2, 0, 28),), orientation=(0, 0, 0)),
        ),
    )
    table = segment_table(problem)
    assert table.start.shape == (3, 3)
    np.testing.assert_array_equal(table.trajectory, [0, 0, 1])
    shortest, longest = length_extremes(problem, R1, r1)
    assert shortest.shape == (50, 2, 3)
    # A zero-length segment and a single pose are one pose: shortest == longest.
    np.testing.assert_array_equal(shortest[:, :, 0], longest[:, :, 0])
    np.testing.assert_array_equal(shortest[:, :, 2], longest[:, :, 2])
    # ... and equal to the leg length there, computed by hand.
    rot = Rotation.from_euler("ZXZ", (5, 20, -10), degrees=True).as_matrix()
    for k, (alpha, beta) in enumerate([(10, 70), (190, 250)]):
        a = np.array([math.cos(math.radians(alpha)), math.sin(math.radians(alpha)), 0.0])
        b = np.array([math.cos(math.radians(beta)), math.sin(math.radians(beta)), 0.0])
        legs = np.array([1, 2, 30])[None] + r1[:, None] * (rot @ b)[None] - R1[:, None] * a[None]
        np.testing.assert_allclose(shortest[:, k, 0], np.linalg.norm(legs, axis=1), rtol=1e-12)
        at_pose = np.array([-2, 0, 28])[None] + r1[:, None] * b[None] - R1[:, None] * a[None]
        np.testing.assert_allclose(shortest[:, k, 2], np.linalg.norm(at_pose, axis=1), rtol=1e-12)


# ---------------------------------------------------------------- dense sampling


def _random_problem(rng, n_legs, n_trajectories, euler):
    legs = tuple(
        Leg(
            alpha=float(rng.uniform(0, 360)),
            beta=float(rng.uniform(0, 360)),
            rho_min=float(rng.uniform(0, 30)),
            rho_max=float(rng.uniform(35, 60)),
        )
        for _ in range(n_legs)
    )
    trajectories = []
    for _ in range(n_trajectories):
        n_points = int(rng.integers(1, 5))
        path = np.cumsum(rng.uniform(-15, 15, (n_points, 3)), axis=0) + np.array([0.0, 0.0, 30.0])
        orientation = rng.uniform(-40, 40, 3)
        trajectories.append(
            Trajectory(
                path=tuple(tuple(float(c) for c in p) for p in path),
                orientation=tuple(float(c) for c in orientation),
            )
        )
    return Problem(legs=legs, trajectories=tuple(trajectories), euler=euler)


def _sampled_extremes(problem, R1, r1, n_lambda):
    """Shortest and longest leg lengths by sampling lambda, written with explicit loops."""
    lam = np.linspace(0.0, 1.0, n_lambda)
    shortest, longest, lengths = [], [], []
    for trajectory in problem.trajectories:
        rot = Rotation.from_euler(problem.euler, trajectory.orientation, degrees=True)
        points = [np.array(p, dtype=float) for p in trajectory.path]
        pairs = list(itertools.pairwise(points)) if len(points) > 1 else [(points[0], points[0])]
        for m1, m2 in pairs:
            centres = m1[None] + lam[:, None] * (m2 - m1)[None]  # (n_lambda, 3)
            seg_short, seg_long = [], []
            for leg in problem.legs:
                alpha, beta = math.radians(leg.alpha), math.radians(leg.beta)
                a = np.array([math.cos(alpha), math.sin(alpha), 0.0])
                b = rot.apply(np.array([math.cos(beta), math.sin(beta), 0.0]))
                # (n_designs, n_lambda, 3)
                vec = centres[None] + r1[:, None, None] * b - R1[:, None, None] * a
                rho = np.sqrt(np.sum(vec * vec, axis=-1))
                seg_short.append(rho.min(axis=1))
                seg_long.append(rho.max(axis=1))
            shortest.append(np.stack(seg_short, axis=1))
            longest.append(np.stack(seg_long, axis=1))
            lengths.append(float(np.linalg.norm(m2 - m1)))
    return np.stack(shortest, axis=2), np.stack(longest, axis=2), np.array(lengths)


@pytest.mark.parametrize(
    ("seed", "euler"), [(0, "ZXZ"), (1, "xyz"), (2, "ZYX"), (3, "zyz"), (4, "XYZ")]
)
def test_closed_form_matches_dense_sampling(seed, euler):
    rng = np.random.default_rng(RNG_SEED + 100 + seed)
    problem = _random_problem(rng, n_legs=int(rng.integers(1, 7)), n_trajectories=2, euler=euler)
    R1, r1 = _random_designs(rng, 40)
    n_lambda = 10001
    shortest, longest = length_extremes(problem, R1, r1)
    s_short, s_long, seg_length = _sampled_extremes(problem, R1, r1, n_lambda)
    assert shortest.shape == s_short.shape
    # rho is |d|-Lipschitz in lambda, so sampling at step h misses the minimum by at
    # most |d| h / 2; the ends are sampled, so the maximum is found exactly.
    sampling = seg_length[None, None, :] * (0.5 / (n_lambda - 1))
    assert np.all(shortest <= s_short + 1e-9)
    assert np.all(s_short - shortest <= sampling + 1e-9)
    np.testing.assert_allclose(longest, s_long, rtol=1e-12, atol=1e-9)
    # The closed form is a real minimum: somewhere strictly inside a segment.
    interior = (shortest < s_short - 1e-12).sum()
    assert interior > 0


def test_validity_follows_the_definition():
    rng = np.random.default_rng(RNG_SEED + 4)
    problem = _random_problem(rng, n_legs=4, n_trajectories=2, euler="ZXZ")
    R1, r1 = _random_designs(rng, 2000, lo=0.0, hi=60.0)
    s_short, s_long, _ = _sampled_extremes(problem, R1, r1, 2001)
    per_leg, common = length_valid(problem, R1, r1)
    rho_min = np.array([leg.rho_min for leg in problem.legs])[None, :, None]
    rho_max = np.array([leg.rho_max for leg in problem.legs])[None, :, None]
    margin = length_margin(problem, R1, r1)
    sampled = np.all((s_short >= rho_min) & (s_long <= rho_max), axis=2)
    # Sampling may only differ from the exact answer next to a limit.
    differ = sampled != per_leg
    assert np.all(margin[differ] < 0.1)
    assert np.array_equal(common, np.all(per_leg, axis=1))
    # Not vacuous: both classes occur for some leg and common.
    assert per_leg.any() and not per_leg.all()


def test_vertical_segment_validity_and_margin_by_hand():
    R1 = np.array([10.0, 10.0, 10.0, 0.0, 30.0])
    r1 = np.array([10.0, 40.0, 25.0, 5.0, 2.0])
    z1, z2 = 12.0, 20.0
    problem = Problem(
        legs=_legs([(45, 45)], rho_min=15.0, rho_max=30.0),
        trajectories=(Trajectory(path=((0, 0, z1), (0, 0, z2))),),
    )
    per_leg, common = length_valid(problem, R1, r1)
    gap2 = (r1 - R1) ** 2
    low, high = np.sqrt(gap2 + z1**2), np.sqrt(gap2 + z2**2)
    expected = (low >= 15.0) & (high <= 30.0)
    np.testing.assert_array_equal(per_leg[:, 0], expected)
    np.testing.assert_array_equal(common, expected)
    assert expected.any() and not expected.all()
    margin = length_margin(problem, R1, r1)
    np.testing.assert_allclose(
        margin[:, 0], np.minimum(np.abs(high - 30.0), np.abs(low - 15.0)), rtol=1e-12
    )


# ---------------------------------------------------------------- the margin argument


def test_margin_is_sqrt2_lipschitz():
    rng = np.random.default_rng(RNG_SEED + 5)
    problem = _random_problem(rng, n_legs=6, n_trajectories=3, euler="xyz")
    R1, r1 = _random_designs(rng, 3000)
    step = rng.normal(size=(2, 3000)) * rng.choice([1e-3, 1e-1, 3.0], 3000)
    R1b, r1b = R1 + step[0], r1 + step[1]
    distance = np.hypot(step[0], step[1])[:, None]
    for before, after in [
        (length_margin(problem, R1, r1), length_margin(problem, R1b, r1b)),
        *zip(length_extremes(problem, R1, r1), length_extremes(problem, R1b, r1b), strict=True),
    ]:
        change = np.abs(after - before).reshape(3000, -1)
        assert np.all(change <= SQRT2 * distance + 1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_classification_changes_only_where_the_margin_is_small(seed):
    # The lemma the cross-checks rest on: two designs a distance h apart that the
    # reference classifies differently both have a margin of at most sqrt(2) h.
    rng = np.random.default_rng(RNG_SEED + 200 + seed)
    problem = _random_problem(rng, n_legs=3, n_trajectories=2, euler="ZXZ")
    n = 150
    bounds = (0.0, 0.0, 60.0, 60.0)
    R1, r1 = grid(bounds, n)
    per_leg, _ = length_valid(problem, R1, r1)
    margin = length_margin(problem, R1, r1).reshape(n, n, -1)
    cls = per_leg.reshape(n, n, -1)
    h = 60.0 / n
    flips = 0
    for axis in (0, 1):
        first = [slice(None)] * 3
        second = [slice(None)] * 3
        first[axis], second[axis] = slice(0, -1), slice(1, None)
        changed = cls[tuple(first)] != cls[tuple(second)]
        flips += int(changed.sum())
        assert np.all(margin[tuple(first)][changed] <= SQRT2 * h + 1e-9)
        assert np.all(margin[tuple(second)][changed] <= SQRT2 * h + 1e-9)
    # Designs far from every boundary exist, so the bound is not trivially true.
    assert np.any(margin > 10 * SQRT2 * h)
    assert cls.any() and not cls.all() and flips > 0


def test_margin_without_segments_is_infinite():
    from hexdesign.model.validation import trusted

    with trusted():  # no trajectory: not a valid problem, built unchecked for the edge case
        problem = Problem(legs=_legs([(0, 0)]), trajectories=())
    margin = length_margin(problem, [1.0, 2.0], [3.0, 4.0])
    assert margin.shape == (2, 1) and np.all(np.isinf(margin))
    per_leg, common = length_valid(problem, [1.0, 2.0], [3.0, 4.0])
    assert per_leg.all() and common.all()


def test_chunking_does_not_change_results(monkeypatch):
    rng = np.random.default_rng(RNG_SEED + 6)
    problem = _random_problem(rng, n_legs=5, n_trajectories=3, euler="ZYX")
    R1, r1 = _random_designs(rng, 1001)
    whole = length_extremes(problem, R1, r1)
    monkeypatch.setattr(bruteforce, "_ELEMENTS_PER_CHUNK", 37)
    pieces = length_extremes(problem, R1, r1)
    for w, p in zip(whole, pieces, strict=True):
        np.testing.assert_array_equal(w, p)


# ---------------------------------------------------------------- grid


def test_grid_uses_cell_centres():
    R1, r1 = grid((-10.0, 5.0, 30.0, 25.0), 4)
    assert R1.shape == r1.shape == (16,)
    np.testing.assert_allclose(np.unique(R1), [-5.0, 5.0, 15.0, 25.0])
    np.testing.assert_allclose(np.unique(r1), [7.5, 12.5, 17.5, 22.5])
    # reshape(n, n)[i, j] is (R1_i, r1_j)
    np.testing.assert_allclose(R1.reshape(4, 4)[2, 1], 15.0)
    np.testing.assert_allclose(r1.reshape(4, 4)[2, 1], 12.5)
    big, small = grid((0.0, 0.0, 1.0, 3.0), 301)
    assert np.all((big > 0) & (big < 1) & (small > 0) & (small < 3))
