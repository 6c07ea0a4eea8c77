"""Links with thickness: a certified quadtree on the clearance ``G(x) = min_lambda D``.

See the section "Links with thickness" of :mod:`hexdesign.constraints.interference`.
"""

from __future__ import annotations

import hashlib
import math
import threading
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from functools import partial

import numpy as np
import shapely

from hexdesign.constraints import Context
from hexdesign.constraints.interference.common import (
    CHUNK,
    FIRST_CELLS,
    MAX_LEVEL,
    PASS_FRACTION,
    THICK_RELATIVE_TOLERANCE,
    BoolArray,
    FloatArray,
    IntArray,
    ObjectArray,
    Pair,
    Segments,
    clip_polygons,
    det3,
    dot3,
    polygons_from,
    rect_coords,
)
from hexdesign.constraints.interference.exact import normalise_planes
from hexdesign.geometry import base_directions, platform_directions
from hexdesign.model.errors import ProblemTooLargeError
from hexdesign.model.problem import JOINT_FRACTION, Problem
from hexdesign.sets import overlay
from hexdesign.sets.planar import EMPTY, polygonal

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
    kappa: FloatArray  # bound on the largest eigenvalue of L^T L, see the module docstring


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


def _spectral_kappa(
    ai: FloatArray, aj: FloatArray, pi: FloatArray, pj: FloatArray, var: _Variants
) -> FloatArray:
    """Per variant, the largest eigenvalue of ``L^T L`` over its parameter box and every
    segment (``ai`` (V, 3), ``pi`` (V, S, 3)), at least 1 (and at most the Frobenius
    bound of :func:`_variants`).

    ``L = [(1 - s) a_i - (1 - t) a_j, s p_i - t p_j]`` is affine in ``(s, t)`` and its
    spectral norm convex, so the largest value is at a corner of the box.
    """
    out = np.ones(len(var.pair))
    for s in (var.s0, var.s1):
        for t in (var.t0, var.t1):
            c1 = (1.0 - s)[:, None] * ai - (1.0 - t)[:, None] * aj  # (V, 3)
            c2 = s[:, None, None] * pi - t[:, None, None] * pj  # (V, S, 3)
            A = np.sum(c1 * c1, axis=-1)[:, None]
            C = np.sum(c2 * c2, axis=-1)
            B = np.sum(c1[:, None, :] * c2, axis=-1)
            top = 0.5 * (A + C) + np.sqrt((0.5 * (A - C)) ** 2 + B * B)
            out = np.maximum(out, top.max(axis=1, initial=0.0))
    # Rounding: a hair above the exact value, never above the Frobenius bound.
    return np.minimum(out * (1.0 + 1e-12), np.maximum(var.kappa, out))


def _static_closest(
    P0: FloatArray, d1: FloatArray, Q0: FloatArray, d2: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Closest parameters ``(s, t)`` in [0, 1]^2 of ``P0 + s d1`` and ``Q0 + t d2`` (Ericson)."""
    r = P0 - Q0
    a, e = dot3(d1, d1), dot3(d2, d2)
    b, c, f = dot3(d1, d2), dot3(d1, r), dot3(d2, r)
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
    s0: FloatArray | float,
    s1: FloatArray | float,
    t0: FloatArray | float,
    t1: FloatArray | float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``min |f0 + s u_i - t u_j|^2`` over ``s in [s0, s1], t in [t0, t1], lambda in [0, 1]``.

    ``u_i = ui0 + lambda g``, ``u_j = uj0 + lambda g``; arrays (n, 3) and (n,) (or scalar
    ranges). Returns the
    squared distance and the minimising ``(s, t, lambda)``, each (n,), by enumerating the
    faces of the box (module docstring); every candidate is an actual configuration,
    evaluated through the Gram matrix of ``(f0, ui0, uj0, g)``.
    """
    ff, fu, fv, fg = dot3(f0, f0), dot3(f0, ui0), dot3(f0, uj0), dot3(f0, g)
    uu, uv, ug = dot3(ui0, ui0), dot3(ui0, uj0), dot3(ui0, g)
    vv, vg, gg = dot3(uj0, uj0), dot3(uj0, g), dot3(g, g)
    n = len(f0)
    # The 12 candidates' parameters and values, rows in the order they are generated.
    cand_s, cand_t, cand_l, cand_v = np.empty((4, 12, n))
    count = 0

    def candidate(s: FloatArray | float, t: FloatArray | float, lam: FloatArray) -> None:
        nonlocal count
        s = np.minimum(np.maximum(s, s0), s1)
        t = np.minimum(np.maximum(t, t0), t1)
        lam = np.minimum(np.maximum(lam, 0.0), 1.0)
        w = lam * (s - t)
        val = (
            ff + s * s * uu + t * t * vv + w * w * gg
            + 2.0 * (s * fu - t * fv + w * fg - s * t * uv + s * w * ug - t * w * vg)
        )  # fmt: skip
        cand_s[count], cand_t[count], cand_l[count] = s, t, lam
        cand_v[count] = val
        count += 1

    def safe(
        num: FloatArray, den: FloatArray, ok: BoolArray | bool, fallback: FloatArray | float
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
    nu0 = det3(f0, ui0, uj0)
    nu1 = det3(f0, g, uj0 - ui0)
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
    # The least candidate (the first of equal ones; NaN never wins, a row of NaN gives 0).
    vals = np.where(np.isnan(cand_v), np.inf, cand_v)
    win = np.argmin(vals, axis=0)
    cols = np.arange(n)
    found = vals[win, cols] < np.inf
    bs, bt, bl = (np.where(found, c[win, cols], 0.0) for c in (cand_s, cand_t, cand_l))
    # The winner again from the vectors: the Gram form loses digits near contact.
    f = f0 + bs[:, None] * ui0 - bt[:, None] * uj0 + (bl * (bs - bt))[:, None] * g
    return dot3(f, f), bs, bt, bl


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

    def _directions(
        self, v: IntArray, s: IntArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``a_i, a_j`` (n, 3) or (1, 3) and ``p_i, p_j`` (n, 3) of rows ``(v, s)``: with one
        variant (as :func:`_quadtree` runs) the base directions broadcast, not gathered."""
        if len(self.ai) == 1:
            return self.ai, self.aj, self.pi[0][s], self.pj[0][s]
        return self.ai[v], self.aj[v], self.pi[v, s], self.pj[v, s]

    def squared_clearance(
        self, v: IntArray, s: IntArray, R1: FloatArray, r1: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``G2`` of variant ``v`` on segment ``s`` at designs ``(R1, r1)``; and its minimiser (n, 3)."""
        n = len(v)
        if n > CHUNK:  # cache-sized pieces: the arithmetic is memory bound
            D2 = np.empty(n)
            cfg = np.empty((n, 3))
            for k in range(0, n, CHUNK):
                part = slice(k, k + CHUNK)
                D2[part], cfg[part] = self.squared_clearance(v[part], s[part], R1[part], r1[part])
            return D2, cfg
        ai, aj, pi, pj = self._directions(v, s)
        M1, g = self.M1[s], self.g[s]
        f0 = R1[:, None] * (ai - aj)
        ui0 = M1 + r1[:, None] * pi - R1[:, None] * ai
        uj0 = M1 + r1[:, None] * pj - R1[:, None] * aj
        var = self.var
        box = (var.s0, var.s1, var.t0, var.t1)
        # One variant: its parameter ranges as scalars (broadcast, the same values).
        s0, s1, t0, t1 = (float(b[0]) for b in box) if len(var.s0) == 1 else (b[v] for b in box)
        D2, ss, tt, lam = _min_over_lambda(f0, ui0, uj0, g, s0, s1, t0, t1)
        return D2, np.stack([ss, tt, lam], axis=-1)

    def configuration_map(
        self, v: IntArray, s: IntArray, cfg: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``f(s, t, lambda; x) = L x + m`` for configurations (n, 3): ``L`` (n, 3, 2), ``m`` (n, 3)."""
        ss, tt, lam = cfg[:, 0, None], cfg[:, 1, None], cfg[:, 2, None]
        ai, aj, pi, pj = self._directions(v, s)
        col1 = (1.0 - ss) * ai - (1.0 - tt) * aj
        col2 = ss * pi - tt * pj
        m = (ss - tt) * (self.M1[s] + lam * self.g[s])
        return np.stack([col1, col2], axis=-1), m

    def only(self, v: int) -> _ThickData:
        """The data of variant ``v`` alone (its index becomes 0)."""
        k = slice(v, v + 1)
        var = self.var
        return _ThickData(
            self.ai[k], self.aj[k], self.pi[k], self.pj[k], self.M1, self.g,
            _Variants(*(getattr(var, f.name)[k] for f in fields(var))),
        )  # fmt: skip

    def digest(self, *extra: object) -> str:
        """A key of the data and ``extra`` (for :func:`_variant_leaves`' cache)."""
        h = hashlib.blake2b(digest_size=20)
        for arr in (self.ai, self.aj, self.pi, self.pj, self.M1, self.g):
            h.update(np.ascontiguousarray(arr).tobytes())
        for f in fields(self.var):
            h.update(np.ascontiguousarray(getattr(self.var, f.name)).tobytes())
        h.update(repr(extra).encode())
        return h.hexdigest()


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


def gap_budget(d: float, tau: float) -> float:
    """The largest gap ``e`` between certified bounds of ``G2`` that keeps ``|G - d| <= tau``.

    A design the polygons classify wrongly has ``low < d^2 <= up`` and ``G^2`` in
    ``[low, up]`` with ``up - low <= e``. If ``G >= d``, ``G - d <= e / (2 d)``; if
    ``G < d``, ``G^2 >= d^2 - e`` and ``d - G <= d - sqrt(d^2 - e)``. Both are at most
    ``tau`` for ``e = tau (2 d - tau)`` when ``tau < d`` (``2 tau d`` otherwise: then
    ``d - G <= d <= tau``), about twice the ``tau d`` of dividing by ``d`` alone.

    >>> gap_budget(3.0, 0.5)
    2.75
    """
    return tau * (2.0 * d - tau) if tau < d else 2.0 * tau * d


def clearance_error(e: float, d: float) -> float:
    """The clearance error, in length units, of a gap ``e`` between bounds of ``G2``
    (see :func:`gap_budget`, whose budget it maps back to ``tau``).

    >>> round(clearance_error(gap_budget(3.0, 0.01), 3.0), 12)
    0.01
    """
    return max(d - math.sqrt(max(d * d - e, 0.0)), e / (2.0 * d))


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


def _cell_lower_bound(
    D2: FloatArray, kappa: FloatArray, h: FloatArray, target: float = math.inf
) -> FloatArray:
    """A lower bound of ``G2`` over each cell from its corner values (n, 4): concavity and Lipschitz.

    Rows whose cheap bounds (the least corner value less ``kappa h^2 / 2``, and the
    Lipschitz bound) already reach ``target`` keep them: what the callers compare with
    ``target`` is then decided without the triangles' minimum (never above it).
    """
    lo = D2.min(axis=1)
    lip = np.sqrt(np.maximum(lo, 0.0)) - np.sqrt(kappa) * h / math.sqrt(2.0)
    out = np.maximum(lo - 0.5 * kappa * h * h, np.where(lip > 0.0, lip * lip, 0.0))
    rest = np.flatnonzero(out < target)
    if len(rest) == 0:
        return out
    D2, kappa, h = D2[rest], kappa[rest], h[rest]
    v0, v1, v2, v3 = D2[:, 0], D2[:, 1], D2[:, 2], D2[:, 3]
    # The planes through the corners of each triangle, in closed form (corners at
    # (+-c, +-c) from the centre, c = h / 2): both take (v0 + v2) / 2 at the centre.
    alpha = 0.5 * (v0 + v2) - 0.5 * kappa * h * h
    c = 0.5 * h
    tri_min = np.full(len(D2), np.inf)

    def lb(bx: FloatArray, by: FloatArray, x: FloatArray, y: FloatArray) -> FloatArray:
        return alpha + bx * x + by * y + kappa * (x * x + y * y)

    # The least of the convex LB over a triangle: at the unconstrained minimiser if it is
    # inside, else on an edge, at the minimiser's projection on it. Triangle (0, 1, 2) is
    # -c <= y <= x <= c, triangle (0, 2, 3) is -c <= x <= y <= c; both have the diagonal.
    for bx, by, low in (
        ((v1 - v0) / h, (v2 - v1) / h, True),
        ((v2 - v3) / h, (v3 - v0) / h, False),
    ):
        sx, sy = -bx / (2.0 * kappa), -by / (2.0 * kappa)
        t = np.clip(0.5 * (sx + sy), -c, c)
        best = lb(bx, by, t, t)
        px, py = np.clip(sx, -c, c), np.clip(sy, -c, c)
        edge = (bx, by, c, py) if low else (bx, by, -c, py)  # x = c, or x = -c
        best = np.minimum(best, lb(*edge))
        edge = (bx, by, px, -c) if low else (bx, by, px, c)  # y = -c, or y = c
        best = np.minimum(best, lb(*edge))
        inside = (-c <= sy) & (sy <= sx) & (sx <= c) if low else (-c <= sx) & (sx <= sy) & (sy <= c)
        best = np.where(inside, np.minimum(best, lb(bx, by, sx, sy)), best)
        tri_min = np.minimum(tri_min, best)
    out[rest] = np.maximum(out[rest], tri_min)
    return out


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
    band_values: (
        FloatArray  # (n, 4): the clipped squared clearance H at their corners (n, 5 centred)
    )
    band_centred: bool  # the band cells split at their centres (values at the centre last)
    band_error: FloatArray  # (V,): per variant, the largest max_T max (UB - ell) over band cells
    kink: IntArray  # (n, 3): variant, ix, iy of the cells (at band_level) refined further
    kink_forbidden: tuple[IntArray, FloatArray]  # variant, rect of forbidden cells inside them
    kink_final: _Final
    error: float  # a posteriori: the largest clearance error, in length units


@dataclass
class _Cells:
    """The cells of one level: variant and grid position of each, and its (cell, segment) rows."""

    v: IntArray
    x: IntArray
    y: IntArray
    cs_cell: IntArray  # (n_cs,): the cell of each (cell, segment) row
    cs_seg: IntArray  # (n_cs,): its segment


@dataclass
class _Tree:
    """What :func:`_quadtree` accumulates over the levels (see :class:`_Leaves`)."""

    forb: list[IntArray] = field(default_factory=list)
    allow: list[IntArray] = field(default_factory=list)
    kink_fv: list[IntArray] = field(default_factory=list)
    kink_fr: list[FloatArray] = field(default_factory=list)
    finals: list[_Final] = field(default_factory=list)
    band: IntArray = field(default_factory=lambda: np.zeros((0, 3), np.intp))
    band_values: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))
    band_error: FloatArray = field(default_factory=lambda: np.zeros(0))
    kink: IntArray = field(default_factory=lambda: np.zeros((0, 3), np.intp))
    band_level: int = -1
    band_centred: bool = False
    worst: float = 0.0

    def leaves(self, level: int) -> _Leaves:
        def cat(parts: list[IntArray], width: int) -> IntArray:
            return np.concatenate(parts) if parts else np.zeros((0, width), np.intp)

        return _Leaves(
            self.band_level if self.band_level >= 0 else level,
            cat(self.forb, 4),
            cat(self.allow, 4),
            self.band,
            self.band_values,
            self.band_centred,
            self.band_error,
            self.kink,
            (
                np.concatenate(self.kink_fv) if self.kink_fv else np.zeros(0, np.intp),
                np.concatenate(self.kink_fr) if self.kink_fr else np.zeros((0, 4)),
            ),
            _cat_final(self.finals),
            self.worst,
        )


@dataclass(frozen=True)
class _Corners:
    """The squared clearance at the corners of a level's cells (see :func:`_corner_values`)."""

    D2: FloatArray  # (n_cs * 4,): per (cell, segment) row and corner, that segment's value
    uniq: IntArray  # (u, 4): the evaluated (variant, segment, ix, iy)
    cfg: FloatArray  # (u, 3): the minimising configuration of each
    H: FloatArray  # (n_cells, 4): per cell corner, the least value over the segments there
    corner_eval: IntArray  # (n_cells, 4): the row of ``uniq`` that gave it
    code: IntArray  # (u,): sorted integer keys of ``uniq`` (see :func:`_corner_values`)
    values: FloatArray  # (u,): the value of each


def _first_cells(V: int, nx: int, ny: int, segs: IntArray) -> _Cells:
    gx, gy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    cell_v = np.repeat(np.arange(V), nx * ny)
    return _Cells(
        cell_v,
        np.tile(gx.ravel(), V),
        np.tile(gy.ravel(), V),
        np.repeat(np.arange(len(cell_v)), len(segs)),
        np.tile(segs, len(cell_v)),
    )


def _corner_values(
    data: _ThickData,
    cells: _Cells,
    h: float,
    origin: tuple[float, float],
    grid: tuple[int, int],
    parent: _Corners | None,
) -> _Corners:
    """Evaluate every (variant, segment, corner) once; one value per grid vertex.

    The value of a vertex is the least over every segment evaluated there, with its
    configuration. A segment below d2 at a vertex is active in every cell around it,
    so neighbours agree wherever it matters; a value below a cell's own is still a
    valid corner value for its lower bound, and any configuration an upper bound.
    ``grid``: the vertices per side at this level; a vertex of the ``parent`` level (both
    indices even) keeps the value and configuration evaluated there (the same design:
    ``(i / 2) (2 h) == i h`` exactly).
    """
    xmin, ymin = origin
    cs_cell = cells.cs_cell
    vx = (cells.x[cs_cell, None] + _CORNERS[None, :, 0]).ravel().astype(np.int64)
    vy = (cells.y[cs_cell, None] + _CORNERS[None, :, 1]).ravel().astype(np.int64)
    cv = np.repeat(cells.v[cs_cell], 4).astype(np.int64)
    seg = np.repeat(cells.cs_seg, 4).astype(np.int64)
    # Integer keys (vertex major, segment minor): one sort gives the evaluations and,
    # from their sorted keys, the vertices.
    nx, ny, ns = grid[0], grid[1], len(data.M1)
    vertex_code = (cv * nx + vx) * ny + vy
    code, inverse = np.unique(vertex_code * ns + seg, return_inverse=True)
    inverse = inverse.reshape(-1)
    u_vertex = code // ns
    u_seg = code - u_vertex * ns
    u_y = u_vertex % ny
    u_x = (u_vertex // ny) % nx
    u_v = u_vertex // (nx * ny)
    uniq = np.stack([u_v, u_seg, u_x, u_y], axis=1).astype(np.intp)
    D2u = np.empty(len(code))
    cfgu = np.empty((len(code), 3))
    todo = np.arange(len(code))
    if parent is not None and len(parent.code):
        even = np.flatnonzero((u_x % 2 == 0) & (u_y % 2 == 0))
        pnx, pny = (nx - 1) // 2 + 1, (ny - 1) // 2 + 1
        pcode = ((u_v[even] * pnx + u_x[even] // 2) * pny + u_y[even] // 2) * ns + u_seg[even]
        at = np.minimum(np.searchsorted(parent.code, pcode), len(parent.code) - 1)
        found = parent.code[at] == pcode
        D2u[even[found]] = parent.values[at[found]]
        cfgu[even[found]] = parent.cfg[at[found]]
        known = np.zeros(len(code), bool)
        known[even[found]] = True
        todo = np.flatnonzero(~known)
    D2u[todo], cfgu[todo] = data.squared_clearance(
        uniq[todo, 0], uniq[todo, 1], xmin + u_x[todo] * h, ymin + u_y[todo] * h
    )
    D2 = D2u[inverse]  # (n_cs * 4,)
    change = np.concatenate([[True], u_vertex[1:] != u_vertex[:-1]])
    starts = np.flatnonzero(change)
    vertex_of = np.cumsum(change) - 1  # per evaluation
    vmin = np.minimum.reduceat(D2u, starts)
    varg = np.zeros(len(starts), np.intp)
    at_min = np.flatnonzero(D2u <= vmin[vertex_of])
    varg[vertex_of[at_min]] = at_min
    first = np.zeros(len(cells.v), np.intp)
    first[cs_cell[::-1]] = np.arange(len(cs_cell))[::-1]
    corner_vertex = vertex_of[inverse].reshape(-1, 4)[first]  # (n_cells, 4)
    return _Corners(D2, uniq, cfgu, vmin[corner_vertex], varg[corner_vertex], code, D2u)


#: Points of a cell, in units of ``h / 2`` from its centre: the corners (as
#: ``_CORNERS``), the midpoints of the edges (0, 1), (1, 2), (2, 3), (3, 0), the centre,
#: and the points halfway between each corner and the centre.
_POINTS = np.array(
    [
        [-1, -1],
        [1, -1],
        [1, 1],
        [-1, 1],
        [0, -1],
        [1, 0],
        [0, 1],
        [-1, 0],
        [0, 0],
        [-0.5, -0.5],
        [0.5, -0.5],
        [0.5, 0.5],
        [-0.5, 0.5],
    ],
    float,
)
#: The point of ``_POINTS`` halfway between two corners (or a corner and the centre, 4).
_MID = {(0, 1): 4, (1, 2): 5, (2, 3): 6, (0, 3): 7, (0, 2): 8}
_MID.update({(k, 4): 9 + k for k in range(4)})
#: The centred band's triangles: corners ``k``, ``k + 1`` and the centre (vertex 4, point 8).
_CENTRED_TRIANGLES = ((0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4))


def _quadratic_values(L: FloatArray, m: FloatArray, centre: FloatArray, h: float) -> FloatArray:
    """``|L x + m|^2`` at the :data:`_POINTS` of cells of side ``h`` and centres ``centre``
    (n, 2), for maps ``L`` (n, 3, 2), ``m`` (n, 3): (n, 9), from the quadratic form in
    the cell's own coordinates (``m`` moved to the centre first, so that no term is large
    where the value is small)."""
    L0, L1 = L[:, :, 0], L[:, :, 1]
    mc = m + L0 * centre[:, 0, None] + L1 * centre[:, 1, None]
    hh = 0.5 * h
    sx, sy = _POINTS[:, 0], _POINTS[:, 1]
    quad = (
        dot3(L0, L0)[:, None] * (sx * sx)
        + (2.0 * dot3(L0, L1))[:, None] * (sx * sy)
        + dot3(L1, L1)[:, None] * (sy * sy)
    )
    lin = dot3(L0, mc)[:, None] * sx + dot3(L1, mc)[:, None] * sy
    return quad * (hh * hh) + lin * (2.0 * hh) + dot3(mc, mc)[:, None]


def _triangle_points(tri: tuple[int, int, int]) -> list[int]:
    """The :data:`_POINTS` of a triangle of vertices ``tri`` (corners 0 to 3, centre 4): its
    vertices, then the midpoints of its edges in the order (0, 1), (0, 2), (1, 2) (as
    :func:`_blended_excess` takes them)."""
    mids = [_MID[min(tri[i], tri[j]), max(tri[i], tri[j])] for i, j in ((0, 1), (0, 2), (1, 2))]
    return [8 if k == 4 else k for k in tri] + mids


def _cell_quadratics(
    data: _ThickData,
    cells: _Cells,
    corners: _Corners,
    h: float,
    origin: tuple[float, float],
    rows: IntArray,
) -> FloatArray:
    """``Q`` (n_rows, 4, 9): for cells ``rows``, the upper bound ``|L_k x + m_k|^2`` of ``G2``
    of each corner's minimising configuration ``k`` at the :data:`_POINTS` of the cell."""
    xmin, ymin = origin
    centre = np.stack([xmin + (cells.x[rows] + 0.5) * h, ymin + (cells.y[rows] + 0.5) * h], axis=1)
    Q = np.empty((len(rows), 4, len(_POINTS)))
    uniq = corners.uniq
    for k in range(4):
        e = corners.corner_eval[rows, k]
        L, m = data.configuration_map(uniq[e, 0], uniq[e, 1], corners.cfg[e])
        Q[:, k] = _quadratic_values(L, m, centre, h)
    return Q


def _centre_values(
    data: _ThickData, cells: _Cells, h: float, origin: tuple[float, float], rows: IntArray
) -> tuple[FloatArray, FloatArray]:
    """For cells ``rows``: ``G2`` at the centre (the least over the cell's segments, as at a
    corner) and the quadratic of its minimising configuration at the :data:`_POINTS` (n, 13)."""
    xmin, ymin = origin
    mine = np.zeros(len(cells.v), bool)
    mine[rows] = True
    cs = np.flatnonzero(mine[cells.cs_cell])
    cell, seg = cells.cs_cell[cs], cells.cs_seg[cs]
    v = cells.v[cell]
    R1 = xmin + (cells.x[cell] + 0.5) * h
    r1 = ymin + (cells.y[cell] + 0.5) * h
    D2, cfg = data.squared_clearance(v, seg, R1, r1)
    # The least value of each cell: sorted by (cell, value), the first of each cell.
    order = np.lexsort((D2, cell))
    first = order[np.concatenate([[True], cell[order][1:] != cell[order][:-1]])]
    at = np.empty(len(cells.v), np.intp)
    at[cell[first]] = first
    best = at[rows]
    L, m = data.configuration_map(v[best], seg[best], cfg[best])
    centre = np.stack([R1[best], r1[best]], axis=1)
    return D2[best], _quadratic_values(L, m, centre, h)


def _cell_upper_bounds(Q: FloatArray) -> FloatArray:
    """The upper bound of ``G2`` over cells from their :func:`_cell_quadratics` ``Q``: the
    least over the corners' configurations of the largest value at the corners (each
    ``|L x + m|^2`` is convex), or the blend of the configurations
    (:func:`_blended_excess`, with ``ell = 0``), whichever is less."""
    best = Q[:, :, :4].max(axis=2).min(axis=1)
    blend = np.zeros(len(Q))
    for tri in _TRIANGLES:
        R = Q[:, list(tri)][:, :, _triangle_points(tri)]  # (n, 3 configurations, 6 points)
        blend = np.maximum(blend, _blended_excess(R))
    return np.minimum(best, blend)


def _corner_maps(
    data: _ThickData, corners: _Corners, rows: IntArray
) -> tuple[list[FloatArray], list[FloatArray]]:
    """Per corner, the map ``L`` (n, 3, 2), ``m`` (n, 3) of its minimising configuration, for cells ``rows``."""
    Ls, ms = [], []
    uniq = corners.uniq
    for k in range(4):
        e = corners.corner_eval[rows, k]
        L, m = data.configuration_map(uniq[e, 0], uniq[e, 1], corners.cfg[e])
        Ls.append(L)
        ms.append(m)
    return Ls, ms


#: The corner maps (:func:`_corner_maps`) of some cells of a level, by their indices.
_MapsOf = Callable[[IntArray], tuple[list[FloatArray], list[FloatArray]]]
#: The centre values and quadratics (:func:`_centre_values`) of some cells of a level.
_CentresOf = Callable[[IntArray], tuple[FloatArray, FloatArray]]


def _settle_undecided(
    tree: _Tree,
    cells: _Cells,
    und: IntArray,
    H: FloatArray,
    bounds: tuple[_MapsOf, _CentresOf, FloatArray, FloatArray, FloatArray],
    h: float,
    d: float,
    tau: float,
    level: int,
    last: bool,
) -> IntArray:
    """The second-order criterion on the undecided cells ``und``; returns those to split.

    Before the band level: the first level at which :data:`PASS_FRACTION` of them pass
    (or the last) becomes the band; the others (near kinks) go on alone. After it: kink
    cells that pass, or reach the last level, are kept with their bounds (:class:`_Final`).
    ``bounds``: the corner maps and the centre values of given cells, the cells'
    :func:`_cell_quadratics` (rows ``und`` at least), their rectangles and ``kappa``.

    A band whose cells are split at their centres into four triangles (circumradius
    ``h / 2``: a lower bound ``kappa h^2 / 4`` below ``ell`` instead of ``kappa h^2 / 2``) is
    taken when the band of two triangles a cell does not pass at this level but that one
    does: one evaluation more per band cell for a band a level coarser.
    """
    maps_of, centres_of, Q, rect, kap = bounds
    budget = gap_budget(d, tau)

    def own_bounds(sub: IntArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The cells' own bounds (:func:`_second_order`) and gap ``e``."""
        Ls, ms = maps_of(sub)
        err, lower, upper = _second_order(H[sub], Ls, ms, rect[sub], kap[sub], h)
        return err + 0.5 * kap[sub] * h * h, lower, upper

    if tree.band_level >= 0:  # in the kinks
        total, lower, upper = own_bounds(und)
        passes = total <= budget
        final = passes | last
        if final.any():
            f_idx = und[final]
            tree.finals.append(
                _Final(
                    cells.v[f_idx], rect[f_idx], lower[final], upper[final], np.full(len(f_idx), h)
                )
            )
            tree.worst = max(tree.worst, clearance_error(float(total[final].max()), d))
        return und[~final]
    # On the band the polygons follow the linear interpolant ell of H: from outside
    # ell - kappa h^2 / 2 <= LB, from inside ell + E >= UB (E the band's largest excess),
    # a gap of E + kappa h^2 / 2 (module docstring).
    values = H[und]
    k_min = float(kap[und].min())
    if last or 0.5 * k_min * h * h <= budget:
        excess = _band_excess(values, Q[und])
        band_gap = excess + 0.5 * kap[und] * h * h
        passes = band_gap <= budget
    if not (last or (0.5 * k_min * h * h <= budget and passes.mean() >= PASS_FRACTION)):
        if not 0.25 * k_min * h * h <= budget:
            return und
        Hc, Qc = centres_of(und)
        values = np.concatenate([values, Hc[:, None]], axis=1)
        excess = _centred_excess(values, np.concatenate([Q[und], Qc[:, None]], axis=1))
        band_gap = excess + 0.25 * kap[und] * h * h
        passes = band_gap <= budget
        if not passes.mean() >= PASS_FRACTION:
            return und
        tree.band_centred = True
    tree.band_level = level
    good, bad = und[passes], und[~passes]
    tree.band = np.stack([cells.v[good], cells.x[good], cells.y[good]], axis=1)
    tree.band_values = values[passes]
    np.maximum.at(tree.band_error, cells.v[good], excess[passes])
    if len(good):
        tree.worst = max(tree.worst, clearance_error(float(band_gap[passes].max()), d))
    tree.kink = np.stack([cells.v[bad], cells.x[bad], cells.y[bad]], axis=1)
    if last and len(bad):
        total, lower, upper = own_bounds(bad)
        tree.finals.append(_Final(cells.v[bad], rect[bad], lower, upper, np.full(len(bad), h)))
        tree.worst = max(tree.worst, clearance_error(float(total.max()), d))
        return np.zeros(0, np.intp)
    return bad


def _children(
    tree: _Tree,
    cells: _Cells,
    split: BoolArray,
    D2: FloatArray,
    kappa: FloatArray,
    h: float,
    d2: float,
    level: int,
    record_allowed: bool,
) -> _Cells:
    """The four children of each cell to split, with the segments that may bring the
    clearance below d in the parent (the others cannot, anywhere in it). Children
    left without a segment are allowed (recorded when ``record_allowed``) and dropped."""
    cs_cell = cells.cs_cell
    sp_cs = np.flatnonzero(split[cs_cell])
    rows = D2.reshape(-1, 4)[sp_cs]
    # A segment below d2 at a corner stays; the others, if their lower bound says so.
    keep = rows.min(axis=1) < d2
    test = np.flatnonzero(~keep)
    keep[test] = (
        _cell_lower_bound(
            rows[test], kappa[cells.v[cs_cell[sp_cs[test]]]], np.full(len(test), h), d2
        )
        < d2
    )
    par_cs = sp_cs[keep]
    new_id = np.full(len(cells.v), -1, np.intp)
    parents = np.flatnonzero(split)
    new_id[parents] = np.arange(len(parents))
    cell_v = np.repeat(cells.v[parents], 4)
    cell_x = (2 * cells.x[parents, None] + _CORNERS[None, :, 0]).ravel()
    cell_y = (2 * cells.y[parents, None] + _CORNERS[None, :, 1]).ravel()
    new_cs = (4 * new_id[cs_cell[par_cs], None] + np.arange(4)[None]).ravel()
    new_seg = np.repeat(cells.cs_seg[par_cs], 4)
    has = np.zeros(len(cell_v), bool)
    has[new_cs] = True
    if not has.all():
        if record_allowed:
            n_empty = int((~has).sum())
            tree.allow.append(
                np.stack(
                    [cell_v[~has], np.full(n_empty, level + 1), cell_x[~has], cell_y[~has]],
                    axis=1,
                )
            )
        remap = np.full(len(cell_v), -1, np.intp)
        remap[has] = np.arange(int(has.sum()))
        new_cs = remap[new_cs]
        cell_v, cell_x, cell_y = cell_v[has], cell_x[has], cell_y[has]
    return _Cells(cell_v, cell_x, cell_y, new_cs, new_seg)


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

    Each level: :func:`_corner_values`, the cell bounds (:func:`_cell_lower_bound`,
    :func:`_cell_upper_bounds`), the decided cells recorded, :func:`_settle_undecided`,
    then :func:`_children`.
    """
    var = data.var
    V = len(var.pair)
    xmin, ymin, xmax, ymax = window
    origin = (xmin, ymin)
    h0 = max(xmax - xmin, ymax - ymin) / FIRST_CELLS
    nx = max(1, math.ceil((xmax - xmin) / h0 - 1e-9))
    ny = max(1, math.ceil((ymax - ymin) / h0 - 1e-9))
    d2 = d * d
    budget = gap_budget(d, tau)
    K = np.sqrt(var.kappa)
    # Below this size the first-order (Lipschitz) error alone is at most tau.
    h_min = tau / (4.0 * float(K.max(initial=2.0)))
    max_level = min(MAX_LEVEL, max(0, math.ceil(math.log2(max(h0 / h_min, 1.0)))))
    cells = _first_cells(V, nx, ny, segs)
    tree = _Tree(band_error=np.zeros(V))
    level = 0
    parent: _Corners | None = None
    for level in range(max_level + 1):
        n_cells = len(cells.v)
        if n_cells == 0:
            break
        h = h0 / 2**level
        in_kink = tree.band_level >= 0
        grid = (nx * 2**level + 1, ny * 2**level + 1)
        corners = _corner_values(data, cells, h, origin, grid, parent)
        parent = corners
        H = corners.H
        kap = var.kappa[cells.v]
        # A cell with corners on both sides of d^2 is undecided: UB >= max H, LB <= min H.
        above, below = H.min(axis=1) >= d2, H.max(axis=1) < d2
        cell_lb = np.full(n_cells, -np.inf)
        cell_lb[above] = _cell_lower_bound(H[above], kap[above], np.full(int(above.sum()), h), d2)
        Q = np.empty((n_cells, 4, len(_POINTS)))
        which = np.flatnonzero(below)
        Q[which] = _cell_quadratics(data, cells, corners, h, origin, which)
        cell_ub = np.full(n_cells, np.inf)
        cell_ub[which] = _cell_upper_bounds(Q[which])
        forbidden = cell_ub < d2
        allowed = cell_lb >= d2
        rect = np.stack(
            [
                xmin + cells.x * h,
                ymin + cells.y * h,
                xmin + (cells.x + 1) * h,
                ymin + (cells.y + 1) * h,
            ],
            axis=1,
        )
        if in_kink:
            tree.kink_fv.append(cells.v[forbidden])
            tree.kink_fr.append(rect[forbidden])
        else:
            ids = np.stack([cells.v, np.full(n_cells, level), cells.x, cells.y], axis=1)
            tree.forb.append(ids[forbidden])
            tree.allow.append(ids[allowed])
        split = np.zeros(n_cells, bool)
        und = np.flatnonzero(~forbidden & ~allowed)
        last = level == max_level
        # The criterion needs kappa h^2 / 4 <= tau (2 d - tau) (a centred band): no use
        # trying before.
        if len(und) and (last or in_kink or 0.25 * float(var.kappa.min()) * h * h <= budget):
            rest = und[~below[und]]
            Q[rest] = _cell_quadratics(data, cells, corners, h, origin, rest)
            maps_of = partial(_corner_maps, data, corners)
            centres_of = partial(_centre_values, data, cells, h, origin)
            bounds = (maps_of, centres_of, Q, rect, kap)
            split[_settle_undecided(tree, cells, und, H, bounds, h, d, tau, level, last)] = True
        elif len(und):
            split[und] = True
        if not split.any():
            break
        cells = _children(
            tree, cells, split, corners.D2, var.kappa, h, d2, level, tree.band_level < 0
        )
    return tree.leaves(level)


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


def _band_excess(H: FloatArray, Q: FloatArray) -> FloatArray:
    """``E`` of each cell (n,): an upper bound of ``G2 - ell`` over it, ``ell`` the linear
    interpolant of its corner values ``H`` (n, 4) on each triangle (``Q``: the cells'
    :func:`_cell_quadratics`).

    Per triangle, the less of two bounds: ``UB - ell`` for the configuration of the corner of
    least value (convex, so its largest corner value) and :func:`_blended_excess`.
    """
    rows = np.arange(len(H))
    excess = np.zeros(len(H))
    pairs_ = ((0, 1), (0, 2), (1, 2))
    for tri in _TRIANGLES:
        Ht = H[:, list(tri)]
        pick = np.asarray(tri)[np.argmin(Ht, axis=1)]
        one = (Q[rows, pick][:, list(tri)] - Ht).max(axis=1)
        ell = np.concatenate(
            [Ht, np.stack([(Ht[:, i] + Ht[:, j]) / 2 for i, j in pairs_], axis=1)], axis=1
        )
        R = Q[:, list(tri)][:, :, _triangle_points(tri)] - ell[:, None, :]
        excess = np.maximum(excess, np.minimum(one, _blended_excess(R)))
    return excess


def _centred_excess(H: FloatArray, Q: FloatArray) -> FloatArray:
    """As :func:`_band_excess` on the four triangles of each cell split at its centre
    (:data:`_CENTRED_TRIANGLES`): ``H`` (n, 5) the values at the corners and the centre,
    ``Q`` (n, 5, 13) the quadratics of their configurations (:func:`_cell_quadratics`, the
    centre's last)."""
    rows = np.arange(len(H))
    excess = np.zeros(len(H))
    pairs_ = ((0, 1), (0, 2), (1, 2))
    for tri in _CENTRED_TRIANGLES:
        pts = _triangle_points(tri)
        Ht = H[:, list(tri)]
        pick = np.asarray(tri)[np.argmin(Ht, axis=1)]
        one = (Q[rows, pick][:, pts[:3]] - Ht).max(axis=1)
        ell = np.concatenate(
            [Ht, np.stack([(Ht[:, i] + Ht[:, j]) / 2 for i, j in pairs_], axis=1)], axis=1
        )
        R = Q[:, list(tri)][:, :, pts] - ell[:, None, :]
        excess = np.maximum(excess, np.minimum(one, _blended_excess(R)))
    return excess


def _blended_excess(R: FloatArray) -> FloatArray:
    """An upper bound of ``G2 - ell`` on triangles, ``ell`` the linear interpolant of the
    corner values, from the configurations of all three corners: ``R`` (n, 3, 6) is
    ``r_k = q_k - ell`` of corner ``k``'s configuration (``q_k = |L_k x + m_k|^2``) at the
    triangle's corners and at the midpoints of its edges (0, 1), (0, 2), (1, 2).

    Every configuration bounds ``G2`` from above, so does their blend with the barycentric
    coordinates ``b_k(x)``: ``G2 - ell <= p = sum_k b_k (q_k - ell)``. ``p`` is a cubic, at
    most its largest Bernstein coefficient (they are convex weights of the degree-2
    coefficients of each ``q_k - ell``, ``r(v_i)`` and ``2 r(m_ij) - (r(v_i) + r(v_j)) / 2``);
    it vanishes at the corners.
    """
    pairs_ = ((0, 1), (0, 2), (1, 2))
    vert = [R[:, k, :3] for k in range(3)]  # per configuration: r at the corners (n, 3)
    edge = [  # per configuration: c_ij (n, 3) by pairs_
        np.stack(
            [
                2.0 * R[:, k, 3 + e] - (R[:, k, i] + R[:, k, j]) / 2
                for e, (i, j) in enumerate(pairs_)
            ],
            axis=1,
        )
        for k in range(3)
    ]
    coef = [vert[i][:, i] for i in range(3)]  # b_i^3
    for e, (i, j) in enumerate(pairs_):
        coef.append((2.0 * edge[i][:, e] + vert[j][:, i]) / 3.0)  # b_i^2 b_j
        coef.append((2.0 * edge[j][:, e] + vert[i][:, j]) / 3.0)  # b_i b_j^2
    coef.append((edge[0][:, 2] + edge[1][:, 1] + edge[2][:, 0]) / 3.0)  # b_0 b_1 b_2
    return np.max(np.stack(coef), axis=0)


def _final_polygons(b: _Final, d: float, side: str) -> tuple[IntArray, ObjectArray]:
    """The forbidden part of each kink cell: from outside (``side="outer"``) or inside."""
    n = len(b.variant)
    if n == 0:
        return np.zeros(0, np.intp), np.zeros(0, dtype=object)
    d2 = d * d
    corners = rect_coords(b.rect)  # (n, 4, 2)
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
        planes = normalise_planes(planes, float(np.max(np.abs(b.rect), initial=1.0)))
        coords, count = clip_polygons(P, np.full(n, 3), planes)
        out.append(polygons_from(coords, count, min_area=0.0))
    return np.tile(b.variant, 2), np.concatenate(out)


def _merged_rects(cells: IntArray, band_level: int) -> tuple[IntArray, ...]:
    """Cells ``(variant, level, ix, iy)`` of one variant merged into fewer rectangles
    covering the same set: four siblings into their parent (from the finest level up),
    then each level's runs along x into one. Returns ``x0, y0, x1, y1`` in band-level
    grid units."""
    level = cells[:, 1].astype(np.int64)
    ix, iy = cells[:, 2].astype(np.int64), cells[:, 3].astype(np.int64)
    for lv in range(band_level, 0, -1):
        at = level == lv
        if not at.any():
            continue
        parent = (ix[at] // 2) * (2**31) + iy[at] // 2
        uniq, inv, count = np.unique(parent, return_inverse=True, return_counts=True)
        full = count[inv.reshape(-1)] == 4
        if not full.any():
            continue
        whole = uniq[count == 4]
        drop = np.flatnonzero(at)[full]
        keep = np.ones(len(level), bool)
        keep[drop] = False
        level = np.concatenate([level[keep], np.full(len(whole), lv - 1)])
        ix = np.concatenate([ix[keep], whole // (2**31)])
        iy = np.concatenate([iy[keep], whole % (2**31)])
    # Runs along x of one level and row: sort by (level, iy, ix); a run breaks where the
    # next cell is not the right neighbour.
    order = np.lexsort((ix, iy, level))
    level, ix, iy = level[order], ix[order], iy[order]
    new = np.ones(len(level), bool)
    new[1:] = (level[1:] != level[:-1]) | (iy[1:] != iy[:-1]) | (ix[1:] != ix[:-1] + 1)
    first = np.flatnonzero(new)
    last = np.concatenate([first[1:], [len(level)]]) - 1
    m = 2 ** (band_level - level[first])
    return ix[first] * m, iy[first] * m, (ix[last] + 1) * m, (iy[first] + 1) * m


def _grid_boxes(
    cells: IntArray, band: IntArray, band_level: int, origin: tuple[float, float], hb: float
) -> ObjectArray:
    """Cells ``(variant, level, ix, iy)``, merged (:func:`_merged_rects`), as polygons that
    match each other and the band's pieces exactly (a coverage): each edge has a vertex at
    every corner of these rectangles and of the band cells ``(variant, ix, iy)`` (level
    ``band_level``) that lies on it.

    The band's pieces have no other vertex on a cell's edge: their edge crossings are
    never on an edge shared with one of these cells (:mod:`hexdesign.constraints.interference`).
    """
    if len(cells) == 0:
        return np.zeros(0, dtype=object)
    x0, y0, x1, y1 = _merged_rects(cells, band_level)
    n = len(x0)
    bx, by = band[:, 1].astype(np.int64), band[:, 2].astype(np.int64)
    # Every corner, in band-level grid units, keyed row-wise and column-wise.
    px = np.concatenate([x0, x1, x1, x0, bx, bx + 1, bx + 1, bx])
    py = np.concatenate([y0, y0, y1, y1, by, by, by + 1, by + 1])
    big = int(max(px.max(), py.max())) + 2
    rows = np.unique(py * big + px)  # sorted by (y, x)
    cols = np.unique(px * big + py)  # sorted by (x, y)
    # Per side (counter-clockwise from the lower left corner): the fixed coordinate, the
    # run's ends, the key array searched and whether the ring runs backwards along it.
    sides = (
        (rows, y0, x0, x1, False),  # bottom, x ascending
        (cols, x1, y0, y1, False),  # right, y ascending
        (rows, y1, x0, x1, True),  # top, x descending
        (cols, x0, y0, y1, True),  # left, y descending
    )
    box, side_of, pos, keys = [], [], [], []
    for s_idx, (arr, fixed, lo, hi, backwards) in enumerate(sides):
        first = np.searchsorted(arr, fixed * big + lo, side="right")
        stop = np.searchsorted(arr, fixed * big + hi, side="left")
        count = stop - first
        b = np.repeat(np.arange(n), count)
        k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        at = np.where(backwards, stop[b] - 1 - k, first[b] + k) if len(b) else k
        box += [np.arange(n), b]
        side_of += [np.full(n + len(b), s_idx)]
        pos += [np.full(n, -1), k]
        corner = (
            [x0, y0] if s_idx == 0 else [x1, y0] if s_idx == 1 else
            [x1, y1] if s_idx == 2 else [x0, y1]
        )  # fmt: skip
        run = arr[at]
        along = run % big
        keys += [
            np.stack(corner, axis=1),
            np.stack([along, fixed[b]] if arr is rows else [fixed[b], along], axis=1),
        ]
    B, S, K = np.concatenate(box), np.concatenate(side_of), np.concatenate(pos)
    order = np.lexsort((K, S, B))
    ij = np.concatenate(keys)[order]
    xy = np.stack([origin[0] + ij[:, 0] * hb, origin[1] + ij[:, 1] * hb], axis=1)
    return np.asarray(shapely.polygons(shapely.linearrings(xy, indices=B[order])), dtype=object)


def _band_pieces(
    band: IntArray, values: FloatArray, inclusive: bool, origin: tuple[float, float], hb: float
) -> tuple[IntArray, ObjectArray]:
    """Marching triangles: where the linear interpolant of ``values`` (n, 4) at the band
    cells' corners is negative (``<= 0`` if ``inclusive``), two triangles a cell (one
    square where all four corners are inside, nothing where none is). With values (n, 5),
    the last at the cell's centre, four triangles a cell (:data:`_CENTRED_TRIANGLES`).

    Edge crossings are computed from the edge's ends in a fixed order, so neighbouring
    pieces share their vertices exactly. Vertices are on the grid of half cells (a corner
    ``(i, j)`` at ``(2 i, 2 j) hb / 2``, bit for bit ``(i, j) hb``).
    """
    inside4 = values <= 0.0 if inclusive else values < 0.0
    full = inside4.all(axis=1)
    fx, fy = origin[0] + band[full, 1] * hb, origin[1] + band[full, 2] * hb
    squares = np.asarray(
        shapely.box(
            fx, fy, origin[0] + (band[full, 1] + 1) * hb, origin[1] + (band[full, 2] + 1) * hb
        ),
        dtype=object,
    ).reshape(-1)
    polys, owners = [squares], [band[full, 0]]
    part = ~full & inside4.any(axis=1)
    band, values = band[part], values[part]
    n = len(band)
    if n == 0:
        return np.concatenate(owners), np.concatenate(polys)
    centred = values.shape[1] == 5
    ci = 2 * (band[:, 1, None] + _CORNERS[None, :, 0])
    cj = 2 * (band[:, 2, None] + _CORNERS[None, :, 1])
    if centred:
        ci = np.concatenate([ci, 2 * band[:, 1, None] + 1], axis=1)
        cj = np.concatenate([cj, 2 * band[:, 2, None] + 1], axis=1)
    half = 0.5 * hb
    for tri in _CENTRED_TRIANGLES if centred else _TRIANGLES:
        Ii = ci[:, list(tri)]
        Jj = cj[:, list(tri)]
        w = values[:, list(tri)]
        inside = w <= 0.0 if inclusive else w < 0.0
        pts = []
        keep = []
        for k in range(3):
            a, b = k, (k + 1) % 3
            pts.append(np.stack([origin[0] + Ii[:, a] * half, origin[1] + Jj[:, a] * half], axis=1))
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
            px, py = origin[0] + P_i * half, origin[1] + P_j * half
            qx, qy = origin[0] + Q_i * half, origin[1] + Q_j * half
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


#: Largest working memory the thick-link quadtree may be expected to need, in bytes
#: (:func:`expected_bytes`); a larger problem is refused up front. Read at each call.
MAX_THICK_BYTES = 8 * 2**30

#: Bytes of one pair's working arrays per cell of its band level (corner values, bounds,
#: quadratics) and per (cell, segment) row (the clearance's evaluations); measured with
#: tracemalloc on the cases of issue 15: 2,100 to 4,000 bytes a cell with 1 or 2
#: segments, 6,600 with 17 (the estimate is meant to be an upper bound).
_BYTES_PER_CELL = 8192
_BYTES_PER_CELL_SEGMENT = 1024
#: Bytes kept per band-level cell of every pair until the call ends (its leaves and
#: forbidden set; measured: under 60).
_BYTES_KEPT_PER_CELL = 256


def expected_bytes(
    n_variants: int, n_segments: int, d: float, window: tuple[float, ...], tau: float
) -> int:
    """An estimate of the quadtree's peak working memory, in bytes, before it runs.

    The band level ``L`` is where ``kappa h^2 / 2 <= tau d`` first holds (``kappa <= 4``
    for unit directions; the band is never finer); the band has about
    ``4 FIRST_CELLS 2^L`` cells per variant (a boundary crossing the window), each with up
    to every segment. The variants' quadtrees run one after the other, so the peak is the
    working arrays of one variant plus what every variant keeps (its leaves).
    """
    xmin, ymin, xmax, ymax = window[:4]
    h0 = max(xmax - xmin, ymax - ymin) / FIRST_CELLS
    h_band = math.sqrt(2.0 * tau * d / 4.0)
    level = min(MAX_LEVEL, max(0, math.ceil(math.log2(max(h0 / h_band, 1.0)))))
    cells = 4 * FIRST_CELLS * 2**level  # per variant
    working = cells * (_BYTES_PER_CELL + n_segments * _BYTES_PER_CELL_SEGMENT)
    return int(working + n_variants * cells * _BYTES_KEPT_PER_CELL)


def thick_regions(
    ctx: Context, plist: tuple[Pair, ...], seg: Segments, d: float, segs: IntArray | None = None
) -> tuple[list[shapely.Geometry], float]:
    """The forbidden set of every pair for cylinders of diameter ``d``; and the clearance error.

    Raises :class:`~hexdesign.model.errors.ProblemTooLargeError`, before any work, when
    :func:`expected_bytes` exceeds :data:`MAX_THICK_BYTES`.
    """
    var = _variants(ctx.problem, plist)
    out: list[shapely.Geometry] = [EMPTY] * len(plist)
    if len(var.pair) == 0 or len(seg.start) == 0:
        return out, 0.0
    n_segs = len(seg.start) if segs is None else len(segs)
    need = expected_bytes(
        len(var.pair), n_segs, d, ctx.window, clearance_tolerance(ctx.eps, ctx.window)
    )
    if need > MAX_THICK_BYTES:
        raise ProblemTooLargeError(
            f"{ctx.problem.source}: thick links would need about {need / 2**30:.1f} GiB "
            f"({len(var.pair)} link pairs x {n_segs} segments, certified to the clearance "
            f"tolerance), over the limit of {MAX_THICK_BYTES / 2**30:.1f} GiB "
            "(hexdesign.constraints.interference.thick.MAX_THICK_BYTES); raise the tolerance, "
            "shorten or split the trajectories, or split the problem"
        )
    a = base_directions(ctx.problem)
    pi, pj = seg.platform[:, var.i].swapaxes(0, 1), seg.platform[:, var.j].swapaxes(0, 1)
    var = replace(var, kappa=_spectral_kappa(a[var.i], a[var.j], pi, pj, var))
    data = _ThickData(a[var.i], a[var.j], pi, pj, seg.start, seg.step, var)
    segs = np.arange(len(seg.start)) if segs is None else segs
    tau = clearance_tolerance(ctx.eps, ctx.window)
    done = _variant_leaves(data, d, ctx.window, tau, segs)
    # "plain" is the conservative side: undecided designs count as interfering.
    conservative = ctx.forbidden_bound != "inner"
    if conservative not in done.forbidden:
        done.forbidden[conservative] = [
            _variant_forbidden(lv, float(var.kappa[v]), d, ctx, conservative)
            for v, lv in enumerate(done.leaves)
        ]
    scale = overlay.scale_of(ctx.window)
    for v, geom in enumerate(done.forbidden[conservative]):
        k = int(var.pair[v])
        out[k] = overlay.union_all([out[k], geom], scale=scale) if not out[k].is_empty else geom
    return out, max(lv.error for lv in done.leaves)


@dataclass
class _Computed:
    """The quadtree of each variant, and the forbidden sets drawn from them so far (by
    side: ``True`` from outside, ``False`` from inside)."""

    leaves: list[_Leaves]
    forbidden: dict[bool, list[shapely.Geometry]] = field(default_factory=dict)


#: The quadtrees of the last few calls of :func:`_variant_leaves`, by the digest of their
#: inputs: ``region --bounds`` asks for the same ones three times (plain, inner, outer),
#: which differ only in the polygons drawn from them.
_LEAVES_CACHE: OrderedDict[str, _Computed] = OrderedDict()
_LEAVES_CACHE_SIZE = 2
_LEAVES_LOCK = threading.Lock()  # the explorer's server may call from several threads


def clear_cache() -> None:
    """Forget the quadtrees and forbidden sets kept from earlier calls (a benchmark times
    each call from scratch)."""
    with _LEAVES_LOCK:
        _LEAVES_CACHE.clear()


def _variant_leaves(
    data: _ThickData,
    d: float,
    window: tuple[float, float, float, float],
    tau: float,
    segs: IntArray,
) -> _Computed:
    """:func:`_quadtree` of each variant on its own (its own band level; the working
    memory of one variant at a time), remembered with the forbidden sets drawn from them
    for the next calls with the same inputs."""
    key = data.digest(d, tuple(window), tau, segs.tolist())
    with _LEAVES_LOCK:
        if key in _LEAVES_CACHE:
            _LEAVES_CACHE.move_to_end(key)
            return _LEAVES_CACHE[key]
    leaves = [_quadtree(data.only(v), d, window, tau, segs) for v in range(len(data.var.pair))]
    done = _Computed(leaves)
    with _LEAVES_LOCK:
        _LEAVES_CACHE[key] = done
        while len(_LEAVES_CACHE) > _LEAVES_CACHE_SIZE:
            _LEAVES_CACHE.popitem(last=False)
    return done


def _variant_forbidden(
    leaves: _Leaves, kappa: float, d: float, ctx: Context, conservative: bool
) -> shapely.Geometry:
    """The forbidden set of one variant from its quadtree (variant index 0 in ``leaves``):
    from outside when ``conservative``, else from inside; clipped to the window."""
    xmin, ymin, xmax, ymax = ctx.window
    h0 = max(xmax - xmin, ymax - ymin) / FIRST_CELLS
    hb = h0 / 2**leaves.band_level
    origin = (xmin, ymin)
    d2 = d * d
    # ell - kappa R^2 <= LB, R the triangles' circumradius: h / sqrt(2), h / 2 centred.
    shift = (0.25 if leaves.band_centred else 0.5) * kappa * hb * hb
    if conservative:
        boxes = leaves.forbidden
        values = leaves.band_values - shift - d2
        _, pieces = _band_pieces(leaves.band, values, False, origin, hb)
        _, fpolys = _final_polygons(leaves.kink_final, d, "outer")
    else:
        boxes = leaves.allowed
        values = d2 - (leaves.band_values + leaves.band_error[0])
        _, pieces = _band_pieces(leaves.band, values, True, origin, hb)
        _, fpolys = _final_polygons(leaves.kink_final, d, "inner")
    box_polys = _grid_boxes(boxes, leaves.band, leaves.band_level, origin, hb)
    _, kfr = leaves.kink_forbidden
    kink_boxes = np.asarray(shapely.box(*kfr.T), dtype=object).reshape(-1)
    win = ctx.window_polygon
    # The unions are hexdesign.overlay's: floating, checked, snap-rounded on a failure.
    scale = overlay.scale_of(ctx.window)
    cover = np.concatenate([box_polys, pieces])
    cover = cover[~shapely.is_empty(cover)]
    main = shapely.coverage_union_all(cover) if len(cover) else EMPTY
    extra = np.concatenate([kink_boxes, fpolys])
    extra = extra[~shapely.is_empty(extra)]
    if conservative:
        geom = overlay.union_all([main, *extra], scale=scale) if len(extra) else main
    else:
        kinks = leaves.kink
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
    return polygonal(shapely.intersection(geom, win))
