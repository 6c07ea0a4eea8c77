"""Problems with motions that turn, shared by the motions and check tests."""

from __future__ import annotations

from typing import Any

from hexdesign.model.loading import parse_problem
from hexdesign.model.problem import Problem


def legs(rho_min: float = 30.0, rho_max: float = 46.0) -> list[dict[str, Any]]:
    out = []
    for k in range(3):
        for s in (-1, 1):
            out.append(
                {
                    "alpha": 120 * k + 15 * s,
                    "beta": 120 * k + 60 - 45 * s,
                    "rho_min": rho_min,
                    "rho_max": rho_max,
                }
            )
    return out


def workspace(**over: Any) -> dict[str, Any]:
    ws = {
        "name": "tilts",
        "centre": [0, 0, 38],
        "translation": {"x": [-1, 1], "z": [-2, 2]},
        "rotation": {"x": [-5, 5], "y": [-4, 4], "z": [-6, 6]},
        "pivot": [0, 0, 5],
    }
    ws.update(over)
    return ws


def lengths_problem(**extra: Any) -> Problem:
    data: dict[str, Any] = {"legs": legs(), "workspaces": [workspace()]}
    data.update(extra)
    return parse_problem(data)


def joints_problem() -> Problem:
    """Lengths, base cones and platform pyramids; a workspace and a reorienting segment."""
    return parse_problem(
        {
            "legs": legs(),
            "joints": {
                "base": {"cone": {"axis": [0, 0, 1], "half_angle": 40}},
                "platform": {
                    "frame": "platform",
                    "pyramid": [[1, 0, 1.1], [-1, 0, 1.1], [0, 1, 1.1], [0, -1, 1.1]],
                },
            },
            "workspaces": [workspace(translation={"z": [-1, 1]})],
            "trajectories": [
                {
                    "name": "turn",
                    "path": [[0, 0, 36], [2, 1, 40]],
                    "orientation": [[0, 0, 0], [30, 8, -30]],
                }
            ],
        }
    )
