r"""Choosing one design: the deepest point of the inner allowable region.

Every point of the *inner* common region (``allowable_region(problem,
bound="inner")``) is a valid design. The design chosen here is the centre of the
largest circle inscribed in that region, and the circle's radius ``t`` is the
**manufacturing tolerance** of the design: every ``(R1', r1')`` with

.. math:: (R_1' - R_1)^2 + (r_1' - r_1)^2 \le t^2

lies in the inner region, hence meets every requirement. Errors made on ``R1``
and ``r1`` independently, each within ``+-t / sqrt(2)``
(:attr:`DesignPart.tolerance_each`), are covered too: that square fits in the circle.

Accuracy
--------
The centre is found by :func:`shapely.maximum_inscribed_circle` with an absolute
tolerance ``accuracy = 1e-6 x`` (the part's larger bounding-box side). The radius
reported is then *recomputed* as the exact distance (to floating-point rounding)
from the centre to the inner region's boundary, with :func:`shapely.distance`; so

* it is a guaranteed clearance: the closed disc of that radius lies in the inner
  polygon (a lower bound on the largest inscribed radius);
* no point of the inner polygon has a larger clearance than ``t + accuracy``.

The inner polygon lies inside the exact region; the exact region's best circle
may be larger by about the region's ``error_bound`` as well.

Verification
------------
The chosen design of every part is verified by :func:`hexdesign.check_design`,
which shares no code with the regions, and so are ``32`` points on the best
part's tolerance circle (shrunk by one part in 1e9 against rounding). A failed
verification is a bug in hexdesign: :func:`best_design` then warns
(``RuntimeWarning``) and the choice is falsy with the failing reasons.

Examples
--------
>>> import hexdesign
>>> choice = best_design(hexdesign.example_problem("demo"))
>>> bool(choice), choice.verified, round(choice.tolerance, 1)
(True, True, 2.3)
>>> empty = best_design(hexdesign.example_problem("merlet-trajectory0"))
>>> bool(empty), empty.parts, "leg" in empty.empty_reason
(False, (), True)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import shapely

from hexdesign.check import Verdict, check_designs
from hexdesign.model.problem import Problem
from hexdesign.regions import DEFAULT_TOLERANCE, Regions, allowable_region

__all__ = [
    "CIRCLE_POINTS",
    "CircleCheck",
    "DesignChoice",
    "DesignPart",
    "best_design",
    "design_parts",
]

#: Points of the tolerance circle that :func:`best_design` verifies.
CIRCLE_POINTS = 32
#: The inscribed-circle search stops within this fraction of a part's size.
RELATIVE_ACCURACY = 1e-6
# The circle is verified slightly inside, so that rounding at a tangent vertex
# (which lies on an exact constraint boundary) cannot fail it.
_SHRINK = 1.0 - 1e-9


@dataclass(frozen=True)
class DesignPart:
    """The best design of one connected part of the region.

    Attributes
    ----------
    R1, r1
        The design: the centre of the part's largest inscribed circle.
    tolerance
        The clearance radius: the exact distance from the design to the part's
        boundary. Every design within it is inside the region.
    accuracy
        No point of the part has a clearance above ``tolerance + accuracy``.
    area
        The part's area, squared length units.
    bounds
        ``(R1_min, r1_min, R1_max, r1_max)`` of the part.
    geometry
        The part, a shapely Polygon.
    verdict
        :func:`hexdesign.check_design` of the design (None before verification).
    """

    R1: float
    r1: float
    tolerance: float
    accuracy: float
    area: float
    bounds: tuple[float, float, float, float]
    geometry: shapely.Polygon = field(repr=False)
    verdict: Verdict | None = field(default=None, repr=False)

    @property
    def tolerance_each(self) -> float:
        """``tolerance / sqrt(2)``: a tolerance on ``R1`` and on ``r1`` independently."""
        return self.tolerance / math.sqrt(2.0)

    @property
    def verified(self) -> bool:
        """Whether the design was checked and passed."""
        return self.verdict is not None and self.verdict.valid

    def to_dict(self) -> dict[str, Any]:
        """``R1``, ``r1``, ``tolerance``, ``tolerance_each``, ``accuracy``, ``area``,
        ``bounds``, ``verified`` and ``margin`` (the check's worst margin, or None)."""
        margin = None if self.verdict is None else _json_float(self.verdict.margin)
        return {
            "R1": self.R1,
            "r1": self.r1,
            "tolerance": self.tolerance,
            "tolerance_each": self.tolerance_each,
            "accuracy": self.accuracy,
            "area": self.area,
            "bounds": list(self.bounds),
            "verified": self.verified,
            "margin": margin,
        }


@dataclass(frozen=True)
class CircleCheck:
    """The check of points on the best part's tolerance circle.

    Attributes
    ----------
    points
        How many points, evenly spaced, at radius ``tolerance * (1 - 1e-9)``.
    valid
        Whether every one passed :func:`hexdesign.check_design`.
    margin
        The worst margin over them.
    reasons
        The failures, one line each (empty when valid).
    """

    points: int
    valid: bool
    margin: float
    reasons: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "points": self.points,
            "valid": self.valid,
            "margin": _json_float(self.margin),
            "reasons": list(self.reasons),
        }


@dataclass(frozen=True)
class DesignChoice:
    """The chosen design of a problem, its tolerance, and its verification.

    True iff a design exists and it passed the independent check. An empty
    region gives a falsy choice with :attr:`empty_reason` and no parts.

    Attributes
    ----------
    problem
        The problem.
    regions
        The inner regions the design was chosen in.
    parts
        One :class:`DesignPart` per connected part of the common region, best
        (largest tolerance) first; empty when the region is.
    circle
        The check of the best part's tolerance circle (None when empty).
    empty_reason
        Why there is no design ('' when there is one).
    """

    problem: Problem = field(repr=False)
    regions: Regions = field(repr=False)
    parts: tuple[DesignPart, ...]
    circle: CircleCheck | None = None
    empty_reason: str = ""

    @property
    def found(self) -> bool:
        """Whether the region has a design at all (before verification)."""
        return bool(self.parts)

    @property
    def verified(self) -> bool:
        """Whether every part's design and the best tolerance circle passed the check."""
        return (
            bool(self.parts)
            and all(part.verified for part in self.parts)
            and bool(self.circle and self.circle.valid)
        )

    def __bool__(self) -> bool:
        return self.verified

    @property
    def best(self) -> DesignPart | None:
        """The best part, or None."""
        return self.parts[0] if self.parts else None

    @property
    def R1(self) -> float | None:
        """The chosen base radius, or None when there is no design."""
        return self.parts[0].R1 if self.parts else None

    @property
    def r1(self) -> float | None:
        """The chosen platform radius, or None when there is no design."""
        return self.parts[0].r1 if self.parts else None

    @property
    def tolerance(self) -> float | None:
        """The tolerance radius of the chosen design, or None."""
        return self.parts[0].tolerance if self.parts else None

    @property
    def verdict(self) -> Verdict | None:
        """The check of the chosen design, or None when there is no design."""
        return self.parts[0].verdict if self.parts else None

    @property
    def kinds_modelled(self) -> tuple[str, ...]:
        """The constraint kinds the region accounts for."""
        return tuple(self.regions.kinds)

    @property
    def kinds_verified(self) -> tuple[str, ...]:
        """The constraint kinds :func:`hexdesign.check_design` checked."""
        verdict = self.verdict
        return verdict.kinds if verdict is not None else ()

    def reasons(self) -> list[str]:
        """Why the choice is falsy: the empty region's reason, or the failed checks."""
        if not self.parts:
            return [self.empty_reason]
        out = []
        for k, part in enumerate(self.parts):
            if part.verdict is not None and not part.verdict.valid:
                which = "chosen design" if k == 0 else f"design of part {k + 1}"
                out += [f"{which}: {line}" for line in part.verdict.reasons()]
        if self.circle is not None and not self.circle.valid:
            out += [f"tolerance circle: {line}" for line in self.circle.reasons]
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping with stable keys (see ``docs/design.md``)."""
        regions = self.regions
        best = self.best
        return {
            "problem": self.problem.name or self.problem.source,
            "found": self.found,
            "verified": self.verified,
            "design": None if best is None else {"R1": best.R1, "r1": best.r1},
            "tolerance": None if best is None else best.tolerance,
            "tolerance_each": None if best is None else best.tolerance_each,
            "accuracy": None if best is None else best.accuracy,
            "empty_reason": self.empty_reason,
            "parts": [part.to_dict() for part in self.parts],
            "region": {
                "bound": regions.bound,
                "area": regions.area,
                "parts": len(self.parts),
                "error_bound": regions.error_bound,
                "tolerance": regions.tolerance,
                "window": {"R1": list(regions.window.R1), "r1": list(regions.window.r1)},
            },
            "kinds_modelled": list(self.kinds_modelled),
            "kinds_verified": list(self.kinds_verified),
            "verification": None
            if best is None or best.verdict is None
            else best.verdict.to_dict(),
            "circle_check": None if self.circle is None else self.circle.to_dict(),
            "reasons": [] if self.verified else self.reasons(),
        }


def design_parts(
    region: shapely.Geometry, *, relative_accuracy: float = RELATIVE_ACCURACY
) -> tuple[DesignPart, ...]:
    """The best design of each part of ``region``, best first (not verified).

    Parameters
    ----------
    region
        A shapely (Multi)Polygon in the (R1, r1) plane; other geometry types
        (lines, points) have no interior and give no part.
    relative_accuracy
        The inscribed-circle search's tolerance, as a fraction of each part's
        larger bounding-box side.

    Returns
    -------
    tuple of DesignPart
        Sorted by tolerance, then area, largest first. Empty in, empty out.

    Examples
    --------
    >>> two = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(5, 0, 7, 2)])
    >>> [(round(p.R1, 9), round(p.r1, 9), round(p.tolerance, 9)) for p in design_parts(two)]
    [(6.0, 1.0, 1.0), (0.5, 0.5, 0.5)]
    >>> design_parts(shapely.Polygon())
    ()
    """
    if not (0.0 < relative_accuracy < 1.0):
        raise ValueError(
            f"relative_accuracy: expected a number in (0, 1), got {relative_accuracy!r}"
        )
    parts = []
    for poly in shapely.get_parts(region):
        if poly.geom_type != "Polygon" or poly.is_empty or poly.area <= 0.0:
            continue
        x0, y0, x1, y1 = poly.bounds
        accuracy = relative_accuracy * max(x1 - x0, y1 - y0)
        line = shapely.maximum_inscribed_circle(poly, tolerance=accuracy)
        centre = shapely.get_point(line, 0)
        if not poly.contains(centre):  # degenerate slivers: any interior point will do
            centre = poly.representative_point()
        radius = float(shapely.distance(centre, poly.boundary))
        parts.append(
            DesignPart(
                R1=float(centre.x),
                r1=float(centre.y),
                tolerance=radius,
                accuracy=float(accuracy),
                area=float(poly.area),
                bounds=(float(x0), float(y0), float(x1), float(y1)),
                geometry=poly,
            )
        )
    parts.sort(key=lambda p: (-p.tolerance, -p.area))
    return tuple(parts)


def best_design(
    problem: Problem, *, tolerance: float | None = None, regions: Regions | None = None
) -> DesignChoice:
    """The design deepest inside the inner allowable region, verified.

    Parameters
    ----------
    problem
        A validated problem.
    tolerance
        The regions' boundary tolerance, relative to the window (default
        :data:`hexdesign.regions.DEFAULT_TOLERANCE`); ignored when ``regions`` is given.
    regions
        Precomputed ``allowable_region(problem, bound="inner")``.

    Returns
    -------
    DesignChoice
        Truthy when a design exists and passed :func:`hexdesign.check_design`.

    Raises
    ------
    ValueError
        If ``regions`` is not an inner bound.
    """
    if regions is None:
        regions = allowable_region(
            problem, bound="inner", tolerance=DEFAULT_TOLERANCE if tolerance is None else tolerance
        )
    elif regions.bound != "inner":
        raise ValueError(
            f"regions: expected the inner bound (allowable_region(problem, bound='inner')), "
            f"got bound={regions.bound!r}"
        )
    parts = design_parts(regions.common)
    if not parts:
        reason = regions.empty_reason or "the inner common region has no interior"
        return DesignChoice(problem, regions, (), None, reason)
    best = parts[0]
    angles = np.linspace(0.0, 2.0 * np.pi, CIRCLE_POINTS, endpoint=False)
    radius = best.tolerance * _SHRINK
    ring = np.column_stack([best.R1 + radius * np.cos(angles), best.r1 + radius * np.sin(angles)])
    centres = np.array([[p.R1, p.r1] for p in parts])
    verdicts = check_designs(problem, np.concatenate([centres, ring]))
    parts = tuple(replace(p, verdict=v) for p, v in zip(parts, verdicts, strict=False))
    on_ring = verdicts[len(centres) :]
    circle = CircleCheck(
        points=CIRCLE_POINTS,
        valid=all(on_ring),
        margin=min((v.margin for v in on_ring), default=math.inf),
        reasons=tuple(
            f"R1 = {v.R1:.9g}, r1 = {v.r1:.9g}: {line}" for v in on_ring for line in v.reasons()
        ),
    )
    choice = DesignChoice(problem, regions, parts, circle, "")
    if not choice.verified:
        warnings.warn(
            "hexdesign bug: a design inside the inner region fails check_design: "
            + "; ".join(choice.reasons()[:3]),
            RuntimeWarning,
            stacklevel=2,
        )
    return choice


def _json_float(x: float) -> float | None:
    return x if math.isfinite(x) else None
