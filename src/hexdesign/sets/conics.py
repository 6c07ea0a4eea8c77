r"""Sections of a circular cone by the design plane: ellipses, parabolas, hyperbola branches.

A spherical joint limited to a circular cone of unit axis ``c`` and half-angle
``h`` allows the leg direction ``w`` iff the angle between ``w`` and ``c`` is at
most ``h``:

.. math:: K = \{w \in \mathbb{R}^3 : c \cdot w \ge \cos h \, |w|\}.

With ``w = C + M x`` affine in the design ``x = (R1, r1)`` (``M`` of shape (3, 2),
see :mod:`hexdesign.geometry`), the allowed designs are the preimage of the plane
section ``K n {C + M x}``: the inside of an ellipse, a parabola, one branch of a
hyperbola, a wedge, a strip, a half-plane, everything or nothing. The quadratic
form is indefinite in general, so :class:`hexdesign.planar.QuadraticSets` does
not apply; this module turns each set into a convex polygon clipped to a window,
from inside (``"inner"``, also ``"plain"``: vertices on the boundary) or from
outside (``"outer"``), with this guarantee: *every design of the window that the
polygon classifies differently from the exact set lies within* ``eps`` *of the
set's boundary* (see "The error bound" below; it is the bound that
:attr:`hexdesign.regions.Regions.error_bound` states).

Cases
-----
* ``h = 90``: ``K`` is the half-space ``c . w >= 0``: a half-plane, exact.
* Nearly flat cones, ``cos h max|w| <= (eps / 2) |M^T c|`` over the window grown
  by ``eps`` (or ``cos h <= 1e-12``): inside the window the set lies between the
  half-planes ``c . w >= cos h max|w|`` (used from inside) and ``c . w >= 0`` (from
  outside), less than ``eps / 2`` apart; a misclassified design lies between them,
  and the segment from it across to the other line meets the boundary. This
  keeps the sampled arcs short, ``|w| <= g / cos h`` below.
* ``M`` of rank one (``sigma_2 <= 1e-9 sigma_1``; for example ``alpha_i = beta_i``
  at zero tilt): ``w = C + s u`` with ``s = sigma_1 v . x``; the allowed ``s`` form an
  interval, found from the roots of ``(c.w)^2 - cos^2 h |w|^2`` and of ``c.w``: a
  strip, exact.
* ``M`` of rank two: the plane ``Pi = {C + M x}`` with normal ``n`` (oriented so
  that ``D = n . C > 0``). The boundary is the central projection from the apex of
  the cone's generators ``e(phi) = cos h c + sin h (cos phi e0 + sin phi e1)``
  (``e0`` the direction of the part of ``n`` orthogonal to ``c``, ``e1 = c x e0``):

  .. math:: w(\phi) = \frac{D}{\alpha + \beta \cos\phi}\, e(\phi), \qquad
            \alpha = \cos h\,(n \cdot c),\quad \beta = \sin h\,|n - (n\cdot c)c|,

  for the ``phi`` with ``alpha + beta cos phi > 0`` (all of them: an ellipse; all but
  one: a parabola; an arc: a hyperbola branch). ``D = 0`` (the apex in the plane)
  gives a wedge bounded by the generators with ``alpha + beta cos phi = 0``, exact.
  Where ``alpha + beta cos phi`` gets small next to ``|alpha| + beta`` (far along an
  asymptote when the apex is close to the plane, or near the far vertex of a long
  ellipse) the point moves a lot for a rounding-sized change of ``phi``; such arcs
  are sampled by their level ``t = c . w`` instead, with ``1 - cos psi`` and
  ``1 + cos psi`` written as products (no cancellation anywhere).

Cutting unbounded sections
--------------------------
Along the boundary ``c . w(phi) = D cos h / (alpha + beta cos phi)`` is even in
``phi`` and grows with ``|phi|``; so for any level ``g`` the line
``{c . w = g}`` of the plane meets the boundary at ``phi = +-delta`` only, and the
arc ``[-delta, delta]`` with its chord bounds exactly ``S n {c . w <= g}``. With
``g`` above the largest ``c . w`` over the window's corners (``c . w`` is affine,
so this holds over the whole window), that set holds ``S`` inside the window.
The arc is bounded: on it ``|w| <= c . w / cos h <= g / cos h``.

The error bound
---------------
The arc is sampled at parameters ``phi_j`` with points ``P_j`` and tangents
``T_j`` (mapped to the design plane by ``x = M^+ (w - C)``, an affine bijection
from the plane ``Pi``: convexity, tangency and the triangles below survive it).
On an interval whose tangent turns by less than ``pi`` (checked: the angles
``theta_1`` from ``T_j`` to the chord and ``theta_2`` from the chord to
``T_{j+1}`` are ``>= 0`` with ``theta_1 + theta_2 <= pi / 2``), the convex arc lies
in the triangle of the chord ``P_j P_{j+1}`` and the two tangent lines, which
meet at ``Q_j``: on the inner side of both supporting lines and beyond the chord.
Every point of the triangle is within ``h_j = dist(Q_j, [P_j, P_{j+1}])`` of the
chord (a convex function is largest at a vertex), and the chord lies in the
(convex) set. So

* the *inner* polygon ``P_0 P_1 ... P_N`` lies inside the set, and a point of the
  set outside it lies in a lune between a chord and its arc: moving away from
  the chord it meets the boundary within ``h_j``;
* the *outer* polygon ``P_0 Q_0 P_1 Q_1 ... P_N`` holds the set, and a point of
  it outside the set lies in a triangle: moving towards the chord (which is in
  the set) it meets the boundary within ``h_j``.

Intervals are split (all sets at once, with numpy) until every interval whose
triangle's bounding box meets the window has ``h_j <= eps``; triangles outside
the window are removed whole by the clip, so there the chords may stay coarse.
An interval is split into ``n = ceil(sqrt(h_j / eps))`` equal parts at once (``h``
shrinks like the square of the interval where the curvature varies little), into
two where its triangle is not valid; the next round checks every part again, so
the prediction only decides the cost, never the bound.
An interval whose arc provably stays away from the window needs no valid triangle
at all: on it ``t`` and ``psi`` are monotone, so ``w`` lies in a ball around the point
of middle ``t`` and ``psi`` (radius ``(t_hi - t_lo) / (2 cos h) + t_hi tan h 2 sin(dpsi
/ 4)``), and the arc in the design plane in that ball's image, a disc of radius at
most ``1 / sigma_2`` times larger; when the disc misses the window, so does the
lune (the disc is convex), and the chord may stay. This keeps nearly rank-one
``M`` (sections stretched by ``1 / sigma_2``, whose far turns cannot be resolved in
floating point) cheap.
The bound is *a posteriori*: it is computed from the samples themselves, with no
curvature estimate, and holds up to floating-point rounding of the samples.

A *focus* (``ConeSections.polygons(focus=...)``) narrows the window further, per
set, to a convex polygon ``F`` given by support lines: triangles beyond one of
its lines, and discs beyond one, may stay coarse too. The inner polygon is still
inside the set everywhere (its vertices are on the boundary); the outer one holds
the set, and both are within ``eps`` of it, only inside ``F``. That is all an
intersection with a region that ``F`` holds needs: designs outside the region
stay outside. :func:`hexdesign.constraints.joints.compute` focuses each new
section on its leg's current region.

The boundary point found may lie outside the window: where the boundary crosses
a window edge at a grazing angle ``a``, the polygon's and the set's crossings of
that edge can be up to ``eps / sin a`` apart, so the Hausdorff distance between
the *clipped* polygon and the *clipped* set is not bounded by ``eps`` there; the
distance from every misclassified design to the boundary is.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.sets.planar import EMPTY, Bound, Strips, clip_to_window, strip_polygons

__all__ = ["ConeSections", "cone_sections", "line_in_cone"]

FloatArray = NDArray[np.float64]
#: Where each set's polygon must be accurate: directions (k, 2) and levels (n, k).
Focus = tuple[FloatArray, FloatArray]

# sigma_2 / sigma_1 of M below this: rank one (the ignored part moves w by at
# most 1e-9 |x|, far below any error bound in use).
_RANK_TOL = 1e-9
# Intervals per arc before refinement.
_START = 32
# Largest tangent turn accepted on one interval: keeps triangles well shaped
# (|P_j Q_j| <= chord) and far from the pi at which they stop holding the arc.
_MAX_TURN = 0.5 * np.pi
# Refinement rounds; each splits the intervals that need it (into at least two).
_MAX_ROUNDS = 80
# Parts an interval of bound h is split into: ceil(_SPLIT_SAFETY sqrt(h / eps)), at
# most _MAX_PARTS in one round (h shrinks like the square of the interval).
_SPLIT_SAFETY = 1.0
_MAX_PARTS = 64
# The cut level is raised by this fraction above the window's largest c . w.
_CUT_MARGIN = 1e-3
# Sections refined together (polygons() works in chunks of this many).
_CHUNK = 2048
# Intervals split in one round beyond which refinement refuses to go on (a safety
# net against pathological input: a chunk of _CHUNK sections never comes close);
# the round makes at most twice as many, in _MAX_PARTS parts at most each.
_MAX_INTERVALS = 2_000_000


@dataclass(frozen=True)
class ConeSections:
    """A batch of sets ``{x : c . w(x) >= cos(h) |w(x)|}``, ``w(x) = C + M x``.

    Attributes
    ----------
    axis : (n, 3)
        Unit cone axes ``c``, in the frame of ``w``.
    half_angle : (n,)
        Half-angles ``h`` in degrees, ``0 < h <= 90``.
    offset : (n, 3)
        ``C``: ``w`` at the design (0, 0).
    matrix : (n, 3, 2)
        ``M``: how ``w`` varies with the design.
    """

    axis: FloatArray
    half_angle: FloatArray
    offset: FloatArray
    matrix: FloatArray

    def __len__(self) -> int:
        return len(self.axis)

    def take(self, index: slice | NDArray[np.intp] | NDArray[np.bool_]) -> ConeSections:
        """The sections at ``index``, as a new batch."""
        return ConeSections(
            self.axis[index], self.half_angle[index], self.offset[index], self.matrix[index]
        )

    @property
    def cos_half(self) -> FloatArray:
        """``cos h``, exactly 0 for ``h = 90``."""
        return np.where(self.half_angle >= 90.0, 0.0, np.cos(np.radians(self.half_angle)))

    def values(self, x: ArrayLike) -> FloatArray:
        """``c . w - cos(h) |w|`` at points ``x`` (p, 2) for every set: (n, p), ``>= 0`` inside."""
        x = np.asarray(x, float).reshape(-1, 2)
        w = self.offset[:, None, :] + np.einsum("nij,pj->npi", self.matrix, x)
        cw = np.einsum("ni,npi->np", self.axis, w)
        return cw - self.cos_half[:, None] * np.linalg.norm(w, axis=-1)

    def contains(self, x: ArrayLike) -> NDArray[np.bool_]:
        """Membership of points ``x`` (p, 2) in every set: a (n, p) boolean array."""
        return self.values(x) >= 0.0

    def polygons(
        self,
        window: tuple[float, float, float, float],
        eps: float,
        bound: Bound = "plain",
        *,
        focus: Focus | None = None,
    ) -> NDArray[np.object_]:
        """Each set as a convex polygon clipped to ``window``, within ``eps`` of it.

        ``bound="inner"`` (and ``"plain"``): inside the set; ``"outer"``: holds it.
        Half-planes, strips and wedges are exact whatever the bound.

        ``focus = (u, levels)``, ``u`` (k, 2) directions and ``levels`` (n, k) or (k,):
        set ``j`` needs its accuracy only inside the polygon ``F_j = {x : u . x <=
        levels_j}`` (for example when it is to be intersected with a region that
        ``F_j`` holds). Outside ``F_j`` its polygon may be coarser: still inside the set
        (``"inner"``, ``"plain"``), but an ``"outer"`` polygon holds the set only within
        ``F_j`` (and within ``eps`` of it only there), so intersect it with a subset of
        ``F_j``.
        """
        out = np.full(len(self), EMPTY, dtype=object)
        if not len(self):
            return out
        if focus is not None:
            dirs, levels = focus
            focus = (
                np.asarray(dirs, float).reshape(-1, 2),
                np.broadcast_to(np.asarray(levels, float), (len(self), len(dirs))),
            )
        if len(self) > _CHUNK:  # bounded work per refinement: the cap below is never a limit
            for lo in range(0, len(self), _CHUNK):
                part = slice(lo, lo + _CHUNK)
                out[part] = self.take(part).polygons(
                    window, eps, bound, focus=None if focus is None else (focus[0], focus[1][part])
                )
            return out
        kind = _classify(self, window, eps)
        for code in (_HALF, _FLAT, _LINE):
            idx = np.flatnonzero(kind == code)
            if len(idx):
                out[idx] = strip_polygons(_strips(self, code, idx, window, eps, bound), window)
        idx = np.flatnonzero(kind == _PLANE)
        if len(idx):
            sub = None if focus is None else (focus[0], focus[1][idx])
            out[idx] = _section_polygons(
                _Sections.build(self, idx, window), window, eps, bound, focus=sub
            )
        return out

    def arcs(self, window: tuple[float, float, float, float], eps: float) -> list[FloatArray]:
        """The boundary of each set near ``window``, as a polyline (k, 2) for drawing.

        Conics are sampled as for the inner polygon; straight boundaries are given
        by two far points of each line; an empty list entry (shape (0, 2)) means no
        boundary curve reaches the window.
        """
        out: list[FloatArray] = [np.zeros((0, 2)) for _ in range(len(self))]
        kind = _classify(self, window, eps)
        for code in (_HALF, _FLAT, _LINE):
            idx = np.flatnonzero(kind == code)
            if len(idx):
                strips = _strips(self, code, idx, window, eps, "plain")
                for j, i in enumerate(idx):
                    out[i] = _strip_lines(strips, j, window)
        idx = np.flatnonzero(kind == _PLANE)
        if len(idx):
            sections = _Sections.build(self, idx, window)
            rows, xy, _ = _sample(sections, window, eps, outer=False)
            for j, i in enumerate(idx):
                out[i] = xy[rows == j]
        return out


def cone_sections(
    axis: ArrayLike, half_angle: ArrayLike, offset: ArrayLike, matrix: ArrayLike
) -> ConeSections:
    """Build :class:`ConeSections`; axes need not be unit (they are normalised).

    Parameters
    ----------
    axis : (n, 3) array, non-zero
    half_angle : (n,) array, degrees in (0, 90]
    offset : (n, 3) array
    matrix : (n, 3, 2) array

    Examples
    --------
    The vertical cone of half-angle 45 degrees cut by the plane ``z = 1``, written
    as ``w = (0, 0, 1) + [[1, 0], [0, 1], [0, 0]] x``: the unit disc.

    >>> M = np.array([[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    >>> sets = cone_sections([[0, 0, 1]], [45.0], [[0, 0, 1]], M)
    >>> sets.contains(np.array([[0.6, 0.7], [0.8, 0.7]])).tolist()
    [[True, False]]
    >>> poly = sets.polygons((-2, -2, 2, 2), 1e-3, "inner")[0]
    >>> bool(abs(poly.area - np.pi) < 1e-2 and poly.area < np.pi)
    True

    Empty in, empty out:

    >>> len(cone_sections(np.zeros((0, 3)), [], np.zeros((0, 3)), np.zeros((0, 3, 2))))
    0
    """
    axis = np.asarray(axis, float).reshape(-1, 3)
    norm = np.linalg.norm(axis, axis=1)
    if np.any(norm == 0.0):
        raise ValueError("axis: expected non-zero vectors, got a zero vector")
    half = np.asarray(half_angle, float).reshape(-1)
    if np.any(~((half > 0.0) & (half <= 90.0))):
        raise ValueError(
            f"half_angle: expected degrees in (0, 90], got {half[~((half > 0) & (half <= 90))][0]!r}"
        )
    offset = np.asarray(offset, float).reshape(-1, 3)
    matrix = np.asarray(matrix, float).reshape(-1, 3, 2)
    return ConeSections(axis / norm[:, None], half, offset, matrix)


def line_in_cone(
    p: FloatArray, d: FloatArray, c: FloatArray, k: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The interval ``{t : c . (p + t d) >= k |p + t d|}`` of every line, as ``(lo, hi)``.

    ``p``, ``d``, ``c`` are (n, 3) (``c`` unit), ``k = cos h`` (n,). The set is an
    interval because the cone is convex; its ends are roots of the quadratic
    ``(c . w)^2 - k^2 |w|^2`` or of ``c . w``, so the candidates are those roots, and
    each piece between consecutive candidates is tested at one inner point (the
    sign of the test is constant on it). ``lo > hi`` for an empty (or one-point)
    set; ends may be infinite.
    """
    cp = np.einsum("ni,ni->n", c, p)
    cd = np.einsum("ni,ni->n", c, d)
    A = cd * cd - k * k * np.einsum("ni,ni->n", d, d)
    B = cp * cd - k * k * np.einsum("ni,ni->n", p, d)
    C0 = cp * cp - k * k * np.einsum("ni,ni->n", p, p)
    r1, r2 = _roots(A, B, C0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a root at infinity
        r3 = np.where(cd != 0.0, -cp / np.where(cd != 0.0, cd, 1.0), np.nan)
    cand = np.sort(np.stack([r1, r2, r3], axis=1), axis=1)  # NaN last
    cand = np.where(np.isnan(cand), np.inf, cand)
    lefts = np.concatenate([np.full((len(p), 1), -np.inf), cand], axis=1)  # (n, 4)
    rights = np.concatenate([cand, np.full((len(p), 1), np.inf)], axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        inner = np.where(
            np.isfinite(lefts) & np.isfinite(rights),
            0.5 * (lefts + rights),
            np.where(
                np.isfinite(rights),
                rights - 1.0 - np.abs(rights),
                np.where(np.isfinite(lefts), lefts + 1.0 + np.abs(lefts), 0.0),
            ),
        )
    real = (lefts < rights) & ~(np.isinf(lefts) & np.isinf(rights) & (lefts > 0))
    # A piece (-inf, inf) exists only when there is no candidate at all.
    real &= ~(np.isinf(lefts) & np.isinf(rights) & np.isfinite(cand[:, :1]))
    w = p[:, None, :] + inner[..., None] * d[:, None, :]
    # The test is homogeneous in w: scaled to its largest component first, so that
    # |w| cannot overflow at a far candidate (a root of size 1e160 for a line a hair
    # off the cone's axis), where inf >= inf would decide it.
    big = np.abs(w).max(axis=-1, keepdims=True)
    w = w / np.where(big > 0.0, big, 1.0)
    ok = np.einsum("ni,nji->nj", c, w) >= k[:, None] * np.linalg.norm(w, axis=-1)
    ok &= real
    lo = np.where(ok, lefts, np.inf).min(axis=1)
    hi = np.where(ok, rights, -np.inf).max(axis=1)
    return lo, hi


# --------------------------------------------------------------------------- machinery

_HALF, _FLAT, _LINE, _PLANE = 0, 1, 2, 3


def _reach(sets: ConeSections, window: tuple[float, float, float, float], pad: float) -> FloatArray:
    """The largest ``|w|`` over the window grown by ``pad``: at a corner (``|w|`` is convex)."""
    xmin, ymin, xmax, ymax = window
    corners = np.array(
        [
            [xmin - pad, ymin - pad],
            [xmax + pad, ymin - pad],
            [xmax + pad, ymax + pad],
            [xmin - pad, ymax + pad],
        ]
    )
    w = sets.offset[:, None, :] + np.einsum("nij,pj->npi", sets.matrix, corners)
    return np.linalg.norm(w, axis=-1).max(axis=1)


def _classify(
    sets: ConeSections, window: tuple[float, float, float, float], eps: float
) -> NDArray[np.int8]:
    sv = np.linalg.svd(sets.matrix, compute_uv=False)  # (n, 2), descending
    rank2 = sv[:, 1] > _RANK_TOL * np.maximum(sv[:, 0], 1e-300)
    kind = np.where(rank2, _PLANE, _LINE).astype(np.int8)
    # Nearly flat cones: within the window the set lies between the half-planes
    # c . w >= k max|w| and c . w >= 0, closer than eps / 2 to each other.
    k = sets.cos_half
    slope = np.linalg.norm(np.einsum("nij,ni->nj", sets.matrix, sets.axis), axis=1)
    flat = (k * _reach(sets, window, eps) <= 0.5 * eps * slope) | (k <= 1e-12)
    kind[flat] = _FLAT
    kind[sets.half_angle >= 90.0] = _HALF
    return kind


def _strips(
    sets: ConeSections,
    code: int,
    idx: NDArray[np.intp],
    window: tuple[float, float, float, float],
    eps: float,
    bound: Bound,
) -> Strips:
    if code == _LINE:
        return _rank_one_strips(sets, idx)
    # c . (C + M x) >= level: 0 for a half-space; for a nearly flat cone k max|w|
    # from inside, 0 from outside.
    c, C, M = sets.axis[idx], sets.offset[idx], sets.matrix[idx]
    level = np.zeros(len(idx))
    if code == _FLAT and bound != "outer":
        level = sets.cos_half[idx] * _reach(sets, window, eps)[idx]
    w = np.einsum("nij,ni->nj", M, c)
    return Strips.from_linear(w, level - np.einsum("ni,ni->n", c, C), np.full(len(idx), np.inf))


def _rank_one_strips(sets: ConeSections, idx: NDArray[np.intp]) -> Strips:
    """``M = sigma u v^T``: the allowed ``s = sigma v . x`` form an interval."""
    U, S, Vt = np.linalg.svd(sets.matrix[idx])
    u, sigma, v = U[:, :, 0], S[:, 0], Vt[:, 0, :]
    lo, hi = line_in_cone(sets.offset[idx], u, sets.axis[idx], sets.cos_half[idx])
    return Strips.from_linear(sigma[:, None] * v, lo, hi)


def _strip_lines(strips: Strips, j: int, window: tuple[float, float, float, float]) -> FloatArray:
    xmin, ymin, xmax, ymax = window
    reach = 2.0 * np.hypot(xmax - xmin, ymax - ymin) + np.hypot(xmin + xmax, ymin + ymax)
    u = strips.u[j]
    along = np.array([-u[1], u[0]])
    parts = []
    for level in (strips.lo[j], strips.hi[j]):
        if np.isfinite(level):
            foot = level * u
            parts.append(np.stack([foot - reach * along, foot + reach * along]))
            parts.append(np.full((1, 2), np.nan))  # a break between the two lines
    return np.concatenate(parts) if parts else np.zeros((0, 2))


def _roots(A: FloatArray, B: FloatArray, C0: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Real roots of ``A t^2 + 2 B t + C0`` (NaN where none); linear when ``A`` is 0."""
    disc = B * B - A * C0
    # Both branches are evaluated: the linear one overflows for a B of rounding size
    # (2e-308) where A is not zero, and is not used there.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        root = np.sqrt(np.where(disc >= 0.0, disc, 0.0))
        q = -(B + np.where(B >= 0.0, root, -root))
        quad = (A != 0.0) & (disc >= 0.0)
        t1 = np.where(quad, q / np.where(A != 0.0, A, 1.0), np.nan)
        t2 = np.where(quad & (q != 0.0), C0 / np.where(q != 0.0, q, 1.0), t1)
        lin = (A == 0.0) & (B != 0.0)
        tl = np.where(lin, -C0 / (2.0 * np.where(B != 0.0, B, 1.0)), np.nan)
    return np.where(lin, tl, t1), np.where(lin, np.nan, t2)


@dataclass(frozen=True)
class _Sections:
    """Rank-two sections prepared for sampling; arrays indexed by section."""

    c: FloatArray  # (m, 3) unit axis
    e0: FloatArray  # (m, 3)
    e1: FloatArray  # (m, 3)
    cos_h: FloatArray  # (m,)
    sin_h: FloatArray  # (m,)
    alpha: FloatArray  # (m,)
    beta: FloatArray  # (m,)
    D: FloatArray  # (m,) >= 0
    apex: FloatArray  # (m, 2) -M^+ C: the design whose w is the apex's foot on the plane
    pinv: FloatArray  # (m, 2, 3) M^+
    sign: FloatArray  # (m,) +-1: orientation of the boundary in x as phi grows
    delta: FloatArray  # (m,) the arc is phi in [-delta, delta]
    level: FloatArray  # (m,) the cut level g of c . w
    kind: NDArray[np.int8]  # _EMPTY_SET, _ARC, _WEDGE
    by_level: NDArray[np.bool_]  # (m,) sampled by the level of c . w, not by phi
    ellipse: NDArray[np.bool_]  # (m,) alpha > beta
    t_vertex: FloatArray  # (m,) c . w at the vertex phi = 0
    spread: FloatArray  # (m,) t = t_vertex + spread sin^2(theta / 2)
    half_range: FloatArray  # (m,) the arc's parameter runs over [-half_range, half_range]
    stretch: FloatArray  # (m,) 1 / sigma_2 of M: the norm of M^+

    @classmethod
    def build(
        cls, sets: ConeSections, idx: NDArray[np.intp], window: tuple[float, float, float, float]
    ) -> _Sections:
        c, C, M = sets.axis[idx], sets.offset[idx], sets.matrix[idx]
        k = sets.cos_half[idx]
        sin_h = np.sqrt(np.maximum(1.0 - k * k, 0.0))
        m = len(idx)
        normal = np.cross(M[:, :, 0], M[:, :, 1])
        D_signed = np.einsum("ni,ni->n", normal, C)
        # The boundary runs counter-clockwise about the normal with D > 0 (the
        # determinant [w, w', w''] = s^3 cos h sin^2 h > 0), and x -> M x maps the
        # design plane's orientation onto that of m1 x m2.
        sign = np.where(D_signed >= 0.0, 1.0, -1.0)
        n = normal * sign[:, None]
        D = np.abs(D_signed)
        nc = np.einsum("ni,ni->n", n, c)
        n_perp = n - nc[:, None] * c
        perp = np.linalg.norm(n_perp, axis=1)
        # Any unit vector orthogonal to c where n is along c (a circle).
        helper = np.where(
            np.abs(c[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]])
        )
        fallback = np.cross(c, helper)
        fallback /= np.linalg.norm(fallback, axis=1, keepdims=True)
        has_perp = perp > 1e-15 * np.linalg.norm(n, axis=1)
        e0 = np.where(has_perp[:, None], n_perp / np.where(has_perp, perp, 1.0)[:, None], fallback)
        # When n is nearly along c, n_perp is mostly rounding and so is its direction:
        # e0 would not be orthogonal to c, and e(phi) not generators of the cone (the
        # polygon's vertices inside the set, off its boundary). Orthogonalise again, and
        # take beta from the e0 actually used: n . e(phi) = alpha + beta cos phi.
        e0 = e0 - np.einsum("ni,ni->n", e0, c)[:, None] * c
        e0 /= np.linalg.norm(e0, axis=1, keepdims=True)
        ne0 = np.einsum("ni,ni->n", n, e0)
        e0 = np.where((ne0 < 0.0)[:, None], -e0, e0)
        e1 = np.cross(c, e0)
        alpha = k * nc
        beta = sin_h * np.abs(ne0)
        U, S, Vt = np.linalg.svd(M, full_matrices=False)  # U (m, 3, 2)
        pinv = np.einsum("nji,nj,nkj->nik", Vt, 1.0 / S, U)  # V S^-1 U^T, (m, 2, 3)

        xmin, ymin, xmax, ymax = window
        corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
        cw = np.einsum("ni,ni->n", c, C)[:, None] + np.einsum("nij,ni->nj", M, c) @ corners.T
        top = cw.max(axis=1)
        level = (
            top
            + _CUT_MARGIN * np.abs(top)
            + 1e-12 * (np.linalg.norm(C, axis=1) + np.hypot(xmax - xmin, ymax - ymin))
        )
        scale = np.linalg.norm(C, axis=1) + np.hypot(
            np.abs(corners[:, 0]).max(), np.abs(corners[:, 1]).max()
        )
        wedge = D <= 1e-14 * np.linalg.norm(n, axis=1) * scale
        # A beta of rounding size (an axis a hair off the plane's normal) sends rc to
        # infinity: clipped below, as meant.
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            ratio = D * k / level  # alpha + beta cos(delta) at the cut
            rc = np.where(beta > 0.0, (ratio - alpha) / np.where(beta > 0.0, beta, 1.0), -np.inf)
        kind = np.full(m, _EMPTY_SET, dtype=np.int8)
        # Some boundary point below the level: the vertex alpha + beta > ratio.
        arc = ~wedge & (top > 0.0) & (alpha + beta > ratio)
        kind[arc] = _ARC
        delta = np.where(rc <= -1.0, np.pi, np.arccos(np.clip(rc, -1.0, 1.0)))
        # The apex in the plane: a wedge between the generators alpha + beta cos = 0.
        opens = wedge & (top > 0.0) & (np.abs(alpha) < beta)
        kind[opens] = _WEDGE
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            delta = np.where(
                opens, np.arccos(np.clip(-alpha / np.where(beta > 0, beta, 1.0), -1, 1)), delta
            )
        apex = -np.einsum("nij,nj->ni", pinv, C)
        # Sampling by phi is ill-conditioned where alpha + beta cos phi is small next to
        # |alpha| + beta (far along an asymptote, or near the far vertex of a long
        # ellipse): the point D e(phi) / (alpha + beta cos phi) moves a lot for a tiny
        # change of phi. There the arc is sampled by its level t = c . w instead
        # (see _level_points), which is well conditioned everywhere.
        full = rc <= -1.0
        den_end = np.where(full, alpha - beta, ratio)
        by_level = (kind == _ARC) & (den_end < 1e-3 * (np.abs(alpha) + beta))
        ellipse = alpha > beta
        den_v = alpha + beta
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t_vertex = np.where(kind == _ARC, D * k / den_v, 0.0)
            # Ellipse: t runs to its far vertex t_far = D k / (alpha - beta).
            spread_e = D * k * 2.0 * beta / ((alpha - beta) * den_v)
            spread = np.where(ellipse, spread_e, 2.0 * (level - t_vertex))
            theta_e = np.where(
                full,
                np.pi,
                2.0 * np.arcsin(np.sqrt(np.clip((level - t_vertex) / spread, 0.0, 1.0))),
            )
        theta = np.where(ellipse, theta_e, 0.5 * np.pi)
        half_range = np.where(by_level, theta, delta)
        spread = np.where(by_level, spread, 0.0)
        return cls(
            c, e0, e1, k, sin_h, alpha, beta, D, apex, pinv, sign, delta, level, kind,
            by_level, ellipse, t_vertex, spread, half_range, 1.0 / S[:, 1],
        )  # fmt: skip

    def evaluate(
        self, rows: NDArray[np.intp], phi: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Boundary points and tangents at parameters ``phi``: ``(x, dx, t, psi)``.

        ``x`` (q, 2) is relative to :attr:`apex` (``M^+ w``, which keeps its precision
        near the apex, where ``w`` is tiny: chords and triangles are computed from it,
        not from ``apex + M^+ w``); ``dx`` (q, 2) is ``d x / d phi``; ``t = c . w`` and
        ``psi`` (the angle of ``w`` about ``c`` from ``e0``) locate the point on the
        cone, ``w = t (c + tan h (cos psi e0 + sin psi e1))``. The parameter is ``phi``,
        or ``theta`` for the arcs sampled by level.
        """
        w = np.zeros((len(rows), 3))
        dw = np.zeros((len(rows), 3))
        lv = self.by_level[rows]
        if (~lv).any():
            w[~lv], dw[~lv] = self._phi_points(rows[~lv], phi[~lv])
        if lv.any():
            w[lv], dw[lv] = self._level_points(rows[lv], phi[lv])
        pinv = self.pinv[rows]
        t = np.einsum("ni,ni->n", self.c[rows], w)
        around = np.abs(
            np.arctan2(
                np.einsum("ni,ni->n", self.e1[rows], w), np.einsum("ni,ni->n", self.e0[rows], w)
            )
        )
        psi = np.where(lv, np.sign(phi) * around, phi)
        return np.einsum("nij,nj->ni", pinv, w), np.einsum("nij,nj->ni", pinv, dw), t, psi

    def reach(
        self,
        rows: NDArray[np.intp],
        ta: FloatArray,
        tb: FloatArray,
        pa: FloatArray,
        pb: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """A disc ``(centre, radius)`` in the design plane holding the arc between two samples.

        On the arc ``t`` and ``psi`` are monotone (intervals never straddle the vertex),
        so ``w = t (c + tan h r(psi))`` stays within ``rho = (t_hi - t_lo) / (2 cos h) +
        t_hi tan h 2 sin(|psi_b - psi_a| / 4)`` of the point at the middle ``t`` and
        ``psi``; ``M^+`` stretches lengths by at most ``1 / sigma_2``.
        """
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        k = self.cos_h[rows]
        tan_h = self.sin_h[rows] / k
        rho = 0.5 * (hi - lo) / k + hi * tan_h * 2.0 * np.sin(0.25 * np.abs(pb - pa))
        mid_t, mid_p = 0.5 * (lo + hi), 0.5 * (pa + pb)
        ray = self.c[rows] + tan_h[:, None] * (
            np.cos(mid_p)[:, None] * self.e0[rows] + np.sin(mid_p)[:, None] * self.e1[rows]
        )
        centre = self.apex[rows] + np.einsum("nij,nj->ni", self.pinv[rows], mid_t[:, None] * ray)
        return centre, rho * self.stretch[rows]

    def _phi_points(self, rows: NDArray[np.intp], phi: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``w(phi) = D e(phi) / (alpha + beta cos phi)`` and ``dw / dphi``."""
        cs, sn = np.cos(phi), np.sin(phi)
        e0, e1 = self.e0[rows], self.e1[rows]
        radial = cs[:, None] * e0 + sn[:, None] * e1
        turn = -sn[:, None] * e0 + cs[:, None] * e1
        gen = self.cos_h[rows, None] * self.c[rows] + self.sin_h[rows, None] * radial
        den = self.alpha[rows] + self.beta[rows] * cs
        s = self.D[rows] / den
        ds = self.D[rows] * self.beta[rows] * sn / (den * den)
        w = s[:, None] * gen
        dw = ds[:, None] * gen + (s * self.sin_h[rows])[:, None] * turn
        return w, dw

    def _level_points(
        self, rows: NDArray[np.intp], theta: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """The boundary by its level: ``w = t (c + tan h (cos psi e0 + sin psi e1))``.

        ``t = c . w = t_v + spread sin^2(theta / 2)`` and the plane gives
        ``cos psi = (D cos h / t - alpha) / beta``. Both ``1 - cos psi`` and ``1 + cos psi``
        are written as products, free of cancellation:
        ``1 - cos psi = (alpha + beta) spread sin^2(theta/2) / (beta t)``, and
        ``1 + cos psi = (alpha - beta) spread cos^2(theta/2) / (beta t)`` for an ellipse
        (``spread = t_far - t_v``), ``(D cos h / t + beta - alpha) / beta`` otherwise.
        """
        al, be, k = self.alpha[rows], self.beta[rows], self.cos_h[rows]
        tv, sp = self.t_vertex[rows], self.spread[rows]
        dk = tv * (al + be)  # D cos h
        ell = self.ellipse[rows]
        sh, ch = np.sin(0.5 * theta), np.cos(0.5 * theta)
        t = tv + sp * sh * sh
        dt = sp * sh * ch
        one_minus = (al + be) * sp * sh * sh / (be * t)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            plus_e = (al - be) * sp * ch * ch / (be * t)
            plus_h = (dk / t + be - al) / be
            one_plus = np.where(ell, plus_e, plus_h)
            cos_psi = np.where(one_minus <= one_plus, 1.0 - one_minus, one_plus - 1.0)
            dcos = -dk / (be * t * t) * dt
            # Ellipse: sin psi = G sh ch / t, G = spread sqrt((alpha + beta)(alpha - beta)) / beta.
            g = sp * np.sqrt(np.maximum((al + be) * (al - be), 0.0)) / be
            sin_e = g * sh * ch / t
            dsin_e = g * (0.5 * (ch * ch - sh * sh) / t - sh * ch * dt / (t * t))
            # Otherwise: sin psi = sh sqrt(H / t) sqrt(1 + cos psi), H = (alpha + beta) spread / beta.
            root_h = np.sqrt(np.maximum((al + be) * sp / be, 0.0))
            root_p = np.sqrt(np.maximum(plus_h, 0.0))
            sin_h_ = root_h * sh * root_p / np.sqrt(t)
            dplus = -dk / (be * t * t) * dt
            dsin_h = root_h * (
                0.5 * ch * root_p / np.sqrt(t)
                - 0.5 * sh * root_p * dt / t**1.5
                + sh * dplus / (2.0 * np.where(root_p > 0, root_p, 1.0) * np.sqrt(t))
            )
        sin_psi = np.where(ell, sin_e, sin_h_)
        dsin = np.where(ell, dsin_e, dsin_h)
        tan_h = self.sin_h[rows] / k
        c, e0, e1 = self.c[rows], self.e0[rows], self.e1[rows]
        ray = c + tan_h[:, None] * (cos_psi[:, None] * e0 + sin_psi[:, None] * e1)
        w = t[:, None] * ray
        dw = dt[:, None] * ray + (t * tan_h)[:, None] * (dcos[:, None] * e0 + dsin[:, None] * e1)
        return w, dw

    def wedge_points(self, rows: NDArray[np.intp]) -> FloatArray:
        """The wedge's polygon: generator at -delta, apex, generator at +delta, (q, 3, 2)."""
        reach = self.level[rows] / self.cos_h[rows]  # c . w = level on the far ends
        pts = []
        for sgn in (-1.0, 0.0, 1.0):
            if sgn == 0.0:
                w = np.zeros((len(rows), 3))
            else:
                phi = sgn * self.delta[rows]
                radial = np.cos(phi)[:, None] * self.e0[rows] + np.sin(phi)[:, None] * self.e1[rows]
                gen = self.cos_h[rows, None] * self.c[rows] + self.sin_h[rows, None] * radial
                w = reach[:, None] * gen
            pts.append(self.apex[rows] + np.einsum("nij,nj->ni", self.pinv[rows], w))
        return np.stack(pts, axis=1)


_EMPTY_SET, _ARC, _WEDGE = 0, 1, 2


def _triangles(
    Pa: FloatArray, Ta: FloatArray, Pb: FloatArray, Tb: FloatArray, sign: FloatArray
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """For each interval: the tangent corner ``Q``, the bound ``h`` and whether it is valid.

    Valid: both angles between the tangents and the chord are (up to rounding)
    non-negative and sum to at most ``_MAX_TURN``, so the arc lies in the triangle.
    """
    chord = Pb - Pa
    length = np.hypot(chord[:, 0], chord[:, 1])

    def angle(u: FloatArray, v: FloatArray) -> FloatArray:
        cross = sign * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
        return np.arctan2(cross, u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1])

    t1 = angle(Ta, chord)
    t2 = angle(chord, Tb)
    tol = -1e-9
    valid = (t1 >= tol) & (t2 >= tol) & (t1 + t2 <= _MAX_TURN)
    t1 = np.clip(t1, 0.0, None)
    t2 = np.clip(t2, 0.0, None)
    total = t1 + t2
    with np.errstate(divide="ignore", invalid="ignore"):
        # Law of sines in the triangle P_a Q P_b.
        qa = np.where(total > 0.0, length * np.sin(t2) / np.sin(total), 0.5 * length)
        qb = np.where(total > 0.0, length * np.sin(t1) / np.sin(total), 0.5 * length)
        height = np.where(total > 0.0, length * np.sin(t1) * np.sin(t2) / np.sin(total), 0.0)
        ta_len = np.hypot(Ta[:, 0], Ta[:, 1])
        unit = np.where(ta_len[:, None] > 0.0, Ta / np.where(ta_len > 0, ta_len, 1.0)[:, None], 0.0)
    Q = Pa + qa[:, None] * unit
    Q = np.where((total > 0.0)[:, None], Q, 0.5 * (Pa + Pb))
    # Distance from Q to the segment: the height if both angles are acute, else the
    # distance to the nearer end.
    acute = (t1 <= 0.5 * np.pi) & (t2 <= 0.5 * np.pi)
    h = np.where(acute, height, np.minimum(qa, qb))
    valid &= np.isfinite(h) & np.all(np.isfinite(Q), axis=1)
    return Q, np.where(np.isfinite(h), h, np.inf), valid


def _project(x: FloatArray, dirs: FloatArray) -> FloatArray:
    """``x @ dirs.T`` for points (n, 2), without BLAS (whose threads slow thin products)."""
    return x[:, :1] * dirs[:, 0] + x[:, 1:] * dirs[:, 1]


def _sample(
    sections: _Sections,
    window: tuple[float, float, float, float],
    eps: float,
    *,
    outer: bool,
    focus: Focus | None = None,
) -> tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]:
    """Refine every arc; return polygon vertices ``xy`` (v, 2) with their section ``rows``.

    Vertices of a section are in boundary order (``P_j``, with ``Q_j`` between
    them if ``outer``). The third array lists the sections that have a polygon.

    Each round splits the intervals that need it into ``n`` equal parts at once,
    ``n`` from the interval's own bound: ``h`` shrinks like the square of the
    interval, so ``n = ceil(sqrt(h / eps))`` parts usually meet ``eps`` in one go
    (the next round checks, and splits again where they do not). ``focus`` (see
    :meth:`ConeSections.polygons`) narrows "the window" to each section's polygon
    ``F``, for the triangles and discs as for the window itself.
    """
    xmin, ymin, xmax, ymax = window
    slack = 1e-9 * max(xmax - xmin, ymax - ymin)
    arcs = np.flatnonzero(sections.kind == _ARC)
    pieces = _Pieces([], [], [], [])
    if len(arcs):
        iv, last = _first_intervals(sections, arcs)
        # The closing vertex of each arc: its last point.
        pieces.add(arcs, sections.half_range[arcs] + 1.0, last, np.full((len(arcs), 2), np.nan))
        for _ in range(_MAX_ROUNDS):
            Q, valid, split, parts = _to_split(sections, iv, window, eps, slack, focus)
            keep = ~split
            pieces.add(
                iv.rows[keep], iv.a[keep], iv.Pa[keep], np.where(valid[keep, None], Q[keep], np.nan)
            )
            if not len(parts):
                break
            iv = _split(sections, iv.take(split), parts)
        else:  # pragma: no cover - a safety net; convergence is geometric
            pieces.add(iv.rows, iv.a, iv.Pa, np.full((len(iv.rows), 2), np.nan))
    return _vertices(sections, pieces, outer=outer)


@dataclass
class _Pieces:
    """Polygon vertices gathered over the rounds: section, start angle, ``P`` and ``Q``."""

    rows: list[NDArray[np.intp]]
    a: list[FloatArray]
    P: list[FloatArray]
    Q: list[FloatArray]

    def add(self, rows: NDArray[np.intp], a: FloatArray, P: FloatArray, Q: FloatArray) -> None:
        self.rows.append(rows)
        self.a.append(a)
        self.P.append(P)
        self.Q.append(Q)


@dataclass(frozen=True)
class _Intervals:
    """Intervals ``[a, b]`` of the sections' angle, with the points, tangents and ``t, p``
    of :meth:`_Sections.evaluate` at both ends."""

    rows: NDArray[np.intp]
    a: FloatArray
    b: FloatArray
    Pa: FloatArray
    Ta: FloatArray
    Pb: FloatArray
    Tb: FloatArray
    ta: FloatArray
    tb: FloatArray
    pa: FloatArray
    pb: FloatArray

    def take(self, mask: NDArray[np.bool_]) -> _Intervals:
        return _Intervals(*(getattr(self, f.name)[mask] for f in fields(self)))


def _first_intervals(sections: _Sections, arcs: NDArray[np.intp]) -> tuple[_Intervals, FloatArray]:
    """``_START`` equal intervals per arc, and each arc's last point."""
    k0 = _START
    frac = np.linspace(-1.0, 1.0, k0 + 1)
    phi = sections.half_range[arcs, None] * frac[None, :]  # (m, k0 + 1)
    rows_all = np.repeat(arcs, k0 + 1)
    P, T, tl, ps = sections.evaluate(rows_all, phi.ravel())
    P = P.reshape(len(arcs), k0 + 1, 2)
    T = T.reshape(len(arcs), k0 + 1, 2)
    tl = tl.reshape(len(arcs), k0 + 1)
    ps = ps.reshape(len(arcs), k0 + 1)
    iv = _Intervals(
        rows=np.repeat(arcs, k0),
        a=phi[:, :-1].ravel(),
        b=phi[:, 1:].ravel(),
        Pa=P[:, :-1].reshape(-1, 2),
        Ta=T[:, :-1].reshape(-1, 2),
        Pb=P[:, 1:].reshape(-1, 2),
        Tb=T[:, 1:].reshape(-1, 2),
        ta=tl[:, :-1].ravel(),
        tb=tl[:, 1:].ravel(),
        pa=ps[:, :-1].ravel(),
        pb=ps[:, 1:].ravel(),
    )
    return iv, P[:, -1]


def _to_split(
    sections: _Sections,
    iv: _Intervals,
    window: tuple[float, float, float, float],
    eps: float,
    slack: float,
    focus: Focus | None,
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_], NDArray[np.intp]]:
    """The triangles' apexes ``Q`` and validity, which intervals to split, and into how many."""
    xmin, ymin, xmax, ymax = window
    rows, Pa, Pb = iv.rows, iv.Pa, iv.Pb
    Q, h, valid = _triangles(Pa, iv.Ta, Pb, iv.Tb, sections.sign[rows])
    off = sections.apex[rows]
    lo = np.minimum(np.minimum(Pa, Pb), Q) + off - slack
    hi = np.maximum(np.maximum(Pa, Pb), Q) + off + slack
    meets = (hi[:, 0] >= xmin) & (lo[:, 0] <= xmax) & (hi[:, 1] >= ymin) & (lo[:, 1] <= ymax)
    exhausted = (iv.b - iv.a) <= 1e-14 * np.maximum(1.0, sections.half_range[rows])
    split = (~valid | (meets & (h > eps))) & ~exhausted
    # Arcs that provably stay away from the window need neither a valid
    # triangle nor a small one: their lunes (inside the disc, which is
    # convex) are clipped away whole.
    idx = np.flatnonzero(split)
    centre, radius = sections.reach(rows[idx], iv.ta[idx], iv.tb[idx], iv.pa[idx], iv.pb[idx])
    centre_w = np.array([0.5 * (xmin + xmax), 0.5 * (ymin + ymax)])
    half_w = np.array([0.5 * (xmax - xmin), 0.5 * (ymax - ymin)])
    gap = np.maximum(np.abs(centre - centre_w) - half_w, 0.0)
    away = np.hypot(gap[:, 0], gap[:, 1]) > radius + slack
    if focus is not None:
        # The same, against each section's focus polygon: a triangle beyond one
        # of its lines misses it, and so does a disc.
        dirs, levels = focus
        level = levels[rows[idx]] + slack
        corner = np.minimum(
            np.minimum(_project(Pa[idx], dirs), _project(Pb[idx], dirs)),
            _project(Q[idx], dirs),
        )
        misses = np.any(corner + _project(off[idx], dirs) > level, axis=1)
        far = np.any(_project(centre, dirs) - radius[:, None] > level, axis=1)
        away |= far | (valid[idx] & misses)
    split[idx[away]] = False
    # Parts per interval: 2 where the triangle is not valid, else enough for h.
    with np.errstate(invalid="ignore", over="ignore"):
        want = np.ceil(_SPLIT_SAFETY * np.sqrt(h[split] / eps))
    parts = np.where(valid[split] & np.isfinite(want), np.clip(want, 2, _MAX_PARTS), 2).astype(
        np.intp
    )
    made = int(parts.sum())
    if len(parts) > _MAX_INTERVALS or made > 2 * _MAX_INTERVALS:  # pragma: no cover
        # Stopping here would break the stated error bound: refuse instead.
        raise ProblemTooLargeError(
            f"cone sections need more than {_MAX_INTERVALS} arcs refined at once "
            "to meet the error bound; raise the tolerance or split the problem"
        )
    return Q, valid, split, parts


def _split(sections: _Sections, iv: _Intervals, parts: NDArray[np.intp]) -> _Intervals:
    """Each interval cut into ``parts`` equal ones: its ends kept, the new nodes evaluated."""
    rows, a, b = iv.rows, iv.a, iv.b
    # Nodes of every split interval: a, the new points, b.
    ends = np.cumsum(parts + 1)  # one past each interval's last node
    begin = ends - parts - 1
    n_nodes = int(ends[-1])
    owner = np.repeat(np.arange(len(rows)), parts + 1)
    j = np.arange(n_nodes) - begin[owner]
    inner = (j > 0) & (j < parts[owner])
    node = a[owner] + (b - a)[owner] * (j / parts[owner])
    node[begin] = a
    node[ends - 1] = b
    nP = np.empty((n_nodes, 2))
    nT = np.empty((n_nodes, 2))
    nt = np.empty(n_nodes)
    np_ = np.empty(n_nodes)
    nP[begin], nT[begin], nt[begin], np_[begin] = iv.Pa, iv.Ta, iv.ta, iv.pa
    nP[ends - 1], nT[ends - 1], nt[ends - 1], np_[ends - 1] = iv.Pb, iv.Tb, iv.tb, iv.pb
    nP[inner], nT[inner], nt[inner], np_[inner] = sections.evaluate(rows[owner[inner]], node[inner])
    left = np.ones(n_nodes, bool)
    left[ends - 1] = False  # every node but the last of its interval starts one
    right = np.roll(left, 1)
    return _Intervals(
        rows=rows[owner[left]],
        a=node[left],
        b=node[right],
        Pa=nP[left],
        Ta=nT[left],
        Pb=nP[right],
        Tb=nT[right],
        ta=nt[left],
        tb=nt[right],
        pa=np_[left],
        pb=np_[right],
    )


def _vertices(
    sections: _Sections, pieces: _Pieces, *, outer: bool
) -> tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]:
    """The gathered pieces in boundary order, with the exact wedges' vertices added."""
    r = np.concatenate(pieces.rows) if pieces.rows else np.zeros(0, np.intp)
    order = np.lexsort((np.concatenate(pieces.a), r)) if len(r) else np.zeros(0, np.intp)
    r = r[order]
    P_all = np.concatenate(pieces.P)[order] + sections.apex[r] if pieces.P else np.zeros((0, 2))
    if outer and len(r):
        Q_all = np.concatenate(pieces.Q)[order] + sections.apex[r]
        xy = np.stack([P_all, Q_all], axis=1).reshape(-1, 2)
        rr = np.repeat(r, 2)
        good = np.all(np.isfinite(xy), axis=1)
        xy, rr = xy[good], rr[good]
    else:
        xy, rr = P_all, r
    # Wedges are exact: three vertices.
    wedges = np.flatnonzero(sections.kind == _WEDGE)
    if len(wedges):
        xy = np.concatenate([xy, sections.wedge_points(wedges).reshape(-1, 2)])
        rr = np.concatenate([rr, np.repeat(wedges, 3)])
        order = np.argsort(rr, kind="stable")
        xy, rr = xy[order], rr[order]
    return rr, xy, np.unique(rr)


def _section_polygons(
    sections: _Sections,
    window: tuple[float, float, float, float],
    eps: float,
    bound: Bound,
    *,
    focus: Focus | None = None,
) -> NDArray[np.object_]:
    out = np.full(len(sections.kind), EMPTY, dtype=object)
    rows, xy, present = _sample(sections, window, eps, outer=bound == "outer", focus=focus)
    if not len(present):
        return out
    # Compact the row numbers for shapely's indices (each must be used).
    dense = np.searchsorted(present, rows)
    polys = np.asarray(shapely.polygons(shapely.linearrings(xy, indices=dense)), dtype=object)
    bad = ~shapely.is_valid(polys)
    if bad.any():
        # Rounding made a thin convex polygon self-touch: its convex hull is the same
        # set up to rounding, still inside (inner) or holding (outer) the true set.
        hulls = np.asarray(shapely.convex_hull(polys[bad]), dtype=object)
        flat = shapely.get_type_id(hulls) != 3
        hulls[flat] = EMPTY
        polys[bad] = hulls
    out[present] = clip_to_window(polys, window)
    return out
