"""The kinds' regions over every turning motion of a problem, inner and outer, and their gap."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from hexdesign.constraints import KindRegion
from hexdesign.geometry import StackedGeometry
from hexdesign.model.problem import Problem
from hexdesign.motions.interference import InterferenceBounds, interference_bounds
from hexdesign.motions.poses import Grid, Motion, cells_for, grid, turning_motions
from hexdesign.motions.sets import joint_region, length_region, pose_geometry
from hexdesign.sets import overlay

__all__ = ["MAX_NODES", "TurningKinds", "band_width", "sample_geometry", "turning_kinds"]

#: Largest number of sample rotations per motion (a workspace, a reorienting segment).
MAX_NODES = 1500

Window = tuple[float, float, float, float]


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


def _resolution(problem: Problem, motion: Motion, eps: float, dmax: tuple[float, float]) -> int:
    """Cells along the widest parameter so that every margin is about ``eps`` (length unit).

    The margins scale as ``1 / n^2``: read them at ``n = 1`` and solve.
    """
    g1 = grid(problem, motion, 1, dmax)
    if max(g1.cells, default=0) == 0:
        return 1
    rho = np.array([max(leg.rho_min, leg.rho_max * 1e-3) for leg in problem.legs])
    worst = max(g1.e_base, float(np.max(g1.e_min / (2.0 * rho))))
    if _joints_apply(problem):
        worst = max(worst, g1.e_platform)
    n = max(1, math.ceil(math.sqrt(worst / eps)))
    # Stay within MAX_NODES sample rotations.
    while n > 1 and _count(cells_for(motion, n)) > MAX_NODES:
        n = max(1, int(n / 1.25))
    return n


def _count(cells: tuple[int, ...]) -> int:
    return math.prod(c + 1 for c in cells)


def turning_kinds(
    problem: Problem, window: Window, eps: float, *, resolution: int | None = None
) -> TurningKinds:
    """Inner and outer regions of each kind over every turning motion of ``problem``.

    ``eps`` is the polygons' error bound and the margins' target (length unit);
    ``resolution``, if given, sets the cells along each motion's widest parameter.

    Link interference, when asked for: :func:`hexdesign.motions.interference.interference_bounds`.
    """
    dmax = (max(abs(window[0]), abs(window[2])), max(abs(window[1]), abs(window[3])))
    grids = []
    for motion in turning_motions(problem):
        n = resolution if resolution is not None else _resolution(problem, motion, eps, dmax)
        grids.append(grid(problem, motion, n, dmax))
    inner: dict[str, KindRegion] = {}
    outer: dict[str, KindRegion] = {}
    inner["length"] = length_region(problem, grids, window, eps, "inner")
    outer["length"] = length_region(problem, grids, window, eps, "outer")
    if _joints_apply(problem):
        inner["joints"] = joint_region(problem, grids, window, eps, "inner")
        outer["joints"] = joint_region(problem, grids, window, eps, "outer")
    links = None
    if problem.interference is not None:  # hook: hexdesign.motions.interference
        links = interference_bounds(problem, window, eps)
        inner["interference"], outer["interference"] = links.inner, links.outer
    return TurningKinds(inner, outer, tuple(grids), links)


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
