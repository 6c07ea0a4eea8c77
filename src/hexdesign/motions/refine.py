r"""Which cells to split: those whose tightened constraints bind the inner region.

The inner sets of :mod:`hexdesign.motions.sets` ask, at every corner ``p_s`` of
every cell, that the leg keeps a *slack* of at least the cell's margin ``e``
(a length): ``rho_max - |v| >= e``, ``dist(-v_0, T) - rho_min >= e_min`` (the
minimal length), ``-n . v >= e`` for a face, and for a cone of axis ``c`` and
half-angle ``h`` the distance to its surface, ``sin h (c . v) - cos h |v - (c . v) c|
>= e`` (the platform joints with the platform margin). A cell whose corners all keep
a slack of more than ``2 e`` at every vertex of the current inner region of a leg
does not shape that leg's boundary; one that keeps less may, and splitting it
divides its margin by four. Splitting is only a matter of the gap: the inner
sets are certain whichever cells are split.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints.joints import limit_table
from hexdesign.geometry import base_directions, platform_directions
from hexdesign.model.problem import Problem
from hexdesign.motions.poses import Grid

__all__ = ["MAX_VERTICES", "binding_cells", "leaf_margins"]

FloatArray = NDArray[np.float64]

#: Vertices of a leg's region at which the cells are tested (evenly taken).
MAX_VERTICES = 160

#: A cell binds when its tightened slack is at most KAPPA times its margin.
KAPPA = 0.25


def leaf_margins(problem: Problem, g: Grid) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Each leaf's margins as slacks (length): base, platform, minimal length, (m, n_legs)."""
    scale = 0.25 ** g.leaves.level.astype(float)
    rho_min = np.array([leg.rho_min for leg in problem.legs], float)
    e_min = g.unit_min[None, :] * scale[:, None]
    slack_min = np.sqrt(rho_min[None, :] ** 2 + e_min) - rho_min[None, :]
    return (
        g.unit_base[None, :] * scale[:, None],
        g.unit_platform[None, :] * scale[:, None],
        slack_min,
    )


def _vertices(geom: shapely.Geometry) -> FloatArray:
    xy = shapely.get_coordinates(geom)
    if len(xy) > MAX_VERTICES:
        xy = xy[np.linspace(0, len(xy) - 1, MAX_VERTICES).round().astype(np.intp)]
    return np.asarray(xy, float)


def binding_cells(
    problem: Problem, g: Grid, h: Grid, legs: list[shapely.Geometry], target: float
) -> NDArray[np.bool_]:
    """The leaves worth splitting: a margin over ``target`` that binds some leg.

    ``g`` and ``h`` are the grids of one set of cells with the margins of the
    lengths and of the joints; ``legs`` are the legs' current inner regions; a leg
    whose region is empty has every such leaf split.
    """
    m_base, _, m_min = leaf_margins(problem, g)
    j_base, m_plat, _ = leaf_margins(problem, h)
    big = np.maximum.reduce([m_base, m_plat, m_min, j_base]).max(axis=1, initial=0.0) > target
    out = np.zeros(len(m_base), bool)
    if not big.any():
        return out
    rows = np.flatnonzero(big)
    nodes, inverse = np.unique(g.leaf_nodes[rows], return_inverse=True)
    corner_rows = inverse.reshape(len(rows), -1)
    table = limit_table(problem)
    a = base_directions(problem)
    b = platform_directions(problem)
    rot = g.rotations[nodes]
    C = g.centres[nodes]
    units = table.base_vectors(rot)  # (ns, q, 3)
    T = g.corners
    lo, hi = g.box
    for i, leg in enumerate(problem.legs):
        X = _vertices(legs[i])
        if not len(X):
            out[rows] = True
            continue
        Rb = np.einsum("nij,j->ni", rot, b[i])
        # v at t = 0: C - a R1 + R b r1, (ns, nv, 3)
        v0 = C[:, None, :] - X[None, :, 0, None] * a[i] + X[None, :, 1, None] * Rb[:, None, :]
        v = v0[:, None] + T[None, :, None, :]  # (ns, k, nv, 3)
        norm = np.linalg.norm(v, axis=-1)
        slacks = [(leg.rho_max - norm.max(axis=1), m_base[rows, i])]
        d = -v0 - np.clip(-v0, lo, hi)
        slacks.append((np.linalg.norm(d, axis=-1) - leg.rho_min, m_min[rows, i]))
        for q in np.flatnonzero(table.leg == i):
            u = units[:, q]
            along = np.einsum("nkpi,ni->nkp", v, u)
            if np.isnan(table.half_angle[q]):
                s = -along
            else:
                h = np.radians(table.half_angle[q])
                perp = np.sqrt(np.maximum(norm**2 - along**2, 0.0))
                s = np.sin(h) * along - np.cos(h) * perp
            margin = m_plat[rows, i] if table.joint[q] == "platform" else j_base[rows, i]
            slacks.append((s.min(axis=1), margin))
        for s, margin in slacks:
            cell = s[corner_rows].min(axis=1).min(axis=1)  # (rows,)
            out[rows] |= (margin > target) & (cell <= (1.0 + KAPPA) * margin)
    return out
