"""The problem format of motions that turn: workspaces and per-point orientations."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hexdesign.model.errors import ProblemError
from hexdesign.model.loading import load_problem, parse_problem, problem_to_dict
from hexdesign.model.problem import Trajectory, Workspace

from . import bruteforce as bf

LEGS = [{"alpha": a, "beta": a + 40, "rho_min": 30, "rho_max": 45} for a in range(0, 360, 60)]


def problem(**extra: Any) -> dict[str, Any]:
    return {"legs": LEGS, **extra}


WS = {
    "name": "tilt range",
    "centre": [0, 0, 40],
    "translation": {"x": [-1, 1], "z": [-2, 2]},
    "rotation": {"x": [-5, 5], "y": [-2, 3]},
    "pivot": [0, 0, -10],
}


def test_workspace_is_read_with_defaults() -> None:
    p = parse_problem(problem(workspaces=[WS]))
    assert p.trajectories == ()
    (ws,) = p.workspaces
    assert ws == Workspace(
        centre=(0.0, 0.0, 40.0),
        translation=((-1.0, 1.0), (0.0, 0.0), (-2.0, 2.0)),
        rotation=((-5.0, 5.0), (-2.0, 3.0), (0.0, 0.0)),
        orientation=(0.0, 0.0, 0.0),
        pivot=(0.0, 0.0, -10.0),
        name="tilt range",
    )
    assert p.turns


def test_per_point_orientations() -> None:
    traj = {
        "path": [[0, 0, 40], [0, 0, 42], [1, 0, 42]],
        "orientation": [[0, 0, 0], [0, 5, 0], [0, 5, 0]],
    }
    p = parse_problem(problem(trajectories=[traj]))
    (t,) = p.trajectories
    assert t.orientation == (0.0, 0.0, 0.0)
    assert t.orientations == ((0.0, 0.0, 0.0), (0.0, 5.0, 0.0), (0.0, 5.0, 0.0))
    assert t.reorients and p.turns
    # The constant case keeps today's representation.
    c = parse_problem(problem(trajectories=[{"path": [[0, 0, 40]], "orientation": [1, 2, 3]}]))
    assert c.trajectories[0] == Trajectory(((0.0, 0.0, 40.0),), (1.0, 2.0, 3.0))
    assert not c.turns
    # A list of equal orientations does not turn.
    same = {"path": [[0, 0, 40], [0, 0, 42]], "orientation": [[0, 5, 0], [0, 5, 0]]}
    assert not parse_problem(problem(trajectories=[same])).turns


@pytest.mark.parametrize(
    "extra",
    [
        {"workspaces": [WS]},
        {"workspaces": [WS], "trajectories": []},
        {
            "workspaces": [WS, {"centre": [0, 0, 39]}],
            "trajectories": [
                {"path": [[0, 0, 40], [0, 1, 40]], "orientation": [[0, 0, 0], [0, 1, 0]]}
            ],
        },
    ],
)
def test_round_trip(extra: dict[str, Any]) -> None:
    p = parse_problem(problem(**extra))
    assert parse_problem(problem_to_dict(p)) == p


@pytest.mark.parametrize(
    ("extra", "location", "match"),
    [
        (
            {"workspaces": [{**WS, "rotation": {"x": [5, -5]}}]},
            "workspaces[0].rotation.x",
            "lo <= hi",
        ),
        (
            {"workspaces": [{**WS, "translation": {"y": [0, float("nan")]}}]},
            "workspaces[0].translation.y[1]",
            "finite",
        ),
        (
            {"workspaces": [{**WS, "pivot": [0, 0, "a"]}]},
            "workspaces[0].pivot[2]",
            "expected a number",
        ),
        ({"workspaces": [{**WS, "tilt": 1}]}, "workspaces[0].tilt", "unknown key"),
        (
            {"workspaces": [{**WS, "rotation": {"x": [0, 400]}}]},
            "workspaces[0].rotation",
            "at most 360",
        ),
        ({"workspaces": [{"name": "x"}]}, "workspaces[0].centre", "missing required key"),
        ({"workspaces": []}, "trajectories", "missing required key"),
        ({"workspaces": [], "trajectories": []}, "trajectories", "at least one trajectory"),
        (
            {"trajectories": [{"path": [[0, 0, 1], [0, 0, 2]], "orientation": [[0, 0, 0]]}]},
            "trajectories[0].orientation",
            r"one orientation per path point \(2\), got 1",
        ),
        (
            {
                "trajectories": [
                    {
                        "path": [[0, 0, 1], [0, 0, 2]],
                        "orientation": [[0, 0, 0], [0, float("inf"), 0]],
                    }
                ]
            },
            "trajectories[0].orientation",
            "point 1: expected a finite number",
        ),
        (
            {
                "trajectories": [
                    {"path": [[0, 0, 1], [0, 0, 2]], "orientation": [[0, 0, 0], [0, 0]]}
                ]
            },
            "trajectories[0].orientation",
            "point 1: expected 3 angles",
        ),
    ],
)
def test_bad_input(extra: dict[str, Any], location: str, match: str) -> None:
    with pytest.raises(ProblemError, match=match) as info:
        parse_problem(problem(**extra))
    assert info.value.location == location


def test_file_errors_name_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(
        "legs:\n"
        + "".join(
            f"  - {{alpha: {a}, beta: {a + 40}, rho_min: 30, rho_max: 45}}\n"
            for a in range(0, 360, 60)
        )
        + "workspaces:\n  - centre: [0, 0, 40]\n    rotation: {x: [3, -3]}\n"
    )
    with pytest.raises(ProblemError) as info:
        load_problem(path)
    assert info.value.line == 10
    assert f"{path}:10:" in str(info.value)


def test_the_worked_example_of_the_docs(tmp_path: Path) -> None:
    doc = (Path(__file__).parents[2] / "docs" / "problem-format.md").read_text(encoding="utf-8")
    block = doc.split("``` yaml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "worked.yaml"
    path.write_text(block)
    p = load_problem(path)
    assert p.turns and len(p.workspaces) == 1 and p.trajectories[0].reorients
    _, C = bf.workspace_poses(p, p.workspaces[0], np.array([0, 0, 0.05, 10, 0, 0]))
    assert np.allclose(C[0], [0, 0.191013, 1.816711], atol=1e-6)
