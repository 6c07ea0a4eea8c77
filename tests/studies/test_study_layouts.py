"""The semi-regular 6-6 layout family and the actuator catalogue, against hand-built problems."""

from __future__ import annotations

import dataclasses

import pytest
from study_helpers import demo_mapping

import hexdesign
from hexdesign.studies import build_problem, parse_study, semi_regular_angles, variants


def same(a: hexdesign.Problem, b: hexdesign.Problem) -> bool:
    return dataclasses.replace(a, name="", source="") == dataclasses.replace(b, name="", source="")


def test_the_papers_spacing_gives_the_papers_angles() -> None:
    demo = hexdesign.example_problem("demo")
    alphas, betas = semi_regular_angles(10, 10, 0)
    assert alphas == tuple(leg.alpha for leg in demo.legs)
    assert betas == tuple(leg.beta for leg in demo.legs)


@pytest.mark.parametrize(
    ("which", "value", "alphas", "betas"),
    [
        ("base_separation", 20, (40, 140, 160, 260, 280, 20), (85, 95, 205, 215, 325, 335)),
        ("platform_separation", 30, (35, 145, 155, 265, 275, 25), (75, 105, 195, 225, 315, 345)),
        ("platform_offset", 40, (35, 145, 155, 265, 275, 25), (125, 135, 245, 255, 5, 15)),
    ],
)
def test_each_layout_parameter_against_a_hand_built_problem(which, value, alphas, betas) -> None:
    study = parse_study(
        {"problem": {"example": "demo"}, "parameters": {"x": {"layout": which, "values": [value]}}}
    )
    by_hand = demo_mapping()
    for leg, alpha, beta in zip(by_hand["legs"], alphas, betas, strict=True):
        leg["alpha"], leg["beta"] = float(alpha), float(beta)
    assert same(build_problem(study, {"x": float(value)}), hexdesign.parse_problem(by_hand))


def test_fixed_layout_values_and_a_path_that_overrides_them() -> None:
    study = parse_study(
        {
            "problem": {"example": "demo"},
            "layout": {"base_separation": 16, "platform_separation": 12, "platform_offset": 0},
            "parameters": {"a2": {"path": "legs[2].alpha", "values": [150]}},
        }
    )
    problem = build_problem(study, {"a2": 150.0})
    alphas, betas = semi_regular_angles(16, 12, 0)
    assert tuple(leg.alpha for leg in problem.legs) == (alphas[0], alphas[1], 150.0, *alphas[3:])
    assert tuple(leg.beta for leg in problem.legs) == betas


def test_the_catalogue_gives_each_actuators_strokes() -> None:
    study = parse_study(
        {
            "problem": {"example": "demo"},
            "parameters": {
                "z": {"path": "trajectories[*].path[*][2]", "shift": True, "values": [0, 1]}
            },
            "actuators": [
                {
                    "name": "A",
                    "retracted_length": 24,
                    "stroke": 28,
                    "peak_force": 500,
                    "peak_speed": 30,
                },
                {
                    "name": "B",
                    "retracted_length": 26,
                    "stroke": 30,
                    "peak_force": 900,
                    "peak_speed": 20,
                    "price": 99,
                },
            ],
        }
    )
    assert variants(study) == [
        {"z": 0.0, "actuator": "A"},
        {"z": 1.0, "actuator": "A"},
        {"z": 0.0, "actuator": "B"},
        {"z": 1.0, "actuator": "B"},
    ]
    by_hand = demo_mapping()
    for leg in by_hand["legs"]:
        leg["rho_min"], leg["rho_max"] = 26.0, 56.0
    assert same(build_problem(study, {"z": 0.0, "actuator": "B"}), hexdesign.parse_problem(by_hand))
    assert study.actuators[1].price == 99 and study.actuators[0].rho_max == 52
