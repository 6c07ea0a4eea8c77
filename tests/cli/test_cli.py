"""The command line, run in-process through ``main([...])``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import shapely

import hexdesign
from hexdesign.cli import main

TESTS = Path(__file__).parents[1]
BAD = TESTS / "bad"
EXAMPLES = TESTS.parent / "src" / "hexdesign" / "examples"

DEMO = str(EXAMPLES / "demo.yaml")
T0 = str(EXAMPLES / "merlet-trajectory0.yaml")


def test_help_and_version(capsys):
    assert main(["--help"]) == 0
    assert "region" in capsys.readouterr().out
    assert main(["--version"]) == 0
    assert "hexdesign" in capsys.readouterr().out


def test_no_command_is_a_usage_error(capsys):
    assert main([]) == 2


def test_unknown_option_is_a_usage_error(capsys):
    assert main(["region", DEMO, "--frobnicate"]) == 2
    err = capsys.readouterr().err
    assert "unrecognized arguments" in err and "Traceback" not in err


def test_region_prints_a_summary_and_writes_geojson_and_plot(tmp_path, capsys):
    gj, png = tmp_path / "r.geojson", tmp_path / "r.png"
    assert main(["region", DEMO, "--geojson", str(gj), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "whole robot: area" in out and "leg 6" in out
    data = json.loads(gj.read_text())
    assert data["type"] == "FeatureCollection"
    props = [f["properties"] for f in data["features"]]
    common = [p for p in props if p["region"] == "allowable" and "leg" not in p]
    assert len(common) == 1 and not common[0]["empty"]
    assert sorted(p["leg"] for p in props if p["region"] == "allowable" and "leg" in p) == [
        1,
        2,
        3,
        4,
        5,
        6,
    ]
    assert any(p["region"] == "length" and "leg" not in p for p in props)
    assert all("bound" not in p for p in props)
    geom = shapely.geometry.shape(data["features"][0]["geometry"])
    assert geom.is_valid and geom.area == pytest.approx(common[0]["area"])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_region_json_summary_of_an_empty_robot(capsys):
    assert main(["region", T0, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["empty"] is True and s["bounds"] is None
    assert "leg" in s["empty_reason"]
    assert all(not leg["empty"] for leg in s["legs"])


def test_region_svg_plot(tmp_path):
    svg = tmp_path / "r.svg"
    assert main(["region", DEMO, "--plot", str(svg)]) == 0
    assert "<svg" in svg.read_text()


def test_bad_plot_suffix_writes_nothing(tmp_path, capsys):
    gj = tmp_path / "r.geojson"
    assert main(["region", DEMO, "--geojson", str(gj), "--plot", str(tmp_path / "r.txt")]) == 2
    assert not gj.exists()
    assert ".png" in capsys.readouterr().err


def test_bad_problem_file_exit_2_one_screen_no_traceback(tmp_path, capsys):
    gj = tmp_path / "r.geojson"
    assert main(["region", str(BAD / "rho_min_ge_max.yaml"), "--geojson", str(gj)]) == 2
    err = capsys.readouterr().err
    assert "rho_min_ge_max.yaml" in err and "legs[2].rho_max" in err
    assert "Traceback" not in err and len(err.splitlines()) <= 5
    assert not gj.exists()


def test_missing_file(capsys):
    assert main(["region", "/nonexistent/problem.yaml"]) == 2
    assert "problem.yaml" in capsys.readouterr().err


def test_debug_shows_a_traceback(capsys):
    assert main(["--debug", "region", str(BAD / "rho_min_ge_max.yaml")]) == 2
    assert "Traceback" in capsys.readouterr().err


def test_check_exit_codes(capsys):
    assert main(["check", DEMO, "--R1", "346.6", "--r1", "219.2"]) == 0
    assert "VALID" in capsys.readouterr().out
    assert main(["check", DEMO, "--R1", "20", "--r1", "10"]) == 1
    out = capsys.readouterr().out
    assert "INVALID" in out and "rho_min" in out and "lambda in" in out


def test_check_json_single(capsys):
    assert main(["check", DEMO, "--R1", "20", "--r1", "10", "--json"]) == 1
    v = json.loads(capsys.readouterr().out)
    assert v["R1"] == 20 and v["r1"] == 10 and v["valid"] is False and v["reasons"]


def test_check_designs_csv(tmp_path, capsys):
    csv = tmp_path / "d.csv"
    csv.write_text("R1,r1\n346.6,219.2\n20,10\n")
    assert main(["check", DEMO, "--designs", str(csv), "--json"]) == 1
    rows = json.loads(capsys.readouterr().out)
    assert [(r["R1"], r["r1"], r["valid"]) for r in rows] == [
        (346.6, 219.2, True),
        (20.0, 10.0, False),
    ]
    csv.write_text("R1,r1\n346.6,219.2\n")
    assert main(["check", DEMO, "--designs", str(csv)]) == 0


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("a,b\n1,2\n", "expected columns R1 and r1"),
        ("R1,r1\n1,x\n", ":2: expected two numbers"),
        ("R1,r1\n1,nan\n", "finite"),
        ("R1,r1\n", "no designs"),
    ],
)
def test_check_bad_csv(tmp_path, capsys, content, message):
    csv = tmp_path / "d.csv"
    csv.write_text(content)
    assert main(["check", DEMO, "--designs", str(csv)]) == 2
    assert message in capsys.readouterr().err


def test_check_needs_a_design(capsys):
    assert main(["check", DEMO]) == 2
    assert main(["check", DEMO, "--R1", "1", "--r1", "1", "--designs", "x.csv"]) == 2


def test_figure3(tmp_path, capsys):
    out = tmp_path / "f3.png"
    assert main(["figure3", T0, "--leg", "2", "--out", str(out)]) == 0
    assert out.stat().st_size > 1000
    assert main(["figure3", T0, "--leg", "9", "--out", str(out)]) == 2


def test_figure3_counts_trajectories_from_one_like_legs_and_segments(tmp_path, capsys):
    out = tmp_path / "f3.png"
    n = len(hexdesign.load_problem(DEMO).trajectories)
    assert n >= 2
    assert main(["figure3", DEMO, "--trajectory", str(n), "--out", str(out)]) == 0
    capsys.readouterr()
    for bad in ("0", str(n + 1)):
        assert main(["figure3", DEMO, "--trajectory", bad, "--out", str(out)]) == 2
        assert f"--trajectory: expected 1 to {n}, got {bad}" in capsys.readouterr().err


def test_demo_writes_its_outputs(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "whole robot: area" in text and "verified by check" in text
    assert (out / "regions.png").exists() and (out / "regions.geojson").exists()


def test_examples_listing_and_printing(capsys):
    assert main(["examples"]) == 0
    names = capsys.readouterr().out.split()
    assert "demo" in names and "merlet-trajectory0" in names
    assert main(["examples", "demo"]) == 0
    assert "legs:" in capsys.readouterr().out
    assert main(["examples", "nope"]) == 2


def test_help_starts_without_heavy_imports():
    code = (
        "import sys; from hexdesign.cli import main; main(['--help']); "
        "heavy = [m for m in ('numpy', 'scipy', 'shapely', 'matplotlib', 'pydantic') if m in sys.modules]; "
        "print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_console_script_runs(tmp_path):
    exe = Path(sys.executable).parent / "hexdesign"
    if not exe.exists():
        pytest.skip("console script not installed next to this interpreter")
    res = subprocess.run([str(exe), "check", DEMO, "--R1", "20", "--r1", "10"], capture_output=True)
    assert res.returncode == 1


def test_region_bounds_adds_inner_and_outer_features(tmp_path, capsys):
    gj = tmp_path / "b.geojson"
    assert main(["region", DEMO, "--bounds", "--json", "--geojson", str(gj)]) == 0
    summary = json.loads(capsys.readouterr().out)
    gap = summary["bounds_gap"]
    assert 0 < gap["inner_area"] <= summary["area"] <= gap["outer_area"]
    assert 0 < gap["hausdorff"] < 0.01 * max(summary["window"]["R1"][1], summary["window"]["r1"][1])
    feats = json.loads(gj.read_text())["features"]
    by_bound = {
        b: [f for f in feats if f["properties"].get("bound") == b] for b in ("inner", "outer")
    }
    plain = [f for f in feats if "bound" not in f["properties"]]
    assert len(by_bound["inner"]) == len(by_bound["outer"]) == len(plain)
    inner = shapely.geometry.shape(by_bound["inner"][0]["geometry"])
    outer = shapely.geometry.shape(by_bound["outer"][0]["geometry"])
    assert inner.difference(outer).area <= 1e-9


def test_check_reads_like_an_engineers_note(capsys):
    """Per-kind worst margins with units, names and 1-based numbers, failing positions."""
    assert main(["check", DEMO, "--R1", "200", "--r1", "250"]) == 1
    out = capsys.readouterr().out
    assert "R1 = 200 mm, r1 = 250 mm: INVALID" in out
    assert (
        "length: worst margin -12.45 mm: rho_min of leg 5 on trajectory 'turned lift' (segment 1)"
        in out
    )
    # the failing interval of the lift starts at its first point (0, 0, 370)
    assert "from (x, y, z) = (0, 0, 370) to (0, 0, 384.2)" in out and "lambda in [0, " in out
    assert "segment 0" not in out
    assert main(["check", DEMO, "--R1", "300", "--r1", "100", "-v", "--singularity"]) == 0
    out = capsys.readouterr().out
    assert "per leg and segment" in out and "singularity: worst margin" in out
    assert len([line for line in out.splitlines() if line.strip().startswith("length ")]) == 36
    assert main(["check", DEMO, "--R1", "200", "--r1", "250", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["units"] == "mm"
    assert {item["segment"] for item in data["items"]} == {1}
    assert {item["trajectory"] for item in data["items"]} == {1, 2, 3}
    failing = [item for item in data["items"] if item["failing"]]
    assert failing and failing[0]["failing_positions"][0][0] == [0.0, 0.0, 370.0]


def test_check_says_what_negative_radii_are(capsys):
    interference = str(EXAMPLES / "merlet-interference.yaml")
    assert main(["check", interference, "--R1", "-31.8", "--r1", "-8.2"]) == 0
    out = capsys.readouterr().out
    assert "VALID" in out and "Figure 7 convention" in out
    assert "R1 -> 31.8 with alpha + 180 and r1 -> 8.2 with beta + 180" in out


def test_a_reader_that_leaves_early_stops_it_quietly_with_141():
    """`hexdesign ... | head`: no "Broken pipe" error, the SIGPIPE exit code."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "hexdesign", "examples", "demo"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # before it writes anything: its first write meets EPIPE
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141
    assert err == ""


def test_a_closed_stream_without_a_descriptor_also_gives_141(monkeypatch):
    """In process, a stdout whose writes fail with EPIPE and that has no descriptor."""
    import io
    import sys

    class Closed(io.StringIO):
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", Closed())
    assert main(["examples", "demo"]) == 141


def test_a_bad_thread_count_is_a_usage_error(tmp_path, capsys, monkeypatch):
    """HEXDESIGN_THREADS that is not a whole number: one line naming it, exit 2, no file."""
    monkeypatch.setenv("HEXDESIGN_THREADS", "many")
    gj = tmp_path / "r.geojson"
    problem = str(EXAMPLES / "motion-base.yaml")
    assert main(["region", problem, "--tolerance", "0.01", "--geojson", str(gj)]) == 2
    err = capsys.readouterr().err
    assert "HEXDESIGN_THREADS='many'" in err and "Traceback" not in err
    assert not gj.exists()
