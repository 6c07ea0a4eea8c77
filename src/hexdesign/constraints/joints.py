r"""Passive-joint limits: the paper's section 3, pyramids and cones, computed exactly.

A leg's direction must stay inside the allowed set of each of its joints:

* **base joint** at ``A_i``: the direction ``A_i -> B_i``, base frame;
* **platform joint** at ``B_i``: the direction ``B_i -> A_i`` in the platform
  frame, ``R^T (A_i - B_i)`` (it turns with each trajectory's orientation ``R``):
  the paper's *equivalent pyramid*.

With the leg vector ``w = A_iB_i = C + M x`` (:mod:`hexdesign.geometry`), both are
conditions on ``w`` against a vector of the base frame: a face normal ``n_p``
(platform frame) of the platform joint gives ``R^T(-w) . n_p <= 0``, that is
``w . (-R n_p) <= 0``, and a cone axis ``a_p`` gives ``angle(w, -R a_p) <= h``.

Frames: ``radial`` turns the given vectors by ``alpha_i`` about the base ``z`` axis
(base joint) or by ``beta_i`` about the platform ``z`` axis (platform joint), so
that one description serves every leg; ``base`` and ``platform`` take them as
written.

Exactness
---------
Along a segment the leg vector is affine in lambda, ``w = w_0 + lambda d``.

* **Pyramid face** ``w . n <= 0``: affine in lambda, so it holds on the whole
  segment iff it holds at both ends. At one end it is the half-plane
  ``(M^T n) . x <= -C . n`` (the paper's line ``L_0`` or ``L_1``; all such lines are
  parallel since ``M`` does not depend on lambda), and the face's region is the
  intersection of the two: the binding one of the pencil. Exact polygons.
* **Cone** ``c . w >= cos h |w|``: the cone is convex, so the set of lambda where
  an affine ``w`` lies in it is an interval; the segment is inside iff both ends
  are. At one end the set is a plane section of the cone
  (:mod:`hexdesign.conics`): polygons within ``eps`` of it, from inside or outside.

The region of a leg is the intersection of these sets at every path point (each
end of each segment), clipped to the window.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.constraints import Context, KindRegion, label_trajectory
from hexdesign.geometry import StackedGeometry, joint_frame
from hexdesign.model.problem import JointLimit, Problem
from hexdesign.sets.conics import ConeSections, cone_sections
from hexdesign.sets.linalg import matmul
from hexdesign.sets.planar import EMPTY, Strips, polygonal, strip_polygons

__all__ = [
    "FEATURE",
    "KIND",
    "JointSets",
    "LimitTable",
    "applies",
    "compute",
    "joint_sets",
    "limit_table",
]

KIND = "joints"
FEATURE: Literal["allowed", "forbidden"] = "allowed"

JointName = Literal["base", "platform"]
_JOINTS: tuple[JointName, ...] = ("base", "platform")


def applies(problem: Problem) -> bool:
    """Whether any leg has a base or a platform joint limit."""
    return any(leg.base_joint is not None or leg.platform_joint is not None for leg in problem.legs)


@dataclass(frozen=True)
class LimitTable:
    """Every face and cone of every leg's joints, one row each.

    Attributes
    ----------
    leg : (q,)
        0-based leg.
    joint : (q,)
        ``"base"`` or ``"platform"``.
    face : (q,)
        0-based face of the joint's pyramid, -1 for its cone.
    vector : (q, 3)
        The face normal or cone axis in the joint's frame (base frame for a base
        joint, platform frame for a platform joint), after the radial turn.
    half_angle : (q,)
        The cone's half-angle in degrees (NaN for faces).
    """

    leg: NDArray[np.intp]
    joint: NDArray[np.str_]
    face: NDArray[np.intp]
    vector: NDArray[np.float64]
    half_angle: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.leg)

    @property
    def is_cone(self) -> NDArray[np.bool_]:
        return self.face < 0

    @property
    def axial(self) -> NDArray[np.bool_]:
        """The platform cones whose axis is the platform's normal (they turn with the
        platform about it: a turn about the normal leaves them as they are)."""
        across = np.hypot(self.vector[:, 0], self.vector[:, 1])
        along = np.abs(self.vector[:, 2])
        return self.is_cone & (self.joint == "platform") & (across <= 1e-12 * along)

    def label(self, row: int) -> str:
        """``"base pyramid face 2"`` (1-based face) or ``"platform cone"``."""
        joint = str(self.joint[row])
        face = int(self.face[row])
        return f"{joint} cone" if face < 0 else f"{joint} pyramid face {face + 1}"

    def base_vectors(self, rotations: NDArray[np.float64]) -> NDArray[np.float64]:
        """The vectors that ``w = A_iB_i`` is tested against, base frame: (n_traj, q, 3).

        Base joints: the vector itself. Platform joints: ``-R_t v`` (the direction
        ``B -> A`` in the platform frame is ``-R^T w``).
        """
        turned = np.einsum("tij,qj->tqi", rotations, self.vector)
        platform = (self.joint == "platform")[None, :, None]
        return np.where(platform, -turned, self.vector[None])


def _rows(
    limit: JointLimit | None, joint: JointName, turn: float
) -> list[tuple[int, NDArray[np.float64], float]]:
    if limit is None:
        return []
    rz = joint_frame(limit, turn)
    rows = [(j, rz @ np.asarray(n, float), np.nan) for j, n in enumerate(limit.pyramid or ())]
    if limit.cone is not None:
        rows.append((-1, rz @ np.asarray(limit.cone.axis, float), float(limit.cone.half_angle)))
    return rows


def limit_table(problem: Problem) -> LimitTable:
    """The :class:`LimitTable` of ``problem`` (legs in order, base joint first, faces then cone)."""
    leg, joint, face, vector, half = [], [], [], [], []
    for i, spec in enumerate(problem.legs):
        for name, limit, turn in (
            ("base", spec.base_joint, spec.alpha),
            ("platform", spec.platform_joint, spec.beta),
        ):
            for j, v, h in _rows(limit, name, turn):  # type: ignore[arg-type]
                leg.append(i)
                joint.append(name)
                face.append(j)
                vector.append(v)
                half.append(h)
    return LimitTable(
        leg=np.asarray(leg, dtype=np.intp),
        joint=np.asarray(joint, dtype=str),
        face=np.asarray(face, dtype=np.intp),
        vector=np.asarray(vector, float).reshape(-1, 3),
        half_angle=np.asarray(half, float),
    )


@dataclass(frozen=True)
class JointSets:
    """The allowed set of every limit (face or cone) at every path point.

    Rows are ordered (limit, point): row ``r`` is limit ``r // n_points`` of the
    :class:`LimitTable` at path point ``r % n_points`` of the stacked geometry (at
    path point ``point[r]`` when only some points were asked for).

    Attributes
    ----------
    limits
        The table of faces and cones.
    point, trajectory : (m,)
        The path point (index into ``StackedGeometry.points``) and its trajectory.
    polygons : (m,)
        The allowed sets, clipped to the window, within ``eps`` (faces exact).
    lines : (m, 3)
        For faces the half-plane ``u . x <= level`` as ``(u_R1, u_r1, level)`` with
        ``u`` unit (level infinite when the face does not depend on the design);
        NaN for cones.
    cones
        The cone sections, one per cone row (in row order).
    cone_rows : (k,)
        The rows of ``cones``.
    """

    limits: LimitTable
    point: NDArray[np.intp]
    trajectory: NDArray[np.intp]
    polygons: NDArray[np.object_]
    lines: NDArray[np.float64]
    cones: ConeSections
    cone_rows: NDArray[np.intp]

    @property
    def n_points(self) -> int:
        return len(self.point) // max(1, len(self.limits))

    @property
    def limit(self) -> NDArray[np.intp]:
        """The row of the limit table of each set, (m,)."""
        return np.repeat(np.arange(len(self.limits)), self.n_points)

    @property
    def leg(self) -> NDArray[np.intp]:
        """The 0-based leg of each set, (m,)."""
        return self.limits.leg[self.limit]


def joint_sets(
    ctx: Context,
    *,
    cone_polygons: bool = True,
    face_polygons: bool = True,
    points: NDArray[np.intp] | None = None,
) -> JointSets:
    """Every joint limit's allowed set at every path point, vectorised over limits and points.

    With ``cone_polygons=False`` (``face_polygons=False``) the cone (face) rows'
    polygons are left empty, for callers that polygonise only the sets that matter,
    like :func:`compute`; ``points`` (indices into ``StackedGeometry.points``) keeps
    those path points only.
    """
    geo = ctx.geometry
    table = limit_table(ctx.problem)
    chosen = np.arange(len(geo.points)) if points is None else np.asarray(points, np.intp)
    q, n_pts = len(table), len(chosen)
    traj = geo.point_traj[chosen]
    vec = table.base_vectors(geo.rotations)  # (n_traj, q, 3)
    vec = vec[traj]  # (n_pts, q, 3)
    M = geo.M[traj][:, table.leg]  # (n_pts, q, 3, 2)
    # Row order (limit, point).
    vec = np.swapaxes(vec, 0, 1).reshape(-1, 3)
    M = np.swapaxes(M, 0, 1).reshape(-1, 3, 2)
    C = np.broadcast_to(geo.points[chosen], (q, n_pts, 3)).reshape(-1, 3)
    rows_cone = np.repeat(table.is_cone, n_pts)
    polygons = np.full(q * n_pts, EMPTY, dtype=object)
    lines = np.full((q * n_pts, 3), np.nan)

    faces = np.flatnonzero(~rows_cone)
    if len(faces):
        unit = vec[faces] / np.linalg.norm(vec[faces], axis=1, keepdims=True)
        w = np.einsum("nij,ni->nj", M[faces], unit)  # (M^T n) . x <= -C . n
        level = -np.einsum("ni,ni->n", C[faces], unit)
        strips = Strips.from_linear(w, np.full(len(faces), -np.inf), level)
        if face_polygons:
            polygons[faces] = strip_polygons(strips, ctx.window)
        lines[faces] = np.column_stack([strips.u, strips.hi])

    cone_rows = np.flatnonzero(rows_cone)
    half = np.repeat(table.half_angle, n_pts)[cone_rows]
    cones = cone_sections(vec[cone_rows], half, C[cone_rows], M[cone_rows])
    if len(cone_rows) and cone_polygons:
        polygons[cone_rows] = cones.polygons(ctx.window, ctx.eps, ctx.allowed_bound)
    point = np.tile(chosen, q)
    return JointSets(table, point, geo.point_traj[point], polygons, lines, cones, cone_rows)


def compute(ctx: Context) -> KindRegion:
    """The joint-limit allowable region of every leg (the whole window where a leg has none).

    Faces are exact half-planes.  Cone sections are convex, so, as for the maximal
    ellipses, only the sections that cut the current intersection are turned into
    polygons: a section holding every vertex of the (convex) intersection holds
    all of it, exactly (to rounding). See :func:`_cut_by_cones`.
    """
    # Equal path points (same point, same orientation) give equal sets: one of each.
    sets = joint_sets(
        ctx, cone_polygons=False, face_polygons=False, points=_distinct_points(ctx.geometry)
    )
    n_legs = len(ctx.problem.legs)
    leg_of = sets.leg
    is_cone = np.zeros(len(sets.polygons), bool)
    is_cone[sets.cone_rows] = True
    regions = [_faces_region(sets.lines[(leg_of == i) & ~is_cone], ctx) for i in range(n_legs)]
    cone_leg = leg_of[sets.cone_rows]
    groups = [np.flatnonzero(cone_leg == i) for i in range(n_legs)]
    legs = _cut_by_cones(regions, sets.cones, groups, ctx)
    why = [""] * n_legs
    empty = [i for i, g in enumerate(legs) if g.is_empty]
    if empty:
        # The reasons need every set of those legs, at every path point, as a polygon
        # (and only of those legs).
        full = joint_sets(ctx, cone_polygons=False)
        rows = np.flatnonzero(np.isin(full.leg[full.cone_rows], empty))
        full.polygons[full.cone_rows[rows]] = full.cones.take(rows).polygons(
            ctx.window, ctx.eps, ctx.allowed_bound
        )
        for i in empty:
            why[i] = _why_empty(ctx, full, i)
    return KindRegion(KIND, tuple(legs), tuple(why), ctx.window, FEATURE)


def _distinct_points(geo: StackedGeometry) -> NDArray[np.intp]:
    """One path point of each distinct (point, orientation): sorted indices into ``geo.points``."""
    key = np.column_stack([geo.points, geo.rotations[geo.point_traj].reshape(-1, 9)]) + 0.0
    key = np.ascontiguousarray(key)  # + 0.0: -0.0 and 0.0 are the same number, not the same bytes
    rows = key.view(np.dtype((np.void, key.dtype.itemsize * key.shape[1]))).ravel()
    _, first = np.unique(rows, return_index=True)
    return np.sort(first)


def _directions(k: int) -> NDArray[np.float64]:
    angle = np.arange(k) * (2.0 * np.pi / k)
    return np.stack([np.cos(angle), np.sin(angle)], axis=1)


# Support polygons: the region's supersets that the sections are tested against
# first, coarse to fine (most sections hold the octagon already), and the focus of
# the new sections' polygons (the closer it is to the region, the fewer vertices a
# section needs, but the more each test costs).
_SCREEN_DIRS = tuple(_directions(k) for k in (8, 16, 32, 64))
_FOCUS_DIRS = _directions(32)
# Sections added per leg and round at most (the most violated first).
_BATCH = 128
# The first round's rough region: outer polygons within this many eps.
_ROUGH = 1024.0


def _cut_by_cones(
    regions: list[shapely.Geometry],
    cones: ConeSections,
    groups: list[NDArray[np.intp]],
    ctx: Context,
    *,
    batch: int = _BATCH,
) -> list[shapely.Geometry]:
    """Each (convex) ``regions[i]`` intersected with the cone sections ``cones[groups[i]]``.

    An active set, all legs at once: each round tests the sections not yet used
    against the region's vertices (first against polygons of its support lines,
    which hold it, when the region has many vertices). A section holding every
    vertex holds the (convex) region, and every later, smaller one: it is never
    tested again. Of the others, the most violated section at each violated vertex
    is added (the one that bounds the true intersection there), at most ``batch`` per
    leg. The first round tests the region's edges at a few points too, so that it
    finds sections all around.

    The added sections of every leg are polygonised together, each accurate only
    within a polygon ``F`` of support lines that holds the region it is intersected
    with (see ``ConeSections.polygons(focus=...)``): a design outside that region
    stays outside, whatever the new polygon says there. Later rounds take ``F`` around
    the current region. The first round, whose region is still large (the window, or
    the faces' region), first intersects rough outer polygons of its sections: that
    holds the exact intersection, and ``F`` is taken around it; ``F`` itself is then
    part of the intersection (an outer polygon holds its set only within ``F``).
    """
    regions = list(regions)
    screen = _Screen(cones)
    todo = [g if not r.is_empty else g[:0] for g, r in zip(groups, regions, strict=True)]
    first = [True] * len(regions)
    xmin, ymin, xmax, ymax = ctx.window
    step = max(xmax - xmin, ymax - ymin) / 8.0
    while True:
        picks: list[NDArray[np.intp]] = []
        owner: list[int] = []
        rough: list[bool] = []
        for i, region in enumerate(regions):
            if not len(todo[i]):
                continue
            verts = shapely.get_coordinates(region)
            rows = todo[i]
            for dirs in _SCREEN_DIRS:
                # Polygons of support lines, coarse to fine: each holds the region.
                if len(verts) <= 2 * len(dirs) or not len(rows):
                    break
                g, e = screen.values(rows, _support_corners(_support_levels(verts, dirs), dirs))
                rows = rows[np.any(g < -e[:, None], axis=1)]
            pts = shapely.get_coordinates(shapely.segmentize(region, step)) if first[i] else verts
            g, e = screen.values(rows, pts)
            out = g < -e[:, None]
            cutting = np.any(out, axis=1)
            rows, g, out = rows[cutting], g[cutting], out[cutting]
            if not len(rows):
                todo[i] = rows
                continue
            # The most violated section at each violated point.
            pick = np.unique(np.argmin(g[:, np.any(out, axis=0)], axis=0))
            if len(pick) > batch:
                pick = pick[np.argsort(g[pick].min(axis=1))[:batch]]
            picks.append(rows[pick])
            owner.append(i)
            rough.append(first[i])
            first[i] = False
            todo[i] = np.delete(rows, pick)
        if not picks:
            return regions
        sizes = [len(p) for p in picks]
        parts = np.cumsum(sizes)[:-1]
        levels = [_support_levels(shapely.get_coordinates(regions[i]), _FOCUS_DIRS) for i in owner]
        bounds: list[shapely.Geometry | None] = [None] * len(owner)
        first_round = [j for j, r in enumerate(rough) if r]
        if first_round:
            held = _rough_regions(
                cones,
                [picks[j] for j in first_round],
                [regions[owner[j]] for j in first_round],
                [levels[j] for j in first_round],
                ctx,
            )
            for j, geom in zip(first_round, held, strict=True):
                if geom.is_empty:
                    levels[j] = np.full(len(_FOCUS_DIRS), -np.inf)
                    bounds[j] = EMPTY
                else:
                    levels[j] = _support_levels(shapely.get_coordinates(geom), _FOCUS_DIRS)
                    bounds[j] = _support_polygon(levels[j], _FOCUS_DIRS)
        polys = cones.take(np.concatenate(picks)).polygons(
            ctx.window,
            ctx.eps,
            ctx.allowed_bound,
            focus=(_FOCUS_DIRS, np.repeat(np.array(levels), sizes, axis=0)),
        )
        for j, part in enumerate(np.split(polys, parts)):
            i = owner[j]
            extra = [] if bounds[j] is None else [bounds[j]]
            regions[i] = _intersect(np.concatenate([part, extra, [regions[i]]]), ctx)
            if regions[i].is_empty:
                todo[i] = todo[i][:0]


def _rough_regions(
    cones: ConeSections,
    picks: list[NDArray[np.intp]],
    regions: list[shapely.Geometry],
    levels: list[NDArray[np.float64]],
    ctx: Context,
) -> list[shapely.Geometry]:
    """``regions[j]`` intersected with rough outer polygons of ``cones[picks[j]]``.

    The polygons hold their sets within the focus ``levels[j]`` (which holds
    ``regions[j]``), so the result holds the exact intersection.
    """
    sizes = [len(p) for p in picks]
    coarse = cones.take(np.concatenate(picks)).polygons(
        ctx.window,
        _ROUGH * ctx.eps,
        "outer",
        focus=(_FOCUS_DIRS, np.repeat(np.array(levels), sizes, axis=0)),
    )
    parts = np.split(coarse, np.cumsum(sizes)[:-1])
    return [_intersect(np.append(p, r), ctx) for p, r in zip(parts, regions, strict=True)]


def _support_levels(verts: NDArray[np.float64], dirs: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max_v u_k . v`` over the points (p, 2) for each direction ``u_k`` of ``dirs``, (k,)."""
    proj = verts[:, :1] * dirs[:, 0] + verts[:, 1:] * dirs[:, 1]
    return np.max(proj, axis=0)


def _support_polygon(levels: NDArray[np.float64], dirs: NDArray[np.float64]) -> shapely.Geometry:
    """The polygon ``{x : u_k . x <= levels_k}``, as the convex hull of its corners.

    (Where several support lines pass through one point, rounding can make their
    consecutive corners cross: the polygon through them would not be valid.)
    """
    return shapely.convex_hull(shapely.multipoints(_support_corners(levels, dirs)))


def _support_corners(levels: NDArray[np.float64], dirs: NDArray[np.float64]) -> NDArray[np.float64]:
    """The corners of ``{x : u_k . x <= levels_k}`` (``dirs`` in angular order, turning by less than pi)."""
    u1, u2 = dirs, np.roll(dirs, -1, axis=0)
    h1, h2 = levels, np.roll(levels, -1)
    det = u1[:, 0] * u2[:, 1] - u1[:, 1] * u2[:, 0]
    return np.stack(
        [(h1 * u2[:, 1] - u1[:, 1] * h2) / det, (u1[:, 0] * h2 - h1 * u2[:, 0]) / det], axis=1
    )


# Elements of a (sections x points) block evaluated at once by _Screen.values.
_BLOCK = 1 << 20
_U = np.finfo(float).eps / 2.0


class _Screen:
    r"""Fast membership of points in cone sections, with a rounding bound.

    ``g = c . w - (cos h - 1e-9) |w|``: a point is outside section ``j`` (beyond
    rounding) iff ``g < -e_j``. With ``c . w`` affine and ``|w|^2`` quadratic in the
    design, both come from one matrix product with the monomials ``(1, x, y, x^2, xy,
    y^2)``; expanding ``|w|^2`` can cancel, by at most ``delta = 64 u rho^2`` (``rho = |C|
    + |M|_F max|x|`` bounds the sum of the absolute terms), so ``|w|`` is off by at most
    ``delta / |w|``: ``e`` bounds all of it. Where ``|w|`` gets small next to ``rho`` (the
    apex near the points) the section is evaluated directly instead (``e = 0``, the
    tolerance ``1e-9 |w|`` of the direct evaluation).
    """

    def __init__(self, sets: ConeSections) -> None:
        M, C, c = sets.matrix, sets.offset, sets.axis
        m1, m2 = M[:, :, 0], M[:, :, 1]

        def dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.einsum("ni,ni->n", a, b)

        self.sets = sets
        self.k = sets.cos_half - 1e-9
        # Coefficients by rows (a section per column): the products below are then
        # (points x 6) @ (6 x sections), a shape BLAS handles well with threads too.
        self.coef = np.stack(
            [
                dot(c, C), dot(c, m1), dot(c, m2), np.zeros(len(sets)), np.zeros(len(sets)),
                np.zeros(len(sets)), dot(C, C), 2 * dot(m1, C), 2 * dot(m2, C), dot(m1, m1),
                2 * dot(m1, m2), dot(m2, m2),
            ]
        )  # fmt: skip
        self.size_C = np.linalg.norm(C, axis=1)
        self.size_M = np.sqrt(dot(m1, m1) + dot(m2, m2))

    def values(
        self, rows: NDArray[np.intp], pts: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``g`` (len(rows), p) at points ``pts`` (p, 2) and the rounding bound ``e`` (len(rows),)."""
        g = np.empty((len(pts), len(rows)))  # transposed: a section per column
        e = np.zeros(len(rows))
        if not len(rows) or not len(pts):
            return g.T, e
        x, y = pts[:, 0], pts[:, 1]
        mono = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)  # (p, 6)
        reach = float(np.sqrt(np.max(x * x + y * y)))
        step = max(1, _BLOCK // len(pts))
        for lo in range(0, len(rows), step):
            r = rows[lo : lo + step]
            block = g[:, lo : lo + step]
            matmul(mono, self.coef[:6, r], out=block)  # c . w
            norm = matmul(mono, self.coef[6:, r])  # |w|^2
            norm = np.sqrt(np.maximum(norm, 0.0, out=norm), out=norm)
            block -= self.k[r] * norm
            rho = self.size_C[r] + self.size_M[r] * reach
            low = norm.min(axis=0)
            near = low < 1e-2 * rho
            with np.errstate(divide="ignore"):
                delta = 64.0 * _U * rho * rho
                e[lo : lo + step] = np.abs(self.k[r]) * (delta / low + 4 * _U * rho) + 16 * _U * rho
            if near.any():
                idx = np.flatnonzero(near)
                vals, scale = _cone_values(self.sets.take(r[idx]), pts)
                block[:, idx] = (vals + scale).T
                e[lo + idx] = 0.0
        return g.T, e


def _cone_values(
    sets: ConeSections, pts: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``c . w - cos(h) |w|`` at points (p, 2) for each section, and a rounding scale ``1e-9 |w|``."""
    x, y = pts[:, 0], pts[:, 1]
    M, C, c = sets.matrix, sets.offset, sets.axis
    w0 = C[:, 0, None] + M[:, 0, 0, None] * x + M[:, 0, 1, None] * y  # (n, p) each
    w1 = C[:, 1, None] + M[:, 1, 0, None] * x + M[:, 1, 1, None] * y
    w2 = C[:, 2, None] + M[:, 2, 0, None] * x + M[:, 2, 1, None] * y
    norm = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    cw = c[:, 0, None] * w0 + c[:, 1, None] * w1 + c[:, 2, None] * w2
    return cw - sets.cos_half[:, None] * norm, 1e-9 * norm


def _faces_region(lines: NDArray[np.float64], ctx: Context) -> shapely.Geometry:
    """The intersection of the half-planes ``u . x <= level`` (rows of ``lines``), exactly.

    Parallel and opposite half-planes are merged into one strip first (a face at every
    path point of a trajectory gives parallel lines; a face and its opposite, a strip),
    and only the strips are intersected by GEOS: its floating overlay can get edges that
    coincide up to an ulp wrong (two complementary half-planes came back as one of them,
    whole), and strips of non-parallel directions have no such edges.
    """
    if not len(lines):
        return ctx.window_polygon
    u, level = lines[:, :2], lines[:, 2]
    remaining = np.ones(len(u), bool)
    u_out, lo_out, hi_out = [], [], []
    while remaining.any():
        first = int(np.flatnonzero(remaining)[0])
        ref = u[first]
        cross = ref[0] * u[:, 1] - ref[1] * u[:, 0]
        dot = u @ ref
        group = remaining & (np.abs(cross) <= 1e-12)
        same, opposite = group & (dot > 0.0), group & (dot < 0.0)
        u_out.append(ref)
        hi_out.append(float(level[same].min()))
        lo_out.append(float((-level[opposite]).max(initial=-np.inf)))
        remaining &= ~group
    strips = Strips(np.array(u_out), np.array(lo_out), np.array(hi_out))
    return _intersect(strip_polygons(strips, ctx.window), ctx)


def _rows_region(sets: JointSets, rows: NDArray[np.intp], ctx: Context) -> shapely.Geometry:
    """The intersection of the sets at ``rows``: faces merged as in :func:`_faces_region`."""
    face = ~np.isin(rows, sets.cone_rows)
    region = _faces_region(sets.lines[rows[face]], ctx)
    if region.is_empty or face.all():
        return region
    return _intersect(np.append(sets.polygons[rows[~face]], region), ctx)


def _intersect(polys: NDArray[np.object_], ctx: Context) -> shapely.Geometry:
    if not len(polys):
        return ctx.window_polygon
    if np.any(shapely.is_empty(polys)):
        return EMPTY
    return polygonal(shapely.intersection_all(polys))


def _describe(limit: JointLimit | None) -> str:
    if limit is None:  # pragma: no cover - only legs with limits reach here
        return "limits"
    has = [w for w, on in (("pyramid", limit.pyramid), ("cone", limit.cone)) if on]
    return " and ".join(has)


def _why_empty(ctx: Context, sets: JointSets, leg: int) -> str:
    """Name the joint, face or cone, and trajectory that leave leg ``leg`` no design."""
    problem, geo = ctx.problem, ctx.geometry
    table = sets.limits
    limit_of = sets.limit
    mine = np.flatnonzero(sets.leg == leg)
    # One face or cone at one path point.
    for r in mine:
        if sets.polygons[r].is_empty:
            x, y, z = geo.points[sets.point[r]]
            return (
                f"leg {leg + 1}: its {table.label(int(limit_of[r]))} admits no design in the "
                f"window at point ({x:g}, {y:g}, {z:g}) of "
                f"{label_trajectory(problem, int(sets.trajectory[r]))}"
            )
    spec = problem.legs[leg]
    for joint in _JOINTS:
        limit = spec.base_joint if joint == "base" else spec.platform_joint
        of_joint = mine[table.joint[limit_of[mine]] == joint]
        if not len(of_joint):
            continue
        for t in range(len(problem.trajectories)):
            here = of_joint[sets.trajectory[of_joint] == t]
            if not len(here) or not _rows_region(sets, here, ctx).is_empty:
                continue
            where = label_trajectory(problem, t)
            rows = np.unique(limit_of[here])
            for lim in rows:
                one = here[limit_of[here] == lim]
                if _rows_region(sets, one, ctx).is_empty:
                    return (
                        f"leg {leg + 1}: no design in the window keeps it within its "
                        f"{table.label(int(lim))} all along {where}"
                    )
            for k, first in enumerate(rows):
                for second in rows[k + 1 :]:
                    pair = here[np.isin(limit_of[here], (first, second))]
                    if _rows_region(sets, pair, ctx).is_empty:
                        return (
                            f"leg {leg + 1}: no design in the window satisfies its "
                            f"{table.label(int(first))} and {table.label(int(second))} "
                            f"together all along {where}"
                        )
            return (
                f"leg {leg + 1}: no design in the window keeps its {joint} joint within its "
                f"{_describe(limit)} all along {where}"
            )
        if _rows_region(sets, of_joint, ctx).is_empty:
            return (
                f"leg {leg + 1}: each trajectory alone leaves designs for its {joint} joint "
                f"({_describe(limit)}), but not all of them together"
            )
    return f"leg {leg + 1}: its base and platform joint limits have no design in common"
