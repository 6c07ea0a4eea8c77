"""Leg-length limits: the paper's section 2, computed exactly.

For a leg with matrix ``M`` (see :mod:`hexdesign.geometry`) and platform centre
``C``, the squared length is ``|C + M x|^2`` for the design ``x = (R1, r1)``: a
conic in the plane (the paper's equation 4).

* **Maximum length.** ``rho^2`` is convex in lambda along a segment, so the leg
  is short enough everywhere on the segment iff it is at both ends: the allowed
  set is the intersection of the *maximal ellipses* at every path point
  (Theorem 6).
* **Minimum length.** The leg is too short somewhere on the segment ``M1 M2``
  iff ``min_lambda |M1 + lambda d + M x| < rho_min``.  The minimum is at an end,
  or at the interior closest approach ``lambda*(x) = -(M1 + M x) . d / |d|^2``.
  So the forbidden set is exactly ``E(0) U E(1) U (S n G)``, with ``E`` the
  minimal ellipses at the ends, ``S`` the strip of designs whose ``lambda*`` lies
  in (0, 1) (linear in ``x``), and ``G`` the set where the distance from the
  base point to the segment's line, ``|P (M1 + M x)|`` with ``P`` the projector
  orthogonal to ``d``, is below ``rho_min``.  No lambda is sampled.

Degenerate cases come out of :func:`hexdesign.planar.quadratic_sets` by
themselves: an ellipse becomes a strip when ``R b_i = +-a_i`` (alpha_i = beta_i
at zero tilt), ``G`` becomes a strip when ``d`` lies in the plane of ``a_i`` and
``R b_i`` (a horizontal segment at zero tilt, the paper's trajectory 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints import Context, KindRegion, label_trajectory
from hexdesign.geometry import StackedGeometry, row_labels
from hexdesign.model.problem import Problem
from hexdesign.sets.planar import (
    EMPTY,
    Bound,
    QuadraticSets,
    Strips,
    intersect_groups,
    polygonal,
    quadratic_set_family,
    quadratic_sets,
    strip_polygons,
)

__all__ = ["FEATURE", "KIND", "applies", "compute", "leg_sets", "max_ellipse_boxes"]

KIND = "length"
FEATURE: Literal["allowed", "forbidden"] = "allowed"


def applies(problem: Problem) -> bool:
    """Leg lengths always constrain the design."""
    return True


def _limits(problem: Problem) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    rho_min = np.array([leg.rho_min for leg in problem.legs], float)
    rho_max = np.array([leg.rho_max for leg in problem.legs], float)
    return rho_min, rho_max


def _point_sets(
    geo: StackedGeometry,
    rho: NDArray[np.float64],
    rows: NDArray[np.intp] | None = None,
    ctx: Context | None = None,
    bound: Bound = "plain",
) -> QuadraticSets:
    """The ellipses ``|C + M_i x| <= rho_i`` at path points (all, or ``rows``), ordered (leg, point).

    With ``ctx``, fitted to its window and eps for polygons of ``bound``
    (:func:`~hexdesign.planar.quadratic_set_family`).
    """
    return _point_set_family(geo, (rho,), rows, ctx, (bound,))[0]


def _point_set_family(
    geo: StackedGeometry,
    rhos: tuple[NDArray[np.float64], ...],
    rows: NDArray[np.intp] | None = None,
    ctx: Context | None = None,
    bounds: tuple[Bound, ...] | None = None,
) -> tuple[QuadraticSets, ...]:
    """:func:`_point_sets` for several radii per leg, sharing one classification."""
    rows = np.arange(len(geo.points)) if rows is None else rows
    M = geo.M[geo.point_traj[rows]]  # (n_pts, n_legs, 3, 2)
    n_pts, n_legs = M.shape[:2]
    L = np.swapaxes(M, 0, 1).reshape(-1, 3, 2)
    m = np.broadcast_to(geo.points[rows], (n_legs, n_pts, 3)).reshape(-1, 3)
    rho2s = tuple(np.repeat(rho**2, n_pts) for rho in rhos)
    if ctx is None:
        return quadratic_set_family(L, m, rho2s)
    return quadratic_set_family(L, m, rho2s, window=ctx.window, eps=ctx.eps, bounds=bounds)


def _end_sets(
    geo: StackedGeometry, problem: Problem, ctx: Context | None = None
) -> tuple[QuadraticSets, QuadraticSets]:
    """The maximal and minimal ellipses at the distinct path points (cached on ``geo``).

    With ``ctx``, fitted to its window and eps, with the allowed and forbidden bounds.
    Only sets of rank one depend on those; without any, the sets classified without
    a window (for the default window) serve as they are.
    """
    rho_min, rho_max = _limits(problem)
    base = ("end_sets", rho_min.tobytes(), rho_max.tobytes())
    key = base if ctx is None else (*base, ctx.window, ctx.eps, ctx.bound)
    if key not in geo.cache:
        free = geo.cache.get(base)
        if free is not None and not any(map(_has_rank_one, free)):
            geo.cache[key] = free
        else:
            bounds = None if ctx is None else (ctx.allowed_bound, ctx.forbidden_bound)
            geo.cache[key] = _point_set_family(
                geo, (rho_max, rho_min), _distinct_points(geo), ctx, bounds
            )
    out: tuple[QuadraticSets, QuadraticSets] = geo.cache[key]
    return out


def _has_rank_one(sets: QuadraticSets) -> bool:
    """Whether sets classified without a window may have rank one (or zero).

    Those come out as strips, or empty with semi-axes 1; an empty set of rank two
    has semi-axes 0 (:func:`~hexdesign.planar.quadratic_set_family`).
    """
    return bool(np.any((sets.kind == 2) | ((sets.kind == 0) & (sets.semi[:, 0] != 0.0))))


def _distinct_points(geo: StackedGeometry) -> NDArray[np.intp]:
    """Indices of the path points that differ in position or orientation (shared starts count once)."""
    if "distinct_points" not in geo.cache:
        geo.cache["distinct_points"] = _find_distinct_points(geo)
    out: NDArray[np.intp] = geo.cache["distinct_points"]
    return out


def _find_distinct_points(geo: StackedGeometry) -> NDArray[np.intp]:
    orient = row_labels(geo.rotations.reshape(len(geo.rotations), 9))
    key = np.column_stack([orient[geo.point_traj], geo.points])
    labels = row_labels(key)
    # The first point of each label, in the original order.
    first = np.full(int(labels.max(initial=-1)) + 1, len(labels), dtype=np.intp)
    np.minimum.at(first, labels, np.arange(len(labels)))
    return np.sort(first)


def _segment_sets(
    geo: StackedGeometry,
    rho_min: NDArray[np.float64],
    ctx: Context | None = None,
    boxes: NDArray[np.float64] | None = None,
) -> tuple[QuadraticSets, Strips, NDArray[np.intp]]:
    """The sets ``G`` (distance to the line below rho_min) and ``S`` (lambda* inside), per (leg, segment).

    With ``ctx``, ``G`` is fitted to its window and eps for forbidden polygons
    (:func:`~hexdesign.planar.quadratic_set_family`). With ``boxes`` (one per leg),
    only the rows whose strip ``S`` meets its leg's box are kept (``G n S`` cannot
    meet the box otherwise). Returns ``G``, ``S`` and the rows kept, in (leg,
    segment) order.
    """
    M = geo.M[geo.segment_traj]  # (n_seg, n_legs, 3, 2)
    n_seg, n_legs = M.shape[:2]
    d = geo.ends - geo.starts
    length = np.linalg.norm(d, axis=1)
    e = d / length[:, None]  # unit direction: keeps the tests below scale-free
    # P = I - e e^T, the projector orthogonal to e: P M = M - e (M^T e)^T, written
    # with broadcasting (einsum takes slow paths on these small batched products).
    w = np.sum(M * e[:, None, :, None], axis=2)  # M^T e, (n_seg, n_legs, 2)
    PM = M - e[:, None, :, None] * w[:, :, None, :]  # (n_seg, n_legs, 3, 2)
    me = np.sum(geo.starts * e, axis=1)
    Pm = geo.starts - me[:, None] * e
    # 0 < lambda* < 1  <=>  -|d| - M1.e < (M^T e) . x < -M1.e
    S = Strips.from_linear(
        np.swapaxes(w, 0, 1).reshape(-1, 2), np.tile(-length - me, n_legs), np.tile(-me, n_legs)
    )
    rows = np.arange(n_legs * n_seg)
    if boxes is not None:
        rows = np.flatnonzero(S.meets_boxes(boxes[np.repeat(np.arange(n_legs), n_seg)]))
        S = Strips(S.u[rows], S.lo[rows], S.hi[rows])
    L = np.swapaxes(PM, 0, 1).reshape(-1, 3, 2)[rows]
    m = np.broadcast_to(Pm, (n_legs, n_seg, 3)).reshape(-1, 3)[rows]
    rho2 = np.repeat(rho_min**2, n_seg)[rows]
    if ctx is None:
        G = quadratic_sets(L, m, rho2)
    else:
        G = quadratic_sets(L, m, rho2, window=ctx.window, eps=ctx.eps, bound=ctx.forbidden_bound)
    return G, S, rows


def leg_sets(ctx: Context) -> tuple[NDArray[np.object_], NDArray[np.object_]]:
    """The polygons of every leg: maximal ellipses (n_legs, n_points) and minimal pieces (n_legs, k).

    The allowed set of leg ``i`` is the intersection of ``maximal[i]`` minus the
    union of ``minimal[i]``.
    """
    geo = ctx.geometry
    rho_min, rho_max = _limits(ctx.problem)
    n_legs = len(rho_min)
    allowed, forbidden = ctx.allowed_bound, ctx.forbidden_bound
    maximal = _point_sets(geo, rho_max, None, ctx, allowed).polygons(ctx.window, ctx.eps, allowed)
    maximal = maximal.reshape(n_legs, -1)
    minsets = _point_sets(geo, rho_min, None, ctx, forbidden)
    pieces = [minsets.polygons(ctx.window, ctx.eps, forbidden)]
    if len(geo.starts):
        G, S, _ = _segment_sets(geo, rho_min, ctx)
        g = G.polygons(ctx.window, ctx.eps, ctx.forbidden_bound)
        s = strip_polygons(S, ctx.window)
        live = ~(shapely.is_empty(g) | shapely.is_empty(s))
        gs = np.full(len(g), EMPTY, dtype=object)
        gs[live] = shapely.intersection(g[live], s[live])
        pieces.append(gs)
    minimal = np.concatenate([p.reshape(n_legs, -1) for p in pieces], axis=1)
    return maximal, minimal


def _allowed(maximal: NDArray[np.object_], minimal: NDArray[np.object_]) -> NDArray[np.object_]:
    """Per row: intersection of ``maximal`` minus union of the ``minimal`` pieces that meet it."""
    inter = shapely.intersection_all(maximal, axis=1)
    inter = np.asarray(inter, dtype=object).reshape(-1)
    out = np.full(len(inter), EMPTY, dtype=object)
    for i, region in enumerate(inter):
        if region.is_empty:
            continue
        shapely.prepare(region)
        row = minimal[i]
        hits = row[shapely.intersects(region, row)]
        if len(hits):
            region = shapely.difference(region, shapely.union_all(hits))
        out[i] = polygonal(region)
    return out


def compute(ctx: Context, *, exempt: Sequence[shapely.Geometry] | None = None) -> KindRegion:
    """The leg-length allowable region of every leg.

    The maximal ellipses are intersected with :func:`~hexdesign.planar.intersect_groups`
    (only the ellipses that cut the result, drawn from the exact arcs of its
    boundary); then only the minimal pieces whose bounding box meets that
    intersection are turned into polygons. ``exempt``, per leg, is a set of designs
    known to keep the minimal length at every pose (the turning motions' rotation-free
    sets, :mod:`hexdesign.motions.minimal`): the minimal pieces are not subtracted there.
    """
    geo = ctx.geometry
    rho_min = _limits(ctx.problem)[0]
    n_legs = len(rho_min)
    rows = _distinct_points(geo)
    n_pts = len(rows)
    maxsets = _end_sets(geo, ctx.problem, ctx)[0]
    inter = intersect_groups(
        maxsets, np.repeat(np.arange(n_legs), n_pts), n_legs, ctx.window, ctx.eps, ctx.allowed_bound
    )
    # Where exempt, no piece removes anything: only the pieces meeting the rest count,
    # and only their parts within its bounds (each leg's pieces are drawn there).
    meets = np.full(n_legs, EMPTY, dtype=object)
    for i in range(n_legs):
        if exempt is not None and not exempt[i].is_empty and not inter[i].is_empty:
            meets[i] = polygonal(shapely.difference(inter[i], exempt[i]))
        else:
            meets[i] = inter[i]
    boxes = np.array([g.bounds if not g.is_empty else (np.inf,) * 4 for g in meets])
    pieces = _minimal_pieces(ctx, rho_min, boxes, rows, by_leg=exempt is not None)
    legs = np.full(n_legs, EMPTY, dtype=object)
    for i in range(n_legs):
        if inter[i].is_empty:
            continue
        region = inter[i]
        row = pieces[i]
        if len(row) and not meets[i].is_empty:
            free = exempt is not None and not exempt[i].is_empty
            shapely.prepare(meets[i])
            hits = row[shapely.intersects(meets[i], row)]
            if len(hits):
                forbidden = shapely.union_all(hits)
                if free:
                    forbidden = shapely.difference(forbidden, exempt[i])  # type: ignore[index]
                region = shapely.difference(region, forbidden)
        legs[i] = polygonal(region)
    why = tuple(_why_empty(ctx, i) if legs[i].is_empty else "" for i in range(n_legs))
    return KindRegion(KIND, tuple(legs), why, ctx.window, FEATURE)


def _minimal_pieces(
    ctx: Context,
    rho_min: NDArray[np.float64],
    boxes: NDArray[np.float64],
    rows: NDArray[np.intp],
    *,
    by_leg: bool = False,
) -> list[NDArray[np.object_]]:
    """Per leg, the polygons of the minimal pieces whose bounding box meets ``boxes[leg]``.

    ``by_leg``: each leg's pieces drawn within its box (grown by eps) rather than the
    window: fewer vertices where the boxes are small (the designs a rotation-free set
    leaves), more calls where they are not (one per leg).
    """
    geo = ctx.geometry
    n_legs, n_pts, n_seg = len(rho_min), len(rows), len(geo.starts)
    bound = ctx.forbidden_bound
    ends = _end_sets(geo, ctx.problem, ctx)[1]
    end_leg = np.repeat(np.arange(n_legs), n_pts)
    keep = ends.meets_boxes(boxes[end_leg])
    windows: list[tuple[float, float, float, float] | None] = (
        _leg_windows(boxes, ctx.window, ctx.eps) if by_leg else [ctx.window] * n_legs
    )
    polys = [_drawn(ends.take(np.flatnonzero(keep)), end_leg[keep], windows, ctx.eps, bound)]
    owner = [end_leg[keep]]
    traj = [np.tile(geo.point_traj[rows], n_legs)[keep]]
    if n_seg:
        G, S, rows_kept = _segment_sets(geo, rho_min, ctx, boxes)
        seg_leg = rows_kept // n_seg
        keep = G.meets_boxes(boxes[seg_leg]) & G.meets_strips(S)
        idx = np.flatnonzero(keep)
        g = _drawn(G.take(idx), seg_leg[idx], windows, ctx.eps, bound)
        s = np.full(len(idx), EMPTY, dtype=object)
        distinct = sorted({w for w in windows if w is not None})
        which = np.array([-1 if w is None else distinct.index(w) for w in windows], np.intp)
        for k, win in enumerate(distinct):  # the strips of the legs with that window
            on = np.flatnonzero(which[seg_leg[idx]] == k)
            if len(on):
                s[on] = strip_polygons(Strips(S.u[idx[on]], S.lo[idx[on]], S.hi[idx[on]]), win)
        live = ~(shapely.is_empty(g) | shapely.is_empty(s))
        gs = np.full(len(g), EMPTY, dtype=object)
        gs[live] = shapely.intersection(g[live], s[live])
        polys.append(gs)
        owner.append(seg_leg[idx])
        traj.append(geo.segment_traj[rows_kept[idx] % n_seg])
    allp = np.concatenate(polys)
    own = np.concatenate(owner)
    nonempty = ~shapely.is_empty(allp)
    if geo.convex_groups is not None:
        groups = geo.convex_groups[np.concatenate(traj)]
        return [_convex_hulls(allp[m], groups[m]) for m in (own == i for i in range(n_legs))]
    return [allp[(own == i) & nonempty] for i in range(n_legs)]


def _leg_windows(
    boxes: NDArray[np.float64], window: tuple[float, float, float, float], eps: float
) -> list[tuple[float, float, float, float] | None]:
    """Per leg, where its minimal pieces are drawn: its box grown by ``eps``, within
    ``window`` (None when nothing of it is left). Only the pieces' parts within the
    box can remove anything, and a piece drawn in a smaller window has fewer vertices."""
    out: list[tuple[float, float, float, float] | None] = []
    for b in boxes:
        lo = np.maximum(b[:2] - eps, window[:2])
        hi = np.minimum(b[2:] + eps, window[2:])
        ok = bool(np.all(np.isfinite(b)) and np.all(hi > lo))
        out.append((float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])) if ok else None)
    return out


def _drawn(
    sets: QuadraticSets,
    leg: NDArray[np.intp],
    windows: list[tuple[float, float, float, float] | None],
    eps: float,
    bound: Bound,
) -> NDArray[np.object_]:
    """The polygons of ``sets``, each drawn within its leg's window (empty without one)."""
    first = windows[0] if windows else None
    if first is not None and all(w == first for w in windows):  # one window: one call
        return sets.polygons(first, eps, bound)
    out = np.full(len(sets), EMPTY, dtype=object)
    for i, win in enumerate(windows):
        on = np.flatnonzero(leg == i)
        if len(on) and win is not None:
            out[on] = sets.take(on).polygons(win, eps, bound)
    return out


def _convex_hulls(pieces: NDArray[np.object_], groups: NDArray[np.intp]) -> NDArray[np.object_]:
    """The convex hull of each group's pieces (the groups of ``geometry.convex_groups``).

    A group's exact forbidden set is convex and holds its pieces, so the hull of
    inscribed pieces lies in it, and the hull of circumscribed ones (each within
    ``eps`` of it) within ``eps`` of it: the bound and the error of the pieces hold
    for the hull, which is one polygon a group instead of up to twenty.
    """
    keep = ~shapely.is_empty(pieces)
    if not keep.any():
        return np.empty(0, dtype=object)
    _, label = np.unique(groups[keep], return_inverse=True)
    order = np.argsort(label, kind="stable")
    bags = shapely.geometrycollections(pieces[keep][order], indices=label[order])
    hulls = np.asarray(shapely.convex_hull(bags), dtype=object)
    return hulls[shapely.get_type_id(hulls) == 3]  # polygons (points and lines have no area)


def _why_empty(ctx: Context, leg: int) -> str:
    """Name the trajectory (or the point) that leaves leg ``leg`` no design."""
    problem, geo = ctx.problem, ctx.geometry
    lim = problem.legs[leg]
    maximal_all, minimal_all = leg_sets(ctx)
    maximal, minimal = maximal_all[leg], minimal_all[leg]
    empty_max = np.flatnonzero(shapely.is_empty(maximal))
    if len(empty_max):
        p = empty_max[0]
        t = int(geo.point_traj[p])
        x, y, z = geo.points[p]
        return (
            f"leg {leg + 1}: no design in the window keeps it within rho_max = {lim.rho_max:g} "
            f"at point ({x:g}, {y:g}, {z:g}) of {label_trajectory(problem, t)}"
        )
    piece_traj = np.concatenate([geo.point_traj, geo.segment_traj])
    for t in range(len(problem.trajectories)):
        mine = maximal[geo.point_traj == t]
        if shapely.intersection_all(mine).is_empty:
            return (
                f"leg {leg + 1}: no design keeps it within rho_max = {lim.rho_max:g} "
                f"all along {label_trajectory(problem, t)}"
            )
        if _allowed(mine[None], minimal[None, piece_traj == t])[0].is_empty:
            return (
                f"leg {leg + 1}: on {label_trajectory(problem, t)}, every design short enough "
                f"(rho_max = {lim.rho_max:g}) is too short (rho_min = {lim.rho_min:g}) somewhere"
            )
    return f"leg {leg + 1}: each trajectory alone is feasible, but not all of them together"


def max_ellipse_boxes(problem: Problem, geo: StackedGeometry) -> NDArray[np.float64]:
    """Per leg, the box ``(R1lo, r1lo, R1hi, r1hi)`` of the intersection of its maximal ellipses' boxes.

    Unbounded directions (strips) give infinite sides; an empty intersection
    gives ``lo > hi``.
    """
    _, rho_max = _limits(problem)
    sets = _end_sets(geo, problem)[0]
    n_legs = len(rho_max)
    half = np.sqrt(np.einsum("nij,nj->ni", sets.axes**2, sets.semi**2))
    lo = sets.center - half
    hi = sets.center + half
    unbounded = sets.kind != 3
    lo[unbounded] = -np.inf
    hi[unbounded] = np.inf
    empty = sets.kind == 0
    lo[empty] = np.inf
    hi[empty] = -np.inf
    lo = lo.reshape(n_legs, -1, 2).max(axis=1)
    hi = hi.reshape(n_legs, -1, 2).min(axis=1)
    return np.concatenate([lo, hi], axis=1)
