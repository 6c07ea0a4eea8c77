"""Workspace cuts against an independent brute force, and their plots.

The brute force builds the 3-D attachment points of the design at every platform
position of a dense grid in the plane ``z = z0`` and tests the leg lengths (and the
joint directions) directly, with nothing from hexdesign but the problem
dataclasses. A position where the two disagree must lie within the stated error
bound of a constraint boundary: for lengths, ``|w_i|`` is 1-Lipschitz in
``(x, y)``, so some leg's length is within ``eps`` of a limit; for any constraint,
the exact classification changes within ``eps`` of the position.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import shapely
from scipy.spatial.transform import Rotation

import hexdesign
from hexdesign.design.workspace import default_z_levels, workspace_cut, workspace_cuts
from hexdesign.model.loading import parse_problem

ALPHA = (35, 145, 155, 265, 275, 25)
BETA = (85, 95, 205, 215, 325, 335)


def _legs(problem, R1, r1, orientation):
    """Base points A (L, 3) and platform offsets R CB (L, 3), written from the 3-D geometry."""
    alpha = np.radians([leg.alpha for leg in problem.legs])
    beta = np.radians([leg.beta for leg in problem.legs])
    A = R1 * np.stack([np.cos(alpha), np.sin(alpha), np.zeros_like(alpha)], axis=1)
    rot = Rotation.from_euler(problem.euler, orientation, degrees=True).as_matrix()
    CB = (r1 * np.stack([np.cos(beta), np.sin(beta), np.zeros_like(beta)], axis=1)) @ rot.T
    return A, CB, rot


def _turn(angle_deg):
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def brute_force(problem, R1, r1, z, orientation, x, y):
    """Exact membership of the positions (x, y, z): (valid (n,), length slack (n,)).

    ``slack`` is the smallest ``|length - limit|`` over the legs and both limits.
    """
    A, CB, rot = _legs(problem, R1, r1, orientation)
    C = np.stack([x, y, np.full_like(x, z)], axis=1)  # (n, 3)
    B = C[:, None, :] + CB[None]  # (n, L, 3)
    w = B - A[None]  # A -> B, base frame
    length = np.linalg.norm(w, axis=-1)
    rho_min = np.array([leg.rho_min for leg in problem.legs])
    rho_max = np.array([leg.rho_max for leg in problem.legs])
    valid = np.all((length >= rho_min) & (length <= rho_max), axis=1)
    slack = np.minimum(np.abs(length - rho_min), np.abs(length - rho_max)).min(axis=1)
    for i, leg in enumerate(problem.legs):
        for limit, turn, platform in (
            (leg.base_joint, leg.alpha, False),
            (leg.platform_joint, leg.beta, True),
        ):
            if limit is None:
                continue
            frame = _turn(turn) if limit.frame == "radial" else np.eye(3)
            # base: direction A -> B in the base frame; platform: B -> A in the platform frame
            d = (-w[:, i] @ rot) if platform else w[:, i]
            for n in limit.pyramid or ():
                valid &= d @ (frame @ np.asarray(n, float)) <= 0.0
            if limit.cone is not None:
                axis = frame @ np.asarray(limit.cone.axis, float)
                cos = d @ axis / (np.linalg.norm(d, axis=1) * np.linalg.norm(axis))
                valid &= cos >= np.cos(np.radians(limit.cone.half_angle))
    return valid, slack


def _grid(window, n):
    xs = np.linspace(window[0], window[2], n)
    ys = np.linspace(window[1], window[3], n)
    X, Y = np.meshgrid(xs, ys)
    return X.ravel(), Y.ravel()


# Designs and heights in the units of the strokes-25-50 problem (the demo before 0.1).
DEMO = hexdesign.load_problem(Path(__file__).parents[1] / "data" / "strokes-25-50.yaml")
JOINTS = parse_problem(
    {
        "name": "paper angles with a pyramid and a cone",
        "legs": [
            {"alpha": a, "beta": b, "rho_min": 25, "rho_max": 50}
            for a, b in zip(ALPHA, BETA, strict=True)
        ],
        "joints": {
            "base": {"frame": "radial", "pyramid": [[1, 0, 0.25], [0, 1, -1], [0, -1, -1]]},
            "platform": {"frame": "radial", "cone": {"axis": [0.3, 0, -1], "half_angle": 75}},
        },
        "trajectories": [{"orientation": [0, 20, 0], "path": [[5, 0, 20], [-10, 10, 20]]}],
    }
)

CASES = [
    pytest.param(DEMO, 33.0, 3.0, 20.0, (0, 0, 0), id="demo-flat"),
    pytest.param(DEMO, 33.0, 3.0, 12.0, (0, 20, 0), id="demo-tilted-low"),
    pytest.param(DEMO, 25.0, 15.0, 30.0, (30, 10, -30), id="demo-turned"),
    pytest.param(JOINTS, 30.0, 10.0, 20.0, (0, 20, 0), id="pyramid-and-cone"),
    pytest.param(JOINTS, 30.0, 10.0, 25.0, (10, 5, 0), id="pyramid-and-cone-turned"),
]


@pytest.mark.parametrize(("problem", "R1", "r1", "z", "orientation"), CASES)
def test_cut_agrees_with_the_brute_force_but_near_boundaries(problem, R1, r1, z, orientation):
    cut = workspace_cut(problem, R1, r1, z, orientation=orientation, tolerance=1e-3)
    assert cut, cut.empty_reason
    eps = cut.error_bound
    assert eps == pytest.approx(
        1e-3 * max(cut.window[2] - cut.window[0], cut.window[3] - cut.window[1])
    )
    # The default window holds the cut: a margin of points outside it is empty.
    win = cut.window
    wide = (win[0] - 5, win[1] - 5, win[2] + 5, win[3] + 5)
    x, y = _grid(wide, 241)
    exact, slack = brute_force(problem, R1, r1, z, orientation, x, y)
    outside = (x < win[0]) | (x > win[2]) | (y < win[1]) | (y > win[3])
    assert not exact[outside].any(), "a reachable position lies outside the cut's window"
    got = shapely.intersects_xy(cut.geometry, x, y)
    wrong = np.flatnonzero(got != exact)
    assert len(wrong) < 0.02 * len(x)
    has_joints = any(leg.base_joint or leg.platform_joint for leg in problem.legs)
    if not has_joints:
        # 1-Lipschitz lengths: a misclassified position has a leg within eps of a limit.
        assert np.all(slack[wrong] <= eps * (1 + 1e-9) + 1e-9), slack[wrong].max()
    # Any constraint: the exact answer changes within eps (sampled on a small ring).
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    for j in wrong:
        rx = x[j] + 1.001 * eps * np.cos(angles)
        ry = y[j] + 1.001 * eps * np.sin(angles)
        ring, _ = brute_force(problem, R1, r1, z, orientation, rx, ry)
        assert ring.any() and not ring.all(), (x[j], y[j], exact[j])


@pytest.mark.parametrize(("problem", "R1", "r1", "z", "orientation"), CASES)
def test_inner_and_outer_cuts_bracket_the_workspace(problem, R1, r1, z, orientation):
    inner = workspace_cut(
        problem, R1, r1, z, orientation=orientation, tolerance=1e-3, bound="inner"
    )
    outer = workspace_cut(
        problem, R1, r1, z, orientation=orientation, tolerance=1e-3, bound="outer"
    )
    x, y = _grid(outer.window, 201)
    exact, _ = brute_force(problem, R1, r1, z, orientation, x, y)
    assert exact[shapely.contains_xy(inner.geometry, x, y)].all()
    assert shapely.intersects_xy(outer.geometry, x, y)[exact].all()
    assert inner.geometry.difference(outer.geometry).area <= 1e-9
    assert inner.bound == "inner" and outer.bound == "outer"


def test_cut_clips_by_joints_only_when_there_are_some():
    plain = workspace_cut(DEMO, 33.0, 3.0, 20.0)
    assert plain.clipped == ("length",) and plain.not_clipped == ()
    with_joints = workspace_cut(JOINTS, 30.0, 10.0, 20.0)
    assert with_joints.clipped == ("length", "base pyramid", "platform cone")
    free = dataclasses.replace(
        JOINTS,
        legs=tuple(
            dataclasses.replace(leg, base_joint=None, platform_joint=None) for leg in JOINTS.legs
        ),
    )
    unclipped = workspace_cut(free, 30.0, 10.0, 20.0, window=with_joints.window)
    assert with_joints.geometry.difference(unclipped.geometry).area <= 1e-9
    assert with_joints.area < unclipped.area


def test_interference_is_flagged_as_not_clipped():
    problem = dataclasses.replace(DEMO, interference=hexdesign.Interference())
    cut = workspace_cut(problem, 33.0, 3.0, 20.0)
    assert cut.not_clipped == ("interference",)
    assert cut.summary()["not_clipped"] == ["interference"]


def test_the_chosen_designs_trajectories_lie_in_their_cuts():
    from hexdesign.design.choice import best_design

    choice = best_design(DEMO)
    assert choice
    for traj in DEMO.trajectories:
        path = np.asarray(traj.path, float)
        if np.ptp(path[:, 2]) > 0:
            continue  # not horizontal: one cut does not hold it
        cut = workspace_cut(DEMO, choice.R1, choice.r1, path[0, 2], orientation=traj.orientation)
        line = shapely.LineString(path[:, :2])
        assert cut.geometry.buffer(cut.error_bound).contains(line), traj.name


def test_unreachable_heights_give_empty_cuts_with_reasons():
    high = workspace_cut(DEMO, 33.0, 3.0, 200.0)
    assert not high and high.is_empty and high.area == 0.0 and high.bounds is None
    assert "cannot reach" in high.empty_reason and "rho_max 50" in high.empty_reason
    low = workspace_cut(DEMO, 33.0, 3.0, -200.0)
    assert "above" in low.empty_reason
    # Reachable by every leg alone, not together: far apart base joints and short legs.
    spread = dataclasses.replace(
        DEMO, legs=tuple(dataclasses.replace(leg, rho_min=0.0, rho_max=30.5) for leg in DEMO.legs)
    )
    cut = workspace_cut(spread, 60.0, 0.0, 10.0)
    assert not cut and cut.empty_reason


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="tolerance: expected"):
        workspace_cut(DEMO, 33.0, 3.0, 20.0, tolerance=0.5)
    with pytest.raises(ValueError, match="bound: expected"):
        workspace_cut(DEMO, 33.0, 3.0, 20.0, bound="middle")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="orientation: expected three"):
        workspace_cut(DEMO, 33.0, 3.0, 20.0, orientation=(1.0, 2.0))
    with pytest.raises(ValueError, match="finite"):
        workspace_cut(DEMO, float("nan"), 3.0, 20.0)


def test_cuts_and_default_levels():
    assert workspace_cuts(DEMO, 33.0, 3.0, []) == []
    cuts = workspace_cuts(DEMO, 33.0, 3.0, [15.0, 20.0], orientation=(0, 20, 0))
    assert [c.z for c in cuts] == [15.0, 20.0]
    assert all(c.orientation == (0.0, 20.0, 0.0) for c in cuts)
    assert default_z_levels(DEMO) == [10.0, 15.0, 20.0, 25.0, 30.0]
    assert default_z_levels(DEMO, (30, 10, -30)) == [25.0, 27.5, 30.0, 32.5, 35.0]
    assert default_z_levels(DEMO, (1, 2, 3), count=1) == [20.0]  # no trajectory: all of them
    with pytest.raises(ValueError, match="count"):
        default_z_levels(DEMO, count=0)


def test_finer_tolerance_gives_a_smaller_bound_and_a_closer_area():
    coarse = workspace_cut(DEMO, 33.0, 3.0, 20.0, tolerance=1e-2)
    fine = workspace_cut(DEMO, 33.0, 3.0, 20.0, tolerance=1e-6)
    assert fine.error_bound < coarse.error_bound
    assert abs(fine.area - coarse.area) <= coarse.geometry.length * coarse.error_bound


# --------------------------------------------------------------------------- plots


def test_plot_workspace_cuts_draws_every_level_and_the_nearby_trajectories():
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_workspace_cuts

    fig, ax = plt.subplots()
    artists = plot_workspace_cuts(DEMO, 33.0, 3.0, z_levels=[15.0, 20.0, 200.0], ax=ax)
    labels = [a.get_label() for a in artists]
    assert labels[:3] == ["z = 15", "z = 20", "z = 200 (empty)"]
    # Only the flat trajectory at the default orientation; the others are turned.
    assert labels[3:] == ["paper trajectory 0 (z = 20)"]
    line = artists[3]
    np.testing.assert_allclose(line.get_xydata(), [[0, 0], [10, 10]])
    assert line.get_color() == "tab:red"
    plt.close(fig)
    # Default levels and a turned orientation: the vertical lift spans several levels.
    artists = plot_workspace_cuts(DEMO, 33.0, 3.0, orientation=(30, 10, -30))
    assert artists[-1].get_label() == "tilted lift (z 25 to 35)"
    assert artists[-1].get_color() == "black"
    plt.close("all")


def test_plot_robot_draws_the_pose():
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_robot

    artists = plot_robot(DEMO, 33.0, 3.0, trajectory=0, lam=0.5)
    base, platform, *legs, path = artists
    assert len(legs) == 6
    xs, ys, zs = platform.get_data_3d()
    centre = np.array([5.0, 5.0, 20.0])  # halfway along trajectory 0
    np.testing.assert_allclose(np.hypot(xs - centre[0], ys - centre[1]), 3.0, atol=1e-9)
    np.testing.assert_allclose(zs, 20.0)
    xs, ys, zs = base.get_data_3d()
    np.testing.assert_allclose(np.hypot(xs, ys), 33.0)
    for i, leg in enumerate(legs):
        x, y, z = leg.get_data_3d()
        length = float(np.linalg.norm([x[1] - x[0], y[1] - y[0], z[1] - z[0]]))
        assert leg.get_label() == f"leg {i + 1}: {length:.4g}"
    np.testing.assert_allclose(np.array(path.get_data_3d()).T, DEMO.trajectories[0].path)
    plt.close("all")
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="3-D axes"):
        plot_robot(DEMO, 33.0, 3.0, ax=ax)
    with pytest.raises(ValueError, match="lam"):
        plot_robot(DEMO, 33.0, 3.0, lam=2.0)
    with pytest.raises(ValueError, match="trajectory"):
        plot_robot(DEMO, 33.0, 3.0, trajectory=9)
    plt.close("all")
