"""Helpers of the study tests (imported by name: tests/ is not a package)."""

from __future__ import annotations

from typing import Any

import pytest

import hexdesign


def demo_mapping() -> dict[str, Any]:
    return hexdesign.problem_to_dict(hexdesign.example_problem("demo"))


def demo_strokes() -> tuple[float, float]:
    """The demo's leg lengths ``(rho_min, rho_max)`` (mm, the same for every leg)."""
    leg = hexdesign.example_problem("demo").legs[0]
    return leg.rho_min, leg.rho_max


SMALL_RHO_MAX = (300.0, 530.0, 650.0, 700.0)
"""The small study's strokes (mm): under the demo's rho_min, tight, the demo's own, longer."""


def small_study(**extra: Any) -> dict[str, Any]:
    """12 variants of the demo: 4 strokes x 3 lifts (mm).

    rho_max 300 is under the demo's rho_min (3 failed rows), 530 leaves no
    buildable design but lifted 20 mm (2 empty rows), 650 is the demo itself.
    """
    rho_min, rho_max = demo_strokes()
    assert SMALL_RHO_MAX[0] < rho_min < SMALL_RHO_MAX[1] and SMALL_RHO_MAX[2] == rho_max
    spec: dict[str, Any] = {
        "name": "small",
        "problem": {"example": "demo"},
        "parameters": {
            "rho_max": {"path": "legs[*].rho_max", "values": list(SMALL_RHO_MAX)},
            "lift": {"path": "trajectories[*].path[*][2]", "shift": True, "values": [-20, 0, 20]},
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
