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

from hexdesign.constraints.joints import LimitTable, limit_table
from hexdesign.geometry import base_directions, platform_directions
from hexdesign.model.problem import Leg, Problem
from hexdesign.motions.minimal import TightMemo
from hexdesign.motions.poses import Grid
from hexdesign.sets.threads import thread_map

__all__ = [
    "KAPPA",
    "MAX_VERTICES",
    "MIN_SLOPE",
    "NEAR",
    "binding_cells",
    "boundary_vertices",
    "leaf_margins",
]

FloatArray = NDArray[np.float64]

#: Vertices of a region at which the cells are tested (evenly taken).
MAX_VERTICES = 160

#: A cell binds when its tightened slack is at most KAPPA times its margin.
KAPPA = 0.25

#: A node is near a boundary when its exact limit passes within its margin's share
#: (``1 + KAPPA`` times) and NEAR targets of a vertex (see ``binding_cells``' ``near``).
NEAR = 4.0

#: Smallest gradient of a slack in the design counted (a flatter one is this steep).
MIN_SLOPE = 0.1

# Nodes whose slacks are read at once (their arrays stay in the processor's cache).
_BLOCK = 128


def leaf_margins(
    problem: Problem, g: Grid
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Each leaf's margins as slacks (length): base, platform, minimal length and
    platform about the normal (``Grid.e_axial``), each (m, n_legs)."""
    scale = 0.25 ** g.leaves.level.astype(float)
    rho_min = np.array([leg.rho_min for leg in problem.legs], float)
    e_min = g.unit_min[None, :] * scale[:, None]
    slack_min = np.sqrt(rho_min[None, :] ** 2 + e_min) - rho_min[None, :]
    return (
        g.unit_base[None, :] * scale[:, None],
        g.unit_platform[None, :] * scale[:, None],
        slack_min,
        g.unit_axial[None, :] * scale[:, None],
    )


def boundary_vertices(geom: shapely.Geometry) -> FloatArray:
    """At most :data:`MAX_VERTICES` of the vertices of ``geom``, evenly taken, (n, 2)."""
    xy = shapely.get_coordinates(geom)
    if len(xy) > MAX_VERTICES:
        xy = xy[np.linspace(0, len(xy) - 1, MAX_VERTICES).round().astype(np.intp)]
    return np.asarray(xy, float)


def binding_cells(
    problem: Problem,
    g: Grid,
    h: Grid,
    legs: list[shapely.Geometry],
    target: float,
    *,
    exempt: list[shapely.Geometry] | None = None,
    memo: TightMemo | None = None,
    near: NDArray[np.bool_] | None = None,
) -> FloatArray:
    """Per leaf, how far its margins may hold a leg's inner boundary back (design units).

    ``g`` and ``h`` are the grids of one set of cells with the margins of the
    lengths and of the joints; ``legs`` are the legs' current inner regions. A
    leaf that binds a leg (some corner keeps less than ``(1 + KAPPA)`` times its
    margin at some vertex) holds it back by about its margin over the slack's
    gradient in the design there (taken at least :data:`MIN_SLOPE`); 0 for the
    leaves that bind nothing or whose margins are too small to hold a boundary
    back by ``target``. A leg whose region is empty has every leaf counted with
    its largest margin. ``exempt``, per leg: designs whose minimal length holds at
    every pose (:func:`hexdesign.motions.minimal.rotation_free_sets`): the minimal
    length's margins hold back no vertex there where a pose reaches the bound
    (:func:`~hexdesign.motions.minimal.tight_poses`, the answers kept in ``memo``).

    ``near``, if given (one flag per node of ``g``), is set to the nodes whose exact
    slack of some limit comes, at some vertex, within ``(1 + KAPPA)`` times the node's
    margin plus :data:`NEAR` targets in the design: the nodes that may shape a leg's boundary
    near its inner one, where an outer set drawn at them is tight. The nodes of
    leaves too fine to be tested count as near.
    """
    tight = memo if memo is not None else TightMemo(problem)
    floor = MIN_SLOPE * target  # a smaller margin holds no boundary back by target
    m_base, _, m_min, _ = leaf_margins(problem, g)
    j_base, m_plat, _, m_axial = leaf_margins(problem, h)
    top = np.maximum.reduce([m_base, m_plat, m_min, j_base]).max(axis=1, initial=0.0)
    out = np.zeros(len(m_base))
    rows = np.flatnonzero(top > floor)
    if near is not None:
        near[:] = False
        near[g.leaf_nodes[top <= floor].reshape(-1)] = True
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

    def held_by(i: int) -> tuple[FloatArray, NDArray[np.bool_]]:
        # Per row, how far its leaf holds leg i back; per node, whether it is near.
        leg, acc = problem.legs[i], np.zeros(len(rows))
        X = boundary_vertices(legs[i])
        if not len(X):
            return np.asarray(top[rows], float), np.ones(len(nodes), bool)
        held_min = np.ones(len(X), bool)
        if exempt is not None and not exempt[i].is_empty:
            # The rotation-free set holds the boundary there; it is exact (so no cell
            # holds it back) where a pose of the box reaches its bound.
            on = np.flatnonzero(shapely.dwithin(exempt[i], shapely.points(X), 1e-3 * target))
            if len(on):
                held_min[on[tight(g.motion, i, X[on])[0]]] = False
        Rb = np.einsum("nij,j->ni", rot, b[i])
        qs = [int(r) for r in np.flatnonzero(table.leg == i)]
        n_s = len(nodes)
        least = np.empty((2 + len(qs), n_s))
        slope = np.empty((2 + len(qs), n_s))
        for s0 in range(0, n_s, _BLOCK):  # blocks of nodes: their arrays stay in cache
            part = slice(s0, s0 + _BLOCK)
            least[:, part], slope[:, part] = _node_slacks(
                leg, table, qs, C[part], Rb[part], units[part], a[i], X, held_min, T, (lo, hi)
            )
        margins = [m_base[rows, i], m_min[rows, i]]
        margins += [
            (m_axial if table.axial[q] else m_plat)[rows, i]
            if table.joint[q] == "platform"
            else j_base[rows, i]
            for q in qs
        ]
        close = np.zeros(n_s, bool)
        for c, margin in enumerate(margins):
            # Per leaf the least over its corners, and the slope there.
            corner = np.argmin(least[c][corner_rows], axis=1)
            pick = corner_rows[np.arange(len(rows)), corner]
            binds = (margin > floor) & (least[c][pick] <= (1.0 + KAPPA) * margin)
            held = np.where(binds, margin / np.maximum(slope[c][pick], MIN_SLOPE), 0.0)
            acc = np.maximum(acc, held)
            if near is not None:  # a node's margin: its largest leaf's (the coarsest)
                own = np.zeros(n_s)
                np.maximum.at(own, corner_rows.reshape(-1), np.repeat(margin, corner_rows.shape[1]))
                close |= least[c] <= (1.0 + KAPPA) * own + NEAR * target * slope[c]
        return acc, close

    done = thread_map(held_by, range(len(problem.legs)))
    out[rows] = np.maximum.reduce([out[rows], *(d[0] for d in done)])
    if near is not None:
        near[nodes[np.logical_or.reduce([d[1] for d in done])]] = True
    return out


def _node_slacks(
    leg: Leg,
    table: LimitTable,
    qs: list[int],
    C: FloatArray,
    Rb: FloatArray,
    units: FloatArray,
    a: FloatArray,
    X: FloatArray,
    held_min: NDArray[np.bool_],
    T: FloatArray,
    box: tuple[FloatArray, FloatArray],
) -> tuple[FloatArray, FloatArray]:
    """Per node (rows of ``C``, ``Rb``, ``units``) and slack (the maximal length, the
    minimal, then the limits ``qs``): its least over the translation corners ``T`` and
    the designs ``X``, and the slack's gradient in ``(R1, r1)`` there, each (2 + q, ns).
    The minimal length is not read at the designs ``~held_min``."""
    lo, hi = box
    n_s = len(C)
    # v at t = 0: C - a R1 + R b r1, (ns, nv, 3); dv/dR1 = -a, dv/dr1 = R b.
    v0 = C[:, None, :] - X[None, :, 0, None] * a + X[None, :, 1, None] * Rb[:, None, :]
    v = v0[:, None] + T[None, :, None, :]  # (ns, k, nv, 3)
    norm = np.linalg.norm(v, axis=-1)
    d = -v0 - np.clip(-v0, lo, hi)
    found = [
        ("rho_max", leg.rho_max - norm, -1),
        (
            "rho_min",
            np.where(held_min, np.linalg.norm(d, axis=-1), np.inf)[:, None] - leg.rho_min,
            -1,
        ),
    ]
    for q in qs:
        u = units[:, None, None, q]
        along = np.sum(v * u, axis=-1)
        if np.isnan(table.half_angle[q]):
            sl = -along
        else:
            ang = np.radians(table.half_angle[q])
            perp = np.sqrt(np.maximum(norm**2 - along**2, 0.0))
            sl = np.sin(ang) * along - np.cos(ang) * perp
        found.append(("joint", sl, q))
    least = np.empty((len(found), n_s))
    slope = np.empty((len(found), n_s))
    for c, (name, sl, q) in enumerate(found):
        # Per node its least slack (over translations and vertices) and the slope there.
        flat = sl.reshape(n_s, -1)
        at = np.argmin(flat, axis=1)
        least[c] = flat[np.arange(n_s), at]
        k_at, p_at = np.unravel_index(at, sl.shape[1:])
        if name == "rho_min":
            sel = -(d[np.arange(n_s), at])  # one translation: the clip
        else:
            sel = v[np.arange(n_s), k_at, p_at]
        ds = _slack_gradient(
            name, sel, None if q < 0 else units[:, q], table.half_angle[q] if q >= 0 else 0.0
        )
        # The slack's gradient in (R1, r1): ds/dv . (-a, R b).
        slope[c] = np.hypot(ds @ a, np.sum(ds * Rb, axis=-1))
    return least, slope


def _slack_gradient(name: str, w: FloatArray, u: FloatArray | None, half: float) -> FloatArray:
    """The gradient of a slack in the leg vector at ``w`` (n, 3).

    ``rho_max``: ``-w/|w|``; ``rho_min``: ``w/|w|`` with ``w = v_0 + clip`` (the
    vector from the box to ``-v_0``, sign turned); a face (``half`` NaN) ``-u``; a
    cone ``sin h u - cos h w_perp / |w_perp|``.
    """
    if name in ("rho_max", "rho_min"):
        unit = w / np.maximum(np.linalg.norm(w, axis=-1, keepdims=True), 1e-300)
        return -unit if name == "rho_max" else unit
    assert u is not None
    if np.isnan(half):
        return -u
    h = np.radians(half)
    along = np.sum(w * u, axis=-1, keepdims=True)
    perp = w - along * u
    pn = np.maximum(np.linalg.norm(perp, axis=-1, keepdims=True), 1e-300)
    return np.asarray(np.sin(h) * u - np.cos(h) * perp / pn, float)
