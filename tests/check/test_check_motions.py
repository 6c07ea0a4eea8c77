"""The certified check over motions that turn, against the independent brute force."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexdesign.check import check_design, check_designs
from hexdesign.model.errors import ProblemError
from hexdesign.model.loading import parse_problem

sys.path.insert(0, str(Path(__file__).parents[1]))
from motions import bruteforce as bf
from motions.cases import joints_problem, legs, lengths_problem, workspace


def _witness_fails(problem, verdict) -> None:
    """Every failing item's pose really breaks its constraint (from the 3-D geometry)."""
    for item in verdict.failures:
        if not item.certain:
            continue
        if len(item.pose) == 6:
            k = -1 - item.trajectory
            R, C = bf.workspace_poses(problem, problem.workspaces[k], np.array(item.pose))
        elif item.motion:
            R, C = bf.segment_poses(problem, item.trajectory, item.segment, np.array(item.pose))
        else:
            continue  # a constant-orientation item: today's check, tested elsewhere
        value = bf.violations(problem, verdict.R1, verdict.r1, R, C)[
            (item.legs[0] - 1, item.constraint)
        ]
        assert value[0] > 0.0, (item.reason(), value)


def _agrees(problem, R1, r1, verdict) -> None:
    found = bf.worst(problem, R1, r1, k=5, n_random=150, refine=2)
    worst = max(v for v, _ in found.values())
    if verdict.valid:
        assert worst <= 1e-9, (R1, r1, worst)
    elif not verdict.undecided:
        _witness_fails(problem, verdict)
    if worst > 1e-7:
        assert not verdict.valid


@pytest.fixture(scope="module")
def problem():
    return joints_problem()


def test_valid_and_invalid_designs_agree_with_the_brute_force(problem) -> None:
    rng = np.random.default_rng(2)
    designs = np.column_stack([rng.uniform(5, 40, 30), rng.uniform(5, 40, 30)])
    verdicts = check_designs(problem, designs)
    assert any(v.valid for v in verdicts) and any(not v.valid for v in verdicts)
    for (R1, r1), verdict in zip(designs, verdicts, strict=True):
        _agrees(problem, R1, r1, verdict)


def test_valid_margin_is_a_lower_bound(problem) -> None:
    rng = np.random.default_rng(3)
    for R1, r1 in np.column_stack([rng.uniform(15, 30, 40), rng.uniform(15, 30, 40)]):
        verdict = check_design(problem, R1, r1)
        if not verdict.valid:
            continue
        found = bf.worst(problem, R1, r1, k=5, n_random=100, refine=1)
        for item in verdict.items:
            if not item.motion:
                continue
            seen = found[(item.legs[0] - 1, item.constraint)][0]
            # The brute force's worst violation is -(true margin) <= -(stated margin).
            assert -seen >= item.margin - 1e-9, item.reason()


def test_witness_names_pose_leg_and_constraint(problem) -> None:
    verdict = check_design(problem, 40.0, 5.0)
    assert not verdict.valid
    item = verdict.failures[0]
    assert item.motion and item.pose and item.certain and item.margin < 0
    assert "at " in item.reason()
    _witness_fails(problem, verdict)
    d = item.to_dict()
    assert d["motion"] == item.motion and d["certain"] is True and len(d["pose"]) in (1, 6)


@pytest.mark.parametrize(
    "ws",
    [
        workspace(pivot=[0, 0, 0]),
        workspace(rotation={"y": [-8, 8]}),
        workspace(rotation={"x": [2, 2], "z": [-3, 3]}, translation={}),
    ],
)
def test_degenerate_workspaces(ws) -> None:
    problem = lengths_problem(workspaces=[ws])
    for R1, r1 in [(20.0, 20.0), (25.0, 18.0), (35.0, 30.0), (10.0, 30.0)]:
        _agrees(problem, R1, r1, check_design(problem, R1, r1))


def test_a_workspace_of_one_pose_checks_as_todays_pose() -> None:
    ws = workspace(translation={}, rotation={}, orientation=[20, 7, -20], pivot=[1, 2, 9])
    one = lengths_problem(workspaces=[ws])
    pose = parse_problem(
        {"legs": legs(), "trajectories": [{"path": [ws["centre"]], "orientation": [20, 7, -20]}]}
    )
    for R1, r1 in [(20.0, 20.0), (30.0, 10.0)]:
        a, b = check_design(one, R1, r1), check_design(pose, R1, r1)
        assert a.valid == b.valid
        assert a.margin == pytest.approx(b.margin, abs=1e-9)


def test_singularity_is_refused_and_interference_is_checked() -> None:
    problem = lengths_problem()
    with pytest.raises(ProblemError, match="not implemented"):
        check_design(problem, 20, 20, kinds=("length", "singularity"))
    # Link interference over turning motions: tests/motions/test_interference.py.
    verdict = check_design(problem, 20, 20, kinds=("length", "interference"))
    links = [it for it in verdict.items if it.kind == "interference" and it.motion]
    assert len(links) == 15 and all(it.certain for it in links)


@settings(max_examples=15)
@given(
    spread=st.floats(0, 20),
    angles=st.lists(st.floats(0, 8), min_size=3, max_size=3),
    pivot=st.floats(-20, 20),
    R1=st.floats(5, 40),
    r1=st.floats(5, 40),
)
def test_random_problems(spread, angles, pivot, R1, r1) -> None:
    rot = {axis: [-a, a] for axis, a in zip("xyz", angles, strict=True)}
    ws = workspace(rotation=rot, pivot=[0, 0, pivot], translation={"z": [-1, 1]})
    data = {"legs": legs(rho_min=30 - spread / 4, rho_max=46 + spread / 4), "workspaces": [ws]}
    problem = parse_problem(data)
    _agrees(problem, R1, r1, check_design(problem, R1, r1))


@pytest.mark.slow
@settings(max_examples=300)
@given(
    spread=st.floats(0, 20),
    angles=st.lists(st.floats(0, 15), min_size=3, max_size=3),
    pivot=st.floats(-40, 40),
    R1=st.floats(5, 40),
    r1=st.floats(5, 40),
)
def test_random_problems_long(spread, angles, pivot, R1, r1) -> None:
    test_random_problems.hypothesis.inner_test(spread, angles, pivot, R1, r1)
