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

#: Smallest gradient of a slack in the design counted (a flatter one is this steep).
MIN_SLOPE = 0.1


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
) -> FloatArray:
    """Per leaf, how far its margins may hold a leg's inner boundary back (design units).

    ``g`` and ``h`` are the grids of one set of cells with the margins of the
    lengths and of the joints; ``legs`` are the legs' current inner regions. A
    leaf that binds a leg (some corner keeps less than ``(1 + KAPPA)`` times its
    margin at some vertex) holds it back by about its margin over the slack's
    gradient in the design there (taken at least :data:`MIN_SLOPE`); 0 for the
    leaves that bind nothing or whose margins are too small to hold a boundary
    back by ``target``. A leg whose region is empty has every leaf counted with
    its largest margin.
    """
    floor = MIN_SLOPE * target  # a smaller margin holds no boundary back by target
    m_base, _, m_min = leaf_margins(problem, g)
    j_base, m_plat, _ = leaf_margins(problem, h)
    top = np.maximum.reduce([m_base, m_plat, m_min, j_base]).max(axis=1, initial=0.0)
    out = np.zeros(len(m_base))
    rows = np.flatnonzero(top > floor)
    if not len(rows):
        return out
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
            out[rows] = np.maximum(out[rows], top[rows])
            continue
        Rb = np.einsum("nij,j->ni", rot, b[i])
        # v at t = 0: C - a R1 + R b r1, (ns, nv, 3); dv/dR1 = -a, dv/dr1 = R b.
        v0 = C[:, None, :] - X[None, :, 0, None] * a[i] + X[None, :, 1, None] * Rb[:, None, :]
        v = v0[:, None] + T[None, :, None, :]  # (ns, k, nv, 3)
        norm = np.linalg.norm(v, axis=-1)
        unit = v / np.maximum(norm, 1e-300)[..., None]
        found = [(leg.rho_max - norm, -unit, m_base[rows, i])]
        d = (-v0 - np.clip(-v0, lo, hi))[:, None]
        dn = np.linalg.norm(d, axis=-1)
        found.append((dn - leg.rho_min, -d / np.maximum(dn, 1e-300)[..., None], m_min[rows, i]))
        for q in np.flatnonzero(table.leg == i):
            u = units[:, None, None, q]
            along = np.sum(v * u, axis=-1)
            if np.isnan(table.half_angle[q]):
                s, ds = -along, np.broadcast_to(-u, v.shape)
            else:
                ang = np.radians(table.half_angle[q])
                perp = v - along[..., None] * u
                pn = np.linalg.norm(perp, axis=-1)
                s = np.sin(ang) * along - np.cos(ang) * pn
                ds = np.sin(ang) * u - np.cos(ang) * perp / np.maximum(pn, 1e-300)[..., None]
            margin = m_plat[rows, i] if table.joint[q] == "platform" else j_base[rows, i]
            found.append((s, ds, margin))
        for s, ds, margin in found:
            # The slack's gradient in (R1, r1): ds/dv . (-a, R b).
            grad = np.hypot(ds @ a[i], np.einsum("nkpi,ni->nkp", ds, Rb))
            grad = np.broadcast_to(grad, s.shape)
            # Per node its least slack (over translations and vertices) and the slope
            # there; then per leaf the least over its corners.
            flat = s.reshape(len(s), -1)
            at = np.argmin(flat, axis=1)
            node_least = flat[np.arange(len(s)), at]
            node_slope = grad.reshape(len(s), -1)[np.arange(len(s)), at]
            corner = np.argmin(node_least[corner_rows], axis=1)
            pick = corner_rows[np.arange(len(rows)), corner]
            least, slope = node_least[pick], node_slope[pick]
            binds = (margin > floor) & (least <= (1.0 + KAPPA) * margin)
            held = np.where(binds, margin / np.maximum(slope, MIN_SLOPE), 0.0)
            out[rows] = np.maximum(out[rows], held)
    return out
