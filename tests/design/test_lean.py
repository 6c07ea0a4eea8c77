"""``best_design(..., lean=True)``: the fast path chooses what the full search chooses.

The lean path certifies the deepest design at the design only (its tolerance disc
singularity-free, a certified bound of the sampled conditioning over the disc), or,
when only the conditioning bounds it, searches ``well_conditioned``'s grid near the
deepest disc; otherwise it runs the full search. These tests compare it with the
full search on problems where the deepest design is buildable, where the
conditioning or the positive radii move it, and where nothing is buildable, and
check its certificates (the condition-number bounds, the singularity-free cells)
against what they certify.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import hexdesign
from hexdesign.design.choice import Requirements, best_design, design_parts
from hexdesign.design.indices import condition_bounds, condition_classes, criterion_values
from hexdesign.design.singularity import FreeCertifier, singularity_free_region
from hexdesign.model.loading import example_problem, parse_problem, problem_to_dict


def _demo_variant(rho_max: float, lift: float):
    """The demo with every leg's rho_max and every trajectory's height changed."""
    data = problem_to_dict(example_problem("demo"))
    for leg in data["legs"]:
        leg["rho_max"] = rho_max
    for traj in data["trajectories"]:
        traj["path"] = [[x, y, z + lift] for x, y, z in traj["path"]]
    return parse_problem(data)


# (name, problem, requirements, which path the lean choice must take)
CASES = [
    ("demo", lambda: example_problem("demo"), Requirements(), "certified"),
    ("demo, kappa <= 6", lambda: example_problem("demo"), Requirements(max_condition=6.0), "lean"),
    ("demo, kappa <= 3", lambda: example_problem("demo"), Requirements(max_condition=3.0), "any"),
    ("demo, L = 100", lambda: example_problem("demo"), Requirements(length=100.0), "lean"),
    ("demo, paper's choice", lambda: example_problem("demo"), Requirements.none(), "certified"),
    (
        "demo, kappa <= 1.5: empty",
        lambda: example_problem("demo"),
        Requirements(max_condition=1.5),
        "any",
    ),
    (
        "demo, floor 1e4: empty",
        lambda: example_problem("demo"),
        Requirements(tolerance_floor=1e4),
        "any",
    ),
    # The deepest design touches r1 = 0 (the positive-radii edge), where the
    # conditioning is unbounded: the buildable design is elsewhere.
    ("short strokes, low", lambda: _demo_variant(600.0, -20.0), Requirements(), "moved"),
    ("long strokes, low", lambda: _demo_variant(700.0, -20.0), Requirements(), "moved"),
    (
        "short strokes, kappa <= 6",
        lambda: _demo_variant(600.0, -20.0),
        Requirements(max_condition=6.0),
        "moved",
    ),
    ("pyramid", lambda: example_problem("merlet-pyramid"), Requirements(), "lean"),
    (
        "pyramid, kappa <= 6: empty",
        lambda: example_problem("merlet-pyramid"),
        Requirements(max_condition=6.0),
        "any",
    ),
    (
        "spherical, kappa <= 3",
        lambda: example_problem("spherical-robot"),
        Requirements(max_condition=3.0),
        "lean",
    ),
    ("empty region", lambda: example_problem("merlet-trajectory0"), Requirements(), "any"),
]


@pytest.mark.parametrize("name, make, req, path", CASES, ids=[c[0] for c in CASES])
def test_lean_chooses_what_the_full_search_chooses(name, make, req, path):
    problem = make()
    regions = hexdesign.allowable_region(problem, bound="inner")
    full = best_design(problem, regions=regions, requirements=req)
    lean = best_design(problem, regions=regions, requirements=req, lean=True)
    assert not full.lean
    assert lean.found == full.found and lean.verified == full.verified
    assert lean.requirement == full.requirement and lean.empty_reason == full.empty_reason
    assert lean.buildable == full.buildable
    if not full.found:
        return
    deepest = design_parts(regions.common)[0]
    if path in ("certified", "lean", "moved"):
        assert lean.lean, "the fast path was expected to decide"
    if path == "certified":  # the deepest design itself
        assert (lean.R1, lean.r1, lean.tolerance) == (deepest.R1, deepest.r1, deepest.tolerance)
    if path == "moved":  # not the deepest design of the region: the requirements moved it
        assert lean.tolerance < deepest.tolerance - 1e-3 * deepest.tolerance
        assert lean.condition <= (req.max_condition or math.inf)
    # The same design within the inscribed-circle search's accuracy: the same
    # tolerance, and the lean design deep inside the full search's set.
    acc = full.parts[0].accuracy + lean.parts[0].accuracy
    assert lean.tolerance == pytest.approx(full.tolerance, abs=acc)
    centre = shapely.Point(lean.signs[0] * lean.R1, lean.signs[1] * lean.r1)
    chosen_in = full.parts[0].geometry
    assert chosen_in.contains(centre)
    assert shapely.distance(centre, chosen_in.boundary) >= lean.tolerance - 2 * acc
    assert lean.turned == full.turned
    if lean.lean:
        assert len(lean.parts) == 1
        assert lean.binding == "" or lean.binding.startswith("the window's edge")
        if req.singularity_free:
            assert lean.singularity_margin == lean.tolerance <= full.singularity_margin + acc


def test_lean_is_what_a_study_row_holds():
    from hexdesign.studies import parse_study
    from hexdesign.studies.evaluate import evaluate_variant
    from hexdesign.studies.variants import build_problem, variants

    study = parse_study(
        {
            "name": "two",
            "problem": {"example": "demo"},
            "parameters": {"rho_max": {"path": "legs[*].rho_max", "values": [600.0, 650.0]}},
        }
    )
    for index, variant in enumerate(variants(study)):
        row = evaluate_variant(study, index, variant)
        choice = best_design(build_problem(study, variant), tolerance=study.tolerance, lean=True)
        assert row["status"] == "ok" and choice.lean
        assert (row["R1"], row["r1"], row["tolerance"]) == (choice.R1, choice.r1, choice.tolerance)


@pytest.mark.parametrize("length", [None, 150.0])
def test_condition_bounds_hold_over_their_boxes(length):
    """Every sampled design of a box has a worst condition number within the bounds."""
    rng = np.random.default_rng(17)
    for problem in (example_problem("demo"), _demo_variant(600.0, -20.0)):
        centres = np.column_stack([rng.uniform(20, 480, 40), rng.uniform(5, 480, 40)])
        halves = rng.uniform(0.0, 30.0, (40, 2))
        low, high = condition_bounds(
            problem, centres, halves, characteristic_length=length, samples=9
        )
        assert np.all(low >= 1.0) and np.all(low <= high)
        assert np.isfinite(high).sum() >= 10  # the test tests something
        for c, h, lo, hi in zip(centres, halves, low, high, strict=True):
            pts = c + rng.uniform(-1.0, 1.0, (30, 2)) * h
            pts = np.concatenate([pts, [c], c + h * np.array([[1, 1], [-1, -1], [1, -1]])])
            kappa = criterion_values(
                problem, pts, "dexterity", characteristic_length=length, samples=9
            )
            assert np.all(kappa >= lo * (1 - 1e-9)) and np.all(kappa <= hi * (1 + 1e-9))


@pytest.mark.parametrize("length, kmax", [(None, 25.0), (None, 6.0), (150.0, 25.0)])
def test_condition_classes_decide_as_the_bounds_do(length, kmax):
    """The eigenvalue-free decisions: never wrong (sampled designs of each decided box
    are on the decided side), never against the bounds, and missing only where the
    bounds are within about 1 % of the threshold."""
    rng = np.random.default_rng(5)
    for problem in (example_problem("demo"), _demo_variant(600.0, -20.0)):
        centres = np.column_stack([rng.uniform(-40, 480, 240), rng.uniform(-5, 480, 240)])
        centres[:60, 1] = rng.uniform(-2.0, 30.0, 60)  # near r1 = 0
        halves = rng.uniform(0.0, 20.0, (240, 2))
        halves[:90] = 0.0  # points
        classes = condition_classes(
            problem, centres, halves, kmax, characteristic_length=length, samples=9
        )
        low, high = condition_bounds(
            problem, centres, halves, characteristic_length=length, samples=9
        )
        old = np.where(high <= kmax * (1 - 1e-9), 1, np.where(low >= kmax * (1 + 1e-9), -1, 0))
        assert not np.any(classes * old == -1)
        missing = (old != 0) & (classes == 0)
        assert missing.sum() <= 0.02 * len(classes)
        near = np.where(old == 1, high / kmax, kmax / np.where(low > 0, low, 1e-300))
        assert np.all(near[missing] > 0.97)  # the bound was within 3 % of the threshold
        assert (classes == 1).sum() >= 30 and (classes == -1).sum() >= 30
        for c, h, decided in zip(centres, halves, classes, strict=True):
            if not decided:
                continue
            pts = np.concatenate([c + rng.uniform(-1.0, 1.0, (12, 2)) * h, [c]])
            kappa = criterion_values(
                problem, pts, "dexterity", characteristic_length=length, samples=9
            )
            assert np.all(kappa <= kmax) if decided == 1 else np.all(kappa >= kmax)


def test_condition_classes_of_boxes_left_to_numpy():
    """Boxes the compiled kernel leaves to the numpy path (values not finite) are
    undecided, and the boxes beside them keep the classes they have alone."""
    problem = example_problem("demo")
    rng = np.random.default_rng(11)
    centres = np.column_stack([rng.uniform(100, 450, 40), rng.uniform(0, 400, 40)])
    halves = rng.uniform(0.0, 5.0, (40, 2))
    strange = np.array([[1e200, 220.0], [340.0, 1e200], [np.nan, 3.0], [np.inf, 100.0]])
    alone = condition_classes(problem, centres, halves, 8.0, samples=9)
    assert (alone == 1).sum() >= 5 and (alone == -1).sum() >= 5
    with np.errstate(over="ignore", invalid="ignore"):
        mixed = condition_classes(
            problem,
            np.concatenate([centres[:20], strange, centres[20:]]),
            np.concatenate([halves[:20], np.ones((4, 2)), halves[20:]]),
            8.0,
            samples=9,
        )
    np.testing.assert_array_equal(mixed[20:24], 0)
    np.testing.assert_array_equal(np.delete(mixed, range(20, 24)), alone)


def test_condition_bounds_of_a_point_are_its_value():
    problem = example_problem("demo")
    pts = np.array([[340.0, 220.0], [277.0, 20.0], [100.0, 300.0]])
    low, high = condition_bounds(problem, pts, np.zeros_like(pts), samples=9)
    kappa = criterion_values(problem, pts, "dexterity", samples=9)
    np.testing.assert_allclose(low, kappa, rtol=1e-9)
    np.testing.assert_allclose(high, kappa, rtol=1e-9)


@pytest.mark.parametrize(
    "make", [lambda: example_problem("demo"), lambda: _demo_variant(700.0, -20.0)]
)
def test_free_certifier_agrees_with_the_singularity_free_region(make):
    """On regions reaching R1 = 0, whose cells are never free."""
    problem = make()
    regions = hexdesign.allowable_region(problem, bound="inner")
    window = regions.window
    inner = singularity_free_region(problem, window=window).inner
    free = FreeCertifier(problem, window)
    assert free.resolution == pytest.approx(window.size / 512)
    piece = regions.common
    assert piece.bounds[0] == 0.0
    part = free.part(piece)
    expected = shapely.intersection(piece, inner)
    assert shapely.symmetric_difference(part, expected).area <= 1e-9 * piece.area
    assert part.area < piece.area  # the cells along R1 = 0 are never free
    box = free.box(piece)
    assert box is not None
    np.testing.assert_allclose(box, expected.bounds, rtol=0, atol=1e-9 * window.size)
    assert box[0] == pytest.approx(free.resolution)  # past the cells across R1 = 0
    deepest = design_parts(piece)[0]
    disc = shapely.Point(deepest.R1, deepest.r1).buffer(0.9 * deepest.tolerance)
    assert free.covers(disc) and shapely.difference(disc, inner).area <= 1e-9 * disc.area
    edge = shapely.box(0.0, 100.0, 30.0, 150.0)
    assert not free.covers(edge) and shapely.difference(edge, inner).area > 0
