r"""The planar sets of the motions that turn: inner and outer, from the sample poses.

For each turning motion (:mod:`hexdesign.motions.poses`) the nodes of a grid are
turned into constant-orientation poses, and today's exact planar machinery does
the rest:

* **lengths** (:mod:`hexdesign.constraints.lengths`): at each node the translation
  box's corners (maximal length: ``|v|`` is convex in ``t``) and its edges, as
  segments, whose exact minimal-length sets are the "capsules"; the box's faces
  add three slabs (``-v`` in the box grown by ``rho_min`` along one axis: straight
  edges, exact). The union of capsules and slabs is exactly the set of designs
  whose leg comes within ``rho_min`` of the origin for some translation.
* **joints**: at each node and translation corner, every face is a half-plane and
  every cone a plane section of a cone (:mod:`hexdesign.sets.conics`).

The *outer* sets are these, exact at the nodes: a subset of the poses, so they
hold every design that works at every pose. The *inner* sets tighten every
constraint by each node's margins (:class:`~hexdesign.motions.poses.Grid`): the
maximal length by ``e_base``, the minimal length's squared distance by ``e_min``,
a face ``n . v <= 0`` to ``n . v <= -e`` (``e`` the base or platform margin), a
cone by moving its apex ``e / sin h`` along its axis (the cone eroded by ``e``).
Between the nodes the margins bound how far any pose of a cell can be from a
convex combination of the nodes' values, so an inner set holds no design that
fails at some pose.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints import Context, KindRegion
from hexdesign.constraints import lengths as length_kind
from hexdesign.constraints.joints import limit_table
from hexdesign.geometry import StackedGeometry, base_directions, platform_directions
from hexdesign.model.problem import Leg, Problem, Trajectory
from hexdesign.model.validation import trusted
from hexdesign.motions.poses import SPAN, Grid
from hexdesign.sets import overlay
from hexdesign.sets.conics import ConeSections, cone_sections
from hexdesign.sets.planar import EMPTY, Bound, Strips, polygonal, strip_polygons
from hexdesign.sets.threads import thread_map

__all__ = ["CHUNK", "joint_region", "length_region", "pose_geometry"]

#: Most sample rotations whose length sets are drawn in one go (bounds the vertices).
CHUNK = 256

FloatArray = NDArray[np.float64]
Window = tuple[float, float, float, float]


def _leg_matrices(problem: Problem, rotations: FloatArray) -> FloatArray:
    """``M = [-a_i, R b_i]`` per rotation and leg, (n, n_legs, 3, 2)."""
    a = base_directions(problem)
    p = np.einsum("nij,lj->nli", rotations, platform_directions(problem))
    return np.stack([np.broadcast_to(-a, p.shape), p], axis=-1)


def pose_geometry(problem: Problem, grids: list[Grid]) -> tuple[StackedGeometry, list[str]]:
    """Every node of every grid, with its translation box's edges as segments.

    One trajectory per (node, edge); a box of one point gives one point per node.
    The trajectories of a node form one of the geometry's ``convex_groups``.
    """
    rotations: list[FloatArray] = []
    starts: list[FloatArray] = []
    ends: list[FloatArray] = []
    names: list[str] = []
    groups: list[NDArray[np.intp]] = []
    offset = 0
    for g in grids:
        s, e = g.edges()
        n_nodes = len(g.rotations)
        # A node's edges: one rotation, the edges of one box of centres (convex).
        groups.append(offset + np.repeat(np.arange(n_nodes), len(s)))
        offset += n_nodes
        rotations.append(np.repeat(g.rotations, len(s), axis=0))
        starts.append((g.centres[:, None, :] + s[None]).reshape(-1, 3))
        ends.append((g.centres[:, None, :] + e[None]).reshape(-1, 3))
        names.extend(f"{g.motion.label} pose {k}" for k in range(n_nodes) for _ in range(len(s)))
    rot = np.concatenate(rotations)
    m1, m2 = np.concatenate(starts), np.concatenate(ends)
    moving = np.any(m1 != m2, axis=1)
    n_traj = len(rot)
    # Points: both ends of each moving trajectory, the one point of the others.
    counts = np.where(moving, 2, 1)
    point_traj = np.repeat(np.arange(n_traj), counts)
    points = np.empty((len(point_traj), 3))
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    points[first] = m1
    points[first[moving] + 1] = m2[moving]
    geo = StackedGeometry(
        _leg_matrices(problem, rot),
        rot,
        points,
        point_traj,
        m1[moving],
        m2[moving],
        np.flatnonzero(moving),
        convex_groups=np.concatenate(groups),
    )
    return geo, names


def _synthetic(problem: Problem, legs: tuple[Leg, ...], names: list[str]) -> Problem:
    """A problem that carries the legs' limits and the poses' names (for messages)."""
    with trusted():  # the legs' limits come checked, the names are ours
        trajectories = tuple(Trajectory(((0.0, 0.0, 0.0),), name=name) for name in names)
        return replace(problem, legs=legs, trajectories=trajectories, workspaces=())


def length_region(
    problem: Problem,
    grids: list[Grid],
    window: Window,
    eps: float,
    bound: Bound,
    *,
    exempt: list[shapely.Geometry] | None = None,
    cache: dict[Any, Any] | None = None,
) -> KindRegion:
    """The leg-length sets of every leg over the grids' motions (``bound`` inner or outer).

    Plain is the outer set (exact at the nodes). ``exempt``, per leg: designs that
    keep their minimal length at every pose of every motion
    (:func:`hexdesign.motions.minimal.rotation_free_sets`); no minimal set is
    subtracted there (and only the pieces that meet the rest are drawn, within its
    bounds). For the outer sets this changes nothing but the work: their pieces lie
    in the exact forbidden sets, which miss those designs. ``cache`` (inner only): a dict kept between calls (the rounds of
    a refinement) holding each chunk's sets, keyed by what they depend on: a chunk
    of nodes the last round left unchanged is not drawn again.
    """
    n_legs = len(problem.legs)
    scale = overlay.scale_of(window)
    parts = _uniform_parts(grids, bound, blocks=cache is not None)
    keys = [
        _chunk_key(g, window, eps, exempt) if cache is not None and bound == "inner" else None
        for g in parts
    ]
    todo = [k for k, key in enumerate(keys) if key is None or key not in cache]  # type: ignore[operator]
    within = _within_window(exempt, window, cache)
    fresh = thread_map(
        lambda k: _chunk_sets(problem, parts[k], window, eps, bound, within),
        todo,
        cost=[len(parts[k].rotations) for k in todo],
    )
    drawn = dict(zip(todo, fresh, strict=True))
    results: list[list[shapely.Geometry]] = [[] for _ in range(n_legs)]
    why = [""] * n_legs
    for k, key in enumerate(keys):
        sets, reasons = drawn[k] if k in drawn else cache[key]  # type: ignore[index]
        if key is not None and k in drawn:
            cache[key] = drawn[k]  # type: ignore[index]
        for i in range(n_legs):
            results[i].append(sets[i])
            why[i] = why[i] or reasons[i]
    legs_out = thread_map(lambda r: overlay.intersection_all(r, scale=scale), results)
    for i in range(n_legs):
        if legs_out[i].is_empty and not why[i]:
            why[i] = (
                f"leg {i + 1}: no design keeps its length within limits over every turning motion"
            )
    return KindRegion("length", tuple(legs_out), tuple(why), window, "allowed")


def _within_window(
    exempt: list[shapely.Geometry] | None, window: Window, cache: dict[Any, Any] | None
) -> list[shapely.Geometry] | None:
    """``exempt`` clipped to ``window`` (kept in ``cache``): every set of a chunk lies in
    the window, so only that part of the exempt sets counts, and it has fewer vertices
    to cut with (on the motion base 131 of 743 within the robot's box)."""
    if exempt is None:
        return None
    key = ("exempt", id(exempt), window)
    if cache is not None and key in cache:
        out: list[shapely.Geometry] = cache[key]
        return out
    box, scale = shapely.box(*window), overlay.scale_of(window)
    out = [overlay.intersection(e, box, scale=scale) for e in exempt]  # clip_by_rect may be invalid
    if cache is not None:
        cache[key] = out
    return out


def _chunk_sets(
    problem: Problem,
    g: Grid,
    window: Window,
    eps: float,
    bound: Bound,
    exempt: list[shapely.Geometry] | None,
) -> tuple[list[shapely.Geometry], list[str]]:
    """One chunk's length set of every leg, and why each is empty ("" when it is not)."""
    n_legs = len(problem.legs)
    rho_min = np.array([leg.rho_min for leg in problem.legs], float)
    rho_max = np.array([leg.rho_max for leg in problem.legs], float)
    scale = overlay.scale_of(window)
    if bound == "inner":
        top = rho_max - g.e_base[0]
        low = np.sqrt(rho_min**2 + g.e_min[0])
    else:
        top, low = rho_max, rho_min
    dead = ~(top > low)
    legs = tuple(
        replace(leg, rho_min=float(lo), rho_max=float(hi))
        if not d
        else replace(leg, rho_min=0.0, rho_max=1.0)
        for leg, lo, hi, d in zip(problem.legs, low, top, dead, strict=True)
    )
    geo, names = pose_geometry(problem, [g])
    syn = _synthetic(problem, legs, names)
    region = length_kind.compute(Context(syn, geo, window, eps, bound), exempt=exempt)
    boxes = np.array([g_.bounds if not g_.is_empty else (np.inf,) * 4 for g_ in region.legs], float)
    slabs = _slabs(problem, g, low, window, boxes)
    sets, why = [], []
    for i in range(n_legs):
        geom = EMPTY if dead[i] else region.legs[i]
        reason = ""
        if dead[i]:
            reason = (
                f"leg {i + 1}: the margins of {g.motion.label} leave no length range"
                " (rho_max - margin <= rho_min + margin); refine"
            )
        elif geom.is_empty:
            reason = region.why_empty[i]
        if not geom.is_empty and len(slabs[i]):
            hits = slabs[i][shapely.intersects(geom, slabs[i])]
            if len(hits):
                forbidden = overlay.union_all(hits, scale=scale)
                if exempt is not None and not exempt[i].is_empty:
                    forbidden = overlay.difference(forbidden, exempt[i], scale=scale)
                geom = overlay.difference(geom, forbidden, scale=scale)
        sets.append(geom)
        why.append(reason)
    return sets, why


def _uniform_parts(grids: list[Grid], bound: Bound, *, blocks: bool = True) -> list[Grid]:
    """The grids' nodes in groups of equal margins (one group per level) for ``inner``,
    in chunks of at most :data:`CHUNK` nodes (each chunk's conics are drawn at once).

    With ``blocks``, on a lattice, the inner groups are cut by first cell too (the nodes
    of one level and one first cell, a node on the box's far faces with the last cell),
    so that a refinement's next round finds the same chunks where it changed nothing;
    without (no chunk is kept between calls), fewer and larger chunks.
    """
    out: list[Grid] = []
    for g in grids:
        levels = np.unique(g.level) if bound == "inner" else [None]
        for level in levels:
            rows = np.arange(len(g.level)) if level is None else np.flatnonzero(g.level == level)
            if blocks and level is not None and g.lattice is not None:
                last = np.maximum(np.array(g.leaves.base), 1) - 1
                block = np.minimum(g.lattice[rows] // SPAN, last)
                _, label = np.unique(block, axis=0, return_inverse=True)
                order = np.argsort(label.reshape(-1), kind="stable")
                cuts = np.flatnonzero(np.diff(label.reshape(-1)[order])) + 1
                groups = np.split(rows[order], cuts)
            else:
                groups = [rows]
            for part in groups:
                out.extend(g.subset(part[k : k + CHUNK]) for k in range(0, len(part), CHUNK))
    return out


def _chunk_key(
    g: Grid, window: Window, eps: float, exempt: list[shapely.Geometry] | None
) -> tuple[Any, ...] | None:
    """What a chunk's inner length sets depend on (None when its nodes are off the lattice)."""
    if g.lattice is None:
        return None
    return (
        g.motion.label,
        window,
        eps,
        None if exempt is None else id(exempt),
        g.lattice.tobytes(),
        g.level.tobytes(),
        g.unit_base.tobytes(),
        g.unit_min.tobytes(),
    )


def _slabs(
    problem: Problem, g: Grid, rho: FloatArray, window: Window, boxes: FloatArray
) -> list[NDArray[np.object_]]:
    """Per leg, the face slabs of the translation box at every node (forbidden, exact).

    Only slabs whose three strips all meet the leg's box ``boxes[leg]`` are built.
    """
    lo, hi = g.box
    width = hi - lo
    n_legs = len(problem.legs)
    n_nodes = len(g.centres)
    out: list[list[shapely.Geometry]] = [[] for _ in range(n_legs)]
    M = _leg_matrices(problem, g.rotations)  # (n, L, 3, 2)
    leg_boxes = np.tile(boxes, (n_nodes, 1))
    for k in range(3):
        others = [j for j in range(3) if j != k]
        if not all(width[j] > 0 for j in others):
            continue
        grow = np.zeros((n_legs, 3))
        grow[:, k] = rho
        # -(C + M x) in [lo - grow, hi + grow]  <=>
        # M_j . x in [-hi_j - grow_j - C_j, -lo_j + grow_j - C_j]
        strips = []
        for j in range(3):
            w = M[:, :, j, :].reshape(-1, 2)
            c = np.repeat(g.centres[:, j], n_legs)
            gj = np.tile(grow[:, j], n_nodes)
            strips.append(Strips.from_linear(w, -hi[j] - gj - c, -lo[j] + gj - c))
        live = np.flatnonzero(np.all([s.meets_boxes(leg_boxes) for s in strips], axis=0))
        if not len(live):
            continue
        polys = None
        for st in strips:
            p = strip_polygons(Strips(st.u[live], st.lo[live], st.hi[live]), window)
            polys = p if polys is None else shapely.intersection(polys, p)
        assert polys is not None
        for row, q in zip(live, polys, strict=True):
            if not q.is_empty:
                out[int(row % n_legs)].append(polygonal(q))
    return [np.array([q for q in row if not q.is_empty], dtype=object) for row in out]


def joint_region(
    problem: Problem, grids: list[Grid], window: Window, eps: float, bound: Bound
) -> KindRegion:
    """The joint-limit sets of every leg over the grids' motions (inner, or outer = plain).

    Each leg's set is an intersection of convex sets (half-planes, cone sections):
    it is cut from the window by :func:`_convex_cut`.
    """
    table = limit_table(problem)
    n_legs = len(problem.legs)
    lines: list[list[FloatArray]] = [[] for _ in range(n_legs)]
    cone_parts: list[list[tuple[FloatArray, FloatArray, FloatArray, FloatArray]]] = [
        [] for _ in range(n_legs)
    ]
    for g in grids:
        corners = g.corners
        rot = np.repeat(g.rotations, len(corners), axis=0)
        C = (g.centres[:, None, :] + corners[None]).reshape(-1, 3)
        n_pts = len(C)
        M = _leg_matrices(problem, rot)[:, table.leg]  # (P, q, 3, 2)
        vec = table.base_vectors(rot)  # (P, q, 3)
        unit = vec / np.linalg.norm(vec, axis=-1, keepdims=True)
        # Per (node, translation corner) and limit: the margin of the limit's frame
        # (a cone about the platform's normal: the smaller e_axial, see Grid).
        platform = (table.joint == "platform")[None, :]
        margin = np.where(
            platform,
            np.where(table.axial[None, :], g.e_axial[:, table.leg], g.e_platform[:, table.leg]),
            g.e_base[:, table.leg],
        ).repeat(len(corners), axis=0)
        if bound != "inner":
            margin = np.zeros_like(margin)
        for q in range(len(table)):
            i = int(table.leg[q])
            if not table.is_cone[q]:
                w = np.einsum("pij,pi->pj", M[:, q], unit[:, q])
                level = -np.einsum("pi,pi->p", C, unit[:, q]) - margin[:, q]
                lines[i].append(np.column_stack([w, level]))
                continue
            # The cone eroded by e (the points whose ball of radius e lies in it) is the
            # cone whose apex moved by e / sin h along its axis (h <= 90 degrees).
            shift = margin[:, q] / np.sin(np.radians(table.half_angle[q]))
            half = np.full(n_pts, table.half_angle[q])
            cone_parts[i].append((unit[:, q], half, C - shift[:, None] * unit[:, q], M[:, q]))

    def cut(i: int) -> tuple[shapely.Geometry, str]:
        faces = np.concatenate(lines[i]) if lines[i] else np.zeros((0, 3))
        parts = cone_parts[i]
        cones = cone_sections(
            np.concatenate([p[0] for p in parts]) if parts else np.zeros((0, 3)),
            np.concatenate([p[1] for p in parts]) if parts else np.zeros(0),
            np.concatenate([p[2] for p in parts]) if parts else np.zeros((0, 3)),
            np.concatenate([p[3] for p in parts]) if parts else np.zeros((0, 3, 2)),
        )
        geom = _convex_cut(faces, cones, window, eps, bound)
        has = bool(len(faces) or len(cones))
        why = (
            f"leg {i + 1}: no design keeps its joints within their limits over every turning motion"
            if has and geom.is_empty
            else ""
        )
        return geom, why

    done = thread_map(
        cut,
        range(n_legs),
        cost=[
            sum(len(x) for x in lines[i]) + sum(len(c[0]) for c in cone_parts[i])
            for i in range(n_legs)
        ],
    )
    return KindRegion(
        "joints", tuple(d[0] for d in done), tuple(d[1] for d in done), window, "allowed"
    )


def _convex_cut(
    faces: FloatArray, cones: ConeSections, window: Window, eps: float, bound: Bound
) -> shapely.Geometry:
    """The window cut by the half-planes ``w . x <= level`` (rows of ``faces``) and the cones.

    Every set is convex, so a set that holds every vertex of the current (convex)
    polygon holds all of it, and every later (smaller) polygon: it is set aside for
    good. Only the sets that some vertex leaves are cut with, the worst first,
    until none is left.
    """
    strips = Strips.from_linear(faces[:, :2], np.full(len(faces), -np.inf), faces[:, 2])
    poly = shapely.box(*window)
    used_f = np.zeros(len(faces), bool)
    used_c = np.zeros(len(cones), bool)
    slack = 1e-12 * overlay.scale_of(window)
    scale = overlay.scale_of(window)
    while not poly.is_empty:
        verts = shapely.get_coordinates(poly.exterior)[:-1]
        pick_f = np.zeros(0, np.intp)
        if len(faces):
            over = np.full(len(faces), -np.inf)
            rows = np.flatnonzero(~used_f)
            over[rows] = (verts @ strips.u[rows].T - strips.hi[None, rows]).max(axis=0)
            used_f[rows[over[rows] <= slack]] = True  # holds on the polygon: for good
            pick_f = np.argsort(over)[::-1][:32]
            pick_f = pick_f[over[pick_f] > slack]
        pick_c = np.zeros(0, np.intp)
        if len(cones):
            out = np.zeros(len(cones))
            rows = np.flatnonzero(~used_c)
            out[rows] = -_cone_values(cones, rows, verts).min(axis=1)
            used_c[rows[out[rows] <= 0]] = True
            pick_c = np.argsort(out)[::-1][:32]
            pick_c = pick_c[out[pick_c] > 0]
        if not len(pick_f) and not len(pick_c):
            break
        used_f[pick_f] = True
        used_c[pick_c] = True
        cut = [poly]
        if len(pick_f):
            sub = Strips(strips.u[pick_f], strips.lo[pick_f], strips.hi[pick_f])
            cut.extend(strip_polygons(sub, window))
        if len(pick_c):
            cut.extend(cones.take(pick_c).polygons(window, eps, bound))
        poly = overlay.intersection_all(cut, scale=scale)
        if poly.geom_type == "MultiPolygon":  # rounding slivers: keep the convex hull's part
            poly = max(shapely.get_parts(poly), key=lambda g: g.area)
    return polygonal(poly)


def _cone_values(cones: ConeSections, rows: NDArray[np.intp], x: FloatArray) -> FloatArray:
    """``c . w - cos h |w|`` of the cones ``rows`` at points ``x`` (p, 2): (n, p), >= 0 inside.

    :meth:`ConeSections.values`, written with broadcasting (faster on many rows).
    """
    M = cones.matrix[rows]
    w = cones.offset[rows][:, None, :] + M[:, None, :, 0] * x[None, :, 0, None]
    w = w + M[:, None, :, 1] * x[None, :, 1, None]  # (n, p, 3)
    axis = cones.axis[rows]
    cw = w[..., 0] * axis[:, None, 0] + w[..., 1] * axis[:, None, 1] + w[..., 2] * axis[:, None, 2]
    norm = np.sqrt(w[..., 0] ** 2 + w[..., 1] ** 2 + w[..., 2] ** 2)
    return cw - cones.cos_half[rows][:, None] * norm
