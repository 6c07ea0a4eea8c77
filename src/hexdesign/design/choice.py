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

Buildable by default
--------------------
A point of the region is a valid design, not always one an engineer would build.
By default (:class:`Requirements`) the design is chosen among those that also

* have **positive radii**: a window of negative radii is the paper's Figure 7
  convention. By equation (1), ``A_iO = -R_1 (cos alpha_i, sin alpha_i, 0)``, so
  ``R1 -> -R1`` is ``alpha_i -> alpha_i + 180``, and ``r1 -> -r1`` is
  ``beta_i -> beta_i + 180``: a design of negative radii is built as the positive
  one with those attachments turned by 180 degrees (:attr:`DesignChoice.turned`,
  :attr:`DesignChoice.built`, verified by :func:`hexdesign.check_design` too);
* lie in the **certified singularity-free region**
  (:func:`hexdesign.design.singularity.singularity_free_region`, inner bound);
* have a **worst condition number** of at most :data:`MAX_CONDITION` (25) for the
  Jacobian whose moment columns are divided by the neutral length
  ``L = (R1 + r1) / 2`` (:func:`hexdesign.design.indices.neutral_length`),
  sampled at :data:`CONDITION_SAMPLES` lambdas a segment on a grid of designs
  (:data:`CONDITION_GRID` a side) and recomputed at the chosen design;
* have a **tolerance** of at least a floor, by default :data:`FLOOR_FRACTION`
  (0.5 %) of the window's larger side.

When no design meets them all, the choice is falsy with no parts, and
:attr:`DesignChoice.requirement` names the requirement that empties it and
:attr:`DesignChoice.empty_reason` says by how much. ``Requirements.none()``
chooses in the whole inner region, as the paper does.

Verification
------------
The chosen design of every part is verified by :func:`hexdesign.check_design`,
which shares no code with the regions, and so are ``32`` points on the best
part's tolerance circle (shrunk by one part in 1e9 against rounding; those by
:func:`hexdesign.check.check_table`, the same checks with only their yes/no and
margin kept, and full verdicts for any that fail). A failed verification is a
bug in hexdesign: :func:`best_design` then warns
(``RuntimeWarning``) and the choice is falsy with the failing reasons.

Examples
--------
>>> import hexdesign
>>> choice = best_design(hexdesign.example_problem("demo"))
>>> bool(choice), choice.verified, choice.buildable, choice.condition <= MAX_CONDITION
(True, True, True, True)
>>> 1 / 3 <= choice.r1 / choice.R1 <= 1
True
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
import shapely.ops

from hexdesign.check import Verdict, check_designs, check_table
from hexdesign.model.problem import Leg, Problem, Window
from hexdesign.regions import DEFAULT_TOLERANCE, Regions, allowable_region

__all__ = [
    "CIRCLE_POINTS",
    "CONDITION_GRID",
    "CONDITION_SAMPLES",
    "FLOOR_FRACTION",
    "MAX_CONDITION",
    "CircleCheck",
    "DesignChoice",
    "DesignPart",
    "Requirements",
    "best_design",
    "design_parts",
    "well_conditioned",
]

#: Points of the tolerance circle that :func:`best_design` verifies.
CIRCLE_POINTS = 32
#: The inscribed-circle search stops within this fraction of a part's size.
RELATIVE_ACCURACY = 1e-6
#: The default tolerance floor, as a fraction of the window's larger side.
FLOOR_FRACTION = 0.005
#: The default bound on the worst condition number (moment columns divided by L).
MAX_CONDITION = 25.0
#: Lambdas per segment for the conditioning of the grid of designs.
CONDITION_SAMPLES = 9
#: Grid points along each side of a part's box for the conditioning.
CONDITION_GRID = 48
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
class Requirements:
    """What a design must have, beyond the allowable region, to be chosen.

    Attributes
    ----------
    positive
        Positive radii (negative ones are turned into positive ones with the
        attachments turned by 180 degrees).
    tolerance_floor
        The smallest tolerance accepted, in length units; None: :data:`FLOOR_FRACTION`
        of the window's larger side.
    singularity_free
        Inside the certified singularity-free region.
    max_condition
        The largest worst condition number accepted (None: no bound).
    length
        ``L`` of the conditioning; None: the neutral length ``(R1 + r1) / 2``.
    """

    positive: bool = True
    tolerance_floor: float | None = None
    singularity_free: bool = True
    max_condition: float | None = MAX_CONDITION
    length: float | None = None

    def __post_init__(self) -> None:
        floor = self.tolerance_floor
        if floor is not None and not (math.isfinite(floor) and floor >= 0):
            raise ValueError(f"tolerance_floor: expected a length >= 0, got {floor!r}")
        kmax = self.max_condition
        if kmax is not None and not (kmax >= 1):
            raise ValueError(f"max_condition: expected a number >= 1, got {kmax!r}")
        if self.length is not None and not (math.isfinite(self.length) and self.length > 0):
            raise ValueError(f"length: expected a length > 0, got {self.length!r}")

    @classmethod
    def none(cls) -> Requirements:
        """No requirement beyond the allowable region (the paper's choice)."""
        return cls(positive=False, tolerance_floor=0.0, singularity_free=False, max_condition=None)

    def floor(self, window: Window) -> float:
        """The tolerance floor for ``window``, in length units."""
        if self.tolerance_floor is not None:
            return float(self.tolerance_floor)
        return FLOOR_FRACTION * window.size

    def to_dict(self, window: Window) -> dict[str, Any]:
        return {
            "positive": self.positive,
            "tolerance_floor": self.floor(window),
            "singularity_free": self.singularity_free,
            "max_condition": self.max_condition,
            "length": "neutral: (R1 + r1) / 2" if self.length is None else self.length,
        }


@dataclass(frozen=True)
class DesignChoice:
    """The chosen design of a problem, its tolerance, and its verification.

    True iff a design meets every requirement and passed the independent check.
    An empty region, or one where nothing meets the requirements, gives a falsy
    choice with :attr:`empty_reason` (and :attr:`requirement`) and no parts.

    Attributes
    ----------
    problem
        The problem.
    regions
        The inner regions the design was chosen in.
    parts
        One :class:`DesignPart` per connected part of the set chosen in (the inner
        common region within the requirements), best first, in the regions'
        coordinates (signed radii); empty when there is no design.
    circle
        The check of the best part's tolerance circle (None when empty).
    empty_reason
        Why there is no design ('' when there is one), with the numbers.
    requirements
        The requirements the design was chosen under.
    requirement
        The requirement that leaves no design ('' when there is one, or when the
        allowable region itself is empty): ``"positive radii"``,
        ``"singularity-free"``, ``"condition number"`` or ``"tolerance floor"``.
    turned
        ``(base, platform)``: whether the attachments are turned by 180 degrees
        (``alpha + 180``, ``beta + 180``) to give the design positive radii.
    built
        The problem with the attachments so turned (``problem`` itself if not).
    built_verdict
        :func:`hexdesign.check_design` of the built design on ``built`` (None when
        no attachment is turned: then it is :attr:`verdict`).
    condition
        The design's worst condition number (moment columns divided by
        ``length``), sampled at :data:`hexdesign.design.indices.DEFAULT_SAMPLES`.
    length
        That ``L``.
    singularity_margin
        The distance from the design to the nearest design of the window not
        certified singularity-free (``inf`` when every one is; NaN when the
        singularity-free region was not computed).
    binding
        What the tolerance circle touches: the constraint, leg and trajectory that
        bound it, or the requirement.
    floor
        The tolerance floor applied.
    notes
        Plain warnings: a tolerance under the floor, a near-singular design, a
        design on the window's edge.
    lean
        True when chosen by ``best_design(..., lean=True)``'s fast path: the same
        design, tolerance and verification, but :attr:`parts` holds the best part
        only (its ``area``, ``bounds`` and ``geometry`` those of the part of the
        region searched), :attr:`singularity_margin` is a certified lower bound
        (the tolerance: the whole tolerance disc is certified singularity-free)
        and :attr:`binding` is not named (``""``, or the window's edge the
        tolerance circle reaches). :meth:`to_dict` does not say so: a study's
        table is what uses it.
    """

    problem: Problem = field(repr=False)
    regions: Regions = field(repr=False)
    parts: tuple[DesignPart, ...]
    circle: CircleCheck | None = None
    empty_reason: str = ""
    requirements: Requirements = field(default_factory=Requirements)
    requirement: str = ""
    turned: tuple[bool, bool] = (False, False)
    built: Problem | None = field(default=None, repr=False)
    built_verdict: Verdict | None = field(default=None, repr=False)
    condition: float = math.nan
    length: float = math.nan
    singularity_margin: float = math.nan
    binding: str = ""
    floor: float = 0.0
    notes: tuple[str, ...] = ()
    lean: bool = False

    @property
    def found(self) -> bool:
        """Whether a design meets the requirements (before verification)."""
        return bool(self.parts)

    @property
    def verified(self) -> bool:
        """Whether every part's design and the best tolerance circle passed the check."""
        return (
            bool(self.parts)
            and all(part.verified for part in self.parts)
            and bool(self.circle and self.circle.valid)
            and (self.built_verdict is None or self.built_verdict.valid)
        )

    @property
    def buildable(self) -> bool:
        """Whether the design meets every requirement (its measured numbers agree)."""
        if not self.parts:
            return False
        req = self.requirements
        tol = self.parts[0].tolerance
        kmax = req.max_condition
        return (
            tol >= self.floor
            and (kmax is None or self.condition <= kmax)
            and (not req.singularity_free or self.singularity_margin > 0)
            and (not req.positive or ((self.R1 or 0.0) > 0 and (self.r1 or 0.0) > 0))
        )

    def __bool__(self) -> bool:
        return self.verified

    def __repr__(self) -> str:
        if not self.parts:
            return f"DesignChoice(no design: {self.empty_reason})"
        return (
            f"DesignChoice(R1={self.R1:.6g}, r1={self.r1:.6g}, tolerance={self.tolerance:.4g}, "
            f"condition={self.condition:.3g}, verified={self.verified})"
        )

    def _repr_html_(self) -> str:
        from html import escape

        if not self.parts:
            return f"<p><b>No design</b>: {escape(self.empty_reason)}</p>"
        rows = [
            ("R1, r1", f"{self.R1:.6g}, {self.r1:.6g}"),
            ("tolerance", f"{self.tolerance:.4g} (floor {self.floor:.4g})"),
            ("worst condition number", f"{self.condition:.3g}"),
            ("singularity margin", f"{self.singularity_margin:.4g}"),
            ("binding", self.binding),
            ("verified", "yes" if self.verified else "NO"),
            *(("warning", note) for note in self.notes),
        ]
        body = "".join(f"<tr><th>{escape(k)}</th><td>{escape(v)}</td></tr>" for k, v in rows)
        return f"<table>{body}</table>"

    @property
    def best(self) -> DesignPart | None:
        """The best part, or None."""
        return self.parts[0] if self.parts else None

    @property
    def signs(self) -> tuple[float, float]:
        """``(-1 or 1, -1 or 1)``: the signs of the chosen design in the regions' plane."""
        return (-1.0 if self.turned[0] else 1.0, -1.0 if self.turned[1] else 1.0)

    @property
    def R1(self) -> float | None:
        """The base radius to build (positive when required), or None when there is no design."""
        return self.signs[0] * self.parts[0].R1 if self.parts else None

    @property
    def r1(self) -> float | None:
        """The platform radius to build, or None when there is no design."""
        return self.signs[1] * self.parts[0].r1 if self.parts else None

    @property
    def tolerance(self) -> float | None:
        """The tolerance radius of the chosen design, or None."""
        return self.parts[0].tolerance if self.parts else None

    @property
    def verdict(self) -> Verdict | None:
        """The check of the chosen design (regions' plane), or None when there is no design."""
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
        if self.built_verdict is not None and not self.built_verdict.valid:
            out += [f"turned design: {line}" for line in self.built_verdict.reasons()]
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping with stable keys (see ``docs/design.md``)."""
        regions = self.regions
        best = self.best
        return {
            "problem": self.problem.name or self.problem.source,
            "units": self.problem.units,
            "found": self.found,
            "verified": self.verified,
            "buildable": self.buildable,
            "design": None if best is None else {"R1": self.R1, "r1": self.r1},
            "turned": {"base": self.turned[0], "platform": self.turned[1]},
            "tolerance": None if best is None else best.tolerance,
            "tolerance_each": None if best is None else best.tolerance_each,
            "accuracy": None if best is None else best.accuracy,
            "condition": _json_float(self.condition),
            "condition_length": _json_float(self.length),
            "singularity_margin": _json_float(self.singularity_margin),
            "binding": self.binding,
            "warnings": list(self.notes),
            "requirements": self.requirements.to_dict(regions.window),
            "requirement": self.requirement,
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
    problem: Problem,
    *,
    tolerance: float | None = None,
    regions: Regions | None = None,
    requirements: Requirements | None = None,
    lean: bool = False,
) -> DesignChoice:
    """The design deepest inside the inner allowable region within the requirements, verified.

    Parameters
    ----------
    problem
        A validated problem.
    tolerance
        The regions' boundary tolerance, relative to the window (default
        :data:`hexdesign.regions.DEFAULT_TOLERANCE`); ignored when ``regions`` is given.
    regions
        Precomputed ``allowable_region(problem, bound="inner")``.
    requirements
        What a design must have to be chosen (default :class:`Requirements`:
        buildable); ``Requirements.none()`` for the whole inner region.
    lean
        Try the fast path first (for studies of many variants): take the deepest
        design of the inner region (per quadrant when positive radii are required)
        and certify it at that design only: its tolerance at least the floor, its
        tolerance disc inside the certified singularity-free region (the same
        quadtree restricted to the disc,
        :func:`hexdesign.design.singularity.disc_singularity_free`), and a certified
        bound of the sampled worst condition number (:func:`hexdesign.design.indices.condition_bound`)
        of at most the bound over the disc widened by one cell of the conditioning
        grid, so that every grid cell it meets is well conditioned. Then the full
        search would choose that design too (its region within the requirements
        holds the same deepest disc), and it is returned with
        :attr:`DesignChoice.lean` set (best part only, no binding named, the
        singularity margin a lower bound). Otherwise (a candidate not certified),
        the full search runs, as without ``lean``.

    Returns
    -------
    DesignChoice
        Truthy when a design meets the requirements and passed
        :func:`hexdesign.check_design`; falsy with the reason otherwise.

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
    req = requirements if requirements is not None else Requirements()
    floor = req.floor(regions.window)
    base = DesignChoice(problem, regions, (), None, "", req, floor=floor)
    if not _has_interior(regions.common):
        reason = regions.empty_reason or "the inner common region has no interior"
        return replace(base, empty_reason=reason)
    six = len(problem.legs) == 6
    if lean:
        fast = _lean_candidate(problem, regions, req, floor)
        if fast is not None:
            turned = (fast[0][0] < 0, fast[0][1] < 0)
            choice = replace(base, parts=fast[1], turned=turned, built=_turn(problem, turned))
            return _warn_unverified(_measure(_verify(choice), None, lean=True))
    free = _free_region(problem, regions) if six else None
    signs, parts, requirement, why = _choose(problem, regions, req, free, floor)
    if not parts:
        return replace(base, requirement=requirement, empty_reason=why)
    turned = (signs[0] < 0, signs[1] < 0)
    choice = _verify(replace(base, parts=parts, turned=turned, built=_turn(problem, turned)))
    return _warn_unverified(_measure(choice, free))


def _has_interior(region: shapely.Geometry) -> bool:
    """Whether :func:`design_parts` of ``region`` has a part (a polygon of positive area)."""
    return any(
        p.geom_type == "Polygon" and not p.is_empty and p.area > 0.0
        for p in shapely.get_parts(region)
    )


def _warn_unverified(choice: DesignChoice) -> DesignChoice:
    if not choice.verified:
        warnings.warn(
            "hexdesign bug: a design inside the inner region fails check_design: "
            + "; ".join(choice.reasons()[:3]),
            RuntimeWarning,
            stacklevel=3,
        )
    return choice


def _free_problem(problem: Problem) -> Problem:
    """The problem whose segments the singularity-free region is certified on."""
    if problem.turns:
        from hexdesign.motions import sample_problem

        return sample_problem(problem)
    return problem


def _lean_candidate(
    problem: Problem, regions: Regions, req: Requirements, floor: float
) -> tuple[tuple[float, float], tuple[DesignPart, ...]] | None:
    """The design :func:`_choose` would choose, when certified cheaply; else None.

    The deepest design of the inner region's best quadrant first: when its whole
    tolerance disc meets the requirements, the region within them holds that disc,
    so its deepest disc is that one (every other quadrant's is at most as large).
    When only the conditioning bounds it, :func:`_lean_conditioned`. The quadrants
    are compared in :func:`_choose`'s order, the first strictly deepest winning.
    """
    found = []
    for sg, piece in _quadrants(regions.common, req.positive):
        parts = design_parts(piece)
        if parts:
            found.append((sg, piece, parts[0]))
    if not found:
        return None
    k = max(range(len(found)), key=lambda j: (found[j][2].tolerance, -j))
    signs, piece, part = found[k]
    others = max((f[2].tolerance for j, f in enumerate(found) if j != k), default=-math.inf)
    if not (part.tolerance >= floor and part.tolerance > 0.0):
        return None
    if len(problem.legs) != 6:
        return signs, (part,)
    centre, radius = (part.R1, part.r1), part.tolerance
    free = None
    if req.singularity_free:
        from hexdesign.design.singularity import FreeCertifier

        free = FreeCertifier(_free_problem(problem), regions.window)
        if not free.covers(_disc(centre, radius)):
            return None
    if req.max_condition is None:
        return signs, (part,)
    # A cell of well_conditioned's grid over the quadrant's remaining part (inside
    # this piece's box) that meets the disc has its corners within a cell diagonal.
    x0, y0, x1, y1 = piece.bounds
    cell = math.hypot(x1 - x0, y1 - y0) / CONDITION_GRID
    from hexdesign.design.indices import poses

    pose_set = poses(problem, samples=CONDITION_SAMPLES)
    if _conditioned_disc(problem, centre, radius + cell, req, pose_set):
        return signs, (part,)
    best = _lean_conditioned(problem, req, piece, part, pose_set, free)
    if best is None or best.tolerance < floor or not best.tolerance > others:
        return None
    return signs, (best,)


def _disc(centre: tuple[float, float], radius: float) -> shapely.Geometry:
    """A 32-gon holding the closed disc (circumscribed)."""
    return shapely.Point(centre).buffer(radius / math.cos(math.pi / 32), quad_segs=8)


def _lean_conditioned(
    problem: Problem,
    req: Requirements,
    piece: shapely.Geometry,
    part: DesignPart,
    pose_set: Any,
    free: Any,
) -> DesignPart | None:
    """The deepest design of ``piece`` within the requirements, as :func:`_choose` finds it
    (:func:`well_conditioned`'s grid), from the grid near the piece's deepest disc only.

    :func:`_choose` searches ``p``, the piece within the singularity-free region,
    in the cells of ``well_conditioned``'s grid over ``p``'s box (``free.box``)
    whose corners are well conditioned. Any disc in ``p`` of radius ``r >= guess``
    has its centre in the piece eroded by ``guess`` and lies within
    ``part.tolerance`` of it (the zone); the piece's part in the zone is certified
    free (so it is ``p``'s part there); only the grid's cells meeting that part are
    classified (blocks by
    :func:`hexdesign.design.indices.condition_bounds`, the rest node by node as
    ``well_conditioned`` does), the others are left out. The deepest disc found
    there is the deepest overall when its radius is at least ``guess`` (tried at
    0.95 of the piece's tolerance, then at the radius found). None when nothing is
    found.
    """
    from hexdesign.sets.geoms import polygonal

    assert req.max_condition is not None
    box: tuple[float, float, float, float] | None = piece.bounds
    if free is not None:
        box = free.box(piece)
        if box is None:  # the piece's free part, cell by cell
            whole = free.part(piece)
            if whole.is_empty or not whole.area > 0.0:
                return None
            box = whole.bounds
    assert box is not None
    x0, y0, x1, y1 = box
    xs = np.linspace(x0, x1, CONDITION_GRID + 1)
    ys = np.linspace(y0, y1, CONDITION_GRID + 1)
    dx, dy = np.diff(xs), np.diff(ys)
    known = np.zeros((len(xs), len(ys)), np.int8)  # 0 unknown, 1 good, -1 bad
    guess = 0.95 * part.tolerance
    for _ in range(2):
        zone = shapely.buffer(shapely.buffer(piece, -guess), part.tolerance)
        searched = shapely.intersection(piece, zone)
        if zone.is_empty or (free is not None and not free.covers(searched)):
            return None
        shapely.prepare(searched)
        # (G, G): the cells that can cut it, among those that meet its bounding box
        near = np.zeros((CONDITION_GRID, CONDITION_GRID), bool)
        bx0, by0, bx1, by1 = searched.bounds
        i = np.nonzero((xs[:-1] <= bx1) & (xs[:-1] + dx >= bx0))[0]
        j = np.nonzero((ys[:-1] <= by1) & (ys[:-1] + dy >= by0))[0]
        if len(i) and len(j):
            gi, gj = np.meshgrid(i, j, indexing="ij")
            boxes = shapely.box(xs[gi], ys[gj], xs[gi] + dx[gi], ys[gj] + dy[gj])
            near[gi, gj] = shapely.intersects(searched, boxes)
        need = _corner_nodes(near)
        _classify_nodes(
            problem, xs, ys, need & (known == 0), known, req.max_condition, req.length, pose_set
        )
        good = _all_corners(known == 1)
        bad = near & ~good
        if bad.any():
            bi, bj = np.nonzero(bad)
            cells = shapely.box(xs[bi], ys[bj], xs[bi] + dx[bi], ys[bj] + dy[bj])
            searched = shapely.difference(searched, shapely.union_all(cells))
        found = design_parts(polygonal(searched))
        if not found:
            return None
        if found[0].tolerance >= guess:
            return found[0]
        guess = found[0].tolerance
    return None


def _corner_nodes(cells: np.ndarray) -> np.ndarray:
    """The grid nodes that are a corner of some marked cell: (G + 1, G + 1) from (G, G)."""
    g0, g1 = cells.shape
    nodes = np.zeros((g0 + 1, g1 + 1), bool)
    for di in (0, 1):
        for dj in (0, 1):
            nodes[di : di + g0, dj : dj + g1] |= cells
    return nodes


def _all_corners(nodes: np.ndarray) -> np.ndarray:
    """The grid cells whose four corners are marked: (G, G) from (G + 1, G + 1)."""
    return np.asarray(nodes[:-1, :-1] & nodes[1:, :-1] & nodes[:-1, 1:] & nodes[1:, 1:])


def _classify_nodes(
    problem: Problem,
    xs: np.ndarray,
    ys: np.ndarray,
    need: np.ndarray,
    known: np.ndarray,
    kmax: float,
    length: float | None,
    pose_set: Any,
    *,
    size: int = 4,
) -> None:
    """Mark the ``need``-ed grid nodes good (1) or bad (-1) in ``known``, as
    ``criterion_values(...) <= kmax`` does at the poses ``pose_set``: blocks of
    ``size`` cells a side decided by :func:`condition_classes` (certified bounds),
    split down to 3 x 3 nodes, the rest evaluated."""
    from hexdesign.design.indices import condition_classes, criterion_values

    n = len(xs) - 1
    blocks = [(i, j) for i in range(0, n, size) for j in range(0, n, size)]
    evaluate: list[tuple[int, int, int, int]] = []
    if size < 2:
        evaluate = [(0, n, 0, n)]
    # needed[a, c] = how many nodes (i < a, j < c) are needed: a block's count in 4 reads
    needed = np.zeros((n + 2, n + 2), np.intp)
    needed[1:, 1:] = np.cumsum(np.cumsum(need, axis=0), axis=1)
    while blocks and size >= 2:
        starts = np.array(blocks).reshape(-1, 2)
        ends = np.minimum(starts + size, n)
        i0, i1, j0, j1 = starts[:, 0], ends[:, 0] + 1, starts[:, 1], ends[:, 1] + 1
        keep = needed[i1, j1] - needed[i0, j1] - needed[i1, j0] + needed[i0, j0] > 0
        if not keep.any():
            break
        starts, ends = starts[keep], ends[keep]
        spans = [
            (int(i), int(e), int(j), int(f))
            for (i, j), (e, f) in zip(starts.tolist(), ends.tolist(), strict=True)
        ]
        box = np.column_stack([xs[starts[:, 0]], xs[ends[:, 0]], ys[starts[:, 1]], ys[ends[:, 1]]])
        centres = np.column_stack([(box[:, 0] + box[:, 1]) / 2, (box[:, 2] + box[:, 3]) / 2])
        halves = np.column_stack([(box[:, 1] - box[:, 0]) / 2, (box[:, 3] - box[:, 2]) / 2])
        classes = condition_classes(
            problem, centres, halves, kmax, characteristic_length=length, pose_set=pose_set
        )
        blocks = []
        for (a, b, c, d), decided in zip(spans, classes, strict=True):
            sl = (slice(a, b + 1), slice(c, d + 1))
            if decided:
                known[sl][need[sl]] = decided
            elif size > 2:
                half = size // 2
                blocks += [(a, c), (a + half, c), (a, c + half), (a + half, c + half)]
            else:
                evaluate.append((a, b, c, d))
        size //= 2
    todo = np.zeros_like(need)
    for a, b, c, d in evaluate:
        todo[a : b + 1, c : d + 1] = True
    todo &= need & (known == 0)
    i, j = np.nonzero(todo)
    if len(i):  # the nodes' own values, by the bounds of boxes of no size first
        nodes = np.column_stack([xs[i], ys[j]])
        known[i, j] = condition_classes(
            problem,
            nodes,
            np.zeros_like(nodes),
            kmax,
            characteristic_length=length,
            pose_set=pose_set,
        )
        close = known[i, j] == 0
        i, j = i[close], j[close]
    if len(i):
        kappa = criterion_values(
            problem,
            np.column_stack([xs[i], ys[j]]),
            "dexterity",
            characteristic_length=length,
            pose_set=pose_set,
        )
        known[i, j] = np.where(kappa <= kmax, 1, -1)


def _conditioned_disc(
    problem: Problem,
    centre: tuple[float, float],
    radius: float,
    req: Requirements,
    pose_set: Any,
    *,
    depth: int = 6,
    most: int = 256,
) -> bool:
    """Whether a certified bound of the sampled worst condition number is at most the
    requirement's over the disc: boxes covering it, split where the bound is too loose
    (up to ``depth`` times, ``most`` boxes at once). False at once when the disc's
    centre or a point of its circle is certainly above it."""
    from hexdesign.design.indices import condition_classes

    kmax = req.max_condition
    assert kmax is not None
    angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    probe = np.array(centre) + radius * np.column_stack([np.cos(angles), np.sin(angles)])
    probe = np.concatenate([[centre], probe])
    offsets = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])

    def quarters(boxes: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
        """The quarters (half-side ``half``) of ``boxes`` that meet the disc, and the
        index of the box each comes from."""
        kids = (boxes[:, None, :] + half * offsets[None]).reshape(-1, 2)
        gap = np.maximum(np.abs(kids - np.asarray(centre)) - half, 0.0)
        meets = np.hypot(gap[:, 0], gap[:, 1]) <= radius
        return kids[meets], np.repeat(np.arange(len(boxes)), 4)[meets]

    def classify(points: np.ndarray, halves: np.ndarray) -> np.ndarray:
        return condition_classes(
            problem, points, halves, kmax, characteristic_length=req.length, pose_set=pose_set
        )

    # The probe and the first levels of boxes in one call (a box's class depends on
    # that box alone): each level holds every quarter of the level above that meets
    # the disc; the search below uses those of the undecided boxes, in the same order.
    boxes, half = np.array([centre], float), radius
    levels = [(boxes, half, np.zeros(1, np.intp))]
    while len(levels) < min(3, depth + 1):
        half /= 2.0
        boxes, parent = quarters(boxes, half)
        levels.append((boxes, half, parent))
    decided = classify(
        np.concatenate([probe, *(b for b, _, _ in levels)]),
        np.concatenate([np.zeros_like(probe), *(np.full_like(b, h) for b, h, _ in levels)]),
    )
    if np.any(decided[: len(probe)] == -1):
        return False
    ends = np.cumsum([len(probe), *(len(b) for b, _, _ in levels)])
    boxes, half, _ = levels[0]
    classes = decided[ends[0] : ends[1]]
    for level in range(depth + 1):
        if np.any(classes == -1):
            return False
        undecided = classes != 1
        if not undecided.any():
            return True
        if level == depth:
            return False
        known = level + 1 < len(levels)
        if known:
            # Level 0 is the one box of the disc, so when the search goes on every box
            # of level 1 is kept: ``parent`` indexes whole levels, as ``undecided`` does.
            every, half, parent = levels[level + 1]
            pick = undecided[parent]
            boxes, classes = every[pick], decided[ends[level + 1] : ends[level + 2]][pick]
        else:
            half /= 2.0
            boxes, _ = quarters(boxes[undecided], half)
        if len(boxes) > most:
            return False
        if not known:
            classes = classify(boxes, np.full_like(boxes, half))
    return False


def _free_region(problem: Problem, regions: Regions) -> shapely.Geometry:
    """The inner singularity-free region over the regions' window.

    For motions that turn (workspaces, reorienting segments) it is the region of the
    motions' sample poses (:func:`hexdesign.motions.sample_problem`): certified at
    those poses, sampled between them (docs/design.md says so).
    """
    from hexdesign.design.singularity import singularity_free_region

    return singularity_free_region(_free_problem(problem), window=regions.window).inner


def _quadrants(common: shapely.Geometry, positive: bool) -> list[tuple[tuple[float, float], Any]]:
    """The parts of ``common`` in each quadrant (all of it when ``positive`` is False)."""
    from hexdesign.sets.geoms import polygonal

    if not positive:
        return [((1.0, 1.0), common)]
    x0, y0, x1, y1 = common.bounds
    big = 2.0 * max(abs(x0), abs(x1), abs(y0), abs(y1), 1.0)
    out = []
    for sx, sy in ((1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)):
        box = shapely.box(
            min(0.0, sx * big), min(0.0, sy * big), max(0.0, sx * big), max(0.0, sy * big)
        )
        piece = polygonal(shapely.intersection(common, box))
        if piece.area > 0.0:
            out.append(((sx, sy), piece))
    return out


def well_conditioned(
    problem: Problem,
    region: shapely.Geometry,
    max_condition: float,
    *,
    length: float | None = None,
    grid: int = CONDITION_GRID,
    samples: int = CONDITION_SAMPLES,
) -> tuple[shapely.Geometry, float]:
    """The part of ``region`` whose worst condition number is at most ``max_condition``.

    Sampled, not certified: the union of the cells of a ``grid x grid`` grid over
    the region's box whose four corners have a worst condition number (over the
    trajectories sampled at ``samples`` lambdas a segment, moment columns divided
    by ``length``, default the neutral length) of at most ``max_condition``.
    Only the nodes of cells that meet the region count; blocks of them are decided
    at once by :func:`hexdesign.design.indices.condition_classes` (certified at the
    same sampled poses, so the cells are those of evaluating every node).

    Returns
    -------
    (geometry, lowest)
        ``lowest`` is the lowest worst condition number over the grid's nodes in
        the region when the geometry is empty (every such node evaluated then);
        otherwise ``max_condition`` itself (the region holds designs within it).
    """
    from hexdesign.design.indices import criterion_values, poses
    from hexdesign.sets.geoms import polygonal

    x0, y0, x1, y1 = region.bounds
    xs, ys = np.linspace(x0, x1, grid + 1), np.linspace(y0, y1, grid + 1)
    gx, gy = np.meshgrid(xs[:-1], ys[:-1], indexing="ij")
    cells = shapely.box(gx, gy, gx + np.diff(xs)[:, None], gy + np.diff(ys)[None, :])
    shapely.prepare(region)
    near = shapely.intersects(region, cells)  # (grid, grid)
    need = _corner_nodes(near)
    known = np.zeros(need.shape, np.int8)  # 0 unknown, 1 good, -1 bad
    pose_set = poses(problem, samples=samples)
    _classify_nodes(problem, xs, ys, need, known, max_condition, length, pose_set)
    keep = near & _all_corners(known == 1)
    i, j = np.nonzero(keep)
    union = shapely.union_all(cells[i, j]) if len(i) else shapely.Polygon()
    found = polygonal(shapely.intersection(region, union))
    if not found.is_empty and found.area > 0.0:
        return found, float(max_condition)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    inside = shapely.contains_xy(region, gx, gy)
    if not inside.any():
        return found, math.inf
    kappa = criterion_values(
        problem,
        np.column_stack([gx[inside], gy[inside]]),
        "dexterity",
        characteristic_length=length,
        pose_set=pose_set,
    )
    return found, float(np.min(kappa))


def _choose(
    problem: Problem,
    regions: Regions,
    req: Requirements,
    free: shapely.Geometry | None,
    floor: float,
) -> tuple[tuple[float, float], tuple[DesignPart, ...], str, str]:
    """The best quadrant's parts within the requirements, or the requirement that empties them.

    Returns ``(signs, parts, requirement, reason)``; parts are empty when a
    requirement leaves no design (then ``requirement`` and ``reason`` say which).
    """
    units = f" {problem.units}" if problem.units else ""
    pieces = _quadrants(regions.common, req.positive)
    if not pieces:
        return (
            (1.0, 1.0),
            (),
            "positive radii",
            ("no design of the inner region has R1 != 0 and r1 != 0 with an interior"),
        )
    if req.singularity_free and free is not None:
        area = sum(p.area for _, p in pieces)
        pieces = [(sg, shapely.intersection(p, free)) for sg, p in pieces]
        pieces = [(sg, p) for sg, p in pieces if p.area > 0.0]
        if not pieces:
            return (
                (1.0, 1.0),
                (),
                "singularity-free",
                (
                    f"no design of the inner region (area {area:.4g}{units}^2) is certified "
                    "singularity-free: some required segment meets a singularity for every design"
                ),
            )
    if req.max_condition is not None and len(problem.legs) == 6:
        kept, lowest = [], math.inf
        for sg, p in pieces:
            good, low = well_conditioned(problem, p, req.max_condition, length=req.length)
            lowest = min(lowest, low)
            if good.area > 0.0:
                kept.append((sg, good))
        if not kept:
            return (
                (1.0, 1.0),
                (),
                "condition number",
                (
                    f"no design has a worst condition number of at most {req.max_condition:g}: "
                    f"the lowest over the remaining region is {lowest:.3g} (sampled), "
                    f"{lowest / req.max_condition:.2f} times the bound"
                ),
            )
        pieces = kept
    best: tuple[tuple[float, float], tuple[DesignPart, ...]] | None = None
    for sg, p in pieces:
        parts = design_parts(p)
        if parts and (best is None or parts[0].tolerance > best[1][0].tolerance):
            best = (sg, parts)
    if best is None:
        return (1.0, 1.0), (), "positive radii", "the remaining region has no interior"
    if best[1][0].tolerance < floor:
        t = best[1][0].tolerance
        return (
            best[0],
            (),
            "tolerance floor",
            (
                f"the largest tolerance within the other requirements is {t:.4g}{units}, under the "
                f"floor of {floor:.4g}{units} (short by {floor - t:.3g}{units})"
            ),
        )
    return best[0], best[1], "", ""


def _turn(problem: Problem, turned: tuple[bool, bool]) -> Problem:
    """``problem`` with the base (alpha) and/or platform (beta) attachments turned by 180 deg."""
    if not any(turned):
        return problem

    def turn(leg: Leg) -> Leg:
        alpha = (leg.alpha + 180.0) % 360.0 if turned[0] else leg.alpha
        beta = (leg.beta + 180.0) % 360.0 if turned[1] else leg.beta
        return replace(leg, alpha=alpha, beta=beta)

    return replace(problem, legs=tuple(turn(leg) for leg in problem.legs))


def _verify(choice: DesignChoice) -> DesignChoice:
    """Check every part's design and points of the best tolerance circle (and the turned design)."""
    parts, problem = choice.parts, choice.problem
    best = parts[0]
    angles = np.linspace(0.0, 2.0 * np.pi, CIRCLE_POINTS, endpoint=False)
    radius = best.tolerance * _SHRINK
    ring = np.column_stack([best.R1 + radius * np.cos(angles), best.r1 + radius * np.sin(angles)])
    centres = np.array([[p.R1, p.r1] for p in parts])
    verdicts = check_designs(problem, centres)
    parts = tuple(replace(p, verdict=v) for p, v in zip(parts, verdicts, strict=True))
    # The ring's yes/no and margin as arrays (check_table: the verdicts' own numbers);
    # full verdicts only for the points that fail, for their reasons.
    # (Motions that turn have their own certified check, which check_table lacks.)
    if problem.turns:
        on_ring = check_designs(problem, ring)
        valid = np.array([v.valid for v in on_ring], bool)
        margins = np.array([v.margin for v in on_ring], float)
    else:
        table = check_table(problem, ring)
        valid, margins = table.valid, table.margin
    failing = check_designs(problem, ring[~valid]) if not valid.all() else []
    circle = CircleCheck(
        points=CIRCLE_POINTS,
        valid=bool(valid.all()),
        margin=float(margins.min()),
        reasons=tuple(
            f"R1 = {v.R1:.9g}, r1 = {v.r1:.9g}: {line}" for v in failing for line in v.reasons()
        ),
    )
    built_verdict = None
    if any(choice.turned) and choice.built is not None:
        sx, sy = choice.signs
        built_verdict = check_designs(choice.built, [(sx * best.R1, sy * best.r1)])[0]
    return replace(choice, parts=parts, circle=circle, built_verdict=built_verdict)


def _measure(
    choice: DesignChoice, free: shapely.Geometry | None, *, lean: bool = False
) -> DesignChoice:
    """The chosen design's conditioning, singularity margin, binding constraint and warnings.

    ``lean``: the fast path's choice, whose tolerance disc is certified free (the
    margin is then at least the tolerance, the lower bound given) and whose
    binding is not named (only a window's edge within reach is noted).
    """
    from hexdesign.design.indices import criterion_values, neutral_length

    best = choice.parts[0]
    req, problem, window = choice.requirements, choice.problem, choice.regions.window
    point = shapely.Point(best.R1, best.r1)
    condition = length = margin = math.nan
    if len(problem.legs) == 6:
        length = (
            req.length if req.length is not None else float(neutral_length([point.coords[0]])[0])
        )
        condition = float(
            criterion_values(problem, [point.coords[0]], "dexterity", characteristic_length=length)[
                0
            ]
        )
    if free is not None:
        outside = shapely.difference(shapely.box(*window.bounds), free)
        margin = math.inf if outside.is_empty else float(shapely.distance(point, outside))
    if lean:
        if req.singularity_free and len(problem.legs) == 6:
            margin = best.tolerance
        binding = _window_edge(choice)
    else:
        binding = _binding(choice, point, free, margin)
    units = f" {problem.units}" if problem.units else ""
    floor = choice.floor or FLOOR_FRACTION * window.size
    kmax = req.max_condition or MAX_CONDITION
    notes = []
    if best.tolerance < floor:
        notes.append(
            f"the tolerance {best.tolerance:.3g}{units} is under {floor:.3g}{units}: "
            "the design must be built to that precision"
        )
    if condition > kmax or (margin == margin and margin < floor):
        notes.append(
            f"near-singular: worst condition number {condition:.3g}, singularity margin "
            f"{margin:.3g}{units}"
        )
    if binding.startswith("the window's edge"):
        notes.append(f"on {binding}: the allowable region may go on beyond the window")
    return replace(
        choice,
        condition=condition,
        length=length,
        singularity_margin=margin,
        binding=binding,
        notes=tuple(notes),
        lean=lean,
    )


def _window_edge(choice: DesignChoice) -> str:
    """``"the window's edge (R1 = ...)"`` when the tolerance circle reaches one (else ``""``)."""
    best = choice.parts[0]
    x0, y0, x1, y1 = choice.regions.window.bounds
    reach = best.tolerance + best.accuracy
    edges = [
        (abs(best.R1 - x0), f"R1 = {x0:.4g}", x0),
        (abs(best.R1 - x1), f"R1 = {x1:.4g}", x1),
        (abs(best.r1 - y0), f"r1 = {y0:.4g}", y0),
        (abs(best.r1 - y1), f"r1 = {y1:.4g}", y1),
    ]
    near = [(d, name) for d, name, value in edges if d <= reach and value != 0.0]
    return f"the window's edge ({min(near)[1]})" if near else ""


def _binding(
    choice: DesignChoice, point: shapely.Point, free: shapely.Geometry | None, margin: float
) -> str:
    """What the best part's tolerance circle touches first."""
    best = choice.parts[0]
    regions, window = choice.regions, choice.regions.window
    common = regions.common
    found: list[tuple[float, str]] = []
    x0, y0, x1, y1 = window.bounds
    edges = {
        f"R1 = {x0:.4g}": abs(best.R1 - x0),
        f"R1 = {x1:.4g}": abs(best.R1 - x1),
        f"r1 = {y0:.4g}": abs(best.r1 - y0),
        f"r1 = {y1:.4g}": abs(best.r1 - y1),
    }
    for name, dist in edges.items():
        value = float(name.split("= ")[1])
        kind = "positive radii" if value == 0.0 else "the window's edge"
        found.append((dist, f"{kind} ({name})"))
    # Where the tolerance circle touches the allowable boundary, the check names the
    # constraint (the deepest point's circle often touches two or three at once).
    dist = float(shapely.distance(common.boundary, point))
    angles = np.linspace(0.0, 2.0 * np.pi, 4 * CIRCLE_POINTS, endpoint=False)
    ring = shapely.points(best.R1 + dist * np.cos(angles), best.r1 + dist * np.sin(angles))
    gaps = shapely.distance(ring, common.boundary)
    touching = [ring[k] for k in np.argsort(gaps)[:8] if gaps[k] <= 0.02 * dist + best.accuracy]
    near = [shapely.ops.nearest_points(common.boundary, q)[0] for q in touching]
    named: list[str] = []
    for verdict in check_designs(choice.problem, [(q.x, q.y) for q in near]) if near else []:
        worst = verdict.worst
        if worst is not None and _describe_item(worst) not in named:
            named.append(_describe_item(worst))
    if named:
        found.append((dist, "; ".join(named)))
    if choice.requirements.positive:
        found.append((abs(best.r1), "positive radii (r1 = 0)"))
        found.append((abs(best.R1), "positive radii (R1 = 0)"))
    if choice.requirements.singularity_free and margin == margin:
        found.append((margin, "the singularity-free region"))
    if choice.requirements.max_condition is not None:
        others = min(d for d, _ in found)
        if best.tolerance < others * (1 - 1e-6):
            found.append(
                (best.tolerance, f"worst condition number <= {choice.requirements.max_condition:g}")
            )
    found.sort(key=lambda f: f[0])
    return found[0][1]


def _describe_item(item: Any) -> str:
    """A check item as ``"rho_max of leg 3 on trajectory 'sweep' (segment 1)"``, 1-based."""
    legs = " and ".join(str(leg) for leg in item.legs)
    which = "leg" if len(item.legs) == 1 else "legs"
    if getattr(item, "motion", ""):
        return f"{item.kind} {item.constraint} of {which} {legs} over {item.motion}"
    name = repr(item.trajectory_name) if item.trajectory_name else str(item.trajectory + 1)
    return f"{item.kind} {item.constraint} of {which} {legs} on trajectory {name} (segment {item.segment + 1})"


def _json_float(x: float) -> float | None:
    return x if math.isfinite(x) else None
