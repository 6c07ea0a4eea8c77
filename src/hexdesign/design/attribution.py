"""Which constraint bounds the common region where: legs and kinds along its boundary.

Each sample point of the common region's boundary is attributed to the leg and
the constraint kind whose own region's boundary passes closest, and checked with
:func:`hexdesign.check.check_designs` (a point on the boundary is at a limit).
Drawn by :func:`hexdesign.outputs.plotting.plot_boundary_attribution` and tabled
in the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.regions import Regions

__all__ = ["ATTRIBUTION_SAMPLES", "BoundaryAttribution", "boundary_attribution"]

#: Boundary samples of :func:`boundary_attribution` by default.
ATTRIBUTION_SAMPLES = 240


# --------------------------------------------------------------------------- attribution


@dataclass(frozen=True)
class BoundaryAttribution:
    """Which leg and constraint kind bound the common region, at sample points.

    The common region is the intersection of the legs' regions, so each point of
    its boundary lies on the boundary of (at least) one leg's region, or on the
    window's edge. For evenly spaced samples along the boundary this records the
    leg whose region's boundary is nearest (0 for the window's edge: ``R1 >= 0``,
    ``r1 >= 0`` or the problem's window), and within that leg the kind whose
    region's boundary is nearest. Independently, :func:`hexdesign.check_design`
    at the sample gives the constraint with the smallest margin: the one that is
    active there (:attr:`active`).

    Attributes
    ----------
    regions
        The (plain) regions attributed.
    points : (n, 2)
        The samples ``(R1, r1)`` on the common region's boundary.
    legs : (n,)
        The nearest leg, 1-based; 0 for the window's edge.
    kinds : (n,)
        The nearest kind of that leg (``"length"``, ...); ``"window"`` for the edge.
    distances : (n,)
        The distance from the sample to that leg's region boundary.
    active : (n,)
        The check's worst item at the sample, as ``"leg 3 rho_max, trajectory
        'T0' segment 1"``.
    active_margin : (n,)
        Its margin (near 0 on the boundary).
    active_legs : (n,)
        Its legs (1-based).
    constraints : (n,)
        Its constraint (``"rho_max"``, ``"base pyramid face 2"``, ...) where it
        involves the nearest leg, '' elsewhere.
    """

    regions: Regions = field(repr=False)
    points: NDArray[np.float64]
    legs: tuple[int, ...]
    kinds: tuple[str, ...]
    distances: NDArray[np.float64]
    active: tuple[str, ...]
    active_margin: NDArray[np.float64]
    active_legs: tuple[tuple[int, ...], ...] = ()
    constraints: tuple[str, ...] = ()

    def shares(self) -> list[dict[str, Any]]:
        """Per leg, kind and active constraint: the fraction of the samples, largest first.

        Rows ``{leg, kind, constraint, share}``; ``leg`` is None for the window's edge,
        ``constraint`` '' where the check's worst item is not of the nearest leg.
        """
        counts: dict[tuple[int, str, str], int] = {}
        for key in zip(self.legs, self.kinds, self.constraints, strict=True):
            counts[key] = counts.get(key, 0) + 1
        n = max(len(self.legs), 1)
        rows: list[dict[str, Any]] = [
            {
                "leg": leg if leg else None,
                "kind": kind,
                "constraint": constraint,
                "share": count / n,
            }
            for (leg, kind, constraint), count in counts.items()
        ]
        rows.sort(key=lambda r: (-r["share"], r["leg"] or 0, r["kind"], r["constraint"]))
        return rows

    @property
    def agreement(self) -> float | None:
        """The fraction of non-window samples whose active item involves the nearest leg."""
        pairs = [
            (leg, active)
            for leg, active in zip(self.legs, self.active_legs, strict=True)
            if leg != 0
        ]
        if not pairs:
            return None
        return sum(leg in active for leg, active in pairs) / len(pairs)

    def to_dict(self) -> dict[str, Any]:
        return {
            "samples": len(self.legs),
            "shares": self.shares(),
            "agreement": self.agreement,
            "points": [
                {
                    "R1": float(p[0]),
                    "r1": float(p[1]),
                    "leg": leg if leg else None,
                    "kind": kind,
                    "distance": float(d),
                    "constraint": constraint,
                    "active": active,
                    "active_margin": _json_float(float(m)),
                }
                for p, leg, kind, d, constraint, active, m in zip(
                    self.points,
                    self.legs,
                    self.kinds,
                    self.distances,
                    self.constraints,
                    self.active,
                    self.active_margin,
                    strict=True,
                )
            ],
        }


def boundary_attribution(
    regions: Regions, *, samples: int = ATTRIBUTION_SAMPLES
) -> BoundaryAttribution:
    """Attribute the common region's boundary to legs and kinds (see :class:`BoundaryAttribution`).

    ``samples`` points are spread along the boundary (every ring, by length).
    An empty region gives an empty attribution.
    """
    from hexdesign.check import check_designs

    if samples < 1:
        raise ValueError(f"samples: expected at least 1, got {samples}")
    empty = np.zeros((0, 2))
    if regions.common.is_empty:
        return BoundaryAttribution(regions, empty, (), (), np.zeros(0), (), np.zeros(0), (), ())
    rings = [
        ring
        for poly in shapely.get_parts(regions.common)
        for ring in (poly.exterior, *poly.interiors)
    ]
    total = sum(r.length for r in rings)
    pts = []
    for ring in rings:
        k = max(1, round(samples * ring.length / total))
        at = (np.arange(k) + 0.5) / k * ring.length
        pts.append(shapely.get_coordinates(shapely.line_interpolate_point(ring, at)))
    points = np.concatenate(pts)
    geoms = shapely.points(points)
    win = shapely.box(*regions.window.bounds).boundary
    on_window = shapely.distance(win, geoms) <= 1e-9 * regions.window.size
    leg_bounds = np.array([g.boundary for g in regions.legs], dtype=object)
    dist = shapely.distance(leg_bounds[:, None], geoms[None, :])  # (L, n)
    nearest = np.argmin(dist, axis=0)
    legs, kinds = [], []
    for j in range(len(points)):
        if on_window[j]:
            legs.append(0)
            kinds.append("window")
            continue
        i = int(nearest[j])
        legs.append(i + 1)
        by_kind = {
            name: float(shapely.distance(k.legs[i].boundary, geoms[j]))
            for name, k in regions.kinds.items()
        }
        kinds.append(min(by_kind, key=lambda name: by_kind[name]))
    verdicts = check_designs(regions.problem, points)
    active: list[str] = []
    margins: list[float] = []
    active_legs: list[tuple[int, ...]] = []
    constraints: list[str] = []
    for v, leg in zip(verdicts, legs, strict=True):
        worst = v.worst
        if worst is None:
            active.append("")
            margins.append(math.inf)
            active_legs.append(())
            constraints.append("")
            continue
        active.append(f"{worst.constraint} of {worst.label()}")
        margins.append(worst.margin)
        active_legs.append(worst.legs)
        constraints.append(worst.constraint if leg in worst.legs else "")
    distances = np.where(on_window, 0.0, dist[nearest, np.arange(len(points))])
    return BoundaryAttribution(
        regions,
        points,
        tuple(legs),
        tuple(kinds),
        distances.astype(float),
        tuple(active),
        np.asarray(margins, float),
        tuple(active_legs),
        tuple(constraints),
    )


# --------------------------------------------------------------------------- verification


def _json_float(x: float) -> float | None:
    return x if math.isfinite(x) else None
