r"""The intersection of ellipses and half-planes, drawn from its exact boundary arcs.

The intersection ``I`` of convex sets is convex, and its boundary is made of arcs
of the ellipses and segments of the half-planes' lines that lie in every other
set. This module finds those pieces exactly (up to rounding) and draws ``I`` as
the convex hull of points on them; it is what
:func:`hexdesign.planar.intersect_groups` uses instead of intersecting one polygon
per set (which costs a GEOS overlay per set and far more vertices: each polygon
is fine wherever it might matter, this hull only where ``I``'s boundary is).

**The pieces.** Ellipse ``i`` is ``p_i(t) = c_i + V_i diag(s_i) (cos t, sin t)``.
In the unit frame of ellipse ``j``, ``y = diag(1 / s_j) V_j^T (x - c_j)``, the
point ``p_i(t)`` is ``e + F (cos t, sin t)`` and it lies in ``E_j`` iff

.. math:: g(t) = |e + F u(t)|^2 - 1
               = a_0 + a_1 \cos t + b_1 \sin t + a_2 \cos 2t + b_2 \sin 2t \le 0,

a trigonometric polynomial of degree two (at most four roots). A half-plane's
line meets ellipse ``i`` where ``A cos t + B sin t = C``, in closed form. Between
two consecutive breakpoints (roots) of ellipse ``i`` no other set's boundary is
crossed, so the arc is in ``I`` or not as its midpoint is; the arcs kept are
``I``'s boundary on ellipse ``i``. Breakpoints outside a known outer bound of
``I`` (the caller's half-planes, grown by a margin far above rounding) are
dropped first: the ends of kept arcs are points of ``I``, so the arcs' status
is still constant between the breakpoints left. A line's part in ``I`` is an
interval, from a quadratic per ellipse and a linear bound per half-plane.

**The roots of g** are isolated with certainty, not guessed from samples: ``g``
is sampled at 64 angles, and on an interval of half-width ``h`` about its
midpoint ``m`` (Taylor's bounds, with ``D_2 = |(a_1, b_1)| + 4 |(a_2, b_2)|`` and
``D_3 = |(a_1, b_1)| + 8 |(a_2, b_2)|`` bounding ``|g''|`` and ``|g'''|``)

* there is no root if ``|g(m)| > |g'(m)| h + D_2 h^2 / 2``;
* there is at most one if ``|g'(m)| > |g''(m)| h + D_3 h^2 / 2`` (``g'`` keeps its
  sign): one exactly when ``g`` changes sign, found by safeguarded Newton steps;
* otherwise the interval is split in four, up to 16 times (down to 2e-11 rad: the
  two crossings of an ellipse a million times longer than the window are about
  1e-6 rad apart). An interval still undecided (a tangency: ``g`` and ``g'``
  vanish together), more than 64 undecided intervals a pair (two ellipses equal
  but for rounding) or Newton steps that do not settle make the whole call give
  up: the caller then intersects polygons.

Two ellipses equal to rounding (``g`` identically zero) have no breakpoints: the
midpoint tests, with a slack of 1e-12 in ``|y|^2``, keep the arcs of both.

**The polygon and its bound.** Each kept arc is split
at the multiples of ``delta0 / per`` inside it and at its ends (``delta0 = 2 pi /
64``, ``per = ceil(delta0 / (2 need))``: the grid of the ellipse polygons of
:mod:`hexdesign.planar`, so that concentric copies of an ellipse share vertices),
``need`` the half-angle whose chord error ``s_max (1 - cos need)`` (or tangent
error ``s_max (1 / cos need - 1)``) is ``eps``. For ``"plain"`` and ``"inner"`` the
points are the parts' ends, on the boundary of ``I``: their convex hull is inside
``I`` (``I`` is convex), and every point of ``I`` outside the hull lies in the lune
of a chord, within ``eps`` of the boundary. For ``"outer"`` the points are the
arcs' ends and the corners where consecutive tangents meet: the hull holds every
arc (each part lies in the triangle of its chord and tangents) and so ``I``, and
each corner lies within ``eps`` of a point of a kept arc, hence of ``I``.

**Checks.** The ends of every piece are tested against every set of their group;
one outside a set by more than rounding (``1e-9`` of the coordinates' scale) makes
the call give up too, as does an ellipse more than 1e8 times the scale (its points
round badly; the polygon path refines it instead). Vertices within rounding of a
side of the window (of the coordinates, and of ``|c| + s`` for the points of long
ellipses) are put on it; ``"outer"`` polygons, whose tangent corners may stick out
by up to ``eps``, are clipped to it.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.sets.linalg import matmul

FloatArray = NDArray[np.float64]

__all__ = ["intersect_convex"]

# Samples of each pair's crossing function over the circle, and the coarsest chord.
_SAMPLES = 64
# Splits (by _SPLIT) of an interval where a root pair cannot be ruled out, before giving up.
_LEVELS = 16
_SPLIT = 4
# Undecided intervals per pair beyond which the isolation gives up at once (a pair
# equal but for rounding is undecided everywhere; a near-tangency only near it).
_OPEN_PER_PAIR = _SAMPLES
# Safeguarded Newton steps for a bracketed simple root (quadratic convergence).
_NEWTON = 12
# Relative slack of the membership tests (|y|^2 <= 1 + _SLACK): rounding.
_SLACK = 1e-12
# Pairs whose crossing function is below this (relative) everywhere are the same ellipse.
_COINCIDENT = 1e-13
# The ends of the pieces may lie outside a set by this fraction of the scale (rounding), else give up.
_VERIFY = 1e-9
# Ellipses larger than this many times the scale round badly: left to the polygon path.
_HUGE = 1e8
# Chunks of membership tests, in (points x sets).
_CHUNK = 1 << 20

# Vertices beyond which the arcs give up (the polygon path refines, or refuses).
_MAX_VERTICES = 20_000_000
# Unit normals whose cross product is below this are parallel lines.
_PARALLEL = 1e-12

_EMPTY = shapely.Polygon()


def intersect_convex(
    center: FloatArray,
    axes: FloatArray,
    semi: FloatArray,
    egroup: NDArray[np.intp],
    normal: FloatArray,
    level: FloatArray,
    hgroup: NDArray[np.intp],
    n_groups: int,
    eps: float,
    bound: str,
    outer: tuple[FloatArray, FloatArray],
    scale: float,
    window: tuple[float, float, float, float] | None = None,
) -> NDArray[np.object_] | None:
    """Per group, the intersection of its ellipses and half-planes as a convex polygon.

    Parameters
    ----------
    center, axes, semi : (n, 2), (n, 2, 2), (n, 2)
        Ellipses ``c + V diag(s) (cos t, sin t)`` (``axes`` columns: unit vectors).
    egroup : (n,)
        Group of each ellipse.
    normal, level, hgroup : (k, 2), (k,), (k,)
        Half-planes ``{x : normal . x <= level}`` (unit normals, finite levels)
        and their groups. Every group must have bounded ones (a window).
    n_groups
        Groups ``0 .. n_groups - 1``; the result has one geometry per group.
    eps, bound
        The polygon's error bound and side (``"plain"``, ``"inner"`` or ``"outer"``).
    outer : (d, 2), (n_groups, d)
        Directions ``u`` and levels ``H``: ``{x : u . x <= H}`` holds the group's
        intersection (a window, least supports). Only used to skip breakpoints.
    scale
        The coordinates' scale (window size and distance from the origin).
    window
        A box every group's intersection lies in (among its half-planes): vertices
        within rounding of its sides are put on them, and ``"outer"`` polygons are
        clipped to it.

    Returns
    -------
    Polygons (empty where the intersection has no area), or None when the arcs
    cannot be resolved or checked (near-tangencies, huge ellipses): intersect
    polygons instead.
    """
    center = np.asarray(center, float)
    n_ell = len(center)
    if n_ell and float(semi.max()) > _HUGE * scale:
        return None
    W = axes * semi[:, None, :]  # p(t) = c + W u(t)
    with np.errstate(divide="ignore"):
        Winv = np.swapaxes(axes, 1, 2) / semi[:, :, None]  # y = Winv (x - c)
    e_order = np.argsort(egroup, kind="stable")
    center, W, Winv, semi, egroup = (
        center[e_order],
        W[e_order],
        Winv[e_order],
        semi[e_order],
        np.asarray(egroup)[e_order],
    )
    h_order = np.argsort(hgroup, kind="stable")
    normal, level, hgroup = normal[h_order], level[h_order], np.asarray(hgroup)[h_order]
    ecount = np.bincount(egroup, minlength=n_groups)
    estart = np.cumsum(ecount) - ecount
    hcount = np.bincount(hgroup, minlength=n_groups)
    hstart = np.cumsum(hcount) - hcount
    sets = _Sets(center, Winv, semi, estart, ecount, normal, level, hstart, hcount)

    breaks = _breakpoints(sets, W, egroup, outer, scale)
    if breaks is None:
        return None
    owner, t = breaks
    ta, tb, arc_owner = _arcs(owner, t, n_ell)
    mid = _points(center, W, arc_owner, 0.5 * (ta + tb), 1.0)
    keep = sets.inside(mid, egroup[arc_owner], arc_owner, _SLACK, 0.0)
    ta, tb, arc_owner = ta[keep], tb[keep], arc_owner[keep]

    seg_pts, seg_grp = _segments(sets, n_groups)
    # The check: the ends of every piece in every set of its group, up to rounding.
    ends = np.concatenate(
        [_points(center, W, arc_owner, ta, 1.0), _points(center, W, arc_owner, tb, 1.0), seg_pts]
    )
    ends_grp = np.concatenate([egroup[arc_owner], egroup[arc_owner], seg_grp])
    if not np.all(sets.inside(ends, ends_grp, None, 0.0, _VERIFY * scale)):
        return None
    drawn = _arc_vertices(center, W, semi, arc_owner, ta, tb, eps, bound)
    if drawn is None:
        return None
    arc_pts, arc_grp = drawn
    pts = np.concatenate([arc_pts, seg_pts])
    grp = np.concatenate([egroup[arc_owner][arc_grp], seg_grp])
    if window is not None:
        # Within rounding: of the coordinates, and of the points of the ellipses
        # (c + W u rounds to a few ulps of |c| + s, far above the window's for a
        # long ellipse).
        reach = float(np.max(np.abs(center).max(axis=1) + semi.max(axis=1), initial=0.0))
        pts = _onto_window(pts, window, 1e-12 * scale + 8 * np.finfo(float).eps * reach)
    out = _hulls(pts, grp, n_groups)
    if window is not None and bound == "outer":
        _clip_to_window(out, window)
    return out


def _breakpoints(
    sets: _Sets,
    W: FloatArray,
    egroup: NDArray[np.intp],
    outer: tuple[FloatArray, FloatArray],
    scale: float,
) -> tuple[NDArray[np.intp], FloatArray] | None:
    """Breakpoints on each ellipse (owner, angle): its crossings with the other ellipses
    and the lines that may lie in the intersection; None when they cannot be resolved."""
    center, Winv = sets.center, sets.Winv
    owner_e, t_e = _ellipse_crossings(center, W, Winv, egroup, sets.estart, sets.ecount)
    if owner_e is None:
        return None
    owner_h, t_h = _line_crossings(
        center, W, egroup, sets.normal, sets.level, sets.hstart, sets.hcount
    )
    owner = np.concatenate([owner_e, owner_h])
    t = np.mod(np.concatenate([t_e, t_h]), 2 * np.pi)
    # Only breakpoints that may lie in the intersection matter.
    dirs, limits = outer
    pts = _points(center, W, owner, t, 1.0)
    margin = 1e-7 * scale
    may = np.all(
        matmul(pts, np.ascontiguousarray(dirs.T)) <= limits[egroup[owner]] + margin, axis=1
    )
    return owner[may], t[may]


def _clip_to_window(out: NDArray[np.object_], window: tuple[float, float, float, float]) -> None:
    """Tangent corners of outer polygons may lie up to eps outside the window: clip (exact)."""
    xmin, ymin, xmax, ymax = window
    b = shapely.bounds(out)
    over = (b[:, 0] < xmin) | (b[:, 1] < ymin) | (b[:, 2] > xmax) | (b[:, 3] > ymax)
    if over.any():
        clipped = np.asarray(shapely.clip_by_rect(out[over], *window), dtype=object)
        flat = shapely.get_type_id(clipped) != 3
        clipped[flat] = _EMPTY
        out[over] = clipped


def _onto_window(
    pts: FloatArray, window: tuple[float, float, float, float], near: float
) -> FloatArray:
    """Points within ``near`` of a side of the window (inside or out) put on it.

    The ends of arcs cut by a side, and the vertices of the segments along it,
    come out within rounding of it: on it they keep the polygon inside the
    window, and the window's sides straight.
    """
    xmin, ymin, xmax, ymax = window
    x, y = pts[:, 0], pts[:, 1]
    x = np.where(np.abs(x - xmin) <= near, xmin, np.where(np.abs(x - xmax) <= near, xmax, x))
    y = np.where(np.abs(y - ymin) <= near, ymin, np.where(np.abs(y - ymax) <= near, ymax, y))
    return np.stack([x, y], axis=1)


class _Sets:
    """The ellipses and half-planes of every group, sorted by group, for membership tests."""

    def __init__(
        self,
        center: FloatArray,
        Winv: FloatArray,
        semi: FloatArray,
        estart: NDArray[np.intp],
        ecount: NDArray[np.intp],
        normal: FloatArray,
        level: FloatArray,
        hstart: NDArray[np.intp],
        hcount: NDArray[np.intp],
    ) -> None:
        self.center, self.Winv = center, Winv
        self.smin = np.minimum(semi[:, 0], semi[:, 1])
        self.estart, self.ecount = estart, ecount
        self.normal, self.level, self.hstart, self.hcount = normal, level, hstart, hcount

    def inside(
        self,
        pts: FloatArray,
        grp: NDArray[np.intp],
        skip_ell: NDArray[np.intp] | None,
        slack: float,
        tol: float,
    ) -> NDArray[np.bool_]:
        """Whether each point is in every set of its group (but the one it is on).

        Inside an ellipse: ``|y|^2 <= 1 + slack`` or within ``tol`` (absolute) of it
        along its smallest semi-axis, ``|y| <= 1 + tol / s_min``; a half-plane:
        ``normal . x <= level + tol``.
        """
        out = np.ones(len(pts), dtype=bool)
        kmax = int(self.ecount.max(initial=0))
        if kmax and len(pts):
            per = max(_CHUNK // kmax, 1)
            for lo in range(0, len(pts), per):
                sl = slice(lo, lo + per)
                g = grp[sl]
                col = np.arange(kmax)
                valid = col[None, :] < self.ecount[g][:, None]
                idx = np.where(valid, self.estart[g][:, None] + col[None, :], 0)
                if skip_ell is not None:
                    valid &= idx != skip_ell[sl][:, None]
                rel = pts[sl][:, None, :] - self.center[idx]
                Wi = self.Winv[idx]
                y0 = Wi[..., 0, 0] * rel[..., 0] + Wi[..., 0, 1] * rel[..., 1]
                y1 = Wi[..., 1, 0] * rel[..., 0] + Wi[..., 1, 1] * rel[..., 1]
                r2 = y0 * y0 + y1 * y1
                lim = (1.0 + tol / self.smin[idx]) ** 2 + slack
                out[sl] &= np.all((r2 <= lim) | ~valid, axis=1)
        hmax = int(self.hcount.max(initial=0))
        if hmax and len(pts):
            col = np.arange(hmax)
            valid = col[None, :] < self.hcount[grp][:, None]
            idx = np.where(valid, self.hstart[grp][:, None] + col[None, :], 0)
            n = self.normal[idx]
            val = n[..., 0] * pts[:, 0:1] + n[..., 1] * pts[:, 1:2] - self.level[idx]
            out &= np.all((val <= tol + slack * np.abs(self.level[idx])) | ~valid, axis=1)
        return out


def _points(
    center: FloatArray,
    W: FloatArray,
    owner: NDArray[np.intp],
    t: FloatArray,
    radius: FloatArray | float,
) -> FloatArray:
    """``c + W (cos t, sin t) radius`` of ellipse ``owner`` at each ``t``."""
    ct, st = np.cos(t) * radius, np.sin(t) * radius
    Wo, co = W[owner], center[owner]
    return np.stack(
        [
            co[:, 0] + Wo[:, 0, 0] * ct + Wo[:, 0, 1] * st,
            co[:, 1] + Wo[:, 1, 0] * ct + Wo[:, 1, 1] * st,
        ],
        axis=1,
    )


def _pairs_within(
    group: NDArray[np.intp], start: NDArray[np.intp], count: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """All ``(a, b)``, ``a`` an element of ``group``'s order and ``b`` an index of the
    sorted batch of ``start``/``count``, in the same group."""
    k = count[group]
    a = np.repeat(np.arange(len(group)), k)
    b = np.repeat(start[group], k) + (np.arange(len(a)) - np.repeat(np.cumsum(k) - k, k))
    return a, b


def _ellipse_crossings(
    center: FloatArray,
    W: FloatArray,
    Winv: FloatArray,
    egroup: NDArray[np.intp],
    estart: NDArray[np.intp],
    ecount: NDArray[np.intp],
) -> tuple[NDArray[np.intp], FloatArray] | tuple[None, None]:
    """The parameters on each ellipse where it crosses another ellipse of its group.

    Each pair once: the roots ``t`` on ellipse ``i`` of ``g`` (in ``j``'s unit frame),
    and on ``j`` the angles of the same points ``e + F u(t)`` in its frame.
    """
    pi, pj = _pairs_within(egroup, estart, ecount)
    other = pi < pj
    pi, pj = pi[other], pj[other]
    if not len(pi):
        return np.zeros(0, np.intp), np.zeros(0)
    d = center[pi] - center[pj]
    Wj, Wi = Winv[pj], W[pi]
    e0 = Wj[:, 0, 0] * d[:, 0] + Wj[:, 0, 1] * d[:, 1]
    e1 = Wj[:, 1, 0] * d[:, 0] + Wj[:, 1, 1] * d[:, 1]
    f00 = Wj[:, 0, 0] * Wi[:, 0, 0] + Wj[:, 0, 1] * Wi[:, 1, 0]
    f01 = Wj[:, 0, 0] * Wi[:, 0, 1] + Wj[:, 0, 1] * Wi[:, 1, 1]
    f10 = Wj[:, 1, 0] * Wi[:, 0, 0] + Wj[:, 1, 1] * Wi[:, 1, 0]
    f11 = Wj[:, 1, 0] * Wi[:, 0, 1] + Wj[:, 1, 1] * Wi[:, 1, 1]
    q00 = f00 * f00 + f10 * f10
    q11 = f01 * f01 + f11 * f11
    q01 = f00 * f01 + f10 * f11
    ee = e0 * e0 + e1 * e1
    coef = np.stack(
        [
            ee - 1.0 + 0.5 * (q00 + q11),
            2.0 * (f00 * e0 + f10 * e1),
            2.0 * (f01 * e0 + f11 * e1),
            0.5 * (q00 - q11),
            q01,
        ],
        axis=1,
    )
    size = 1.0 + ee + q00 + q11
    same = np.all(np.abs(coef) <= _COINCIDENT * size[:, None], axis=1)
    keep = ~same
    coef, pi, pj, size = coef[keep], pi[keep], pj[keep], size[keep]
    frame = (e0[keep], e1[keep], f00[keep], f01[keep], f10[keep], f11[keep])
    r1 = np.hypot(coef[:, 1], coef[:, 2])
    r2 = np.hypot(coef[:, 3], coef[:, 4])
    d2, d3 = r1 + 4.0 * r2, r1 + 8.0 * r2  # bounds on |g''| and |g'''|
    # Level 0: the 64 samples and the midpoints between them, as matrix products.
    w = 2 * np.pi / _SAMPLES
    G = matmul(coef, _B0)
    ga, gb = G, np.roll(G, -1, axis=1)
    pair = np.repeat(np.arange(len(pi)), _SAMPLES)
    a = np.tile(_T0, len(pi))
    ga, gb = ga.ravel(), gb.ravel()
    gm, dm, ddm = (matmul(coef, basis).ravel() for basis in (_BM, _DM, _DDM))
    brackets: list[tuple[NDArray[np.intp], FloatArray, FloatArray, FloatArray, FloatArray]] = []
    for level in range(_LEVELS + 1):
        if not len(pair):
            break
        if level:
            c = coef[pair]
            ga = _trig(c, a)[0]
            gb = _trig(c, a + w)[0]
            gm, dm, ddm = _trig(c, a + 0.5 * w)
        # Taylor at the midpoint m, h = w / 2: |g(t) - g(m)| <= |g'(m)| h + D2 h^2 / 2,
        # so no root where |g(m)| exceeds that; |g'(t) - g'(m)| <= |g''(m)| h + D3 h^2 / 2,
        # so one root at most where |g'(m)| exceeds that. With a margin for rounding.
        h = 0.5 * w
        fuzz = 1e-14 * size[pair]
        no_root = np.abs(gm) > (np.abs(dm) * h + d2[pair] * (h * h / 2)) * (1.0 + 1e-12) + fuzz
        mono = np.abs(dm) > (np.abs(ddm) * h + d3[pair] * (h * h / 2)) * (1.0 + 1e-12) + fuzz
        root = ~no_root & mono & (ga * gb <= 0.0)
        brackets.append((pair[root], a[root], a[root] + w, ga[root], gb[root]))
        open_ = ~no_root & ~mono
        pair, a = pair[open_], a[open_]
        if len(pair) > _OPEN_PER_PAIR * len(pi):
            return None, None  # undecided almost everywhere: equal ellipses but for rounding
        w = w / _SPLIT
        pair = np.repeat(pair, _SPLIT)
        a = np.repeat(a, _SPLIT) + np.tile(np.arange(_SPLIT) * w, len(a))
    if len(pair):
        return None, None  # a near-tangency: leave it to the polygons
    if not brackets:
        return np.zeros(0, np.intp), np.zeros(0)
    bp, lo, hi, glo, ghi = (np.concatenate(parts) for parts in zip(*brackets, strict=True))
    roots = _newton(coef[bp], lo, hi, glo, ghi)
    if roots is None:
        return None, None
    e0, e1, f00, f01, f10, f11 = (f[bp] for f in frame)
    ct, st = np.cos(roots), np.sin(roots)
    on_j = np.arctan2(e1 + f10 * ct + f11 * st, e0 + f00 * ct + f01 * st)
    return np.concatenate([pi[bp], pj[bp]]), np.concatenate([roots, on_j])


def _basis(t: FloatArray) -> FloatArray:
    """``(1, cos t, sin t, cos 2t, sin 2t)`` as rows, (5, len(t))."""
    return np.stack([np.ones_like(t), np.cos(t), np.sin(t), np.cos(2 * t), np.sin(2 * t)])


def _dbasis(t: FloatArray) -> FloatArray:
    """The derivative of :func:`_basis`."""
    return np.stack(
        [np.zeros_like(t), -np.sin(t), np.cos(t), -2 * np.sin(2 * t), 2 * np.cos(2 * t)]
    )


def _ddbasis(t: FloatArray) -> FloatArray:
    """The second derivative of :func:`_basis`."""
    return -np.stack([np.zeros_like(t), np.cos(t), np.sin(t), 4 * np.cos(2 * t), 4 * np.sin(2 * t)])


_T0: FloatArray = np.arange(_SAMPLES, dtype=float) * (2 * np.pi / _SAMPLES)
_B0 = _basis(_T0)
_BM = _basis(_T0 + np.pi / _SAMPLES)
_DM = _dbasis(_T0 + np.pi / _SAMPLES)
_DDM = _ddbasis(_T0 + np.pi / _SAMPLES)


def _trig(c: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``g(t)``, ``g'(t)`` and ``g''(t)`` of the trigonometric polynomials ``c`` (n, 5)."""
    ct, st = np.cos(t), np.sin(t)
    c2, s2 = ct * ct - st * st, 2.0 * st * ct
    g = c[:, 0] + c[:, 1] * ct + c[:, 2] * st + c[:, 3] * c2 + c[:, 4] * s2
    dg = -c[:, 1] * st + c[:, 2] * ct + 2.0 * (c[:, 4] * c2 - c[:, 3] * s2)
    ddg = -c[:, 1] * ct - c[:, 2] * st - 4.0 * (c[:, 3] * c2 + c[:, 4] * s2)
    return g, dg, ddg


def _newton(
    c: FloatArray, lo: FloatArray, hi: FloatArray, glo: FloatArray, ghi: FloatArray
) -> FloatArray | None:
    """The root of ``g`` in each bracket ``[lo, hi]`` (one, simple; ``g`` there ``glo``,
    ``ghi``): Newton steps from the secant's root, bisection when a step leaves.

    None when the steps have not settled to 1e-14 after ``_NEWTON`` of them."""
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(ghi != glo, lo - glo * (hi - lo) / (ghi - glo), 0.5 * (lo + hi))
    x = np.clip(x, lo, hi)
    for _ in range(_NEWTON):
        gx, dx, _ = _trig(c, x)
        below = (gx < 0.0) == (glo < 0.0)  # x is on lo's side of the root
        lo = np.where(below, x, lo)
        glo = np.where(below, gx, glo)
        hi = np.where(below, hi, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - gx / dx
        inside = (step >= lo) & (step <= hi)
        x_new = np.where(gx == 0.0, x, np.where(inside, step, 0.5 * (lo + hi)))
        done = np.max(np.abs(x_new - x), initial=0.0) <= 1e-14
        x = x_new
        if done:
            return x
    return None  # not converged (bisection steps): let the caller give up


def _line_crossings(
    center: FloatArray,
    W: FloatArray,
    egroup: NDArray[np.intp],
    normal: FloatArray,
    level: FloatArray,
    hstart: NDArray[np.intp],
    hcount: NDArray[np.intp],
) -> tuple[NDArray[np.intp], FloatArray]:
    """The parameters on each ellipse where it crosses a line of its group: closed form."""
    ei, hl = _pairs_within(egroup, hstart, hcount)
    n = normal[hl]
    A = n[:, 0] * W[ei, 0, 0] + n[:, 1] * W[ei, 1, 0]
    B = n[:, 0] * W[ei, 0, 1] + n[:, 1] * W[ei, 1, 1]
    C = level[hl] - n[:, 0] * center[ei, 0] - n[:, 1] * center[ei, 1]
    R = np.hypot(A, B)
    ok = np.abs(C) <= R
    ei, A, B, C, R = ei[ok], A[ok], B[ok], C[ok], R[ok]
    phi = np.arctan2(B, A)
    half = np.arccos(np.clip(C / R, -1.0, 1.0))
    return np.concatenate([ei, ei]), np.concatenate([phi - half, phi + half])


def _arcs(
    owner: NDArray[np.intp], t: FloatArray, n_ell: int
) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """Arcs between consecutive breakpoints of each ellipse; a whole ellipse for none."""
    order = np.lexsort((t, owner))
    owner, t = owner[order], t[order]
    nxt = np.arange(1, len(t) + 1)
    last = np.ones(len(t), dtype=bool)
    last[:-1] = owner[1:] != owner[:-1]
    first = np.flatnonzero(np.concatenate([[True], owner[1:] != owner[:-1]])) if len(t) else nxt
    # The last breakpoint of an ellipse wraps round to its first, one turn on.
    first_of = np.repeat(first, np.diff(np.concatenate([first, [len(t)]])))
    nxt = np.where(last, first_of, np.minimum(nxt, len(t) - 1))
    tb = np.where(last, t[nxt] + 2 * np.pi, t[nxt])
    bare = np.flatnonzero(np.bincount(owner, minlength=n_ell) == 0)
    ta = np.concatenate([t, np.zeros(len(bare))])
    tb = np.concatenate([tb, np.full(len(bare), 2 * np.pi)])
    return ta, tb, np.concatenate([owner, bare])


def _arc_vertices(
    center: FloatArray,
    W: FloatArray,
    semi: FloatArray,
    owner: NDArray[np.intp],
    ta: FloatArray,
    tb: FloatArray,
    eps: float,
    bound: str,
) -> tuple[FloatArray, NDArray[np.intp]] | None:
    """The polygon's points on the kept arcs, and the arc of each (see the module's bound).

    None for more than ``_MAX_VERTICES`` points."""
    smax = semi[owner].max(axis=1)
    ratio = np.clip(eps / smax, 0.0, 1.0)
    if bound == "outer":
        need = 2.0 * np.arctan(np.sqrt(ratio / (2.0 + ratio)))
    else:
        need = 2.0 * np.arcsin(np.sqrt(ratio / 2.0))
    # Sub-chords of 1 / per of a 64th of a turn, on one grid per ellipse (that of
    # planar's ellipse polygons, so that an ellipse and a concentric copy of it give
    # the same vertices), and the arc's two ends.
    delta0 = 2 * np.pi / _SAMPLES
    with np.errstate(divide="ignore"):
        per = np.clip(np.ceil(delta0 / (2 * need)), 1, 1 << 40)
    h = delta0 / per
    k0 = np.floor(ta / h) + 1
    k1 = np.ceil(tb / h) - 1
    inner = np.maximum(k1 - k0 + 1, 0)
    if float(inner.sum()) > _MAX_VERTICES:
        return None
    count = inner.astype(np.intp) + 2
    arc = np.repeat(np.arange(len(owner)), count)
    pos = np.arange(len(arc)) - np.repeat(np.cumsum(count) - count, count)
    theta = np.where(
        pos == 0, ta[arc], np.where(pos == count[arc] - 1, tb[arc], (k0[arc] + pos - 1) * h[arc])
    )
    if bound == "outer":
        # The two ends, and the corner between the tangents at consecutive points.
        nxt = np.flatnonzero(pos < count[arc] - 1)
        gap = theta[nxt + 1] - theta[nxt]
        ends = np.flatnonzero((pos == 0) | (pos == count[arc] - 1))
        radius = np.concatenate([1.0 / np.cos(0.5 * gap), np.ones(len(ends))])
        theta = np.concatenate([theta[nxt] + 0.5 * gap, theta[ends]])
        arc = np.concatenate([arc[nxt], arc[ends]])
    else:
        radius = np.ones(len(arc))
    return _points(center, W, owner[arc], theta, radius), arc


def _segments(sets: _Sets, n_groups: int) -> tuple[FloatArray, NDArray[np.intp]]:
    """The ends of each line's part in its group's intersection, and their groups.

    Line ``l`` is ``x0 + tau d``; every other set of its group bounds ``tau`` (one
    row per line, padded to the largest group).
    """
    nh = len(sets.normal)
    if not nh:
        return np.zeros((0, 2)), np.zeros(0, np.intp)
    hgroup = np.repeat(np.arange(n_groups), sets.hcount)
    n, h = sets.normal, sets.level
    x0 = n * h[:, None]
    d = np.stack([-n[:, 1], n[:, 0]], axis=1)
    # The other half-planes: (n_m . d) tau <= level_m - n_m . x0.
    col = np.arange(int(sets.hcount.max()))
    valid = col[None, :] < sets.hcount[hgroup][:, None]
    mj = np.where(valid, sets.hstart[hgroup][:, None] + col[None, :], 0)
    valid &= mj != np.arange(nh)[:, None]
    nm = n[mj]
    a = nm[..., 0] * d[:, 0:1] + nm[..., 1] * d[:, 1:2]
    b = h[mj] - (nm[..., 0] * x0[:, 0:1] + nm[..., 1] * x0[:, 1:2])
    # Lines within 1e-12 rad of parallel meet beyond the window unless they are
    # within rounding of each other there: parallel, up to rounding.
    par = np.abs(a) <= _PARALLEL
    with np.errstate(divide="ignore", invalid="ignore"):
        r = b / a
    hi = np.min(np.where(valid & ~par & (a > 0.0), r, np.inf), axis=1)
    lo = np.max(np.where(valid & ~par & (a < 0.0), r, -np.inf), axis=1)
    slack = _PARALLEL * (np.abs(h[mj]) + np.abs(h)[:, None])
    empty = np.any(valid & par & (b < -slack), axis=1)
    # The ellipses: |f + tau q|^2 <= 1, f = Winv (x0 - c), q = Winv d.
    kmax = int(sets.ecount.max(initial=0))
    if kmax:
        col = np.arange(kmax)
        valid = col[None, :] < sets.ecount[hgroup][:, None]
        ej = np.where(valid, sets.estart[hgroup][:, None] + col[None, :], 0)
        Wj = sets.Winv[ej]
        rel = x0[:, None, :] - sets.center[ej]
        f0 = Wj[..., 0, 0] * rel[..., 0] + Wj[..., 0, 1] * rel[..., 1]
        f1 = Wj[..., 1, 0] * rel[..., 0] + Wj[..., 1, 1] * rel[..., 1]
        q0 = Wj[..., 0, 0] * d[:, 0:1] + Wj[..., 0, 1] * d[:, 1:2]
        q1 = Wj[..., 1, 0] * d[:, 0:1] + Wj[..., 1, 1] * d[:, 1:2]
        alpha = q0 * q0 + q1 * q1
        beta = f0 * q0 + f1 * q1
        gamma = f0 * f0 + f1 * f1 - 1.0
        disc = beta * beta - alpha * gamma
        empty |= np.any(valid & (disc < 0.0), axis=1)
        root = np.sqrt(np.maximum(disc, 0.0))
        # Both roots without cancellation: qq = -(beta + sign(beta) root).
        qq = -(beta + np.copysign(root, beta))
        with np.errstate(divide="ignore", invalid="ignore"):
            r1 = qq / alpha
            r2 = np.where(qq != 0.0, gamma / qq, r1)
        lo = np.maximum(lo, np.max(np.where(valid, np.minimum(r1, r2), -np.inf), axis=1))
        hi = np.minimum(hi, np.min(np.where(valid, np.maximum(r1, r2), np.inf), axis=1))
    keep = ~empty & (lo <= hi) & np.isfinite(lo) & np.isfinite(hi)
    idx = np.flatnonzero(keep)
    ends = np.concatenate([x0[idx] + lo[idx, None] * d[idx], x0[idx] + hi[idx, None] * d[idx]])
    return ends, np.concatenate([hgroup[idx], hgroup[idx]])


def _hulls(pts: FloatArray, grp: NDArray[np.intp], n_groups: int) -> NDArray[np.object_]:
    """The polygon of each group's points (in convex position); empty where it has no area.

    The points are put in order of angle around their centroid (inside their hull),
    after dropping those within rounding of the previous one (a corner found from
    both its sides): with every angular gap in ``(0, pi)`` the ring is star-shaped
    about the centroid, hence simple, and convex up to rounding. Groups where that
    fails get GEOS's convex hull.
    """
    out = np.full(n_groups, _EMPTY, dtype=object)
    if not len(pts):
        return out
    count = np.bincount(grp, minlength=n_groups).astype(float)
    with np.errstate(invalid="ignore"):
        cx = np.bincount(grp, pts[:, 0], minlength=n_groups) / count
        cy = np.bincount(grp, pts[:, 1], minlength=n_groups) / count
    rx, ry = pts[:, 0] - cx[grp], pts[:, 1] - cy[grp]
    ang = np.arctan2(ry, rx)  # in [-pi, pi]
    order = np.argsort(grp * 8.0 + ang)
    pts, rank, ang = pts[order], grp[order], ang[order]
    x, y = pts[:, 0], pts[:, 1]
    size = max(float(np.max(np.abs(rx))), float(np.max(np.abs(ry))), 1e-300)
    dup = np.zeros(len(pts), dtype=bool)
    dup[1:] = (
        (rank[1:] == rank[:-1])
        & (np.abs(x[1:] - x[:-1]) <= 1e-12 * size)
        & (np.abs(y[1:] - y[:-1]) <= 1e-12 * size)
    )
    if dup.any():
        pts, rank, ang = pts[~dup], rank[~dup], ang[~dup]
    n = np.bincount(rank, minlength=n_groups)
    first = np.cumsum(n) - n
    gap = np.empty(len(ang))
    gap[:-1] = ang[1:] - ang[:-1]
    has = n > 0
    last = first + n - 1
    gap[last[has]] = ang[first[has]] + 2 * np.pi - ang[last[has]]
    bad = n < 3
    bad[rank[~((gap > 0.0) & (gap < np.pi))]] = True
    sel = ~bad[rank]
    good = np.flatnonzero(~bad)
    if len(good):
        rings = shapely.linearrings(pts[sel], indices=np.searchsorted(good, rank[sel]))
        out[good] = shapely.polygons(rings)
    retry = np.flatnonzero(bad & (n >= 3))
    if len(retry):
        sel = np.isin(rank, retry)
        mp = shapely.multipoints(pts[sel], indices=np.searchsorted(retry, rank[sel]))
        out[retry] = shapely.convex_hull(mp)
        flat = shapely.area(out[retry]) <= 0.0
        out[retry[flat]] = _EMPTY
    return out
