r"""The minimal length at every rotation: an inner set without margins.

For a design ``x = (R1, r1)`` the leg vector of a turning motion is
``v = w + R z``: on a workspace ``w = c + t - a R1`` (``c = centre + R_n q``, ``t``
in the translation box ``T``) and ``z = b r1 - q`` (``q`` the pivot, platform frame);
on a reorienting segment ``w = C - a R1`` (``C`` on the segment of centres) and
``z = b r1``. Whatever the rotation ``R``, ``|R z| = |z|``, so

``|v| >= dist(a R1, K) - |b r1 - q|``  (``K = c + T``, or the segment of centres),

and every design with ``f(R1) - g(r1) >= rho_min``, ``f(R1) = dist(a R1, K)``,
``g(r1) = |b r1 - q|``, keeps its minimal length at every pose of the motion, at
every rotation of SO(3): the set is *inner*, with no margin and no cell. It is
exact where the worst rotation lies inside the rotation box or on a face of it:
there the leg's critical rotations turn ``R z`` against ``w`` (the map from two or
three angles to the direction of ``R z`` is a local diffeomorphism onto the
sphere, so a critical point of ``|w + R z|`` is one of the sphere's: ``R z``
parallel to ``w``), which is where the inequality is an equality. Those are the
flat valleys the cells refine slowly (see ``docs/method.md``, *Motions that
turn*); the worst rotations on an edge or at a vertex of the box are left to the
cells.

The polygon (:func:`rotation_free_sets`) is an exact polygon of a set inside this
one: ``f`` is convex (the distance from a point moving along a line to a convex
set), so the tangents at ``N`` points are below it and their maximum ``f_low`` is
within ``K_f delta^2 / 8`` of it (``delta`` their spacing, ``K_f <= 1 / f``: the
distance to a convex set has a Hessian at most ``1 / dist``); ``g`` is convex, so
its chords ``g_up`` are above it, within ``delta_r^2 / (8 k)`` (``k`` the distance
from ``q`` to the line of ``b``, ``g'' <= 1 / k``; ``|r1 - beta| + k`` when ``k`` is
under the tolerance). Both are piecewise linear, so ``f_low(R1) - rho_min >=
g_up(r1)`` is exactly a polygon: between consecutive breakpoints (the vertices of
``f_low`` and the ``R1`` at which ``f_low - rho_min`` reaches a vertex value of
``g_up``) its upper and lower edges are straight. The spacings make each error at
most a quarter of ``eps`` in the level ``f - g``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions
from hexdesign.model.problem import Problem
from hexdesign.motions.poses import Grid, Motion, pose_at
from hexdesign.sets import overlay
from hexdesign.sets.planar import EMPTY, polygonal

__all__ = ["TightMemo", "level", "rotation_free_sets", "tight_grid", "tight_poses"]

FloatArray = NDArray[np.float64]
Window = tuple[float, float, float, float]

#: Most tangents of ``f`` (and chords of ``g``) per leg and motion.
MAX_POINTS = 4000


def _reach(problem: Problem, motion: Motion) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``K`` and the pivot: ``(p0, p1, q)``, the box ``[p0, p1]`` of a workspace
    (axis-aligned, base frame) or the two ends of a segment, and ``q`` (0 on a segment)."""
    if motion.workspace is not None:
        ws = motion.workspace
        rn = matrix_from_euler(problem.euler, ws.orientation)
        q = np.asarray(ws.pivot, float)
        c = np.asarray(ws.centre, float) + rn @ q
        lo = np.array([t[0] for t in ws.translation], float)
        hi = np.array([t[1] for t in ws.translation], float)
        return c + lo, c + hi, q
    assert motion.ends is not None
    return np.asarray(motion.ends[0], float), np.asarray(motion.ends[1], float), np.zeros(3)


def _distance(
    motion: Motion, p0: FloatArray, p1: FloatArray, a: FloatArray, R1: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``f(R1) = dist(a R1, K)`` and its derivative (0, a subgradient, where ``f = 0``)."""
    p = R1[:, None] * a[None, :]
    if motion.workspace is not None:
        d = p - np.clip(p, p0, p1)
    else:
        e = p1 - p0
        ee = float(e @ e)
        s = np.clip(((p - p0) @ e) / ee, 0.0, 1.0) if ee > 0 else np.zeros(len(p))
        d = p - p0 - s[:, None] * e
    f = np.linalg.norm(d, axis=1)
    slope = np.where(f > 0, (d @ a) / np.where(f > 0, f, 1.0), 0.0)
    return f, slope


def level(problem: Problem, motion: Motion, xy: FloatArray) -> FloatArray:
    """``f(R1) - g(r1) - rho_min`` per leg at designs ``xy`` (n, 2): (n_legs, n).

    A design with a nonnegative value keeps leg ``i``'s minimal length at every
    pose of ``motion`` (whatever the rotation).
    """
    p0, p1, q = _reach(problem, motion)
    a = base_directions(problem)
    b = platform_directions(problem)
    xy = np.asarray(xy, float).reshape(-1, 2)
    out = np.empty((len(a), len(xy)))
    for i, leg in enumerate(problem.legs):
        f, _ = _distance(motion, p0, p1, a[i], xy[:, 0])
        g = np.linalg.norm(xy[:, 1, None] * b[i][None, :] - q[None, :], axis=1)
        out[i] = f - g - leg.rho_min
    return out


def _f_lower(
    motion: Motion,
    p0: FloatArray,
    p1: FloatArray,
    a: FloatArray,
    x0: float,
    x1: float,
    least: float,
    e: float,
) -> tuple[FloatArray, FloatArray]:
    """The vertices of ``f_low`` on ``[x0, x1]``, the maximum of ``f``'s tangents (below ``f``),
    within ``e`` of ``f`` wherever ``f >= least`` (with at most :data:`MAX_POINTS`
    tangents: below ``f`` always, coarser if that cap binds)."""
    f_range = _distance(motion, p0, p1, a, np.linspace(x0, x1, 65))[0]
    delta = math.sqrt(8.0 * max(least, float(f_range.min()), 0.0) * e)
    n = MAX_POINTS if delta <= 0 else int(min(MAX_POINTS, max(2, math.ceil((x1 - x0) / delta) + 1)))
    xs = np.linspace(x0, x1, n)
    f, s = _distance(motion, p0, p1, a, xs)
    b0 = f - s * xs  # tangent j: b0[j] + s[j] x
    # Consecutive tangents cross between their points (f convex), and the maximum
    # of the tangents is tangent j on [X_{j-1}, X_j]. Each vertex takes the lesser
    # of its two tangents' values (equal but for rounding), so that the segment
    # between two vertices lies under the tangent it follows, and so under f.
    ds = s[1:] - s[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        X = np.where(ds > 0, (b0[:-1] - b0[1:]) / ds, 0.5 * (xs[:-1] + xs[1:]))
    X = np.clip(X, xs[:-1], xs[1:])
    inner = np.minimum(b0[:-1] + s[:-1] * X, b0[1:] + s[1:] * X)
    return np.concatenate([[x0], X, [x1]]), np.concatenate([[f[0]], inner, [f[-1]]])


def _g_upper(
    b: FloatArray, q: FloatArray, y0: float, y1: float, e: float
) -> tuple[FloatArray, FloatArray]:
    """The vertices of ``g_up`` on ``[y0, y1]``, chords of ``g(r1) = |b r1 - q|`` (above it),
    within ``e`` of ``g``."""
    beta = float(b @ q)
    k = float(np.linalg.norm(q - beta * b))
    if k <= e:  # |r1 - beta| + k >= g, within k
        ys = np.unique(np.clip([y0, beta, y1], y0, y1))
        return ys, np.abs(ys - beta) + k
    delta = math.sqrt(8.0 * k * e)  # k > e > 0
    n = int(min(MAX_POINTS, max(2, math.ceil((y1 - y0) / delta) + 1)))
    ys = np.unique(np.concatenate([np.linspace(y0, y1, n), np.clip([beta], y0, y1)]))
    # Rounding: each chord's ends a hair above g.
    return ys, np.hypot(ys - beta, k) * (1.0 + 4e-16)


def _crossings(vx: FloatArray, L: FloatArray, values: FloatArray) -> FloatArray:
    """The ``R1`` at which the convex piecewise-linear ``L`` takes each of ``values``."""
    m = int(np.argmin(L))
    out = []
    for xs, ls in ((vx[: m + 1][::-1], L[: m + 1][::-1]), (vx[m:], L[m:])):
        if len(xs) < 2:
            continue
        inside = values[(values > ls[0]) & (values < ls[-1])]
        # ls increases along each branch (away from the minimum)
        out.append(np.interp(inside, ls, xs))
    return np.concatenate(out) if out else np.zeros(0)


def _polygon(vx: FloatArray, L: FloatArray, ys: FloatArray, gs: FloatArray) -> shapely.Geometry:
    """The polygon ``{(R1, r1): L(R1) >= G(r1)}`` for a convex piecewise-linear ``L``
    (vertices ``vx, L``) and a convex piecewise-linear ``G`` (vertices ``ys, gs``),
    on their ranges: exact, its edges straight between the breakpoints."""
    m = int(np.argmin(gs))
    xs = np.unique(np.concatenate([vx, _crossings(vx, L, np.unique(gs))]))
    lv = np.interp(xs, vx, L)
    ok = lv >= gs[m]
    if not ok.any():
        return EMPTY
    # G's decreasing branch (ys[:m+1]) and increasing branch (ys[m:]), inverted.
    dec_y, dec_g = ys[: m + 1][::-1], gs[: m + 1][::-1]
    inc_y, inc_g = ys[m:], gs[m:]
    bottom = np.interp(lv, dec_g, dec_y) if len(dec_g) > 1 else np.full(len(xs), ys[m])
    top = np.interp(lv, inc_g, inc_y) if len(inc_g) > 1 else np.full(len(xs), ys[m])
    polys = []
    # Runs of breakpoints where L >= min G; a run ends on a tip (L = min G) or the window.
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        if stop - start < 2:
            continue
        px = xs[start:stop]
        ring = np.concatenate(
            [
                np.column_stack([px, bottom[start:stop]]),
                np.column_stack([px, top[start:stop]])[::-1],
            ]
        )
        polys.append(polygonal(shapely.make_valid(shapely.Polygon(ring))))
    return shapely.union_all(polys) if polys else EMPTY


def rotation_free_sets(
    problem: Problem, motions: list[Motion], window: Window, eps: float
) -> list[shapely.Geometry]:
    """Per leg, a polygon of designs whose minimal length holds at every pose of every motion.

    The intersection over ``motions`` of each motion's inner set (module docstring),
    within ``window``; its boundary is within ``eps / 2`` of the set's in the level
    ``f - g`` (``eps / 4`` from each of ``f_low`` and ``g_up``).
    """
    x0, y0, x1, y1 = window
    a = base_directions(problem)
    b = platform_directions(problem)
    scale = overlay.scale_of(window)
    out = []
    for i, leg in enumerate(problem.legs):
        parts = []
        for motion in motions:
            p0, p1, q = _reach(problem, motion)
            ys, gs = _g_upper(b[i], q, y0, y1, eps / 4.0)
            least = leg.rho_min + float(gs.min()) - eps
            vx, fl = _f_lower(motion, p0, p1, a[i], x0, x1, least, eps / 4.0)
            parts.append(_polygon(vx, fl - leg.rho_min, ys, gs))
        out.append(overlay.intersection_all(parts, scale=scale) if parts else EMPTY)
    return out


def tight_poses(
    problem: Problem, motion: Motion, leg: int, X: FloatArray, *, samples: int = 513
) -> tuple[NDArray[np.bool_], FloatArray]:
    """Where the rotation-free bound is exact: designs ``X`` (n, 2) whose leg ``leg``
    reaches ``dist(a R1, K) - |b r1 - q|`` at a pose of the workspace ``motion``.

    That pose turns ``R z`` against ``w`` (the vector from the base joint to the
    nearest point of ``K``): ``Rx(u) Ry(v) Rz(w) z = -|z| R_n^T w / |w|``, a curve of
    angles, one ``(u, v)`` pair (two branches) per ``w``. The curve is followed at
    ``samples`` values of ``w`` across its range; returns whether a point lies in the
    angle box, and the angles (n, 3) of one (NaN where none). Always False on a segment.
    """
    n = len(X)
    found = np.zeros(n, bool)
    angles = np.full((n, 3), np.nan)
    ws = motion.workspace
    if ws is None or not n:
        return found, angles
    p0, p1, q = _reach(problem, motion)
    a = base_directions(problem)[leg]
    b = platform_directions(problem)[leg]
    rn = matrix_from_euler(problem.euler, ws.orientation)
    base = X[:, :1] * a[None, :]
    w_vec = np.clip(base, p0, p1) - base  # c + t* - a R1, from the joint to K
    z = X[:, 1:] * b[None, :] - q[None, :]
    zn = np.linalg.norm(z, axis=1, keepdims=True)
    wn = np.linalg.norm(w_vec, axis=1, keepdims=True)
    ok = (zn[:, 0] > 0) & (wn[:, 0] > 0)
    zh = z / np.where(zn > 0, zn, 1.0)
    delta = -(w_vec / np.where(wn > 0, wn, 1.0)) @ rn  # R_n^T applied to rows
    lo, hi = np.radians(np.asarray(ws.rotation, float)).T
    ww = np.linspace(lo[2], hi[2], samples)
    cw, sw = np.cos(ww), np.sin(ww)
    # y = Rz(w) zh, (n, s, 3)
    y = np.stack(
        [
            cw[None] * zh[:, :1] - sw[None] * zh[:, 1:2],
            sw[None] * zh[:, :1] + cw[None] * zh[:, 1:2],
            np.broadcast_to(zh[:, 2:3], (n, samples)),
        ],
        axis=-1,
    )
    rd = np.hypot(delta[:, 1], delta[:, 2])[:, None]
    phi = np.arctan2(delta[:, 2], delta[:, 1])[:, None]
    cos_arg = y[..., 1] / np.where(rd > 0, rd, 1.0)
    reachable = (np.abs(cos_arg) <= 1.0) & (rd > 0)
    spread = np.arccos(np.clip(cos_arg, -1.0, 1.0))
    for sign in (1.0, -1.0):
        u = _wrap(phi + sign * spread)
        cu, su = np.cos(u), np.sin(u)
        ex = np.broadcast_to(delta[:, :1], u.shape)
        ez = -su * delta[:, 1:2] + cu * delta[:, 2:3]
        v = _wrap(np.arctan2(ex, ez) - np.arctan2(y[..., 0], y[..., 2]))
        inside = reachable & (u >= lo[0]) & (u <= hi[0]) & (v >= lo[1]) & (v <= hi[1])
        inside &= ok[:, None]
        rows = np.flatnonzero(inside.any(axis=1) & ~found)
        if len(rows):
            k = np.argmax(inside[rows], axis=1)
            angles[rows] = np.column_stack([u[rows, k], v[rows, k], ww[k]])
            found[rows] = True
    return found, angles


class TightMemo:
    """:func:`tight_poses` with each design's answer kept: the refinement's rounds ask
    again at the vertices their regions keep (a rotation-free set's own)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self._seen: dict[tuple[str, int, bytes], tuple[bool, FloatArray]] = {}

    def __call__(
        self, motion: Motion, leg: int, X: FloatArray
    ) -> tuple[NDArray[np.bool_], FloatArray]:
        """``tight_poses(problem, motion, leg, X)``."""
        X = np.ascontiguousarray(X, float)
        keys = [(motion.label, leg, x.tobytes()) for x in X]
        todo = [k for k, key in enumerate(keys) if key not in self._seen]
        if todo:
            hit, ang = tight_poses(self.problem, motion, leg, X[todo])
            for k, h, a in zip(todo, hit, ang, strict=True):
                self._seen[keys[k]] = (bool(h), a)
        found = np.array([self._seen[key][0] for key in keys], bool)
        angles = np.array([self._seen[key][1] for key in keys], float).reshape(len(X), 3)
        return found, angles


def _wrap(angle: FloatArray) -> FloatArray:
    """Angles in [-pi, pi)."""
    return np.asarray((angle + np.pi) % (2.0 * np.pi) - np.pi)


def tight_grid(
    problem: Problem, g: Grid, vertices: list[FloatArray], *, memo: TightMemo | None = None
) -> Grid:
    """The tight poses (:func:`tight_poses`) of ``g``'s motion at each leg's designs
    ``vertices[leg]`` (n, 2), as a grid of poses (no leaves) for the outer sets.

    The outer sets are exact at their sample poses, any subset of the motion's, so
    any pose may be added: at a design where the rotation-free bound is reached, its
    tight pose is the worst one, which the grid's nodes miss by up to a cell. With it
    the outer boundary passes through the exact one there, where the inner set is
    exact too (the rotation-free set). ``memo``: answers already found.
    """
    tight = memo if memo is not None else TightMemo(problem)
    found = []
    for i, X in enumerate(vertices):
        if len(X):
            hit, angles = tight(g.motion, i, X)
            found.append(angles[hit])
    empty = g.subset(np.zeros(0, np.intp))
    ps = np.unique(np.concatenate(found), axis=0) if found else np.zeros((0, 3))
    if not len(ps):
        return empty
    rot, cen = pose_at(problem, g.motion, ps)
    return replace(
        empty, rotations=rot, centres=cen, level=np.zeros(len(ps), np.int64), lattice=None
    )
