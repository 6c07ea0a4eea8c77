"""The HTML report, its JSON, the boundary attribution and the paper's figures."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import shapely

import hexdesign
from hexdesign.cli import main
from hexdesign.outputs.report import (
    REPORT_STEPS,
    boundary_attribution,
    make_report,
    verification_table,
    write_report,
)

EXAMPLES = Path(__file__).parents[2] / "src" / "hexdesign" / "examples"
DEMO = str(EXAMPLES / "demo.yaml")
T0 = str(EXAMPLES / "merlet-trajectory0.yaml")

VOID = {"meta", "img", "br", "hr", "link", "input", "col", "area", "base", "wbr", "source"}


class _Checker(HTMLParser):
    """Collects images and external references, and checks that tags nest."""

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.images: list[dict[str, str | None]] = []
        self.external: list[str] = []
        self.tags: set[str] = set()
        self.doctype = False

    def handle_decl(self, decl: str) -> None:
        self.doctype = decl.lower() == "doctype html"

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        attributes = dict(attrs)
        for name, value in attrs:
            if value and value.strip().lower().startswith(("http:", "https:", "//")):
                self.external.append(f"{tag} {name}={value}")
        if tag == "img":
            self.images.append(attributes)
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"unexpected </{tag}>, open: {self.stack[-3:]}")
            return
        self.stack.pop()


def _parse(text: str) -> _Checker:
    checker = _Checker()
    checker.feed(text)
    checker.close()
    return checker


@pytest.fixture(scope="module")
def demo_report():
    calls = []
    report = make_report(
        hexdesign.example_problem("demo"), progress=lambda d, k, n: calls.append((d, k, n))
    )
    return report, calls


def test_the_report_is_valid_self_contained_html_with_every_figure(demo_report, tmp_path):
    report, _ = demo_report
    written = write_report(report, tmp_path / "out" / "deeper")
    assert written[0].name == "report.html"
    text = written[0].read_text(encoding="utf-8")
    page = _parse(text)
    assert page.doctype and not page.errors and not page.stack
    assert page.external == []
    assert not page.tags & {"script", "link", "iframe", "object"}
    names = [f.name for f in report.figures]
    assert names == ["regions", "design", "workspace", "robot", "figure3", "attribution"]
    assert len(page.images) == len(names)
    for img in page.images:
        src = img["src"] or ""
        assert src.startswith("data:image/png;base64,")
        assert img.get("alt")
    for fig in report.figures:
        png = (tmp_path / "out" / "deeper" / f"{fig.name}.png").read_bytes()
        svg = (tmp_path / "out" / "deeper" / f"{fig.name}.svg").read_text(encoding="utf-8")
        assert png.startswith(b"\x89PNG\r\n\x1a\n") and png == fig.png
        assert "<svg" in svg
    assert "Design to build:" in text and "verified" in text
    assert "hexdesign report: demo" in text
    # the design said for what it is, with units; the problem as tables, not JSON
    for fact in ("tolerance", "worst condition number", "singularity margin", "binding"):
        assert f'<td class="text">{fact}</td>' in text
    assert "72.11 mm" in text and "rho_max (mm)" in text and "stroke ratio" in text
    assert "<pre>" not in text
    # autoescaped: a problem name with markup is shown, not interpreted
    assert "<script" not in text


def test_the_report_escapes_what_the_problem_says(tmp_path):
    import dataclasses

    problem = dataclasses.replace(
        hexdesign.example_problem("demo"), name="<b>bold</b> & <script>x</script>"
    )
    report = make_report(problem)
    text = report.to_html()
    assert "&lt;script&gt;x&lt;/script&gt;" in text and "<script>" not in text


def test_report_json_holds_the_numbers(demo_report, tmp_path):
    report, _ = demo_report
    write_report(report, tmp_path)
    data = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    assert set(data) == {
        "hexdesign",
        "source",
        "problem",
        "regions",
        "design",
        "verification",
        "workspace",
        "attribution",
        "figures",
    }
    problem = hexdesign.example_problem("demo")
    assert hexdesign.parse_problem(data["problem"]) == hexdesign.parse_problem(
        hexdesign.problem_to_dict(problem)
    )
    regions = data["regions"]
    assert regions["inner"]["area"] <= regions["plain"]["area"] <= regions["outer"]["area"]
    assert len(regions["inner"]["legs"]) == 6 == len(regions["outer"]["legs"])
    assert 0 < regions["gap"]["hausdorff"] < 0.05
    assert data["design"]["verified"] and data["verification"]["valid"]
    lengths = data["verification"]["by_kind"]["length"]
    n_segments = sum(max(len(t.path) - 1, 1) for t in problem.trajectories)
    assert len(lengths) == 6 * n_segments
    assert all(r["min_length"] <= r["max_length"] and r["ok"] for r in lengths)
    # report.json counts as check --json does: trajectories and segments from 1
    assert data["hexdesign"]["report"] == 2
    assert {r["trajectory"] for r in lengths} == set(range(1, len(problem.trajectories) + 1))
    assert min(r["segment"] for r in lengths) == 1
    # one group of cuts per orientation (three), five levels each
    assert [len(g["cuts"]) for g in data["workspace"]] == [5, 5, 5]
    assert [g["trajectories"] for g in data["workspace"]] == [[1], [2], [3]]
    assert {f["name"] for f in data["figures"]} == {f.name for f in report.figures}
    shares = data["attribution"]["shares"]
    assert sum(r["share"] for r in shares) == pytest.approx(1.0)


def test_progress_is_reported_for_every_step(demo_report):
    _, calls = demo_report
    assert [c[0] for c in calls] == list(REPORT_STEPS)
    assert [c[1] for c in calls] == list(range(len(REPORT_STEPS)))
    assert {c[2] for c in calls} == {len(REPORT_STEPS)}


def test_an_empty_region_still_gives_a_report(tmp_path):
    report = make_report(hexdesign.example_problem("merlet-trajectory0"), tolerance=1e-3)
    assert [f.name for f in report.figures] == ["regions", "design", "figure3", "attribution"]
    write_report(report, tmp_path)
    data = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    assert data["design"]["found"] is False and data["verification"] is None
    assert data["workspace"] == [] and data["attribution"]["samples"] == 0
    assert data["regions"]["gap"]["hausdorff"] is None
    page = _parse((tmp_path / "report.html").read_text(encoding="utf-8"))
    assert not page.errors and len(page.images) == 4


def test_boundary_attribution_names_a_leg_at_every_sample():
    regions = hexdesign.allowable_region(hexdesign.example_problem("demo"))
    attribution = boundary_attribution(regions, samples=120)
    n = len(attribution.legs)
    assert 100 <= n <= 140 and attribution.points.shape == (n, 2)
    boundary = regions.common.boundary
    assert np.all(shapely.distance(boundary, shapely.points(attribution.points)) < 1e-9)
    assert set(attribution.legs) <= set(range(7))
    # each sample is on its leg's region boundary (or the window edge, leg 0)
    assert np.all(attribution.distances <= 1e-9 * regions.window.size)
    window_edge = [j for j, leg in enumerate(attribution.legs) if leg == 0]
    assert window_edge and all(0.0 in attribution.points[j] for j in window_edge)
    assert all(
        k == "length" for leg, k in zip(attribution.legs, attribution.kinds, strict=True) if leg
    )
    # the independent check agrees: the active constraint is of the nearest leg
    assert attribution.agreement is not None and attribution.agreement >= 0.95
    on_legs = np.array(attribution.legs) > 0
    assert np.all(np.abs(attribution.active_margin[on_legs]) <= 2 * regions.error_bound)
    assert {c for leg, c in zip(attribution.legs, attribution.constraints, strict=True) if leg} <= {
        "rho_min",
        "rho_max",
        "",
    }
    data = attribution.to_dict()
    assert data["samples"] == n and len(data["points"]) == n
    with pytest.raises(ValueError, match="samples"):
        boundary_attribution(regions, samples=0)


def test_verification_table_groups_by_kind():
    problem = hexdesign.example_problem("merlet-pyramid")
    choice = hexdesign.check_design(problem, 27.0, 2.0)
    table = verification_table(choice)
    assert set(table) == {"length", "joints"}
    faces = len(problem.legs[0].base_joint.pyramid)
    n_seg = 1
    assert len(table["length"]) == 6 * n_seg
    assert len(table["joints"]) == 6 * n_seg * faces
    row = table["joints"][0]
    assert set(row) == {
        "legs",
        "trajectory",
        "trajectory_name",
        "segment",
        "constraint",
        "quantity",
        "value",
        "limit",
        "margin",
        "ok",
    }
    assert row["constraint"].startswith("base pyramid face")


def test_plot_boundary_attribution_and_trajectory_regions():
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_boundary_attribution, plot_trajectory_regions

    regions = hexdesign.allowable_region(hexdesign.example_problem("demo"))
    attribution = boundary_attribution(regions, samples=60)
    fig, ax = plt.subplots()
    artists = plot_boundary_attribution(attribution, ax)
    scatters = [a for a in artists if type(a).__name__ == "PathCollection"]
    assert sum(len(s.get_offsets()) for s in scatters) == len(attribution.legs)
    labels = [s.get_label() for s in scatters]
    assert labels[0] == "window edge" and all(lab.startswith("leg ") for lab in labels[1:])
    plt.close(fig)

    problem = hexdesign.example_problem("demo")
    fig, ax = plt.subplots()
    artists = plot_trajectory_regions(problem, regions=regions, ax=ax)
    assert [a.get_label() for a in artists].count("one trajectory each") == 1
    assert "each of the 3 trajectories" in ax.get_title()
    grey = [a for a in artists if a.get_edgecolor()[:3] == (0.7, 0.7, 0.7)]
    assert len(grey) == 3  # one outline a trajectory (each region is one polygon here)
    plt.close(fig)


# --------------------------------------------------------------------------- CLI


def test_cli_report_writes_the_directory(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", T0, "--out", str(out), "--tolerance", "1e-3"]) == 0
    captured = capsys.readouterr()
    assert "no design" in captured.out and "wrote" in captured.out
    assert captured.err == ""  # no progress bar when stderr is not a terminal
    assert {p.name for p in out.iterdir()} >= {"report.html", "report.json", "figure3.png"}
    assert main(["report", T0, "--out", str(out), "--tolerance", "1e-3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["design"]["found"] is False


@pytest.mark.parametrize(
    "args",
    [
        ["no-such-file.yaml"],
        [DEMO, "--tolerance", "3"],
        [DEMO, "--leg", "9"],
        [str(Path(__file__).parents[1] / "bad" / "alpha_boolean.yaml")],
    ],
)
def test_cli_report_bad_input_writes_nothing(args, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["report", *args, "--out", str(out)]) == 2
    assert not out.exists()
    assert "hexdesign: error:" in capsys.readouterr().err


def test_cli_report_refuses_a_file_as_directory(tmp_path, capsys):
    target = tmp_path / "a-file"
    target.write_text("x")
    assert main(["report", DEMO, "--out", str(target)]) == 2
    assert target.read_text() == "x"
    assert main(["figures", "--out", str(target)]) == 2


def test_cli_figures_regenerates_the_documentation_figures(tmp_path, capsys):
    assert main(["figures", "--out", str(tmp_path / "images")]) == 0
    out = capsys.readouterr().out
    files = sorted(p.name for p in (tmp_path / "images").iterdir())
    assert files == sorted(
        [
            "demo-regions.png",
            "merlet-trajectory0-regions.png",
            "figure3-trajectory0.png",
            "figure4.png",
            "figure6.png",
            "figure7.png",
            "figure8.png",
            "demo-design.png",
            "demo-robot.png",
        ]
    )
    for name in files:
        assert (tmp_path / "images" / name).read_bytes().startswith(b"\x89PNG")
        assert name in out
    # every image the documentation shows comes from this command, except the
    # benchmark's scaling plot, which `python -m benchmarks` draws, and the explorer's
    # screenshots, which `python -m benchmarks.explore --screenshots` takes
    docs = Path(__file__).parents[2] / "docs"
    shown = set()
    for md in [*docs.glob("*.md"), docs.parent / "README.md"]:
        shown |= set(re.findall(r"images/([\w.-]+\.png)", md.read_text(encoding="utf-8")))
    shown = {name for name in shown if not name.startswith("explore-")}
    assert shown - {"scaling.png"} <= set(files), shown - set(files)
