"""Robust overlays of regions: GEOS's floating overlay, and snap rounding when it fails.

The regions are combined with GEOS's overlay (OverlayNG) in double precision. On
rare inputs it fails: it raises (``"Unable to determine overlay result geometry
dimension"``, seen on a GeometryCollection of polygons and lines left by a previous
intersection), or it returns a wrong result when edges of the operands coincide to
within an ulp (one of two complementary half-planes comes back whole as their
intersection). With a precision grid (``grid_size``) GEOS snap-rounds instead: every
input coordinate and every intersection point is rounded to the nearest node of the
grid, and the overlay is computed on the rounded arrangement, which is fully robust.

The functions here do the floating overlay, check what is cheap to check, and only
on an exception or a failed check redo the whole overlay with snap rounding on the
grid :func:`snap_grid`. The normal path costs the floating overlay plus a few
linear-time checks.

**The checks** (a wrong result that passes them is possible; they catch the failures
seen so far): an intersection has no more area than any operand, and an interior
point of each of its parts lies in every operand; a union has at least the area of
every operand and at most their sum, and an interior point of each part of each
operand lies in it; a difference ``a - b`` has no more area than ``a``, at least
``area(a) - area(b)``, and an interior point of each of its parts lies in ``a`` and
not inside ``b``.
Points on a boundary count as inside: a check fails only for a point off by more
than rounding, so a failed check is a failed overlay (or, for a sliver thinner than
rounding, a harmless retry).

**What the snapping costs in accuracy.** With a grid of side ``g``, an output edge
lies within half a cell diagonal, ``delta = g sqrt(2) / 2``, of the exact arrangement
of the operands' edges (snap rounding moves each vertex to the centre of its cell and
bends each edge only through the cells it crosses), and parts thinner than a cell may
collapse. So a point classified differently by the snapped result and by the exact
overlay of the same operands lies within ``delta`` of an operand's boundary. After a
chain of ``s`` snapped overlays, each taking the previous one's result, within ``s
delta`` (by induction: a point of a snapped result's boundary lies within ``(s - 1)
delta`` of the earlier operands' boundaries, or else the points on both sides of it
would be classified as by the exact sets, the same way). A retried operation on ``n``
operands is a chain of at most :func:`snap_depth` ``(n) = ceil(log2 n)`` overlays.

The grid is the largest power of two not above :data:`SNAP_RELATIVE` times
``scale``, the larger of the window's size and its largest coordinate (the grid is
anchored at the origin), so one snapped overlay moves boundaries by at most
:func:`snap_error` ``(scale) = SNAP_RELATIVE scale sqrt(2) / 2``, about 7.1e-12 of
the window: six orders of magnitude below the default error bound ``eps = 1e-5 x
window size``. :func:`hexdesign.allowable_region` adds the longest chain times it to
``Regions.error_bound``, and the inner and outer bounds hold up to it, as they hold
up to floating-point rounding. A power of two makes the grid's nodes exact doubles;
``scale / g`` is below 2e11, far within the 2^53 that rounding to the grid needs.

>>> a, b = shapely.box(0, 0, 2, 2), shapely.box(1, 1, 3, 3)
>>> intersection_all([a, b], scale=3.0).area
1.0
>>> union_all([a, b], scale=3.0).area
7.0
>>> intersection_all([a, shapely.Polygon()], scale=3.0).is_empty
True
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence

import numpy as np
import shapely
from shapely.errors import GEOSException

from hexdesign.sets.geoms import EMPTY, polygonal, scale_of

__all__ = [
    "SNAP_RELATIVE",
    "difference",
    "intersection",
    "intersection_all",
    "scale_of",
    "snap_depth",
    "snap_error",
    "snap_grid",
    "union_all",
]

#: The snap-rounding grid, at most this fraction of the coordinates' scale.
SNAP_RELATIVE = 1e-11

# Area checks allow this fraction of scale^2 for rounding.
_AREA_SLACK = 1e-10


def snap_grid(scale: float) -> float:
    """The snap-rounding grid: the largest power of two not above ``SNAP_RELATIVE * scale``.

    >>> snap_grid(1.0) == 2.0**-37
    True
    """
    if not (math.isfinite(scale) and scale > 0.0):
        raise ValueError(f"scale: expected a positive finite number, got {scale!r}")
    _, e = math.frexp(SNAP_RELATIVE * scale)  # SNAP_RELATIVE * scale = m 2^e, 0.5 <= m < 1
    return math.ldexp(1.0, e - 1)


def snap_error(scale: float) -> float:
    """Bound on how far one snapped overlay moves boundaries: half a cell's diagonal."""
    return SNAP_RELATIVE * scale * math.sqrt(2.0) / 2.0


# ---------------------------------------------------------------- the operations


def _overlay(
    op: Callable[..., shapely.Geometry], a: shapely.Geometry, b: shapely.Geometry, grid: float
) -> shapely.Geometry:
    """One GEOS overlay, floating (``grid == 0``) or snap-rounded; polygonal parts only."""
    if grid == 0.0:
        return polygonal(op(a, b))
    return polygonal(op(a, b, grid_size=grid))


def _interior_points(geoms: Sequence[shapely.Geometry]) -> tuple[np.ndarray, np.ndarray]:
    """An interior point of each polygon of each of ``geoms``, as x and y arrays."""
    parts = [g if g.geom_type == "Polygon" else shapely.get_parts(g) for g in geoms]
    polys = np.concatenate([np.atleast_1d(np.asarray(p, dtype=object)) for p in parts])
    xy = shapely.get_coordinates(shapely.point_on_surface(polys[~shapely.is_empty(polys)]))
    return xy[:, 0], xy[:, 1]


def _inside(geoms: Sequence[shapely.Geometry], x: np.ndarray, y: np.ndarray) -> bool:
    """Whether every point is in every one of ``geoms`` or on its boundary."""
    arr = np.asarray(geoms, dtype=object)[:, None]
    return bool(np.all(shapely.intersects_xy(arr, x[None, :], y[None, :])))


def _intersection_ok(out: shapely.Geometry, ops: Sequence[shapely.Geometry], scale: float) -> bool:
    if out.is_empty:
        return True
    if out.area > min(g.area for g in ops) + _AREA_SLACK * scale**2:
        return False
    x, y = _interior_points([out])
    return _inside(ops, x, y)


def _reduce_intersection(ops: Sequence[shapely.Geometry], grid: float) -> shapely.Geometry:
    """Floating: left to right, stopping at the first empty result. Snapped: a balanced
    tree, so that a chain of snapped overlays is only ``snap_depth(len(ops))`` long."""
    if grid == 0.0:
        acc = ops[0]
        for g in ops[1:]:
            acc = _overlay(shapely.intersection, acc, g, grid)
            if acc.is_empty:
                return EMPTY
        return acc
    level = list(ops)
    while len(level) > 1:
        n = len(level) // 2
        pairs = [
            _overlay(shapely.intersection, level[2 * i], level[2 * i + 1], grid) for i in range(n)
        ]
        level = pairs + level[2 * n :]
        if any(g.is_empty for g in level):
            return EMPTY
    return level[0]


def snap_depth(n: int) -> int:
    """The longest chain of snapped overlays in a retried operation on ``n`` operands.

    Both the snapped intersection (a balanced tree) and GEOS's snapped cascaded union
    combine ``n`` operands in ``ceil(log2 n)`` levels.

    >>> [snap_depth(n) for n in (1, 2, 3, 4, 5, 8, 9)]
    [0, 1, 2, 2, 3, 3, 4]
    """
    return max(int(n) - 1, 0).bit_length()


def intersection_all(geoms: Iterable[shapely.Geometry], *, scale: float) -> shapely.Geometry:
    """The intersection of polygonal ``geoms``: its parts with area, a (Multi)Polygon.

    Lines and points left behind by the operations are dropped at every step (the
    regions keep only their area; a GeometryCollection of both is what made GEOS
    raise). An empty operand gives :data:`~hexdesign.planar.EMPTY`. ``scale``: the
    coordinates' scale (:func:`scale_of` of the window), for the retry's grid.

    Raises ValueError for no geometry at all (their intersection would be the
    whole plane: the caller knows its window).
    """
    ops = [polygonal(g) for g in geoms]
    if not ops:
        raise ValueError("intersection_all: no geometry (their intersection is the whole plane)")
    if any(g.is_empty for g in ops):
        return EMPTY
    if len(ops) == 1:
        return ops[0]
    try:
        out = _reduce_intersection(ops, 0.0)
        if _intersection_ok(out, ops, scale):
            return out
    except GEOSException:
        pass
    return _reduce_intersection(ops, snap_grid(scale))


def intersection(a: shapely.Geometry, b: shapely.Geometry, *, scale: float) -> shapely.Geometry:
    """``intersection_all([a, b], scale=scale)``."""
    return intersection_all((a, b), scale=scale)


def _union_ok(out: shapely.Geometry, ops: Sequence[shapely.Geometry], scale: float) -> bool:
    slack = _AREA_SLACK * scale**2
    areas = [g.area for g in ops]
    if not (max(areas) - slack <= out.area <= sum(areas) + slack):
        return False
    x, y = _interior_points(ops)
    return _inside([out], x, y)


def union_all(geoms: Iterable[shapely.Geometry], *, scale: float) -> shapely.Geometry:
    """The union of polygonal ``geoms``, a (Multi)Polygon (no geometry: EMPTY).

    The floating union is GEOS's cascaded ``union_all``; the retry snap-rounds it.
    """
    ops = [g for g in (polygonal(g) for g in geoms) if not g.is_empty]
    if not ops:
        return EMPTY
    if len(ops) == 1:
        return ops[0]
    arr = np.asarray(ops, dtype=object)
    try:
        out = polygonal(shapely.union_all(arr))
        if _union_ok(out, ops, scale):
            return out
    except GEOSException:
        pass
    return polygonal(shapely.union_all(arr, grid_size=snap_grid(scale)))


def _difference_ok(
    out: shapely.Geometry, a: shapely.Geometry, b: shapely.Geometry, scale: float
) -> bool:
    slack = _AREA_SLACK * scale**2
    if not (a.area - b.area - slack <= out.area <= a.area + slack):
        return False
    if out.is_empty:
        return True
    x, y = _interior_points([out])
    return _inside([a], x, y) and not bool(np.any(shapely.contains_xy(b, x, y)))


def difference(a: shapely.Geometry, b: shapely.Geometry, *, scale: float) -> shapely.Geometry:
    """``a - b`` for polygonal ``a`` and ``b``, a (Multi)Polygon."""
    a, b = polygonal(a), polygonal(b)
    if a.is_empty or b.is_empty:
        return a
    try:
        out = _overlay(shapely.difference, a, b, 0.0)
        if _difference_ok(out, a, b, scale):
            return out
    except GEOSException:
        pass
    return _overlay(shapely.difference, a, b, snap_grid(scale))
