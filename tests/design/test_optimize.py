"""The optimiser, its command line and the criterion map."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from matplotlib.contour import ContourSet
from test_singularity import singular_problem

import hexdesign
from hexdesign.cli import main
from hexdesign.design.indices import CRITERIA, Load, criterion_values
from hexdesign.design.optimize import optimize_design, search_region
from hexdesign.outputs.plotting import plot_criterion_map

EXAMPLES = Path(__file__).parents[2] / "src" / "hexdesign" / "examples"
DEMO = str(EXAMPLES / "demo.yaml")
T0 = str(EXAMPLES / "merlet-trajectory0.yaml")
LOAD = Load(mass=10.0)
SAMPLES = 5
#: The optimum may lose to a random inner sample by at most this (relative).
TOLERANCE = 1e-6


def random_inside(geom: shapely.Geometry, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = geom.bounds
    pts = rng.uniform((x0, y0), (x1, y1), (20 * n, 2))
    return pts[shapely.contains_xy(geom, pts[:, 0], pts[:, 1])][:n]


@pytest.fixture(scope="module")
def demo():
    problem = hexdesign.example_problem("demo")
    return problem, hexdesign.allowable_region(problem, bound="inner")


@pytest.mark.parametrize("criterion", list(CRITERIA))
def test_no_random_inner_design_beats_the_optimum(demo, criterion):
    problem, regions = demo
    best = optimize_design(
        problem, criterion, load=LOAD, samples=SAMPLES, regions=regions, maxiter=40
    )
    # The search region is the buildable part of the inner region (R1, r1 > 0,
    # singularity-free, worst condition number <= 25), eroded by the tolerance floor.
    assert best and best.region.within(regions.common.buffer(1e-9))
    assert best.margin == pytest.approx(0.005 * regions.window.size)
    assert shapely.contains_xy(best.region, best.R1, best.r1)
    pts = random_inside(best.region, 300, seed=3)
    values = criterion_values(problem, pts, criterion, load=LOAD, samples=SAMPLES)
    if best.sense == "min":
        assert best.value <= values.min() * (1 + TOLERANCE)
    else:
        assert best.value >= values.max() * (1 - TOLERANCE)
    # It is at least as good as the deepest design, the centre of the inscribed circle.
    assert shapely.contains_xy(regions.common, best.deepest.R1, best.deepest.r1)
    assert best.improvement >= 0.0
    assert best.tolerance_radius >= best.margin * (1 - 1e-6)
    assert best.indices.value(criterion) == pytest.approx(best.value, rel=1e-12)


def test_margin_keeps_a_tolerance_circle(demo):
    problem, regions = demo
    best = optimize_design(
        problem, "dexterity", samples=SAMPLES, regions=regions, margin=1.0, maxiter=20
    )
    assert best.tolerance_radius >= 1.0 - 1e-6
    too_much = optimize_design(problem, "dexterity", samples=SAMPLES, regions=regions, margin=100)
    assert not too_much and "margin" in too_much.reason


def test_singularity_free_search_stays_in_the_free_region():
    problem = singular_problem()
    geom, regions, sf = search_region(problem, singularity_free=True, resolution=0.5)
    assert sf is not None and 0 < geom.area < regions.area
    best = optimize_design(
        problem,
        "dexterity",
        samples=SAMPLES,
        regions=regions,
        singularity_free=True,
        max_condition=None,  # its designs are all ill-conditioned (189 at best)
        resolution=0.5,
        maxiter=20,
    )
    assert best and best.singularity_free
    assert shapely.contains_xy(sf.inner, best.R1, best.r1)
    verdict = hexdesign.check_design(problem, best.R1, best.r1, kinds=("length", "singularity"))
    assert verdict, verdict.reasons()


def test_an_empty_region_gives_a_falsy_result_with_its_reason():
    best = optimize_design(hexdesign.example_problem("merlet-trajectory0"), "force", load=LOAD)
    assert not best and "inner allowable region is empty" in best.reason
    assert best.to_dict()["found"] is False
    with pytest.raises(ValueError, match="criterion"):
        optimize_design(hexdesign.example_problem("demo"), "beauty")


# --------------------------------------------------------------------------- CLI


def test_cli_optimize_json(tmp_path, capsys):
    png, gj = tmp_path / "map.png", tmp_path / "best.geojson"
    argv = ["optimize", DEMO, "--criterion", "force", "--load", "10", "--samples", "5"]
    argv += ["--maxiter", "15", "--json", "--plot", str(png), "--geojson", str(gj)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["found"] and out["criterion"] == "force" and out["sense"] == "min"
    assert out["sampled"] is True and out["samples"] == 5
    assert out["value"] <= out["deepest"]["value"]
    assert set(out["design"]) == {"R1", "r1"} and out["tolerance_radius"] >= 0
    assert png.stat().st_size > 0
    data = json.loads(gj.read_text())
    kinds = [f["properties"].get("region") or f["properties"]["design"] for f in data["features"]]
    assert kinds == ["search", "singularity_free", "singularity_free", "best", "deepest"]


def test_cli_optimize_text(capsys):
    argv = ["optimize", DEMO, "--criterion", "velocity", "--samples", "5", "--maxiter", "10"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "best design:" in out and "deepest design:" in out and "tolerance: " in out
    assert "not certified" in out


def test_cli_optimize_empty_region_exits_1(capsys):
    assert main(["optimize", T0, "--criterion", "dexterity"]) == 1
    captured = capsys.readouterr()
    assert "EMPTY" in captured.out and "no design" in captured.err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--criterion", "force"], "expected a load"),
        (["--criterion", "accuracy", "--sensor-error", "-1"], "--sensor-error"),
        (["--criterion", "beauty"], "invalid choice"),
        (["--criterion", "dexterity", "--samples", "1"], "--samples"),
        (["--criterion", "dexterity", "--plot", "map.txt"], ".png"),
    ],
)
def test_cli_optimize_bad_input_exits_2(capsys, extra, message):
    assert main(["optimize", DEMO, *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_optimize_missing_file_exits_2(tmp_path, capsys):
    assert main(["optimize", str(tmp_path / "nope.yaml"), "--criterion", "dexterity"]) == 2


def test_cli_lists_optimize(capsys):
    assert main(["--help"]) == 0
    assert "optimize" in capsys.readouterr().out


# --------------------------------------------------------------------------- plot


def test_criterion_map_is_clipped_to_the_region(demo):
    import matplotlib.pyplot as plt

    problem, regions = demo
    fig, ax = plt.subplots()
    artists = plot_criterion_map(
        problem, "dexterity", regions=regions, ax=ax, resolution=15, samples=3,
        designs={"best": (35.0, 5.0)},
    )  # fmt: skip
    contour = [a for a in artists if isinstance(a, ContourSet)]
    assert len(contour) == 1 and contour[0].get_clip_path() is not None
    assert any(getattr(a, "get_label", lambda: "")().startswith("best") for a in artists)
    assert ax.get_title().startswith(problem.name)
    plt.close(fig)
    fig, ax = plt.subplots()
    assert plot_criterion_map(problem, "force", region=shapely.Polygon(), ax=ax) == []
    plt.close(fig)
    with pytest.raises(ValueError, match="criterion"):
        plot_criterion_map(problem, "beauty", regions=regions)
