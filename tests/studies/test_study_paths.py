"""Parameter paths: every form, on plain mappings and against hand-built problems."""

from __future__ import annotations

import copy
import dataclasses

import pytest
from study_helpers import demo_mapping

import hexdesign
from hexdesign.studies import (
    PathError,
    build_problem,
    format_path,
    locations,
    parse_path,
    parse_study,
    set_value,
)
from hexdesign.studies.paths import ANY


def same(a: hexdesign.Problem, b: hexdesign.Problem) -> bool:
    return dataclasses.replace(a, name="", source="") == dataclasses.replace(b, name="", source="")


@pytest.mark.parametrize(
    ("text", "steps"),
    [
        ("legs[*].rho_max", ("legs", ANY, "rho_max")),
        ("legs[2].alpha", ("legs", 2, "alpha")),
        ("joints.platform.cone.half_angle", ("joints", "platform", "cone", "half_angle")),
        ("trajectories[*].path[*][2]", ("trajectories", ANY, "path", ANY, 2)),
        ("workspaces[0].rotation.x", ("workspaces", 0, "rotation", "x")),
        ("legs[-1].beta", ("legs", -1, "beta")),
    ],
)
def test_paths_parse_and_format_back(text: str, steps: tuple) -> None:
    assert parse_path(text) == steps
    assert format_path(parse_path(text)) == text


@pytest.mark.parametrize(
    "text", ["", "legs[", "legs[two].alpha", "legs..alpha", ".legs", "legs.", "2legs", "legs[*]x"]
)
def test_malformed_paths_are_refused(text: str) -> None:
    with pytest.raises(ValueError, match="expected a path such as"):
        parse_path(text)


def study_problem(path: str, value: float, *, shift: bool = False, base: dict | None = None):
    spec = {
        "problem": base or {"example": "demo"},
        "parameters": {"p": {"path": path, "values": [value], "shift": shift}},
    }
    study = parse_study(spec)
    return build_problem(study, {"p": value})


def test_every_leg_path_sets_every_leg() -> None:
    by_hand = demo_mapping()
    for leg in by_hand["legs"]:
        leg["rho_max"] = 653.5  # mm, over the demo's rho_min
    assert same(study_problem("legs[*].rho_max", 653.5), hexdesign.parse_problem(by_hand))


def test_indexed_leg_path_is_0_based() -> None:
    by_hand = demo_mapping()
    by_hand["legs"][2]["alpha"] = 150.0  # the third leg
    assert same(study_problem("legs[2].alpha", 150.0), hexdesign.parse_problem(by_hand))
    by_hand = demo_mapping()
    by_hand["legs"][5]["beta"] = 340.0
    assert same(study_problem("legs[-1].beta", 340.0), hexdesign.parse_problem(by_hand))


def test_global_joint_path_changes_the_legs_that_inherit_it() -> None:
    base = hexdesign.problem_to_dict(hexdesign.example_problem("spherical-robot"))
    problem = study_problem("joints.platform.cone.half_angle", 25.0, base=base)
    by_hand = copy.deepcopy(base)
    by_hand["joints"]["platform"]["cone"]["half_angle"] = 25.0
    expected = hexdesign.parse_problem(by_hand)
    assert same(problem, expected)
    # legs 1, 3, 5 inherit the global limit, legs 2, 4, 6 override it
    angles = [leg.platform_joint.cone.half_angle for leg in problem.legs]
    assert angles == [25.0, 30.0, 25.0, 30.0, 25.0, 30.0]


def test_shift_of_every_z_moves_every_path_point() -> None:
    by_hand = demo_mapping()
    for trajectory in by_hand["trajectories"]:
        trajectory["path"] = [[x, y, z + 3.0] for x, y, z in trajectory["path"]]
    problem = study_problem("trajectories[*].path[*][2]", 3.0, shift=True)
    assert same(problem, hexdesign.parse_problem(by_hand))
    demo = hexdesign.example_problem("demo")
    assert problem.trajectories[2].path == tuple(
        (x, y, z + 3.0) for x, y, z in demo.trajectories[2].path
    )


def test_window_path_reaches_nested_lists() -> None:
    base = demo_mapping()
    base["window"] = {"R1": [0.0, 60.0], "r1": [0.0, 60.0]}
    problem = study_problem("window.R1[1]", 45.0, base=base)
    assert problem.window == hexdesign.Window(R1=(0.0, 45.0), r1=(0.0, 60.0))


def test_paths_are_generic_over_the_mapping() -> None:
    # workspaces are not in the problem format yet: the machinery does not care
    data = {"workspaces": [{"rotation": {"x": 5, "y": 0}}, {"rotation": {"x": 7}}]}
    set_value(data, parse_path("workspaces[0].rotation.x"), 12.5)
    assert data["workspaces"][0]["rotation"] == {"x": 12.5, "y": 0}
    set_value(data, parse_path("workspaces[*].rotation.x"), 1.0, shift=True)
    assert [w["rotation"]["x"] for w in data["workspaces"]] == [13.5, 8.0]
    assert locations(data, parse_path("workspaces[*].rotation.x")) == [
        ("workspaces", 0, "rotation", "x"),
        ("workspaces", 1, "rotation", "x"),
    ]


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ("legs[6].alpha", r"legs: no item \[6\] \(the list has 6 items\)"),
        ("legs[*].gamma", r"legs\[0\]: no key 'gamma' \(keys: alpha, beta, rho_max, rho_min\)"),
        ("joints.platform.cone.half_angle", r"the problem: no key 'joints'"),
        ("legs[0]", r"legs\[0\]: expected a number, got a mapping"),
        ("name", r"name: expected a number, got string"),
        ("legs[0].alpha.x", r"legs\[0\].alpha: expected a mapping with key 'x', got a float"),
        ("legs.alpha", r"legs: expected a mapping with key 'alpha', got a list of 6 items"),
        ("euler[0]", r"euler: expected a list, got string"),
    ],
)
def test_paths_that_lead_nowhere_say_where_they_stop(path: str, message: str) -> None:
    data = demo_mapping()
    with pytest.raises(PathError, match=message):
        locations(data, parse_path(path))
