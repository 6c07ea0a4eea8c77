"""Helpers of the study tests (imported by name: tests/ is not a package)."""

from __future__ import annotations

from typing import Any

import pytest

import hexdesign


def demo_mapping() -> dict[str, Any]:
    return hexdesign.problem_to_dict(hexdesign.example_problem("demo"))


def small_study(**extra: Any) -> dict[str, Any]:
    """12 variants of the demo: 4 strokes x 3 lifts, one of the strokes invalid (failed rows)."""
    spec: dict[str, Any] = {
        "name": "small",
        "problem": {"example": "demo"},
        "parameters": {
            "rho_max": {"path": "legs[*].rho_max", "values": [20.0, 45.0, 50.0, 55.0]},
            "lift": {"path": "trajectories[*].path[*][2]", "shift": True, "values": [-2, 0, 2]},
        },
    }
    spec.update(extra)
    return spec


def start_cluster() -> Any:
    distributed = pytest.importorskip("distributed")
    return distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=":0",
        silence_logs=50,
    )
