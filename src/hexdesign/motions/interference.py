r"""Link interference over the motions that turn: a certified inner region, an outer one.

Notation as in :mod:`hexdesign.constraints.interference`: leg ``i`` runs from
``A_i = R1 a_i`` to ``B_i = C + r1 R b_i``; a point of it is
``X_i(s) = A_i + s (B_i - A_i)``, ``s`` in [0, 1]; the *clearance* of two links at a
pose is the distance between their axis segments, ``min_{s, t} |D(s, t)|`` with
``D = X_i(s) - X_j(t)``, and they interfere when it is below the link diameter ``d``
(``d = 0``: when they meet). On a workspace ``B_i = c + t + R z_i`` with
``c = centre + R_n q`` and ``z_i = r1 b_i - q`` (``q`` the pivot); so

.. math:: D(s, t) = \text{const} + (s - t)(c + t_{box}) + R (s z_i - t z_j),

whose only dependence on the rotation is through ``y = s z_i - t z_j``, and
``|y| <= V_ij = max(|z_i|, |z_j|, |z_i - z_j|)`` (``|y|`` is convex in ``(s, t)``:
largest at a corner), with ``|z_i|`` at its largest at an end of the window's ``r1``
range and ``|z_i - z_j| = |r1| |b_i - b_j|``.

**Node poses.** Each motion is sampled on a grid (:func:`_workspace_nodes`,
:func:`_segment_nodes`): on a workspace, every corner of a grid of the rotation
box (``n_k`` cells of width ``w_k`` per angle) times every corner of a grid of the
translation box's two narrower axes (cells of width ``w_j``), each node being the
*segment* of centres along the widest translation axis (whose clearance the
constant-orientation machinery minimises exactly); on a reorienting segment,
``n`` sub-segments of the centre's path, each at the constant orientation of its
mid-parameter.

**Margins** (per pair, :func:`_margins`). Let ``G(p)`` be the clearance at pose
``p`` and ``G_node`` the least clearance over the node segments.

1. *First order.* Each factor of ``R`` turns by one angle, so
   ``|R y - R' y| <= |y| sum_k 2 sin(|p_k - p'_k| / 2)``; every pose of a
   workspace is within ``w_k / 2`` of a node in each angle and within
   ``sqrt(sum_j (w_j / 2)^2)`` of a node's segment in translation, and ``D``
   moves by ``|s - t| |dt| + |R y - R' y|``, so
   ``G >= G_node - delta``, ``delta = V_ij sum_k 2 sin(w_k / 4) + sqrt(sum_j w_j^2 / 4)``.
   On a reorienting segment each pose ``(R(lambda), C(lambda))`` is compared with
   ``(R_mid, C(lambda))`` on its node sub-segment: ``C`` does not move and the
   turn is at most ``|Omega| / (2 n)``: ``delta = r1max max(1, |b_i - b_j|) 2 sin(|Omega| / (4 n))``
   (``q = 0`` there).
2. *Second order* (workspaces). ``G^2 = min_k f_k`` over the configurations
   ``k = (s, t, t_a)`` (``t_a`` the position along the node segment), each
   ``f_k = |D_k|^2`` smooth in the angles and the two other translations, with
   ``d^2 f_k / dp_k^2 <= 2 V^2 + 2 |D_k| V`` (``|dR y / dp_k|, |d^2 R y / dp_k^2| <= |y|``)
   and ``d^2 f_k / dt_j^2 = 2 (s - t)^2 <= 2``. The multilinear interpolant of
   ``f_k`` over a cell is a convex combination of its corner values, each at
   least ``G_node^2``, and within ``E = sum_k w_k^2 / 8 (2 V^2 + 2 D V) + sum_j w_j^2 / 4``
   of ``f_k``. If the links came closer than ``d`` at some pose of the cell, its
   closest configuration ``k`` has ``|D_k| <= D = d + V sum_k w_k + sum_j w_j`` all
   over the cell; so ``G_node^2 >= d^2 + E`` rules that out.

So a design whose node clearance is at least ``d_eff = min(d + delta, sqrt(d^2 + E))``
for every pair keeps a clearance of ``d`` at every pose. The **inner** region is
the thick-link region (:func:`hexdesign.constraints.interference.thick.thick_regions`,
its conservative side) of the node segments, pair by pair with diameter ``d_eff``;
the **outer** region is the region of real poses, the same node segments on a
workspace (they are poses of the box), the ``n + 1`` grid poses ``(C, R)(lambda_k)``
on a reorienting segment, with the diameter ``d`` (links of no thickness: exact,
:mod:`~hexdesign.constraints.interference.exact`; thick links: the side that keeps
every design of clearance at least ``d``).

**How far from exact.** With ``mu = max (d_eff - d)`` over the pairs (the
*margin*, :attr:`InterferenceBounds.margin`) and ``tau`` the thick-link clearance
tolerance: the inner region holds every design whose least clearance over the
motion is at least ``d + mu + tau`` on a workspace (its node segments are poses),
``d + 2 mu + tau`` on a reorienting segment; every design of the outer region has a
clearance of at least ``d - mu - tau``. The band between them is measured in the
design plane by :attr:`hexdesign.Regions.gap`. The margin is first order in the
cell widths where ``d`` is small against ``sqrt(E)`` and second order where it is
large; the node count is capped (:data:`MAX_SEGMENTS`), so on large rotation
boxes the margin is what the cap allows, and it is stated.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints import Context, KindRegion
from hexdesign.constraints.interference import FEATURE, KIND, Pair, pair_regions, pairs
from hexdesign.constraints.interference.common import segments_of
from hexdesign.constraints.interference.thick import clearance_tolerance, thick_regions
from hexdesign.geometry import StackedGeometry, matrix_from_euler, platform_directions
from hexdesign.model.problem import Interference, Problem, Trajectory
from hexdesign.model.validation import trusted
from hexdesign.motions.poses import Motion, turning_motions, workspace_rotations
from hexdesign.sets import overlay
from hexdesign.sets.planar import Bound, polygonal

__all__ = ["MAX_SEGMENTS", "InterferenceBounds", "interference_bounds"]

#: Largest number of node segments (over every turning motion of a problem) on which the
#: thick-link quadtree runs; each costs of the order of 0.1 s of CPU per run.
MAX_SEGMENTS = 48

#: Bands of ``r1`` for the inner region's margins (each band: its own largest ``|r1|``).
BANDS = 8

FloatArray = NDArray[np.float64]
Window = tuple[float, float, float, float]


@dataclass(frozen=True)
class _Nodes:
    """The node segments of one motion and its cell widths.

    ``rotations`` (S, 3, 3), ``starts``/``ends`` (S, 3): the inner node segments;
    ``outer_*`` the real poses used for the outer region. ``angles`` holds the cell
    widths in the angles (radians; lambda's turn ``|Omega| / n`` on a segment),
    ``shifts`` those of the two narrower translation axes.
    """

    motion: Motion
    rotations: FloatArray
    starts: FloatArray
    ends: FloatArray
    outer_rotations: FloatArray
    outer_starts: FloatArray
    outer_ends: FloatArray
    angles: FloatArray
    shifts: FloatArray
    pivot: FloatArray
    workspace: bool


@dataclass(frozen=True)
class InterferenceBounds:
    """The interference kind over the turning motions, inner and outer.

    Attributes
    ----------
    inner, outer
        The kind's regions (allowed sets per leg; GeoJSON feature: forbidden).
    margin
        ``mu``: the largest ``d_eff - d`` over the pairs and motions (length unit).
    tolerance
        The thick-link clearance tolerance ``tau`` used (length unit).
    segments
        Node segments used (inner), over every motion.
    """

    inner: KindRegion
    outer: KindRegion
    margin: float
    tolerance: float
    segments: int


def _grid_axis(lo: float, hi: float, n: int) -> FloatArray:
    return np.array([lo]) if hi <= lo or n == 0 else np.linspace(lo, hi, n + 1)


def _workspace_nodes(problem: Problem, motion: Motion, cells: tuple[int, ...]) -> _Nodes:
    """Corners of ``cells`` = (n_u, n_v, n_w, m_b, m_c), each a segment along the widest axis."""
    ws = motion.workspace
    assert ws is not None
    lo = np.radians([r[0] for r in ws.rotation])
    hi = np.radians([r[1] for r in ws.rotation])
    axes = [_grid_axis(lo[k], hi[k], cells[k]) for k in range(3)]
    mesh = np.meshgrid(*axes, indexing="ij")
    angles = np.stack([m.reshape(-1) for m in mesh], axis=-1)
    rot = workspace_rotations(ws, problem.euler, angles)
    nominal = matrix_from_euler(problem.euler, ws.orientation)
    q = np.asarray(ws.pivot, float)
    centres = (np.asarray(ws.centre, float) + nominal @ q)[None, :] - rot @ q
    tlo = np.array([t[0] for t in ws.translation])
    thi = np.array([t[1] for t in ws.translation])
    along, others = _translation_axes(tlo, thi)
    taxes = [_grid_axis(tlo[j], thi[j], cells[3 + k]) for k, j in enumerate(others)]
    tmesh = np.meshgrid(*taxes, indexing="ij")
    offsets = np.zeros((tmesh[0].size, 3))
    for k, j in enumerate(others):
        offsets[:, j] = tmesh[k].reshape(-1)
    a0, a1 = offsets.copy(), offsets.copy()
    a0[:, along], a1[:, along] = tlo[along], thi[along]
    starts = (centres[:, None, :] + a0[None]).reshape(-1, 3)
    ends = (centres[:, None, :] + a1[None]).reshape(-1, 3)
    rots = np.repeat(rot, len(offsets), axis=0)
    widths = np.array([(hi[k] - lo[k]) / cells[k] if cells[k] else 0.0 for k in range(3)])
    shifts = np.array(
        [(thi[j] - tlo[j]) / cells[3 + k] if cells[3 + k] else 0.0 for k, j in enumerate(others)]
    )
    return _Nodes(motion, rots, starts, ends, rots, starts, ends, widths, shifts, q, True)


def _translation_axes(tlo: FloatArray, thi: FloatArray) -> tuple[int, list[int]]:
    """The widest translation axis (the node segments run along it) and the two others."""
    along = int(np.argmax(thi - tlo))
    return along, [j for j in range(3) if j != along]


def _segment_nodes(motion: Motion, n: int) -> _Nodes:
    """``n`` sub-segments at their mid orientations (inner); the ``n + 1`` grid poses (outer)."""
    from scipy.spatial.transform import Rotation, Slerp

    assert motion.ends is not None and motion.rotations is not None
    p0, p1 = (np.asarray(e, float) for e in motion.ends)
    r0, r1 = motion.rotations
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([r0, r1])))
    lam = np.linspace(0.0, 1.0, n + 1)
    mid = 0.5 * (lam[:-1] + lam[1:])
    path = p0[None, :] + lam[:, None] * (p1 - p0)[None, :]
    turn = float(Rotation.from_matrix(r0.T @ r1).magnitude())
    return _Nodes(
        motion,
        np.asarray(slerp(mid).as_matrix()).reshape(-1, 3, 3),
        path[:-1],
        path[1:],
        np.asarray(slerp(lam).as_matrix()).reshape(-1, 3, 3),
        path,
        path,
        np.array([turn / n]),
        np.zeros(0),
        np.zeros(3),
        False,
    )


def _pair_speeds(problem: Problem, q: FloatArray, r1_range: tuple[float, float]) -> FloatArray:
    """``V_ij = max(|z_i|, |z_j|, r1max |b_i - b_j|)``, ``z = r1 b - q``, per pair of :func:`pairs`."""
    b = platform_directions(problem)
    z = np.max(
        [np.linalg.norm(r * b - q[None, :], axis=1) for r in r1_range], axis=0
    )  # convex in r1: largest at an end
    r1max = max(abs(r1_range[0]), abs(r1_range[1]))
    out = [
        max(z[p.i], z[p.j], r1max * float(np.linalg.norm(b[p.i] - b[p.j]))) for p in pairs(problem)
    ]
    return np.asarray(out, float)


def _margins(nodes: _Nodes, speeds: FloatArray, d: float) -> FloatArray:
    """``d_eff`` per pair (module docstring, 1 and 2)."""
    w, u = nodes.angles, nodes.shifts
    if not nodes.workspace:
        # Compared at the same lambda with the sub-segment's mid orientation.
        return d + speeds * 2.0 * math.sin(float(w[0]) / 4.0)
    first = d + speeds * float(np.sum(2.0 * np.sin(w / 4.0))) + math.sqrt(float(np.sum(u**2)) / 4.0)
    reach = d + speeds * float(np.sum(w)) + float(np.sum(u))
    e = float(np.sum(w**2)) / 8.0 * (2.0 * speeds**2 + 2.0 * reach * speeds)
    e = e + float(np.sum(u**2)) / 4.0
    second = np.sqrt(d * d + e)
    return np.minimum(first, second)


def _free_axes(motion: Motion) -> list[int]:
    """The grid axes that have a width: angles 0-2 and translations 3-4 (workspace), 0 (segment)."""
    if motion.workspace is None:
        return [0]
    ws = motion.workspace
    free = [k for k in range(3) if ws.rotation[k][1] > ws.rotation[k][0]]
    tlo = np.array([t[0] for t in ws.translation])
    thi = np.array([t[1] for t in ws.translation])
    _, others = _translation_axes(tlo, thi)
    free += [3 + k for k, j in enumerate(others) if thi[j] > tlo[j]]
    return free


def _count(motion: Motion, cells: tuple[int, ...]) -> int:
    if motion.workspace is None:
        return cells[0]
    return math.prod(c + 1 for c in cells)


def _nodes(problem: Problem, motion: Motion, cells: tuple[int, ...]) -> _Nodes:
    if motion.workspace is None:
        return _segment_nodes(motion, cells[0])
    return _workspace_nodes(problem, motion, cells)


def _refine(
    problem: Problem, motion: Motion, speeds: FloatArray, d: float, target: float, budget: int
) -> _Nodes:
    """Cells chosen greedily: refine the axis that lowers the margin most, within ``budget``."""
    free = _free_axes(motion)
    size = 1 if motion.workspace is None else 5
    cells = tuple(1 if k in free else 0 for k in range(size))
    nodes = _nodes(problem, motion, cells)
    worst = float(np.max(_margins(nodes, speeds, d), initial=d)) - d
    while worst > target:
        best: tuple[float, tuple[int, ...], _Nodes] | None = None
        for k in free:
            trial = tuple(c + (1 if j == k else 0) for j, c in enumerate(cells))
            if _count(motion, trial) > budget:
                continue
            cand = _nodes(problem, motion, trial)
            m = float(np.max(_margins(cand, speeds, d), initial=d)) - d
            if best is None or m < best[0]:
                best = (m, trial, cand)
        if best is None or best[0] >= worst:
            break
        worst, cells, nodes = best
    return nodes


def _context(
    problem: Problem,
    rotations: FloatArray,
    starts: FloatArray,
    ends: FloatArray,
    window: Window,
    eps: float,
    bound: Bound,
    d: float,
) -> Context:
    """A constant-orientation problem with one trajectory per node segment (or pose)."""
    with trusted():
        trajectories = tuple(
            Trajectory(
                (tuple(float(v) for v in s), tuple(float(v) for v in e))  # type: ignore[arg-type]
                if np.any(s != e)
                else (tuple(float(v) for v in s),)
            )
            for s, e in zip(starts, ends, strict=True)
        )
    syn = replace(problem, trajectories=trajectories, workspaces=(), interference=Interference(d))
    n = len(rotations)
    empty3 = np.zeros((0, 3))
    geo = StackedGeometry(
        np.zeros((n, len(problem.legs), 3, 2)),
        rotations,
        empty3,
        np.zeros(0, np.intp),
        empty3,
        empty3,
        np.zeros(0, np.intp),
    )
    return Context(syn, geo, window, eps, bound)


def _node_arrays(nodes: list[_Nodes], bound: Bound) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rotations, starts and ends of the node segments: the inner ones, or the outer poses."""
    if bound == "inner":
        return (
            np.concatenate([n.rotations for n in nodes]),
            np.concatenate([n.starts for n in nodes]),
            np.concatenate([n.ends for n in nodes]),
        )
    return (
        np.concatenate([n.outer_rotations for n in nodes]),
        np.concatenate([n.outer_starts for n in nodes]),
        np.concatenate([n.outer_ends for n in nodes]),
    )


def _bands(window: Window, n: int) -> list[Window]:
    """The window cut into ``n`` bands of equal height in ``r1``."""
    edges = np.linspace(window[1], window[3], n + 1)
    return [(window[0], float(lo), window[2], float(hi)) for lo, hi in itertools.pairwise(edges)]


def _inner_forbidden(
    problem: Problem, nodes: list[_Nodes], d: float, window: Window, eps: float, tol: float
) -> tuple[list[shapely.Geometry], float]:
    """The forbidden set of every pair for the inner region, and the largest margin used.

    The window is cut into :data:`BANDS` bands of ``r1``: in each, the margins are
    those of its largest ``|r1|`` (the margins grow with ``r1``).
    """
    plist = pairs(problem)
    rot, starts, ends = _node_arrays(nodes, "inner")
    if d == 0.0 and float(np.max(_diameters(problem, nodes, d, (window[1], window[3])))) == 0.0:
        # No margin (poses only) and no thickness: the exact sets, from outside.
        return pair_regions(_context(problem, rot, starts, ends, window, eps, "inner", 0.0)), 0.0
    scale = overlay.scale_of(window)
    win = shapely.box(*window)
    base = _context(problem, rot, starts, ends, window, tol, "inner", max(d, 1e-300))
    seg = segments_of(base)
    parts: list[list[shapely.Geometry]] = [[] for _ in plist]
    mu = 0.0
    for band in _bands(window, BANDS):
        diameters = _diameters(problem, nodes, d, (band[1], band[3]))
        mu = max(mu, float(np.max(diameters - d, initial=0.0)))
        ctx = replace(base, window=band)
        for k, p in enumerate(plist):
            if p.shared != "both":
                parts[k].extend(thick_regions(ctx, (p,), seg, float(diameters[k]))[0])
    out = [
        win if p.shared == "both" else overlay.union_all(parts[k], scale=scale)
        for k, p in enumerate(plist)
    ]
    return out, mu


def _diameters(
    problem: Problem, nodes: list[_Nodes], d: float, r1_range: tuple[float, float]
) -> FloatArray:
    """``d_eff`` per pair: the largest over the motions, for designs with ``r1`` in the range."""
    out = np.full(len(pairs(problem)), d)
    for n in nodes:
        out = np.maximum(out, _margins(n, _pair_speeds(problem, n.pivot, r1_range), d))
    return out


def _outer_forbidden(
    problem: Problem, nodes: list[_Nodes], d: float, window: Window, eps: float, tol: float
) -> list[shapely.Geometry]:
    """The forbidden set of every pair at the outer (real) poses, from inside.

    ``eps`` is the regions' error bound (the exact sets' snap grid follows it), ``tol``
    the thick links' clearance tolerance.
    """
    rot, starts, ends = _node_arrays(nodes, "outer")
    if d == 0.0:  # links of no thickness: the exact sets
        return pair_regions(_context(problem, rot, starts, ends, window, eps, "outer", 0.0))
    ctx = _context(problem, rot, starts, ends, window, tol, "outer", d)
    return pair_regions(ctx)


def _kind_region(
    problem: Problem, plist: tuple[Pair, ...], forbidden: list[shapely.Geometry], window: Window
) -> KindRegion:
    scale = overlay.scale_of(window)
    win = shapely.box(*window)
    legs, why = [], []
    for leg in range(len(problem.legs)):
        mine = [
            (p, g)
            for p, g in zip(plist, forbidden, strict=True)
            if leg in (p.i, p.j) and not g.is_empty
        ]
        if not mine:
            legs.append(win)
            why.append("")
            continue
        gone = overlay.union_all([g for _, g in mine], scale=scale)
        geom = polygonal(overlay.difference(win, gone, scale=scale))
        legs.append(geom)
        if geom.is_empty:
            others = " and ".join(str(p.j + 1 if p.i == leg else p.i + 1) for p, _ in mine)
            why.append(
                f"leg {leg + 1}: its links' interference with legs {others} over the turning"
                " motions leaves no design in the window"
            )
        else:
            why.append("")
    return KindRegion(KIND, tuple(legs), tuple(why), window, FEATURE)


def interference_bounds(
    problem: Problem, window: Window, eps: float, *, max_segments: int | None = None
) -> InterferenceBounds:
    """The interference kind over every turning motion of ``problem``, inner and outer.

    Parameters
    ----------
    problem
        A problem with ``interference`` and turning motions.
    window
        ``(R1_min, r1_min, R1_max, r1_max)``.
    eps
        The regions' error bound (length unit); the margin's target.
    max_segments
        Node segments over all motions; None: :data:`MAX_SEGMENTS`.

    Returns
    -------
    InterferenceBounds
        The regions, and the margin ``mu`` and tolerance ``tau`` they are certified to.
    """
    assert problem.interference is not None
    d = float(problem.interference.link_diameter)
    motions = turning_motions(problem)
    budget = max(1, (max_segments or MAX_SEGMENTS) // max(1, len(motions)))
    tau = clearance_tolerance(eps, window)
    plist = pairs(problem)
    nodes = []
    for m in motions:
        q = np.asarray(m.workspace.pivot, float) if m.workspace is not None else np.zeros(3)
        speeds = _pair_speeds(problem, q, (window[1], window[3]))
        nodes.append(_refine(problem, m, speeds, d, tau, budget))
    mu_all = float(np.max(_diameters(problem, nodes, d, (window[1], window[3])) - d, initial=0.0))
    # The quadtree's own tolerance need not be much finer than the margin: it costs time.
    size = max(window[2] - window[0], window[3] - window[1])
    tol = clearance_tolerance(min(max(eps, 0.25 * mu_all), 1e-2 * size), window)
    inner, mu = _inner_forbidden(problem, nodes, d, window, eps, tol)
    outer = _outer_forbidden(problem, nodes, d, window, eps, tol)
    return InterferenceBounds(
        _kind_region(problem, plist, inner, window),
        _kind_region(problem, plist, outer, window),
        mu,
        tol,
        sum(len(n.starts) for n in nodes),
    )
