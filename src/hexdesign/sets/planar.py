"""Exact planar sets of the design plane and their polygons, with error bounds.

Every constraint of hexdesign becomes one of two exact descriptions in the
(R1, r1) plane, written for ``x = (R1, r1)``:

* a **quadratic set** ``{x : |L x + m|^2 <= rho^2}`` with ``L`` of shape (k, 2):
  the squared norm of an affine map.  It is an ellipse (``L`` of rank 2), a
  strip between two parallel lines (rank 1; a squared norm never gives a
  parabola), the whole plane or nothing (rank 0);
* a **strip** ``{x : lo <= u . x <= hi}`` with a unit normal ``u``; ``lo`` or
  ``hi`` may be infinite, which gives a half-plane.

Both are turned into convex shapely polygons clipped to a rectangular window.
Straight edges are exact.  An ellipse becomes a polygon whose vertices lie on
the ellipse (``bound="plain"`` or ``"inner"``: it is inside the ellipse) or
whose edges are tangent to it (``bound="outer"``: it holds the ellipse).  The
Hausdorff distance between the polygon and the ellipse, within the window, is
at most ``eps``: a chord spanning the parameter angle ``delta`` of an ellipse
with largest semi-axis ``s`` lies within ``s (1 - cos(delta / 2))`` of the arc,
and a tangent corner within ``s (1 / cos(delta / 2) - 1)`` of it.  Arcs far
from the window keep coarse chords: their error lune is shown not to reach the
window, so clipping removes it whole.

Everything is vectorised over batches of sets.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.sets.geoms import EMPTY, Bound, box, polygonal, scale_of
from hexdesign.sets.linalg import matmul

__all__ = [
    "EMPTY",
    "QuadraticSets",
    "Strips",
    "box",
    "clip_to_window",
    "intersect_groups",
    "polygonal",
    "quadratic_set_family",
    "quadratic_sets",
    "strip_polygons",
]

FloatArray = NDArray[np.float64]

# Kinds of quadratic set after classification.
_EMPTY, _ALL, _STRIP, _ELLIPSE = 0, 1, 2, 3

# Chords per ellipse before refinement near the window.
_COARSE_CHORDS = 64
# Relative size under which an eigenvalue of L^T L counts as zero.
_RANK_TOL = 1e-12
# Part of the size of |L x + m|^2 - rho^2 in the window under which a strip's
# dropped term counts as rounding (see quadratic_set_family).
_EXACT = 2.0**-46
# Sets thinner than this fraction of the window are empty (their area is rounding).
_THIN = 1e-12
# Polygon vertices built in one call beyond which an ellipse batch is refused.
_MAX_VERTICES = 20_000_000


@dataclass(frozen=True)
class Strips:
    """A batch of strips ``{x : lo <= u . x <= hi}``, ``u`` unit, shapes (n, 2), (n,), (n,).

    ``lo > hi`` is an empty strip; infinite ``lo`` or ``hi`` give half-planes.
    """

    u: FloatArray
    lo: FloatArray
    hi: FloatArray

    @classmethod
    def from_linear(
        cls, w: FloatArray, lo: FloatArray, hi: FloatArray, *, zero: float = 1e-12
    ) -> Strips:
        """``{x : lo <= w . x <= hi}`` for any ``w``.

        ``w`` should be dimensionless, of order one (a combination of unit
        vectors): a ``w`` shorter than ``zero`` is taken as 0, and the set is
        then everything (``lo <= 0 <= hi``) or nothing.
        """
        w = np.asarray(w, float).reshape(-1, 2)
        lo = np.broadcast_to(np.asarray(lo, float), len(w)).copy()
        hi = np.broadcast_to(np.asarray(hi, float), len(w)).copy()
        norm = np.hypot(w[:, 0], w[:, 1])
        is_zero = norm <= zero
        safe = np.where(is_zero, 1.0, norm)
        u = np.where(is_zero[:, None], np.array([1.0, 0.0]), w / safe[:, None])
        full = is_zero & (lo <= 0.0) & (hi >= 0.0)
        lo = np.where(is_zero, np.where(full, -np.inf, np.inf), lo / safe)
        hi = np.where(is_zero, np.where(full, np.inf, -np.inf), hi / safe)
        return cls(u, lo, hi)

    def meets_boxes(self, boxes: FloatArray) -> NDArray[np.bool_]:
        """Whether each strip meets its box ``(xmin, ymin, xmax, ymax)``, shape (n, 4); exact."""
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        # u . x over the box spans u . centre -+ (|u_x| half-width + |u_y| half-height).
        with np.errstate(invalid="ignore"):
            cx, cy = 0.5 * (boxes[:, 0] + boxes[:, 2]), 0.5 * (boxes[:, 1] + boxes[:, 3])
            hx, hy = 0.5 * (boxes[:, 2] - boxes[:, 0]), 0.5 * (boxes[:, 3] - boxes[:, 1])
            mid = self.u[:, 0] * cx + self.u[:, 1] * cy
            reach = np.abs(self.u[:, 0]) * hx + np.abs(self.u[:, 1]) * hy
            return (mid + reach >= self.lo) & (mid - reach <= self.hi) & (self.lo <= self.hi)


@dataclass(frozen=True)
class QuadraticSets:
    """A batch of sets ``{x : x^T Q x + 2 g . x + c <= 0}`` with ``Q`` positive semi-definite.

    Built by :func:`quadratic_sets`; the classification into ellipses and strips
    is done once, here.  Arrays are indexed by set.
    """

    kind: NDArray[np.int8]  # _EMPTY, _ALL, _STRIP, _ELLIPSE
    center: FloatArray  # (n, 2) ellipse centres
    axes: FloatArray  # (n, 2, 2) columns: unit eigenvectors
    semi: FloatArray  # (n, 2) semi-axes along those columns
    strips: Strips  # the strip of each _STRIP set (unused entries: empty)

    def __len__(self) -> int:
        return len(self.kind)

    def contains(self, x: FloatArray) -> NDArray[np.bool_]:
        """Membership of points ``x`` (p, 2) in every set: a (n, p) boolean array."""
        x = np.asarray(x, float).reshape(-1, 2)
        with np.errstate(invalid="ignore"):
            r2 = _radius2(self, x)
        t = self.strips.u @ x.T
        in_strip = (t >= self.strips.lo[:, None]) & (t <= self.strips.hi[:, None])
        kind = self.kind[:, None]
        return np.where(
            kind == _ELLIPSE, r2 <= 1.0, np.where(kind == _STRIP, in_strip, kind == _ALL)
        )

    def take(self, index: NDArray[np.intp] | NDArray[np.bool_]) -> QuadraticSets:
        """The sets at ``index`` (an integer or boolean array), as a new batch."""
        st = self.strips
        return QuadraticSets(
            self.kind[index],
            self.center[index],
            self.axes[index],
            self.semi[index],
            Strips(st.u[index], st.lo[index], st.hi[index]),
        )

    def meets_strips(self, strips: Strips) -> NDArray[np.bool_]:
        """Whether set ``i`` meets strip ``i``: exact for ellipses (support function), else True."""
        u = strips.u
        # u . x over the ellipse c + V diag(s) z, |z| <= 1, spans u.c -+ |diag(s) V^T u|.
        proj = np.stack(
            [np.sum(self.axes[:, :, 0] * u, axis=1), np.sum(self.axes[:, :, 1] * u, axis=1)],
            axis=1,
        )
        reach = np.hypot(proj[:, 0] * self.semi[:, 0], proj[:, 1] * self.semi[:, 1])
        mid = np.sum(self.center * u, axis=1)
        ell = (mid + reach >= strips.lo) & (mid - reach <= strips.hi)
        nonempty = strips.lo <= strips.hi
        return nonempty & np.where(self.kind == _ELLIPSE, ell, self.kind != _EMPTY)

    def meets_boxes(self, boxes: FloatArray) -> NDArray[np.bool_]:
        """Whether each set may meet its box ``(xmin, ymin, xmax, ymax)`` (n, 4): no false negatives.

        Ellipses are tested by their bounding boxes, strips exactly.
        """
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        half = np.sqrt(np.einsum("nij,nj->ni", self.axes**2, self.semi**2))
        lo, hi = self.center - half, self.center + half
        ell = (
            (hi[:, 0] >= boxes[:, 0])
            & (lo[:, 0] <= boxes[:, 2])
            & (hi[:, 1] >= boxes[:, 1])
            & (lo[:, 1] <= boxes[:, 3])
        )
        is_strip = self.kind == _STRIP
        if is_strip.any():
            ell = np.where(is_strip, self.strips.meets_boxes(boxes), ell)
        return np.where(self.kind >= _STRIP, ell, self.kind == _ALL)

    def polygons(
        self,
        window: tuple[float, float, float, float],
        eps: float,
        bound: Bound = "plain",
        *,
        hull: FloatArray | None = None,
    ) -> NDArray[np.object_]:
        """Each set as a convex polygon clipped to ``window``, within ``eps`` of the true set.

        ``hull`` (n, 16), only for ``bound`` ``"plain"`` or ``"inner"``: per set, the
        levels ``H`` of a convex set ``{x : u_d . x <= H_d}`` (``u_d`` the directions
        :data:`_SUPPORT_DIRS`) holding what the caller will keep of the polygon (an
        intersection it is part of). The polygon is then within ``eps`` of the set
        only inside that hull: chords whose error lune misses it stay coarse, and
        lie inside the set all the same.
        """
        out = np.full(len(self), EMPTY, dtype=object)
        win = box(window)
        out[self.kind == _ALL] = win
        strip = np.flatnonzero(self.kind == _STRIP)
        if len(strip):
            sub = Strips(self.strips.u[strip], self.strips.lo[strip], self.strips.hi[strip])
            out[strip] = strip_polygons(sub, window)
        ell = np.flatnonzero(self.kind == _ELLIPSE)
        if len(ell):
            out[ell] = _ellipse_polygons(
                self.center[ell],
                self.axes[ell],
                self.semi[ell],
                window,
                eps,
                bound,
                None if hull is None else hull[ell],
            )
        return out


def quadratic_sets(
    L: FloatArray,
    m: FloatArray,
    rho2: FloatArray,
    *,
    window: tuple[float, float, float, float] | None = None,
    eps: float | None = None,
    bound: Bound = "plain",
) -> QuadraticSets:
    """Classify the sets ``{x : |L x + m|^2 <= rho2}``.

    Parameters
    ----------
    L : (n, k, 2) array
    m : (n, k) array
    rho2 : (n,) array, the squared radius (may be negative: empty set)
    window, eps, bound
        The window, error bound and bound of the polygons to be drawn
        (:meth:`QuadraticSets.polygons`), given together or not at all: the
        strips of nearly degenerate sets are fitted to them (see
        :func:`quadratic_set_family`).

    Examples
    --------
    The unit disc, and a strip ``|x - 2| <= 1`` written with a rank-one ``L``:

    >>> L = np.array([[[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 0.0]]])
    >>> m = np.array([[0.0, 0.0], [-2.0, 0.0]])
    >>> sets = quadratic_sets(L, m, np.array([1.0, 1.0]))
    >>> sets.contains(np.array([[0.5, 0.5], [2.5, 100.0]])).tolist()
    [[True, False], [False, True]]
    """
    return quadratic_set_family(L, m, (rho2,), window=window, eps=eps, bounds=(bound,))[0]


def quadratic_set_family(
    L: FloatArray,
    m: FloatArray,
    rho2s: tuple[FloatArray, ...],
    *,
    window: tuple[float, float, float, float] | None = None,
    eps: float | None = None,
    bounds: tuple[Bound, ...] | None = None,
) -> tuple[QuadraticSets, ...]:
    """:func:`quadratic_sets` for several radii at once: the sets share centres and axes.

    One classification of ``L`` and ``m`` serves every ``rho2`` of ``rho2s``
    (the maximal and minimal ellipses of a leg at the same points, say);
    ``bounds`` (default all ``"plain"``) gives the polygon bound of each.

    >>> L = np.array([[[1.0, 0.0], [0.0, 2.0]]])
    >>> big, small = quadratic_set_family(L, np.zeros((1, 2)), (np.array([4.0]), np.array([1.0])))
    >>> big.semi.tolist(), small.semi.tolist()
    ([[2.0, 1.0]], [[1.0, 0.5]])

    **Nearly degenerate sets.**  With ``Q = L^T L = lam_b v_b v_b^T + lam_s v_s v_s^T``,
    ``t_b = v_b . x``, ``t_s = v_s . x``, ``g = L^T m``, ``g_b = v_b . g`` and
    ``g_s = v_s . g``::

        |L x + m|^2 - rho2 = lam_b t_b^2 + 2 g_b t_b + |m|^2 - rho2 + q(t_s),
        q(t) = lam_s t^2 + 2 g_s t.

    A set with ``lam_s <= _RANK_TOL lam_b`` is drawn as a strip in ``t_b``, ``q``
    replaced by a constant: as an ellipse, a million times longer than wide or
    more, it would need too many vertices, and its far centre rounds badly.

    * Without a window ``q`` is dropped, which is exact for ``lam_s = 0`` only (enough
      to classify, and for bounding boxes, where a strip counts as unbounded).
    * With a window, ``q`` is replaced by an end of its exact range ``[q_lo, q_hi]``
      over the window's ``t_s`` (``q`` is a convex parabola: its values at the ends
      and at its vertex, clipped).  ``q_hi`` gives a strip inside the set, within the
      window: for bounds ``"inner"`` and ``"plain"`` (like the inscribed polygons of
      ellipses).  ``q_lo`` gives one that holds it: for ``"outer"``.  The strips and
      the set share the centre line ``t_b = -g_b / lam_b``, and on each line ``t_s =
      const`` the set's half-width ``sqrt(max(0, g_b^2 - lam_b (|m|^2 - rho2 + q))) /
      lam_b`` lies between ``w_hi`` and ``w_lo``, those of the strips of ``q_hi`` and
      ``q_lo``.  So a design in one of the strip and the set but not the other is
      within ``h = w_lo - w_hi`` of the set's boundary, along its own line.  Except
      beyond a tip (``w_hi = 0``): an ``"outer"`` strip goes on past it, away from
      the set, and then ``h`` is infinite (unless the strip is thinner than
      :func:`strip_polygons` draws: it is dropped).
    * When ``q_hi - q_lo`` is rounding, below ``2^-46`` of ``|m|^2 + |rho2| +
      X (2 |g_b| + lam_b X)`` (the size of the terms in the window, ``X`` its
      farthest corner from the origin), the strip of ``q_hi`` is exact for every
      bound, ``h = 0``.  This covers ``lam_s = 0``, whose computed ``g_s`` is rounding;
      only a sliver thinner than ``sqrt(rounding)``, as at any tangency, can be lost.
    * A set with ``h > eps`` is an exact ellipse after all: its polygon is within
      ``eps`` like every ellipse's, or refused (:class:`~hexdesign.model.errors.ProblemTooLargeError`).

    So only the sets of rank one depend on ``window``, ``eps`` and ``bounds``; classified
    without a window they are strips, or empty with semi-axes 1 (an empty set of rank
    two has semi-axes 0).

    Hence every strip keeps its bound and the error bound ``eps`` of the
    polygons.  As ``|g_s| <= sqrt(lam_s) |m|``, ``q_hi - q_lo <= 2 sqrt(lam_s) |m| T +
    lam_s T^2`` (``T`` the largest ``|t_s|`` in the window) and ``h <= (q_hi -
    q_lo) / (2 lam_b w_hi)``: ellipses come back only for slivers, or for tolerances
    far below the usual with ``lam_s`` close to ``_RANK_TOL lam_b``.
    """
    L = np.asarray(L, float)
    m = np.asarray(m, float)
    n = len(L)
    if (window is None) != (eps is None):
        raise ValueError("window and eps: both or neither")
    plain: Bound = "plain"
    sides = (plain,) * len(rho2s) if bounds is None else tuple(bounds)
    if len(sides) != len(rho2s):
        raise ValueError(f"{len(sides)} bounds for {len(rho2s)} radii")
    radii = [np.broadcast_to(np.asarray(rho2, float), (n,)) for rho2 in rho2s]
    q = _classify_quadratic(L, m)
    strips = _strip_family(q, radii, sides, window, eps)
    # Ellipses: the sets of rank two, and the strips that are ellipses after all.
    is_ell = q.rank2.copy()
    for fall in strips.redo:
        is_ell[strips.index[fall]] = True
    ell = np.flatnonzero(is_ell)
    lam, k0, center = _ellipse_centres(q, ell)
    axes = np.stack([q.v_small, q.v_big], axis=2)  # columns, ascending eigenvalues
    out = []
    for j, rho2 in enumerate(radii):
        kind = np.full(n, _EMPTY, dtype=np.int8)
        semi = np.ones((n, 2))
        lo = np.full(n, np.inf)
        hi = np.full(n, -np.inf)
        strip = strips.index
        if len(strip):
            disc, fall = strips.discs[j], strips.redo[j]
            ok = (disc > 0.0) & ~fall
            root = np.sqrt(np.maximum(disc, 0.0))
            lo[strip] = np.where(ok, (-strips.gt - root) / strips.lam1, np.inf)
            hi[strip] = np.where(ok, (-strips.gt + root) / strips.lam1, -np.inf)
            kind[strip[ok]] = _STRIP
        if len(ell):
            mine = q.rank2[ell]  # the ellipses of this radius (others of ell: its strips)
            if len(strip):
                mine = mine.copy()
                mine[np.searchsorted(ell, strip[strips.redo[j]])] = True
            k = k0 + rho2[ell]
            kind[ell[mine & (k > 0.0)]] = _ELLIPSE
            semi[ell[mine]] = np.sqrt(np.maximum(k[mine], 0.0)[:, None] / lam[mine])
        kind[q.rank0 & (q.mm - rho2 <= 0.0)] = _ALL
        out.append(QuadraticSets(kind, center, axes, semi, Strips(strips.u, lo, hi)))
    return tuple(out)


@dataclass(frozen=True)
class _Classified:
    """``Q = L^T L`` in closed form: eigenvalues, eigenvectors, ranks, ``g = L^T m``, ``|m|^2``."""

    lam_big: FloatArray
    lam_small: FloatArray
    v_big: FloatArray  # (n, 2)
    v_small: FloatArray  # (n, 2)
    rank0: NDArray[np.bool_]
    rank1: NDArray[np.bool_]
    rank2: NDArray[np.bool_]
    g: FloatArray  # (n, 2)
    mm: FloatArray


def _classify_quadratic(L: FloatArray, m: FloatArray) -> _Classified:
    """The eigen-decomposition and rank of ``L^T L`` for each set of the batch."""
    l0, l1 = L[:, :, 0], L[:, :, 1]
    # Row-wise dot products (einsum's plain reduction: faster than sum of products).
    a = np.einsum("nk,nk->n", l0, l0)
    d = np.einsum("nk,nk->n", l1, l1)
    b = np.einsum("nk,nk->n", l0, l1)
    g = np.stack([np.einsum("nk,nk->n", l0, m), np.einsum("nk,nk->n", l1, m)], axis=1)
    mm = np.einsum("nk,nk->n", m, m)
    # Closed-form eigen-decomposition of Q = L^T L = [[a, b], [b, d]].  The small
    # eigenvalue comes from det Q = |l0 x l1|^2 (three rows), free of cancellation
    # when Q is nearly singular (alpha_i close to beta_i at zero tilt).
    lam_big = 0.5 * (a + d) + np.hypot(0.5 * (a - d), b)
    if L.shape[1] == 3:  # |l0 x l1|^2, written out (np.cross is slow on small batches)
        det = (
            (l0[:, 1] * l1[:, 2] - l0[:, 2] * l1[:, 1]) ** 2
            + (l0[:, 2] * l1[:, 0] - l0[:, 0] * l1[:, 2]) ** 2
            + (l0[:, 0] * l1[:, 1] - l0[:, 1] * l1[:, 0]) ** 2
        )
    else:
        det = a * d - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        lam_small = np.where(lam_big > 0.0, np.maximum(det, 0.0) / lam_big, 0.0)
    theta = 0.5 * np.arctan2(2.0 * b, a - d)
    v_big = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    v_small = np.stack([-v_big[:, 1], v_big[:, 0]], axis=1)
    rank0 = lam_big <= _RANK_TOL**2
    # Rank two only above the absolute threshold too: a tiny L (a segment along a and
    # R b = -a, where P M is rounding) is no ellipse of astronomical size.
    rank2 = (lam_small > _RANK_TOL * np.maximum(lam_big, 1e-300)) & ~rank0
    # L is dimensionless (columns of unit vectors, or their projections): an
    # absolute threshold on its squared singular values (rank0 above) is meaningful.
    rank1 = ~rank2 & ~rank0
    return _Classified(lam_big, lam_small, v_big, v_small, rank0, rank1, rank2, g, mm)


@dataclass(frozen=True)
class _StripFamily:
    """The sets of rank one as strips ``lam1 t^2 + 2 gt t + c + q* <= 0``, ``t = u . x``."""

    index: NDArray[np.intp]  # which sets of the batch
    u: FloatArray  # (n, 2) strip directions (first axis for the others)
    gt: FloatArray
    lam1: FloatArray
    discs: list[FloatArray]  # per radius: the discriminant of each strip
    redo: list[NDArray[np.bool_]]  # per radius: the strips that are ellipses after all


def _strip_family(
    q: _Classified,
    radii: list[FloatArray],
    sides: tuple[Bound, ...],
    window: tuple[float, float, float, float] | None,
    eps: float | None,
) -> _StripFamily:
    """The strips of rank-one sets for every radius, with their bound (see the docstring)."""
    n = len(q.mm)
    u = np.zeros((n, 2))
    u[:, 0] = 1.0
    strip = np.flatnonzero(q.rank1)
    discs: list[FloatArray] = []
    redo: list[NDArray[np.bool_]] = []
    if not len(strip):
        return _StripFamily(strip, u, np.zeros(0), np.zeros(0), discs, redo)
    g = q.g
    v = q.v_big[strip]
    lam1 = q.lam_big[strip]
    gt = v[:, 0] * g[strip, 0] + v[:, 1] * g[strip, 1]
    u[strip] = v
    q_lo = q_hi = np.zeros(len(strip))
    if window is not None:
        # The range of q over the window's t_s: a convex parabola's ends and vertex.
        xmin, ymin, xmax, ymax = window
        cx = np.array([xmin, xmax, xmax, xmin])
        cy = np.array([ymin, ymin, ymax, ymax])
        vs, ls = q.v_small[strip], q.lam_small[strip]
        gs = vs[:, 0] * g[strip, 0] + vs[:, 1] * g[strip, 1]
        ts = vs[:, 0:1] * cx + vs[:, 1:2] * cy
        s0, s1 = ts.min(axis=1), ts.max(axis=1)
        with np.errstate(divide="ignore", over="ignore"):
            tv = np.divide(-gs, ls, out=np.where(gs > 0.0, -np.inf, np.inf), where=ls > 0.0)
        tv = np.clip(tv, s0, s1)
        q0, q1, qv = (ls * s0 + 2 * gs) * s0, (ls * s1 + 2 * gs) * s1, (ls * tv + 2 * gs) * tv
        q_hi = np.maximum(q0, q1)
        q_lo = np.minimum(np.minimum(q0, q1), qv)
        far = float(np.sqrt(np.max(cx * cx + cy * cy)))
        size = q.mm[strip] + far * (2.0 * np.abs(gt) + lam1 * far)
        reach = float(np.hypot(xmax - xmin, ymax - ymin))  # as in strip_polygons
    for rho2, bound in zip(radii, sides, strict=True):
        c = q.mm[strip] - rho2[strip]
        disc_lo = gt**2 - lam1 * (c + q_lo)  # the widest strip
        disc_hi = gt**2 - lam1 * (c + q_hi)  # the narrowest
        disc = disc_hi
        fall = np.zeros(len(strip), dtype=bool)
        if window is not None:
            assert eps is not None
            w_lo = np.sqrt(np.maximum(disc_lo, 0.0)) / lam1
            h = w_lo - np.sqrt(np.maximum(disc_hi, 0.0)) / lam1
            exact = q_hi - q_lo <= _EXACT * (size + np.abs(rho2[strip]))
            if bound == "outer":  # past a tip, unless strip_polygons drops it as thin
                h = np.where((disc_hi <= 0.0) & (2.0 * w_lo > _THIN * reach), np.inf, h)
                disc = np.where(exact, disc_hi, disc_lo)
            fall = ~exact & (h > eps) & (ls > 0.0)
        discs.append(disc)
        redo.append(fall)
    return _StripFamily(strip, u, gt, lam1, discs, redo)


def _ellipse_centres(
    q: _Classified, ell: NDArray[np.intp]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Ellipses ``(x - x0)^T Q (x - x0) <= k``, ``k = k0 + rho2``: eigenvalues, ``k0``, centres."""
    center = np.zeros((len(q.mm), 2))
    if not len(ell):
        return np.zeros((0, 2)), np.zeros(0), center
    lam = np.stack([q.lam_small[ell], q.lam_big[ell]], axis=1)
    gi = q.g[ell]
    vs, vb = q.v_small[ell], q.v_big[ell]
    # Two-term dot products written out: np.sum over a short axis is slow.
    gl = np.stack(
        [vs[:, 0] * gi[:, 0] + vs[:, 1] * gi[:, 1], vb[:, 0] * gi[:, 0] + vb[:, 1] * gi[:, 1]],
        axis=1,
    )
    x0_local = -gl / lam
    k0 = lam[:, 0] * x0_local[:, 0] ** 2 + lam[:, 1] * x0_local[:, 1] ** 2 - q.mm[ell]
    center[ell] = x0_local[:, 0:1] * vs + x0_local[:, 1:2] * vb
    return lam, k0, center


def strip_polygons(
    strips: Strips, window: tuple[float, float, float, float]
) -> NDArray[np.object_]:
    """Each strip clipped to ``window`` as a polygon (exact: straight edges only)."""
    xmin, ymin, xmax, ymax = window
    centre = np.array([(xmin + xmax) / 2, (ymin + ymax) / 2])
    reach = np.hypot(xmax - xmin, ymax - ymin)  # half-diagonal, doubled for margin
    u = strips.u
    w = np.stack([-u[:, 1], u[:, 0]], axis=1)
    t0 = u @ centre
    s0 = w @ centre
    lo = np.clip(strips.lo, t0 - reach, t0 + reach)
    hi = np.clip(strips.hi, t0 - reach, t0 + reach)
    # A strip thinner than rounding (relative to the window) has no area to draw.
    empty = ~(hi - lo > _THIN * reach)
    ts = np.stack([lo, hi, hi, lo], axis=1)
    ss = np.stack([s0 - reach, s0 - reach, s0 + reach, s0 + reach], axis=1)
    coords = ts[:, :, None] * u[:, None, :] + ss[:, :, None] * w[:, None, :]
    out = np.full(len(u), EMPTY, dtype=object)
    keep = np.flatnonzero(~empty)
    if len(keep):
        polys = shapely.polygons(coords[keep])
        out[keep] = clip_to_window(polys, window)
    return out


def clip_to_window(
    polys: NDArray[np.object_], window: tuple[float, float, float, float]
) -> NDArray[np.object_]:
    """Clip convex polygons to the window; the result of a convex clip is valid."""
    clipped = shapely.clip_by_rect(polys, *window)
    clipped = np.asarray(clipped, dtype=object)
    bad = shapely.is_empty(clipped) | (shapely.get_type_id(clipped) != 3)
    if bad.any():
        fix = np.flatnonzero(bad)
        # Degenerate clips (a line or a point) have no area: they are empty sets here.
        clipped[fix] = [polygonal(g) for g in clipped[fix]]
    return clipped


def ellipse_chord_count(semi_max: float | FloatArray, eps: float) -> FloatArray:
    """Chords needed for a full ellipse polygon within ``eps`` of the ellipse (inner bound)."""
    ratio = np.clip(eps / np.asarray(semi_max, float), 0.0, 1.0)
    # arccos(1 - ratio), free of cancellation (1 - cos x = 2 sin^2(x / 2)).
    return np.ceil(np.pi / (2.0 * np.arcsin(np.sqrt(ratio / 2.0))))


def _ellipse_polygons(
    center: FloatArray,
    axes: FloatArray,
    semi: FloatArray,
    window: tuple[float, float, float, float],
    eps: float,
    bound: Bound,
    hull: FloatArray | None = None,
) -> NDArray[np.object_]:
    if hull is not None and bound == "outer":
        raise ValueError("hull: only for inscribed polygons (bound 'plain' or 'inner')")
    n = len(center)
    out = np.full(n, EMPTY, dtype=object)
    xmin, ymin, xmax, ymax = window
    # The ellipse's bounding box: half-widths sqrt(sum_j (V_ij s_j)^2).
    half = np.sqrt(np.einsum("nij,nj->ni", axes**2, semi**2))
    meets = (
        (center[:, 0] + half[:, 0] >= xmin)
        & (center[:, 0] - half[:, 0] <= xmax)
        & (center[:, 1] + half[:, 1] >= ymin)
        & (center[:, 1] - half[:, 1] <= ymax)
    )
    # An ellipse holding the four window corners holds the window (both are convex).
    corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
    rel = corners[None, :, :] - center[:, None, :]
    local = np.einsum("nij,npi->npj", axes, rel) / semi[:, None, :]
    with np.errstate(over="ignore"):  # a sliver's huge radii: inf, not inside
        holds = np.all(np.sum(local**2, axis=-1) <= 1.0, axis=1)
    out[meets & holds] = box(window)
    thick = semi.min(axis=1) > _THIN * max(xmax - xmin, ymax - ymin)
    todo = np.flatnonzero(meets & ~holds & thick)
    if not len(todo):
        return out
    c, V, s = center[todo], axes[todo], semi[todo]
    smax = s.max(axis=1)
    # Coarse chords, then refine those whose error lune may reach the window.
    k0 = _COARSE_CHORDS
    delta0 = 2 * np.pi / k0
    t = np.linspace(0.0, 2 * np.pi, k0 + 1)[None, :]  # (1, k0+1)
    pts = _ellipse_points(c, V, s, np.broadcast_to(t, (len(todo), k0 + 1)))
    # Inner lunes lie within s (1 - cos) of their chord, outer corners within
    # s (1 / cos - cos): the larger bounds both.
    sag = smax * np.sin(delta0 / 2) ** 2 / np.cos(delta0 / 2)
    a, b = pts[:, :-1], pts[:, 1:]
    lo = np.minimum(a, b) - sag[:, None, None]
    hi = np.maximum(a, b) + sag[:, None, None]
    near = (hi[..., 0] >= xmin) & (lo[..., 0] <= xmax) & (hi[..., 1] >= ymin) & (lo[..., 1] <= ymax)
    if hull is not None:
        # A lune box beyond one line of the hull misses it.
        mid, half_box = (lo + hi) / 2, (hi - lo) / 2
        low = mid @ _SUPPORT_DIRS.T - half_box @ np.abs(_SUPPORT_DIRS).T  # (m, k0, 16)
        near &= ~np.any(low > hull[todo][:, None, :], axis=2)
    # The largest half-angle of a sub-chord: s (1 - cos need) = eps (inner), or
    # s (1 / cos need - 1) = eps (outer), written without cancellation: for a long
    # ellipse eps / s is below rounding next to 1, and arccos(1 - eps / s) would be 0.
    ratio = np.clip(eps / smax, 0.0, 1.0)
    if bound == "outer":
        need = 2.0 * np.arctan(np.sqrt(ratio / (2.0 + ratio)))
    else:
        need = 2.0 * np.arcsin(np.sqrt(ratio / 2.0))
    with np.errstate(divide="ignore"):
        per = np.ceil(delta0 / (2 * need))  # sub-chords for a near chord
    per = np.clip(per, 1, _MAX_VERTICES)
    sub = np.where(near, per[:, None], 1).astype(np.int64)  # (m, k0)
    counts = sub.sum(axis=1)
    if counts.sum() > _MAX_VERTICES:
        # Stopping short would break the stated error bound: refuse instead.
        raise ProblemTooLargeError(
            f"ellipses of semi-axis up to {float(smax.max()):.3g} need more than "
            f"{_MAX_VERTICES} vertices to stay within {eps:.3g} of their arcs; raise the "
            "tolerance, or give a window"
        )
    # Parameter values: chord j of ellipse e split into sub[e, j] equal parts.
    rows = np.repeat(np.arange(len(todo)), counts)
    chord = np.repeat(np.tile(np.arange(k0), len(todo)), sub.ravel())
    start = np.concatenate([[0], np.cumsum(sub.ravel())[:-1]])
    within = np.arange(len(chord)) - np.repeat(start, sub.ravel())
    step = delta0 / np.repeat(sub.ravel(), sub.ravel())
    theta = chord * delta0 + within * step
    if bound == "outer":
        # Tangent polygon: corners midway in angle, at radius 1 / cos(step / 2).
        theta = theta + step / 2
        radius = 1.0 / np.cos(step / 2)
    else:
        radius = np.ones_like(theta)
    # x = c + V diag(s) (cos, sin) radius, with one gather of the six coefficients.
    coef = np.concatenate([c, (V * s[:, None, :]).reshape(-1, 4)], axis=1)[rows]
    ct, st = np.cos(theta) * radius, np.sin(theta) * radius
    xy = np.stack(
        [
            coef[:, 0] + coef[:, 2] * ct + coef[:, 3] * st,
            coef[:, 1] + coef[:, 4] * ct + coef[:, 5] * st,
        ],
        axis=1,
    )
    polys = np.asarray(shapely.polygons(shapely.linearrings(xy, indices=rows)), dtype=object)
    out[todo] = clip_to_window(polys, window)
    return out


def _ellipse_points(c: FloatArray, V: FloatArray, s: FloatArray, t: FloatArray) -> FloatArray:
    lx, ly = np.cos(t) * s[:, 0:1], np.sin(t) * s[:, 1:2]  # (n, t)
    x = c[:, 0:1] + V[:, 0, 0:1] * lx + V[:, 0, 1:2] * ly
    y = c[:, 1:2] + V[:, 1, 0:1] * lx + V[:, 1, 1:2] * ly
    return np.stack([x, y], axis=-1)


def intersect_groups(
    sets: QuadraticSets,
    groups: NDArray[np.intp],
    n_groups: int,
    window: tuple[float, float, float, float],
    eps: float,
    bound: Bound = "plain",
    *,
    batch: int = 64,
    method: Literal["arcs", "polygons"] = "arcs",
) -> NDArray[np.object_]:
    """The intersection of the sets of each group, clipped to the window, as polygons.

    Within ``eps`` of the exact intersection, from the side of ``bound``, like
    intersecting every set's polygon (same bound, same ``eps``), but only the sets
    that may cut the result take part. The active set starts with every strip and,
    in each of 64 directions ``u``, the ellipse of least support ``max_{x in E} u . x``
    (the intersection's support in direction ``u`` is at most that, so that ellipse
    is likely on its boundary) unless the window's own support is smaller. A set is
    left out once the current intersection ``I`` lies inside it, which is certain
    when every vertex of the convex polygon ``I`` lies in the exact set.  Leaving
    such a set out is exact for every bound: ``I`` lies inside the set, hence inside
    its outer polygon; and for ``"plain"``/``"inner"`` the result can only differ
    inside the set but outside its inscribed polygon, within ``eps`` of its
    boundary, where the new answer is the exact one.  For ``"plain"`` a vertex
    within ``eps`` of the set also counts as inside (an error within the bound).

    Each round intersects the active sets of every live group at once, by one of two
    methods (``method``):

    * ``"arcs"`` (the default): the boundary of the exact intersection, its arcs and
      segments found from the crossings of the sets' boundaries, drawn as one
      polygon (:func:`hexdesign._arcs.intersect_convex`; its docstring has the
      bound). Used while the ordered pairs of active sets are at most
      ``_ARC_PAIRS`` times the new sets; a round where it gives up (a near-tangency, an ellipse far
      larger than the window) falls back to polygons, from scratch.
    * ``"polygons"``: the current region intersected with the new sets' polygons
      (GEOS), each drawn within ``eps`` only where its error lune may reach the
      polygon of least supports.

    All groups advance together: each round builds its intersections and
    containment tests in a few vectorised calls.

    Parameters
    ----------
    sets
        Convex sets (ellipses, strips, all, empty).
    groups
        Group number of each set, shape (n,).
    n_groups
        Number of groups: the result has one geometry per group.
    batch
        Most sets added to a group in one round (the most violated first).
    method
        ``"arcs"`` or ``"polygons"`` (above); both keep the same bound.
    """
    out = np.full(n_groups, EMPTY, dtype=object)
    win = box(window)
    groups = np.asarray(groups, dtype=np.intp)
    has_empty = np.zeros(n_groups, dtype=bool)
    has_empty[groups[sets.kind == _EMPTY]] = True
    out[~has_empty] = win
    # The sets that matter, sorted by group: every set of a group without an empty one,
    # except those holding the whole plane.
    keep = np.flatnonzero(~has_empty[groups] & (sets.kind != _ALL))
    keep = keep[np.argsort(groups[keep], kind="stable")]
    if not len(keep):
        return out
    sub = sets.take(keep)
    grp = groups[keep]
    is_ell = sub.kind == _ELLIPSE
    active = ~is_ell  # strips are exact and cheap: always in
    ell = np.flatnonzero(is_ell)
    # Per group, the least support of its ellipses in each direction: the
    # intersection lies in {x : u_d . x <= least_d}.
    least = np.full((n_groups, len(_START_DIRS)), np.inf)
    if len(ell):
        xmin, ymin, xmax, ymax = window
        corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
        window_support = (corners @ _START_DIRS.T).max(axis=0)
        h = _support(sub.take(ell), _START_DIRS)
        present, begin = np.unique(grp[ell], return_index=True)  # grp is sorted
        least[present] = np.minimum.reduceat(h, begin, axis=0)
        binding = least < window_support
        active[ell[np.any((h == least[grp[ell]]) & binding[grp[ell]], axis=1)]] = True
    settled = np.zeros(len(sub), dtype=bool)
    new = active.copy()
    live = np.unique(grp)
    first = True
    while len(live):
        if method == "arcs" and _arc_pairs(grp, active, live) <= _ARC_PAIRS * np.sum(new):
            regions = _arc_round(sub, grp, active, live, window, eps, bound, least)
            if regions is None:  # a near-tangency or a huge ellipse: polygons instead
                return intersect_groups(
                    sets, groups, n_groups, window, eps, bound, batch=batch, method="polygons"
                )
        else:
            regions = _polygon_round(sub, grp, new, live, out, window, eps, bound, least, first)
        gone = shapely.is_empty(regions) | (shapely.area(regions) == 0.0)
        regions[gone] = EMPTY
        out[live] = regions
        live = live[~gone]
        new = _cutting(sub, grp, active, settled, live, out[live], eps, bound, batch)
        active |= new
        live = np.unique(grp[new])
        first = False
    return out


#: Ordered pairs of active sets (``k (k - 1)`` a group) per new set above which a round
#: intersects polygons instead of arcs: the arcs cost about 2 us a pair (each solved
#: once), the polygons about 55 us a new set (``python -m benchmarks``; docs/performance.md).
_ARC_PAIRS = 24


def _arc_pairs(grp: NDArray[np.intp], active: NDArray[np.bool_], live: NDArray[np.intp]) -> int:
    """Ordered pairs of active sets within the live groups: the arcs' work."""
    k = np.bincount(grp[active], minlength=int(grp.max(initial=-1)) + 1)[live]
    return int(np.sum(k * (k - 1)))


def _arc_round(
    sub: QuadraticSets,
    grp: NDArray[np.intp],
    active: NDArray[np.bool_],
    live: NDArray[np.intp],
    window: tuple[float, float, float, float],
    eps: float,
    bound: Bound,
    least: FloatArray,
) -> NDArray[np.object_] | None:
    """The intersection of the active sets of each live group, from its exact arcs
    (:func:`hexdesign._arcs.intersect_convex`); None where that gives up."""
    from hexdesign.sets.arcs import intersect_convex

    in_live = np.zeros(int(grp.max(initial=-1)) + 1, dtype=bool)
    in_live[live] = True
    act = np.flatnonzero(active & in_live[grp])
    rank = np.searchsorted(live, grp[act])
    kind = sub.kind[act]
    xmin, ymin, xmax, ymax = window
    size = max(xmax - xmin, ymax - ymin)
    ell = kind == _ELLIPSE
    thin = ell & (sub.semi[act].min(axis=1) <= _THIN * size)
    # Half-planes: the window's four sides in every group, and the strips' finite sides.
    wn = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    wl = np.array([xmax, -xmin, ymax, -ymin])
    st = np.flatnonzero(kind == _STRIP)
    su, slo, shi = sub.strips.u[act[st]], sub.strips.lo[act[st]], sub.strips.hi[act[st]]
    normal = np.concatenate([np.tile(wn, (len(live), 1)), su, -su])
    level = np.concatenate([np.tile(wl, len(live)), shi, -slo])
    hgroup = np.concatenate([np.repeat(np.arange(len(live)), 4), rank[st], rank[st]])
    finite = np.isfinite(level)
    # A set thinner than rounding has no area (as its polygon): its group is empty.
    e = act[ell & ~thin]
    outer_dirs = np.concatenate([_SUPPORT_DIRS, wn])
    outer_levels = np.concatenate([least[live][:, ::4], np.tile(wl, (len(live), 1))], axis=1)
    regions = intersect_convex(
        sub.center[e],
        sub.axes[e],
        sub.semi[e],
        rank[ell & ~thin],
        normal[finite],
        level[finite],
        hgroup[finite],
        len(live),
        eps,
        bound,
        (outer_dirs, outer_levels),
        scale_of(window),
        window,
    )
    if regions is not None and thin.any():
        regions[np.unique(rank[thin])] = EMPTY
    return regions


def _polygon_round(
    sub: QuadraticSets,
    grp: NDArray[np.intp],
    new: NDArray[np.bool_],
    live: NDArray[np.intp],
    out: NDArray[np.object_],
    window: tuple[float, float, float, float],
    eps: float,
    bound: Bound,
    least: FloatArray,
    first: bool,
) -> NDArray[np.object_]:
    """The current regions of the live groups cut by the polygons of their new sets."""
    # One vectorised polygon build and one intersection for every live group.
    idx = np.flatnonzero(new)
    # Inscribed polygons need to be sharp only where the intersection can be.
    hull = None if bound == "outer" else least[grp[idx]][:, ::4]
    polys = sub.take(idx).polygons(window, eps, bound, hull=hull)
    rank = np.searchsorted(live, grp[idx])  # row of each new polygon
    counts = np.bincount(rank, minlength=len(live))
    col = np.arange(len(idx)) - np.repeat(np.cumsum(counts) - counts, counts)
    # Missing entries are None, which intersection_all skips. The current region
    # is left out while it is still the window: every polygon is clipped to it.
    table = np.full((len(live), int(counts.max(initial=0)) + 1), None, dtype=object)
    table[:, 0] = out[live]
    if first:
        table[counts > 0, 0] = None
    table[rank, col + 1] = polys
    return np.asarray(shapely.intersection_all(table, axis=1), dtype=object).reshape(-1)


def _cutting(
    sub: QuadraticSets,
    grp: NDArray[np.intp],
    active: NDArray[np.bool_],
    settled: NDArray[np.bool_],
    live: NDArray[np.intp],
    regions: NDArray[np.object_],
    eps: float,
    bound: Bound,
    batch: int,
) -> NDArray[np.bool_]:
    """Inactive sets that may cut their group's convex region (at most ``batch`` a group, worst first).

    ``live`` (sorted) are the groups still to check and ``regions`` their current
    regions. Returns a mask over ``sub``. Sets proven to hold their region are
    marked in ``settled`` (in place): a region only shrinks from round to round, so
    they hold every later one too.
    """
    new = np.zeros(len(sub), dtype=bool)
    in_live = np.zeros(int(grp.max(initial=-1)) + 1, dtype=bool)
    in_live[live] = True
    rest = np.flatnonzero(~active & ~settled & in_live[grp])
    if not len(rest):
        return new
    cand = sub.take(rest)
    row = np.searchsorted(live, grp[rest])  # the row of each candidate's region
    if bound == "plain":
        slack = (1.0 + eps / cand.semi.max(axis=1)) ** 2
    else:
        slack = np.full(len(cand), 1.0 + 1e-12)
    verts, owner = shapely.get_coordinates(regions, return_index=True)
    n_verts = np.bincount(owner, minlength=len(live))
    # Cheap proofs first, with few points: an ellipse holding a polygon that holds
    # the region holds the region.  The bounding box, then a 16-gon of support lines.
    x0, y0, x1, y1 = shapely.bounds(regions).T
    corners = np.stack(
        [
            np.stack([x0, y0], 1),
            np.stack([x1, y0], 1),
            np.stack([x1, y1], 1),
            np.stack([x0, y1], 1),
        ],
        axis=1,
    )  # (groups, 4, 2)
    check = np.flatnonzero(_max_radius2(cand, corners[row]) > slack)
    many = n_verts[row[check]] > 2 * len(_SUPPORT_DIRS)
    if np.any(many):
        # Vertices come region by region, each region with some: one reduceat.
        level = np.maximum.reduceat(verts @ _SUPPORT_DIRS.T, np.cumsum(n_verts) - n_verts, axis=0)
        hull = _support_polygons(level)  # (groups, 16, 2)
        test = check[many]
        out16 = _max_radius2(cand.take(test), hull[row[test]]) > slack[test]
        check = np.sort(np.concatenate([check[~many], test[out16]]))
    settled[rest] = True
    if not len(check):
        return new
    # Vertices on an active ellipse's boundary must not re-activate its duplicates:
    # rounding is allowed, and for the plain bound up to eps (within the stated error).
    # Each region's vertices padded to the longest by repeating its first.
    start = np.cumsum(n_verts) - n_verts
    width = int(n_verts.max())
    pos = np.minimum(np.arange(width)[None, :], n_verts[:, None] - 1) + start[:, None]
    # In chunks of about 2^20 points: the gathered vertices would otherwise take
    # (candidates x vertices) memory at once.
    per = max((1 << 20) // width, 1)
    depth = np.concatenate(
        [
            _max_radius2(cand.take(part), verts[pos[row[part]]])
            for part in np.array_split(check, range(per, len(check), per))
        ]
    )
    cuts = depth > slack[check]
    cut, depth, crow = rest[check[cuts]], depth[cuts], row[check[cuts]]
    # The most violated first in each group: they usually make the rest redundant.
    order = np.lexsort((-depth, crow))
    cut, crow = cut[order], crow[order]
    first_of_row = np.searchsorted(crow, crow)
    take = np.arange(len(cut)) - first_of_row < batch
    settled[cut] = False
    new[cut[take]] = True
    return new


#: Directions of the first active sets of :func:`intersect_groups`.
#: (Every fourth is one of :data:`_SUPPORT_DIRS`.)
_START_DIRS = np.stack(
    [np.cos(np.arange(64) * np.pi * 2 / 64), np.sin(np.arange(64) * np.pi * 2 / 64)], axis=1
)


def _support(sets: QuadraticSets, dirs: FloatArray) -> FloatArray:
    """Support function ``max_{x in E} u . x`` of each ellipse in each direction, (n, d)."""
    # u . c + sqrt(u^T B u), B = V diag(s^2) V^T (batched 2 x 2 products are slow).
    V, s2, c = sets.axes, sets.semi**2, sets.center
    b00 = V[:, 0, 0] ** 2 * s2[:, 0] + V[:, 0, 1] ** 2 * s2[:, 1]
    b01 = V[:, 0, 0] * V[:, 1, 0] * s2[:, 0] + V[:, 0, 1] * V[:, 1, 1] * s2[:, 1]
    b11 = V[:, 1, 0] ** 2 * s2[:, 0] + V[:, 1, 1] ** 2 * s2[:, 1]
    ux, uy = dirs[:, 0], dirs[:, 1]
    # Two small matrix products: (n, 3) x (3, d) and (n, 2) x (2, d).
    q = matmul(np.stack([b00, b01, b11], axis=1), np.stack([ux * ux, 2.0 * ux * uy, uy * uy]))
    return matmul(c, np.ascontiguousarray(dirs.T)) + np.sqrt(np.maximum(q, 0.0))


_SUPPORT_DIRS = np.stack(
    [np.cos(np.arange(16) * np.pi / 8), np.sin(np.arange(16) * np.pi / 8)], axis=1
)


def _support_polygon(verts: FloatArray) -> FloatArray:
    """Corners of the 16-gon bounded by the support lines of ``verts``: it holds their hull."""
    return _support_polygons((verts @ _SUPPORT_DIRS.T).max(axis=0)[None])[0]


def _support_polygons(level: FloatArray) -> FloatArray:
    """Corners of the 16-gons ``{x : u_d . x <= level_d}``, levels (g, 16) -> (g, 16, 2).

    With ``level`` the support of a point set in the directions :data:`_SUPPORT_DIRS`,
    every line touches the set's hull, so consecutive lines meet at the corners of
    a 16-gon holding it.
    """
    u1, u2 = _SUPPORT_DIRS, np.roll(_SUPPORT_DIRS, -1, axis=0)
    h1, h2 = level, np.roll(level, -1, axis=1)
    det = u1[:, 0] * u2[:, 1] - u1[:, 1] * u2[:, 0]
    return np.stack(
        [(h1 * u2[:, 1] - u1[:, 1] * h2) / det, (u1[:, 0] * h2 - h1 * u2[:, 0]) / det], axis=-1
    )


def _concat_sets(parts: list[QuadraticSets]) -> QuadraticSets:
    return QuadraticSets(
        np.concatenate([p.kind for p in parts]),
        np.concatenate([p.center for p in parts]),
        np.concatenate([p.axes for p in parts]),
        np.concatenate([p.semi for p in parts]),
        Strips(
            np.concatenate([p.strips.u for p in parts]),
            np.concatenate([p.strips.lo for p in parts]),
            np.concatenate([p.strips.hi for p in parts]),
        ),
    )


def _max_radius2(sets: QuadraticSets, pts: FloatArray) -> FloatArray:
    """The largest squared normalised radius of the points in each ellipse (> 1: outside)."""
    return np.max(_radius2(sets, pts), axis=1)


def _radius2(sets: QuadraticSets, pts: FloatArray) -> FloatArray:
    """Squared normalised radius ``(x - c)^T A (x - c)`` of points in ellipses: (n, p).

    ``pts`` is (p, 2), the same points for every ellipse, or (n, p, 2), points per ellipse.
    """
    V, s = sets.axes, sets.semi
    with np.errstate(divide="ignore", invalid="ignore"):
        w = 1.0 / s**2
    a00 = V[:, 0, 0] ** 2 * w[:, 0] + V[:, 0, 1] ** 2 * w[:, 1]
    a01 = V[:, 0, 0] * V[:, 1, 0] * w[:, 0] + V[:, 0, 1] * V[:, 1, 1] * w[:, 1]
    a11 = V[:, 1, 0] ** 2 * w[:, 0] + V[:, 1, 1] ** 2 * w[:, 1]
    px, py = (pts[None, :, 0], pts[None, :, 1]) if pts.ndim == 2 else (pts[..., 0], pts[..., 1])
    rx = px - sets.center[:, 0, None]
    ry = py - sets.center[:, 1, None]
    return a00[:, None] * rx * rx + 2.0 * a01[:, None] * rx * ry + a11[:, None] * ry * ry
