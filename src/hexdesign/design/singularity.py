r"""The certified singularity-free region of the (R1, r1) plane.

The exact analysis of ``det J`` along one segment (its degree, its design
factor ``R1^3 r1^3 Q``, its roots) lives in :mod:`hexdesign.check.singularity`,
beside the check kind it serves; this module turns it into regions: the designs
for which no required segment meets a singularity, as inner and outer polygons
from a certified quadtree over the design window (Bernstein bounds of ``Q`` on
each cell).

Examples
--------
>>> import hexdesign
>>> problem = hexdesign.example_problem("demo")
>>> inner, outer = singularity_free_region(problem, resolution=4.0)
>>> inner.area <= outer.area
True
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.check.singularity import (
    BLOCK,
    CHEB,
    CHEB01,
    IDENTICALLY_SINGULAR,
    TO_BERNSTEIN,
    SegmentTable,
    cubic_critical_points,
    jacobian,
    leg_vectors,
    require_six_legs,
    segment_table,
)
from hexdesign.design import compiled
from hexdesign.model.problem import Problem, Window

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.regions import Regions

__all__ = [
    "LAMBDA_PIECES",
    "FreeCertifier",
    "SingularityFreeRegion",
    "singularity_free_region",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


# --------------------------------------------------------------------------- region


@dataclass(frozen=True)
class SingularityFreeRegion:
    """The designs for which no required segment meets a singularity.

    ``inner, outer = singularity_free_region(problem)`` unpacks the two bounds.

    Attributes
    ----------
    inner
        Every design in it is singularity-free (certified cells), up to the lines
        ``R1 = 0`` and ``r1 = 0`` (always singular, of zero area).
    outer
        Holds every singularity-free design of the window: only cells certified
        singular throughout are left out.
    window
        The window computed in.
    resolution
        The side of the smallest cells (at most the one asked for):
        ``outer - inner`` is a union of cells of this side where neither
        certificate held (in practice, those the boundary of the singular set
        crosses, and those along ``R1 = 0``).
    error_bound
        ``resolution * sqrt(2)``, the diagonal of those cells.
    cells
        How many cells ended ``"free"``, ``"singular"`` and ``"unknown"`` (and
        ``"skipped"``, outside ``allowable``).
    clipped
        True when both bounds were intersected with an allowable region.
    """

    inner: shapely.Geometry
    outer: shapely.Geometry
    window: Window
    resolution: float
    error_bound: float
    cells: dict[str, int] = field(default_factory=dict)
    clipped: bool = False

    def __iter__(self) -> Iterator[shapely.Geometry]:
        yield self.inner
        yield self.outer

    def __repr__(self) -> str:
        return (
            f"SingularityFreeRegion(inner area {self.inner.area:.6g}, outer area "
            f"{self.outer.area:.6g}, error <= {self.error_bound:.3g})"
        )

    def _repr_html_(self) -> str:
        return f"<p>{repr(self).replace('<', '&lt;')}</p>"

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers."""
        return {
            "inner_area": float(self.inner.area),
            "outer_area": float(self.outer.area),
            "window": {"R1": list(self.window.R1), "r1": list(self.window.r1)},
            "resolution": self.resolution,
            "error_bound": self.error_bound,
            "cells": dict(self.cells),
            "clipped": self.clipped,
        }


@dataclass(frozen=True)
class _DesignPolynomials:
    """``Q = det J / (R1^3 r1^3)`` per segment, as power coefficients in (X, Y, lambda).

    ``R1 = cx + hx X``, ``r1 = cy + hy Y``; ``coeffs[s, i, j, k]`` multiplies
    ``X^i Y^j lambda^k``.
    """

    coeffs: FloatArray  # (S, 4, 4, 4)
    cx: float
    hx: float
    cy: float
    hy: float
    guard: FloatArray  # (S,) rounding guard for the certificates
    table: SegmentTable


def _design_polynomials(problem: Problem, window: Window) -> _DesignPolynomials:
    table = segment_table(problem)
    (x0, x1), (y0, y1) = window.R1, window.r1
    cx, hx, cy, hy = (x0 + x1) / 2, (x1 - x0) / 2, (y0 + y1) / 2, (y1 - y0) / 2
    nodes_x, nodes_y = cx + hx * CHEB, cy + hy * CHEB
    # Keep the nodes off R1 = 0 and r1 = 0, where Q is det J / 0.
    for nodes in (nodes_x, nodes_y):
        if np.min(np.abs(nodes)) < 1e-3 * window.size:
            nodes += 0.01 * window.size
    X = (nodes_x - cx) / hx
    Y = (nodes_y - cy) / hy
    RR, rr = np.meshgrid(nodes_x, nodes_y, indexing="ij")
    centres = table.start[:, None, :] + CHEB01[None, :, None] * table.step[:, None, :]  # (S,4,3)
    jac = jacobian(
        table.base,
        table.platform[:, None, None, None],  # (S, 1, 1, 1, L, 3)
        RR[None, :, :, None],
        rr[None, :, :, None],
        centres[:, None, None, :, :],
    )  # (S, 4, 4, 4, L, 6)
    values = np.linalg.det(jac) / (RR[None, :, :, None] ** 3 * rr[None, :, :, None] ** 3)
    inv = [np.linalg.inv(np.polynomial.polynomial.polyvander(t, 3)) for t in (X, Y, CHEB01)]
    coeffs = np.einsum("kc,sabc->sabk", inv[2], values)
    coeffs = np.einsum("jb,sabk->sajk", inv[1], coeffs)
    coeffs = np.einsum("ia,sajk->sijk", inv[0], coeffs)
    # The polynomial's size over the window bounds |Q| there (Bernstein hull).
    whole = _bernstein_3d(coeffs, np.array([[-1.0, 1.0]]), np.array([[-1.0, 1.0]]))[0, :, 0]
    size = np.max(np.abs(whole).reshape(len(coeffs), -1), axis=-1)
    return _DesignPolynomials(coeffs, cx, hx, cy, hy, 1e-9 * size, table)


def _axis_matrices(lo: FloatArray, hi: FloatArray) -> FloatArray:
    """Matrices taking power coefficients in ``t`` to Bernstein ones on ``[lo, hi]``.

    ``p(t) = sum_i a_i t^i``, ``t = lo + (hi - lo) s``: returns M (n, 4, 4) with
    ``b_k = sum_i M[k, i] a_i`` the Bernstein coefficients in ``s`` on [0, 1].
    """
    w = hi - lo
    shift = np.zeros((len(lo), 4, 4))  # shift[n, j, i]: coefficient of s^j from t^i
    for i in range(4):
        for j in range(i + 1):
            shift[:, j, i] = math.comb(i, j) * lo ** (i - j) * w**j
    return np.asarray(np.einsum("kj,nji->nki", TO_BERNSTEIN, shift))


def _bernstein_3d(
    coeffs: FloatArray, xs: FloatArray, ys: FloatArray, pieces: FloatArray | None = None
) -> FloatArray:
    """Bernstein coefficients on cells ``xs[n] x ys[n] x`` lambda pieces, shape (n, S, K, 4, 4, 4).

    ``pieces`` (K, 4, 4) are the pieces' Bernstein matrices (:func:`_pieces`); default
    the whole [0, 1] (K = 1).
    """
    mx = _axis_matrices(xs[:, 0], xs[:, 1])
    my = _axis_matrices(ys[:, 0], ys[:, 1])
    ml = TO_BERNSTEIN[None] if pieces is None else pieces
    # One axis at a time, as matrix products (a four-operand einsum loops over all
    # nine indices; batched einsums do not reach BLAS).
    n, S, K = len(mx), len(coeffs), len(ml)
    out = np.einsum("hck,sijk->jshic", ml, coeffs).reshape(4, -1)  # (j, S K i c)
    out = (my.reshape(4 * n, 4) @ out).reshape(n, 4, S, K, 4, 4)  # (n, b, s, h, i, c)
    out = out.transpose(0, 4, 1, 2, 3, 5).reshape(n, 4, -1)  # (n, i, b s h c)
    out = (mx @ out).reshape(n, 4, 4, S, K, 4)  # (n, a, b, s, h, c)
    return np.asarray(out.transpose(0, 3, 4, 1, 2, 5))


#: The lambda pieces tried, in turn, on cells the whole segment leaves undecided:
#: a segment whose ``det J`` dips towards zero without a root needs shorter pieces.
LAMBDA_PIECES = (1, 4, 16)


def _pieces(k: int) -> FloatArray:
    """Bernstein matrices (k, 4, 4) of ``k`` equal lambda pieces (:func:`_axis_matrices`),
    computed once for each ``k``."""
    found = _PIECES.get(k)
    if found is None:
        edges = np.linspace(0.0, 1.0, k + 1)
        found = _PIECES[k] = _axis_matrices(edges[:-1], edges[1:])
    return found


_PIECES: dict[int, FloatArray] = {}


def _classify(
    poly: _DesignPolynomials, xs: FloatArray, ys: FloatArray
) -> tuple[BoolArray, BoolArray]:
    """Which cells are certified free (every segment), which singular (some segment)."""
    if compiled.active():
        singular = _certified_singular(poly, xs, ys)
    else:  # in blocks (their arrays stay in cache)
        singular = np.zeros(len(xs), bool)
        per_block = max(1, BLOCK // (64 * len(poly.coeffs)))
        for b0 in range(0, len(xs), per_block):
            sl = slice(b0, b0 + per_block)
            singular[sl] = _singular_numpy(poly, xs[sl], ys[sl])
    free = _classify_free(poly, xs, ys, skip=singular)
    return free, singular & ~free


def _classify_free(
    poly: _DesignPolynomials, xs: FloatArray, ys: FloatArray, skip: BoolArray | None = None
) -> BoolArray:
    """Which cells are certified free (every segment), trying the cells not ``skip``-ped."""
    free = np.zeros(len(xs), bool)
    # Cells across R1 = 0 (always singular) stay undecided whatever the pieces.
    R1 = poly.cx + poly.hx * xs
    across = (R1[:, 0] <= 0.0) & (R1[:, 1] >= 0.0)
    todo = np.nonzero(~across if skip is None else ~skip & ~across)[0]
    for k in LAMBDA_PIECES:
        if not len(todo):
            break
        if compiled.active():
            free[todo] = _certified_free(poly, xs[todo], ys[todo], _pieces(k))
        else:  # in blocks (their arrays stay in cache)
            per_block = max(1, BLOCK // (64 * k * len(poly.coeffs)))
            for b0 in range(0, len(todo), per_block):
                idx = todo[b0 : b0 + per_block]
                free[idx] = _free_numpy(poly, xs[idx], ys[idx], _pieces(k))
        todo = todo[~free[todo]]
    return free


def _certified_free(
    poly: _DesignPolynomials, xs: FloatArray, ys: FloatArray, pieces: FloatArray
) -> BoolArray:
    """Free on every segment: on each lambda piece the Bernstein coefficients share a sign.

    As the check does, ask more than no root: ``|det J~| = |R1^3 Q| / prod rho_i``
    above ``IDENTICALLY_SINGULAR`` on the whole cell. ``|Q|`` is at least the
    smallest ``|Bernstein coefficient|`` of a piece; each ``rho_i``, convex, is at
    most its largest value at the 8 corners of cell x [0, 1]. Cell by cell in the
    compiled :func:`hexdesign.design.kernels.free_cells`, once loaded
    (:mod:`hexdesign.design.compiled`; :func:`_free_numpy` otherwise, in blocks of cells).
    """
    from hexdesign.design.kernels import free_cells

    table = poly.table
    return free_cells(
        poly.coeffs,
        poly.guard,
        np.ascontiguousarray(xs, float),
        np.ascontiguousarray(ys, float),
        pieces,
        (poly.cx + poly.hx * xs, poly.cy + poly.hy * ys),
        (table.base, table.platform, table.start, table.step),
        TO_BERNSTEIN,
        IDENTICALLY_SINGULAR,
    )


def _certified_singular(poly: _DesignPolynomials, xs: FloatArray, ys: FloatArray) -> BoolArray:
    """Singular throughout: at two lambdas some segment's polynomial has opposite
    certified signs over the cell, so every design has a root between them. The
    lambdas: where the cubic at the cell centre is largest and smallest on [0, 1]. Cell
    by cell in the compiled :func:`hexdesign.design.kernels.singular_cells`, once
    loaded (:func:`_singular_numpy` otherwise)."""
    from hexdesign.design.kernels import singular_cells

    return singular_cells(
        poly.coeffs,
        poly.guard,
        np.ascontiguousarray(xs, float),
        np.ascontiguousarray(ys, float),
        TO_BERNSTEIN,
    )


def _free_numpy(
    poly: _DesignPolynomials, xs: FloatArray, ys: FloatArray, pieces: FloatArray
) -> BoolArray:
    """:func:`_certified_free` with numpy, vectorised over the cells (the same tests)."""
    n_seg = len(poly.coeffs)
    guard = poly.guard[None, :, None]
    bern = _bernstein_3d(poly.coeffs, xs, ys, pieces).reshape(len(xs), n_seg, len(pieces), 64)
    pos = np.all(bern > guard[..., None], axis=-1)
    neg = np.all(bern < -guard[..., None], axis=-1)
    R1 = poly.cx + poly.hx * xs  # (m, 2)
    r1 = poly.cy + poly.hy * ys
    straddles = (R1[:, 0] <= 0.0) & (R1[:, 1] >= 0.0)
    cube = np.where(straddles, 0.0, np.min(np.abs(R1), axis=1)) ** 3  # min R1^3
    qmin = np.min(np.abs(bern), axis=(-1, -2))  # (m, S)
    lower = cube[:, None] * qmin / _largest_lengths(poly.table, R1, r1)
    return np.asarray(np.all(np.all(pos | neg, axis=-1) & (lower > IDENTICALLY_SINGULAR), axis=-1))


def _singular_numpy(poly: _DesignPolynomials, xs: FloatArray, ys: FloatArray) -> BoolArray:
    """:func:`_certified_singular` with numpy, vectorised over the cells (the same tests)."""
    guard = poly.guard
    xc, yc = xs.mean(axis=1), ys.mean(axis=1)
    px = xc[:, None] ** np.arange(4)
    py = yc[:, None] ** np.arange(4)
    m, S = len(xs), len(poly.coeffs)
    # Matrix products, not multi-operand einsums (see _bernstein_3d).
    in_y = (py @ poly.coeffs.transpose(2, 0, 1, 3).reshape(4, -1)).reshape(m, S, 4, 4)
    cubic = (px[:, None, None, :] @ in_y)[:, :, 0, :]  # (m, S, 4)
    lams = _extreme_lambdas(cubic)  # (m, S, 2): argmax, argmin
    lp = lams[..., None] ** np.arange(4)  # (m, S, 2, 4)
    per_seg = lp.transpose(1, 0, 2, 3).reshape(S, 2 * m, 4)
    at = per_seg @ poly.coeffs.reshape(S, 16, 4).transpose(0, 2, 1)  # (S, m 2, i j)
    at = at.reshape(S, m, 2, 4, 4).transpose(1, 3, 0, 2, 4).reshape(m, 4, -1)  # (m, i, s c j)
    mx = _axis_matrices(xs[:, 0], xs[:, 1])
    my = _axis_matrices(ys[:, 0], ys[:, 1])
    b2 = (mx @ at).reshape(m, 4 * S * 2, 4) @ my.transpose(0, 2, 1)  # (m, a s c, b)
    b2 = b2.reshape(m, 4, S, 2, 4).transpose(0, 2, 3, 1, 4).reshape(m, S, 2, 16)
    g = guard[None, :]
    return np.asarray(
        np.any(
            np.all(b2[:, :, 0] > g[..., None], axis=-1)
            & np.all(b2[:, :, 1] < -g[..., None], axis=-1),
            axis=-1,
        )
    )


def _largest_lengths(table: SegmentTable, R1: FloatArray, r1: FloatArray) -> FloatArray:
    """``prod_i max rho_i`` over each cell ``R1[n] x r1[n] x [0, 1]``, shape (n, S)."""
    corners = []
    for x in (R1[:, 0], R1[:, 1]):
        for y in (r1[:, 0], r1[:, 1]):
            v0 = leg_vectors(table.base, table.platform, table.start, x, y)  # (n, S, L, 3)
            for lam in (0.0, 1.0):
                v = v0 + lam * table.step[None, :, None, :]
                corners.append(np.sqrt(np.sum(v * v, axis=-1)))
    return np.asarray(np.prod(np.max(np.stack(corners), axis=0), axis=-1))


def _extreme_lambdas(cubic: FloatArray) -> FloatArray:
    """The lambdas in [0, 1] where each cubic is largest and smallest, shape (..., 2)."""
    t1, t2 = cubic_critical_points(cubic)
    cands = np.stack(
        [
            np.zeros_like(t1),
            np.ones_like(t1),
            np.where((t1 > 0) & (t1 < 1), t1, 0.0),
            np.where((t2 > 0) & (t2 < 1), t2, 0.0),
        ],
        axis=-1,
    )
    vals = np.sum(cubic[..., None, :] * cands[..., None] ** np.arange(4), axis=-1)
    hi = np.take_along_axis(cands, np.argmax(vals, axis=-1)[..., None], axis=-1)
    lo = np.take_along_axis(cands, np.argmin(vals, axis=-1)[..., None], axis=-1)
    return np.concatenate([hi, lo], axis=-1)


def singularity_free_region(
    problem: Problem,
    *,
    window: Window | None = None,
    resolution: float | None = None,
    allowable: Regions | None = None,
    initial: int = 16,
) -> SingularityFreeRegion:
    """The designs (R1, r1) for which no required segment meets a singularity.

    A quadtree over the window: a cell is **free** when, for every segment, the
    Bernstein coefficients of ``Q(R1, r1, lambda)`` over the box
    ``cell x [0, 1]`` share a sign (so ``Q`` has no zero there: the range of a
    polynomial lies in the hull of its Bernstein coefficients) and, as the check
    asks, bound ``|det J~| = |R1^3 Q| / prod rho_i`` above
    ``IDENTICALLY_SINGULAR`` (so cells along ``R1 = 0`` are never free);
    **singular** when, for some segment, at two lambdas the 2-D Bernstein
    coefficients over the cell have opposite signs (every design of the cell has
    a root between them); otherwise it is split, down to cells of side at most
    ``resolution``, which stay **unknown**. A cell that the whole segment leaves
    undecided is tried again with lambda split into 4, then 16 pieces
    (:data:`LAMBDA_PIECES`), each with its own Bernstein coefficients: on a segment
    whose ``det J`` dips towards zero without a root, the hull over the whole
    segment contains zero however small the cell, the hulls over short pieces do
    not. Both certificates require a margin of 1e-9 of the polynomial's
    size on the window, far above its rounding (about 1e-14).

    Parameters
    ----------
    problem
        The robot and its trajectories.
    window
        Where to compute; by default that of ``allowable``, of the problem, or
        :func:`hexdesign.regions.default_window`.
    resolution
        The smallest cell side, in (R1, r1) units; default ``window.size / 512``.
    allowable
        If given, cells outside ``allowable.common`` are skipped, and both bounds
        are intersected with it (``allowable.common & inner``).
    initial
        Cells along the window's larger side at the start.

    Returns
    -------
    SingularityFreeRegion
        ``inner`` (certified free) and ``outer`` (holds every free design).
    """
    from hexdesign.regions import default_window
    from hexdesign.sets.geoms import polygonal

    require_six_legs(problem, "a singularity-free region")
    win = window or (allowable.window if allowable is not None else None)
    win = win or problem.window or default_window(problem)
    h_min = resolution if resolution is not None else win.size / 512
    if not (h_min > 0 and math.isfinite(h_min)):
        raise ValueError(f"resolution: expected a positive number, got {resolution!r}")
    if initial < 1:
        raise ValueError(f"initial: expected a positive integer, got {initial!r}")
    clip = shapely.box(*win.bounds)
    if allowable is not None:
        clip = shapely.intersection(clip, allowable.common)
    if clip.is_empty:
        empty = polygonal(clip)
        cells = {"free": 0, "singular": 0, "unknown": 0, "skipped": 0}
        return SingularityFreeRegion(
            empty, empty, win, h_min, h_min * math.sqrt(2), cells, allowable is not None
        )
    poly = _design_polynomials(problem, win)
    tree = _quadtree(poly, win, clip, win.size / initial, h_min)
    geoms, counts = _cell_unions(tree, win)
    inner = polygonal(shapely.intersection(geoms["free"], clip))
    outer = polygonal(shapely.intersection(shapely.union(geoms["free"], geoms["unknown"]), clip))
    return SingularityFreeRegion(
        inner,
        outer,
        win,
        tree.smallest,
        tree.smallest * math.sqrt(2),
        counts,
        allowable is not None,
    )


class FreeCertifier:
    """Certified questions about ``singularity_free_region(problem, window=window).inner``,
    answered from the quadtree's cells that meet a region only.

    The quadtree of :func:`singularity_free_region` with the same ``window``,
    ``resolution`` and ``initial``, restricted to the cells that meet the region
    asked about: those are the same cells, classified the same way (a cell's class
    depends on the cell alone), with the corners on the same grid. Cells across
    ``R1 = 0`` are never free.

    Examples
    --------
    >>> import hexdesign, shapely
    >>> problem = hexdesign.example_problem("demo")
    >>> free = FreeCertifier(problem, hexdesign.regions.default_window(problem))
    >>> free.covers(shapely.Point(340, 220).buffer(20)), free.covers(shapely.box(0, 100, 50, 150))
    (True, False)
    >>> 0 < free.part(shapely.box(0, 100, 50, 150)).area < 50 * 50
    True
    >>> free.box(shapely.box(0, 100, 50, 150))[0] == free.resolution  # the cells along R1 = 0
    True
    """

    def __init__(
        self,
        problem: Problem,
        window: Window,
        *,
        resolution: float | None = None,
        initial: int = 16,
    ) -> None:
        require_six_legs(problem, "a singularity-free region")
        h_min = resolution if resolution is not None else window.size / 512
        if not (h_min > 0 and math.isfinite(h_min)):
            raise ValueError(f"resolution: expected a positive number, got {resolution!r}")
        if initial < 1:
            raise ValueError(f"initial: expected a positive integer, got {initial!r}")
        self.window = window
        self.initial = initial
        self.h_min = h_min
        # The smallest side the quadtree reaches: window.size / initial halved down to h_min.
        h = window.size / initial
        while h > h_min * (1 + 1e-9):
            h /= 2
        self.resolution = h
        self._poly = _design_polynomials(problem, window)
        self._first = _first_cells(window, window.size / initial)  # every question's start
        # Each cell's class depends on the cell alone: remembered across questions,
        # keyed by (depth, column, row) on the quadtree's grid of that depth.
        self._known: dict[tuple[int, int, int], bool] = {}

    def covers(self, region: shapely.Geometry) -> bool:
        """Whether ``region`` (within the window) lies in the inner free region: True when
        every cell meeting it ends free; False as soon as one is certified singular or
        stays undecided at the smallest side (``region`` may still lie in it, touching
        such a cell only on its boundary)."""
        clip = shapely.intersection(region, shapely.box(*self.window.bounds))
        if clip.is_empty:
            return True
        shapely.prepare(clip)
        poly, h = self._poly, self.window.size / self.initial
        lo = self._first
        bx0, by0, bx1, by1 = clip.bounds
        depth = 0
        while len(lo):
            near = (lo[:, 0] <= bx1) & (lo[:, 0] + h >= bx0) & (lo[:, 1] <= by1)
            lo = lo[near & (lo[:, 1] + h >= by0)]  # the cells whose box meets clip's box
            boxes = shapely.box(lo[:, 0], lo[:, 1], lo[:, 0] + h, lo[:, 1] + h)
            lo = lo[shapely.intersects(clip, boxes)]
            xs = (np.stack([lo[:, 0], lo[:, 0] + h], axis=-1) - poly.cx) / poly.hx
            ys = (np.stack([lo[:, 1], lo[:, 1] + h], axis=-1) - poly.cy) / poly.hy
            rest = ~self._free_cells(depth, lo, h, xs, ys)
            if not rest.any():
                return True
            if h <= self.h_min * (1 + 1e-9) or _certified_singular(poly, xs[rest], ys[rest]).any():
                return False
            h /= 2
            depth += 1
            offsets = h * np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[0.0, 1.0]], [[1.0, 1.0]]])
            lo = (lo[rest][None] + offsets).reshape(-1, 2)
        return True

    def _free_cells(
        self, depth: int, lo: FloatArray, h: float, xs: FloatArray, ys: FloatArray
    ) -> BoolArray:
        """:func:`_classify_free` of the cells (lower-left corners ``lo``, side ``h``),
        from those remembered where asked before."""
        x0, y0 = self.window.R1[0], self.window.r1[0]
        ij = np.rint((lo - np.array([x0, y0])) / h).astype(np.int64)
        keys = [(depth, int(i), int(j)) for i, j in ij]
        known = self._known
        free = np.array([known.get(key, False) for key in keys], bool)
        todo = np.array([key not in known for key in keys], bool)
        if todo.any():
            free[todo] = _classify_free(self._poly, xs[todo], ys[todo])
            for k in np.nonzero(todo)[0]:
                known[keys[k]] = bool(free[k])
        return free

    def part(self, region: shapely.Geometry) -> shapely.Geometry:
        """``region`` within the inner free region (the same set as ``region & inner``)."""
        from hexdesign.sets.geoms import polygonal

        clip = shapely.intersection(region, shapely.box(*self.window.bounds))
        if clip.is_empty:
            return polygonal(clip)
        tree = _quadtree(self._poly, self.window, clip, self.window.size / self.initial, self.h_min)
        geoms, _ = _cell_unions(tree, self.window)
        return polygonal(shapely.intersection(region, geoms["free"]))

    def box(self, region: shapely.Geometry) -> tuple[float, float, float, float] | None:
        """The bounds of ``region`` within the inner free region, when found cheaply.

        Per side, ``region``'s own when its vertex there is in a free cell; on the
        ``R1``-low side against ``R1 = 0``, the first cell edge past the cells across
        it (never free) when a point of ``region`` on that edge is in a free cell.
        None when a side is neither (ask :meth:`part`).
        """
        xy = shapely.get_coordinates(region)
        if not len(xy):
            return None
        box = list(region.bounds)
        eps = 1e-9 * self.window.size
        ends = [int(np.argmin(xy[:, 0])), int(np.argmin(xy[:, 1]))]
        ends += [int(np.argmax(xy[:, 0])), int(np.argmax(xy[:, 1]))]
        dots = shapely.box(*(xy[ends] - eps).T, *(xy[ends] + eps).T)
        sides = [0, 1, 2, 3]
        edge = self._axis_edge()
        if edge - self.resolution <= box[0] < edge:  # the low side is in cells across R1 = 0
            if not self._past_axis(region, box, edge):
                return None
            sides = [1, 2, 3]
        if self.covers(shapely.union_all(dots[sides])):
            return box[0], box[1], box[2], box[3]
        return None

    def _axis_edge(self) -> float:
        """The first edge of the finest cells past those whose closed side holds ``R1 = 0``
        (never free); the finest cells' edges are ``R1_min + i h``."""
        h, x0 = self.resolution, self.window.R1[0]
        return float(x0 + (math.floor(-x0 / h + 1e-9) + 1) * h)

    def _past_axis(self, region: shapely.Geometry, box: list[float], edge: float) -> bool:
        """Move ``box[0]`` to ``edge``, past the cells across ``R1 = 0`` (whose closed sides
        hold ``[box[0], edge)``), when a point of ``region`` on it is certified free."""
        if not edge < box[2]:
            return False
        line = shapely.intersection(region, shapely.LineString([(edge, box[1]), (edge, box[3])]))
        pts = shapely.get_coordinates(line)
        if not len(pts):
            return False
        eps = 1e-9 * self.window.size
        y = float(pts[0, 1])
        # A probe just past the edge: the free cell holding it starts at the edge.
        if not self.covers(shapely.box(edge + eps, y - eps, edge + 2 * eps, y + eps)):
            return False
        box[0] = edge
        return True


@dataclass
class _Quadtree:
    """The cells of the quadtree: lower-left corners per state, and their sides."""

    kept: dict[str, list[FloatArray]]
    sizes: dict[str, list[float]]
    skipped: int
    smallest: float


def _first_cells(win: Window, h: float) -> FloatArray:
    nx = max(1, math.ceil((win.R1[1] - win.R1[0]) / h - 1e-9))
    ny = max(1, math.ceil((win.r1[1] - win.r1[0]) / h - 1e-9))
    gx, gy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.stack([win.R1[0] + gx.ravel() * h, win.r1[0] + gy.ravel() * h], axis=-1)


def _quadtree(
    poly: _DesignPolynomials, win: Window, clip: shapely.Geometry, h: float, h_min: float
) -> _Quadtree:
    """Classify cells of side ``h``, split the undecided ones, down to ``h_min``."""
    lo = _first_cells(win, h)
    tree = _Quadtree({"free": [], "singular": [], "unknown": []}, {}, 0, h)
    tree.sizes = {name: [] for name in tree.kept}
    shapely.prepare(clip)
    while len(lo):
        tree.smallest = h
        boxes = shapely.box(lo[:, 0], lo[:, 1], lo[:, 0] + h, lo[:, 1] + h)
        relevant = shapely.intersects(clip, boxes)
        tree.skipped += int(np.count_nonzero(~relevant))
        lo = lo[relevant]
        xs = (np.stack([lo[:, 0], lo[:, 0] + h], axis=-1) - poly.cx) / poly.hx
        ys = (np.stack([lo[:, 1], lo[:, 1] + h], axis=-1) - poly.cy) / poly.hy
        free, singular = _classify(poly, xs, ys)
        for name, mask in (("free", free), ("singular", singular)):
            tree.kept[name].append(lo[mask])
            tree.sizes[name].append(h)
        rest = lo[~free & ~singular]
        if h <= h_min * (1 + 1e-9):
            tree.kept["unknown"].append(rest)
            tree.sizes["unknown"].append(h)
            break
        h /= 2
        offsets = h * np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[0.0, 1.0]], [[1.0, 1.0]]])
        lo = (rest[None] + offsets).reshape(-1, 2) if len(rest) else np.zeros((0, 2))
    return tree


def _cell_unions(
    tree: _Quadtree, win: Window
) -> tuple[dict[str, shapely.Geometry], dict[str, int]]:
    """The union of the cells of each state, and how many there are.

    Corners are put on the grid of the smallest cells first (integer multiples of
    its side from the window's corner), so that neighbouring cells share their
    corners exactly: rounded corners left cracks in the union that split regions.
    """
    h = tree.smallest
    x0, y0 = win.R1[0], win.r1[0]
    geoms, counts = {}, {}
    for name in tree.kept:
        parts = []
        for c, side in zip(tree.kept[name], tree.sizes[name], strict=True):
            i = np.rint((c[:, 0] - x0) / h)
            j = np.rint((c[:, 1] - y0) / h)
            k = round(side / h)
            parts.append(shapely.box(x0 + i * h, y0 + j * h, x0 + (i + k) * h, y0 + (j + k) * h))
        allboxes = np.concatenate(parts) if parts else np.zeros(0, dtype=object)
        counts[name] = len(allboxes)
        geoms[name] = shapely.union_all(allboxes) if len(allboxes) else shapely.Polygon()
    counts["skipped"] = tree.skipped
    return geoms, counts
