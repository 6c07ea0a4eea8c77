"""The small vocabulary every planar module shares: the empty region, boxes,
polygonal parts of a geometry, the coordinates' scale and the bound kinds.
"""

from __future__ import annotations

from typing import Literal

import shapely

__all__ = ["EMPTY", "Bound", "box", "polygonal", "scale_of"]

#: ``"plain"``: the region to rounding; ``"inner"``/``"outer"``: guaranteed bounds.
Bound = Literal["plain", "inner", "outer"]

#: The empty region (an empty Polygon): regions are never None.
EMPTY = shapely.Polygon()


def box(bounds: tuple[float, float, float, float]) -> shapely.Polygon:
    """The rectangle ``(xmin, ymin, xmax, ymax)`` as a polygon."""
    return shapely.box(*bounds)


def polygonal(geom: shapely.Geometry) -> shapely.Geometry:
    """The parts of ``geom`` with area, as a Polygon or MultiPolygon (empty: :data:`EMPTY`).

    Set operations can leave lines or points behind; regions keep only their area.

    >>> polygonal(shapely.GeometryCollection([shapely.box(0, 0, 1, 1), shapely.Point(5, 5)]))
    <POLYGON ((1 0, 1 1, 0 1, 0 0, 1 0))>
    >>> polygonal(shapely.LineString([(0, 0), (1, 1)])).is_empty
    True
    """
    if geom.is_empty:
        return EMPTY
    if geom.geom_type in ("Polygon", "MultiPolygon"):
        return geom
    polys = [g for g in shapely.get_parts(geom) if g.geom_type == "Polygon" and not g.is_empty]
    if not polys:
        return EMPTY
    return polys[0] if len(polys) == 1 else shapely.MultiPolygon(polys)


def scale_of(bounds: tuple[float, float, float, float]) -> float:
    """The scale of coordinates in a window ``(xmin, ymin, xmax, ymax)``.

    The larger of its size and its largest absolute coordinate: the grid of the
    snap rounding is anchored at the origin.

    >>> scale_of((-33.0, -33.0, 33.0, 33.0)), scale_of((1000.0, 0.0, 1001.0, 1.0))
    (66.0, 1001.0)
    """
    xmin, ymin, xmax, ymax = bounds
    return float(max(xmax - xmin, ymax - ymin, abs(xmin), abs(ymin), abs(xmax), abs(ymax)))
