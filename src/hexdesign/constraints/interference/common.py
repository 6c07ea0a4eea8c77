"""What both interference methods share: the pairs of links, the segments, snap rounding,
convex clipping and the constants of the kind (see :mod:`hexdesign.constraints.interference`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints import Context
from hexdesign.geometry import base_directions, platform_directions
from hexdesign.model.problem import Problem
from hexdesign.sets import overlay
from hexdesign.sets.planar import EMPTY, polygonal

KIND = "interference"
FEATURE: Literal["forbidden"] = "forbidden"


#: Floor of the thick-link clearance tolerance, relative to the window's larger side.
THICK_RELATIVE_TOLERANCE = 1e-4

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]
ObjectArray = NDArray[np.object_]

# Unit vectors closer than this are the same attachment.
_SAME_DIRECTION = 1e-9
# Relative size under which the coplanarity coefficients count as zero.
ZERO_B = 1e-10
# A coplanarity strip thinner than this (relative to the window) has no area.
THIN_STRIP = 1e-12
# Quadtree: cells per side of the window at the first level; deepest level.
FIRST_CELLS = 16
MAX_LEVEL = 24
# Share of the undecided cells that must meet the error criterion at the band level.
PASS_FRACTION = 0.97
# Closed-form evaluations done at once: the thick-link clearance (about 60 temporaries a
# row) is fastest with its working arrays in the cache, about 1.0 us a row at 4096 and
# 8192 against 1.7 us at 16384 (200,000 of the thick-links example's vertices).
CHUNK = 8192


def applies(problem: Problem) -> bool:
    """Whether the problem asks for link interference."""
    return problem.interference is not None


# --------------------------------------------------------------------------- pairs


@dataclass(frozen=True)
class Pair:
    """Two legs, 0-based ``i < j``, and the joint they share, if any.

    ``shared`` is ``""``, ``"base"`` (the same alpha), ``"platform"`` (the same beta)
    or ``"both"`` (the two legs coincide).
    """

    i: int
    j: int
    shared: Literal["", "base", "platform", "both"] = ""

    @property
    def label(self) -> str:
        """``"legs 1 and 2"`` (1-based, as in messages)."""
        return f"legs {self.i + 1} and {self.j + 1}"


def pairs(problem: Problem) -> tuple[Pair, ...]:
    """Every pair of legs, with the joint it shares.

    >>> from hexdesign.model.problem import Leg, Problem, Trajectory
    >>> legs = (Leg(0, 10, 1, 2), Leg(0, 50, 1, 2), Leg(120, 50, 1, 2))
    >>> [(p.i, p.j, p.shared) for p in pairs(Problem(legs, (Trajectory(((0, 0, 1),)),)))]
    [(0, 1, 'base'), (0, 2, ''), (1, 2, 'platform')]
    """
    a = base_directions(problem)
    b = platform_directions(problem)
    out = []
    for i in range(len(problem.legs)):
        for j in range(i + 1, len(problem.legs)):
            base = bool(np.linalg.norm(a[i] - a[j]) <= _SAME_DIRECTION)
            plat = bool(np.linalg.norm(b[i] - b[j]) <= _SAME_DIRECTION)
            shared: Literal["", "base", "platform", "both"] = (
                "both" if base and plat else "base" if base else "platform" if plat else ""
            )
            out.append(Pair(i, j, shared))
    return tuple(out)


@dataclass(frozen=True)
class Segments:
    """Every segment of every trajectory, single poses included (zero length)."""

    start: FloatArray  # (S, 3) M1
    step: FloatArray  # (S, 3) g = M2 - M1
    platform: FloatArray  # (S, L, 3) p_i = R b_i
    trajectory: IntArray  # (S,)


def segments_of(ctx: Context) -> Segments:
    problem = ctx.problem
    b = platform_directions(problem)
    # Each trajectory's segments (a single pose: one segment of zero length), stacked
    # without a Python loop over the segments.
    paths = [np.asarray(t.path, float).reshape(-1, 3) for t in problem.trajectories]
    lengths = np.array([len(q) for q in paths], np.intp)
    counts = np.maximum(lengths - 1, 1)
    points = np.concatenate(paths)
    traj = np.repeat(np.arange(len(paths), dtype=np.intp), counts)
    k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    single = lengths[traj] == 1
    i1 = (np.cumsum(lengths) - lengths)[traj] + k
    m1 = points[i1]
    m2 = points[np.where(single, i1, i1 + 1)]
    plats = b[None] @ np.swapaxes(ctx.geometry.rotations, 1, 2)  # (T, L, 3): R b_i
    return Segments(m1, m2 - m1, plats[traj], traj)


def dot3(u: FloatArray, v: FloatArray) -> FloatArray:
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def cross3(u: FloatArray, v: FloatArray) -> FloatArray:
    return np.stack(
        [
            u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1],
            u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
            u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0],
        ],
        axis=-1,
    )


def det3(u: FloatArray, v: FloatArray, w: FloatArray) -> FloatArray:
    return dot3(u, cross3(v, w))


# --------------------------------------------------------------------------- snap rounding

# The grid: at most this fraction of the coordinates' scale, and of eps; at least the
# floor (about 128 ulps of the scale), and a power of two (its nodes are exact doubles).
_SNAP_RELATIVE = 1e-11
_SNAP_OF_EPS = 1e-8
_SNAP_FLOOR = 2.0**-46
# Offsets, in grid cells: above the displacement of the longest chain of snapped overlays.
_SNAP_OFFSET = 64
# Growth of every piece, in grid cells, so that neighbouring pieces overlap (see Snap).
_SNAP_CLOSE = 4
# How far the pieces reach beyond the window's edges, in grid cells.
_SNAP_MARGIN = 4096
# The mitre limit of the erosion in Snap.finish (shapely's default): a mitred corner of
# a buffer reaches at most this many times its distance from the vertex.
_MITRE_LIMIT = 5.0
# Thick links: a bound on the longest chain of overlays of hexdesign.overlay that may be
# retried with snap rounding in a leg's allowed set (see snap_displacement).
_THICK_CHAIN = 64


@dataclass(frozen=True)
class Snap:
    """How the forbidden sets of links of no thickness survive GEOS's overlay.

    GEOS's floating overlay mishandles edges that coincide to within an ulp: the union of
    two strips sharing an edge up to an ulp, or the union of the MultiPolygon of the two,
    came back as one strip (``test_interference_forbidden_piece_lost_in_the_union``), and
    unions of a pair's pieces lost area or raised. So the pieces of a pair are united with
    *snap rounding* on a grid of side ``grid`` (``union_all(..., grid_size=grid)``: every
    vertex and every intersection is rounded to a node of the grid, and the result is
    valid, robustly), and so are the pair sets of a leg; the
    window minus that union is then an ordinary overlay of clean sets that cross the
    window's edges (below).

    *What it costs.* One snapped overlay moves a boundary by at most half a cell's
    diagonal, ``s = grid sqrt(2) / 2`` (edges bend only through the cells they cross), and a
    union of ``n`` operands is a chain of ``ceil(log2 n)`` of them: with at most 16 pieces a
    segment and ``MAX_SETS`` segments, fewer than 30 for the pieces and the pairs of a leg
    together, so less than ``offset = 64 grid`` (90 ``s``). ``grid`` is at most ``1e-8 eps``
    (``eps`` the regions' error bound; unless that is below the floor of ``2^-46`` of the
    coordinates' scale, for tolerances below about 1e-6), so the sets move by about
    ``90 grid``, less than ``1e-6 eps`` at the default tolerance (more at sharp corners,
    as any offset): far within the error bound, which the exact polygons leave unused.
    ``Regions.error_bound`` adds the largest displacement, :func:`snap_displacement`.

    *Neighbouring pieces.* Two pieces that share an edge in exact arithmetic can leave a
    gap of rounding between them, and snap rounding can keep it as a sliver of a cell's
    width (one edge bent through a cell that the other misses). So every piece is grown,
    before the union, by the square ``[-grow, grow]^2`` (:func:`convex_polygons`), ``grow``
    at least :data:`_SNAP_CLOSE` cells: neighbours overlap, and no sliver is left.

    *The bounds keep their direction.* ``forbidden_bound == "outer"`` (regions ``inner``):
    ``grow = offset``, so the snapped union still holds every forbidden design (a point of
    a piece is ``offset > 90 s`` inside the grown piece). ``"inner"`` (regions ``outer``):
    the union is eroded by ``shrink = offset + grow sqrt(2)`` (``grow`` is then
    :data:`_SNAP_CLOSE` cells, and the grown square reaches ``grow sqrt(2)``; a mitred
    negative buffer lies inside the erosion by a disk), so it holds only forbidden
    designs. ``"plain"``: grown by :data:`_SNAP_CLOSE` cells only.
    All of this up to the rounding of the pieces' own coefficients and to features
    thinner than a few cells (the gap of an ulp between two strips is closed: rounding).

    *The window's edges.* The pieces overreach them by ``margin`` (the formulas of a
    quadrant hold beyond the window), so that the window cuts the unions far from any of
    their edges: no sliver along the window's boundary, and no edges within an ulp of
    the window's. The axes need no such care: 0 is a node, a vertex with ``x >= 0`` rounds
    to ``x >= 0``, and an edge bends only through the centres of the cells it crosses.
    """

    grid: float
    grow: float
    shrink: float
    margin: float
    window: tuple[float, float, float, float]
    min_area: float

    def extend(self, rect: FloatArray | tuple[float, float, float, float]) -> FloatArray:
        """``rect`` with each edge on the window's boundary pushed out by ``margin``."""
        x0, y0, x1, y1 = (float(v) for v in rect)
        xmin, ymin, xmax, ymax = self.window
        m = self.margin
        return np.array(
            [
                x0 - m if x0 <= xmin else x0,
                y0 - m if y0 <= ymin else y0,
                x1 + m if x1 >= xmax else x1,
                y1 + m if y1 >= ymax else y1,
            ]
        )

    def finish(self, geom: shapely.Geometry, window: shapely.Geometry | None) -> shapely.Geometry:
        """A snapped union, eroded by ``shrink`` (if any), clipped to ``window`` (if given)."""
        if geom.is_empty:
            return EMPTY
        if self.shrink > 0.0:
            geom = polygonal(
                shapely.buffer(geom, -self.shrink, join_style="mitre", mitre_limit=_MITRE_LIMIT)
            )
        return geom if window is None else polygonal(shapely.intersection(geom, window))


def _snap_grid(ctx: Context) -> float:
    """The grid of :class:`Snap`: a power of two (see the constants above)."""
    xmin, ymin, xmax, ymax = ctx.window
    scale = max(xmax - xmin, ymax - ymin, abs(xmin), abs(ymin), abs(xmax), abs(ymax))
    target = max(min(_SNAP_RELATIVE * scale, _SNAP_OF_EPS * ctx.eps), _SNAP_FLOOR * scale)
    return math.ldexp(1.0, math.frexp(target)[1] - 1)  # the largest power of two <= target


def snap_displacement(ctx: Context) -> float:
    """How far this kind's safeguards against GEOS's floating overlay may move the boundary
    of a leg's allowed set, at most, in (R1, r1) units: added to ``Regions.error_bound``.

    *Links of no thickness* (:class:`Snap`, grid ``g``): the chain of snapped unions moves
    a boundary by less than ``64 g`` (``_SNAP_OFFSET`` cells); growing a piece by the square
    ``[-grow, grow]^2`` by at most ``grow sqrt(2)``; the mitred erosion by ``shrink`` by at
    most ``_MITRE_LIMIT shrink`` (its corners are bevelled beyond that many times the
    distance). So by at most ``64 g + 4 g sqrt(2)`` for ``"plain"``, ``64 g (1 + sqrt(2))``
    for the forbidden set from outside (regions ``"inner"``), and ``64 g + 4 g sqrt(2) + 5
    (64 g + 4 g sqrt(2))``, about ``418 g``, from inside (regions ``"outer"``; away from
    sharp corners the erosion moves edges by ``shrink`` only, about ``140 g`` in all). The
    largest of the three is returned, whatever ``ctx.bound``: the three bounds of a problem
    share one error bound. It is about ``4e-6 eps`` at the default tolerance, and about
    ``6e-12`` of the window's scale below tolerances of about 1e-6, where ``g`` is floored:
    not negligible for tolerances below about 1e-10.

    *Thick links*: the pieces are united by :func:`hexdesign.overlay.union_all`, whose
    retry snap-rounds on :func:`hexdesign.overlay.snap_grid`; fewer than ``_THICK_CHAIN``
    overlays in a chain for any count of pieces below ``2^40``, each moving a boundary by at
    most :func:`hexdesign.overlay.snap_error`. (The thick-link polygons' own error is a bound
    on the clearance, :func:`clearance_tolerance`, not a distance in the design plane.)

    0 when the problem has no ``interference``.
    """
    if ctx.problem.interference is None:
        return 0.0
    if ctx.problem.interference.link_diameter > 0.0:
        return _THICK_CHAIN * overlay.snap_error(overlay.scale_of(ctx.window))
    g = _snap_grid(ctx)
    chain = _SNAP_OFFSET * g
    close = _SNAP_CLOSE * g * math.sqrt(2.0)  # the grown square's corner
    far = _SNAP_OFFSET * g * math.sqrt(2.0)
    plain = chain + close
    outside = chain + far
    inside = chain + close + _MITRE_LIMIT * (_SNAP_OFFSET * g + close)
    return max(plain, outside, inside)


def make_snap(ctx: Context) -> Snap:
    xmin, ymin, xmax, ymax = ctx.window
    grid = _snap_grid(ctx)
    offset = _SNAP_OFFSET * grid
    close = _SNAP_CLOSE * grid
    side = ctx.forbidden_bound
    return Snap(
        grid,
        offset if side == "outer" else close,
        offset + close * math.sqrt(2.0) if side == "inner" else 0.0,
        _SNAP_MARGIN * grid,
        ctx.window,
        1e-14 * (xmax - xmin) * (ymax - ymin),
    )


# --------------------------------------------------------------------------- convex clipping


def clip_polygons(
    poly: FloatArray, count: IntArray, planes: FloatArray
) -> tuple[FloatArray, IntArray]:
    """Clip convex polygons by half-planes ``w . x + o >= 0`` (Sutherland-Hodgman).

    ``poly`` (n, m, 2) with ``count`` (n,) vertices each, ``planes`` (n, k, 3) rows
    ``(w1, w2, o)``. Returns the clipped polygons (n, m + k, 2) and their counts; a
    count below 3 is an empty polygon.
    """
    n, m, _ = poly.shape
    k = planes.shape[1]
    cap = m + k
    out = np.zeros((n, cap, 2))
    out[:, :m] = poly
    cnt = count.astype(np.intp).copy()
    rows = np.arange(n)[:, None]
    slots = np.arange(cap)[None, :]
    for c in range(k):
        w = planes[:, c, :2]
        o = planes[:, c, 2]
        live = (cnt >= 3) & ~((w[:, 0] == 0.0) & (w[:, 1] == 0.0) & (o >= 0.0))
        if not live.any():
            continue
        idx = np.flatnonzero(live)
        P = out[idx]
        nc = cnt[idx]
        r = rows[: len(idx)]
        v = P[..., 0] * w[idx, None, 0] + P[..., 1] * w[idx, None, 1] + o[idx, None]
        valid = slots < nc[:, None]
        nxt = np.where(slots + 1 < nc[:, None], slots + 1, 0)
        Q = P[r, nxt]
        vq = v[r, nxt]
        inside = (v >= 0.0) & valid
        crosses = ((v >= 0.0) != (vq >= 0.0)) & valid
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(crosses, v / (v - vq), 0.0)
        cut = P + frac[..., None] * (Q - P)
        cand = np.stack([P, cut], axis=2).reshape(len(idx), 2 * cap, 2)
        keep = np.stack([inside, crosses], axis=2).reshape(len(idx), 2 * cap)
        order = np.argsort(~keep, axis=1, kind="stable")[:, :cap]
        out[idx] = np.take_along_axis(cand, order[..., None], axis=1)
        cnt[idx] = keep.sum(axis=1)
    return out, cnt


def polygons_from(coords: FloatArray, count: IntArray, *, min_area: float) -> ObjectArray:
    """Shapely polygons from padded vertex arrays; EMPTY where degenerate."""
    out = np.full(len(count), EMPTY, dtype=object)
    ok = np.flatnonzero(count >= 3)
    if not len(ok):
        return out
    pts = coords[ok]
    c = count[ok]
    mask = np.arange(pts.shape[1])[None, :] < c[:, None]
    flat = pts[mask]
    indices = np.repeat(np.arange(len(ok)), c)
    # Shoelace area, to drop slivers without area before shapely sees them.
    nxt = np.where(
        np.arange(pts.shape[1])[None, :] + 1 < c[:, None], np.arange(pts.shape[1]) + 1, 0
    )
    xs, ys = pts[..., 0], pts[..., 1]
    area = 0.5 * np.abs(
        np.sum(
            np.where(
                mask, xs * np.take_along_axis(ys, nxt, 1) - np.take_along_axis(xs, nxt, 1) * ys, 0.0
            ),
            axis=1,
        )
    )
    polys = np.asarray(shapely.polygons(shapely.linearrings(flat, indices=indices)), dtype=object)
    good = area > min_area
    out[ok[good]] = polys[good]
    return out


def rect_coords(rects: FloatArray) -> FloatArray:
    x0, y0, x1, y1 = rects.T
    return np.stack(
        [
            np.stack([x0, y0], -1),
            np.stack([x1, y0], -1),
            np.stack([x1, y1], -1),
            np.stack([x0, y1], -1),
        ],
        axis=1,
    )
