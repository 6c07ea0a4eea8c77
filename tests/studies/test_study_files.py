"""Study files: validation with file:line:col, and the CLI's exit 2 with nothing written."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import yaml

import hexdesign
from hexdesign.cli import main
from hexdesign.studies import StudyError, load_study

GOOD = """\
name: good
problem: {example: demo}
parameters:
  rho_max:
    path: legs[*].rho_max
    values: [48, 52]
"""

# (study text, line, column, a fragment of the message)
BAD = {
    "unknown key": (
        "name: x\nproblem: {example: demo}\nparamters: {}\n",
        3,
        1,
        "unknown key 'paramters'",
    ),
    "missing problem": ("name: x\n", 1, 1, "missing required key 'problem'"),
    "path not in the problem": (
        "problem: {example: demo}\nparameters:\n  a:\n    path: legs[7].alpha\n    values: [1]\n",
        4,
        11,
        "parameters.a.path: legs: no item [7] (the list has 6 items)",
    ),
    "malformed path": (
        "problem: {example: demo}\nparameters:\n  a: {path: 'legs[x]', values: [1]}\n",
        3,
        13,
        "expected a path such as",
    ),
    "value not a number": (
        "problem: {example: demo}\nparameters:\n  a:\n    path: legs[0].alpha\n    values: [1, two]\n",
        5,
        17,
        "parameters.a.values[1]: expected a number, got string 'two'",
    ),
    "both values and range": (
        "problem: {example: demo}\nparameters:\n  a:\n    path: legs[0].alpha\n    values: [1]\n    range: [0, 2]\n",
        4,
        5,
        "expected either 'values' or 'range', got both",
    ),
    "zip of unequal lists": (
        "problem: {example: demo}\nsampling: zip\nparameters:\n"
        "  a: {path: 'legs[0].alpha', values: [1, 2]}\n  b: {path: 'legs[0].beta', values: [1]}\n",
        5,
        6,
        "a zip needs lists of one length",
    ),
    "sobol without a range": (
        "problem: {example: demo}\nsampling: {method: sobol, n: 8}\nparameters:\n"
        "  a: {path: 'legs[0].alpha', values: [1, 2]}\n",
        4,
        6,
        "sobol samples need a 'range'",
    ),
    "grid of a bare range": (
        "problem: {example: demo}\nparameters:\n  a: {path: 'legs[0].alpha', range: [1, 2]}\n",
        3,
        6,
        "a grid needs 'values' or 'range' with 'steps'",
    ),
    "duplicate key": (
        "problem: {example: demo}\nname: a\nname: b\n",
        3,
        1,
        "expected each key once",
    ),
    "unknown example": ("problem: {example: nope}\n", 1, 20, "expected one of"),
    "inline problem error": (
        "problem:\n  legs:\n    - {alpha: 0, beta: 0, rho_min: 30, rho_max: 20}\n"
        "  trajectories: [{path: [[0, 0, 20]]}]\n",
        3,
        49,
        "problem.legs[0].rho_max: expected rho_max > rho_min = 30, got 20",
    ),
    "layout on 3 legs": (
        "problem:\n  legs:\n    - {alpha: 0, beta: 0, rho_min: 30, rho_max: 40}\n"
        "    - {alpha: 120, beta: 120, rho_min: 30, rho_max: 40}\n"
        "    - {alpha: 240, beta: 240, rho_min: 30, rho_max: 40}\n"
        "  trajectories: [{path: [[0, 0, 20]]}]\nlayout: {base_separation: 10}\n",
        7,
        9,
        "needs a problem of 6 legs, got 3",
    ),
    "reserved parameter name": (
        "problem: {example: demo}\nparameters:\n  tolerance: {path: 'legs[0].alpha', values: [1]}\n",
        3,
        3,
        "not a result column",
    ),
    "actuator without stroke": (
        "problem: {example: demo}\nactuators:\n"
        "  - {name: A, retracted_length: 20, peak_force: 1, peak_speed: 1}\n",
        3,
        5,
        "missing required key 'stroke'",
    ),
    "negative stroke": (
        "problem: {example: demo}\nactuators:\n"
        "  - {name: A, retracted_length: 20, stroke: -5, peak_force: 1, peak_speed: 1}\n",
        3,
        45,
        "actuators[0].stroke: expected a number > 0, got -5.0",
    ),
    "bad criterion": (
        "problem: {example: demo}\ncriterion: {name: speed}\n",
        2,
        19,
        "expected one of",
    ),
    "invalid YAML": ("problem: {example: demo\n", 2, 1, "invalid YAML"),
    "sexagesimal": ("problem: {example: demo}\ntolerance: 1:30\n", 2, 12, "expected a number"),
    "alias bomb": (
        "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
        + "".join(
            f"{n}: &{n} [{', '.join([f'*{p}'] * 10)}]\n"
            for p, n in zip("abcdefg", "bcdefgh", strict=True)
        )
        + "problem: {example: demo}\n",
        6,
        36,
        "alias bomb",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_study_files_name_file_line_and_column(tmp_path: Path, case: str) -> None:
    text, line, column, fragment = BAD[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(StudyError) as info:
        load_study(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}:{column}: "), message
    assert fragment in message


@pytest.mark.parametrize("case", ["unknown key", "path not in the problem", "zip of unequal lists"])
@pytest.mark.parametrize("command", ["study", "synthesize"])
def test_cli_exits_2_and_writes_nothing_on_a_bad_study(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str, command: str
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(BAD[case][0])
    out = tmp_path / "out"
    assert main([command, str(path), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hexdesign: error: {path}:{BAD[case][1]}:{BAD[case][2]}: ")
    assert err.count("\n") == 1  # one line
    assert not out.exists()


def test_missing_study_file_and_bad_problem_file(tmp_path: Path, capsys) -> None:
    assert main(["study", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "none.yaml: expected a study file, got no such file" in capsys.readouterr().err
    (tmp_path / "robot.yaml").write_text("legs: []\ntrajectories: [{path: [[0, 0, 1]]}]\n")
    (tmp_path / "s.yaml").write_text("problem: robot.yaml\n")
    assert main(["study", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'robot.yaml'}:1:7: legs: expected at least one leg" in err
    assert not (tmp_path / "o").exists()


def test_a_folder_of_another_study_is_refused_before_writing(tmp_path: Path, capsys) -> None:
    (tmp_path / "a.yaml").write_text(GOOD)
    (tmp_path / "b.yaml").write_text(GOOD.replace("[48, 52]", "[48, 53]"))
    out = tmp_path / "out"
    assert (
        main(
            ["study", str(tmp_path / "a.yaml"), "--out", str(out), "--workers", "1", "--no-report"]
        )
        == 0
    )
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["study", str(tmp_path / "b.yaml"), "--out", str(out), "--workers", "1"]) == 2
    assert "holds the results of another study" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--workers", "0"], "--workers: expected an integer >= 1"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "give one"),
        (["--chunk", "0"], "--chunk: expected an integer >= 1"),
    ],
)
def test_bad_options_exit_2(tmp_path: Path, capsys, args: list[str], fragment: str) -> None:
    (tmp_path / "a.yaml").write_text(GOOD)
    assert main(["study", str(tmp_path / "a.yaml"), "--out", str(tmp_path / "o"), *args]) == 2
    assert fragment in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_an_unreachable_scheduler_exits_2(tmp_path: Path, capsys) -> None:
    pytest.importorskip("distributed")
    import dask.config

    (tmp_path / "a.yaml").write_text(GOOD)
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        code = main(
            [
                "study",
                str(tmp_path / "a.yaml"),
                "--out",
                str(tmp_path / "o"),
                "--scheduler",
                "tcp://127.0.0.1:9",
            ]
        )
    assert code == 2
    assert "--scheduler tcp://127.0.0.1:9: cannot connect" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_without_the_study_extra_the_command_says_how_to_install_it(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = importlib.util.find_spec

    def find_spec(name: str, *args, **kwargs):
        return None if name in ("pandas", "pyarrow") else real(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    (tmp_path / "a.yaml").write_text(GOOD)
    assert main(["study", str(tmp_path / "a.yaml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "missing: pandas, pyarrow" in err and "pip install 'hexdesign[study]'" in err
    assert not (tmp_path / "o").exists()


def test_shipped_example_studies_load_and_are_not_problem_examples() -> None:
    import hexdesign

    folder = Path(hexdesign.__file__).parent / "examples" / "studies"
    files = sorted(folder.glob("*.yaml"))
    assert len(files) >= 3
    for file in files:
        assert load_study(file).size > 0
    assert not any(name.startswith("demo-") for name in hexdesign.example_names())


def test_the_library_says_how_to_install_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    import hexdesign

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a, **k: None if name == "pyarrow" else real(name, *a, **k),
    )
    with pytest.raises(ImportError, match=r"needs pyarrow: pip install 'hexdesign\[study\]'"):
        hexdesign.study({"problem": {"example": "demo"}}, executor="inline")


def test_study_files_are_read_as_problem_files(tmp_path: Path) -> None:
    """Anchors, merge keys, a byte-order mark and ``020`` read as in problem files (issue 15)."""
    demo = hexdesign.problem_to_dict(hexdesign.example_problem("demo"))
    first, *others = demo["legs"]
    rho_min, rho_max = first["rho_min"], int(first["rho_max"])
    legs = f"    - &leg {{alpha: {first['alpha']:g}, beta: {first['beta']:g}, "
    legs += f"rho_min: {rho_min:g}, rho_max: 0{rho_max}}}\n"
    legs += "".join(
        f"    - {{<<: *leg, alpha: {leg['alpha']:g}, beta: {leg['beta']:g}}}\n" for leg in others
    )
    trajectories = yaml.safe_dump(demo["trajectories"], default_flow_style=True, width=10**6)
    text = (
        f"\ufeffproblem:\n  legs:\n{legs}  trajectories: {trajectories}\n"
        f"parameters:\n  top: {{path: 'legs[*].rho_max', values: [0{rho_max}, {rho_max + 10}]}}\n"
    )
    path = tmp_path / "study.yaml"
    path.write_text(text, encoding="utf-8")
    study = load_study(path)
    assert [leg["rho_max"] for leg in study.problem["legs"]] == [rho_max] * 6  # 0650 is 650
    assert [leg["rho_min"] for leg in study.problem["legs"]] == [rho_min] * 6  # merged
    assert study.parameters[0].values == (rho_max, rho_max + 10)
