"""The minimal length at every rotation (hexdesign.motions.minimal), against the 3-D geometry.

The rotation-free set must hold designs whose legs keep their minimal length at
*every* rotation of SO(3) and every translation of the box (so at every pose of
the motion); its polygon must be within the stated error of the exact set; where
its bound is reached at a pose of the box (``tight_poses``), that pose really makes
the leg that short, and the inner region then reaches the exact boundary.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy.spatial.transform import Rotation

import hexdesign
from hexdesign.motions import turning_motions
from hexdesign.motions.minimal import level, rotation_free_sets, tight_poses

from .bruteforce import segment_poses, violations, workspace_poses
from .cases import joints_problem, lengths_problem, workspace


def _leg_vectors(problem, motion, leg, X, R, t):
    """``v`` of leg ``leg`` for designs X (n, 2) at rotations R (m, 3, 3) and the workspace's
    translations t (m, 3), independently of the package: (n, m, 3)."""
    legdef = problem.legs[leg]
    a = np.array([np.cos(np.radians(legdef.alpha)), np.sin(np.radians(legdef.alpha)), 0.0])
    b = np.array([np.cos(np.radians(legdef.beta)), np.sin(np.radians(legdef.beta)), 0.0])
    ws = motion.workspace
    rn = Rotation.from_euler(problem.euler, ws.orientation, degrees=True).as_matrix()
    q = np.array(ws.pivot)
    C = np.array(ws.centre) + t + rn @ q - np.einsum("mij,j->mi", R, q)  # (m, 3)
    Rb = np.einsum("mij,j->mi", R, b)
    return C[None] - X[:, None, :1] * a + X[:, None, 1:] * Rb[None]


def _inside(geom, n, rng):
    x0, y0, x1, y1 = geom.bounds
    pts = rng.uniform((x0, y0), (x1, y1), (20 * n, 2))
    keep = shapely.contains_xy(geom, pts[:, 0], pts[:, 1])
    return pts[keep][:n]


PROBLEMS = {
    "workspace": lengths_problem(),
    "pivot at the centre": lengths_problem(workspaces=[workspace(pivot=[0, 0, 0])]),
    "one axis, tilted nominal": lengths_problem(
        workspaces=[workspace(rotation={"y": [-20, 20]}, orientation=[5, -3, 10])]
    ),
    "motion base": hexdesign.example_problem("motion-base"),
}


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_rotation_free_set_keeps_the_minimal_length_at_every_rotation(name) -> None:
    problem = PROBLEMS[name]
    motion = turning_motions(problem)[0]
    window = hexdesign.allowable_region(problem, tolerance=1e-2, bound="outer").window
    eps = 1e-4 * window.size
    sets = rotation_free_sets(problem, [motion], window.bounds, eps)
    rng = np.random.default_rng(7)
    lo = np.array([t[0] for t in motion.workspace.translation])
    hi = np.array([t[1] for t in motion.workspace.translation])
    R = Rotation.random(3000, random_state=11).as_matrix()
    t = rng.uniform(lo, hi, (3000, 3))
    for i, geom in enumerate(sets):
        assert not geom.is_empty, (name, i)
        X = _inside(geom, 300, rng)
        v = _leg_vectors(problem, motion, i, X, R, t)
        shortest = np.linalg.norm(v, axis=-1).min(axis=1)
        assert np.all(shortest >= problem.legs[i].rho_min - 1e-9 * problem.legs[i].rho_min)
        # The polygon is the set within eps / 2 in the level f - g: a design whose
        # level is above eps is inside.
        grid = rng.uniform(window.bounds[:2], window.bounds[2:], (4000, 2))
        lv = level(problem, motion, grid)[i]
        assert np.all(lv[shapely.contains_xy(geom, grid[:, 0], grid[:, 1])] >= -1e-12)
        sure = grid[lv > eps]
        assert np.all(shapely.intersects_xy(geom, sure[:, 0], sure[:, 1]))


def test_rotation_free_set_of_a_reorienting_segment() -> None:
    problem = joints_problem()
    motion = next(m for m in turning_motions(problem) if m.workspace is None)
    window = hexdesign.allowable_region(problem, tolerance=1e-2, bound="outer").window
    sets = rotation_free_sets(problem, [motion], window.bounds, 1e-4 * window.size)
    rng = np.random.default_rng(3)
    lam = rng.uniform(0.0, 1.0, 400)
    R, C = segment_poses(problem, 0, 0, lam)
    for i, geom in enumerate(sets):
        X = _inside(geom, 60, rng)
        assert len(X), i
        for R1, r1 in X:
            bad = violations(problem, R1, r1, R, C, only=i)[(i, "rho_min")]
            assert np.all(bad <= 1e-9), (i, R1, r1)


@pytest.mark.parametrize("name", ["workspace", "motion base"])
def test_tight_poses_reach_the_bound_inside_the_box(name) -> None:
    problem = PROBLEMS[name]
    motion = turning_motions(problem)[0]
    ws = motion.workspace
    window = hexdesign.allowable_region(problem, tolerance=1e-2, bound="outer").window
    rng = np.random.default_rng(5)
    X = rng.uniform(window.bounds[:2], window.bounds[2:], (3000, 2))
    box = np.asarray(ws.rotation, float)
    hits = 0
    for i in range(len(problem.legs)):
        found, angles = tight_poses(problem, motion, i, X)
        hits += int(found.sum())
        deg = np.degrees(angles[found])
        assert np.all(deg >= box[:, 0] - 1e-9) and np.all(deg <= box[:, 1] + 1e-9)
        # At that rotation and the nearest translation the leg is exactly as short as
        # the bound says (the bound is a lower bound at every pose).
        lo = np.array([t[0] for t in ws.translation])
        hi = np.array([t[1] for t in ws.translation])
        R, C0 = workspace_poses(problem, ws, np.column_stack([np.zeros((len(deg), 3)), deg]))
        legdef = problem.legs[i]
        a = np.array([np.cos(np.radians(legdef.alpha)), np.sin(np.radians(legdef.alpha)), 0.0])
        b = np.array([np.cos(np.radians(legdef.beta)), np.sin(np.radians(legdef.beta)), 0.0])
        Xf = X[found]
        v0 = C0 - Xf[:, :1] * a + Xf[:, 1:] * np.einsum("nij,j->ni", R, b)
        shortest = np.linalg.norm(v0 + np.clip(-v0, lo, hi), axis=1)
        bound = level(problem, motion, Xf)[i] + legdef.rho_min
        assert np.allclose(shortest, bound, rtol=0, atol=1e-9 * legdef.rho_max)
    assert hits > 0


def test_the_inner_region_reaches_the_exact_boundary_where_the_bound_is_tight(
    monkeypatch,
) -> None:
    """On the motion base the robot's region is bounded, near R1 = 0, by legs whose worst
    rotation is inside the box: there the inner region's boundary is the exact one
    (the design just beyond fails at the tight pose), not a margin away, however few
    the cells."""
    from hexdesign.motions import build

    monkeypatch.setattr(build, "MAX_NODES", 300)
    problem = PROBLEMS["motion base"]
    motion = turning_motions(problem)[0]
    inner = hexdesign.allowable_region(problem, tolerance=3e-4, bound="inner")
    eps = 3e-4 * inner.window.size
    X = shapely.get_coordinates(inner.common.exterior)
    checked = 0
    for i in range(len(problem.legs)):
        lv = level(problem, motion, X)[i]
        on = np.abs(lv) <= eps
        found, _ = tight_poses(problem, motion, i, X[on])
        for R1, r1 in X[on][found][:2]:
            # The nearest design beyond the vertex (in r1, where the leg's bound falls)
            # whose bound is below rho_min: within 3 eps, and it fails.
            steps = r1 + eps / 4 * np.arange(1, 13)
            lv = level(problem, motion, np.column_stack([np.full(12, R1), steps]))[i]
            assert np.any(lv < 0), (i, R1, r1)
            verdict = hexdesign.check_design(problem, R1, steps[np.argmax(lv < 0)])
            assert not verdict.valid, (i, R1, r1)
            checked += 1
    assert checked > 0
