"""Performance indices against hand-computed values on a symmetric robot.

The robot is the "cubic" hexapod: its six legs are the six edges of a unit cube
that touch neither end of a vertical main diagonal. Base joints are the three
cube vertices next to the bottom vertex, platform joints the three next to the
top one: ``alpha`` and ``beta`` in pairs, ``R1 = r1 = sqrt(6)/3``, the platform
centre ``sqrt(3)/3`` above the base's, no rotation. The legs are mutually
orthogonal (two along each cube edge direction) and all have length 1. With the
characteristic length ``r1``, ``J_L^T J_L = [[2 I, K], [K^T, diag(1, 1, 3)]]``
with ``K = sqrt(2)/2 [[0, -1, 0], [1, 0, 0], [0, 0, 0]]``: its eigenvalues are
2, 3 and (3 +- sqrt(3))/2 twice, so the condition number is sqrt(3 + sqrt(3)).
A vertical weight ``m g`` is shared equally: ``u_z = 1/sqrt(3)`` on every leg,
so each pushes ``m g / (2 sqrt(3))``; a vertical translation at speed ``s`` asks
``s / sqrt(3)`` of every leg.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import hexdesign
from hexdesign.design.indices import (
    CRITERIA,
    Load,
    criterion_values,
    evaluate,
    performance,
    poses,
)
from hexdesign.model.problem import Leg, Problem, Trajectory

RHO0 = math.sqrt(6) / 3  # R1 = r1
HEIGHT = 1 / math.sqrt(3)
PAIRS = ((0, 60), (120, 60), (120, 180), (240, 180), (240, 300), (0, 300))


def cube_problem(step: tuple[float, float, float] = (0.0, 0.0, 1e-9)) -> Problem:
    legs = tuple(Leg(alpha=a, beta=b, rho_min=0.5, rho_max=2.0) for a, b in PAIRS)
    start = (0.0, 0.0, HEIGHT)
    end = tuple(s + d for s, d in zip(start, step, strict=True))
    return Problem(legs=legs, trajectories=(Trajectory((start, end), name="home"),))


def cube_frame_jacobian() -> np.ndarray:
    """The same robot written by hand in the cube's own frame: ``[u_i, (B_i - C) x u_i]``."""
    lower = np.eye(3)
    upper = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0.0, 1.0]])
    centre = np.full(3, 2 / 3)
    rows = []
    for i, j in ((0, 0), (0, 2), (1, 0), (1, 1), (2, 1), (2, 2)):
        u = upper[j] - lower[i]
        rows.append(np.r_[u, np.cross(upper[j] - centre, u)])
    return np.array(rows)


@pytest.fixture(scope="module")
def cube():
    return performance(
        cube_problem(),
        RHO0,
        RHO0,
        load=Load(mass=2.0, gravity=(0.0, 0.0, -9.81)),
        sensor_error=0.1,
        actuator_speed=3.0,
        samples=3,
    )


def test_hand_computed_dexterity(cube):
    assert cube.dexterity.value == pytest.approx(math.sqrt(3 + math.sqrt(3)), rel=1e-9)
    jl = cube_frame_jacobian()
    jl[:, 3:] /= RHO0
    sv = np.linalg.svd(jl, compute_uv=False)
    assert cube.dexterity.value == pytest.approx(sv[0] / sv[-1], rel=1e-9)
    assert cube.characteristic_length == pytest.approx(RHO0)


def test_characteristic_length_scales_the_rotations():
    problem = cube_problem()
    default = performance(problem, RHO0, RHO0, samples=3).dexterity.value
    same = performance(problem, RHO0, RHO0, characteristic_length=RHO0, samples=3)
    assert same.dexterity.value == pytest.approx(default, rel=1e-12)
    jl = cube_frame_jacobian()
    jl[:, 3:] /= 2.0
    sv = np.linalg.svd(jl, compute_uv=False)
    other = performance(problem, RHO0, RHO0, characteristic_length=2.0, samples=3)
    assert other.dexterity.value == pytest.approx(sv[0] / sv[-1], rel=1e-9)


def test_hand_computed_force(cube):
    assert cube.force.value == pytest.approx(2.0 * 9.81 / (2 * math.sqrt(3)), rel=1e-9)
    # Linear in the load; a load off-centre adds a torque, hence more force somewhere.
    heavier = performance(cube_problem(), RHO0, RHO0, load=Load(mass=6.0), samples=3)
    assert heavier.force.value == pytest.approx(3 * cube.force.value, rel=1e-9)
    off = performance(cube_problem(), RHO0, RHO0, load=Load(mass=2.0, com=(0.3, 0, 0)), samples=3)
    assert off.force.value > cube.force.value


def test_hand_computed_velocity(cube):
    assert cube.velocity is not None
    assert cube.velocity.value == pytest.approx(3.0 * math.sqrt(3), rel=1e-6)


def test_accuracy_is_the_exact_infinity_to_2_norm(cube):
    jinv = np.linalg.inv(cube_frame_jacobian())
    vertices = np.array(list(itertools.product((1.0, -1.0), repeat=6))) * 0.1
    position = max(np.linalg.norm(jinv[:3] @ v) for v in vertices)
    orientation = max(np.linalg.norm(jinv[3:] @ v) for v in vertices)
    assert position == pytest.approx(0.1 * 4 * math.sqrt(2) / 3, rel=1e-12)  # by hand
    assert orientation == pytest.approx(0.1 * math.sqrt(11), rel=1e-12)
    assert cube.accuracy.value == pytest.approx(position, rel=1e-9)
    assert cube.accuracy_orientation.value == pytest.approx(orientation, rel=1e-9)
    # All legs lengthened by e: the platform rises by sqrt(3) e, less than the worst case.
    assert np.linalg.norm(jinv[:3] @ np.full(6, 0.1)) == pytest.approx(0.1 * math.sqrt(3))
    assert cube.accuracy_axis.value <= cube.accuracy.value * (1 + 1e-12)


def test_accuracy_bounds_every_error_in_the_box():
    problem = hexdesign.example_problem("demo")
    e = np.array([0.01, 0.02, 0.01, 0.03, 0.01, 0.02])
    ind = performance(problem, 30.0, 10.0, sensor_error=e, samples=5)
    ps = poses(problem, samples=5)
    j = ind.accuracy.trajectory, ind.accuracy.segment, ind.accuracy.lam
    k = int(
        np.nonzero((ps.trajectory == j[0]) & (ps.segment == j[1]) & np.isclose(ps.lam, j[2]))[0][0]
    )
    s = ps.centre[k] + 10.0 * ps.platform[k] - 30.0 * ps.base
    u = s / np.linalg.norm(s, axis=-1, keepdims=True)
    jinv = np.linalg.inv(np.concatenate([u, np.cross(10.0 * ps.platform[k], u)], axis=-1))
    rng = np.random.default_rng(1)
    errors = rng.uniform(-1, 1, (2000, 6)) * e
    assert np.max(np.linalg.norm(errors @ jinv[:3].T, axis=-1)) <= ind.accuracy.value
    assert ind.to_dict()["sensor_error"] == pytest.approx(list(e))


def test_criterion_values_match_performance_and_are_worst_cases():
    problem = hexdesign.example_problem("demo")
    load = Load(mass=5.0)
    ind = performance(problem, 30.0, 10.0, load=load, samples=7)
    for name, (sense, _) in CRITERIA.items():
        value = criterion_values(problem, [(30.0, 10.0)], name, load=load, samples=7)[0]
        assert value == pytest.approx(ind.value(name), rel=1e-12)
        every = evaluate(problem, [(30.0, 10.0)], load=load, samples=7)[name][0]
        assert value == (every.min() if sense == "max" else every.max())
    assert ind.sampled and ind.samples == 7
    assert ind.to_dict()["sampled"] is True


def test_a_singular_pose_has_infinite_indices():
    # alpha_i = beta_i without rotation: always singular.
    legs = tuple(Leg(alpha=a, beta=a, rho_min=1, rho_max=90) for a in range(0, 360, 60))
    problem = Problem(legs=legs, trajectories=(Trajectory(((0, 0, 30), (5, 0, 30))),))
    ind = performance(problem, 20.0, 10.0, load=Load(mass=1.0), samples=3)
    for name in ("dexterity", "accuracy", "accuracy_orientation", "force"):
        assert getattr(ind, name).value == math.inf
    assert math.isfinite(ind.velocity.value)
    assert ind.to_dict()["dexterity"]["value"] is None


def test_single_poses_have_no_velocity():
    legs = cube_problem().legs
    problem = Problem(legs=legs, trajectories=(Trajectory(((0, 0, HEIGHT),)),))
    ind = performance(problem, RHO0, RHO0, samples=3)
    assert ind.velocity is None and ind.value("velocity") == math.inf
    assert ind.dexterity.value == pytest.approx(math.sqrt(3 + math.sqrt(3)), rel=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sensor_error": -1.0}, "sensor_error"),
        ({"actuator_speed": 0.0}, "actuator_speed"),
        ({"characteristic_length": 0.0}, "characteristic_length"),
        ({"samples": 1}, "samples"),
    ],
)
def test_bad_options_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        performance(cube_problem(), RHO0, RHO0, **kwargs)


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="mass"):
        Load(mass=-1.0)
    with pytest.raises(ValueError, match="finite"):
        Load(gravity=(0.0, 0.0, math.nan))
    with pytest.raises(ValueError, match="criterion"):
        criterion_values(cube_problem(), [(1.0, 1.0)], "beauty")
    with pytest.raises(ValueError, match="keys"):
        evaluate(cube_problem(), [(1.0, 1.0)], keys=("beauty",))
