"""The study and synthesize commands, the figures and the HTML report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from study_helpers import small_study

import hexdesign
from hexdesign.cli import main
from hexdesign.studies import parse_study
from hexdesign.studies.evaluate import evaluate_variant
from hexdesign.studies.report import pareto_front, plot_heatmap


def write(tmp_path: Path, spec: dict) -> Path:
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def test_study_command_writes_table_figures_and_report(
    tmp_path: Path, capsys, inline_table
) -> None:
    spec = small_study(name="<script>alert(1)</script> & co")
    out = tmp_path / "out"
    assert main(["study", str(write(tmp_path, spec)), "--out", str(out), "--workers", "2"]) == 0
    stdout = capsys.readouterr().out
    assert "12 variants: 2 empty, 3 failed, 7 ok" in stdout
    assert f"wrote {out / 'results.parquet'}, {out / 'results.csv'}" in stdout
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), inline_table)
    html = (out / "report.html").read_text()
    assert "<script>alert(1)</script>" not in html  # autoescaped
    assert "&lt;script&gt;alert(1)&lt;/script&gt; &amp; co" in html
    assert html.count("data:image/png;base64,") == 2  # the two heat maps
    assert (out / "heatmap-tolerance.png").read_bytes()[:4] == b"\x89PNG"
    assert "ProblemError: variant: legs[0].rho_max" in html  # the failures' reasons
    best = inline_table.loc[inline_table["tolerance"].idxmax()]
    assert f"tolerance {best['tolerance']:.4g}" in stdout


def test_study_command_json_summary(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    code = main(
        [
            "study",
            str(write(tmp_path, small_study())),
            "--out",
            str(out),
            "--workers",
            "1",
            "--json",
            "--no-report",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["variants"] == 12 and summary["status"] == {"ok": 7, "failed": 3, "empty": 2}
    assert summary["files"] == [str(out / "results.parquet"), str(out / "results.csv")]
    assert not (out / "report.html").exists()


def test_heatmap_cells_are_the_best_over_the_other_parameters(inline_table) -> None:
    import matplotlib.pyplot as plt

    ax = plot_heatmap(inline_table, "rho_max", "lift", "tolerance")
    mesh = ax.collections[0]
    cells = np.ma.filled(mesh.get_array(), np.nan).reshape(3, 4)  # lifts x strokes
    expected = inline_table.pivot(index="lift", columns="rho_max", values="tolerance").to_numpy()
    np.testing.assert_array_equal(cells, expected)
    plt.close(ax.figure)


def test_pareto_front_is_the_set_of_undominated_rows() -> None:
    rng = np.random.default_rng(5)
    frame = pd.DataFrame({"tolerance": rng.random(60), "price": rng.random(60)})
    frame.loc[3, "tolerance"] = math.nan
    front = pareto_front(frame, "price")
    for i, row in frame.dropna().iterrows():
        beaten = (
            (frame["tolerance"] >= row["tolerance"])
            & (frame["price"] <= row["price"])
            & ((frame["tolerance"] > row["tolerance"]) | (frame["price"] < row["price"]))
        ).any()
        assert (i in front.index) == (not beaten)
    assert 3 not in front.index
    maxed = pareto_front(frame, "price", sense="max")
    assert maxed["price"].idxmax() == frame["price"].idxmax()


def test_catalogue_study_checks_force_and_speed(tmp_path: Path, capsys) -> None:
    folder = Path(hexdesign.__file__).parent / "examples" / "studies"
    out = tmp_path / "out"
    assert (
        main(["study", str(folder / "demo-actuators.yaml"), "--out", str(out), "--workers", "2"])
        == 0
    )
    table = pd.read_parquet(out / "results.parquet")
    study = hexdesign.studies.load_study(folder / "demo-actuators.yaml")
    assert len(table) == 12 and set(table["actuator"]) == {a.name for a in study.actuators}
    ok = table[table["status"] == "ok"]
    for row in ok.to_dict("records"):
        actuator = next(a for a in study.actuators if a.name == row["actuator"])
        problem = hexdesign.studies.build_problem(
            study, {"height": row["height"], "actuator": row["actuator"]}
        )
        assert {leg.rho_min for leg in problem.legs} == {actuator.retracted_length}
        assert {leg.rho_max for leg in problem.legs} == {
            actuator.retracted_length + actuator.stroke
        }
        index = hexdesign.performance(
            problem,
            row["R1"],
            row["r1"],
            load=study.load_case.load,
            actuator_speed=actuator.peak_speed,
            samples=9,
        )
        assert row["required_force"] == index.force.value == row["criterion"]
        assert row["force_ok"] == (index.force.value <= actuator.peak_force)
        assert row["speed_ok"] == (index.velocity.value >= study.load_case.speed)
        assert row["price"] == actuator.price
    assert (out / "pareto-price.png").exists() and (out / "pareto-criterion.png").exists()


def test_synthesize_beats_or_matches_its_own_rows_and_runs_on_a_pool(pool) -> None:
    spec = {
        "problem": {"example": "demo"},
        "parameters": {"rho_max": {"path": "legs[*].rho_max", "range": [600, 700], "steps": 3}},
    }
    study = parse_study(spec)
    grid = hexdesign.study(study, executor="inline")
    inline = hexdesign.synthesize(study, executor="inline", baseline=grid, maxiter=3, popsize=4)
    pooled = hexdesign.synthesize(study, executor=pool, baseline=grid, maxiter=3, popsize=4)
    assert pooled.variant == inline.variant and pooled.row == inline.row  # same search
    assert 600 <= inline.variant["rho_max"] <= 700 and inline.found
    again = evaluate_variant(study, -1, inline.variant)
    again.pop("variant")
    assert again == inline.row
    best_grid = grid["tolerance"].max()
    assert inline.margin == pytest.approx(inline.row["tolerance"] - best_grid, abs=0, rel=1e-15)
    assert inline.evaluations >= 4


def test_synthesize_command_writes_the_best_robot_and_its_report(tmp_path: Path, capsys) -> None:
    spec = {
        "name": "synth",
        "problem": {"example": "demo"},
        "parameters": {
            "rho_max": {"path": "legs[*].rho_max", "range": [620, 680], "steps": 2},
            "sep": {"layout": "base_separation", "values": [6, 10]},
        },
    }
    out = tmp_path / "out"
    args = ["synthesize", str(write(tmp_path, spec)), "--out", str(out), "--workers", "2"]
    assert main([*args, "--maxiter", "2", "--popsize", "3"]) == 0
    stdout = capsys.readouterr().out
    assert "best variant: rho_max = " in stdout and "margin over the best study variant" in stdout
    result = json.loads((out / "synthesis.json").read_text())
    assert result["found"] and 620 <= result["variant"]["rho_max"] <= 680
    assert result["variant"]["sep"] in (6.0, 10.0)
    best = hexdesign.load_problem(out / "best-problem.yaml")
    assert best.legs[0].rho_max == result["variant"]["rho_max"]
    assert (out / "best-report" / "report.html").exists()
    assert (out / "results.parquet").exists()  # the study it compares with
