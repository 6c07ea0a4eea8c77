"""The command line with a user's files at stake (issue 15): outputs never on inputs or
on each other, standard input, BOM CSV files, streamed --designs, radii refused."""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest

from hexdesign.cli import main
from hexdesign.cli.common import UsageError, check_outputs

DATA = Path(__file__).parents[1] / "data"


@pytest.fixture
def base(tmp_path: Path) -> Path:
    path = tmp_path / "base.yaml"
    shutil.copy(DATA / "base.yaml", path)
    return path


def test_output_on_the_input_is_refused(base: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = base.read_bytes()
    assert main(["region", str(base), "--geojson", str(base)]) == 2
    assert "it is the input" in capsys.readouterr().err
    assert base.read_bytes() == before


def test_output_on_the_input_through_a_symlink_or_hard_link(base: Path) -> None:
    link = base.parent / "link.geojson"
    link.symlink_to(base)
    hard = base.parent / "hard.geojson"
    os.link(base, hard)
    for out in (link, hard):
        assert main(["region", str(base), "--geojson", str(out)]) == 2
    assert base.read_bytes() == (DATA / "base.yaml").read_bytes()


def test_two_outputs_on_one_path_are_refused(
    base: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = base.parent / "r.png"
    assert main(["optimize", str(base), "--criterion", "dexterity", "--plot", str(out),
                 "--geojson", str(out)]) == 2  # fmt: skip
    assert "the same file as --plot" in capsys.readouterr().err
    assert not out.exists()


def test_every_writing_command_checks_before_computing(base: Path) -> None:
    inside = base.parent / "base.yaml"
    assert main(["figure3", str(base), "--out", str(inside)]) == 2
    assert main(["report", str(base), "--out", str(base.parent)]) == 2  # holds the input
    (base.parent / "f").write_text("")
    assert main(["demo", "--out", str(base.parent / "f" / "sub")]) == 2
    assert main(["figures", "--out", str(base.parent / "f")]) == 2
    assert base.read_bytes() == (DATA / "base.yaml").read_bytes()


def test_check_outputs_folder_rules(tmp_path: Path) -> None:
    (tmp_path / "mine.txt").write_text("")
    with pytest.raises(UsageError, match="--out: cannot write the folder"):
        check_outputs(dirs={"--out": str(tmp_path)})
    check_outputs(folders={"--out": str(tmp_path)})  # files added one by one: fine


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node needs root")
def test_geojson_to_a_device_keeps_the_device(base: Path) -> None:
    node = base.parent / "null"
    os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    assert main(["region", str(base), "--geojson", str(node)]) == 0
    assert stat.S_ISCHR(os.lstat(node).st_mode)


def test_geojson_to_a_symlink_writes_its_target(base: Path) -> None:
    target = base.parent / "t.geojson"
    link = base.parent / "l.geojson"
    link.symlink_to(target)
    assert main(["region", str(base), "--geojson", str(link)]) == 0
    assert link.is_symlink() and json.loads(target.read_text())["type"] == "FeatureCollection"


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e308"])
def test_check_radius_out_of_range_is_a_usage_error(
    base: Path, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with _no_warnings():
        assert main(["check", str(base), f"--R1={value}", "--r1", "30"]) == 2
    err = capsys.readouterr().err
    assert "--R1: expected a finite number of magnitude at most 1e12" in err


class _no_warnings:
    """Any warning is an error inside (none may leak)."""

    def __enter__(self) -> None:
        import warnings

        self._catch = warnings.catch_warnings()
        self._catch.__enter__()
        warnings.simplefilter("error")

    def __exit__(self, *exc: object) -> None:
        self._catch.__exit__(*exc)


def test_designs_csv_with_a_bom(base: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(base), "--designs", str(DATA / "designs_bom.csv")]) == 1
    out = capsys.readouterr().out
    assert out.startswith("R1 = 30, r1 = 30: INVALID")


def _stdin(monkeypatch: pytest.MonkeyPatch, raw: bytes) -> None:
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(raw)))


def test_problem_from_stdin(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _stdin(monkeypatch, (DATA / "base.yaml").read_bytes())
    assert main(["check", "-", "--R1", "30", "--r1", "30"]) == 1
    assert "R1 = 30, r1 = 30: INVALID" in capsys.readouterr().out


def test_bad_problem_from_stdin_names_stdin(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _stdin(monkeypatch, b"legs: 3\n")
    assert main(["region", "-"]) == 2
    assert "<stdin>:1:7: legs: expected a list" in capsys.readouterr().err


def test_designs_from_stdin(
    base: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _stdin(monkeypatch, b"\xef\xbb\xbfr1,R1\n30,30\n9.4,37.5\n")
    assert main(["check", str(base), "--designs", "-", "--json"]) in (0, 1)
    payload = json.loads(capsys.readouterr().out)
    assert [(v["R1"], v["r1"]) for v in payload] == [(30.0, 30.0), (37.5, 9.4)]


def test_both_from_stdin_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    _stdin(monkeypatch, b"")
    assert main(["check", "-", "--designs", "-"]) == 2


def test_streamed_designs_match_one_by_one(
    base: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hexdesign import check_design, load_problem

    rng = np.random.default_rng(5)
    designs = rng.uniform(0, 60, size=(9000, 2))  # more than one chunk of STREAM_CHUNK
    csv = tmp_path / "d.csv"
    csv.write_text("R1,r1\n" + "".join(f"{x!r},{y!r}\n" for x, y in designs.tolist()))
    code = main(["check", str(base), "--designs", str(csv)])
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(designs)
    problem = load_problem(base)
    for k in (0, 4095, 4096, 8999):
        v = check_design(problem, *designs[k])
        state = "VALID" if v else "INVALID"
        assert (
            lines[k]
            == f"R1 = {v.R1:.6g}, r1 = {v.r1:.6g}: {state} (kinds checked: {', '.join(v.kinds)})"
        )
    assert code == (0 if all("INVALID" not in line for line in lines) else 1)


def test_bad_row_late_in_designs_prints_nothing(
    base: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    csv = tmp_path / "d.csv"
    csv.write_text("R1,r1\n" + "30,30\n" * 5000 + "30,abc\n")
    assert main(["check", str(base), "--designs", str(csv)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and f"{csv}:5002: expected two numbers" in captured.err


@pytest.mark.parametrize("name", ["tiny_cone_axis.yaml", "tiny_pyramid_normal.yaml"])
def test_tiny_directions_never_exit_3(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(DATA / name), "--R1", "30", "--r1", "30"]) in (0, 1)
    assert main(["region", str(DATA / name)]) == 0
    assert "internal error" not in capsys.readouterr().err


@pytest.mark.parametrize("name", ["octal_alpha.yaml", "merge_keys.yaml", "anchor_safe_dump.yaml"])
def test_files_as_tools_write_them_run(name: str) -> None:
    assert main(["region", str(DATA / name)]) == 0


def test_sexagesimal_is_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    bad = Path(__file__).parents[1] / "bad" / "sexagesimal_alpha.yaml"
    assert main(["region", str(bad)]) == 2
    assert f"{bad}:3:13: legs[0].alpha: expected a number" in capsys.readouterr().err


@pytest.mark.parametrize("redirect", ["pipe", "file"])
def test_geojson_to_dev_stdout(base: Path, tmp_path: Path, redirect: str) -> None:
    import subprocess
    import sys

    argv = [sys.executable, "-m", "hexdesign", "region", str(base), "--geojson", "/dev/stdout"]
    if redirect == "pipe":
        out = subprocess.run(argv, capture_output=True, text=True, timeout=300, check=False)
        assert out.returncode == 0, out.stderr
        text = out.stdout
    else:
        target = tmp_path / "all.txt"
        with open(target, "w") as fh:
            res = subprocess.run(
                argv, stdout=fh, stderr=subprocess.PIPE, text=True, timeout=300, check=False
            )
        assert res.returncode == 0, res.stderr
        text = target.read_text()
    assert text.startswith('{"type": "FeatureCollection"')
    assert "whole robot: area" in text  # the summary follows in the same stream
