"""The kinds' regions over every turning motion of a problem, inner and outer, and their gap."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints import KindRegion
from hexdesign.geometry import StackedGeometry
from hexdesign.model.problem import Problem
from hexdesign.motions.interference import InterferenceBounds, interference_bounds
from hexdesign.motions.minimal import TightMemo, rotation_free_sets, tight_grid
from hexdesign.motions.poses import (
    DEPTH,
    Cells,
    Grid,
    Motion,
    grid,
    refined_grid,
    turning_motions,
)
from hexdesign.motions.refine import binding_cells, boundary_vertices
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
    problem: Problem,
    grids: dict[str, list[Grid]],
    window: Window,
    eps: float,
    bound: Bound,
    exempt: list[shapely.Geometry] | None = None,
    cache: dict[Any, Any] | None = None,
) -> dict[str, KindRegion]:
    out = {
        "length": length_region(
            problem, grids["length"], window, eps, bound, exempt=exempt, cache=cache
        )
    }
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
    motions = turning_motions(problem)
    cells = [Cells.uniform(m, start) for m in motions]
    # Designs that keep the minimal length whatever the rotation: no margin there.
    free = rotation_free_sets(problem, motions, window, eps)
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
    coarse = _clipped(_kinds(problem, grids, window, eps, "inner", free), boxes, scale)
    # The refined sets are computed within the legs' boxes alone (less to cut); while
    # the robot's region is refined (first), within its box alone, where every design
    # of the robot lies (the legs' outer sets of the first cells intersected), with the
    # margins of that box: smaller still.
    near = _hull(leg_box, window)
    robot_box = _design_boxes(
        [overlay.intersection_all(_leg_sets(outer, n_legs, scale), scale=scale)]
    )
    robot = not np.isnan(robot_box[0, 0])  # the robot's region first, then each leg's
    zone = np.repeat(robot_box, n_legs, axis=0) if robot else leg_box
    inner = coarse
    shaping = [_NearNodes(g, None) for g in grids["length"]]
    drawn: dict[Any, Any] = {}  # the chunks' inner length sets, kept between rounds
    memo = TightMemo(problem)  # the tight poses found, kept between rounds
    last = resolution is not None
    if robot and not last:
        grids = _grids(problem, cells, zone)
    while not last:
        legs = _leg_sets(inner, n_legs, scale)
        at = _robot_vertices(motions, legs, free, target, scale, memo) if robot else legs
        close = [np.ones(len(g.rotations), bool) for g in grids["length"]]
        marks = [
            binding_cells(problem, g, h, at, target, exempt=free, memo=memo, near=c)
            if at is not None
            else np.zeros(len(g.leaves.level))
            for g, h, c in zip(grids["length"], grids["joints"], close, strict=True)
        ]
        shaping = [_NearNodes(g, c) for g, c in zip(grids["length"], close, strict=True)]
        wanted = sum(int(np.count_nonzero(m > target)) for m in marks)
        budget = (MAX_NODES if max_nodes is None else max_nodes) * len(cells)
        room = budget - sum(len(g.rotations) for g in grids["length"])
        kept = _within(cells, [g.lattice for g in grids["length"]], marks, target, room)
        n_kept = sum(int(m.sum()) for m in kept)
        if not n_kept:
            if robot and room > 0:  # the robot's region is done: each leg's now
                robot, zone = False, leg_box
                grids = _grids(problem, cells, zone)
                continue
            break
        # The budget cut the marks: this split is the last one.
        last = n_kept < wanted
        cells = [c.split(m) for c, m in zip(cells, kept, strict=True)]
        grids = _grids(problem, cells, zone)
        fine = _clipped(
            _kinds(
                problem, grids, _hull(zone, window) if robot else near, eps, "inner", free, drawn
            ),
            dict.fromkeys(boxes, zone),
            scale,
        )
        inner = _united(coarse, fine, scale) if robot else _united(inner, fine, scale)
    # The outer sets also at the tight poses of the inner vertices on a leg's
    # rotation-free boundary (the worst poses there).
    final = _leg_sets(inner, n_legs, scale)
    on_free = [
        _on_boundary(boundary_vertices(a), b, target) for a, b in zip(final, free, strict=True)
    ]
    # The outer sets at the nodes that may shape a boundary near the inner one (the
    # last test's, and every node added since; all of them without a test).
    shaped = [n.of(g) for n, g in zip(shaping, grids["length"], strict=True)]
    seen = {
        "length": [
            *shaped,
            *(tight_grid(problem, g, on_free, memo=memo) for g in grids["length"]),
        ],
        "joints": shaped,
    }
    if robot:  # refined for the robot alone
        fine_out = _outer_kinds(problem, seen, dict.fromkeys(boxes, zone), window, eps, free)
        outer = _within_box(outer, fine_out, zone[0], window, scale)
    else:
        outer = _outer_kinds(problem, seen, boxes, window, eps, free)
    links = None
    if problem.interference is not None:  # its own node poses and margin
        links = interference_bounds(problem, window, eps)
        inner["interference"], outer["interference"] = links.inner, links.outer
    return TurningKinds(inner, outer, tuple(grids["length"]), links)


@dataclass(frozen=True)
class _NearNodes:
    """The nodes of a grid a binding test found near a boundary (None: untested)."""

    grid: Grid
    near: NDArray[np.bool_] | None

    def of(self, g: Grid) -> Grid:
        """``g``'s nodes that were near, or are new since the test (``g`` if untested)."""
        if self.near is None or g.lattice is None or self.grid.lattice is None:
            return g
        old = self.grid.lattice
        both = np.concatenate([old, g.lattice])
        _, label = np.unique(both, axis=0, return_inverse=True)
        label = label.reshape(-1)
        was = np.zeros(label.max() + 1, np.int8)  # 0: new, 1: far, 2: near
        was[label[: len(old)]] = np.where(self.near, 2, 1)
        keep = was[label[len(old) :]] != 1
        return g.subset(np.flatnonzero(keep))


def _within_box(
    first: dict[str, KindRegion],
    fine: dict[str, KindRegion],
    box: FloatArray,
    window: Window,
    scale: float,
) -> dict[str, KindRegion]:
    """Per kind and leg, the ``fine`` outer sets within ``box`` and the ``first`` ones
    everywhere (each an outer set where it is used): ``first & (fine | window - box)``."""
    rest = overlay.difference(shapely.box(*window), shapely.box(*box), scale=scale)
    return {
        name: replace(
            kind,
            legs=tuple(
                overlay.intersection(a, overlay.union_all([b, rest], scale=scale), scale=scale)
                for a, b in zip(kind.legs, fine[name].legs, strict=True)
            ),
        )
        for name, kind in first.items()
    }


def _grids(problem: Problem, cells: list[Cells], zone: FloatArray) -> dict[str, list[Grid]]:
    """The grids of ``cells`` with the margins of the designs of ``zone`` (per leg)."""
    same = [refined_grid(problem, c, _dmax(zone)) for c in cells]
    return {"length": same, "joints": same}


def _robot_vertices(
    motions: list[Motion],
    legs: list[shapely.Geometry],
    free: list[shapely.Geometry],
    target: float,
    scale: float,
    memo: TightMemo,
) -> list[shapely.Geometry] | None:
    """Per leg, the vertices of the robot's inner region (the legs' intersection) that
    some cell may hold back, as points: all but those on a leg's rotation-free boundary
    where that bound is reached (the exact boundary passes there, so no margin holds
    it back); None when none is left. An empty region gives empty sets (then every
    leaf counts, see ``binding_cells``)."""
    common = overlay.intersection_all(legs, scale=scale)
    X = boundary_vertices(common)
    if not len(X):
        return [EMPTY] * len(legs)
    exact = np.zeros(len(X), bool)
    for i, geom in enumerate(free):
        on = np.flatnonzero(~exact & _near(X, geom, target))
        for motion in motions:
            if len(on):
                hit = memo(motion, i, X[on])[0]
                exact[on[hit]] = True
                on = on[~hit]
    if exact.all():
        return None
    return [shapely.multipoints(X[~exact])] * len(legs)


def _near(X: FloatArray, free: shapely.Geometry, target: float) -> NDArray[np.bool_]:
    """Which designs of ``X`` lie on the boundary of a rotation-free set (within rounding)."""
    if free.is_empty or not len(X):
        return np.zeros(len(X), bool)
    return np.asarray(shapely.dwithin(free.boundary, shapely.points(X), 1e-3 * target))


def _on_boundary(X: FloatArray, free: shapely.Geometry, target: float) -> FloatArray:
    return X[_near(X, free, target)]


def _outer_kinds(
    problem: Problem,
    grids: dict[str, list[Grid]],
    boxes: dict[str, FloatArray],
    window: Window,
    eps: float,
    free: list[shapely.Geometry],
) -> dict[str, KindRegion]:
    """The kinds' outer sets at the final sample poses, each drawn within its legs' boxes.

    Every design that meets a kind at every pose lies in that kind's outer sets of the
    first cells (a subset of the poses), so within ``boxes[kind]``: nothing it may hold
    lies outside their hull, and the sets there are smaller (less to cut).
    """
    out = {}
    if "length" in boxes:  # the minimal length holds on the rotation-free sets: less to draw
        kind = length_region(
            problem, grids["length"], _hull(boxes["length"], window), eps, "outer", exempt=free
        )
        out["length"] = replace(kind, window=window)
    if "joints" in boxes:
        kind = joint_region(problem, grids["joints"], _hull(boxes["joints"], window), eps, "outer")
        out["joints"] = replace(kind, window=window)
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
    cells: list[Cells],
    nodes: list[NDArray[np.int64] | None],
    held: list[FloatArray],
    target: float,
    room: int,
) -> list[NDArray[np.bool_]]:
    """The leaves held back by more than ``target``, the most first, adding at most
    ``room`` new corners to ``nodes`` (each grid's lattice points, the distinct corners
    of its cells: counted exactly, neighbours share the corners they add)."""
    rows = [
        (-float(h[j]), k, int(j)) for k, h in enumerate(held) for j in np.flatnonzero(h > target)
    ]
    rows.sort()

    def marks(n: int) -> list[NDArray[np.bool_]]:
        chosen = [np.zeros(len(h), bool) for h in held]
        for _, k, j in rows[:n]:
            chosen[k][j] = True
        return chosen

    def cost(n: int) -> int:
        return sum(_new_corners(c, m, p) for c, m, p in zip(cells, marks(n), nodes, strict=True))

    if room <= 0 or not rows:
        return marks(0)
    if cost(len(rows)) <= room:
        return marks(len(rows))
    lo, hi = 0, len(rows)  # the most leaves that fit: cost(lo) <= room < cost(hi)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if cost(mid) <= room:
            lo = mid
        else:
            hi = mid
    return marks(lo)


def _new_corners(cells: Cells, mask: NDArray[np.bool_], now: NDArray[np.int64] | None) -> int:
    """How many corners splitting the leaves of ``mask`` adds to ``now``, the distinct
    corners of ``cells`` (lattice points, (n, n_params); None: computed here)."""
    if now is None:
        now = np.unique(cells.corners().reshape(-1, cells.lo.shape[1]), axis=0)
    mask = mask & (cells.level < DEPTH)
    if not mask.any():
        return 0
    half = cells.size()[mask] // 2
    axes = [np.arange(3) if a else np.array([0]) for a in cells.active]
    steps = np.stack([m.reshape(-1) for m in np.meshgrid(*axes, indexing="ij")], axis=-1)
    kids = cells.lo[mask][:, None, :] + half[:, None, None] * steps[None]
    kids = kids.reshape(-1, now.shape[1])
    return len(np.unique(np.concatenate([now, kids]), axis=0)) - len(now)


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
