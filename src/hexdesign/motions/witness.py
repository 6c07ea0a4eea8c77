r"""Worst poses of the inner boundary: sample poses that make the outer sets tight there.

The outer sets are exact at the sample poses, a subset of the motion's poses, so
*any* pose may be added to them. Where the inner sets are exact, or nearly (the
rotation-free minimal-length set of :mod:`hexdesign.motions.minimal`, or cells
refined until their margins are small), the band between the bounds is the outer
side's: a design on the inner boundary fails, or nearly, at its worst pose, and
the grid's nodes miss that pose by up to a cell. :func:`worst_poses` finds, for
the vertices of each leg's inner region, the pose of the motion where the leg
comes closest to its minimal length (a pattern search from the best node, within
the parameter box; the worst translation is the clip to the box), and returns
them as extra sample poses for the outer sets: with them, the outer boundary
passes through the exact boundary near those vertices. Which poses are added
decides only the gap, never a guarantee.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.geometry import base_directions, platform_directions
from hexdesign.model.problem import Problem
from hexdesign.motions.minimal import tight_poses
from hexdesign.motions.poses import Grid, Motion, pose_at

__all__ = ["MAX_VERTICES", "boundary_vertices", "shortest", "worst_poses"]

FloatArray = NDArray[np.float64]

#: Vertices of a leg's region at which the cells are tested (evenly taken).
MAX_VERTICES = 160

#: Pattern-search steps (the step halves when no neighbour is better).
STEPS = 20


def boundary_vertices(geom: shapely.Geometry) -> FloatArray:
    """At most :data:`MAX_VERTICES` of the vertices of ``geom``, evenly taken, (n, 2)."""
    xy = shapely.get_coordinates(geom)
    if len(xy) > MAX_VERTICES:
        xy = xy[np.linspace(0, len(xy) - 1, MAX_VERTICES).round().astype(np.intp)]
    return np.asarray(xy, float)


def _min_slack(
    rot: FloatArray,
    centres: FloatArray,
    box: FloatArray,
    a: FloatArray,
    b: FloatArray,
    X: FloatArray,
) -> FloatArray:
    """``min_t |v|`` at poses (n) for designs (n) paired: ``v0 = C - a R1 + R b r1``."""
    Rb = np.einsum("nij,j->ni", rot, b)
    v0 = centres - X[:, :1] * a[None, :] + X[:, 1:] * Rb
    d = -v0 - np.clip(-v0, box[0], box[1])
    return np.asarray(np.linalg.norm(d, axis=-1))


def _node_parameters(g: Grid) -> FloatArray:
    """The parameters of ``g``'s nodes, in the order of ``g.rotations``."""
    corners = g.leaves.corners()
    points = np.unique(corners.reshape(-1, corners.shape[-1]), axis=0)
    return g.leaves.parameters(points)


def shortest(
    problem: Problem, g: Grid, leg: int, X: FloatArray, *, params: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Per design of ``X`` (n, 2), the parameters (n, d) of the pose of ``g``'s motion
    where leg ``leg`` is shortest over the translations, and that length (n,).

    A pattern search: from the node of ``g`` where the leg is shortest, steps of half
    a first cell along one parameter at a time, the step halved when no neighbour is
    shorter, within the parameter box (:data:`STEPS` steps). The length is that of
    a real pose: at least the least length over the motion.
    """
    motion = g.motion
    a = base_directions(problem)[leg]
    b = platform_directions(problem)[leg]
    if params is None:
        params = _node_parameters(g)
    lo, hi = _box(motion)
    nv, nn, d = len(X), len(params), params.shape[1]
    length = _min_slack(
        np.repeat(g.rotations, nv, axis=0),
        np.repeat(g.centres, nv, axis=0),
        g.box,
        a,
        b,
        np.tile(X, (nn, 1)),
    ).reshape(nn, nv)
    p = params[np.argmin(length, axis=0)]  # (nv, d)
    best = length.min(axis=0)
    moves = np.concatenate([np.eye(d), -np.eye(d)])
    step = np.broadcast_to((hi - lo) / (2.0 * np.maximum(np.array(g.cells), 1)), p.shape).copy()
    rows = np.arange(nv)
    for _ in range(STEPS):
        trial = np.clip(p[:, None, :] + moves[None] * step[:, None, :], lo, hi)  # (nv, m, d)
        rot, cen = pose_at(problem, motion, trial.reshape(-1, d))
        s = _min_slack(rot, cen, g.box, a, b, np.repeat(X, len(moves), axis=0))
        s = s.reshape(nv, len(moves))
        k = np.argmin(s, axis=1)
        better = s[rows, k] < best
        p = np.where(better[:, None], trial[rows, k], p)
        best = np.where(better, s[rows, k], best)
        step = np.where(better[:, None], step, 0.5 * step)
    return p, best


def worst_poses(problem: Problem, g: Grid, legs: list[shapely.Geometry]) -> Grid:
    """Per vertex of each leg's region in ``legs``, the pose of ``g``'s motion where the
    leg is shortest, as a grid of poses (no leaves): exactly where the rotation-free
    bound is reached (:func:`hexdesign.motions.minimal.tight_poses`), by
    :func:`shortest` elsewhere.

    Only the vertices where the leg comes within a first cell's minimal-length
    margin of ``rho_min`` at some node are searched.
    """
    params = _node_parameters(g)
    rho = np.array([leg.rho_min for leg in problem.legs], float)
    reach = float(np.max(np.sqrt(g.unit_min + rho**2) - rho))
    a = base_directions(problem)
    b = platform_directions(problem)
    found: list[FloatArray] = []
    for i in range(len(problem.legs)):
        X = boundary_vertices(legs[i])
        if not len(X):
            continue
        nn = len(params)
        length = _min_slack(
            np.repeat(g.rotations, len(X), axis=0),
            np.repeat(g.centres, len(X), axis=0),
            g.box,
            a[i],
            b[i],
            np.tile(X, (nn, 1)),
        ).reshape(nn, len(X))
        near = length.min(axis=0) - rho[i] <= reach
        if not near.any():
            continue
        X = X[near]
        tight, angles = tight_poses(problem, g.motion, i, X)
        found.append(angles[tight])
        if not tight.all():
            found.append(shortest(problem, g, i, X[~tight], params=params)[0])
    empty = g.subset(np.zeros(0, np.intp))
    if not found:
        return empty
    ps = np.unique(np.concatenate(found), axis=0)
    rot, cen = pose_at(problem, g.motion, ps)
    return replace(empty, rotations=rot, centres=cen, level=np.zeros(len(ps), np.int64))


def _box(motion: Motion) -> tuple[FloatArray, FloatArray]:
    """The parameter box (radians, or lambda in [0, 1])."""
    if motion.workspace is None:
        return np.zeros(1), np.ones(1)
    rng = np.radians(np.asarray(motion.workspace.rotation, float))
    return rng[:, 0], rng[:, 1]
