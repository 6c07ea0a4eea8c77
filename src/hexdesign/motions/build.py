"""The kinds' regions over every turning motion of a problem, inner and outer, and their gap."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints import KindRegion
from hexdesign.geometry import StackedGeometry
from hexdesign.model.problem import Problem
from hexdesign.motions.interference import InterferenceBounds, interference_bounds
from hexdesign.motions.poses import Cells, Grid, grid, refined_grid, turning_motions
from hexdesign.motions.refine import binding_cells
from hexdesign.motions.sets import joint_region, length_region, pose_geometry
from hexdesign.sets import overlay
from hexdesign.sets.planar import EMPTY, Bound

__all__ = ["MAX_NODES", "START", "TurningKinds", "band_width", "sample_geometry", "turning_kinds"]

#: Sample rotations per turning motion (on average over the motions) refinement may reach.
MAX_NODES = 3000

#: Level-0 cells along each motion's widest parameter.
START = 2

Window = tuple[float, float, float, float]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TurningKinds:
    """The kinds' regions of the turning motions alone.

    Attributes
    ----------
    inner, outer
        By kind name: inner (every design works at every pose) and outer (exact at
        the sample poses, so it holds every design that works at every pose).
    grids
        The grids used, one per motion.
    interference
        The interference kind's bounds and their margin, when the problem asks for it.
    """

    inner: dict[str, KindRegion]
    outer: dict[str, KindRegion]
    grids: tuple[Grid, ...]
    interference: InterferenceBounds | None = None

    @property
    def nodes(self) -> int:
        """Sample rotations used, over all motions."""
        return sum(len(g.rotations) for g in self.grids)


def _joints_apply(problem: Problem) -> bool:
    return any(leg.base_joint or leg.platform_joint for leg in problem.legs)


def _kinds(
    problem: Problem, grids: dict[str, list[Grid]], window: Window, eps: float, bound: Bound
) -> dict[str, KindRegion]:
    out = {"length": length_region(problem, grids["length"], window, eps, bound)}
    if _joints_apply(problem):
        out["joints"] = joint_region(problem, grids["joints"], window, eps, bound)
    return out


def _leg_sets(kinds: dict[str, KindRegion], n_legs: int, scale: float) -> list[shapely.Geometry]:
    return [
        overlay.intersection_all([k.legs[i] for k in kinds.values()], scale=scale)
        for i in range(n_legs)
    ]


def turning_kinds(
    problem: Problem,
    window: Window,
    eps: float,
    *,
    resolution: int | None = None,
    max_nodes: int | None = None,
) -> TurningKinds:
    """Inner and outer regions of each kind over every turning motion of ``problem``.

    ``eps`` is the polygons' error bound and the refinement's target (length
    unit). The cells start at :data:`START` along each motion's widest parameter;
    the ones that bind the inner region are split, those that hold its boundary
    back the most first (:func:`~hexdesign.motions.refine.binding_cells`), until
    none holds it back by more than ``2 eps``, or the motions have ``max_nodes``
    sample rotations each on average (None: :data:`MAX_NODES`, read at each
    call). ``resolution``, if given, is a uniform grid of that many cells along
    each motion's widest parameter, not refined.

    Link interference, when asked for: :func:`hexdesign.motions.interference.interference_bounds`.
    """
    start = resolution if resolution is not None else START
    cells = [Cells.uniform(m, start) for m in turning_motions(problem)]
    n_legs = len(problem.legs)
    scale = overlay.scale_of(window)
    target = 2.0 * eps
    # Every allowed design lies in the outer sets of the first cells: the margins need
    # only hold over their boxes, and the inner sets are clipped to them. The first
    # inner sets hold over each kind's box; the refined ones over each leg's (all its
    # kinds), which is smaller and so are their margins: a kind's inner set is the
    # union of the two.
    first = [refined_grid(problem, c, np.zeros(2)) for c in cells]
    outer = _kinds(problem, {"length": first, "joints": first}, window, eps, "outer")
    boxes = {name: _design_boxes(kind.legs) for name, kind in outer.items()}
    leg_box = _design_boxes(_leg_sets(outer, n_legs, scale))
    grids = {
        name: [refined_grid(problem, c, _dmax(box)) for c in cells] for name, box in boxes.items()
    }
    grids.setdefault("joints", grids["length"])
    coarse = _clipped(_kinds(problem, grids, window, eps, "inner"), boxes, scale)
    # The refined sets are computed within the legs' boxes alone (less to cut).
    near = _hull(leg_box, window)
    inner = coarse
    last = resolution is not None
    while not last:
        legs = _leg_sets(inner, n_legs, scale)
        marks = [
            binding_cells(problem, g, h, legs, target)
            for g, h in zip(grids["length"], grids["joints"], strict=True)
        ]
        wanted = sum(int(np.count_nonzero(m > target)) for m in marks)
        budget = (MAX_NODES if max_nodes is None else max_nodes) * len(cells)
        room = budget - sum(len(g.rotations) for g in grids["length"])
        kept = _within(cells, marks, target, room)
        if not any(m.any() for m in kept):
            break
        # The budget cut the marks: this split is the last one.
        last = sum(int(m.sum()) for m in kept) < wanted
        cells = [c.split(m) for c, m in zip(cells, kept, strict=True)]
        same = [refined_grid(problem, c, _dmax(leg_box)) for c in cells]
        grids = {"length": same, "joints": same}
        fine = _clipped(
            _kinds(problem, grids, near, eps, "inner"), dict.fromkeys(boxes, leg_box), scale
        )
        inner = _united(coarse, fine, scale)
    outer = _outer_kinds(problem, grids, boxes, window, eps)
    links = None
    if problem.interference is not None:  # its own node poses and margin
        links = interference_bounds(problem, window, eps)
        inner["interference"], outer["interference"] = links.inner, links.outer
    return TurningKinds(inner, outer, tuple(grids["length"]), links)


def _outer_kinds(
    problem: Problem,
    grids: dict[str, list[Grid]],
    boxes: dict[str, FloatArray],
    window: Window,
    eps: float,
) -> dict[str, KindRegion]:
    """The kinds' outer sets at the final sample poses, each drawn within its legs' boxes.

    Every design that meets a kind at every pose lies in that kind's outer sets of the
    first cells (a subset of the poses), so within ``boxes[kind]``: nothing it may hold
    lies outside their hull, and the sets there are smaller (less to cut).
    """
    out = {}
    for name, make in (("length", length_region), ("joints", joint_region)):
        if name in boxes:
            kind = make(problem, grids[name], _hull(boxes[name], window), eps, "outer")
            out[name] = replace(kind, window=window)
    return out


def _hull(boxes: FloatArray, window: Window) -> Window:
    """The bounds of the boxes that are not empty, within ``window`` (``window`` if none)."""
    live = boxes[~np.isnan(boxes[:, 0])]
    if not len(live):
        return window
    lo = np.maximum(live[:, :2].min(axis=0), window[:2])
    hi = np.minimum(live[:, 2:].max(axis=0), window[2:])
    if np.any(hi <= lo):
        return window
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _dmax(box: FloatArray) -> FloatArray:
    """Per leg, the largest ``|R1|`` and ``|r1|`` of its box (0 when empty), (n_legs, 2)."""
    return np.nan_to_num(np.abs(box).reshape(-1, 2, 2).max(axis=1))


def _united(
    a: dict[str, KindRegion], b: dict[str, KindRegion], scale: float
) -> dict[str, KindRegion]:
    """Per kind, the union of two inner sets of each leg (both certain: so is the union)."""
    out = {}
    for name, kind in a.items():
        legs = tuple(
            overlay.union_all([x, y], scale=scale)
            for x, y in zip(kind.legs, b[name].legs, strict=True)
        )
        why = tuple("" if not g.is_empty else w for g, w in zip(legs, kind.why_empty, strict=True))
        out[name] = replace(kind, legs=legs, why_empty=why)
    return out


def _design_boxes(geoms: Sequence[shapely.Geometry]) -> FloatArray:
    """The bounds of each set, (n, 4); NaN when it is empty."""
    return np.array(
        [(np.nan,) * 4 if geom.is_empty else shapely.bounds(geom) for geom in geoms], float
    )


def _clipped(
    kinds: dict[str, KindRegion], boxes: dict[str, FloatArray], scale: float
) -> dict[str, KindRegion]:
    """The kinds' leg sets within each leg's box (empty where the box is)."""
    out = {}
    for name, kind in kinds.items():
        legs = tuple(
            EMPTY
            if np.isnan(box[0])
            else overlay.intersection(geom, shapely.box(*box), scale=scale)
            for geom, box in zip(kind.legs, boxes[name], strict=True)
        )
        out[name] = replace(kind, legs=legs)
    return out


def _within(
    cells: list[Cells], held: list[FloatArray], target: float, room: int
) -> list[NDArray[np.bool_]]:
    """The leaves held back by more than ``target``, the most first, adding at most
    ``room`` new corners (a split adds at most ``3^d - 2^d``, ``d`` parameters of
    positive width)."""
    rows = [
        (-float(h[j]), k, int(j)) for k, h in enumerate(held) for j in np.flatnonzero(h > target)
    ]
    rows.sort()
    out = [np.zeros(len(h), bool) for h in held]
    for _, k, j in rows:
        d = int(cells[k].active.sum())
        cost = 3**d - 2**d
        if cost > room:
            break
        room -= cost
        out[k][j] = True
    return out


def band_width(outer: shapely.Geometry, inner: shapely.Geometry, *, scale: float) -> float:
    """Twice the largest circle inside ``outer - inner``: the band is nowhere wider.

    Every design of ``outer`` not in ``inner`` lies within half of it of the band's
    boundary. 0 when the band is empty.
    """
    band = overlay.difference(outer, inner, scale=scale)
    if band.is_empty:
        return 0.0
    tol = 1e-6 * scale
    radius = 0.0
    for part in shapely.get_parts(band):
        if part.is_empty or part.area == 0.0:
            continue
        line = shapely.maximum_inscribed_circle(part, tol)
        radius = max(radius, float(line.length) + tol)
    return 2.0 * radius


def sample_geometry(problem: Problem, *, resolution: int = 2) -> StackedGeometry:
    """Coarse sample poses of every turning motion (``resolution`` cells per parameter)."""
    grids = [grid(problem, m, resolution, (0.0, 0.0)) for m in turning_motions(problem)]
    return pose_geometry(problem, grids)[0]
