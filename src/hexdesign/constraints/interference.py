r"""Link interference: the paper's section 4, exact for links of no thickness,
certified for links of a given diameter.

Notation (base frame, see :mod:`hexdesign.geometry`): on a segment of a trajectory
the platform centre is ``C(lambda) = M1 + lambda g``, ``g = M2 - M1``; leg ``i`` runs
from ``A_i = R1 a_i`` to ``B_i = C + r1 p_i`` (``p_i = R b_i``), with leg vector
``u_i = B_i - A_i``. A point of link ``i`` is ``A_i + s u_i``, ``s`` in [0, 1].

Links of no thickness (``link_diameter: 0``)
--------------------------------------------
Links ``i`` and ``j`` interfere when, for some ``lambda`` in [0, 1], the segments
``A_iB_i`` and ``A_jB_j`` meet. With ``h = a_j - a_i`` and ``q = p_j - p_i``,

.. math:: \det[A_j - A_i, u_i, u_j] = R_1 r_1 (b_1 \lambda + b_2 R_1 + b_3 r_1 + b_4),

``b1 = det[h, g, q]``, ``b2 = -det[h, a_i, q]``, ``b3 = det[h, p_i, p_j]``,
``b4 = det[h, M1, q]`` (the paper's equation 9; ``u_j = u_i + r1 q - R1 h`` turns the
determinant into ``R1 r1 det[h, u_i, q]``). Coplanar segments meet iff each one's ends
lie on both sides of (or on) the other's line: with the four orientation vectors

``T1 = u_i x (A_j - A_i) = R1 V1``, ``T2 = u_i x (B_j - A_i) = r1 V2``,
``T3 = u_j x (A_i - A_j) = R1 V3``, ``T4 = u_j x (B_i - A_j) = r1 V4``,

all normal to the common plane, the test is ``T1 . n T2 . n <= 0`` and
``T3 . n T4 . n <= 0``. Each ``V_k`` is *affine* in ``(R1, r1, lambda)`` (the products
cancel), so in a quadrant of the design plane, where ``sigma = sign(R1 r1)`` is
fixed, and for a fixed direction ``e``, the conditions are sign conditions on four
affine functions: ``sigma (V1.e)(V2.e) <= 0`` and ``sigma (V3.e)(V4.e) <= 0``, two sign
patterns each. Together with ``0 <= lambda <= 1`` and the coplanarity equation,
each pattern is a convex polyhedron of ``(R1, r1, lambda)``; its shadow on the design
plane, found by eliminating ``lambda`` exactly (Fourier-Motzkin: every pair of a lower
and an upper bound on ``lambda`` gives one half-plane), is a convex polygon. The
forbidden set of a pair is the union of these polygons over segments, quadrants and
sign patterns: straight edges only, exact up to rounding. With the coplanarity equation,
the elimination is a substitution of ``lambda_c`` (:func:`_coplanar_shadows`), and a
pattern negative at every corner of the quadrant is dropped before any clipping. The
union is snap-rounded on a grid far below the error bound, the bounds keeping their
side (:class:`_Snap`): GEOS's floating overlay lost pieces whose edges coincide up to
an ulp.

*The direction e.* The paper projects on the base plane (``e = z``), which fails
when the common plane is vertical, for example two legs in one vertical plane.
Here ``e`` is the plane's normal at one design of the coplanarity plane, near the
window's centre. The common plane contains the base chord ``A_iA_j``, so its normal
``n(x)`` lies in the plane orthogonal to ``h``; the test with ``e`` is exact wherever
``n(x) . e != 0``, and ``n(x) . e`` vanishes at most on a line (or nowhere, when ``n``
is constant: then ``e = n``). On that line the four products vanish together, so
the test can only add a segment of zero area there, which the polygons drop.

*Degenerate cases.* ``b1 = 0`` with ``(b2, b3) != 0``: the links are coplanar only on
the line ``b2 R1 + b3 r1 + b4 = 0``, a set of zero area, left out of the polygons (a
strip thinner than ``1e-12`` of the window is treated so). ``b1 = b2 = b3 = 0 != b4``:
never coplanar. All ``b`` zero (coplanar for every design and pose): either the
chords are parallel, ``q || h``, and ``A_i A_j B_j B_i`` is a trapezoid whose legs
cross iff ``B_j - B_i`` points against ``A_j - A_i``, i.e. iff ``R1 r1 (h . q) < 0``
(whole quadrants, independent of lambda); or ``a_j = -a_i`` and every point lies in
the fixed plane spanned by ``h`` and ``q``, whose normal is then ``e``, and lambda is
eliminated from the four sign conditions and ``0 <= lambda <= 1`` alone. Four points
on one line (legs lying in the base plane, on one diameter) are not handled. The axes
``R1 = 0`` (every ``A_i`` at ``O``) and ``r1 = 0`` (every ``B_i`` at ``C``) are
degenerate robots where all links meet; like every set of zero area they are not
represented by the polygons (the check reports them).

Links with thickness (``link_diameter: d > 0``)
-----------------------------------------------
The links are cylinders of diameter ``d`` about their axes; two interfere when the
distance between the axis segments falls below ``d`` somewhere on a trajectory. Let
``G(x) = min_lambda D(x, lambda)``, ``D`` the segment-segment distance, and ``G2 = G^2``.

*Exact minimum over lambda at one design.* The difference of the points
``f(s, t, lambda) = A_i + s u_i - A_j - t u_j`` has ``d f / d lambda = (s - t) g``, and the
two leg vectors differ by a constant, so ``u_i x u_j = n0 + lambda n1`` is affine in
lambda: the signed distance of the two lines is ``(A_i - A_j) . n(lambda) / |n(lambda)|``,
an affine function over the norm of an affine vector, with two critical lambdas in
closed form. Enumerating the faces of the box ``(s, t, lambda)`` (the segment-segment
distance at ``lambda = 0, 1``; a fixed end of each link, a quadratic in lambda; a
fixed end of one link, a convex quadratic in ``(t, (s - t) lambda)``; the interior,
at the two critical lambdas) gives ``G2(x)`` exactly, every candidate being evaluated at
an actual configuration.

*Certified bounds on a cell of the design plane.* For a fixed configuration
``(s, t, lambda)``, ``|f|^2`` is a convex quadratic of ``x`` whose Hessian is
``2 L^T L``, ``L = [(1 - s) a_i - (1 - t) a_j, s p_i - t p_j]``, and
``|L|_F^2 <= kappa = max(|a_i - a_j|^2, |b_i - b_j|^2, 2)`` (a convex function of
``(s, t)``, largest at a corner). Hence ``G2(x) - kappa |x - c|^2`` is a minimum of
concave functions, concave, and on each half (triangle) of a square cell of side ``h``

* ``LB(x) = ell(x) + kappa |x - c|^2 - kappa h^2 / 2 <= G2(x)``, ``ell`` the linear
  interpolant of ``G2`` at the corners (exact at the corners; ``c`` the cell's centre);
* ``G2(x) <= UB(x) = |f_k(x)|^2`` for the minimising configuration ``f_k`` of a corner.

``UB - LB`` is a concave quadratic on the triangle, maximised in closed form, and of
second order in ``h``. A quadtree over the window marks a cell forbidden when the
maximum of ``UB`` over it (at a corner: ``UB`` is convex) is below ``d^2``, allowed when
the minimum of ``LB`` is at least ``d^2``, and refines the others until
``max (UB - LB) + kappa h^2 / 2 <= tau d``. For a design ``x`` that the final polygons
classify wrongly, ``LB(x) < d^2 <= UB(x)`` up to the ``kappa h^2 / 2`` of the polygons'
straight edges, so ``|G(x) - d| <= (UB - LB) / d <= tau``: its true clearance is within
``tau`` (:func:`clearance_tolerance`) of the link diameter. ``G`` is also
``sqrt(kappa)``-Lipschitz in ``(R1, r1)``, which makes the first-order gap, and so the
criterion, hold below a computable cell size: the refinement ends.

The undecided cells are all refined to one *band level* (the first at which 97% of them
meet the criterion; the rest, near kinks of ``G`` where the minimiser jumps, go deeper
on their own). On the band, each grid vertex carries one value of ``G2`` (the least
over every segment evaluated there) and the boundary is drawn by marching triangles
on the shifted values ``G2 - kappa h^2 / 2`` (a linear lower bound, for the forbidden
set from outside) or ``G2 + E`` (``E`` the largest ``UB - LB`` of the band: a linear
upper bound, for the forbidden set from inside), with edge crossings computed from
the edge's ends in a fixed order. Neighbouring pieces and the leaf boxes (given a
vertex at every band-level grid point of their edges) then share their vertices
exactly, and the forbidden set of a pair is one fast coverage union.

``bound="inner"`` and ``bound="plain"`` use the forbidden set from outside: every design
left allowed has clearance ``>= d`` (conservative; undecided designs count as
interfering). ``bound="outer"`` uses it from inside: every design with clearance
``>= d`` is kept.

*Links sharing a joint* (the same ``alpha``, or the same ``beta``, as in 3-6
platforms) meet at the joint by construction and never count as interfering there.
Links of no thickness can then meet elsewhere only when collinear, a set of zero
area: they add nothing. For thick links the clearance of such a pair is the
smaller of the distance from link ``j`` to link ``i`` without its first
``JOINT_FRACTION`` (from the shared joint), and the same with ``i`` and ``j``
swapped. For two links at an angle ``theta`` from a common joint this is about
``JOINT_FRACTION * rho * sin(theta)``: with the default fraction 0.2, links of length 35 and
diameter 2 must stay about 16 degrees apart. Legs with the same ``alpha`` *and*
``beta`` coincide and interfere for every design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray

from .. import overlay
from ..geometry import base_directions, platform_directions
from ..planar import EMPTY, polygonal
from ..problem import Problem
from . import Context, KindRegion, label_trajectory

__all__ = [
    "FEATURE",
    "JOINT_FRACTION",
    "KIND",
    "THICK_RELATIVE_TOLERANCE",
    "Pair",
    "applies",
    "clearance_tolerance",
    "compute",
    "pair_regions",
    "pairs",
    "snap_displacement",
]

KIND = "interference"
FEATURE: Literal["forbidden"] = "forbidden"

#: For thick links sharing a joint: the fraction of each link, from the shared
#: joint, left out of the clearance (see the module docstring).
JOINT_FRACTION = 0.2

#: Floor of the thick-link clearance tolerance, relative to the window's larger side.
THICK_RELATIVE_TOLERANCE = 1e-4

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]
ObjectArray = NDArray[np.object_]

# Unit vectors closer than this are the same attachment.
_SAME_DIRECTION = 1e-9
# Relative size under which the coplanarity coefficients count as zero.
_ZERO_B = 1e-10
# A coplanarity strip thinner than this (relative to the window) has no area.
_THIN_STRIP = 1e-12
# Quadtree: cells per side of the window at the first level; deepest level.
_FIRST_CELLS = 16
_MAX_LEVEL = 24
# Share of the undecided cells that must meet the error criterion at the band level.
_PASS_FRACTION = 0.97
# Closed-form evaluations done at once.
_CHUNK = 16384


def applies(problem: Problem) -> bool:
    """Whether the problem asks for link interference."""
    return problem.interference is not None


# --------------------------------------------------------------------------- pairs


@dataclass(frozen=True)
class Pair:
    """Two legs, 0-based ``i < j``, and the joint they share, if any.

    ``shared`` is ``""``, ``"base"`` (the same alpha), ``"platform"`` (the same beta)
    or ``"both"`` (the two legs coincide).
    """

    i: int
    j: int
    shared: Literal["", "base", "platform", "both"] = ""

    @property
    def label(self) -> str:
        """``"legs 1 and 2"`` (1-based, as in messages)."""
        return f"legs {self.i + 1} and {self.j + 1}"


def pairs(problem: Problem) -> tuple[Pair, ...]:
    """Every pair of legs, with the joint it shares.

    >>> from hexdesign.problem import Leg, Problem, Trajectory
    >>> legs = (Leg(0, 10, 1, 2), Leg(0, 50, 1, 2), Leg(120, 50, 1, 2))
    >>> [(p.i, p.j, p.shared) for p in pairs(Problem(legs, (Trajectory(((0, 0, 1),)),)))]
    [(0, 1, 'base'), (0, 2, ''), (1, 2, 'platform')]
    """
    a = base_directions(problem)
    b = platform_directions(problem)
    out = []
    for i in range(len(problem.legs)):
        for j in range(i + 1, len(problem.legs)):
            base = bool(np.linalg.norm(a[i] - a[j]) <= _SAME_DIRECTION)
            plat = bool(np.linalg.norm(b[i] - b[j]) <= _SAME_DIRECTION)
            shared: Literal["", "base", "platform", "both"] = (
                "both" if base and plat else "base" if base else "platform" if plat else ""
            )
            out.append(Pair(i, j, shared))
    return tuple(out)


@dataclass(frozen=True)
class _Segments:
    """Every segment of every trajectory, single poses included (zero length)."""

    start: FloatArray  # (S, 3) M1
    step: FloatArray  # (S, 3) g = M2 - M1
    platform: FloatArray  # (S, L, 3) p_i = R b_i
    trajectory: IntArray  # (S,)


def _segments(ctx: Context) -> _Segments:
    problem = ctx.problem
    b = platform_directions(problem)
    # Each trajectory's segments (a single pose: one segment of zero length), stacked
    # without a Python loop over the segments.
    paths = [np.asarray(t.path, float).reshape(-1, 3) for t in problem.trajectories]
    lengths = np.array([len(q) for q in paths], np.intp)
    counts = np.maximum(lengths - 1, 1)
    points = np.concatenate(paths)
    traj = np.repeat(np.arange(len(paths), dtype=np.intp), counts)
    k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    single = lengths[traj] == 1
    i1 = (np.cumsum(lengths) - lengths)[traj] + k
    m1 = points[i1]
    m2 = points[np.where(single, i1, i1 + 1)]
    plats = b[None] @ np.swapaxes(ctx.geometry.rotations, 1, 2)  # (T, L, 3): R b_i
    return _Segments(m1, m2 - m1, plats[traj], traj)


def _dot(u: FloatArray, v: FloatArray) -> FloatArray:
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return np.stack(
        [
            u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1],
            u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
            u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0],
        ],
        axis=-1,
    )


def _det(u: FloatArray, v: FloatArray, w: FloatArray) -> FloatArray:
    return _dot(u, _cross(v, w))


# --------------------------------------------------------------------------- snap rounding

# The grid: at most this fraction of the coordinates' scale, and of eps; at least the
# floor (about 128 ulps of the scale), and a power of two (its nodes are exact doubles).
_SNAP_RELATIVE = 1e-11
_SNAP_OF_EPS = 1e-8
_SNAP_FLOOR = 2.0**-46
# Offsets, in grid cells: above the displacement of the longest chain of snapped overlays.
_SNAP_OFFSET = 64
# Growth of every piece, in grid cells, so that neighbouring pieces overlap (see _Snap).
_SNAP_CLOSE = 4
# How far the pieces reach beyond the window's edges, in grid cells.
_SNAP_MARGIN = 4096
# The mitre limit of the erosion in _Snap.finish (shapely's default): a mitred corner of
# a buffer reaches at most this many times its distance from the vertex.
_MITRE_LIMIT = 5.0
# Thick links: a bound on the longest chain of overlays of hexdesign.overlay that may be
# retried with snap rounding in a leg's allowed set (see snap_displacement).
_THICK_CHAIN = 64


@dataclass(frozen=True)
class _Snap:
    """How the forbidden sets of links of no thickness survive GEOS's overlay.

    GEOS's floating overlay mishandles edges that coincide to within an ulp: the union of
    two strips sharing an edge up to an ulp, or the union of the MultiPolygon of the two,
    came back as one strip (``test_interference_forbidden_piece_lost_in_the_union``), and
    unions of a pair's pieces lost area or raised. So the pieces of a pair are united with
    *snap rounding* on a grid of side ``grid`` (``union_all(..., grid_size=grid)``: every
    vertex and every intersection is rounded to a node of the grid, and the result is
    valid, robustly), and so are the pair sets of a leg; the
    window minus that union is then an ordinary overlay of clean sets that cross the
    window's edges (below).

    *What it costs.* One snapped overlay moves a boundary by at most half a cell's
    diagonal, ``s = grid sqrt(2) / 2`` (edges bend only through the cells they cross), and a
    union of ``n`` operands is a chain of ``ceil(log2 n)`` of them: with at most 16 pieces a
    segment and ``MAX_SETS`` segments, fewer than 30 for the pieces and the pairs of a leg
    together, so less than ``offset = 64 grid`` (90 ``s``). ``grid`` is at most ``1e-8 eps``
    (``eps`` the regions' error bound; unless that is below the floor of ``2^-46`` of the
    coordinates' scale, for tolerances below about 1e-6), so the sets move by about
    ``90 grid``, less than ``1e-6 eps`` at the default tolerance (more at sharp corners,
    as any offset): far within the error bound, which the exact polygons leave unused.
    ``Regions.error_bound`` adds the largest displacement, :func:`snap_displacement`.

    *Neighbouring pieces.* Two pieces that share an edge in exact arithmetic can leave a
    gap of rounding between them, and snap rounding can keep it as a sliver of a cell's
    width (one edge bent through a cell that the other misses). So every piece is grown,
    before the union, by the square ``[-grow, grow]^2`` (:func:`_convex_polygons`), ``grow``
    at least :data:`_SNAP_CLOSE` cells: neighbours overlap, and no sliver is left.

    *The bounds keep their direction.* ``forbidden_bound == "outer"`` (regions ``inner``):
    ``grow = offset``, so the snapped union still holds every forbidden design (a point of
    a piece is ``offset > 90 s`` inside the grown piece). ``"inner"`` (regions ``outer``):
    the union is eroded by ``shrink = offset + grow sqrt(2)`` (``grow`` is then
    :data:`_SNAP_CLOSE` cells, and the grown square reaches ``grow sqrt(2)``; a mitred
    negative buffer lies inside the erosion by a disk), so it holds only forbidden
    designs. ``"plain"``: grown by :data:`_SNAP_CLOSE` cells only.
    All of this up to the rounding of the pieces' own coefficients and to features
    thinner than a few cells (the gap of an ulp between two strips is closed: rounding).

    *The window's edges.* The pieces overreach them by ``margin`` (the formulas of a
    quadrant hold beyond the window), so that the window cuts the unions far from any of
    their edges: no sliver along the window's boundary, and no edges within an ulp of
    the window's. The axes need no such care: 0 is a node, a vertex with ``x >= 0`` rounds
    to ``x >= 0``, and an edge bends only through the centres of the cells it crosses.
    """

    grid: float
    grow: float
    shrink: float
    margin: float
    window: tuple[float, float, float, float]
    min_area: float

    def extend(self, rect: FloatArray | tuple[float, float, float, float]) -> FloatArray:
        """``rect`` with each edge on the window's boundary pushed out by ``margin``."""
        x0, y0, x1, y1 = (float(v) for v in rect)
        xmin, ymin, xmax, ymax = self.window
        m = self.margin
        return np.array(
            [
                x0 - m if x0 <= xmin else x0,
                y0 - m if y0 <= ymin else y0,
                x1 + m if x1 >= xmax else x1,
                y1 + m if y1 >= ymax else y1,
            ]
        )

    def finish(self, geom: shapely.Geometry, window: shapely.Geometry | None) -> shapely.Geometry:
        """A snapped union, eroded by ``shrink`` (if any), clipped to ``window`` (if given)."""
        if geom.is_empty:
            return EMPTY
        if self.shrink > 0.0:
            geom = polygonal(
                shapely.buffer(geom, -self.shrink, join_style="mitre", mitre_limit=_MITRE_LIMIT)
            )
        return geom if window is None else polygonal(shapely.intersection(geom, window))


def _snap_grid(ctx: Context) -> float:
    """The grid of :class:`_Snap`: a power of two (see the constants above)."""
    xmin, ymin, xmax, ymax = ctx.window
    scale = max(xmax - xmin, ymax - ymin, abs(xmin), abs(ymin), abs(xmax), abs(ymax))
    target = max(min(_SNAP_RELATIVE * scale, _SNAP_OF_EPS * ctx.eps), _SNAP_FLOOR * scale)
    return math.ldexp(1.0, math.frexp(target)[1] - 1)  # the largest power of two <= target


def snap_displacement(ctx: Context) -> float:
    """How far this kind's safeguards against GEOS's floating overlay may move the boundary
    of a leg's allowed set, at most, in (R1, r1) units: added to ``Regions.error_bound``.

    *Links of no thickness* (:class:`_Snap`, grid ``g``): the chain of snapped unions moves
    a boundary by less than ``64 g`` (``_SNAP_OFFSET`` cells); growing a piece by the square
    ``[-grow, grow]^2`` by at most ``grow sqrt(2)``; the mitred erosion by ``shrink`` by at
    most ``_MITRE_LIMIT shrink`` (its corners are bevelled beyond that many times the
    distance). So by at most ``64 g + 4 g sqrt(2)`` for ``"plain"``, ``64 g (1 + sqrt(2))``
    for the forbidden set from outside (regions ``"inner"``), and ``64 g + 4 g sqrt(2) + 5
    (64 g + 4 g sqrt(2))``, about ``418 g``, from inside (regions ``"outer"``; away from
    sharp corners the erosion moves edges by ``shrink`` only, about ``140 g`` in all). The
    largest of the three is returned, whatever ``ctx.bound``: the three bounds of a problem
    share one error bound. It is about ``4e-6 eps`` at the default tolerance, and about
    ``6e-12`` of the window's scale below tolerances of about 1e-6, where ``g`` is floored:
    not negligible for tolerances below about 1e-10.

    *Thick links*: the pieces are united by :func:`hexdesign.overlay.union_all`, whose
    retry snap-rounds on :func:`hexdesign.overlay.snap_grid`; fewer than ``_THICK_CHAIN``
    overlays in a chain for any count of pieces below ``2^40``, each moving a boundary by at
    most :func:`hexdesign.overlay.snap_error`. (The thick-link polygons' own error is a bound
    on the clearance, :func:`clearance_tolerance`, not a distance in the design plane.)

    0 when the problem has no ``interference``.
    """
    if ctx.problem.interference is None:
        return 0.0
    if ctx.problem.interference.link_diameter > 0.0:
        return _THICK_CHAIN * overlay.snap_error(overlay.scale_of(ctx.window))
    g = _snap_grid(ctx)
    chain = _SNAP_OFFSET * g
    close = _SNAP_CLOSE * g * math.sqrt(2.0)  # the grown square's corner
    far = _SNAP_OFFSET * g * math.sqrt(2.0)
    plain = chain + close
    outside = chain + far
    inside = chain + close + _MITRE_LIMIT * (_SNAP_OFFSET * g + close)
    return max(plain, outside, inside)


def _snap(ctx: Context) -> _Snap:
    xmin, ymin, xmax, ymax = ctx.window
    grid = _snap_grid(ctx)
    offset = _SNAP_OFFSET * grid
    close = _SNAP_CLOSE * grid
    side = ctx.forbidden_bound
    return _Snap(
        grid,
        offset if side == "outer" else close,
        offset + close * math.sqrt(2.0) if side == "inner" else 0.0,
        _SNAP_MARGIN * grid,
        ctx.window,
        1e-14 * (xmax - xmin) * (ymax - ymin),
    )


# --------------------------------------------------------------------------- convex clipping


def _clip(poly: FloatArray, count: IntArray, planes: FloatArray) -> tuple[FloatArray, IntArray]:
    """Clip convex polygons by half-planes ``w . x + o >= 0`` (Sutherland-Hodgman).

    ``poly`` (n, m, 2) with ``count`` (n,) vertices each, ``planes`` (n, k, 3) rows
    ``(w1, w2, o)``. Returns the clipped polygons (n, m + k, 2) and their counts; a
    count below 3 is an empty polygon.
    """
    n, m, _ = poly.shape
    k = planes.shape[1]
    cap = m + k
    out = np.zeros((n, cap, 2))
    out[:, :m] = poly
    cnt = count.astype(np.intp).copy()
    rows = np.arange(n)[:, None]
    slots = np.arange(cap)[None, :]
    for c in range(k):
        w = planes[:, c, :2]
        o = planes[:, c, 2]
        live = (cnt >= 3) & ~((w[:, 0] == 0.0) & (w[:, 1] == 0.0) & (o >= 0.0))
        if not live.any():
            continue
        idx = np.flatnonzero(live)
        P = out[idx]
        nc = cnt[idx]
        r = rows[: len(idx)]
        v = P[..., 0] * w[idx, None, 0] + P[..., 1] * w[idx, None, 1] + o[idx, None]
        valid = slots < nc[:, None]
        nxt = np.where(slots + 1 < nc[:, None], slots + 1, 0)
        Q = P[r, nxt]
        vq = v[r, nxt]
        inside = (v >= 0.0) & valid
        crosses = ((v >= 0.0) != (vq >= 0.0)) & valid
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(crosses, v / (v - vq), 0.0)
        cut = P + frac[..., None] * (Q - P)
        cand = np.stack([P, cut], axis=2).reshape(len(idx), 2 * cap, 2)
        keep = np.stack([inside, crosses], axis=2).reshape(len(idx), 2 * cap)
        order = np.argsort(~keep, axis=1, kind="stable")[:, :cap]
        out[idx] = np.take_along_axis(cand, order[..., None], axis=1)
        cnt[idx] = keep.sum(axis=1)
    return out, cnt


def _polygons_from(coords: FloatArray, count: IntArray, *, min_area: float) -> ObjectArray:
    """Shapely polygons from padded vertex arrays; EMPTY where degenerate."""
    out = np.full(len(count), EMPTY, dtype=object)
    ok = np.flatnonzero(count >= 3)
    if not len(ok):
        return out
    pts = coords[ok]
    c = count[ok]
    mask = np.arange(pts.shape[1])[None, :] < c[:, None]
    flat = pts[mask]
    indices = np.repeat(np.arange(len(ok)), c)
    # Shoelace area, to drop slivers without area before shapely sees them.
    nxt = np.where(
        np.arange(pts.shape[1])[None, :] + 1 < c[:, None], np.arange(pts.shape[1]) + 1, 0
    )
    xs, ys = pts[..., 0], pts[..., 1]
    area = 0.5 * np.abs(
        np.sum(
            np.where(
                mask, xs * np.take_along_axis(ys, nxt, 1) - np.take_along_axis(xs, nxt, 1) * ys, 0.0
            ),
            axis=1,
        )
    )
    polys = np.asarray(shapely.polygons(shapely.linearrings(flat, indices=indices)), dtype=object)
    good = area > min_area
    out[ok[good]] = polys[good]
    return out


def _rect_coords(rects: FloatArray) -> FloatArray:
    x0, y0, x1, y1 = rects.T
    return np.stack(
        [
            np.stack([x0, y0], -1),
            np.stack([x1, y0], -1),
            np.stack([x1, y1], -1),
            np.stack([x0, y1], -1),
        ],
        axis=1,
    )


# --------------------------------------------------------------------------- zero thickness


def _quadrants(window: tuple[float, float, float, float]) -> tuple[FloatArray, FloatArray]:
    """The window cut by the axes: rectangles (q, 4) and the sign of ``R1 r1`` in each (q,)."""
    xmin, ymin, xmax, ymax = window
    rects, signs = [], []
    for xs, sx in (((xmin, min(xmax, 0.0)), -1.0), ((max(xmin, 0.0), xmax), 1.0)):
        for ys, sy in (((ymin, min(ymax, 0.0)), -1.0), ((max(ymin, 0.0), ymax), 1.0)):
            if xs[1] > xs[0] and ys[1] > ys[0]:
                rects.append((xs[0], ys[0], xs[1], ys[1]))
                signs.append(sx * sy)
    return np.asarray(rects, float).reshape(-1, 4), np.asarray(signs, float)


def _eliminate(cons: FloatArray) -> FloatArray:
    """Fourier-Motzkin: the shadow on x of ``{(x, lambda): c lambda + w . x + o >= 0}``.

    ``cons`` (n, m, 4) rows ``(c, w1, w2, o)``. Returns half-planes (n, m + m^2, 3)
    ``w . x + o >= 0`` whose intersection is the projection (trivial rows ``(0, 0, 1)``
    fill the unused places).
    """
    c = cons[..., 0]
    wo = cons[..., 1:]
    trivial = np.array([0.0, 0.0, 1.0])
    pure = np.where((c == 0.0)[..., None], wo, trivial)
    lo = c > 0.0
    up = c < 0.0
    # Lower l, upper u: c_l (w_u x + o_u) - c_u (w_l x + o_l) >= 0.
    comb = c[:, :, None, None] * wo[:, None, :, :] - c[:, None, :, None] * wo[:, :, None, :]
    ok = lo[:, :, None] & up[:, None, :]
    comb = np.where(ok[..., None], comb, trivial)
    return np.concatenate([pure, comb.reshape(len(cons), -1, 3)], axis=1)


def _normalise_planes(planes: FloatArray, scale: float) -> FloatArray:
    """Scale each ``w . x + o >= 0`` to unit ``w``; constants become trivial or empty rows."""
    w = planes[..., :2]
    o = planes[..., 2]
    norm = np.hypot(w[..., 0], w[..., 1])
    const = norm * scale <= 1e-14 * np.abs(o)
    const |= norm == 0.0
    safe = np.where(const, 1.0, norm)
    out = planes / safe[..., None]
    # A constant row: everything (o >= 0) or nothing (a plane no point satisfies).
    fill = np.where((o >= 0.0)[..., None], [0.0, 0.0, 1.0], [1.0, 0.0, -np.inf])
    out = np.where(const[..., None], fill, out)
    return out


def _orientation_coefficients(
    ai: FloatArray, aj: FloatArray, pi: FloatArray, pj: FloatArray, M1: FloatArray, g: FloatArray
) -> FloatArray:
    """``V_k = W0 + lambda Wl + R1 WR + r1 Wr`` for k = 1..4: array (n, 4, 4, 3) of (W0, Wl, WR, Wr)."""
    h = aj - ai
    q = pj - pi
    aa = _cross(ai, aj)
    pp = _cross(pi, pj)
    V1 = [_cross(M1, h), _cross(g, h), -aa, _cross(pi, h)]
    V2 = [_cross(M1, q), _cross(g, q), -_cross(ai, q), pp]
    V3 = [-_cross(M1, h), -_cross(g, h), aa, -_cross(pj, h)]
    V4 = [-_cross(M1, q), -_cross(g, q), _cross(aj, q), -pp]
    return np.stack([np.stack(V, axis=1) for V in (V1, V2, V3, V4)], axis=1)


_PATTERNS = np.array([[1, 1, 1, 1], [1, 1, -1, -1], [-1, -1, 1, 1], [-1, -1, -1, -1]], float)
_TRIVIAL = np.array([0.0, 0.0, 1.0])
# Relative margin of the pre-filters: far above the rounding of an affine function
# evaluated at a corner of the window (a few ulps of the terms' magnitudes).
_ROUNDING = 1e-12


def _unit_planes(planes: FloatArray, scale: float) -> FloatArray:
    """As :func:`_normalise_planes`, but a constant row keeps its sign: ``(0, 0, sign o)``,
    so that negating the row negates its meaning."""
    w0, w1, o = planes[..., 0], planes[..., 1], planes[..., 2]
    norm = np.hypot(w0, w1)
    const = (norm * scale <= 1e-14 * np.abs(o)) | (norm == 0.0)
    out = planes / np.where(const, 1.0, norm)[..., None]
    fill = np.stack([np.zeros_like(o), np.zeros_like(o), np.sign(o)], axis=-1)
    return np.where(const[..., None], fill, out)


def _range_on_rect(
    planes: FloatArray, rect: FloatArray, scale: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The least and largest value of ``w . x + o`` on the rectangle (at its corners: an
    affine function), and a margin far above their rounding."""
    x0, y0, x1, y1 = rect
    w0, w1, o = planes[..., 0], planes[..., 1], planes[..., 2]
    ax, bx = w0 * x0, w0 * x1
    ay, by = w1 * y0, w1 * y1
    lo = np.minimum(ax, bx) + np.minimum(ay, by) + o
    hi = np.maximum(ax, bx) + np.maximum(ay, by) + o
    tol = _ROUNDING * (scale * (np.abs(w0) + np.abs(w1)) + np.abs(o))
    return lo, hi, tol


def _clip_rect(planes: FloatArray, rect: FloatArray, snap: _Snap) -> tuple[ObjectArray, IntArray]:
    """The rectangle clipped by each row's half-planes (m, k, 3): the polygons with area
    (:func:`_convex_polygons`, grown by ``snap.grow``) and their rows."""
    if not len(planes):
        return np.zeros(0, dtype=object), np.zeros(0, np.intp)
    # Trivial rows last, and cut off, to keep the clipping short.
    trivial = (planes[..., 0] == 0.0) & (planes[..., 1] == 0.0) & (planes[..., 2] >= 0.0)
    order = np.argsort(trivial, axis=1, kind="stable")
    planes = np.take_along_axis(planes, order[..., None], axis=1)
    kmax = int((~trivial).sum(axis=1).max(initial=0))
    planes = planes[:, : max(kmax, 1)]
    start = np.broadcast_to(_rect_coords(rect[None])[0], (len(planes), 4, 2))
    coords, count = _clip(start, np.full(len(planes), 4), planes)
    return _convex_polygons(coords, count, min_area=snap.min_area, grow=snap.grow)


_SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])


def _convex_polygons(
    coords: FloatArray, count: IntArray, *, min_area: float, grow: float
) -> tuple[ObjectArray, IntArray]:
    """Convex polygons from padded vertex arrays (n, m, 2), ``count`` (n,): those of area
    above ``min_area``, as the convex hulls of their vertices, and their rows.

    The clipped polygons are convex in exact arithmetic; rounding can leave two vertices
    an ulp apart in the wrong order (a spike, an invalid polygon that made GEOS's union
    raise). The hull is valid and within rounding of the exact polygon. With ``grow > 0``
    it is the hull of every vertex plus the corners of the square ``[-grow, grow]^2``: the
    Minkowski sum of the polygon and that square, which holds every point within ``grow``
    of it and no point farther than ``grow sqrt(2)``.
    """
    m = coords.shape[1]
    slots = np.arange(m)[None, :]
    mask = slots < count[:, None]
    nxt = np.where(slots + 1 < count[:, None], slots + 1, 0)
    xs, ys = coords[..., 0], coords[..., 1]
    cross = xs * np.take_along_axis(ys, nxt, 1) - np.take_along_axis(xs, nxt, 1) * ys
    area = 0.5 * np.abs(np.sum(np.where(mask, cross, 0.0), axis=1))
    ok = np.flatnonzero((count >= 3) & (area > min_area))
    if not len(ok):
        return np.zeros(0, dtype=object), np.zeros(0, np.intp)
    pts, c = coords[ok], count[ok]
    if grow > 0.0:
        pts = (pts[:, :, None, :] + grow * _SQUARE).reshape(len(ok), 4 * m, 2)
        c = 4 * c
    flat = pts[np.arange(pts.shape[1])[None, :] < c[:, None]]
    hull = shapely.convex_hull(shapely.multipoints(flat, indices=np.repeat(np.arange(len(ok)), c)))
    good = shapely.get_type_id(hull) == shapely.GeometryType.POLYGON
    return np.asarray(hull[good], dtype=object), ok[good]


def _coplanar_shadows(
    lin: FloatArray, bvec: FloatArray, sgn: FloatArray, rect: FloatArray, X: float, snap: _Snap
) -> tuple[ObjectArray, IntArray]:
    """Case ``b1 != 0``: the forbidden polygons in one quadrant, and the row of each.

    ``lin`` (n, 4, 4): the rows ``(c, w1, w2, o)`` of ``V_k . e`` in ``(lambda, R1, r1, 1)``;
    ``bvec`` (n, 4): ``(b1, b2, b3, b4)``; ``sgn`` (4, 4): the sign of each ``V_k . e`` in
    each pattern. Fourier-Motzkin with the coplanarity equation among the constraints
    reduces to substituting ``lambda_c(x) = -(b2 R1 + b3 r1 + b4) / b1`` in the others (every
    other pair of a lower and an upper bound is implied by these), times ``|b1| > 0``:
    ``|b1| (w . x + o) - c sign(b1) (b2 R1 + b3 r1 + b4) >= 0``, and ``0 <= lambda_c <= 1``.
    So a pattern is the rectangle cut by six half-planes, four of them ``+-S_k``.
    ``rect`` is the quadrant extended beyond the window (:class:`_Snap`).
    """
    b1 = bvec[:, 0]
    sb = np.sign(b1)
    beta = bvec[:, 1:]  # (b2, b3, b4)
    S = np.abs(b1)[:, None, None] * lin[..., 1:] - lin[..., :1] * (sb[:, None] * beta)[:, None]
    lam0 = -sb[:, None] * beta  # lambda_c >= 0
    lam1 = sb[:, None] * beta + np.abs(b1)[:, None] * _TRIVIAL  # lambda_c <= 1
    planes = _unit_planes(np.concatenate([S, lam0[:, None], lam1[:, None]], axis=1), X)
    lo, hi, tol = _range_on_rect(planes, rect, X)
    # Pre-filter, exact: a pattern's polygon lies in {x in rect : s_k S_k(x) >= 0} for each
    # k and in the strip 0 <= lambda_c <= 1. An affine function is largest on a rectangle at
    # a corner, so if s_k S_k, or a side of the strip, is below -tol at every corner (tol
    # is far above the rounding of these corner values), the polygon is empty for the very
    # coefficients the clipping would use: the row is dropped. Likewise a half-plane that
    # holds by more than tol at every corner contains the rectangle, and is left out.
    can_pos, can_neg = hi >= -tol, lo <= tol
    all_pos, all_neg = lo >= tol, hi <= -tol
    positive = sgn > 0.0  # (patterns, k)
    feasible = np.where(positive[None], can_pos[:, None, :4], can_neg[:, None, :4]).all(axis=-1)
    feasible &= (can_pos[:, 4] & can_pos[:, 5])[:, None]
    rn, pn = np.nonzero(feasible)
    if not len(rn):
        return np.zeros(0, dtype=object), np.zeros(0, np.intp)
    redundant = np.where(positive[pn], all_pos[rn, :4], all_neg[rn, :4])  # (m, 4)
    signed = sgn[pn, :, None] * planes[rn, :4]
    signed = np.where(redundant[..., None], _TRIVIAL, signed)
    strip = np.where(all_pos[rn, 4:, None], _TRIVIAL, planes[rn, 4:])
    polys, keep = _clip_rect(np.concatenate([signed, strip], axis=1), rect, snap)
    return polys, rn[keep]


def _fixed_plane_shadows(
    lin: FloatArray, sgn: FloatArray, rect: FloatArray, X: float, snap: _Snap
) -> tuple[ObjectArray, IntArray]:
    """Case all ``b = 0``, ``q`` not parallel to ``h`` (a fixed plane): as
    :func:`_coplanar_shadows`, with lambda eliminated from the four sign conditions and
    ``0 <= lambda <= 1`` by Fourier-Motzkin."""
    cons = sgn[None, :, :, None] * lin[:, None]  # (n, patterns, 4, 4)
    # Pre-filter, exact: each constraint c lambda + w . x + o >= 0 must hold somewhere on
    # rect x [0, 1], where it is at most max(c, 0) + its largest value at the corners.
    c = cons[..., 0]
    _, hi, tol = _range_on_rect(cons[..., 1:], rect, X)
    feasible = (hi + np.maximum(c, 0.0) >= -(tol + _ROUNDING * np.abs(c))).all(axis=-1)
    rn, pn = np.nonzero(feasible)
    if not len(rn):
        return np.zeros(0, dtype=object), np.zeros(0, np.intp)
    extra = np.broadcast_to(np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 1.0]]), (len(rn), 2, 4))
    allc = np.concatenate([cons[rn, pn], extra], axis=1)
    planes = _normalise_planes(_eliminate(allc), X)
    polys, keep = _clip_rect(planes, rect, snap)
    return polys, rn[keep]


def _crossing_pieces(
    ctx: Context, plist: tuple[Pair, ...], seg: _Segments, snap: _Snap | None = None
) -> tuple[ObjectArray, IntArray, IntArray]:
    """Forbidden polygons of links of no thickness: geometries, their pair and segment.

    The polygons are convex, valid, moved as ``snap`` says (default ``_snap(ctx)``), and
    extended beyond the window's edges by ``snap.margin``.
    """
    snap = _snap(ctx) if snap is None else snap
    a = base_directions(ctx.problem)
    S = len(seg.start)
    live = [k for k, p in enumerate(plist) if not p.shared]
    if not live or S == 0:
        return np.zeros(0, dtype=object), np.zeros(0, np.intp), np.zeros(0, np.intp)
    pk = np.repeat(np.asarray(live, np.intp), S)
    sk = np.tile(np.arange(S), len(live))
    li = np.array([p.i for p in plist], np.intp)[pk]
    lj = np.array([p.j for p in plist], np.intp)[pk]
    ai, aj = a[li], a[lj]
    pi, pj = seg.platform[sk, li], seg.platform[sk, lj]
    M1, g = seg.start[sk], seg.step[sk]
    h, q = aj - ai, pj - pi
    b1, b4 = _det(h, g, q), _det(h, M1, q)
    b2, b3 = -_det(h, ai, q), _det(h, pi, q)
    xmin, ymin, xmax, ymax = ctx.window
    X = max(abs(xmin), abs(xmax), abs(ymin), abs(ymax), 1e-300)
    nh, nq = np.linalg.norm(h, axis=1), np.linalg.norm(q, axis=1)
    ref = nh * nq * (np.linalg.norm(M1, axis=1) + np.linalg.norm(g, axis=1) + 2 * X)
    size = np.abs(b1) + np.abs(b4) + X * (np.abs(b2) + np.abs(b3))
    always = size <= _ZERO_B * ref
    trapezoid = always & (np.linalg.norm(_cross(h, q), axis=1) <= 1e-9 * nh * nq)
    fixed = always & ~trapezoid
    width = np.abs(b1) / np.maximum(np.hypot(b2, b3), 1e-300)
    case_a = (
        ~always
        & (np.abs(b1) > _THIN_STRIP * ref)
        & (width > _THIN_STRIP * ctx.window_polygon.length)
    )

    rects, signs = _quadrants(ctx.window)
    geoms: list[ObjectArray] = []
    pair_of: list[IntArray] = []
    seg_of: list[IntArray] = []

    # Trapezoids: whole quadrants where R1 r1 (h . q) < 0. (Not moved: their edges are the
    # axes, which snap rounding keeps where they are, and lines beyond the window.)
    kappa = _dot(h, q)
    for r, sigma in zip(rects, signs, strict=True):
        rows = np.flatnonzero(trapezoid & (sigma * kappa < 0.0))
        if len(rows):
            box = shapely.box(*snap.extend(r))
            geoms.append(np.full(len(rows), box, dtype=object))
            pair_of.append(pk[rows])
            seg_of.append(sk[rows])

    W = _orientation_coefficients(ai, aj, pi, pj, M1, g)  # (n, 4, 4, 3)
    bvec = np.stack([b1, b2, b3, b4], axis=1) / np.maximum(ref, 1e-300)[:, None]
    rows_all = np.flatnonzero(case_a | fixed)
    if len(rows_all) and len(rects):
        for r, sigma in zip(rects, signs, strict=True):
            rows = rows_all
            Wr = W[rows]
            e = _directions(Wr, bvec[rows], case_a[rows], h[rows], q[rows], r)
            Ve = np.einsum("nkci,ni->nkc", Wr, e)  # (n, 4, [W0, Wl, WR, Wr])
            # Rows (c, w1, w2, o) for lambda, R1, r1, 1.
            lin = np.stack([Ve[..., 1], Ve[..., 2], Ve[..., 3], Ve[..., 0]], axis=-1)  # (n, 4, 4)
            scale = np.maximum(np.max(np.abs(lin) * np.array([1.0, X, X, 1.0]), axis=-1), 1e-300)
            lin = lin / scale[..., None]
            # The sign of (V1.e, V2.e, V3.e, V4.e) in each pattern: sigma V1e V2e <= 0 and
            # sigma V3e V4e <= 0.
            sgn = _PATTERNS * np.array([1.0, -sigma, 1.0, -sigma])
            for coplanar in (True, False):
                sub = rows[case_a[rows] == coplanar]
                if not len(sub):
                    continue
                local = lin[case_a[rows] == coplanar]
                big = snap.extend(r)
                if coplanar:
                    polys, owner = _coplanar_shadows(local, bvec[sub], sgn, big, X, snap)
                else:
                    polys, owner = _fixed_plane_shadows(local, sgn, big, X, snap)
                geoms.append(polys)
                pair_of.append(pk[sub][owner])
                seg_of.append(sk[sub][owner])
    if not geoms:
        return np.zeros(0, dtype=object), np.zeros(0, np.intp), np.zeros(0, np.intp)
    return np.concatenate(geoms), np.concatenate(pair_of), np.concatenate(seg_of)


def _directions(
    W: FloatArray,
    bvec: FloatArray,
    case_a: BoolArray,
    h: FloatArray,
    q: FloatArray,
    rect: FloatArray,
) -> FloatArray:
    """The direction ``e`` of the sign test for each (pair, segment), in one quadrant.

    Case (a): the common plane's normal at a design of the coplanarity plane near the
    rectangle's centre (the largest of the four ``V_k`` there). Fixed plane: its normal.
    """
    n = len(W)
    x0, y0, x1, y1 = rect
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    beta = bvec[:, 1:3]
    bb = np.maximum(np.sum(beta**2, axis=1), 1e-300)
    # The point of b1 lambda + beta . x + b4 = 0 with lambda = 1/2 nearest the centre.
    off = (beta @ centre + bvec[:, 3] + 0.5 * bvec[:, 0]) / bb
    xbar = centre[None] - off[:, None] * beta
    inset = 0.49
    lo = centre - inset * np.array([x1 - x0, y1 - y0])
    hi = centre + inset * np.array([x1 - x0, y1 - y0])
    xbar = np.clip(xbar, lo, hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(
            bvec[:, 0] != 0.0,
            -(beta[:, 0] * xbar[:, 0] + beta[:, 1] * xbar[:, 1] + bvec[:, 3]) / bvec[:, 0],
            0.5,
        )
    V = (
        W[:, :, 0]
        + lam[:, None, None] * W[:, :, 1]
        + xbar[:, 0, None, None] * W[:, :, 2]
        + xbar[:, 1, None, None] * W[:, :, 3]
    )
    norms = np.linalg.norm(V, axis=-1)
    best = np.argmax(norms, axis=1)
    v = V[np.arange(n), best]
    nv = norms[np.arange(n), best]
    e = np.where(
        (nv > 0.0)[:, None], v / np.where(nv > 0.0, nv, 1.0)[:, None], np.array([0.0, 0.0, 1.0])
    )
    plane = _cross(h, q)
    pn = np.linalg.norm(plane, axis=1)
    e_fixed = plane / np.where(pn > 0.0, pn, 1.0)[:, None]
    return np.where(case_a[:, None], e, e_fixed)


# --------------------------------------------------------------------------- thick links


@dataclass(frozen=True)
class _Variants:
    """The link pairs whose clearance is measured, with the parameter ranges of each link."""

    pair: IntArray  # index into the pair list
    i: IntArray
    j: IntArray
    s0: FloatArray
    s1: FloatArray
    t0: FloatArray
    t1: FloatArray
    kappa: FloatArray  # bound on |L|_F^2, see the module docstring


def _variants(problem: Problem, plist: tuple[Pair, ...]) -> _Variants:
    a = base_directions(problem)
    b = platform_directions(problem)
    rows = []
    f = JOINT_FRACTION
    for k, p in enumerate(plist):
        if p.shared == "both":
            continue
        if p.shared == "base":
            ranges = [(f, 1.0, 0.0, 1.0), (0.0, 1.0, f, 1.0)]
        elif p.shared == "platform":
            ranges = [(0.0, 1.0 - f, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0 - f)]
        else:
            ranges = [(0.0, 1.0, 0.0, 1.0)]
        kappa = max(
            float(np.sum((a[p.i] - a[p.j]) ** 2)), float(np.sum((b[p.i] - b[p.j]) ** 2)), 2.0
        )
        for r in ranges:
            rows.append((k, p.i, p.j, *r, kappa))
    arr = np.asarray(rows, float).reshape(-1, 8)
    return _Variants(
        arr[:, 0].astype(np.intp),
        arr[:, 1].astype(np.intp),
        arr[:, 2].astype(np.intp),
        arr[:, 3],
        arr[:, 4],
        arr[:, 5],
        arr[:, 6],
        arr[:, 7],
    )


def _static_closest(
    P0: FloatArray, d1: FloatArray, Q0: FloatArray, d2: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Closest parameters ``(s, t)`` in [0, 1]^2 of ``P0 + s d1`` and ``Q0 + t d2`` (Ericson)."""
    r = P0 - Q0
    a, e = _dot(d1, d1), _dot(d2, d2)
    b, c, f = _dot(d1, d2), _dot(d1, r), _dot(d2, r)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-13 * a * e, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = np.where(e > 0.0, (b * s + f) / e, 0.0)
        s_low = np.where(a > 0.0, np.clip(-c / a, 0.0, 1.0), 0.0)
        s_high = np.where(a > 0.0, np.clip((b - c) / a, 0.0, 1.0), 0.0)
    s = np.where(t < 0.0, s_low, np.where(t > 1.0, s_high, s))
    t = np.clip(t, 0.0, 1.0)
    return np.nan_to_num(s), np.nan_to_num(t)


def _min_over_lambda(
    f0: FloatArray,
    ui0: FloatArray,
    uj0: FloatArray,
    g: FloatArray,
    s0: FloatArray,
    s1: FloatArray,
    t0: FloatArray,
    t1: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``min |f0 + s u_i - t u_j|^2`` over ``s in [s0, s1], t in [t0, t1], lambda in [0, 1]``.

    ``u_i = ui0 + lambda g``, ``u_j = uj0 + lambda g``; arrays (n, 3) and (n,). Returns the
    squared distance and the minimising ``(s, t, lambda)``, each (n,), by enumerating the
    faces of the box (module docstring); every candidate is an actual configuration,
    evaluated through the Gram matrix of ``(f0, ui0, uj0, g)``.
    """
    ff, fu, fv, fg = _dot(f0, f0), _dot(f0, ui0), _dot(f0, uj0), _dot(f0, g)
    uu, uv, ug = _dot(ui0, ui0), _dot(ui0, uj0), _dot(ui0, g)
    vv, vg, gg = _dot(uj0, uj0), _dot(uj0, g), _dot(g, g)
    best = np.full(len(f0), np.inf)
    bs, bt, bl = np.zeros(len(f0)), np.zeros(len(f0)), np.zeros(len(f0))

    def candidate(s: FloatArray, t: FloatArray, lam: FloatArray) -> None:
        nonlocal best, bs, bt, bl
        s = np.clip(s, s0, s1)
        t = np.clip(t, t0, t1)
        lam = np.clip(lam, 0.0, 1.0)
        w = lam * (s - t)
        val = (
            ff + s * s * uu + t * t * vv + w * w * gg
            + 2.0 * (s * fu - t * fv + w * fg - s * t * uv + s * w * ug - t * w * vg)
        )  # fmt: skip
        better = val < best
        best = np.where(better, val, best)
        bs = np.where(better, s, bs)
        bt = np.where(better, t, bt)
        bl = np.where(better, lam, bl)

    def safe(
        num: FloatArray, den: FloatArray, ok: BoolArray, fallback: FloatArray | float
    ) -> FloatArray:
        return np.where(ok, num / np.where(ok, den, 1.0), fallback)

    zero = np.zeros(len(f0))
    # lambda = 0 and 1: the static segment-segment distance (Ericson's clamping).
    for lam in (0.0, 1.0):
        aa = uu + 2 * lam * ug + lam * lam * gg  # |u_i|^2
        cc = vv + 2 * lam * vg + lam * lam * gg  # |u_j|^2
        bb = uv + lam * (ug + vg) + lam * lam * gg  # u_i . u_j
        fi, fj = fu + lam * fg, fv + lam * fg  # f0 . u_i, f0 . u_j
        ds, dt = s1 - s0, t1 - t0
        # P(s') = r + s' ds u_i, Q(t') = t' dt u_j with r = f0 + s0 u_i - t0 u_j.
        a = ds * ds * aa
        e = dt * dt * cc
        b = ds * dt * bb
        c = ds * (fi + s0 * aa - t0 * bb)  # d1 . r
        f = dt * (fj + s0 * bb - t0 * cc)  # d2 . r
        denom = a * e - b * b
        sp = np.clip(safe(b * f - c * e, denom, denom > 1e-13 * a * e, 0.0), 0.0, 1.0)
        tp = safe(b * sp + f, e, e > 0.0, 0.0)
        s_low = np.clip(safe(-c, a, a > 0.0, 0.0), 0.0, 1.0)
        s_high = np.clip(safe(b - c, a, a > 0.0, 0.0), 0.0, 1.0)
        sp = np.where(tp < 0.0, s_low, np.where(tp > 1.0, s_high, sp))
        tp = np.clip(tp, 0.0, 1.0)
        candidate(s0 + sp * ds, t0 + tp * dt, zero + lam)
    # Both ends fixed: a quadratic in lambda.
    for s in (s0, s1):
        for t in (t0, t1):
            w = s - t
            Fg = fg + s * ug - t * vg
            candidate(s, t, safe(-Fg, w * gg, w * w * gg > 0.0, 0.0))
    # One end fixed: a convex quadratic in (the other parameter, (s - t) lambda).
    for sb in (s0, s1):  # e1 = -u_j0, F = f0 + sb u_i0
        a11, a12 = vv, -vg
        r1, r2 = fv + sb * uv, -(fg + sb * ug)
        det = a11 * gg - a12 * a12
        ok = det > 1e-13 * a11 * gg
        t = np.clip(safe(r1 * gg - a12 * r2, det, ok, 0.0), t0, t1)
        mu = safe(a11 * r2 - a12 * r1, det, ok, 0.0)
        candidate(sb, t, safe(mu, sb - t, sb != t, 0.0))
    for tb in (t0, t1):  # e1 = u_i0, F = f0 - tb u_j0
        a11, a12 = uu, ug
        r1, r2 = -(fu - tb * uv), -(fg - tb * vg)
        det = a11 * gg - a12 * a12
        ok = det > 1e-13 * a11 * gg
        s = np.clip(safe(r1 * gg - a12 * r2, det, ok, 0.0), s0, s1)
        mu = safe(a11 * r2 - a12 * r1, det, ok, 0.0)
        candidate(s, tb, safe(mu, s - tb, s != tb, 0.0))
    # Interior: the lines' closest points at the critical lambdas of their distance.
    nu0 = _det(f0, ui0, uj0)
    nu1 = _det(f0, g, uj0 - ui0)
    q0 = uu * vv - uv * uv
    q1 = ug * (vv - uv) - (uv - uu) * vg
    q2 = gg * (vv - 2 * uv + uu) - (vg - ug) ** 2
    den_b = nu1 * q1 - nu0 * q2
    for lam_star in (
        safe(-nu0, nu1, nu1 != 0.0, 0.0),
        safe(nu0 * q1 - nu1 * q0, den_b, den_b != 0.0, 0.0),
    ):
        lam_c = np.clip(lam_star, 0.0, 1.0)
        a = uu + 2 * lam_c * ug + lam_c * lam_c * gg
        c = vv + 2 * lam_c * vg + lam_c * lam_c * gg
        b = uv + lam_c * (ug + vg) + lam_c * lam_c * gg
        d1, d2 = fu + lam_c * fg, fv + lam_c * fg
        den = a * c - b * b
        ok = den > 1e-13 * a * c
        candidate(safe(b * d2 - c * d1, den, ok, s0), safe(a * d2 - b * d1, den, ok, t0), lam_c)
    # The winner again from the vectors: the Gram form loses digits near contact.
    f = f0 + bs[:, None] * ui0 - bt[:, None] * uj0 + (bl * (bs - bt))[:, None] * g
    return _dot(f, f), bs, bt, bl


@dataclass(frozen=True)
class _ThickData:
    """What the quadtree evaluates: directions per variant and segment."""

    ai: FloatArray  # (V, 3)
    aj: FloatArray
    pi: FloatArray  # (V, S, 3)
    pj: FloatArray
    M1: FloatArray  # (S, 3)
    g: FloatArray
    var: _Variants

    def squared_clearance(
        self, v: IntArray, s: IntArray, R1: FloatArray, r1: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``G2`` of variant ``v`` on segment ``s`` at designs ``(R1, r1)``; and its minimiser (n, 3)."""
        n = len(v)
        if n > _CHUNK:  # cache-sized pieces: the arithmetic is memory bound
            D2 = np.empty(n)
            cfg = np.empty((n, 3))
            for k in range(0, n, _CHUNK):
                part = slice(k, k + _CHUNK)
                D2[part], cfg[part] = self.squared_clearance(v[part], s[part], R1[part], r1[part])
            return D2, cfg
        ai, aj = self.ai[v], self.aj[v]
        pi, pj = self.pi[v, s], self.pj[v, s]
        M1, g = self.M1[s], self.g[s]
        f0 = R1[:, None] * (ai - aj)
        ui0 = M1 + r1[:, None] * pi - R1[:, None] * ai
        uj0 = M1 + r1[:, None] * pj - R1[:, None] * aj
        var = self.var
        D2, ss, tt, lam = _min_over_lambda(
            f0, ui0, uj0, g, var.s0[v], var.s1[v], var.t0[v], var.t1[v]
        )
        return D2, np.stack([ss, tt, lam], axis=-1)

    def configuration_map(
        self, v: IntArray, s: IntArray, cfg: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``f(s, t, lambda; x) = L x + m`` for configurations (n, 3): ``L`` (n, 3, 2), ``m`` (n, 3)."""
        ss, tt, lam = cfg[:, 0, None], cfg[:, 1, None], cfg[:, 2, None]
        col1 = (1.0 - ss) * self.ai[v] - (1.0 - tt) * self.aj[v]
        col2 = ss * self.pi[v, s] - tt * self.pj[v, s]
        m = (ss - tt) * (self.M1[s] + lam * self.g[s])
        return np.stack([col1, col2], axis=-1), m


def clearance_tolerance(eps: float, window: tuple[float, float, float, float]) -> float:
    """The clearance tolerance ``tau`` of thick links, in length units.

    ``max(eps, THICK_RELATIVE_TOLERANCE * size)`` with ``size`` the window's larger side:
    a design classified wrongly by the thick-link polygons has a clearance within
    ``tau`` of the link diameter.

    >>> round(clearance_tolerance(1e-5, (0.0, 0.0, 60.0, 50.0)), 12)
    0.006
    """
    size = max(window[2] - window[0], window[3] - window[1])
    return max(float(eps), THICK_RELATIVE_TOLERANCE * size)


def _project_to_triangle(p: FloatArray, A: FloatArray, B: FloatArray, C: FloatArray) -> FloatArray:
    """The nearest point of triangle ABC to each point ``p`` (all (n, 2))."""

    def on_edge(P: FloatArray, Q: FloatArray) -> FloatArray:
        d = Q - P
        t = np.clip(np.sum((p - P) * d, axis=1) / np.sum(d * d, axis=1), 0.0, 1.0)
        return P + t[:, None] * d

    def side(P: FloatArray, Q: FloatArray) -> FloatArray:
        return (Q[:, 0] - P[:, 0]) * (p[:, 1] - P[:, 1]) - (Q[:, 1] - P[:, 1]) * (p[:, 0] - P[:, 0])

    s1, s2, s3 = side(A, B), side(B, C), side(C, A)
    inside = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
    cands = np.stack([on_edge(A, B), on_edge(B, C), on_edge(C, A)])
    dist = np.sum((cands - p[None]) ** 2, axis=-1)
    best = cands[np.argmin(dist, axis=0), np.arange(len(p))]
    return np.where(inside[:, None], p, best)


def _max_concave_on_triangle(
    H: FloatArray, b: FloatArray, c: FloatArray, P: FloatArray
) -> FloatArray:
    """``max u^T H u + b . u + c`` over the triangle ``P`` (n, 3, 2), for ``H`` (n, 2, 2) ``<= 0``."""

    def phi(u: FloatArray) -> FloatArray:
        return np.einsum("ni,nij,nj->n", u, H, u) + np.sum(b * u, axis=1) + c

    best = np.max(np.stack([phi(P[:, k]) for k in range(3)]), axis=0)
    for k in range(3):
        A, B = P[:, k], P[:, (k + 1) % 3]
        d = B - A
        a2 = np.einsum("ni,nij,nj->n", d, H, d)
        a1 = 2.0 * np.einsum("ni,nij,nj->n", A, H, d) + np.sum(b * d, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(a2 < 0.0, np.clip(-a1 / (2.0 * a2), 0.0, 1.0), 0.0)
        best = np.maximum(best, phi(A + tau[:, None] * d))
    # Interior critical point, where -H is positive definite.
    det = H[:, 0, 0] * H[:, 1, 1] - H[:, 0, 1] * H[:, 1, 0]
    pd = (H[:, 0, 0] < 0.0) & (det > 1e-300)
    if pd.any():
        inv = (
            np.stack(
                [np.stack([H[:, 1, 1], -H[:, 0, 1]], -1), np.stack([-H[:, 1, 0], H[:, 0, 0]], -1)],
                axis=1,
            )
            / np.where(pd, det, 1.0)[:, None, None]
        )
        u = -0.5 * np.einsum("nij,nj->ni", inv, b)
        inside = np.all(np.isclose(_project_to_triangle(u, P[:, 0], P[:, 1], P[:, 2]), u), axis=1)
        best = np.where(pd & inside, np.maximum(best, phi(u)), best)
    return best


def _unique_rows(keys: IntArray) -> tuple[IntArray, IntArray]:
    """``np.unique(keys, axis=0, return_inverse=True)`` for non-negative integer rows, faster."""
    span = keys.max(axis=0).astype(float) + 1.0
    if float(np.prod(span)) < 2.0**62:
        mult = np.cumprod(np.concatenate([[1], span[:0:-1].astype(np.int64)]))[::-1]
        code = keys.astype(np.int64) @ mult
        _, first, inverse = np.unique(code, return_index=True, return_inverse=True)
        return keys[first], inverse.reshape(-1)
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    return uniq, inverse.reshape(-1)


# Corners of a unit cell, counter-clockwise from (0, 0); its two triangles.
_CORNERS = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.intp)
_TRIANGLES = ((0, 1, 2), (0, 2, 3))


def _planes_through(P: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``v = alpha + beta . u`` through three points ``P`` (n, 3, 2) with values ``v`` (n, 3)."""
    M = np.stack([P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]], axis=1)
    rhs = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]], axis=1)
    beta = np.asarray(np.linalg.solve(M, rhs[..., None])[..., 0], dtype=float)
    alpha = np.asarray(v[:, 0] - np.sum(beta * P[:, 0], axis=1), dtype=float)
    return alpha, beta


def _cell_lower_bound(D2: FloatArray, kappa: FloatArray, h: FloatArray) -> FloatArray:
    """A lower bound of ``G2`` over each cell from its corner values (n, 4): concavity and Lipschitz."""
    local = (_CORNERS[None].astype(float) - 0.5) * h[:, None, None]  # (n, 4, 2)
    out = np.full(len(D2), np.inf)
    for tri in _TRIANGLES:
        P = local[:, list(tri)]
        alpha, beta = _planes_through(P, D2[:, list(tri)])
        star = -beta / (2.0 * kappa[:, None])
        u = _project_to_triangle(star, P[:, 0], P[:, 1], P[:, 2])
        val = alpha + np.sum(beta * u, axis=1) + kappa * np.sum(u * u, axis=1) - 0.5 * kappa * h**2
        out = np.minimum(out, val)
    lip = np.sqrt(np.maximum(D2.min(axis=1), 0.0)) - np.sqrt(kappa) * h / math.sqrt(2.0)
    return np.maximum(out, np.where(lip > 0.0, lip * lip, 0.0))


@dataclass(frozen=True)
class _Final:
    """Undecided cells kept at their own level (near kinks): what their polygons need."""

    variant: IntArray  # (n,)
    rect: FloatArray  # (n, 4)
    lower: FloatArray  # (n, 2, 4): per triangle, alpha, beta (2), kappa of the lower bound
    upper: FloatArray  # (n, 2, 3): per triangle, the upper bound's values at its corners
    h: FloatArray  # (n,)


def _cat_final(parts: list[_Final]) -> _Final:
    if not parts:
        return _Final(
            np.zeros(0, np.intp),
            np.zeros((0, 4)),
            np.zeros((0, 2, 4)),
            np.zeros((0, 2, 3)),
            np.zeros(0),
        )
    return _Final(
        *(
            np.concatenate([getattr(p, f) for p in parts])
            for f in ("variant", "rect", "lower", "upper", "h")
        )
    )


@dataclass(frozen=True)
class _Leaves:
    """The quadtree's result, every variant at once (see :func:`_quadtree`)."""

    band_level: int
    forbidden: IntArray  # (n, 4): variant, level, ix, iy of forbidden cells at levels <= band_level
    allowed: IntArray  # (n, 4): the same for allowed cells
    band: IntArray  # (n, 3): variant, ix, iy of the band cells (level band_level)
    band_values: FloatArray  # (n, 4): the clipped squared clearance H at their corners
    band_error: FloatArray  # (V,): per variant, the largest max_T (UB - LB) over band cells
    kink: IntArray  # (n, 3): variant, ix, iy of the cells (at band_level) refined further
    kink_forbidden: tuple[IntArray, FloatArray]  # variant, rect of forbidden cells inside them
    kink_final: _Final
    error: float  # a posteriori: the largest clearance error, in length units


def _quadtree(
    data: _ThickData,
    d: float,
    window: tuple[float, float, float, float],
    tau: float,
    segs: IntArray,
) -> _Leaves:
    """Classify the design plane for every variant of ``data``.

    Cells are refined level by level; a cell is forbidden when the upper bound of ``G2``
    over it is below ``d^2``, allowed when the lower bound is at least ``d^2``. Undecided
    cells are all refined to one *band level*, the first at which 97% of them meet the
    second-order criterion ``max (UB - LB) + kappa h^2 / 2 <= tau d``; there the boundary
    is drawn from the corner values (consistent between neighbours, so that the pieces
    form a coverage), and the few cells that miss the criterion (near kinks of ``G``) go
    on alone until they meet it or reach the deepest level.
    """
    var = data.var
    V = len(var.pair)
    xmin, ymin, xmax, ymax = window
    h0 = max(xmax - xmin, ymax - ymin) / _FIRST_CELLS
    nx = max(1, math.ceil((xmax - xmin) / h0 - 1e-9))
    ny = max(1, math.ceil((ymax - ymin) / h0 - 1e-9))
    d2 = d * d
    K = np.sqrt(var.kappa)
    # Below this size the first-order (Lipschitz) error alone is at most tau.
    h_min = tau / (4.0 * float(K.max(initial=2.0)))
    max_level = min(_MAX_LEVEL, max(0, math.ceil(math.log2(max(h0 / h_min, 1.0)))))

    gx, gy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    cell_v = np.repeat(np.arange(V), nx * ny)
    cell_x = np.tile(gx.ravel(), V)
    cell_y = np.tile(gy.ravel(), V)
    cs_cell = np.repeat(np.arange(len(cell_v)), len(segs))
    cs_seg = np.tile(segs, len(cell_v))

    forb: list[IntArray] = []
    allow: list[IntArray] = []
    kink_fv: list[IntArray] = []
    kink_fr: list[FloatArray] = []
    finals: list[_Final] = []
    band = np.zeros((0, 3), np.intp)
    band_values = np.zeros((0, 4))
    band_error = np.zeros(V)
    kink = np.zeros((0, 3), np.intp)
    band_level = -1
    worst = 0.0
    level = 0
    for level in range(max_level + 1):
        n_cells = len(cell_v)
        if n_cells == 0:
            break
        h = h0 / 2**level
        in_kink = band_level >= 0
        # Every (variant, segment, corner) once.
        vx = (cell_x[cs_cell, None] + _CORNERS[None, :, 0]).ravel()
        vy = (cell_y[cs_cell, None] + _CORNERS[None, :, 1]).ravel()
        cv = np.repeat(cell_v[cs_cell], 4)
        uniq, inverse = _unique_rows(np.stack([cv, np.repeat(cs_seg, 4), vx, vy], axis=1))
        D2u, cfgu = data.squared_clearance(
            uniq[:, 0], uniq[:, 1], xmin + uniq[:, 2] * h, ymin + uniq[:, 3] * h
        )
        D2 = D2u[inverse]  # (n_cs * 4,)
        # One value per grid vertex, the least over every segment evaluated there, with
        # its configuration. A segment below d2 at a vertex is active in every cell around
        # it, so neighbours agree wherever it matters; a value below a cell's own is still
        # a valid corner value for its lower bound, and any configuration an upper bound.
        vuniq, vinv = _unique_rows(np.stack([cv, vx, vy], axis=1))
        vmin = np.full(len(vuniq), np.inf)
        np.minimum.at(vmin, vinv, D2)
        varg = np.zeros(len(vuniq), np.intp)
        at_min = np.flatnonzero(D2 <= vmin[vinv])
        varg[vinv[at_min]] = inverse[at_min]
        first = np.zeros(n_cells, np.intp)
        first[cs_cell[::-1]] = np.arange(len(cs_cell))[::-1]
        corner_vertex = vinv.reshape(-1, 4)[first]  # (n_cells, 4)
        H = vmin[corner_vertex]
        corner_eval = varg[corner_vertex]  # index into uniq
        kap = var.kappa[cell_v]
        cell_lb = _cell_lower_bound(H, kap, np.full(n_cells, h))
        corner_xy = np.stack(
            [
                xmin + (cell_x[:, None] + _CORNERS[None, :, 0]) * h,
                ymin + (cell_y[:, None] + _CORNERS[None, :, 1]) * h,
            ],
            axis=-1,
        )  # (n_cells, 4, 2)
        cell_ub = np.full(n_cells, np.inf)
        Ls, ms = [], []
        for k in range(4):
            e = corner_eval[:, k]
            L, m = data.configuration_map(uniq[e, 0], uniq[e, 1], cfgu[e])
            f = np.einsum("nij,ncj->nci", L, corner_xy) + m[:, None, :]
            cell_ub = np.minimum(cell_ub, np.sum(f * f, axis=-1).max(axis=1))
            Ls.append(L)
            ms.append(m)
        forbidden = cell_ub < d2
        allowed = cell_lb >= d2
        undecided = ~forbidden & ~allowed
        rect = np.stack(
            [
                xmin + cell_x * h,
                ymin + cell_y * h,
                xmin + (cell_x + 1) * h,
                ymin + (cell_y + 1) * h,
            ],
            axis=1,
        )
        ids = np.stack([cell_v, np.full(n_cells, level), cell_x, cell_y], axis=1)
        if in_kink:
            kink_fv.append(cell_v[forbidden])
            kink_fr.append(rect[forbidden])
        else:
            forb.append(ids[forbidden])
            allow.append(ids[allowed])
        split = np.zeros(n_cells, bool)
        und = np.flatnonzero(undecided)
        last = level == max_level
        # The criterion needs kappa h^2 / 2 <= tau d: no use trying before.
        if len(und) and (last or in_kink or 0.5 * float(var.kappa.min()) * h * h <= tau * d):
            err, lower, upper = _second_order(
                H[und], [L[und] for L in Ls], [m[und] for m in ms], rect[und], kap[und], h
            )
            kap_u = kap[und]
            total = err + 0.5 * kap_u * h * h
            passes = total <= tau * d
            if not in_kink:
                if passes.mean() >= _PASS_FRACTION or last:
                    band_level = level
                    good, bad = und[passes], und[~passes]
                    band = np.stack([cell_v[good], cell_x[good], cell_y[good]], axis=1)
                    band_values = H[good]
                    np.maximum.at(band_error, cell_v[good], err[passes])
                    if len(good):
                        worst = max(worst, float(total[passes].max()) / d)
                    kink = np.stack([cell_v[bad], cell_x[bad], cell_y[bad]], axis=1)
                    if last and len(bad):
                        sel = ~passes
                        finals.append(
                            _Final(
                                cell_v[bad], rect[bad], lower[sel], upper[sel], np.full(len(bad), h)
                            )
                        )
                        worst = max(worst, float(total[sel].max()) / d)
                    elif len(bad):
                        split[bad] = True
                else:
                    split[und] = True
            else:
                final = passes | last
                if final.any():
                    f_idx = und[final]
                    finals.append(
                        _Final(
                            cell_v[f_idx],
                            rect[f_idx],
                            lower[final],
                            upper[final],
                            np.full(len(f_idx), h),
                        )
                    )
                    worst = max(worst, float(total[final].max()) / d)
                split[und[~final]] = True
        elif len(und):
            split[und] = True
        if not split.any():
            break
        # Children keep the segments that may bring the clearance below d in the cell.
        sp_cs = np.flatnonzero(split[cs_cell])
        lb_cs = _cell_lower_bound(
            D2.reshape(-1, 4)[sp_cs], var.kappa[cell_v[cs_cell[sp_cs]]], np.full(len(sp_cs), h)
        )
        par_cs = sp_cs[lb_cs < d2]
        new_id = np.full(n_cells, -1, np.intp)
        parents = np.flatnonzero(split)
        new_id[parents] = np.arange(len(parents))
        cell_v = np.repeat(cell_v[parents], 4)
        cell_x = (2 * cell_x[parents, None] + _CORNERS[None, :, 0]).ravel()
        cell_y = (2 * cell_y[parents, None] + _CORNERS[None, :, 1]).ravel()
        cs_cell = (4 * new_id[cs_cell[par_cs], None] + np.arange(4)[None]).ravel()
        cs_seg = np.repeat(cs_seg[par_cs], 4)
        has = np.zeros(len(cell_v), bool)
        has[cs_cell] = True
        if not has.all():  # children without a segment left are allowed
            if band_level < 0:
                allow.append(
                    np.stack(
                        [
                            cell_v[~has],
                            np.full(int((~has).sum()), level + 1),
                            cell_x[~has],
                            cell_y[~has],
                        ],
                        axis=1,
                    )
                )
            remap = np.full(len(cell_v), -1, np.intp)
            remap[has] = np.arange(int(has.sum()))
            cs_cell = remap[cs_cell]
            cell_v, cell_x, cell_y = cell_v[has], cell_x[has], cell_y[has]
    if band_level < 0:
        band_level = level

    def cat(parts: list[IntArray], width: int) -> IntArray:
        return np.concatenate(parts) if parts else np.zeros((0, width), np.intp)

    return _Leaves(
        band_level,
        cat(forb, 4),
        cat(allow, 4),
        band,
        band_values,
        band_error,
        kink,
        (
            np.concatenate(kink_fv) if kink_fv else np.zeros(0, np.intp),
            np.concatenate(kink_fr) if kink_fr else np.zeros((0, 4)),
        ),
        _cat_final(finals),
        worst,
    )


def _second_order(
    H: FloatArray,
    Ls: list[FloatArray],
    ms: list[FloatArray],
    rect: FloatArray,
    kappa: FloatArray,
    h: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Pointwise bounds on undecided cells, from their corner values ``H`` (n, 4).

    On each triangle ``T`` of a cell: ``LB(x) = alpha + beta . u + kappa |u|^2 - kappa h^2 / 2``
    (``u`` from the cell's centre) and ``UB(x) = |L x + m|^2`` for the configuration of its
    corner of least value (``Ls``, ``ms``: per corner). Returns ``max_T (UB - LB)`` (n,), the
    lower-bound data (n, 2, 4) and the upper bound's corner values (n, 2, 3).
    """
    n = len(H)
    centre = np.stack([(rect[:, 0] + rect[:, 2]) / 2, (rect[:, 1] + rect[:, 3]) / 2], axis=1)
    local = np.broadcast_to((_CORNERS[None].astype(float) - 0.5) * h, (n, 4, 2))
    err = np.zeros(n)
    lower = np.zeros((n, 2, 4))
    upper = np.zeros((n, 2, 3))
    rows = np.arange(n)
    for ti, tri in enumerate(_TRIANGLES):
        P = local[:, list(tri)]
        alpha, beta = _planes_through(P, H[:, list(tri)])
        lower[:, ti] = np.concatenate([alpha[:, None], beta, kappa[:, None]], axis=1)
        pick = np.asarray(tri)[np.argmin(H[:, list(tri)], axis=1)]
        L = np.stack(Ls, axis=1)[rows, pick]
        m = np.stack(ms, axis=1)[rows, pick] + np.einsum(
            "nij,nj->ni", L, centre
        )  # local coordinates
        A = np.einsum("nki,nkj->nij", L, L)
        bb = 2.0 * np.einsum("nki,nk->ni", L, m)
        Hm = A - kappa[:, None, None] * np.eye(2)
        c0 = np.sum(m * m, axis=1) - alpha + 0.5 * kappa * h * h
        gap = _max_concave_on_triangle(Hm, bb - beta, c0, P)
        f = np.einsum("nij,ncj->nci", L, P) + m[:, None, :]
        upper[:, ti] = np.sum(f * f, axis=-1)
        err = np.maximum(err, np.maximum(gap, 0.0))
    return err, lower, upper


def _final_polygons(b: _Final, d: float, side: str) -> tuple[IntArray, ObjectArray]:
    """The forbidden part of each kink cell: from outside (``side="outer"``) or inside."""
    n = len(b.variant)
    if n == 0:
        return np.zeros(0, np.intp), np.zeros(0, dtype=object)
    d2 = d * d
    corners = _rect_coords(b.rect)  # (n, 4, 2)
    centre = corners.mean(axis=1)
    out = []
    for ti, tri in enumerate(_TRIANGLES):
        P = corners[:, list(tri)]
        if side == "outer":
            # LB < d2 lies inside every tangent half-plane of the convex LB.
            alpha, beta, kappa = b.lower[:, ti, 0], b.lower[:, ti, 1:3], b.lower[:, ti, 3]
            pts = np.concatenate(
                [P, (P + np.roll(P, -1, axis=1)) / 2, P.mean(axis=1, keepdims=True)], axis=1
            )
            u = pts - centre[:, None]
            val = (
                alpha[:, None]
                + np.sum(beta[:, None] * u, axis=-1)
                + kappa[:, None] * np.sum(u * u, axis=-1)
                - 0.5 * kappa[:, None] * b.h[:, None] ** 2
            )
            grad = beta[:, None] + 2.0 * kappa[:, None, None] * u
            o = d2 - val + np.sum(grad * pts, axis=-1)
            planes = np.concatenate([-grad, o[..., None]], axis=-1)
        else:
            # The chord interpolant of the convex UB is above it: its sublevel set is inside.
            alpha, beta = _planes_through(P, b.upper[:, ti])
            planes = np.concatenate([-beta, (d2 - alpha)[:, None]], axis=1)[:, None, :]
        planes = _normalise_planes(planes, float(np.max(np.abs(b.rect), initial=1.0)))
        coords, count = _clip(P, np.full(n, 3), planes)
        out.append(_polygons_from(coords, count, min_area=0.0))
    return np.tile(b.variant, 2), np.concatenate(out)


def _grid_boxes(
    cells: IntArray, band_level: int, origin: tuple[float, float], hb: float
) -> ObjectArray:
    """Cells ``(variant, level, ix, iy)`` as polygons with a vertex at every band-level grid
    point of their edges, so that they match the band's pieces exactly."""
    if len(cells) == 0:
        return np.zeros(0, dtype=object)
    m = (2 ** (band_level - cells[:, 1])).astype(np.int64)
    i0 = cells[:, 2].astype(np.int64) * m
    j0 = cells[:, 3].astype(np.int64) * m
    counts = 4 * m
    idx = np.repeat(np.arange(len(cells)), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    k = np.arange(int(counts.sum())) - np.repeat(start, counts)
    mm = m[idx]
    side = k // mm
    t = k % mm
    ix = i0[idx] + np.select([side == 0, side == 1, side == 2], [t, mm, mm - t], 0)
    iy = j0[idx] + np.select([side == 0, side == 1, side == 2], [0, t, mm], mm - t)
    xy = np.stack([origin[0] + ix * hb, origin[1] + iy * hb], axis=1)
    return np.asarray(shapely.polygons(shapely.linearrings(xy, indices=idx)), dtype=object)


def _band_pieces(
    band: IntArray, values: FloatArray, inclusive: bool, origin: tuple[float, float], hb: float
) -> tuple[IntArray, ObjectArray]:
    """Marching triangles: where the linear interpolant of ``values`` (n, 4) at the band
    cells' corners is negative (``<= 0`` if ``inclusive``), two triangles a cell.

    Edge crossings are computed from the edge's ends in a fixed order, so neighbouring
    pieces share their vertices exactly.
    """
    n = len(band)
    if n == 0:
        return np.zeros(0, np.intp), np.zeros(0, dtype=object)
    ci = band[:, 1, None] + _CORNERS[None, :, 0]
    cj = band[:, 2, None] + _CORNERS[None, :, 1]
    polys, owners = [], []
    for tri in _TRIANGLES:
        Ii = ci[:, list(tri)]
        Jj = cj[:, list(tri)]
        w = values[:, list(tri)]
        inside = w <= 0.0 if inclusive else w < 0.0
        pts = []
        keep = []
        for k in range(3):
            a, b = k, (k + 1) % 3
            pts.append(np.stack([origin[0] + Ii[:, a] * hb, origin[1] + Jj[:, a] * hb], axis=1))
            keep.append(inside[:, a])
            # Canonical order of the edge's ends: the smaller (i, j) first.
            first_a = (Ii[:, a] < Ii[:, b]) | ((Ii[:, a] == Ii[:, b]) & (Jj[:, a] < Jj[:, b]))
            P_i = np.where(first_a, Ii[:, a], Ii[:, b])
            P_j = np.where(first_a, Jj[:, a], Jj[:, b])
            Q_i = np.where(first_a, Ii[:, b], Ii[:, a])
            Q_j = np.where(first_a, Jj[:, b], Jj[:, a])
            wp = np.where(first_a, w[:, a], w[:, b])
            wq = np.where(first_a, w[:, b], w[:, a])
            crosses = inside[:, a] != inside[:, b]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(crosses, wp / (wp - wq), 0.0)
            px, py = origin[0] + P_i * hb, origin[1] + P_j * hb
            qx, qy = origin[0] + Q_i * hb, origin[1] + Q_j * hb
            pts.append(np.stack([px + t * (qx - px), py + t * (qy - py)], axis=1))
            keep.append(crosses)
        P = np.stack(pts, axis=1)  # (n, 6, 2)
        M = np.stack(keep, axis=1)
        count = M.sum(axis=1)
        order = np.argsort(~M, axis=1, kind="stable")
        P = np.take_along_axis(P, order[..., None], axis=1)
        ok = np.flatnonzero(count >= 3)
        out = np.full(n, EMPTY, dtype=object)
        if len(ok):
            c = count[ok]
            mask = np.arange(6)[None, :] < c[:, None]
            flat = P[ok][mask]
            out[ok] = shapely.polygons(
                shapely.linearrings(flat, indices=np.repeat(np.arange(len(ok)), c))
            )
        polys.append(out)
        owners.append(band[:, 0])
    return np.concatenate(owners), np.concatenate(polys)


def _thick_regions(
    ctx: Context, plist: tuple[Pair, ...], seg: _Segments, d: float, segs: IntArray | None = None
) -> tuple[list[shapely.Geometry], float]:
    """The forbidden set of every pair for cylinders of diameter ``d``; and the clearance error."""
    var = _variants(ctx.problem, plist)
    out: list[shapely.Geometry] = [EMPTY] * len(plist)
    if len(var.pair) == 0 or len(seg.start) == 0:
        return out, 0.0
    a = base_directions(ctx.problem)
    data = _ThickData(
        a[var.i], a[var.j], seg.platform[:, var.i].swapaxes(0, 1), seg.platform[:, var.j].swapaxes(0, 1),
        seg.start, seg.step, var,
    )  # fmt: skip
    segs = np.arange(len(seg.start)) if segs is None else segs
    tau = clearance_tolerance(ctx.eps, ctx.window)
    leaves = _quadtree(data, d, ctx.window, tau, segs)
    xmin, ymin, xmax, ymax = ctx.window
    h0 = max(xmax - xmin, ymax - ymin) / _FIRST_CELLS
    hb = h0 / 2**leaves.band_level
    origin = (xmin, ymin)
    d2 = d * d
    # "plain" is the conservative side: undecided designs count as interfering.
    conservative = ctx.forbidden_bound != "inner"
    bv = leaves.band[:, 0]
    if conservative:
        boxes = leaves.forbidden
        values = leaves.band_values - 0.5 * var.kappa[bv, None] * hb * hb - d2
        pv, pieces = _band_pieces(leaves.band, values, False, origin, hb)
        fv, fpolys = _final_polygons(leaves.kink_final, d, "outer")
    else:
        boxes = leaves.allowed
        values = d2 - (leaves.band_values + leaves.band_error[bv, None])
        pv, pieces = _band_pieces(leaves.band, values, True, origin, hb)
        fv, fpolys = _final_polygons(leaves.kink_final, d, "inner")
    box_polys = _grid_boxes(boxes, leaves.band_level, origin, hb)
    kfv, kfr = leaves.kink_forbidden
    kink_boxes = np.asarray(shapely.box(*kfr.T), dtype=object).reshape(-1)
    win = ctx.window_polygon
    # The unions are hexdesign.overlay's: floating, checked, snap-rounded on a failure.
    scale = overlay.scale_of(ctx.window)
    for v in range(len(var.pair)):
        cover = np.concatenate([box_polys[boxes[:, 0] == v], pieces[pv == v]])
        cover = cover[~shapely.is_empty(cover)]
        main = shapely.coverage_union_all(cover) if len(cover) else EMPTY
        extra = np.concatenate([kink_boxes[kfv == v], fpolys[fv == v]])
        extra = extra[~shapely.is_empty(extra)]
        if conservative:
            geom = overlay.union_all([main, *extra], scale=scale) if len(extra) else main
        else:
            kinks = leaves.kink[leaves.kink[:, 0] == v]
            rects = np.stack(
                [
                    xmin + kinks[:, 1] * hb,
                    ymin + kinks[:, 2] * hb,
                    xmin + (kinks[:, 1] + 1) * hb,
                    ymin + (kinks[:, 2] + 1) * hb,
                ],
                axis=1,
            )
            kink_area = (
                overlay.union_all(np.atleast_1d(shapely.box(*rects.T)), scale=scale)
                if len(rects)
                else EMPTY
            )
            geom = shapely.difference(shapely.difference(win, main), kink_area)
            if len(extra):
                geom = overlay.union_all([geom, *extra], scale=scale)
        geom = polygonal(shapely.intersection(geom, win))
        k = int(var.pair[v])
        out[k] = overlay.union_all([out[k], geom], scale=scale) if not out[k].is_empty else geom
    return out, leaves.error


# --------------------------------------------------------------------------- the kind


def pair_regions(ctx: Context, *, trajectory: int | None = None) -> list[shapely.Geometry]:
    """The forbidden set of every pair of :func:`pairs` (designs where the two links interfere).

    ``trajectory`` restricts the trajectories to one (0-based). The sets are clipped to
    the window and follow ``ctx.forbidden_bound``.
    """
    out, snap = _pair_sets(ctx, trajectory)
    if snap is None:
        return out
    win = ctx.window_polygon
    return [snap.finish(g, win) for g in out]


def _pair_sets(
    ctx: Context, trajectory: int | None = None
) -> tuple[list[shapely.Geometry], _Snap | None]:
    """As :func:`pair_regions`; links of no thickness: the snapped unions before
    :meth:`_Snap.finish` (reaching beyond the window's edges), and the :class:`_Snap`."""
    problem = ctx.problem
    assert problem.interference is not None
    plist = pairs(problem)
    seg = _segments(ctx)
    chosen = (
        np.arange(len(seg.start))
        if trajectory is None
        else np.flatnonzero(seg.trajectory == trajectory)
    )
    d = float(problem.interference.link_diameter)
    snap: _Snap | None = None
    if d > 0.0:
        out, _ = _thick_regions(ctx, plist, seg, d, chosen)
        whole = ctx.window_polygon
    else:
        snap = _snap(ctx)
        geoms, pk, sk = _crossing_pieces(ctx, plist, seg, snap)
        keep = np.isin(sk, chosen)
        geoms, pk = geoms[keep], pk[keep]
        out = []
        for k in range(len(plist)):
            mine = geoms[pk == k]
            out.append(
                polygonal(shapely.union_all(mine, grid_size=snap.grid)) if len(mine) else EMPTY
            )
        whole = shapely.box(*snap.extend(ctx.window))
    for k, p in enumerate(plist):
        if p.shared == "both":
            out[k] = whole
    return out, snap


def compute(ctx: Context) -> KindRegion:
    """The allowed set of every leg: the window minus the designs where its link meets another."""
    plist = pairs(ctx.problem)
    raw, snap = _pair_sets(ctx)
    n_legs = len(ctx.problem.legs)
    win = ctx.window_polygon
    legs: list[shapely.Geometry] = []
    for leg in range(n_legs):
        mine = [g for p, g in zip(plist, raw, strict=True) if leg in (p.i, p.j) and not g.is_empty]
        if not mine:
            legs.append(win)
            continue
        arr = np.asarray(mine, dtype=object)
        if snap is None:
            # Thick links: the robust union of hexdesign.overlay (see snap_displacement).
            forbidden = overlay.union_all(mine, scale=overlay.scale_of(ctx.window))
        else:
            # Links of no thickness: a snapped union too (see _Snap) of sets that reach
            # beyond the window, which the difference then cuts far from their edges.
            forbidden = snap.finish(shapely.union_all(arr, grid_size=snap.grid), None)
        legs.append(polygonal(shapely.difference(win, forbidden)))
    per_pair = raw if snap is None else [snap.finish(g, win) for g in raw]
    why = tuple(
        _why_empty(ctx, k, plist, per_pair) if legs[k].is_empty else "" for k in range(n_legs)
    )
    return KindRegion(KIND, tuple(legs), why, ctx.window, FEATURE)


def _why_empty(
    ctx: Context, leg: int, plist: tuple[Pair, ...], per_pair: list[shapely.Geometry]
) -> str:
    """Name the pair and the trajectory that leave leg ``leg`` no design."""
    problem = ctx.problem
    win = ctx.window_polygon
    full = 0.999999 * win.area
    mine = [(p, g) for p, g in zip(plist, per_pair, strict=True) if leg in (p.i, p.j)]
    for p, _ in mine:
        if p.shared == "both":
            return f"leg {leg + 1}: {p.label} coincide (same alpha and beta) and interfere for every design"
    for p, g in sorted(mine, key=lambda pg: -pg[1].area):
        if g.area < full:
            continue
        for t in range(len(problem.trajectories)):
            single = pair_regions(ctx, trajectory=t)[plist.index(p)]
            if single.area >= full:
                return (
                    f"leg {leg + 1}: {p.label} interfere on {label_trajectory(problem, t)} "
                    "for every design in the window"
                )
        return f"leg {leg + 1}: {p.label} interfere for every design in the window (over all trajectories)"
    others = " and ".join(
        str(p.j + 1 if p.i == leg else p.i + 1) for p, g in mine if not g.is_empty
    )
    return f"leg {leg + 1}: its interference with legs {others} together leaves no design in the window"
