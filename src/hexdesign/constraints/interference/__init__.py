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
its largest eigenvalue is at most ``kappa``, the largest over the corners of the
``(s, t)`` box and over the segments (the spectral norm of ``L`` is a convex function
of ``(s, t)``, largest at a corner; ``kappa`` is at most the Frobenius bound
``max(|a_i - a_j|^2, |b_i - b_j|^2, 2)``). Hence ``G2(x) - kappa |x - c|^2`` is a minimum of
concave functions, concave, and on each half (triangle) of a square cell of side ``h``

* ``LB(x) = ell(x) + kappa |x - c|^2 - kappa h^2 / 2 <= G2(x)``, ``ell`` the linear
  interpolant of ``G2`` at the corners (exact at the corners; ``c`` the cell's centre);
* ``G2(x) <= UB(x) = |f_k(x)|^2`` for the minimising configuration ``f_k`` of a corner.

``UB - LB`` is a concave quadratic on the triangle, maximised in closed form, and of
second order in ``h``. A quadtree over the window marks a cell forbidden when the
maximum of ``UB`` over it (at a corner: ``UB`` is convex) is below ``d^2``, allowed when
the minimum of ``LB`` is at least ``d^2``, and refines the others until the gap ``e``
between the polygons' lower and upper bounds of ``G2`` is at most
``e_max = tau (2 d - tau)`` (:func:`~hexdesign.constraints.interference.thick.gap_budget`).
For a design ``x`` that the final polygons classify wrongly, ``low(x) < d^2 <= up(x)``
with ``low <= G2 <= up`` and ``up - low <= e``: if ``G >= d``, ``G - d <= e / (2 d)``;
if ``G < d``, ``G^2 >= d^2 - e`` and ``d - G <= d - sqrt(d^2 - e_max) = tau``. Its true
clearance is within ``tau`` (:func:`clearance_tolerance`) of the link diameter. On a
cell kept with its own bounds (near kinks) ``e = max (UB - LB) + kappa h^2 / 2``, the
second term the polygons' straight edges (tangents of ``LB`` from outside, chords of
``UB`` from inside, one or the other at a design). ``G`` is also
``sqrt(kappa)``-Lipschitz in ``(R1, r1)``, which makes the first-order gap, and so the
criterion, hold below a computable cell size: the refinement ends.

The undecided cells are all refined to one *band level* (the first at which 97% of them
meet the band's criterion; the rest, near kinks of ``G`` where the minimiser jumps, go
deeper on their own). On the band, each grid vertex carries one value of ``G2`` (the
least over every segment evaluated there), ``ell`` is its linear interpolant on each
triangle, and the boundary is drawn by marching triangles on the shifted values
``G2 - kappa h^2 / 2`` (``ell - kappa h^2 / 2 <= LB``: a linear lower bound, for the
forbidden set from outside) or ``G2 + E`` (a linear upper bound, for the forbidden set
from inside: ``UB - ell`` is convex, so at most its largest corner value on the
triangle, or the largest Bernstein coefficient of the blend of the three corners'
configurations with the barycentric coordinates, whichever is less; ``E`` is the largest
such excess over the band's cells). The gap is
``e = E + kappa h^2 / 2``: ``UB - ell`` is ``0`` at the corner whose configuration
``UB`` uses and of second order at the others, so this is about half the cell's
``max (UB - LB) + kappa h^2 / 2`` (docs/performance.md, "Thick links"). Edge crossings
are computed from the edge's ends in a fixed order. Neighbouring pieces and the leaf boxes
(given a vertex wherever a corner of another box or of a band cell lies on one of their
edges) then share their vertices exactly, and the forbidden set of a pair is one fast
coverage union. A piece never has a crossing on an edge it shares with a box of the
union: on a forbidden box ``G2 < d^2``, so the shifted values ``G2 - kappa h^2 / 2 - d^2``
are negative at its band vertices; on an allowed box (the inner side's union, of allowed
designs) ``G2 >= d^2`` and ``d^2 - G2 - E <= 0`` there.

*The centred band.* When the band of two triangles a cell misses the criterion at a level,
the undecided cells are also tried split at their centres into four triangles (two
corners and the centre, ``G2`` evaluated at the centre as at a vertex, the least over
the cell's segments). The circumcentre of such a triangle is the midpoint of the cell's
edge and its circumradius ``h / 2``, so ``G2 - kappa |x - m|^2`` concave gives
``LB = ell - kappa h^2 / 4 + kappa |x - m|^2``: the shift and the gap's second term are
``kappa h^2 / 4`` instead of ``kappa h^2 / 2``, and ``E`` is taken over the four triangles
with the three configurations of each (the centre's included). If 97% of the cells pass
that criterion, the band is at this level, every band cell centred (one shift for the
whole band, so that neighbours agree on their common edges, whose crossings depend only
on the corners): one evaluation more per band cell for a band one level coarser. The
centre is a vertex of the half-cell grid, so the pieces' vertices (on that grid) still
match the boxes' and the neighbours' exactly.

Each link pair (each *variant*: pairs sharing a joint have two) has a quadtree of its
own, with its own band level; the quadtrees of a call are kept for the next call with
the same inputs (``region --bounds`` computes the plain, inner and outer sets from one).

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

import numpy as np
import shapely

from hexdesign.constraints import Context, KindRegion, label_trajectory
from hexdesign.constraints.interference.common import (
    FEATURE,
    KIND,
    THICK_RELATIVE_TOLERANCE,
    Pair,
    Snap,
    applies,
    make_snap,
    pairs,
    segments_of,
    snap_displacement,
)
from hexdesign.constraints.interference.exact import crossing_pieces
from hexdesign.constraints.interference.thick import clearance_tolerance, thick_regions
from hexdesign.model.problem import JOINT_FRACTION
from hexdesign.sets import overlay
from hexdesign.sets.planar import EMPTY, polygonal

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
) -> tuple[list[shapely.Geometry], Snap | None]:
    """As :func:`pair_regions`; links of no thickness: the snapped unions before
    :meth:`Snap.finish` (reaching beyond the window's edges), and the :class:`Snap`."""
    problem = ctx.problem
    assert problem.interference is not None
    plist = pairs(problem)
    seg = segments_of(ctx)
    chosen = (
        np.arange(len(seg.start))
        if trajectory is None
        else np.flatnonzero(seg.trajectory == trajectory)
    )
    d = float(problem.interference.link_diameter)
    snap: Snap | None = None
    if d > 0.0:
        out, _ = thick_regions(ctx, plist, seg, d, chosen)
        whole = ctx.window_polygon
    else:
        snap = make_snap(ctx)
        geoms, pk, sk = crossing_pieces(ctx, plist, seg, snap)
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
            # Links of no thickness: a snapped union too (see Snap) of sets that reach
            # beyond the window, which the difference then cuts far from their edges.
            forbidden = snap.finish(shapely.union_all(arr, grid_size=snap.grid), None)
        legs.append(polygonal(shapely.difference(win, forbidden)))
    per_pair = raw if snap is None else [snap.finish(g, win) for g in raw]
    cache: dict[int, list[shapely.Geometry]] = {}
    why = tuple(
        _why_empty(ctx, k, plist, per_pair, cache) if legs[k].is_empty else ""
        for k in range(n_legs)
    )
    return KindRegion(KIND, tuple(legs), why, ctx.window, FEATURE)


def _single_trajectory(
    ctx: Context,
    trajectory: int,
    k: int,
    whole: shapely.Geometry,
    cache: dict[int, list[shapely.Geometry]],
) -> shapely.Geometry:
    """The forbidden set of pair ``k`` on one trajectory, each trajectory computed once.

    With a single trajectory it is ``whole``, the set over every trajectory: the same
    computation, not repeated (it is the cost of a whole thick-link quadtree).
    """
    if len(ctx.problem.trajectories) == 1:
        return whole
    if trajectory not in cache:
        cache[trajectory] = pair_regions(ctx, trajectory=trajectory)
    return cache[trajectory][k]


def _why_empty(
    ctx: Context,
    leg: int,
    plist: tuple[Pair, ...],
    per_pair: list[shapely.Geometry],
    cache: dict[int, list[shapely.Geometry]],
) -> str:
    """Name the pair and the trajectory that leave leg ``leg`` no design.

    ``cache`` keeps the per-trajectory sets between the legs of one call of :func:`compute`.
    """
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
            single = _single_trajectory(ctx, t, plist.index(p), g, cache)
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
