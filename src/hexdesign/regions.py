"""Allowable regions: every constraint kind combined, per leg and for the whole robot.

>>> import hexdesign
>>> regions = hexdesign.allowable_region(hexdesign.example_problem("merlet-trajectory0"))
>>> bool(regions), all(not leg.is_empty for leg in regions.legs)
(False, True)
>>> "leg" in regions.empty_reason
True
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import shapely

from hexdesign.constraints import KINDS, Context, KindRegion, kind_module
from hexdesign.geometry import StackedGeometry, stacked_geometry
from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.model.problem import Problem, Window
from hexdesign.sets import overlay
from hexdesign.sets.planar import Bound

__all__ = ["DEFAULT_TOLERANCE", "MAX_SETS", "Regions", "allowable_region", "default_window"]

#: Default boundary error, relative to the window's larger side.
DEFAULT_TOLERANCE = 1e-5

#: Default limit on legs x (path points + segments): the sets built at once.
#: About 2 million sets need of the order of 1 GB; larger problems are refused
#: before any work, rather than running out of memory.
MAX_SETS = 2_000_000


@dataclass(frozen=True)
class Regions:
    """The allowable designs of a problem.

    Attributes
    ----------
    common
        Designs (R1, r1) for which the whole robot, all legs on two circles,
        meets every requirement: a shapely (Multi)Polygon, possibly empty.
    legs
        For each leg, the designs for which that leg meets every requirement
        (the paper's section 2.2: each leg with its own radii).
    kinds
        The region of each constraint kind alone, by name (``"length"``, ...).
    window
        The part of the plane computed in; everything is clipped to it.
    error_bound
        Absolute, in (R1, r1) units: a design whose classification by these
        polygons differs from the exact answer lies within this distance of
        the boundary of one of the constraint sets. It is ``eps = tolerance *
        window.size`` plus what snap rounding may cost where GEOS's floating
        overlay fails (:mod:`hexdesign.overlay`): ``s * snap_error(scale)``, with
        ``s`` the longest chain of snapped overlays (``snap_depth`` of the kinds
        plus that of the legs), about 7e-12 of the window each; plus, when the
        interference kind applies, its own snap rounding
        (:func:`hexdesign.constraints.interference.snap_displacement`: about 418
        cells of its grid, some 4e-6 ``eps`` at the default tolerance, ~6e-12 of
        the window below tolerances of about 1e-6).
    bound
        ``"plain"`` (polygon vertices on the exact boundary), ``"inner"``
        (every point is a valid design) or ``"outer"`` (holds every valid design);
        the guaranteed bounds hold up to rounding, the snap rounding included.
    empty_reason
        Why ``common`` is empty, naming the leg and the trajectory ('' if not empty).
    gap
        For problems with motions that turn (workspaces, reorienting paths): the
        width of the band between the robot's inner and outer regions (the widest
        circle in ``outer - inner`` of ``common``, doubled), included in
        ``error_bound``; 0 otherwise. The plain region is then the outer one
        (exact at the sample poses). The refinement serves the robot's region
        first, so a leg's band may be wider away from it: see ``leg_gaps``. See
        ``docs/method.md``, "Motions that turn".
    interference_margin
        For problems with motions that turn and link interference: the margin ``mu``
        (length unit) by which the inner region's links keep clear at the sample
        poses beyond the link diameter, at the largest ``|r1|`` of the window
        (:mod:`hexdesign.motions.interference`): the inner region holds every design
        whose least clearance over the motions exceeds the diameter by ``mu`` plus the
        thick-link tolerance (``2 mu`` on reorienting segments). 0 otherwise.
    leg_gaps
        For problems with motions that turn: each leg's band, as ``gap`` is the
        robot's; ``()`` otherwise (see :attr:`leg_error_bounds`).
    """

    problem: Problem
    window: Window
    tolerance: float
    error_bound: float
    bound: Bound
    kinds: dict[str, KindRegion]
    legs: tuple[shapely.Geometry, ...]
    common: shapely.Geometry
    empty_reason: str = ""
    leg_reasons: tuple[str, ...] = field(default=())
    gap: float = 0.0
    interference_margin: float = 0.0
    leg_gaps: tuple[float, ...] = ()

    @property
    def leg_error_bounds(self) -> tuple[float, ...]:
        """Each leg's error bound (length unit): ``error_bound`` with that leg's band in
        place of the robot's (``leg_gaps``); ``error_bound`` for every leg otherwise."""
        if not self.leg_gaps:
            return (self.error_bound,) * len(self.legs)
        return tuple(self.error_bound - self.gap + g for g in self.leg_gaps)

    @property
    def is_empty(self) -> bool:
        """True when no design satisfies the whole robot."""
        return bool(self.common.is_empty)

    def __bool__(self) -> bool:
        return not self.is_empty

    def __repr__(self) -> str:
        name = self.problem.name or self.problem.source
        if self.is_empty:
            return f"Regions({name!r}, {self.bound}: empty: {self.empty_reason})"
        return (
            f"Regions({name!r}, {self.bound}: area {self.area:.6g}, "
            f"{len(shapely.get_parts(self.common))} part(s), error <= {self.error_bound:.2g})"
        )

    def _repr_svg_(self) -> str:
        """The common region (filled) and each leg's outline, for notebooks."""
        x0, y0, x1, y1 = self.window.bounds
        size = max(x1 - x0, y1 - y0) or 1.0
        stroke = size / 300
        paths = []
        for geom in self.legs:
            if not geom.is_empty:
                paths.append(
                    geom.svg(scale_factor=stroke, fill_color="none", opacity=0.8).replace(
                        'fill="#66cc99"', 'fill="none"'
                    )
                )
        if not self.common.is_empty:
            paths.append(self.common.svg(scale_factor=stroke, fill_color="#555555", opacity=0.7))
        body = "".join(paths)
        # SVG's y axis points down: flip it, so that r1 grows upwards.
        return (
            f'<svg xmlns="http://www.w3.org/2000/svg" width="320" height="320" '
            f'viewBox="{x0} {-y1} {x1 - x0} {y1 - y0}">'
            f'<g transform="scale(1,-1)">{body}</g></svg>'
        )

    @property
    def area(self) -> float:
        """Area of the common region, in squared length units."""
        return float(self.common.area)

    @property
    def bounds(self) -> tuple[float, float, float, float] | None:
        """``(R1_min, r1_min, R1_max, r1_max)`` of the common region, None when empty."""
        if self.is_empty:
            return None
        return tuple(float(v) for v in self.common.bounds)  # type: ignore[return-value]

    def summary(self) -> dict[str, Any]:
        """The numbers a person or a script wants first, JSON-ready."""
        return {
            "problem": self.problem.name or self.problem.source,
            "empty": self.is_empty,
            "area": self.area,
            "bounds": self.bounds,
            "empty_reason": self.empty_reason,
            "window": {"R1": list(self.window.R1), "r1": list(self.window.r1)},
            "error_bound": self.error_bound,
            "bound": self.bound,
            "gap": self.gap,
            "interference_margin": self.interference_margin,
            "legs": [
                {
                    "leg": i + 1,
                    "empty": bool(g.is_empty),
                    "area": float(g.area),
                    "bounds": None if g.is_empty else [float(v) for v in g.bounds],
                    "empty_reason": self.leg_reasons[i] if self.leg_reasons else "",
                    "error_bound": self.leg_error_bounds[i],
                }
                for i, g in enumerate(self.legs)
            ],
            "kinds": {
                name: {"empty": bool(k.common.is_empty), "area": float(k.common.area)}
                for name, k in self.kinds.items()
            },
        }


def default_window(problem: Problem, geometry: StackedGeometry | None = None) -> Window:
    """The window used when the problem gives none.

    Per leg, the box of the intersection of its maximal ellipses' boxes (every
    design allowed for that leg lies in it); the union of these over the legs;
    clipped to ``R1 >= 0, r1 >= 0``.  When no leg gives a bounded box (strips
    only), or every box is empty, the square ``[0, 2 F]^2`` with ``F`` the
    largest ``rho_max`` plus the largest distance of a path point from the origin.
    """
    from hexdesign.constraints.lengths import max_ellipse_boxes

    geo = geometry if geometry is not None else stacked_geometry(problem)
    boxes = max_ellipse_boxes(problem, geo)
    boxes[:, 0:2] = np.maximum(boxes[:, 0:2], 0.0)
    ok = np.all(np.isfinite(boxes), axis=1) & np.all(boxes[:, 2:] > boxes[:, :2], axis=1)
    reach = max(leg.rho_max for leg in problem.legs) + float(
        np.max(np.linalg.norm(geo.points, axis=1))
    )
    if ok.any():
        lo = boxes[ok, :2].min(axis=0)
        hi = boxes[ok, 2:].max(axis=0)
    else:
        lo = np.zeros(2)
        hi = np.full(2, 2 * reach)
    # A margin of 1% keeps regions off the window's edges, where they would look clipped.
    pad = 0.01 * max(float(np.max(hi - lo)), 1e-9 * max(reach, 1.0))
    lo = np.maximum(lo - pad, 0.0)
    hi = hi + pad
    return Window(R1=(float(lo[0]), float(hi[0])), r1=(float(lo[1]), float(hi[1])))


def allowable_region(
    problem: Problem,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    bound: Bound = "plain",
    window: Window | None = None,
    max_sets: int | None = None,
) -> Regions:
    """Compute the allowable regions of ``problem``.

    Parameters
    ----------
    problem
        A validated problem (:func:`hexdesign.load_problem`).
    tolerance
        Boundary error bound relative to the window's larger side: polygons lie
        within ``tolerance * window.size`` of the exact sets (plus the negligible
        snap-rounding term of :attr:`Regions.error_bound`).
    bound
        ``"plain"``, ``"inner"`` or ``"outer"`` (see :class:`Regions`).
    window
        Overrides the problem's window (and the default one).
    max_sets
        Refuse (:class:`~hexdesign.model.errors.ProblemTooLargeError`) problems with more
        than this many legs x (path points + segments); None: :data:`MAX_SETS`, read
        at each call (so that setting ``hexdesign.regions.MAX_SETS`` takes effect).

    Returns
    -------
    Regions
        Always a :class:`Regions`; an empty one is falsy and says why.
    """
    if not (0.0 < tolerance < 0.1):
        raise ValueError(f"tolerance: expected a number in (0, 0.1), got {tolerance!r}")
    if bound not in ("plain", "inner", "outer"):
        raise ValueError(f"bound: expected 'plain', 'inner' or 'outer', got {bound!r}")
    if max_sets is None:
        max_sets = MAX_SETS
    n_pieces = len(problem.legs) * sum(2 * len(t.path) - 1 for t in problem.trajectories)
    if n_pieces > max_sets:
        raise ProblemTooLargeError(
            f"{problem.source}: {len(problem.legs)} legs x "
            f"{n_pieces // len(problem.legs)} path points and segments = {n_pieces} sets "
            f"exceeds the limit of {max_sets} (split the trajectories into several problems, "
            "or raise max_sets)"
        )
    if problem.turns:
        return _turning_region(problem, tolerance, bound, window)
    geo = stacked_geometry(problem)
    win = window or problem.window or default_window(problem, geo)
    eps = tolerance * win.size
    ctx = Context(problem, geo, win.bounds, eps, bound)
    kinds = _kinds(ctx)
    return _combine(ctx, kinds, tolerance, win)


def _kinds(ctx: Context) -> dict[str, KindRegion]:
    kinds: dict[str, KindRegion] = {}
    for name in KINDS:
        module = kind_module(name)
        if module.applies(ctx.problem):
            kinds[name] = module.compute(ctx)
    return kinds


def _combine(
    ctx: Context, kinds: dict[str, KindRegion], tolerance: float, win: Window, gap: float = 0.0
) -> Regions:
    problem, eps, bound = ctx.problem, ctx.eps, ctx.bound
    n_legs = len(problem.legs)
    scale = overlay.scale_of(win.bounds)
    # Robust overlays (hexdesign.overlay): floating, snap-rounded when GEOS fails.
    legs = tuple(
        overlay.intersection_all([k.legs[i] for k in kinds.values()], scale=scale)
        for i in range(n_legs)
    )
    common = overlay.intersection_all(legs, scale=scale)
    leg_reasons = tuple(_leg_reason(i, legs[i], kinds) for i in range(n_legs))
    reason = _common_reason(legs, leg_reasons, scale) if common.is_empty else ""
    # A snapped retry moves boundaries by at most snap_error(scale) per overlay in its
    # chain: the kinds of a leg, then the legs (a kind's common region is no longer).
    chain = overlay.snap_depth(len(kinds)) + overlay.snap_depth(n_legs)
    error_bound = eps + gap + chain * overlay.snap_error(scale) + _own_displacement(ctx, kinds)
    return Regions(
        problem, win, tolerance, error_bound, bound, kinds, legs, common, reason, leg_reasons, gap
    )


def _merge(a: KindRegion | None, b: KindRegion | None, scale: float) -> KindRegion:
    """The kind's region over both sets of motions (legs intersected)."""
    if a is None or b is None:
        out = a if b is None else b
        assert out is not None
        return out
    legs = tuple(
        overlay.intersection(x, y, scale=scale) for x, y in zip(a.legs, b.legs, strict=True)
    )
    why = tuple(x or y for x, y in zip(a.why_empty, b.why_empty, strict=True))
    return replace(a, legs=legs, why_empty=why)


def _leg_sets(kinds: dict[str, KindRegion], n_legs: int, scale: float) -> list[shapely.Geometry]:
    return [
        overlay.intersection_all([k.legs[i] for k in kinds.values()], scale=scale)
        for i in range(n_legs)
    ]


def _turning_window(problem: Problem) -> Window:
    """The default window of a problem with turning motions: that of coarse sample poses.

    Fewer poses allow more designs, so the window still holds every allowed one.
    """
    from hexdesign.motions import constant_part, sample_geometry

    windows = [default_window(problem, sample_geometry(problem))]
    constant = constant_part(problem)
    if constant is not None:
        windows.append(default_window(constant, stacked_geometry(constant)))
    lo = np.min([[w.R1[0], w.r1[0]] for w in windows], axis=0)
    hi = np.max([[w.R1[1], w.r1[1]] for w in windows], axis=0)
    return Window(R1=(float(lo[0]), float(hi[0])), r1=(float(lo[1]), float(hi[1])))


@functools.lru_cache(maxsize=4)
def _cached_turning(
    problem: Problem, window: tuple[float, float, float, float], eps: float
) -> tuple[Any, dict[Bound, dict[str, KindRegion]], float, tuple[float, ...]]:
    """The inner and outer kinds of a problem with turning motions and their gap, kept
    for the last few calls: the plain, inner and outer regions of one problem (a
    report asks for all three) share them.

    Returns ``(turning, by_bound, gap, leg_gaps)``: :func:`hexdesign.motions.turning_kinds`,
    each bound's kinds (the constant-orientation motions' merged in), and the band's
    width for the whole robot and for each leg.
    """
    from hexdesign.motions import band_width, constant_part, turning_kinds
    from hexdesign.sets.threads import thread_map

    scale = overlay.scale_of(window)
    turning = turning_kinds(problem, window, eps)
    constant = constant_part(problem)
    by_bound: dict[Bound, dict[str, KindRegion]] = {}
    for b in ("outer", "inner"):
        own: dict[str, KindRegion] = {}
        if constant is not None:
            own = _kinds(Context(constant, stacked_geometry(constant), window, eps, b))
        extra = turning.inner if b == "inner" else turning.outer
        by_bound[b] = {
            name: _merge(own.get(name), extra.get(name), scale)
            for name in KINDS
            if name in own or name in extra
        }
    legs_in = _leg_sets(by_bound["inner"], len(problem.legs), scale)
    legs_out = _leg_sets(by_bound["outer"], len(problem.legs), scale)
    legs_in.append(overlay.intersection_all(legs_in, scale=scale))
    legs_out.append(overlay.intersection_all(legs_out, scale=scale))
    pairs = list(zip(legs_out, legs_in, strict=True))
    gaps = thread_map(lambda ab: band_width(ab[0], ab[1], scale=scale), pairs)
    return turning, by_bound, gaps[-1], tuple(gaps[:-1])


def _turning_region(
    problem: Problem, tolerance: float, bound: Bound, window: Window | None
) -> Regions:
    """:func:`allowable_region` of a problem with workspaces or reorienting paths.

    The constant-orientation motions as today; the turning ones by
    :func:`hexdesign.motions.turning_kinds` (inner and outer, both, for the gap);
    the plain region is the outer one.
    """
    from hexdesign.motions import sample_geometry

    win = window or problem.window or _turning_window(problem)
    eps = tolerance * win.size
    turning, by_bound, gap, leg_gaps = _cached_turning(problem, win.bounds, eps)
    chosen: Bound = "inner" if bound == "inner" else "outer"
    ctx = Context(problem, sample_geometry(problem), win.bounds, eps, chosen)
    regions = _combine(ctx, by_bound[chosen], tolerance, win, gap)
    margin = turning.interference.margin if turning.interference is not None else 0.0
    return replace(regions, bound=bound, interference_margin=margin, leg_gaps=leg_gaps)


def _own_displacement(ctx: Context, kinds: dict[str, KindRegion]) -> float:
    """The largest displacement of a kind's boundaries by its own safeguards against GEOS
    (the snap rounding of the interference kind: ``interference.snap_displacement``)."""
    out = 0.0
    for name in kinds:
        displacement = getattr(kind_module(name), "snap_displacement", None)
        if displacement is not None:
            out = max(out, float(displacement(ctx)))
    return out


def _leg_reason(i: int, geom: shapely.Geometry, kinds: dict[str, KindRegion]) -> str:
    if not geom.is_empty:
        return ""
    for k in kinds.values():
        if k.why_empty[i]:
            return k.why_empty[i]
    names = " and ".join(kinds)
    return f"leg {i + 1}: its {names} regions have no design in common"


def _common_reason(
    legs: tuple[shapely.Geometry, ...], leg_reasons: tuple[str, ...], scale: float
) -> str:
    empty = [r for r in leg_reasons if r]
    if empty:
        return "; ".join(empty)
    acc = legs[0]
    for k in range(1, len(legs)):
        acc = overlay.intersection(acc, legs[k], scale=scale)
        if acc.is_empty or acc.area == 0.0:
            return (
                f"every leg has designs, but legs 1 to {k + 1} have none in common "
                f"(leg {k + 1} is the first that empties the intersection)"
            )
    return "no design in common"  # pragma: no cover - unreachable when common is empty
