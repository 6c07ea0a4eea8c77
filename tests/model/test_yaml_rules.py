"""YAML as tools write it: anchors, aliases, merge keys, numbers as a person reads them,
directions of tiny norm, standard input, and problems written back (issue 15)."""

from __future__ import annotations

import io
import math
from pathlib import Path

import pytest
import yaml

from hexdesign import load_problem, save_problem
from hexdesign.model.errors import ProblemError
from hexdesign.model.loading import (
    MAX_DEPTH,
    dump_problem,
    example_names,
    example_problem,
    load_problem_stream,
    well_scaled,
)

DATA = Path(__file__).parents[1] / "data"


def _write(tmp_path: Path, text: str, name: str = "p.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_anchor_safe_dump_loads_as_written_out() -> None:
    # What yaml.safe_dump writes when one point list is used twice.
    problem = load_problem(DATA / "anchor_safe_dump.yaml")
    assert problem.trajectories[0].path[0] == (0.0, 0.0, 35.0)
    assert problem.trajectories[1].path[0] == (0.0, 0.0, 35.0)
    plain = yaml.safe_load((DATA / "anchor_safe_dump.yaml").read_text())
    assert problem.trajectories[1].path[1] == tuple(plain["trajectories"][1]["path"][1])


def test_merge_keys_load_with_overrides() -> None:
    problem = load_problem(DATA / "merge_keys.yaml")
    assert [leg.alpha for leg in problem.legs] == [20, 100, 140, 220, 260, 340]
    assert [leg.beta for leg in problem.legs] == [80, 160, 200, 280, 320, 40]
    assert all(leg.rho_min == 28 and leg.rho_max == 52 for leg in problem.legs)


def test_anchor_and_alias_of_a_leg() -> None:
    problem = load_problem(DATA / "anchor_and_alias.yaml")
    assert problem.legs[0] == problem.legs[1]


def test_octal_looking_alpha_is_decimal() -> None:
    problem = load_problem(DATA / "octal_alpha.yaml")
    assert problem.legs[0].alpha == 20.0  # never 16 (YAML 1.1 octal)


@pytest.mark.parametrize(
    ("text", "value"),
    [("020", 20), ("08", 8), ("1_000", 1000), ("0x1F", 31), ("0o17", 15), ("-020", -20),
     ("1e-3", 1e-3), ("2E3", 2000.0), (".5", 0.5), ("1.0e+2", 100.0)],
)  # fmt: skip
def test_numbers_as_a_person_reads_them(tmp_path: Path, text: str, value: float) -> None:
    path = _write(tmp_path, f"legs: [{{alpha: {text}, beta: 0, rho_min: 1, rho_max: 2e3}}]\n"
                  "trajectories: [{path: [[0, 0, 20]]}]\n")  # fmt: skip
    assert load_problem(path).legs[0].alpha == value


@pytest.mark.parametrize("text", ["1:30", "-1:30", "1:30.5", "190:20:30"])
def test_base_60_is_refused_with_its_place(tmp_path: Path, text: str) -> None:
    path = _write(tmp_path, f"legs: [{{alpha: {text}, beta: 0, rho_min: 1, rho_max: 2}}]\n"
                  "trajectories: [{path: [[0, 0, 20]]}]\n")  # fmt: skip
    with pytest.raises(ProblemError, match="base-60 numbers are not read") as info:
        load_problem(path)
    assert (info.value.line, info.value.location) == (1, "legs[0].alpha")


def test_base_60_name_stays_text(tmp_path: Path) -> None:
    path = _write(tmp_path, "name: 12:30\nlegs: [{alpha: 0, beta: 0, rho_min: 1, rho_max: 2}]\n"
                  "trajectories: [{name: 1:30, path: [[0, 0, 20]]}]\n")  # fmt: skip
    problem = load_problem(path)
    assert (problem.name, problem.trajectories[0].name) == ("12:30", "1:30")


def test_alias_bomb_is_refused_by_expanded_size(tmp_path: Path) -> None:
    lines = ["a: &a [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"{c}: &{c} [{', '.join([f'*{p}'] * 10)}]" for p, c in zip("abcdef", "bcdefg", strict=True)]  # fmt: skip
    with pytest.raises(ProblemError, match=r"with aliases expanded, got more \(an alias bomb\?\)"):
        load_problem(_write(tmp_path, "\n".join(lines) + "\n"))


def test_an_anchor_holder_is_still_a_key_of_the_schema(tmp_path: Path) -> None:
    text = ("p: &p [0, 0, 20]\nlegs: [{alpha: 0, beta: 0, rho_min: 1, rho_max: 40}]\n"
            "trajectories: [{path: [*p, *p, *p]}]\n")  # fmt: skip
    with pytest.raises(ProblemError, match="unknown key 'p'"):
        load_problem(_write(tmp_path, text))


def test_recursive_alias_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ProblemError, match="recursive alias") as info:
        load_problem(_write(tmp_path, "a: &a [1, *a]\n"))
    assert info.value.line == 1


def test_aliases_count_their_depth(tmp_path: Path) -> None:
    text = "a: &a " + "[" * (MAX_DEPTH - 2) + "1" + "]" * (MAX_DEPTH - 2) + "\nb: [[[[*a]]]]\n"
    with pytest.raises(ProblemError, match=r"nested at most .* with aliases expanded"):
        load_problem(_write(tmp_path, text))


def test_well_scaled_is_exact_and_keeps_direction() -> None:
    v = well_scaled([1e-200, 0.0, -3e-200])
    assert max(abs(c) for c in v) >= 0.5
    assert v[0] * -3e-200 == pytest.approx(v[2] * 1e-200, rel=1e-15)
    assert well_scaled([1.0, 2.0, 3.0]) == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("name", ["tiny_cone_axis.yaml", "tiny_pyramid_normal.yaml"])
def test_tiny_directions_are_handled(name: str) -> None:
    from hexdesign import allowable_region, check_design

    problem = load_problem(DATA / name)
    limit = problem.joints.base or problem.legs[0].base_joint
    assert limit is not None
    vectors = [limit.cone.axis] if limit.cone is not None else list(limit.pyramid or ())
    assert all(math.isfinite(sum(c * c for c in v)) and sum(c * c for c in v) > 0 for v in vectors)
    verdict = check_design(problem, 30.0, 30.0)
    assert all(math.isfinite(item.margin) for item in verdict.items)
    assert not allowable_region(problem).common.is_empty


def test_load_problem_stream_names_its_source() -> None:
    raw = (DATA / "base.yaml").read_bytes()
    assert load_problem_stream(io.BytesIO(raw)).legs == load_problem(DATA / "base.yaml").legs
    with pytest.raises(ProblemError, match=r"^<stdin>:2:1: invalid YAML"):
        load_problem_stream(io.BytesIO(b"legs: [\n"))


@pytest.mark.parametrize("name", example_names())
def test_save_problem_round_trips_examples(tmp_path: Path, name: str) -> None:
    problem = example_problem(name)
    out = tmp_path / f"{name}.yaml"
    save_problem(problem, out)
    again = load_problem(out)
    assert again == type(problem)(**{**problem.__dict__, "source": str(out)})


@pytest.mark.parametrize("path", sorted(DATA.glob("*.yaml")), ids=lambda p: p.name)
def test_save_problem_round_trips_test_data(tmp_path: Path, path: Path) -> None:
    problem = load_problem(path)
    out = tmp_path / "again.yaml"
    save_problem(problem, out)
    assert load_problem(out).__dict__ | {"source": ""} == problem.__dict__ | {"source": ""}


def test_dump_quotes_text_that_would_read_as_a_number() -> None:
    from dataclasses import replace

    problem = replace(example_problem("demo"), name="020")
    text = dump_problem(problem)
    assert "name: '020'" in text
