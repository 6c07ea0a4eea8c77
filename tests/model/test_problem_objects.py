"""Problems built from Python validate like a file, with the same messages (issue 15)."""

from __future__ import annotations

import math

import pytest

from hexdesign import Cone, Interference, JointLimit, Leg, Problem, Trajectory, Window
from hexdesign.model.errors import ProblemError
from hexdesign.model.loading import parse_problem

PATH = ((0.0, 0.0, 20.0),)


def _file_message(leg: dict[str, object]) -> str:
    with pytest.raises(ProblemError) as info:
        parse_problem({"legs": [leg], "trajectories": [{"path": [[0, 0, 20]]}]})
    return info.value.message


@pytest.mark.parametrize(
    ("fields", "where"),
    [
        ({"rho_min": 40.0, "rho_max": 30.0}, "Leg.rho_max"),
        ({"rho_min": 30.0, "rho_max": 30.0}, "Leg.rho_max"),
        ({"rho_min": -1.0, "rho_max": 30.0}, "Leg.rho_min"),
        ({"rho_min": 1.0, "rho_max": math.nan}, "Leg.rho_max"),
        ({"rho_min": 1.0, "rho_max": [30.0]}, "Leg.rho_max"),
        ({"rho_min": "1", "rho_max": 30.0}, "Leg.rho_min"),
        ({"rho_min": True, "rho_max": 30.0}, "Leg.rho_min"),
        ({"rho_min": 1.0, "rho_max": 1e13}, "Leg.rho_max"),
    ],
)
def test_leg_validates_like_a_file(fields: dict[str, object], where: str) -> None:
    with pytest.raises(ProblemError) as info:
        Leg(alpha=0.0, beta=0.0, **fields)  # type: ignore[arg-type]
    assert info.value.location == where
    assert info.value.source == "<python>"
    assert info.value.message == _file_message({"alpha": 0, "beta": 0, **fields})


def test_leg_numbers_become_floats() -> None:
    leg = Leg(1, 2, 3, 4)
    assert (leg.alpha, leg.rho_max) == (1.0, 4.0) and isinstance(leg.alpha, float)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"path": ()}, "expected at least one point, got an empty list"),
        ({"path": ((0, 0),)}, "expected 3 coordinates"),
        ({"path": ((0, 0, math.nan),)}, "expected a finite number, got nan"),
        ({"path": PATH, "orientation": (0, 0)}, "expected 3 angles"),
        ({"path": "abc"}, "expected a list, got string"),
        ({"path": PATH, "name": 3}, "expected a string"),
    ],
)
def test_trajectory_validates(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ProblemError, match=match):
        Trajectory(**kwargs)  # type: ignore[arg-type]


def test_trajectory_lists_become_tuples() -> None:
    t = Trajectory(path=[[0, 0, 20], [1, 0, 20]], orientation=[0, 5, 0])  # type: ignore[arg-type]
    assert t.path == ((0.0, 0.0, 20.0), (1.0, 0.0, 20.0)) and t.orientation == (0.0, 5.0, 0.0)
    hash(t)


def test_problem_validates() -> None:
    leg = Leg(0, 0, 30, 40)
    t = Trajectory(PATH)
    with pytest.raises(ProblemError, match="expected at least one leg"):
        Problem(legs=(), trajectories=(t,))
    with pytest.raises(ProblemError, match=r"Problem.legs\[0\]: expected a Leg"):
        Problem(legs=({"alpha": 0},), trajectories=(t,))  # type: ignore[arg-type]
    with pytest.raises(ProblemError, match="expected 3 axes"):
        Problem(legs=(leg,), trajectories=(t,), euler="ZZX")
    assert Problem(legs=[leg], trajectories=[t]).legs == (leg,)  # type: ignore[arg-type]


def test_small_objects_validate() -> None:
    with pytest.raises(ProblemError, match="expected 0 < half_angle <= 90"):
        Cone((0, 0, 1), 0)
    with pytest.raises(ProblemError, match="non-zero vector"):
        Cone((0, 0, 0), 10)
    assert Cone((1e-200, 0, 0), 10).axis[0] >= 0.5  # rescaled exactly, as in a file
    with pytest.raises(ProblemError, match="at least one of 'pyramid', 'cone'"):
        JointLimit()
    with pytest.raises(ProblemError, match="expected a length >= 0"):
        Interference(-1.0)
    with pytest.raises(ProblemError, match="lo < hi"):
        Window((1, 1), (0, 2))
