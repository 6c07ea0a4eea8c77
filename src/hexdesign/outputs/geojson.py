"""Machine-readable output: GeoJSON regions (allowable, per kind, singularity-free).

The GeoJSON is a stable contract (docs/output-format.md): a FeatureCollection
in (R1, r1) coordinates whose features carry the properties

* ``region``: ``"allowable"`` or a constraint kind (``"length"``, ``"joints"``,
  ``"interference"``, ...);
* ``leg``: 1-based leg number, absent for the whole robot;
* ``bound``: ``"inner"`` or ``"outer"``, absent for the plain region;
* ``area`` and ``empty``.

An empty region has the geometry ``{"type": "MultiPolygon", "coordinates": []}``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import shapely

from hexdesign.regions import Regions

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.design.singularity import SingularityFreeRegion

__all__ = ["geojson_geometry", "region_features", "singularity_features", "to_geojson"]


def geojson_geometry(geom: shapely.Geometry) -> dict[str, Any]:
    """A (Multi)Polygon as a GeoJSON geometry mapping; empty as an empty MultiPolygon."""
    if geom.is_empty:
        return {"type": "MultiPolygon", "coordinates": []}
    return dict(json.loads(shapely.to_geojson(geom)))


def _feature(geom: shapely.Geometry, **props: Any) -> dict[str, Any]:
    props = {k: v for k, v in props.items() if v is not None}
    props["area"] = float(geom.area)
    props["empty"] = bool(geom.is_empty)
    return {"type": "Feature", "geometry": geojson_geometry(geom), "properties": props}


def region_features(regions: Regions, *, bound: str | None = None) -> list[dict[str, Any]]:
    """Features of one :class:`Regions`: allowable (robot, legs), then each kind (robot, legs)."""
    feats = [_feature(regions.common, region="allowable", bound=bound)]
    feats += [
        _feature(g, region="allowable", leg=i + 1, bound=bound) for i, g in enumerate(regions.legs)
    ]
    for name, kind in regions.kinds.items():
        feats.append(_feature(kind.feature_geometry(), region=name, bound=bound))
        feats += [
            _feature(kind.feature_geometry(i), region=name, leg=i + 1, bound=bound)
            for i in range(len(kind.legs))
        ]
    return feats


def to_geojson(regions: Regions, *, bounds: Iterable[Regions] = ()) -> dict[str, Any]:
    """The GeoJSON FeatureCollection of ``regions`` (plain), plus any inner/outer ``bounds``."""
    feats = region_features(regions)
    for extra in bounds:
        feats += region_features(extra, bound=extra.bound)
    from hexdesign import __version__

    return {
        "type": "FeatureCollection",
        "features": feats,
        "hexdesign": {
            "version": __version__,
            "problem": regions.problem.name or regions.problem.source,
            "coordinates": ["R1", "r1"],
            "window": {"R1": list(regions.window.R1), "r1": list(regions.window.r1)},
            "error_bound": regions.error_bound,
            "leg_error_bounds": list(regions.leg_error_bounds),
            "tolerance": regions.tolerance,
            "empty_reason": regions.empty_reason,
        },
    }


def singularity_features(region: SingularityFreeRegion) -> list[dict[str, Any]]:
    """GeoJSON features ``{"region": "singularity_free", "bound": "inner" | "outer"}``.

    Same schema as :func:`hexdesign.output.region_features` (``area``, ``empty``),
    plus ``resolution`` and ``error_bound``.
    """
    return [
        {
            "type": "Feature",
            "geometry": geojson_geometry(geom),
            "properties": {
                "region": "singularity_free",
                "bound": bound,
                "area": float(geom.area),
                "empty": bool(geom.is_empty),
                "resolution": region.resolution,
                "error_bound": region.error_bound,
            },
        }
        for bound, geom in (("inner", region.inner), ("outer", region.outer))
    ]
