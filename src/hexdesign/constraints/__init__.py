"""Constraint kinds: each turns a problem into exact planar sets, per leg.

A kind is one module here exposing

* ``KIND``: its name, the ``region`` property of its GeoJSON feature;
* ``FEATURE``: ``"allowed"`` or ``"forbidden"``, what that feature shows;
* ``applies(problem) -> bool``: whether the problem asks for it;
* ``compute(ctx) -> KindRegion``: the allowable set of each leg.

Adding a kind is one new module and one entry in :data:`KINDS`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from functools import cached_property
from types import ModuleType
from typing import Literal

import shapely

from hexdesign.geometry import StackedGeometry
from hexdesign.model.problem import Problem
from hexdesign.sets import overlay
from hexdesign.sets.planar import Bound

__all__ = ["KINDS", "Context", "KindRegion", "kind_module", "label_trajectory"]

#: Registered kinds, in the order they are combined and reported.
KINDS: tuple[str, ...] = ("length", "joints", "interference")

_MODULES = {"length": "lengths", "joints": "joints", "interference": "interference"}


def kind_module(kind: str) -> ModuleType:
    """The module implementing ``kind``."""
    try:
        name = _MODULES[kind]
    except KeyError:
        raise ValueError(f"unknown constraint kind {kind!r}; expected one of {KINDS}") from None
    return importlib.import_module(f".{name}", __name__)


@dataclass(frozen=True)
class Context:
    """What every kind needs to build its sets.

    ``bound`` is the bound of the final region: ``"inner"`` wants allowed sets
    from inside and forbidden sets from outside; ``"outer"`` the opposite.
    """

    problem: Problem
    geometry: StackedGeometry
    window: tuple[float, float, float, float]
    eps: float
    bound: Bound = "plain"

    @property
    def allowed_bound(self) -> Bound:
        """Polygon bound to use for a set whose inside is allowed."""
        return self.bound

    @property
    def forbidden_bound(self) -> Bound:
        """Polygon bound to use for a set whose inside is forbidden."""
        return {"plain": "plain", "inner": "outer", "outer": "inner"}[self.bound]  # type: ignore[return-value]

    @property
    def window_polygon(self) -> shapely.Polygon:
        return shapely.box(*self.window)


@dataclass(frozen=True)
class KindRegion:
    """The allowable designs of one constraint kind.

    Attributes
    ----------
    kind
        The kind's name (``"length"``, ``"joints"``, ``"interference"``).
    legs
        The allowable set of each leg for this kind (polygonal, inside the window).
    why_empty
        For each leg, why its set is empty ('' where it is not).
    feature
        ``"allowed"`` or ``"forbidden"``: what the kind's GeoJSON feature shows.
    """

    kind: str
    legs: tuple[shapely.Geometry, ...]
    why_empty: tuple[str, ...]
    window: tuple[float, float, float, float]
    feature: Literal["allowed", "forbidden"] = "allowed"

    @cached_property
    def common(self) -> shapely.Geometry:
        """The allowable set of the whole robot for this kind (all legs at once).

        Computed on first use, then kept (the legs' sets are immutable).
        """
        return _intersection(self.legs, self.window)

    def feature_geometry(self, leg: int | None = None) -> shapely.Geometry:
        """The geometry of the kind's GeoJSON feature (0-based ``leg``, None for the robot)."""
        geom = self.common if leg is None else self.legs[leg]
        if self.feature == "forbidden":
            return overlay.difference(
                shapely.box(*self.window), geom, scale=overlay.scale_of(self.window)
            )
        return geom


def _intersection(
    geoms: tuple[shapely.Geometry, ...], window: tuple[float, float, float, float]
) -> shapely.Geometry:
    if not geoms:
        return shapely.box(*window)
    # Legs' sets that only touch leave lines behind: the area only, at every step
    # (a GeometryCollection of polygons and lines made GEOS raise), and snap rounding
    # when GEOS fails (hexdesign.overlay; Regions.error_bound allows for it).
    return overlay.intersection_all(geoms, scale=overlay.scale_of(window))


def label_trajectory(problem: Problem, t: int) -> str:
    """``trajectories[t]`` with its name, for messages (0-based, as key paths are)."""
    name = problem.trajectories[t].name
    return f"trajectories[{t}]" + (f" ({name!r})" if name else "")
