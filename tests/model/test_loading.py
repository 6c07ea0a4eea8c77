"""Tests of hexdesign.model.loading: problem files in, frozen problems out, clear errors."""

from __future__ import annotations

import builtins
import dataclasses
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import hexdesign
from hexdesign.model import loading
from hexdesign.model.errors import ProblemError
from hexdesign.model.loading import (
    MAX_FILE_BYTES,
    example_names,
    example_problem,
    load_problem,
    parse_problem,
    problem_to_dict,
)
from hexdesign.model.problem import Cone, Interference, JointLimit, Problem, Window

TESTS = Path(__file__).parents[1]
DATA = TESTS / "data"
BAD = TESTS / "bad"
EXAMPLES = Path(hexdesign.__file__).parent / "examples"

ALPHA = [35, 145, 155, 265, 275, 25]
BETA = [85, 95, 205, 215, 325, 335]


def minimal(**extra: Any) -> dict[str, Any]:
    """The smallest valid mapping: one leg, one pose; ``extra`` keys added on top."""
    data: dict[str, Any] = {
        "legs": [{"alpha": 35, "beta": 85, "rho_min": 30, "rho_max": 40}],
        "trajectories": [{"path": [[0, 0, 20]]}],
    }
    data.update(extra)
    return data


def write(tmp_path: Path, text: str | bytes, name: str = "problem.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def without_source(problem: Problem) -> Problem:
    return dataclasses.replace(problem, source="<mapping>")


# ----------------------------------------------------------------------------
# Valid files
# ----------------------------------------------------------------------------


def test_examples_are_listed() -> None:
    names = example_names()
    assert {"merlet-trajectory0", "merlet-trajectory2", "merlet-both"} <= set(names)
    assert names == sorted(names)


@pytest.mark.parametrize("name", ["merlet-trajectory0", "merlet-trajectory2", "merlet-both"])
def test_merlet_examples_hold_the_appendix_data(name: str) -> None:
    problem = example_problem(name)
    assert [leg.alpha for leg in problem.legs] == ALPHA
    assert [leg.beta for leg in problem.legs] == BETA
    assert all(leg.rho_min == 30 and leg.rho_max == 40 for leg in problem.legs)
    assert problem.euler == "ZXZ"
    assert problem.source == f"hexdesign:examples/{name}.yaml"
    assert problem.joints.base is None and problem.interference is None


def test_merlet_trajectories() -> None:
    t0 = example_problem("merlet-trajectory0").trajectories
    t2 = example_problem("merlet-trajectory2").trajectories
    assert [(t.path, t.orientation) for t in t0] == [
        (((0.0, 0.0, 20.0), (10.0, 10.0, 20.0)), (0.0, 0.0, 0.0))
    ]
    assert [(t.path, t.orientation) for t in t2] == [
        (((5.0, 0.0, 20.0), (-10.0, 10.0, 20.0)), (0.0, 20.0, 0.0))
    ]
    both = example_problem("merlet-both")
    assert both.trajectories == t0 + t2
    assert both.legs == example_problem("merlet-trajectory0").legs


def test_unknown_example_lists_the_names() -> None:
    with pytest.raises(ProblemError, match=r"expected one of .*merlet-both.*got 'nope'"):
        example_problem("nope")


def test_paper_t0_is_a_copy_of_the_example() -> None:
    copy = load_problem(DATA / "paper_t0.yaml")
    assert without_source(copy) == without_source(example_problem("merlet-trajectory0"))


def test_tilted_and_degenerate_data() -> None:
    tilted = load_problem(DATA / "tilted.yaml")
    assert len(tilted.legs) == 6
    assert max(abs(t.orientation[1]) for t in tilted.trajectories) == 30
    assert sorted(len(t.path) for t in tilted.trajectories) == [1, 2, 4]
    degenerate = load_problem(DATA / "degenerate.yaml")
    assert sum(leg.alpha == leg.beta for leg in degenerate.legs) >= 1
    assert all(t.orientation == (0.0, 0.0, 0.0) for t in degenerate.trajectories)
    kinds = set()
    for t in degenerate.trajectories:
        (x1, y1, z1), (x2, y2, z2) = t.path
        if (x1, y1, z1) == (x2, y2, z2):
            kinds.add("zero-length")
        elif z1 == z2:
            kinds.add("horizontal")
        elif (x1, y1) == (x2, y2):
            kinds.add("vertical")
    assert kinds == {"zero-length", "horizontal", "vertical"}


VALID_FILES = sorted([*DATA.glob("*.yaml"), *EXAMPLES.glob("*.yaml")])
# The examples must be found (a wrong path here once emptied the list in silence).
assert {p.stem for p in EXAMPLES.glob("*.yaml")} >= {"demo", "merlet-both"}, EXAMPLES


@pytest.mark.parametrize("path", VALID_FILES, ids=lambda p: p.name)
def test_round_trip_through_the_mapping(path: Path) -> None:
    problem = load_problem(path)
    assert problem.source == str(path)
    data = problem_to_dict(problem)
    json.dumps(data, allow_nan=False)  # plain JSON: no tuples, no numpy, no NaN
    assert parse_problem(data) == without_source(problem)
    assert parse_problem(data, source="x").source == "x"


@pytest.mark.parametrize("path", VALID_FILES, ids=lambda p: p.name)
def test_round_trip_through_json_and_yaml_text(path: Path, tmp_path: Path) -> None:
    problem = without_source(load_problem(path))
    data = problem_to_dict(problem)
    as_json = load_problem(write(tmp_path, json.dumps(data, indent="\t"), "p.json"))
    as_yaml = load_problem(write(tmp_path, yaml.safe_dump(data), "p.yaml"))
    assert without_source(as_json) == problem
    assert without_source(as_yaml) == problem


def test_path_like_and_str_give_the_same_problem() -> None:
    path = DATA / "tilted.yaml"
    assert load_problem(path) == load_problem(str(path))


# ----------------------------------------------------------------------------
# Defaults, conversion and override resolution
# ----------------------------------------------------------------------------


def test_defaults() -> None:
    problem = parse_problem(minimal())
    assert problem.name == ""
    assert problem.euler == "ZXZ"
    assert problem.source == "<mapping>"
    assert problem.interference is None and problem.window is None
    assert problem.joints.base is None and problem.joints.platform is None
    (trajectory,) = problem.trajectories
    assert trajectory.name == "" and trajectory.orientation == (0.0, 0.0, 0.0)
    assert trajectory.path == ((0.0, 0.0, 20.0),)
    leg = problem.legs[0]
    assert leg.base_joint is None and leg.platform_joint is None


def test_numbers_become_floats_and_vectors_tuples() -> None:
    problem = parse_problem(
        minimal(trajectories=[{"path": ((0, 0, 20), [1.5, np.float64(2), np.int64(3)])}])
    )
    path = problem.trajectories[0].path
    assert path == ((0.0, 0.0, 20.0), (1.5, 2.0, 3.0))
    assert all(type(c) is float for point in path for c in point)
    assert type(problem.legs[0].alpha) is float
    assert isinstance(path, tuple) and isinstance(path[0], tuple)


def test_problem_is_frozen() -> None:
    problem = parse_problem(minimal())
    with pytest.raises(dataclasses.FrozenInstanceError):
        problem.name = "x"  # type: ignore[misc]


def test_any_number_of_legs() -> None:
    leg = {"alpha": 0, "beta": 0, "rho_min": 0, "rho_max": 1}
    assert len(parse_problem(minimal(legs=[leg] * 3)).legs) == 3


@pytest.mark.parametrize("euler", ["ZXZ", "zxz", "XYZ", "xyx", "ZYX"])
def test_euler_conventions_accepted(euler: str) -> None:
    assert parse_problem(minimal(euler=euler)).euler == euler


CONE = {"axis": [0, 0, 1], "half_angle": 40}
PYRAMID = [[0.9, 0, -0.4], [-0.9, 0, -0.4]]


def test_joint_limits_global_override_and_null() -> None:
    legs = [
        {"alpha": 0, "beta": 0, "rho_min": 30, "rho_max": 40},
        {
            "alpha": 120,
            "beta": 120,
            "rho_min": 30,
            "rho_max": 40,
            "base_joint": {"frame": "base", "pyramid": PYRAMID},
        },
        {"alpha": 240, "beta": 240, "rho_min": 30, "rho_max": 40, "base_joint": None},
        {
            "alpha": 300,
            "beta": 300,
            "rho_min": 30,
            "rho_max": 40,
            "platform_joint": {"frame": "platform", "cone": {"axis": [1, 0, 0], "half_angle": 90}},
        },
    ]
    joints = {"base": {"cone": CONE}, "platform": {"cone": {**CONE, "axis": [0, 0, -1]}}}
    problem = parse_problem(minimal(legs=legs, joints=joints))
    base = JointLimit(frame="radial", cone=Cone(axis=(0.0, 0.0, 1.0), half_angle=40.0))
    platform = JointLimit(frame="radial", cone=Cone(axis=(0.0, 0.0, -1.0), half_angle=40.0))
    assert problem.joints.base == base and problem.joints.platform == platform
    first, second, third, fourth = problem.legs
    assert (first.base_joint, first.platform_joint) == (base, platform)
    assert second.base_joint == JointLimit(
        frame="base", pyramid=((0.9, 0.0, -0.4), (-0.9, 0.0, -0.4))
    )
    assert second.platform_joint == platform
    assert third.base_joint is None and third.platform_joint == platform
    assert fourth.base_joint == base
    assert fourth.platform_joint == JointLimit(
        frame="platform", cone=Cone(axis=(1.0, 0.0, 0.0), half_angle=90.0)
    )
    assert parse_problem(problem_to_dict(problem)) == problem


def test_joint_limit_with_pyramid_and_cone() -> None:
    problem = parse_problem(minimal(joints={"base": {"pyramid": PYRAMID, "cone": CONE}}))
    limit = problem.legs[0].base_joint
    assert limit is not None and limit.pyramid is not None and limit.cone is not None


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (False, None),
        (None, None),
        (True, Interference(0.0)),
        ({}, Interference(0.0)),
        ({"link_diameter": 2}, Interference(2.0)),
        ({"link_diameter": 0}, Interference(0.0)),
    ],
)
def test_interference_forms(value: object, expected: Interference | None) -> None:
    assert parse_problem(minimal(interference=value)).interference == expected


def test_window() -> None:
    window = parse_problem(minimal(window={"R1": [0, 60], "r1": [-5, 50.5]})).window
    assert window == Window(R1=(0.0, 60.0), r1=(-5.0, 50.5))


def test_problem_to_dict_omits_absent_keys() -> None:
    data = problem_to_dict(parse_problem(minimal()))
    assert set(data) == {"euler", "legs", "trajectories"}
    assert data["legs"] == [{"alpha": 35.0, "beta": 85.0, "rho_min": 30.0, "rho_max": 40.0}]
    assert data["trajectories"] == [{"orientation": [0.0, 0.0, 0.0], "path": [[0.0, 0.0, 20.0]]}]


def test_problem_to_dict_writes_what_is_present() -> None:
    problem = parse_problem(
        minimal(
            name="robot",
            interference=True,
            window={"R1": [0, 1], "r1": [0, 2]},
            joints={"platform": {"cone": CONE}},
        )
    )
    data = problem_to_dict(problem)
    assert data["name"] == "robot"
    assert data["interference"] == {"link_diameter": 0.0}
    assert data["window"] == {"R1": [0.0, 1.0], "r1": [0.0, 2.0]}
    assert data["joints"] == {
        "platform": {"frame": "radial", "cone": {"axis": [0.0, 0.0, 1.0], "half_angle": 40.0}}
    }
    assert "platform_joint" not in data["legs"][0]  # same as the global limit
    assert parse_problem(data) == problem


def test_json_file_with_tabs_and_exponents(tmp_path: Path) -> None:
    text = (
        '{\n\t"name": "tab\\there",\n\t"legs": [{"alpha": 3.5e1, "beta": 85, "rho_min": 3E1,'
        ' "rho_max": 4.0e+1}],\n\t"trajectories": [{"path": [[0, 0, 2e1]]}]\n}\n'
    )
    problem = load_problem(write(tmp_path, text, "p.json"))
    assert problem.name == "tab\there"
    assert (problem.legs[0].alpha, problem.legs[0].rho_min, problem.legs[0].rho_max) == (
        35.0,
        30.0,
        40.0,
    )
    assert problem.trajectories[0].path == ((0.0, 0.0, 20.0),)


def test_utf8_bom_and_non_ascii_names(tmp_path: Path) -> None:
    text = "name: Plate-forme de Gough, écart 5°\n" + yaml.safe_dump(minimal())
    problem = load_problem(write(tmp_path, b"\xef\xbb\xbf" + text.encode()))
    assert problem.name == "Plate-forme de Gough, écart 5°"


# ----------------------------------------------------------------------------
# Errors: the corpus of malformed files
# ----------------------------------------------------------------------------

EXPECTED: dict[str, dict[str, Any]] = yaml.safe_load((BAD / "EXPECTED.yaml").read_text())


def test_every_bad_file_is_expected() -> None:
    files = {p.name for p in BAD.iterdir() if p.name != "EXPECTED.yaml"}
    assert files == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_file(name: str) -> None:
    expected = EXPECTED[name]
    path = BAD / name
    with pytest.raises(ProblemError) as info:
        load_problem(path)
    error = info.value
    assert error.location == expected["location"]
    assert error.line == expected["line"]
    assert re.search(expected["match"], error.message), error.message
    assert error.source == str(path)
    text = str(error)
    assert "\n" not in text and "pydantic" not in text and "Traceback" not in text
    where = f"{path}:{error.line}:{error.column}" if error.line is not None else str(path)
    assert text.startswith(where + ": ")
    if error.location:
        assert f": {error.location}: " in text


# ----------------------------------------------------------------------------
# Errors: files that cannot be read
# ----------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ProblemError, match="no such file") as info:
        load_problem(tmp_path / "absent.yaml")
    assert info.value.source == str(tmp_path / "absent.yaml")
    assert info.value.line is None and info.value.location == ""


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(ProblemError, match="expected a problem file, got a directory"):
        load_problem(tmp_path)


def test_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # chmod does not stop root, so make open() itself fail
    path = write(tmp_path, yaml.safe_dump(minimal()))
    real_open = builtins.open

    def refuse(file: Any, *args: Any, **kwargs: Any) -> Any:
        if str(file) == str(path):
            raise PermissionError(13, "Permission denied")
        return real_open(file, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", refuse)
    with pytest.raises(ProblemError, match="cannot read the file: Permission denied"):
        load_problem(path)


def test_binary_file(tmp_path: Path) -> None:
    path = write(tmp_path, b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "image.yaml")
    with pytest.raises(ProblemError, match=r"expected a UTF-8 text file, got binary data"):
        load_problem(path)


def test_nul_byte(tmp_path: Path) -> None:
    path = write(tmp_path, b"name: a\nlegs: \x00\n")
    with pytest.raises(ProblemError, match=r"binary data \(a NUL byte at offset 14\)") as info:
        load_problem(path)
    assert (info.value.line, info.value.column) == (2, 7)


def test_not_utf8(tmp_path: Path) -> None:
    path = write(tmp_path, "name: écart\n".encode("latin-1"))
    with pytest.raises(ProblemError, match="got the byte 0xe9 at offset 6") as info:
        load_problem(path)
    assert (info.value.line, info.value.column) == (1, 7)


def test_utf16_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, yaml.safe_dump(minimal()).encode("utf-16"))
    with pytest.raises(ProblemError, match="expected a UTF-8 text file"):
        load_problem(path)


def test_file_over_the_size_limit_is_refused_unread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "huge.yaml"
    with open(path, "wb") as stream:  # sparse: 50 MB that take no disk space
        stream.truncate(50 * 2**20)

    def no_open(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("the file was opened")

    monkeypatch.setattr(builtins, "open", no_open)
    with pytest.raises(ProblemError, match=r"expected a file of at most 16 MiB, got 50\.0 MiB"):
        load_problem(path)


def test_size_limit_holds_when_the_size_is_unknown(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A stream (a pipe, /dev/zero) reports no size: the read itself stops at the limit.
    monkeypatch.setattr(loading, "MAX_FILE_BYTES", 100)
    path = write(tmp_path, "# " + "x" * 200 + "\n")
    with pytest.raises(ProblemError, match="at most 0 MiB"):
        load_problem(path)
    assert MAX_FILE_BYTES == 16 * 2**20


def test_too_many_nodes(tmp_path: Path) -> None:
    n = loading.MAX_NODES // 4 + 1
    points = ",".join(["[1,2,3]"] * n)
    text = yaml.safe_dump(minimal()) + f"window: [{points}]\n"
    with pytest.raises(ProblemError, match="expected at most 1,000,000 YAML values") as info:
        load_problem(write(tmp_path, text))
    assert info.value.line is not None


# ----------------------------------------------------------------------------
# Errors: in-memory mappings (no line numbers)
# ----------------------------------------------------------------------------


def leg(**changes: Any) -> dict[str, Any]:
    return {"alpha": 35, "beta": 85, "rho_min": 30, "rho_max": 40, **changes}


@pytest.mark.parametrize(
    ("data", "location", "match"),
    [
        (minimal(legs=[leg(), leg(rho_min=50)]), "legs[1].rho_max", r"rho_max > rho_min = 50"),
        (minimal(legs=[leg(rho_min=-1)]), "legs[0].rho_min", r"length >= 0, got -1"),
        (minimal(legs=[leg(alpha="35")]), "legs[0].alpha", r"number, got string '35'"),
        (minimal(legs=[leg(alpha=True)]), "legs[0].alpha", r"number, got boolean true"),
        (minimal(legs=[leg(beta=None)]), "legs[0].beta", r"number, got null"),
        (minimal(legs=[leg(beta=math.nan)]), "legs[0].beta", r"finite number, got nan"),
        (minimal(legs=[leg(beta=math.inf)]), "legs[0].beta", r"finite number, got inf"),
        (minimal(legs=[leg(beta=1e12 + 1e6)]), "legs[0].beta", r"magnitude at most 1e12"),
        (minimal(legs=[leg(beta=-(10**400))]), "legs[0].beta", r"integer of about 401 digits"),
        (minimal(legs=[leg(beta=[1])]), "legs[0].beta", r"number, got a list of 1 item$"),
        (minimal(legs=[leg(gamma=1)]), "legs[0].gamma", r"unknown key 'gamma'; valid keys"),
        (minimal(legs=[{"alpha": 1}]), "legs[0].beta", r"missing required key 'beta'"),
        (minimal(legs=[{1: 2, **leg()}]), "legs[0]", r"keys that are strings, got integer 1"),
        (minimal(legs=["leg"]), "legs[0]", r"expected a mapping with keys alpha.*string 'leg'"),
        (minimal(legs=[]), "legs", r"at least one leg, got an empty list"),
        (minimal(legs=None), "legs", r"expected a list, got null"),
        (minimal(trajectories=[{}]), "trajectories[0].path", r"missing required key 'path'"),
        (
            minimal(trajectories=[{"path": [[0, 0, 1], [0, 0]]}]),
            "trajectories[0].path[1]",
            r"expected 3 coordinates \[x, y, z\], got 2",
        ),
        (
            minimal(trajectories=[{"path": [[0, 0, 1]], "orientation": "0 0 0"}]),
            "trajectories[0].orientation",
            r"list of 3 angles \[psi, theta, phi\], got string",
        ),
        (
            minimal(trajectories=[{"path": [[0, 0, 1]], "name": 3}]),
            "trajectories[0].name",
            r"expected a string, got integer 3",
        ),
        (minimal(euler="ZXY1"), "euler", r"got 'ZXY1'"),
        (minimal(euler="zXz"), "euler", r"all upper case .* or all lower case"),
        (minimal(euler="xxy"), "euler", r"no two consecutive equal"),
        (minimal(euler=3), "euler", r"expected a string, got integer 3"),
        (minimal(window={"R1": [0, 1], "r1": [1, 1]}), "window.r1", r"lo < hi, got \[1, 1\]"),
        (minimal(window={"R1": [0, 1]}), "window.r1", r"missing required key 'r1'"),
        (minimal(window=[0, 1]), "window", r"mapping with keys R1, r1; got a list of 2 items"),
        (minimal(interference="yes"), "interference", r"true, false or \{link_diameter: d\}"),
        (
            minimal(interference={"link_diameter": -1}),
            "interference.link_diameter",
            r"length >= 0",
        ),
        (minimal(interference={"diameter": 1}), "interference.diameter", r"valid keys: link_"),
        (minimal(joints={"base": {}}), "joints.base", r"at least one of 'pyramid', 'cone'"),
        (minimal(joints={"top": {}}), "joints.top", r"valid keys: base, platform"),
        (
            minimal(joints={"base": {"pyramid": [[0, 0, 0]]}}),
            "joints.base.pyramid[0]",
            r"non-zero vector",
        ),
        (minimal(joints={"base": {"pyramid": []}}), "joints.base.pyramid", r"one face normal"),
        (
            minimal(joints={"base": {"cone": {"axis": [0, 0, 0], "half_angle": 10}}}),
            "joints.base.cone.axis",
            r"non-zero vector",
        ),
        (
            minimal(joints={"base": {"cone": {"axis": [0, 0, 1], "half_angle": 90.5}}}),
            "joints.base.cone.half_angle",
            r"0 < half_angle <= 90 degrees, got 90.5",
        ),
        (
            minimal(joints={"base": {"cone": {"axis": [0, 0, 1], "half_angle": -3}}}),
            "joints.base.cone.half_angle",
            r"got -3",
        ),
        (
            minimal(joints={"base": {"frame": "platform", "cone": CONE}}),
            "joints.base.frame",
            r"'radial', 'base' \(the frame 'platform' is for platform joints\)",
        ),
        (
            minimal(joints={"platform": {"frame": "base", "cone": CONE}}),
            "joints.platform.frame",
            r"'radial', 'platform' \(the frame 'base' is for base joints\)",
        ),
        (
            minimal(legs=[leg(base_joint={"frame": "Radial", "cone": CONE})]),
            "legs[0].base_joint.frame",
            r"expected one of 'radial', 'base', got string 'Radial'",
        ),
        (
            minimal(legs=[leg(platform_joint={"cone": CONE, "pyramid": PYRAMID, "x": 1})]),
            "legs[0].platform_joint.x",
            r"valid keys: frame, pyramid, cone$",
        ),
        (minimal(extra=1), "extra", r"unknown key 'extra'; valid keys: name, euler, legs"),
        (minimal(name=["deep", [[[[[[[[[["junk"]]]]]]]]]]]), "name", r"got a list of 2 items"),
    ],
)
def test_mapping_errors(data: dict[str, Any], location: str, match: str) -> None:
    with pytest.raises(ProblemError, match=match) as info:
        parse_problem(data)
    assert info.value.location == location
    assert info.value.line is None and info.value.column is None
    assert str(info.value) == f"<mapping>: {location}: {info.value.message}"


def test_mapping_top_level_must_be_a_mapping() -> None:
    with pytest.raises(ProblemError, match="expected a mapping at the top level, got a list"):
        parse_problem([1, 2])  # type: ignore[arg-type]


def test_misspelt_key_is_reported_before_the_missing_one() -> None:
    data = {"legs": [leg()], "trajectory": [{"path": [[0, 0, 1]]}]}
    with pytest.raises(ProblemError, match=r"did you mean 'trajectories'\?") as info:
        parse_problem(data)
    assert info.value.location == "trajectory"


def test_first_error_in_the_file_is_reported(tmp_path: Path) -> None:
    text = (
        "legs:\n"
        "  - {alpha: 35, beta: 85, rho_min: 30, rho_max: 40}\n"
        "  - {alpha: 35, beta: '85', rho_min: 30, rho_max: 40}\n"
        "trajectories:\n"
        "  - path: [[0, 0]]\n"
        "euler: ZZZ\n"
    )
    with pytest.raises(ProblemError) as info:
        load_problem(write(tmp_path, text))
    assert (info.value.location, info.value.line, info.value.column) == ("legs[1].beta", 3, 23)


def test_error_points_at_the_nearest_existing_parent(tmp_path: Path) -> None:
    text = "legs:\n  - alpha: 35\n    beta: 85\n" + yaml.safe_dump(
        {"trajectories": [{"path": [[0, 0, 1]]}]}
    )
    with pytest.raises(ProblemError, match="missing required key 'rho_min'") as info:
        load_problem(write(tmp_path, text))
    assert (info.value.location, info.value.line, info.value.column) == ("legs[0].rho_min", 2, 5)


def test_unknown_key_points_at_the_key(tmp_path: Path) -> None:
    text = yaml.safe_dump(minimal()) + "window:\n  R1: [0, 1]\n  r1: [0, 1]\n  R2:\n    - 3\n"
    with pytest.raises(ProblemError, match="unknown key 'R2'") as info:
        load_problem(write(tmp_path, text))
    lines = text.splitlines()
    assert lines[info.value.line - 1].strip() == "R2:"  # type: ignore[operator]


# ----------------------------------------------------------------------------
# Properties
# ----------------------------------------------------------------------------

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
vector = st.tuples(finite, finite, finite)
nonzero = vector.filter(lambda v: math.hypot(*v) > 0)
limit = st.builds(
    lambda frame, pyramid, cone: {
        "frame": frame,
        **({"pyramid": pyramid} if pyramid else {}),
        # a limit needs a pyramid or a cone
        **({"cone": cone or CONE} if cone or not pyramid else {}),
    },
    st.sampled_from(["radial", "base"]),
    st.lists(nonzero, max_size=4),
    st.none()
    | st.builds(
        lambda axis, angle: {"axis": axis, "half_angle": angle},
        nonzero,
        st.floats(min_value=1e-3, max_value=90),
    ),
)


@st.composite
def problems(draw: st.DrawFn) -> dict[str, Any]:
    legs = []
    for _ in range(draw(st.integers(1, 6))):
        rho_min = draw(st.floats(0, 100))
        entry: dict[str, Any] = {
            "alpha": draw(finite),
            "beta": draw(finite),
            "rho_min": rho_min,
            "rho_max": rho_min + draw(st.floats(1e-3, 100)),
        }
        if draw(st.booleans()):
            entry["base_joint"] = draw(st.none() | limit)
        legs.append(entry)
    trajectories = [
        {
            "name": draw(st.text(max_size=5)),
            "orientation": draw(vector),
            "path": draw(st.lists(vector, min_size=1, max_size=4)),
        }
        for _ in range(draw(st.integers(1, 3)))
    ]
    data: dict[str, Any] = {"legs": legs, "trajectories": trajectories}
    if draw(st.booleans()):
        data["joints"] = {"base": draw(limit)}
    if draw(st.booleans()):
        data["interference"] = draw(st.booleans())
    return data


@settings(max_examples=60, deadline=None)
@given(problems())
def test_round_trip_property(data: dict[str, Any]) -> None:
    problem = parse_problem(data)
    again = problem_to_dict(problem)
    assert parse_problem(again) == problem
    assert problem_to_dict(parse_problem(json.loads(json.dumps(again)))) == again


# ----------------------------------------------------------------------------
# The documentation
# ----------------------------------------------------------------------------

DOC = TESTS.parent / "docs" / "problem-format.md"


def test_documented_example_loads(tmp_path: Path) -> None:
    blocks = re.findall(r"```yaml\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    assert blocks
    for block in blocks:
        problem = load_problem(write(tmp_path, block))
        assert len(problem.legs) == 6
        assert problem.legs[4].base_joint is not None
        assert problem.legs[4].base_joint.frame == "base"
        assert problem.legs[5].platform_joint is None
        assert problem.joints.platform is not None
        assert problem.legs[0].platform_joint == problem.joints.platform
        assert problem.interference == Interference(1.5)


def test_documented_error_messages_are_current() -> None:
    text = DOC.read_text(encoding="utf-8")
    for name in ["rho_min_ge_max.yaml", "unknown_leg_key.yaml", "point_two_coordinates.yaml"]:
        with pytest.raises(ProblemError) as info:
            load_problem(BAD / name)
        shown = str(info.value).replace(str(BAD / name), name)
        assert shown in text
