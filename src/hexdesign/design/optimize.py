"""The best design inside the allowable region, for one performance criterion.

The paper's conclusion: once the allowable region is known, "some other
criterion can be used to determine an optimal robot using a numerical algorithm
with a search domain which is now considerably restricted". This module does
that search.

* The **search region** is the inner allowable region
  (``allowable_region(problem, bound="inner").common``: every point is a valid
  design), intersected, when asked, with the inner singularity-free region
  (:func:`hexdesign.singularity.singularity_free_region`), and optionally eroded
  by a manufacturing margin.
* The **criterion** is one of :data:`hexdesign.indices.CRITERIA`, a worst case
  over the trajectories sampled at ``samples`` lambdas per segment.
* The **search** is :func:`scipy.optimize.differential_evolution` over the
  region's bounding box, its first population drawn inside the region (every
  part of it, in proportion to area, each part's deepest point included), with
  a penalty outside the region that grows with the distance to it; then a
  Nelder-Mead refinement from the best point. The result is always inside the
  search region.
* The **comparison** is the deepest design: the centre of the largest circle
  inscribed in the search region (:func:`shapely.maximum_inscribed_circle`),
  the design that tolerates the largest manufacturing error.

Examples
--------
>>> import hexdesign
>>> best = optimize_design(hexdesign.example_problem("demo"), "velocity", samples=5, maxiter=5)
>>> bool(best), best.sense
(True, 'max')
>>> best.value >= best.deepest.value
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from hexdesign.design.indices import (
    CRITERIA,
    DEFAULT_SAMPLES,
    Indices,
    Load,
    criterion_values,
    performance,
    poses,
)
from hexdesign.model.problem import Problem

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.design.singularity import SingularityFreeRegion
    from hexdesign.regions import Regions

__all__ = ["DeepestPoint", "Optimum", "deepest_point", "optimize_design", "search_region"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DeepestPoint:
    """The centre of the largest inscribed circle of a region, and the criterion there."""

    R1: float
    r1: float
    radius: float
    value: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        return {
            "R1": self.R1,
            "r1": self.r1,
            "radius": self.radius,
            "value": _finite(self.value),
        }


@dataclass(frozen=True)
class Optimum:
    """The result of :func:`optimize_design`; falsy (with a ``reason``) when there is no design.

    Attributes
    ----------
    criterion, sense
        The criterion's name and ``"min"`` or ``"max"``.
    R1, r1, value
        The best design found and its criterion value (NaN when not found).
    tolerance_radius
        Its distance to the boundary of the inner region (allowable, and
        singularity-free when asked; before any ``margin``): every design within
        this circle is in that region too (a manufacturing tolerance).
    deepest
        The deepest design of that region, with its criterion value.
    improvement, relative_improvement
        How much better the best design is than the deepest one (``>= 0``),
        absolute and relative to the deepest design's value.
    indices
        Every index at the best design.
    region
        The search region: the inner region eroded by ``margin``.
    singularity_free
        Whether the search region was intersected with the inner singularity-free region.
    samples, evaluations
        Lambdas per segment; criterion evaluations spent.
    reason
        Why nothing was found ('' otherwise).
    """

    criterion: str
    sense: str
    R1: float = math.nan
    r1: float = math.nan
    value: float = math.nan
    tolerance_radius: float = math.nan
    deepest: DeepestPoint | None = None
    improvement: float = math.nan
    relative_improvement: float = math.nan
    indices: Indices | None = None
    region: shapely.Geometry = field(default_factory=shapely.MultiPolygon)
    singularity_free: bool = False
    margin: float = 0.0
    max_condition: float | None = None
    samples: int = DEFAULT_SAMPLES
    evaluations: int = 0
    reason: str = ""

    @property
    def found(self) -> bool:
        """True when a design was found."""
        return not self.reason

    def __bool__(self) -> bool:
        return self.found

    def __repr__(self) -> str:
        if not self.found:
            return f"Optimum({self.criterion}: no design: {self.reason})"
        return (
            f"Optimum({self.criterion}={self.value:.4g} at R1={self.R1:.6g}, r1={self.r1:.6g}, "
            f"tolerance={self.tolerance_radius:.4g})"
        )

    def _repr_html_(self) -> str:
        from html import escape

        return f"<p>{escape(repr(self))}</p>"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (non-finite numbers as None)."""
        return {
            "found": self.found,
            "reason": self.reason,
            "criterion": self.criterion,
            "sense": self.sense,
            "description": CRITERIA[self.criterion][1],
            "design": {"R1": _finite(self.R1), "r1": _finite(self.r1)},
            "value": _finite(self.value),
            "tolerance_radius": _finite(self.tolerance_radius),
            "deepest": self.deepest.to_dict() if self.deepest else None,
            "improvement": _finite(self.improvement),
            "relative_improvement": _finite(self.relative_improvement),
            "indices": self.indices.to_dict() if self.indices else None,
            "search_region": {
                "bound": "inner",
                "singularity_free": self.singularity_free,
                "positive": True,
                "max_condition": self.max_condition,
                "margin": self.margin,
                "area": float(self.region.area),
                "parts": len(shapely.get_parts(self.region)) if not self.region.is_empty else 0,
            },
            "sampled": True,
            "samples": self.samples,
            "evaluations": self.evaluations,
        }


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def deepest_point(region: shapely.Geometry) -> DeepestPoint:
    """The centre and radius of the largest circle inscribed in ``region``.

    Computed with :func:`shapely.maximum_inscribed_circle` (to 1e-6 of the
    region's size); over all parts of a MultiPolygon. Raises ValueError for an
    empty region.

    >>> p = deepest_point(shapely.box(0, 0, 4, 2))
    >>> round(p.r1, 6), round(p.radius, 6)
    (1.0, 1.0)
    """
    if region.is_empty:
        raise ValueError("region: expected a non-empty polygon, got an empty one")
    x0, y0, x1, y1 = region.bounds
    line = shapely.maximum_inscribed_circle(region, tolerance=1e-6 * max(x1 - x0, y1 - y0))
    (cx, cy), _ = np.asarray(line.coords)
    return DeepestPoint(float(cx), float(cy), float(line.length))


def search_region(
    problem: Problem,
    *,
    singularity_free: bool = False,
    regions: Regions | None = None,
    resolution: float | None = None,
) -> tuple[shapely.Geometry, Regions, SingularityFreeRegion | None]:
    """The region the optimiser searches, with what it was made from.

    Parameters
    ----------
    problem
        The robot and its trajectories.
    singularity_free
        Intersect with the inner singularity-free region.
    regions
        An inner allowable region to use (default computed:
        ``allowable_region(problem, bound="inner")``).
    resolution
        Of the singularity-free quadtree (its default otherwise).

    Returns
    -------
    (geometry, regions, singularity-free region or None)
    """
    from hexdesign.regions import allowable_region
    from hexdesign.sets.planar import polygonal

    if regions is None:
        regions = allowable_region(problem, bound="inner")
    geom = regions.common
    sf = None
    if singularity_free and not geom.is_empty:
        from hexdesign.design.singularity import singularity_free_region

        sf = singularity_free_region(problem, allowable=regions, resolution=resolution)
        geom = polygonal(shapely.intersection(geom, sf.inner))
    return geom, regions, sf


def _sample_inside(geom: shapely.Geometry, n: int, rng: np.random.Generator) -> FloatArray:
    """``n`` points inside ``geom``: each part in proportion to its area, at least 2."""
    parts = [p for p in shapely.get_parts(geom) if not p.is_empty and p.area > 0]
    areas = np.array([p.area for p in parts])
    counts = np.maximum(2, np.round(n * areas / areas.sum()).astype(int))
    out = []
    for part, k in zip(parts, counts, strict=True):
        centre = deepest_point(part)
        out.append(np.array([[centre.R1, centre.r1]]))
        x0, y0, x1, y1 = part.bounds
        got = 0
        shapely.prepare(part)
        for _ in range(200):
            pts = rng.uniform([x0, y0], [x1, y1], size=(max(4 * k, 16), 2))
            pts = pts[shapely.contains_xy(part, pts[:, 0], pts[:, 1])][: k - 1 - got]
            out.append(pts)
            got += len(pts)
            if got >= k - 1:
                break
    return np.concatenate(out)


def optimize_design(
    problem: Problem,
    criterion: str,
    *,
    load: Load | None = None,
    sensor_error: ArrayLike = 1.0,
    actuator_speed: ArrayLike = 1.0,
    characteristic_length: float | None = None,
    samples: int = DEFAULT_SAMPLES,
    singularity_free: bool = True,
    max_condition: float | None = 25.0,
    regions: Regions | None = None,
    resolution: float | None = None,
    margin: float | None = None,
    seed: int = 0,
    maxiter: int = 60,
    popsize: int = 15,
) -> Optimum:
    """The buildable design of the search region with the best worst-case ``criterion``.

    Parameters
    ----------
    problem
        A 6-legged robot and its trajectories.
    criterion
        ``"dexterity"``, ``"accuracy"``, ``"force"`` or ``"velocity"``.
    load, sensor_error, actuator_speed, characteristic_length, samples
        As for :func:`hexdesign.indices.evaluate`.
    singularity_free, regions, resolution
        As for :func:`search_region`; by default the search stays in the certified
        singularity-free region.
    max_condition
        Search only designs whose worst condition number (moment columns divided by
        the neutral length, sampled) is at most this (None: no bound). Default 25.
    margin
        Search only designs at least this far from the region's boundary
        (``buffer(-margin)``): their tolerance circle is at least ``margin``.
        Default :data:`hexdesign.design.choice.FLOOR_FRACTION` of the window's
        larger side (0 turns it off).
    seed
        Of the random generator (results are reproducible).
    maxiter, popsize
        Of :func:`scipy.optimize.differential_evolution` (population
        ``popsize * 2``).

    Returns
    -------
    Optimum
        Falsy, with a reason, when the search region is empty.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion: expected one of {tuple(CRITERIA)}, got {criterion!r}")
    if margin is not None and not (math.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin: expected a length >= 0, got {margin!r}")
    sense = CRITERIA[criterion][0]
    space = _search_space(
        problem,
        singularity_free=singularity_free,
        max_condition=max_condition,
        regions=regions,
        resolution=resolution,
        margin=margin,
    )
    common = dict(singularity_free=singularity_free, margin=space.margin, samples=samples)
    if space.reason:
        return Optimum(criterion, sense, region=space.geom, reason=space.reason, **common)  # type: ignore[arg-type]
    options = dict(
        load=load,
        sensor_error=sensor_error,
        actuator_speed=actuator_speed,
        characteristic_length=characteristic_length,
    )
    search = _Search(problem, criterion, space.geom, options, samples)
    best_x, best_f = search.run(seed, maxiter, popsize)
    deep = deepest_point(space.inner)
    deep_value = search.value(np.array([deep.R1, deep.r1]))
    if search.sign * deep_value < best_f:  # the deepest point is itself the best found
        best_x, best_f = np.array([deep.R1, deep.r1]), search.sign * deep_value
    value = search.sign * best_f
    improvement = search.sign * (deep_value - value)
    relative = improvement / abs(deep_value) if deep_value != 0.0 else math.nan
    radius = float(shapely.distance(space.inner.boundary, shapely.Point(best_x)))
    indices = performance(
        problem,
        float(best_x[0]),
        float(best_x[1]),
        samples=samples,
        **options,  # type: ignore[arg-type]
    )
    return Optimum(
        criterion,
        sense,
        R1=float(best_x[0]),
        r1=float(best_x[1]),
        value=float(value),
        tolerance_radius=radius,
        deepest=DeepestPoint(deep.R1, deep.r1, deep.radius, deep_value),
        improvement=float(improvement),
        relative_improvement=float(relative),
        indices=indices,
        region=space.geom,
        evaluations=search.evaluations,
        max_condition=max_condition,
        **common,  # type: ignore[arg-type]
    )


@dataclass(frozen=True)
class _Space:
    """The search region (``geom``, eroded by ``margin``), what it was eroded from, or why empty."""

    geom: shapely.Geometry
    inner: shapely.Geometry
    margin: float
    reason: str = ""


def _search_space(
    problem: Problem,
    *,
    singularity_free: bool,
    max_condition: float | None,
    regions: Regions | None,
    resolution: float | None,
    margin: float | None,
) -> _Space:
    """The buildable part of the inner region: positive radii, singularity-free,
    well conditioned, and ``margin`` from its boundary."""
    from hexdesign.design.choice import FLOOR_FRACTION, well_conditioned
    from hexdesign.sets.geoms import polygonal

    inner, regions, _ = search_region(
        problem, singularity_free=singularity_free, regions=regions, resolution=resolution
    )
    pad = FLOOR_FRACTION * regions.window.size if margin is None else float(margin)
    units = f" {problem.units}" if problem.units else ""
    if regions.is_empty:
        why = f"the inner allowable region is empty: {regions.empty_reason}"
        return _Space(inner, inner, pad, why)
    big = 2.0 * max(abs(v) for v in (*regions.window.R1, *regions.window.r1))
    inner = polygonal(shapely.intersection(inner, shapely.box(0.0, 0.0, big, big)))
    if inner.is_empty or inner.area == 0.0:
        why = (
            "no design of the inner allowable region is certified singularity-free"
            if singularity_free
            and not polygonal(
                shapely.intersection(regions.common, shapely.box(0.0, 0.0, big, big))
            ).is_empty
            else "no design of the inner allowable region has positive radii R1, r1 > 0"
        )
        return _Space(inner, inner, pad, why)
    if max_condition is not None:
        inner, lowest = well_conditioned(problem, inner, max_condition)
        if inner.is_empty or inner.area == 0.0:
            why = (
                f"no design has a worst condition number of at most {max_condition:g}: the "
                f"lowest is {lowest:.3g} (sampled; --max-condition)"
            )
            return _Space(inner, inner, pad, why)
    geom = polygonal(shapely.buffer(inner, -pad)) if pad > 0 else inner
    if geom.is_empty or geom.area == 0.0:
        deepest = deepest_point(inner).radius
        why = (
            f"no design is {pad:.4g}{units} or more from the search region's boundary "
            f"(--margin): the deepest is {deepest:.4g}{units} from it"
        )
        return _Space(geom, inner, pad, why)
    return _Space(geom, inner, pad)


class _Search:
    """Differential evolution over the region's box, a penalty outside it, then Nelder-Mead."""

    def __init__(
        self,
        problem: Problem,
        criterion: str,
        geom: shapely.Geometry,
        options: dict[str, Any],
        samples: int,
    ) -> None:
        self.problem, self.criterion, self.geom = problem, criterion, geom
        self.options: dict[str, Any] = dict(options, pose_set=poses(problem, samples=samples))
        self.sign = 1.0 if CRITERIA[criterion][0] == "min" else -1.0
        self.evaluations = 0
        x0, y0, x1, y1 = geom.bounds
        self.box = (x0, y0, x1, y1)
        self.size = max(x1 - x0, y1 - y0)
        self.top, self.spread = 0.0, 1.0
        shapely.prepare(geom)

    def raw(self, x: FloatArray) -> FloatArray:
        self.evaluations += len(x)
        values = criterion_values(self.problem, x, self.criterion, **self.options)
        return np.asarray(self.sign * values)

    def value(self, x: FloatArray) -> float:
        """The criterion (not signed) at one design."""
        return float(self.sign * self.raw(np.atleast_2d(x))[0])

    def objective(self, x: FloatArray) -> FloatArray:
        x = np.atleast_2d(x)
        inside = shapely.contains_xy(self.geom, x[:, 0], x[:, 1])
        out = np.empty(len(x))
        if inside.any():
            out[inside] = self.raw(x[inside])
        # Outside, or singular inside: worse than every sampled value, and worse
        # the farther out, so that the search is led back in.
        dist = shapely.distance(self.geom, shapely.points(x[~inside]))
        out[~inside] = self.top + self.spread * (1.0 + dist / self.size)
        out[~np.isfinite(out)] = self.top + self.spread
        return out

    def run(self, seed: int, maxiter: int, popsize: int) -> tuple[FloatArray, float]:
        """The best design found inside the region and its signed criterion."""
        from scipy.optimize import differential_evolution, minimize

        rng = np.random.default_rng(seed)
        population = _sample_inside(self.geom, max(5, 2 * popsize), rng)
        start = self.raw(population)
        finite = start[np.isfinite(start)]
        self.top = float(finite.max()) if len(finite) else 0.0
        spread = float(finite.max() - finite.min()) if len(finite) else 1.0
        self.spread = spread + 1e-9 * (1.0 + abs(self.top))
        x0, y0, x1, y1 = self.box
        result = differential_evolution(
            lambda x: self.objective(np.asarray(x).T),
            [(x0, x1), (y0, y1)],
            init=np.clip(population, [x0, y0], [x1, y1]),
            maxiter=maxiter,
            tol=1e-10,
            atol=0,
            polish=False,
            vectorized=True,
            updating="deferred",
            seed=int(rng.integers(2**31)),
        )
        best_x = np.asarray(result.x, float)
        best_f = float(self.objective(best_x)[0])
        step = 0.02 * self.size
        local = minimize(
            lambda x: float(self.objective(np.asarray(x))[0]),
            best_x,
            method="Nelder-Mead",
            options={
                "initial_simplex": best_x + np.array([[0.0, 0.0], [step, 0.0], [0.0, step]]),
                "xatol": 1e-7 * self.size,
                "fatol": 0.0,
                "maxiter": 400,
            },
        )
        if float(local.fun) < best_f:
            best_x, best_f = np.asarray(local.x, float), float(local.fun)
        # The best design must be a design of the region: fall back on the best sample.
        if not shapely.contains_xy(self.geom, best_x[0], best_x[1]):
            j = int(np.argmin(np.where(np.isfinite(start), start, np.inf)))
            best_x, best_f = population[j], float(start[j])
        return best_x, best_f
