r"""Exact verification of link interference (the ``"interference"`` kind of :mod:`hexdesign.check`).

Written from the 3-D geometry, independently of :mod:`hexdesign.constraints.interference`
(which builds regions; only the documented constant ``JOINT_FRACTION`` is shared). On a
segment the platform centre is ``C(lambda) = M1 + lambda g``; leg ``i`` runs from
``A_i = R1 a_i`` to ``B_i(lambda) = C(lambda) + r1 R b_i``.

One item per segment and pair of legs ``(i, j)``, ``legs=(i + 1, j + 1)``, quantity
``"clearance"``, a lower bound: ``value`` must be at least ``limit``, the link diameter.

* **Links of no thickness** (``limit = 0``): the lines are coplanar where the triple
  product ``det[A_j - A_i, A_iB_i, A_jB_j]`` vanishes, and it is *affine* in lambda, so
  at most one ``lambda_c`` (from its values at 0 and 1). There the segments meet iff
  the orientation vectors ``T1 = u_i x (A_j - A_i)``, ``T2 = u_i x (B_j - A_i)``,
  ``T3 = u_j x (A_i - A_j)``, ``T4 = u_j x (B_i - A_j)`` satisfy ``T1.T2 <= 0`` and
  ``T3.T4 <= 0`` (each segment's ends on both sides of the other's line, in their
  common plane, whatever its orientation). When the product vanishes for every
  lambda (coplanar along the whole segment, e.g. parallel chords), each ``T`` is
  affine in lambda and the two conditions are quadratic inequalities, solved in
  closed form. If they meet, ``value`` is minus the *depth*: the distance from the
  crossing point to the nearest of the four link ends (so ``value < 0``); ``where`` is
  ``lambda_c`` and ``failing`` is ``[lambda_c, lambda_c]`` (or the lambda intervals
  where they cross). Otherwise ``value`` is their smallest distance over the segment.
* **Thick links** (``limit = d``): ``value`` is the smallest distance between the axis
  segments over the segment, certified by branch and bound over lambda: with ``D`` the
  segment-segment distance, ``D(lambda)^2 - |g|^2 lambda^2`` is concave (a minimum over
  ``(s, t)`` of quadratics whose leading coefficient is ``((s - t)^2 - 1)|g|^2 <= 0``),
  so on an interval ``D^2`` is above the chord of that concave part plus ``|g|^2
  lambda^2``, a convex quadratic minimised in closed form. Intervals whose bound
  cannot beat the best value found by more than ``tol = 1e-9 * scale`` (``scale`` the
  largest of 1, the radii and the path coordinates) are dropped: the true minimum
  lies in ``[value - tol, value]``, and ``value`` is attained at ``where``. ``failing``
  holds the lambda intervals where ``D < d`` (certified with the same bound and the
  ``|g|``-Lipschitz upper bound, to ``1e-9`` in lambda; at most four, the rest merged
  into the last).
* **Links sharing a joint** (same alpha or same beta): the clearance is the smaller of
  the distance from link ``j`` to link ``i`` without its first ``JOINT_FRACTION`` (from
  the joint) and the same with ``i`` and ``j`` swapped; constraint
  ``"link_diameter beyond the shared joint"``. For links of no thickness it is reported
  but cannot fail (links that share a joint meet elsewhere only when collinear).
  Legs with the same alpha and beta coincide: ``value`` is minus the shorter link's
  length, on the whole segment.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from hexdesign.check.core import Batch, BoolArray, Context, FloatArray, dot, register
from hexdesign.geometry import base_directions, platform_directions
from hexdesign.model.problem import JOINT_FRACTION

__all__: list[str] = []

# Intervals kept in ``failing``; relative tolerance of the branch and bound.
_MAX_INTERVALS = 4
_REL_TOL = 1e-9
_LAMBDA_TOL = 1e-9
_MAX_ROUNDS = 80
_LOWER: tuple[Literal["lower"]] = ("lower",)


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return np.stack(
        [
            u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1],
            u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
            u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0],
        ],
        axis=-1,
    )


def _convex_min(
    F: FloatArray, U: FloatArray, W: FloatArray, poly: FloatArray, count: np.ndarray
) -> FloatArray:
    """``min |F + s U - t W|^2`` over the convex polygons ``poly`` (N, m, 2) of ``(s, t)``.

    The unconstrained minimiser if it lies inside, else the best point of an edge (a
    clamped one-dimensional quadratic). ``inf`` for an empty polygon (count < 3).
    """
    UU, UW, WW = dot(U, U), dot(U, W), dot(W, W)
    FU, FW, FF = dot(F, U), dot(F, W), dot(F, F)

    def q(s: FloatArray, t: FloatArray) -> FloatArray:
        return FF + s * s * UU + t * t * WW + 2.0 * (s * FU - t * FW - s * t * UW)

    N, m, _ = poly.shape
    best = np.full(N, np.inf)
    for k in range(m):
        live = k < count
        P = poly[:, k]
        Q = poly[np.arange(N), np.where(k + 1 < count, k + 1, 0)]
        ds, dt = Q[:, 0] - P[:, 0], Q[:, 1] - P[:, 1]
        # q(P + tau (Q - P)) = c2 tau^2 + c1 tau + c0
        c2 = ds * ds * UU + dt * dt * WW - 2.0 * ds * dt * UW
        c1 = 2.0 * (
            ds * (FU + P[:, 0] * UU - P[:, 1] * UW) - dt * (FW + P[:, 0] * UW - P[:, 1] * WW)
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(c2 > 0.0, np.clip(-c1 / (2.0 * c2), 0.0, 1.0), 0.0)
        tau = np.nan_to_num(tau)
        val = q(P[:, 0] + tau * ds, P[:, 1] + tau * dt)
        best = np.where(live, np.minimum(best, val), best)
    det = UU * WW - UW * UW
    ok = det > 1e-13 * UU * WW
    safe = np.where(ok, det, 1.0)
    s = np.where(ok, (UW * FW - WW * FU) / safe, 0.0)
    t = np.where(ok, (UU * FW - UW * FU) / safe, 0.0)
    inside = ok.copy()
    for k in range(m):
        P = poly[:, k]
        Q = poly[np.arange(N), np.where(k + 1 < count, k + 1, 0)]
        side = (Q[:, 0] - P[:, 0]) * (t - P[:, 1]) - (Q[:, 1] - P[:, 1]) * (s - P[:, 0])
        inside &= ~(k < count) | (side >= 0.0)
    inside &= count >= 3
    best = np.where(inside, np.minimum(best, q(s, t)), best)
    return np.where(count >= 3, np.maximum(best, 0.0), np.inf)


def _clip_poly(
    poly: FloatArray, count: np.ndarray, w: FloatArray, o: float
) -> tuple[FloatArray, np.ndarray]:
    """Clip convex polygons (N, m, 2) by the half-plane ``w . (s, t) + o >= 0``."""
    N, m, _ = poly.shape
    out = np.zeros((N, m + 1, 2))
    cnt = np.zeros(N, np.intp)
    for n in range(N):
        pts = poly[n, : count[n]]
        res = []
        for k in range(len(pts)):
            P, Q = pts[k], pts[(k + 1) % len(pts)]
            vp, vq = float(w @ P + o), float(w @ Q + o)
            if vp >= 0.0:
                res.append(P)
            if (vp >= 0.0) != (vq >= 0.0):
                res.append(P + (vp / (vp - vq)) * (Q - P))
        cnt[n] = len(res)
        if res:
            out[n, : len(res)] = res
    return out, cnt


# Half-width of the band |s - t| <= _BAND of link parameters near the diagonal, where the
# distance hardly depends on lambda (the points at equal fractions of the two links are
# a constant vector apart): there the bound uses the curvature _BAND^2 |g|^2.
_BAND = 1e-3


class _Links:
    """Items' geometry as flat arrays: ``A_i``, ``u_i(0)``, ``A_j``, ``u_j(0)``, ``g`` and ranges.

    The parameter box ``[s0, s1] x [t0, t1]`` is cut into three convex pieces: the band
    ``|s - t| <= _BAND`` and the two pieces beyond it.
    """

    def __init__(
        self,
        Ai: FloatArray,
        ui: FloatArray,
        Aj: FloatArray,
        uj: FloatArray,
        g: FloatArray,
        ranges: FloatArray,
    ) -> None:
        self.Ai, self.ui, self.Aj, self.uj, self.g = Ai, ui, Aj, uj, g
        kinds, self.kind = np.unique(ranges, axis=0, return_inverse=True)
        self.kind = self.kind.reshape(-1)
        boxes = np.stack(
            [
                np.stack([kinds[:, 0], kinds[:, 2]], -1),
                np.stack([kinds[:, 1], kinds[:, 2]], -1),
                np.stack([kinds[:, 1], kinds[:, 3]], -1),
                np.stack([kinds[:, 0], kinds[:, 3]], -1),
            ],
            axis=1,
        )
        four = np.full(len(kinds), 4)
        band, nb = _clip_poly(boxes, four, np.array([-1.0, 1.0]), _BAND)
        band, nb = _clip_poly(band, nb, np.array([1.0, -1.0]), _BAND)
        low, nl = _clip_poly(boxes, four, np.array([1.0, -1.0]), -_BAND)
        high, nh = _clip_poly(boxes, four, np.array([-1.0, 1.0]), -_BAND)
        self.pieces = [(band, nb), (low, nl), (high, nh)]

    def distance2(self, item: np.ndarray, lam: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Squared distance of the links of ``item`` at ``lam``: near the diagonal, and beyond it."""
        gl = self.g[item] * lam[:, None]
        U, W = self.ui[item] + gl, self.uj[item] + gl
        F = self.Ai[item] - self.Aj[item]
        k = self.kind[item]
        near = _convex_min(F, U, W, self.pieces[0][0][k], self.pieces[0][1][k])
        far = np.minimum(
            _convex_min(F, U, W, self.pieces[1][0][k], self.pieces[1][1][k]),
            _convex_min(F, U, W, self.pieces[2][0][k], self.pieces[2][1][k]),
        )
        return near, far


def _lower(
    a: FloatArray,
    b: FloatArray,
    na: FloatArray,
    nb: FloatArray,
    fa: FloatArray,
    fb: FloatArray,
    gg: FloatArray,
) -> FloatArray:
    """Lower bound of ``D^2`` on ``[a, b]`` from the values near and beyond the diagonal at its ends."""
    cn = _BAND * _BAND * gg
    near = _chord_bound(a, b, na - cn * a * a, nb - cn * b * b, cn)
    far = _chord_bound(a, b, fa - gg * a * a, fb - gg * b * b, gg)
    return np.minimum(
        np.where(np.isfinite(na + nb), near, np.inf), np.where(np.isfinite(fa + fb), far, np.inf)
    )


def _minimum(links: _Links, tol: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Certified ``min_lambda D`` of every item (within ``tol`` below) and where it is attained."""
    N = len(tol)
    gg = dot(links.g, links.g)
    grid = np.linspace(0.0, 1.0, 9)
    item = np.repeat(np.arange(N), len(grid))
    near, far = links.distance2(item, np.tile(grid, N))
    near, far = near.reshape(N, -1), far.reshape(N, -1)
    val = np.minimum(near, far)
    best = val.min(axis=1)
    best_lam = grid[np.argmin(val, axis=1)]
    it = np.repeat(np.arange(N), len(grid) - 1)
    a = np.tile(grid[:-1], N)
    b = np.tile(grid[1:], N)
    na, nb = near[:, :-1].ravel(), near[:, 1:].ravel()
    fa, fb = far[:, :-1].ravel(), far[:, 1:].ravel()
    for _ in range(_MAX_ROUNDS):
        lower = _lower(a, b, na, nb, fa, fb, gg[it])
        keep = np.sqrt(np.maximum(lower, 0.0)) < np.sqrt(best[it]) - tol[it]
        if not keep.any():
            break
        it, a, b = it[keep], a[keep], b[keep]
        na, nb, fa, fb = na[keep], nb[keep], fa[keep], fb[keep]
        mid = 0.5 * (a + b)
        nm, fm = links.distance2(it, mid)
        vm = np.minimum(nm, fm)
        order = np.lexsort((vm, it))
        first = order[np.r_[True, it[order][1:] != it[order][:-1]]]
        improve = vm[first] < best[it[first]]
        best[it[first[improve]]] = vm[first[improve]]
        best_lam[it[first[improve]]] = mid[first[improve]]
        it = np.concatenate([it, it])
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
        na, nb = np.concatenate([na, nm]), np.concatenate([nm, nb])
        fa, fb = np.concatenate([fa, fm]), np.concatenate([fm, fb])
    return np.sqrt(best), best_lam


def _chord_bound(
    a: FloatArray, b: FloatArray, pa: FloatArray, pb: FloatArray, gg: FloatArray
) -> FloatArray:
    """Lower bound on ``[a, b]`` of ``psi + gg lambda^2`` for a concave ``psi``: its chord plus ``gg lambda^2``."""
    slope = (pb - pa) / (b - a)
    with np.errstate(divide="ignore", invalid="ignore"):
        star = np.where(gg > 0.0, -slope / (2.0 * gg), np.where(slope > 0.0, a, b))
    star = np.clip(np.nan_to_num(star), a, b)
    return pa + slope * (star - a) + gg * star * star


def _failing(links: _Links, items: np.ndarray, d: float) -> FloatArray:
    """The lambda intervals where ``D < d`` for ``items``: (len(items), _MAX_INTERVALS, 2), NaN padded."""
    out = np.full((len(items), _MAX_INTERVALS, 2), np.nan)
    if len(items) == 0:
        return out
    d2 = d * d
    gg = dot(links.g, links.g)[items]
    K = np.sqrt(gg)  # D is |g|-Lipschitz in lambda
    n0 = 16
    grid = np.linspace(0.0, 1.0, n0 + 1)
    idx = np.repeat(np.arange(len(items)), n0 + 1)
    near, far = links.distance2(items[idx], np.tile(grid, len(items)))
    near, far = near.reshape(len(items), -1), far.reshape(len(items), -1)
    it = np.repeat(np.arange(len(items)), n0)
    a, b = np.tile(grid[:-1], len(items)), np.tile(grid[1:], len(items))
    na, nb = near[:, :-1].ravel(), near[:, 1:].ravel()
    fa, fb = far[:, :-1].ravel(), far[:, 1:].ravel()
    bad_it: list[np.ndarray] = []
    bad_a: list[FloatArray] = []
    bad_b: list[FloatArray] = []
    for _ in range(_MAX_ROUNDS):
        if len(it) == 0:
            break
        w = b - a
        lower = _lower(a, b, na, nb, fa, fb, gg[it])
        upper = 0.5 * (np.sqrt(np.minimum(na, fa)) + np.sqrt(np.minimum(nb, fb)) + K[it] * w)
        fails = upper < d
        fine = lower >= d2
        take = fails | ((w <= _LAMBDA_TOL) & ~fine)
        bad_it.append(it[take])
        bad_a.append(a[take])
        bad_b.append(b[take])
        rest = ~take & ~fine
        it, a, b = it[rest], a[rest], b[rest]
        na, nb, fa, fb = na[rest], nb[rest], fa[rest], fb[rest]
        mid = 0.5 * (a + b)
        nm, fm = links.distance2(items[it], mid)
        it = np.concatenate([it, it])
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
        na, nb = np.concatenate([na, nm]), np.concatenate([nm, nb])
        fa, fb = np.concatenate([fa, fm]), np.concatenate([fm, fb])
    if not bad_it:
        return out
    bi, ba, bb = np.concatenate(bad_it), np.concatenate(bad_a), np.concatenate(bad_b)
    order = np.lexsort((ba, bi))
    for k in np.unique(bi):
        rows = order[bi[order] == k]
        merged: list[list[float]] = []
        for lo, hi in zip(ba[rows], bb[rows], strict=True):
            if merged and lo <= merged[-1][1] + 1e-12:
                merged[-1][1] = max(merged[-1][1], float(hi))
            else:
                merged.append([float(lo), float(hi)])
        if len(merged) > _MAX_INTERVALS:
            merged = [*merged[: _MAX_INTERVALS - 1], [merged[_MAX_INTERVALS - 1][0], merged[-1][1]]]
        out[k, : len(merged)] = merged
    return out


def _nonpositive(c0: FloatArray, c1: FloatArray, c2: FloatArray) -> FloatArray:
    """``{lambda in [0, 1] : c2 lambda^2 + c1 lambda + c0 <= 0}`` as two intervals (N, 2, 2), NaN padded."""
    N = len(c0)
    out = np.full((N, 2, 2), np.nan)
    scale = np.abs(c0) + np.abs(c1) + np.abs(c2)
    quad = np.abs(c2) > 1e-12 * scale
    lin = ~quad & (np.abs(c1) > 1e-12 * scale)
    const = ~quad & ~lin
    out[const & (c0 <= 1e-12 * np.maximum(scale, 1e-300)), 0] = [0.0, 1.0]
    with np.errstate(divide="ignore", invalid="ignore"):
        root = -c0 / c1
        # linear: c1 lambda + c0 <= 0
        lo = np.where(c1 > 0, 0.0, root)
        hi = np.where(c1 > 0, root, 1.0)
        lo, hi = np.clip(lo, 0.0, 1.0), np.clip(hi, 0.0, 1.0)
        ok = lin & (lo <= hi)
        out[ok, 0, 0], out[ok, 0, 1] = lo[ok], hi[ok]
        disc = c1 * c1 - 4.0 * c2 * c0
        sq = np.sqrt(np.maximum(disc, 0.0))
        r1 = (-c1 - sq) / (2.0 * c2)
        r2 = (-c1 + sq) / (2.0 * c2)
        rlo, rhi = np.minimum(r1, r2), np.maximum(r1, r2)
    up = quad & (c2 > 0) & (disc >= 0)
    lo, hi = np.clip(rlo, 0.0, 1.0), np.clip(rhi, 0.0, 1.0)
    sel = up & (np.maximum(rlo, 0.0) <= np.minimum(rhi, 1.0))
    out[sel, 0, 0], out[sel, 0, 1] = lo[sel], hi[sel]
    down = quad & (c2 < 0)
    # outside the roots (everything if no real root)
    allr = down & (disc < 0)
    out[allr, 0] = [0.0, 1.0]
    two = down & (disc >= 0)
    left = two & (rlo >= 0.0)
    out[left, 0, 0], out[left, 0, 1] = 0.0, np.minimum(rlo[left], 1.0)
    right = two & (rhi <= 1.0)
    out[right, 1, 0], out[right, 1, 1] = np.maximum(rhi[right], 0.0), 1.0
    return out


def _intersect(p: FloatArray, q: FloatArray) -> FloatArray:
    """Pairwise intersections of two interval sets (N, 2, 2): (N, 4, 2), NaN where empty."""
    lo = np.maximum(p[:, :, None, 0], q[:, None, :, 0]).reshape(-1, 4)
    hi = np.minimum(p[:, :, None, 1], q[:, None, :, 1]).reshape(-1, 4)
    ok = lo <= hi  # False with NaN
    return np.where(ok[..., None], np.stack([lo, hi], axis=-1), np.nan)


def _crossings(
    Ai: FloatArray, ui0: FloatArray, Aj: FloatArray, uj0: FloatArray, g: FloatArray
) -> tuple[BoolArray, FloatArray, FloatArray, FloatArray]:
    """Whether zero-thickness links meet on the segment: (N,) flags, lambda, depth, intervals (N, 4, 2)."""
    N = len(Ai)
    w = Aj - Ai
    F0 = dot(w, _cross(ui0, uj0))
    F1 = dot(w, _cross(ui0 + g, uj0 + g))
    size = np.linalg.norm(w, axis=1) * np.maximum(
        np.linalg.norm(ui0, axis=1) * np.linalg.norm(uj0, axis=1),
        np.linalg.norm(ui0 + g, axis=1) * np.linalg.norm(uj0 + g, axis=1),
    )
    always = (np.abs(F0) <= 1e-12 * size) & (np.abs(F1) <= 1e-12 * size)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam_c = np.where(F0 != F1, F0 / (F0 - F1), 0.0)
    once = ~always & (F0 * F1 <= 0.0) & np.isfinite(lam_c)
    lam_c = np.clip(np.nan_to_num(lam_c), 0.0, 1.0)

    def orient(lam: FloatArray) -> tuple[FloatArray, FloatArray]:
        ui = ui0 + lam[:, None] * g
        uj = uj0 + lam[:, None] * g
        Bi, Bj = Ai + ui, Aj + uj
        T1 = _cross(ui, Aj - Ai)
        T2 = _cross(ui, Bj - Ai)
        T3 = _cross(uj, Ai - Aj)
        T4 = _cross(uj, Bi - Aj)
        return dot(T1, T2), dot(T3, T4)

    p, q = orient(lam_c)
    meet_once = once & (p <= 0.0) & (q <= 0.0)
    intervals = np.full((N, 4, 2), np.nan)
    intervals[meet_once, 0] = np.stack([lam_c, lam_c], axis=-1)[meet_once]
    lam = np.where(meet_once, lam_c, 0.0)
    if always.any():
        # Each orientation product is quadratic in lambda: from its values at 0, 1/2, 1.
        pv = [orient(np.full(N, t)) for t in (0.0, 0.5, 1.0)]
        sets = []
        for k in range(2):
            v0, vh, v1 = pv[0][k], pv[1][k], pv[2][k]
            c2 = 2.0 * (v0 + v1) - 4.0 * vh
            c1 = v1 - v0 - c2
            sets.append(_nonpositive(v0, c1, c2))
        both = _intersect(sets[0], sets[1])
        has = always & np.any(np.isfinite(both[..., 0]), axis=1)
        order = np.argsort(np.where(np.isfinite(both[..., 0]), both[..., 0], np.inf), axis=1)
        both = np.take_along_axis(both, order[..., None], axis=1)
        intervals[has] = both[has]
        length = np.nan_to_num(both[..., 1] - both[..., 0], nan=-1.0)
        pick = np.argmax(length, axis=1)
        mid = 0.5 * (both[np.arange(N), pick, 0] + both[np.arange(N), pick, 1])
        lam = np.where(has, mid, lam)
        meet_once = meet_once | has
    # Depth: distance from the crossing point to the nearest link end.
    ui = ui0 + lam[:, None] * g
    uj = uj0 + lam[:, None] * g
    a, b, c = dot(ui, ui), dot(ui, uj), dot(uj, uj)
    d1, d2 = dot(ui, Ai - Aj), dot(uj, Ai - Aj)
    den = a * c - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(den > 1e-13 * a * c, (b * d2 - c * d1) / den, 0.0)
        t = np.where(den > 1e-13 * a * c, (a * d2 - b * d1) / den, 0.0)
    s, t = np.clip(np.nan_to_num(s), 0.0, 1.0), np.clip(np.nan_to_num(t), 0.0, 1.0)
    li, lj = np.sqrt(a), np.sqrt(c)
    depth = np.minimum(np.minimum(s * li, (1 - s) * li), np.minimum(t * lj, (1 - t) * lj))
    return meet_once, lam, np.where(meet_once, depth, 0.0), intervals


@register("interference")
def _check_interference(context: Context) -> Batch:
    """Link interference on every segment, for every pair of legs."""
    problem = context.problem
    table = context.table
    n, n_seg, n_legs = len(context.R1), table.n_segments, table.n_legs
    if problem.interference is None or n_seg == 0 or n_legs < 2:
        empty = np.zeros((n, 0))
        return Batch(
            "interference", "clearance", (), (), [], np.zeros(0, np.intp), np.zeros(0, np.intp),
            empty, np.zeros(0), empty, np.zeros((n, 0, 3)), np.zeros((n, 0, _MAX_INTERVALS, 2)),
        )  # fmt: skip
    d = float(problem.interference.link_diameter)
    a = base_directions(problem)
    b = platform_directions(problem)
    pairs = []
    for i in range(n_legs):
        for j in range(i + 1, n_legs):
            base = bool(np.linalg.norm(a[i] - a[j]) <= 1e-9)
            plat = bool(np.linalg.norm(b[i] - b[j]) <= 1e-9)
            pairs.append(
                (i, j, "both" if base and plat else "base" if base else "platform" if plat else "")
            )
    P = len(pairs)
    LI = np.array([p[0] for p in pairs], np.intp)
    LJ = np.array([p[1] for p in pairs], np.intp)
    shared = np.array([p[2] for p in pairs], dtype=object)

    # Items: (design, segment, pair), flattened in that order.
    R1 = np.repeat(context.R1, n_seg * P)
    r1 = np.repeat(context.r1, n_seg * P)
    seg = np.tile(np.repeat(np.arange(n_seg), P), n)
    pk = np.tile(np.arange(P), n * n_seg)
    M1, g = table.start[seg], table.step[seg]
    Ai = R1[:, None] * table.base[LI[pk]]
    Aj = R1[:, None] * table.base[LJ[pk]]
    ui0 = M1 + r1[:, None] * table.platform[seg, LI[pk]] - Ai
    uj0 = M1 + r1[:, None] * table.platform[seg, LJ[pk]] - Aj
    N = len(R1)
    scale = np.maximum.reduce(
        [np.ones(N), np.abs(R1), np.abs(r1), np.abs(M1).max(axis=1), np.abs(M1 + g).max(axis=1)]
    )
    tol = _REL_TOL * scale

    # Link variants: the full links, or the two truncations of a shared-joint pair.
    f = JOINT_FRACTION
    sh = shared[pk]
    first = np.tile([0.0, 1.0, 0.0, 1.0], (N, 1))
    second = first.copy()
    base_sh, plat_sh = sh == "base", sh == "platform"
    first[base_sh] = [f, 1.0, 0.0, 1.0]
    second[base_sh] = [0.0, 1.0, f, 1.0]
    first[plat_sh] = [0.0, 1.0 - f, 0.0, 1.0]
    second[plat_sh] = [0.0, 1.0, 0.0, 1.0 - f]
    two = base_sh | plat_sh
    links = _Links(
        np.concatenate([Ai, Ai[two]]),
        np.concatenate([ui0, ui0[two]]),
        np.concatenate([Aj, Aj[two]]),
        np.concatenate([uj0, uj0[two]]),
        np.concatenate([g, g[two]]),
        np.concatenate([first, second[two]]),
    )
    owner = np.concatenate([np.arange(N), np.flatnonzero(two)])
    value_all, lam_all = _minimum(links, np.concatenate([tol, tol[two]]))
    value = np.full(N, np.inf)
    lam = np.zeros(N)
    order = np.argsort(-value_all)  # the smaller value written last
    value[owner[order]] = value_all[order]
    lam[owner[order]] = lam_all[order]
    which = np.zeros(N, np.intp)  # the variant giving the value
    which[owner[order]] = order
    failing = np.full((N, _MAX_INTERVALS, 2), np.nan)

    plain = sh == ""
    if d == 0.0:
        cross, lam_c, depth, intervals = _crossings(
            Ai[plain], ui0[plain], Aj[plain], uj0[plain], g[plain]
        )
        rows = np.flatnonzero(plain)[cross]
        value[rows] = -depth[cross]
        lam[rows] = lam_c[cross]
        failing[rows] = intervals[cross]
    else:
        low = np.flatnonzero((value < d) & (sh != "both"))
        if len(low):
            failing[low] = _failing(links, which[low], d)
    coincide = np.flatnonzero(sh == "both")
    if len(coincide):
        ends = np.stack(
            [
                np.linalg.norm(ui0[coincide], axis=1),
                np.linalg.norm(ui0[coincide] + g[coincide], axis=1),
            ]
        )
        value[coincide] = -ends.min(axis=0)
        lam[coincide] = np.argmin(ends, axis=0).astype(float)
        failing[coincide] = np.nan
        failing[coincide, 0] = [0.0, 1.0]

    m = n_seg * P
    point = M1 + lam[:, None] * g
    names = [
        "link_diameter" if s in ("", "both") else "link_diameter beyond the shared joint"
        for s in shared
    ]
    return Batch(
        kind="interference",
        quantity="clearance",
        constraint=names * n_seg,
        bound=_LOWER * m,
        legs=[(int(i) + 1, int(j) + 1) for _ in range(n_seg) for i, j in zip(LI, LJ, strict=True)],
        trajectory=np.repeat(table.trajectory, P),
        segment=np.repeat(table.segment, P),
        value=value.reshape(n, m),
        limit=np.full(m, d),
        lam=lam.reshape(n, m),
        point=point.reshape(n, m, 3),
        failing=failing.reshape(n, m, _MAX_INTERVALS, 2),
    )
