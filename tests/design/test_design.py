"""The chosen design: deepest in the inner region, its tolerance, its verification, the CLI."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import shapely

import hexdesign
from hexdesign.cli import main
from hexdesign.design.choice import CIRCLE_POINTS, Requirements, best_design, design_parts

EXAMPLES = Path(__file__).parents[2] / "src" / "hexdesign" / "examples"
DATA = Path(__file__).parents[1] / "data"
DEMO = str(EXAMPLES / "demo.yaml")
BOTH = str(EXAMPLES / "merlet-both.yaml")

PROBLEMS = [
    pytest.param(hexdesign.example_problem("demo"), id="demo"),
    pytest.param(hexdesign.load_problem(DATA / "tilted.yaml"), id="tilted"),
    pytest.param(hexdesign.example_problem("merlet-pyramid"), id="pyramid-joints"),
    pytest.param(hexdesign.example_problem("spherical-robot"), id="cone-joints"),
]


@pytest.fixture(scope="module", params=PROBLEMS)
def chosen(request):
    problem = request.param
    return problem, best_design(problem)


def test_the_chosen_design_passes_check(chosen):
    problem, choice = chosen
    assert choice, choice.reasons()
    assert choice.found and choice.verified and choice.reasons() == []
    assert choice.verdict is not None and choice.verdict.valid
    # the stored verdict is check_design's, and an independent call agrees
    again = hexdesign.check_design(problem, choice.R1, choice.r1)
    assert again.valid and again.margin == pytest.approx(choice.verdict.margin)
    assert choice.circle is not None and choice.circle.valid
    assert choice.circle.points == CIRCLE_POINTS
    assert set(choice.kinds_verified) >= {"length"}


def test_the_tolerance_circle_lies_in_the_inner_region(chosen):
    _, choice = chosen
    region = choice.regions.common
    assert choice.regions.bound == "inner"
    t = choice.tolerance
    assert t > 0
    circle = shapely.Point(choice.R1, choice.r1).buffer(t, quad_segs=256)
    assert circle.within(region.buffer(1e-9))
    # the radius is the exact distance to the boundary of the buildable part it was
    # chosen in: a slightly larger circle leaves it
    part = choice.best.geometry
    assert part.within(region.buffer(1e-9))
    centre = shapely.Point(choice.R1, choice.r1)
    assert shapely.distance(centre, part.boundary) == pytest.approx(t, rel=1e-12)
    assert not centre.buffer(t * 1.01 + 1e-9).within(part)
    assert choice.best.tolerance_each == pytest.approx(t / np.sqrt(2))


def test_random_designs_inside_the_circle_pass_check(chosen):
    problem, choice = chosen
    rng = np.random.default_rng(20240611)
    n = 300
    radius = choice.tolerance * np.sqrt(rng.random(n)) * (1 - 1e-9)
    angle = rng.random(n) * 2 * np.pi
    designs = np.column_stack(
        [choice.R1 + radius * np.cos(angle), choice.r1 + radius * np.sin(angle)]
    )
    verdicts = hexdesign.check_designs(problem, designs)
    bad = [v for v in verdicts if not v]
    assert not bad, bad[0].reasons()


def test_no_point_is_much_deeper_than_the_chosen_one(chosen):
    """The reported radius is within ``accuracy`` of the largest circle inscribed in the
    designs that meet the requirements."""
    _, choice = chosen
    region = shapely.union_all([p.geometry for p in choice.parts])
    x0, y0, x1, y1 = region.bounds
    rng = np.random.default_rng(7)
    pts = shapely.points(rng.uniform([x0, y0], [x1, y1], size=(4000, 2)))
    inside = pts[shapely.contains(region, pts)]
    depth = shapely.distance(inside, region.boundary)
    best = choice.best
    assert depth.max() <= best.tolerance + best.accuracy + 1e-12


def _split(inner):
    """The inner region cut in two by a band through its middle (every point still valid)."""
    x0, y0, x1, y1 = inner.common.bounds
    cx = x0 + 0.7 * (x1 - x0)
    band = shapely.box(cx - 0.02 * (x1 - x0), y0 - 1, cx + 0.02 * (x1 - x0), y1 + 1)
    return dataclasses.replace(inner, common=inner.common.difference(band))


def test_several_parts_are_listed_best_first():
    problem = hexdesign.example_problem("demo")
    inner = hexdesign.allowable_region(problem, bound="inner")
    split = _split(inner)
    assert len(split.common.geoms) == 2
    choice = best_design(problem, regions=split, requirements=Requirements.none())
    assert choice and len(choice.parts) == 2
    tolerances = [p.tolerance for p in choice.parts]
    assert tolerances == sorted(tolerances, reverse=True)
    assert (choice.R1, choice.r1) == (choice.parts[0].R1, choice.parts[0].r1)
    assert all(p.verified for p in choice.parts)
    assert sum(p.area for p in choice.parts) == pytest.approx(split.common.area)
    for part in choice.parts:
        assert part.geometry.contains(shapely.Point(part.R1, part.r1))
        assert part.geometry.within(split.common.buffer(1e-9))
    data = choice.to_dict()
    assert data["region"]["parts"] == 2
    assert [p["tolerance"] for p in data["parts"]] == tolerances


def test_design_parts_of_plain_geometry():
    two = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(5, 0, 8, 3)])
    parts = design_parts(two)
    assert [round(p.tolerance, 9) for p in parts] == [1.5, 0.5]
    assert (round(parts[0].R1, 6), round(parts[0].r1, 6)) == (6.5, 1.5)
    assert parts[0].area == 9.0 and parts[0].bounds == (5.0, 0.0, 8.0, 3.0)
    assert parts[0].verdict is None and not parts[0].verified
    # a hole: the best centre avoids it
    ring = shapely.box(0, 0, 10, 10).difference(shapely.box(4, 4, 6, 6))
    (part,) = design_parts(ring)
    assert part.tolerance == pytest.approx(
        shapely.distance(shapely.Point(part.R1, part.r1), ring.boundary)
    )
    assert part.tolerance > 1.9
    assert design_parts(shapely.Polygon()) == ()
    assert design_parts(shapely.LineString([(0, 0), (1, 1)])) == ()
    with pytest.raises(ValueError, match="relative_accuracy"):
        design_parts(two, relative_accuracy=0.0)


def test_an_empty_region_gives_a_falsy_choice_with_its_reason():
    problem = hexdesign.example_problem("merlet-trajectory0")
    choice = best_design(problem)
    assert not choice and not choice.found and not choice.verified
    assert choice.parts == () and choice.best is None
    assert choice.R1 is None and choice.r1 is None and choice.tolerance is None
    assert choice.verdict is None and choice.circle is None
    assert choice.empty_reason == choice.regions.empty_reason != ""
    assert choice.reasons() == [choice.empty_reason]
    data = choice.to_dict()
    assert data["found"] is False and data["design"] is None and data["parts"] == []
    json.dumps(data, allow_nan=False)


def test_regions_must_be_the_inner_bound():
    problem = hexdesign.example_problem("demo")
    plain = hexdesign.allowable_region(problem)
    with pytest.raises(ValueError, match="expected the inner bound"):
        best_design(problem, regions=plain)


def test_tolerance_is_passed_to_the_regions():
    problem = hexdesign.example_problem("demo")
    coarse = best_design(problem, tolerance=1e-3)
    assert coarse.regions.tolerance == 1e-3 and coarse
    assert coarse.tolerance == pytest.approx(best_design(problem).tolerance, abs=0.1)


def _bogus(problem):
    """An 'inner' region holding invalid designs: what a bug in the regions would give."""
    inner = hexdesign.allowable_region(problem, bound="inner")
    return dataclasses.replace(inner, common=shapely.box(440.0, 440.0, 500.0, 500.0))


def test_a_failed_verification_is_loud():
    problem = hexdesign.example_problem("demo")
    with pytest.warns(RuntimeWarning, match="hexdesign bug"):
        choice = best_design(problem, regions=_bogus(problem), requirements=Requirements.none())
    assert choice.found and not choice.verified and not choice
    reasons = choice.reasons()
    assert reasons and reasons[0].startswith("chosen design: leg")
    assert choice.to_dict()["reasons"] == reasons


# --------------------------------------------------------------------------- CLI

JSON_KEYS = {
    "problem",
    "found",
    "verified",
    "design",
    "tolerance",
    "tolerance_each",
    "accuracy",
    "empty_reason",
    "units",
    "buildable",
    "turned",
    "condition",
    "condition_length",
    "singularity_margin",
    "binding",
    "warnings",
    "requirements",
    "requirement",
    "parts",
    "region",
    "kinds_modelled",
    "kinds_verified",
    "verification",
    "circle_check",
    "reasons",
}


def test_cli_design_prints_the_design_and_exits_0(capsys):
    assert main(["design", DEMO]) == 0
    out = capsys.readouterr().out
    assert "design to build: R1 = 346.6" in out and "mm, r1 = 219.2" in out
    assert "tolerance: " in out and "worst condition number: " in out
    assert "singularity margin: " in out and "binding: length" in out and "warning" not in out
    assert "verification (check, independent of the regions): VALID" in out
    assert "tolerance circle: 32 points checked, all valid" in out


def test_cli_design_json_has_the_stable_keys(capsys):
    assert main(["design", DEMO, "--json", "--tolerance", "1e-4"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == JSON_KEYS
    assert data["found"] and data["verified"]
    assert set(data["design"]) == {"R1", "r1"}
    assert data["region"]["tolerance"] == 1e-4 and data["region"]["bound"] == "inner"
    assert set(data["region"]) == {"bound", "area", "parts", "error_bound", "tolerance", "window"}
    assert set(data["parts"][0]) == {
        "R1",
        "r1",
        "tolerance",
        "tolerance_each",
        "accuracy",
        "area",
        "bounds",
        "verified",
        "margin",
    }
    assert data["verification"]["valid"] and data["verification"]["items"]
    assert set(data["circle_check"]) == {"points", "valid", "margin", "reasons"}
    assert data["design"]["R1"] == data["parts"][0]["R1"]


def test_cli_design_empty_region_exits_1(capsys):
    assert main(["design", BOTH]) == 1
    out = capsys.readouterr().out
    assert "no design: the allowable region is empty" in out and "because leg" in out
    assert not any(line.startswith("design to build") for line in out.splitlines())
    assert main(["design", BOTH, "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert set(data) == JSON_KEYS
    assert data["found"] is False and data["design"] is None and data["empty_reason"]


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "no-such-file.yaml"],
        ["design", DEMO, "--tolerance", "0.5"],
        ["design", DEMO, "--tolerance", "-1"],
        ["design"],
        ["design", str(Path(__file__).parents[1] / "bad" / "alpha_boolean.yaml")],
    ],
)
def test_cli_design_bad_input_exits_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "hexdesign: error:" in err and "Traceback" not in err


def test_cli_design_verification_failure_exits_3(monkeypatch, capsys):
    import hexdesign.design.choice as design

    problem = hexdesign.example_problem("demo")
    bogus = _bogus(problem)
    monkeypatch.setattr(design, "allowable_region", lambda *a, **k: bogus)
    assert main(["design", DEMO, "--no-buildable"]) == 3
    captured = capsys.readouterr()
    assert "BUG" in captured.err and "leg" in captured.err
    assert "INVALID" in captured.out


def test_plot_design_draws_the_region_circles_and_the_design():
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_design

    problem = hexdesign.example_problem("demo")
    inner = hexdesign.allowable_region(problem, bound="inner")
    choice = best_design(problem, regions=_split(inner), requirements=Requirements.none())
    fig, ax = plt.subplots()
    artists = plot_design(choice, ax)
    circles = [a for a in artists if type(a).__name__ == "Circle"]
    assert len(circles) == 2
    assert circles[0].center == (choice.R1, choice.r1)
    assert circles[0].radius == choice.tolerance
    stars = [a for a in artists if getattr(a, "get_marker", lambda: None)() == "*"]
    assert len(stars) == 1
    np.testing.assert_allclose(stars[0].get_xydata(), [[choice.R1, choice.r1]])
    plt.close(fig)
    empty = best_design(hexdesign.example_problem("merlet-trajectory0"))
    fig, ax = plt.subplots()
    assert plot_design(empty, ax) == []
    assert "no design" in ax.get_title()
    plt.close(fig)
