"""The design hexdesign recommends is one an engineer would build (issue 14).

Every requirement is checked here independently of hexdesign's own code: the leg
lengths by the brute force of ``tests/bruteforce.py`` (3-D geometry built
directly), the condition number and det J from attachment points and leg
vectors computed here with scipy's rotations.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from tests.bruteforce import length_valid

import hexdesign
from hexdesign.cli import main
from hexdesign.design.choice import FLOOR_FRACTION, MAX_CONDITION, Requirements, best_design
from hexdesign.design.optimize import optimize_design
from hexdesign.design.singularity import singularity_free_region

DATA = Path(__file__).parents[1] / "data"
EXAMPLES = Path(__file__).parents[2] / "src" / "hexdesign" / "examples"


def _poses(problem, samples):
    """Every sampled pose: (centre (P, 3), rotation (P, 3, 3), segment id (P,))."""
    centres, rotations, ids = [], [], []
    k = 0
    for traj in problem.trajectories:
        rot = Rotation.from_euler(problem.euler, traj.orientation, degrees=True).as_matrix()
        path = np.asarray(traj.path, float)
        pairs = list(itertools.pairwise(path)) or [(path[0], path[0])]
        for m1, m2 in pairs:
            lam = np.linspace(0.0, 1.0, samples)
            centres.append(m1 + lam[:, None] * (m2 - m1))
            rotations.append(np.broadcast_to(rot, (samples, 3, 3)))
            ids.append(np.full(samples, k))
            k += 1
    return np.concatenate(centres), np.concatenate(rotations), np.concatenate(ids)


def _jacobians(problem, R1, r1, samples, length=None):
    """The Jacobians ``[u_i, (r1 R b_i x u_i) / L]`` and the unnormalised ``[s_i, p_i x s_i]``."""
    alpha = np.radians([leg.alpha for leg in problem.legs])
    beta = np.radians([leg.beta for leg in problem.legs])
    a = np.column_stack([np.cos(alpha), np.sin(alpha), np.zeros(6)])
    b = np.column_stack([np.cos(beta), np.sin(beta), np.zeros(6)])
    centre, rot, ids = _poses(problem, samples)
    arm = r1 * np.einsum("pij,lj->pli", rot, b)  # (P, 6, 3)
    s = centre[:, None, :] + arm - R1 * a[None]
    u = s / np.linalg.norm(s, axis=-1, keepdims=True)
    L = (R1 + r1) / 2 if length is None else length
    scaled = np.concatenate([u, np.cross(arm, u) / L], axis=-1)
    raw = np.concatenate([s, np.cross(arm, s)], axis=-1)
    return scaled, raw, ids


def _condition(problem, R1, r1, samples=65):
    scaled, _, _ = _jacobians(problem, R1, r1, samples)
    sv = np.linalg.svd(scaled, compute_uv=False)
    return float(np.max(sv[:, 0] / sv[:, -1]))


def _no_root(problem, R1, r1, samples=801):
    """det J keeps one sign along every segment (dense samples)."""
    _, raw, ids = _jacobians(problem, R1, r1, samples)
    det = np.linalg.det(raw)
    return all(np.all(det[ids == k] > 0) or np.all(det[ids == k] < 0) for k in np.unique(ids))


@pytest.fixture(scope="module")
def demo_choice():
    problem = hexdesign.example_problem("demo")
    return problem, best_design(problem)


def test_the_demo_is_a_realistic_robot(demo_choice):
    problem, choice = demo_choice
    assert problem.units == "mm"
    for leg in problem.legs:
        assert leg.rho_max / leg.rho_min <= 1.6
    assert choice and choice.buildable
    # looks like a hexapod: a platform between a third of the base and the base
    assert choice.R1 / 3 <= choice.r1 <= choice.R1


def test_the_demo_design_meets_every_default_requirement(demo_choice):
    problem, choice = demo_choice
    R1, r1, t = choice.R1, choice.r1, choice.tolerance
    assert R1 > 0 and r1 > 0
    assert t >= FLOOR_FRACTION * choice.regions.window.size == choice.floor
    # conditioning, computed here from the 3-D geometry, denser than hexdesign samples
    kappa = _condition(problem, R1, r1)
    assert kappa <= MAX_CONDITION
    assert kappa == pytest.approx(choice.condition, rel=0.05)
    # singularity-free: det J has one sign on every segment, and the exact check agrees
    assert _no_root(problem, R1, r1)
    assert hexdesign.check_design(problem, R1, r1, kinds=("length", "singularity"))
    # the brute force: the design and points of its tolerance circle are valid
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    xs = np.concatenate([[R1], R1 + 0.999 * t * np.cos(angles)])
    ys = np.concatenate([[r1], r1 + 0.999 * t * np.sin(angles)])
    ok, _ = length_valid(problem, xs, ys)
    assert np.all(ok)
    for x, y in zip(xs[1:], ys[1:], strict=True):
        assert _condition(problem, x, y, samples=17) <= MAX_CONDITION
        assert _no_root(problem, x, y, samples=201)


def test_the_old_demo_choice_was_unbuildable_and_is_no_longer_chosen():
    """The demo before 0.1 (strokes 25-50): the deepest point was R1 = 33, r1 = 2.3, a
    near 6-1 mechanism of condition number about 34."""
    problem = hexdesign.load_problem(DATA / "strokes-25-50.yaml")
    paper = best_design(problem, requirements=Requirements.none())
    assert paper.r1 < 3 and _condition(problem, paper.R1, paper.r1) > MAX_CONDITION
    assert paper.notes and "near-singular" in " ".join(paper.notes)
    choice = best_design(problem)
    assert choice and choice.buildable
    assert _condition(problem, choice.R1, choice.r1) <= MAX_CONDITION
    assert choice.tolerance >= choice.floor


def test_negative_radii_become_turned_attachments():
    problem = hexdesign.example_problem("merlet-interference")
    paper = best_design(problem, requirements=Requirements.none())
    assert paper.R1 < 0 and paper.r1 < 0  # the paper's Figure 7 convention
    choice = best_design(problem)
    assert choice and choice.turned == (True, True) and choice.R1 > 0 and choice.r1 > 0
    # R1 -> -R1 is alpha -> alpha + 180 (equation (1)): the turned robot is the same robot
    built = choice.built
    assert [leg.alpha for leg in built.legs] == [(leg.alpha + 180) % 360 for leg in problem.legs]
    assert hexdesign.check_design(built, choice.R1, choice.r1)
    assert hexdesign.check_design(problem, -choice.R1, -choice.r1)
    ok_turned, _ = length_valid(built, [choice.R1], [choice.r1])
    ok_signed, _ = length_valid(problem, [-choice.R1], [-choice.r1])
    assert np.all(ok_turned) and np.all(ok_signed)


def test_a_requirement_that_empties_the_choice_is_named_with_numbers(capsys):
    problem = hexdesign.example_problem("demo")
    choice = best_design(problem, requirements=Requirements(tolerance_floor=100.0))
    assert not choice and not choice.found and choice.requirement == "tolerance floor"
    assert "72.11 mm" in choice.empty_reason and "floor of 100 mm" in choice.empty_reason
    strict = best_design(problem, requirements=Requirements(max_condition=1.5))
    assert not strict and strict.requirement == "condition number"
    assert main(["design", str(EXAMPLES / "demo.yaml"), "--min-tolerance", "100"]) == 1
    out = capsys.readouterr().out
    assert "no design to build" in out and "tolerance floor" in out
    assert not any(line.startswith("design to build:") for line in out.splitlines())


def test_optimize_on_a_degenerate_optimum_returns_a_buildable_design():
    """Unconstrained, dexterity with L = r1 and the accuracy optimum of the tilted
    robot sat at radii near 0; the buildable search does not."""
    problem = hexdesign.load_problem(DATA / "tilted.yaml")
    free = optimize_design(
        problem, "velocity", samples=9, maxiter=15, singularity_free=False,
        max_condition=None, margin=0.0,
    )  # fmt: skip
    assert free and min(free.R1, free.r1) < 0.05 * problem_size(problem)
    for criterion in ("velocity", "dexterity", "accuracy"):
        best = optimize_design(problem, criterion, samples=9, maxiter=15)
        assert best, best.reason
        assert best.R1 > 0 and best.r1 > 0
        assert best.tolerance_radius >= best.margin * (1 - 1e-6) > 0
        assert _condition(problem, best.R1, best.r1) <= MAX_CONDITION * 1.05
        assert _no_root(problem, best.R1, best.r1)
        verdict = hexdesign.check_design(problem, best.R1, best.r1, kinds=("length", "singularity"))
        assert verdict, verdict.reasons()


def problem_size(problem):
    return hexdesign.allowable_region(problem).window.size


DIP = DATA / "dip.yaml"  # a segment whose det J dips without a root near (346.6, 219.2)
DIP_RESOLUTION = 500 / 128


def _segment_has_root_near(problem, x, y, radius):
    """Some design within ``radius`` of (x, y) meets a singularity (dense det J)."""
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    candidates = [(x, y)] + [
        (x + f * radius * np.cos(a), y + f * radius * np.sin(a)) for f in (0.5, 1.0) for a in angles
    ]
    return any(not _no_root(problem, cx, cy, samples=2001) for cx, cy in candidates)


def test_the_free_region_bounds_agree_with_dense_det_j():
    """Designs of the inner bound have no root of det J on any segment; designs outside
    the outer bound have one, by dense evaluation; on a segment whose det J dips."""
    import shapely

    problem = hexdesign.load_problem(DIP)
    sf = singularity_free_region(problem, resolution=DIP_RESOLUTION)
    assert sf.cells["singular"] > 0 and sf.cells["free"] > 0
    rng = np.random.default_rng(14)
    x0, y0, x1, y1 = sf.window.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(600, 2))
    inside = shapely.contains_xy(sf.inner, pts[:, 0], pts[:, 1])
    outside = ~shapely.contains_xy(sf.outer.buffer(1e-9), pts[:, 0], pts[:, 1])
    assert inside.sum() >= 40 and outside.sum() >= 20
    for x, y in pts[inside][:60]:
        assert _no_root(problem, x, y), (x, y)
    for x, y in pts[outside][:40]:
        assert not _no_root(problem, x, y, samples=4001), (x, y)


def test_splitting_lambda_certifies_segments_whose_det_j_dips():
    """On a segment whose det J dips towards zero without a root, the whole-segment hull
    holds zero however small the cell: without lambda pieces the inner bound missed a
    third of the region; with them the gap is cells within the error bound of a
    singular design."""
    import shapely

    import hexdesign.design.singularity as module

    problem = hexdesign.load_problem(DIP)
    split = singularity_free_region(problem, resolution=DIP_RESOLUTION)
    saved = module.LAMBDA_PIECES
    try:
        module.LAMBDA_PIECES = (1,)
        whole = singularity_free_region(problem, resolution=DIP_RESOLUTION)
    finally:
        module.LAMBDA_PIECES = saved
    assert split.outer.equals(whole.outer)
    gap_split = split.outer.area - split.inner.area
    gap_whole = whole.outer.area - whole.inner.area
    assert gap_whole > 0.3 * split.outer.area  # the bug: a third of the region missed
    assert gap_split < gap_whole / 5
    rng = np.random.default_rng(5)
    # every design the pieces certify and the whole segment did not: no root, densely
    extra = shapely.difference(split.inner, whole.inner)
    assert extra.area > 0.3 * split.outer.area
    x0, y0, x1, y1 = extra.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(400, 2))
    pts = pts[shapely.contains_xy(extra, pts[:, 0], pts[:, 1])][:30]
    assert len(pts) >= 10
    for x, y in pts:
        assert _no_root(problem, x, y, samples=4001), (x, y)
    # what stays unknown is within the error bound of a singular design
    gap = shapely.difference(split.outer, split.inner)
    x0, y0, x1, y1 = gap.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(4000, 2))
    pts = pts[shapely.contains_xy(gap, pts[:, 0], pts[:, 1])][:15]
    assert len(pts) >= 5
    for x, y in pts:
        assert _segment_has_root_near(problem, x, y, split.error_bound), (x, y)


def test_units_round_trip_and_reach_messages(capsys):
    from hexdesign.model.loading import parse_problem, problem_to_dict

    problem = hexdesign.example_problem("demo")
    again = parse_problem(problem_to_dict(problem), source=problem.source)
    assert again == problem and again.units == "mm"
    plain = dataclasses.replace(problem, units=None)
    assert "units" not in problem_to_dict(plain)
    assert main(["design", str(EXAMPLES / "demo.yaml")]) == 0
    out = capsys.readouterr().out
    assert "R1 = 346.6" in out and " mm, r1 = " in out and "tolerance: 72.11 mm" in out


def test_region_says_demo_is_an_example_name(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["region", "demo"]) == 2
    err = capsys.readouterr().err
    assert "built-in example" in err and "hexdesign examples demo > demo.yaml" in err


def test_region_singularity_free_writes_features(tmp_path, capsys):
    import json

    out = tmp_path / "r.geojson"
    demo = str(EXAMPLES / "demo.yaml")
    assert main(["region", demo, "--singularity-free", "--geojson", str(out)]) == 0
    feats = json.loads(out.read_text())["features"]
    free = [f["properties"] for f in feats if f["properties"]["region"] == "singularity_free"]
    assert [f["bound"] for f in free] == ["inner"] and free[0]["area"] > 0
    assert main(["region", demo, "--singularity-free", "--bounds", "--geojson", str(out)]) == 0
    feats = json.loads(out.read_text())["features"]
    free = [f["properties"] for f in feats if f["properties"]["region"] == "singularity_free"]
    assert [f["bound"] for f in free] == ["inner", "outer"]
    assert free[0]["area"] <= free[1]["area"]
    assert f"wrote {out}" in capsys.readouterr().out


@pytest.mark.parametrize("kmax", [2.6, 3.0, 8.0])
def test_well_conditioned_cells_are_those_of_every_node_evaluated(kmax):
    """The blocks decided by certified bounds give the cells of evaluating every node
    of the grid independently (the condition number from this file's Jacobians)."""
    import shapely

    from hexdesign.design.choice import well_conditioned

    problem = hexdesign.load_problem(EXAMPLES / "demo.yaml")
    region = hexdesign.allowable_region(problem).common
    grid = 24
    found, lowest = well_conditioned(problem, region, kmax, grid=grid)
    x0, y0, x1, y1 = region.bounds
    xs, ys = np.linspace(x0, x1, grid + 1), np.linspace(y0, y1, grid + 1)
    kappa = np.array([[_neutral_condition(problem, x, y) for y in ys] for x in xs])
    good = kappa <= kmax
    cells = good[:-1, :-1] & good[1:, :-1] & good[:-1, 1:] & good[1:, 1:]
    i, j = np.nonzero(cells)
    boxes = shapely.box(xs[i], ys[j], xs[i + 1], ys[j + 1])
    expected = shapely.intersection(region, shapely.union_all(boxes))
    assert expected.area > 0.0
    assert shapely.symmetric_difference(found, expected).area <= 1e-9 * region.area
    assert lowest == kmax


def test_well_conditioned_names_the_lowest_when_nothing_is_good():
    import shapely

    from hexdesign.design.choice import well_conditioned

    problem = hexdesign.load_problem(EXAMPLES / "demo.yaml")
    region = hexdesign.allowable_region(problem).common
    grid = 12
    found, lowest = well_conditioned(problem, region, 1.5, grid=grid)
    assert found.is_empty
    x0, y0, x1, y1 = region.bounds
    nodes = [(x, y) for x in np.linspace(x0, x1, grid + 1) for y in np.linspace(y0, y1, grid + 1)]
    inside = [(x, y) for x, y in nodes if region.covers(shapely.Point(x, y))]
    expected = min(_neutral_condition(problem, x, y) for x, y in inside)
    assert lowest == pytest.approx(expected, rel=1e-9)
    assert lowest > 1.5


def _neutral_condition(problem, R1, r1):
    """The worst condition number at the choice's sampled poses, moment columns divided
    by the neutral length (|R1| + |r1|) / 2; inf where singular or degenerate."""
    from hexdesign.design.choice import CONDITION_SAMPLES

    length = (abs(R1) + abs(r1)) / 2
    if length == 0.0:
        return np.inf
    scaled, _, _ = _jacobians(problem, R1, r1, CONDITION_SAMPLES, length)
    if not np.all(np.isfinite(scaled)):
        return np.inf
    sv = np.linalg.svd(scaled, compute_uv=False)
    if np.any(sv[:, -1] <= 1e-12 * sv[:, 0]):
        return np.inf
    return float(np.max(sv[:, 0] / sv[:, -1]))
