"""Links of no thickness: exact forbidden polygons (the paper's section 4, without sampling).

See the section "Links of no thickness" of :mod:`hexdesign.constraints.interference`.
"""

from __future__ import annotations

import numpy as np
import shapely

from hexdesign.constraints import Context
from hexdesign.constraints.interference.common import (
    THIN_STRIP,
    ZERO_B,
    BoolArray,
    FloatArray,
    IntArray,
    ObjectArray,
    Pair,
    Segments,
    Snap,
    clip_polygons,
    cross3,
    det3,
    dot3,
    make_snap,
    rect_coords,
)
from hexdesign.geometry import base_directions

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


def normalise_planes(planes: FloatArray, scale: float) -> FloatArray:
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
    aa = cross3(ai, aj)
    pp = cross3(pi, pj)
    V1 = [cross3(M1, h), cross3(g, h), -aa, cross3(pi, h)]
    V2 = [cross3(M1, q), cross3(g, q), -cross3(ai, q), pp]
    V3 = [-cross3(M1, h), -cross3(g, h), aa, -cross3(pj, h)]
    V4 = [-cross3(M1, q), -cross3(g, q), cross3(aj, q), -pp]
    return np.stack([np.stack(V, axis=1) for V in (V1, V2, V3, V4)], axis=1)


_PATTERNS = np.array([[1, 1, 1, 1], [1, 1, -1, -1], [-1, -1, 1, 1], [-1, -1, -1, -1]], float)
_TRIVIAL = np.array([0.0, 0.0, 1.0])
# Relative margin of the pre-filters: far above the rounding of an affine function
# evaluated at a corner of the window (a few ulps of the terms' magnitudes).
_ROUNDING = 1e-12


def _unit_planes(planes: FloatArray, scale: float) -> FloatArray:
    """As :func:`normalise_planes`, but a constant row keeps its sign: ``(0, 0, sign o)``,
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


def _clip_rect(planes: FloatArray, rect: FloatArray, snap: Snap) -> tuple[ObjectArray, IntArray]:
    """The rectangle clipped by each row's half-planes (m, k, 3): the polygons with area
    (:func:`convex_polygons`, grown by ``snap.grow``) and their rows."""
    if not len(planes):
        return np.zeros(0, dtype=object), np.zeros(0, np.intp)
    # Trivial rows last, and cut off, to keep the clipping short.
    trivial = (planes[..., 0] == 0.0) & (planes[..., 1] == 0.0) & (planes[..., 2] >= 0.0)
    order = np.argsort(trivial, axis=1, kind="stable")
    planes = np.take_along_axis(planes, order[..., None], axis=1)
    kmax = int((~trivial).sum(axis=1).max(initial=0))
    planes = planes[:, : max(kmax, 1)]
    start = np.broadcast_to(rect_coords(rect[None])[0], (len(planes), 4, 2))
    coords, count = clip_polygons(start, np.full(len(planes), 4), planes)
    return convex_polygons(coords, count, min_area=snap.min_area, grow=snap.grow)


_SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])


def convex_polygons(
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
    lin: FloatArray, bvec: FloatArray, sgn: FloatArray, rect: FloatArray, X: float, snap: Snap
) -> tuple[ObjectArray, IntArray]:
    """Case ``b1 != 0``: the forbidden polygons in one quadrant, and the row of each.

    ``lin`` (n, 4, 4): the rows ``(c, w1, w2, o)`` of ``V_k . e`` in ``(lambda, R1, r1, 1)``;
    ``bvec`` (n, 4): ``(b1, b2, b3, b4)``; ``sgn`` (4, 4): the sign of each ``V_k . e`` in
    each pattern. Fourier-Motzkin with the coplanarity equation among the constraints
    reduces to substituting ``lambda_c(x) = -(b2 R1 + b3 r1 + b4) / b1`` in the others (every
    other pair of a lower and an upper bound is implied by these), times ``|b1| > 0``:
    ``|b1| (w . x + o) - c sign(b1) (b2 R1 + b3 r1 + b4) >= 0``, and ``0 <= lambda_c <= 1``.
    So a pattern is the rectangle cut by six half-planes, four of them ``+-S_k``.
    ``rect`` is the quadrant extended beyond the window (:class:`Snap`).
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
    lin: FloatArray, sgn: FloatArray, rect: FloatArray, X: float, snap: Snap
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
    planes = normalise_planes(_eliminate(allc), X)
    polys, keep = _clip_rect(planes, rect, snap)
    return polys, rn[keep]


def crossing_pieces(
    ctx: Context, plist: tuple[Pair, ...], seg: Segments, snap: Snap | None = None
) -> tuple[ObjectArray, IntArray, IntArray]:
    """Forbidden polygons of links of no thickness: geometries, their pair and segment.

    The polygons are convex, valid, moved as ``snap`` says (default ``make_snap(ctx)``), and
    extended beyond the window's edges by ``snap.margin``.
    """
    snap = make_snap(ctx) if snap is None else snap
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
    b1, b4 = det3(h, g, q), det3(h, M1, q)
    b2, b3 = -det3(h, ai, q), det3(h, pi, q)
    xmin, ymin, xmax, ymax = ctx.window
    X = max(abs(xmin), abs(xmax), abs(ymin), abs(ymax), 1e-300)
    nh, nq = np.linalg.norm(h, axis=1), np.linalg.norm(q, axis=1)
    ref = nh * nq * (np.linalg.norm(M1, axis=1) + np.linalg.norm(g, axis=1) + 2 * X)
    size = np.abs(b1) + np.abs(b4) + X * (np.abs(b2) + np.abs(b3))
    always = size <= ZERO_B * ref
    trapezoid = always & (np.linalg.norm(cross3(h, q), axis=1) <= 1e-9 * nh * nq)
    fixed = always & ~trapezoid
    width = np.abs(b1) / np.maximum(np.hypot(b2, b3), 1e-300)
    case_a = (
        ~always & (np.abs(b1) > THIN_STRIP * ref) & (width > THIN_STRIP * ctx.window_polygon.length)
    )

    rects, signs = _quadrants(ctx.window)
    geoms: list[ObjectArray] = []
    pair_of: list[IntArray] = []
    seg_of: list[IntArray] = []

    # Trapezoids: whole quadrants where R1 r1 (h . q) < 0. (Not moved: their edges are the
    # axes, which snap rounding keeps where they are, and lines beyond the window.)
    kappa = dot3(h, q)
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
    plane = cross3(h, q)
    pn = np.linalg.norm(plane, axis=1)
    e_fixed = plane / np.where(pn > 0.0, pn, 1.0)[:, None]
    return np.where(case_a[:, None], e, e_fixed)
