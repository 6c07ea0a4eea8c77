r"""Singularities of the platform along the required trajectories.

The inverse kinematic Jacobian
------------------------------
At a pose (centre ``C``, orientation ``R``) the rows of the Jacobian are the
legs' Plücker lines, with moments about the platform centre ``C``:

.. math:: J = \begin{pmatrix} s_i^T & ((r_1 R b_i) \times s_i)^T \end{pmatrix}_{i=1..6},
          \qquad s_i = B_i - A_i = C + r_1 R b_i - R_1 a_i,

shape (6, 6), ``s_i`` unnormalised. ``J`` maps the platform twist at ``C`` to
the legs' rates scaled by their lengths (``rho_i rho_i' = s_i . (v + w x r_1 R b_i)``);
the robot is singular where ``det J = 0``.

The degree of ``det J`` in lambda is 3 (at most)
------------------------------------------------
On a segment ``C(lambda) = M_1 + lambda d`` at constant ``R`` both blocks of a
row are affine in lambda, so a priori ``det J`` has degree 6. It has degree at
most 3:

1. Moving the moment point does not change the determinant. The moment of line
   ``i`` about the origin is ``m_i^O = m_i^C + C x s_i``: the rows are
   multiplied on the right by the block-triangular matrix ``[[I, T(C)], [0, I]]``
   (``s T(C) = C x s``), whose determinant is 1. So
   ``det J = det [s_i, A_i x s_i]`` (``B_i x s_i = A_i x s_i`` since
   ``s_i`` is along ``B_i - A_i``).
2. In that form ``A_i = R_1 a_i`` does not move: row ``i`` is
   ``[s_i(0), A_i x s_i(0)] + lambda w_i`` with ``w_i = [d, A_i x d]``.
3. Every ``w_i`` lies in the space ``{[d, 0]} + {[0, u] : u . d = 0}`` of
   dimension 3 (``A_i x d`` is orthogonal to ``d``). Expanding the determinant
   by multilinearity over the rows, a term that takes ``w_i`` from four or more
   rows has linearly dependent rows and vanishes: only powers lambda^0..3 remain.

The bound is sharp (a generic segment gives degree 3). It drops to 2 when ``d``
is horizontal (``A_i x d`` is then vertical for every ``i``: rank 2), and the
lambda^3 coefficient does not depend on the design at all (below). The same
argument is the classical result that, at constant orientation, the
singularity locus of a Gough platform is a cubic surface in the position.

The design factors out
----------------------
Every moment in ``[s_i, A_i x s_i]`` carries the factor ``R_1`` (a column
factor ``R_1^3``); with moments about ``C``, ``r_1 R b_i x s_i`` carries ``r_1``
(a factor ``r_1^3``). Hence

.. math:: \det J = R_1^3\, r_1^3\, Q(R_1, r_1, C),

with ``Q`` a homogeneous cubic in ``(R_1, r_1, C)`` (``det J`` is homogeneous of
degree 9: lengths scale ``s``, squared lengths the moments). So ``R1 = 0`` or
``r1 = 0`` is always singular (all legs meet at a point), and on a segment
``Q`` is a polynomial of **total degree 3** in ``(R_1, r_1, lambda)``: the
coefficient of lambda^k has degree ``3 - k`` in ``(R_1, r_1)``, and that of
lambda^3 is ``Q(0, 0, d)``.

What this module computes
-------------------------
* :func:`det_coefficients`: the power coefficients of ``det J(lambda)`` on each
  segment, by exact interpolation at 4 lambdas (numpy.polynomial).
* :func:`unit_interval_roots`: the roots in [0, 1] of such a polynomial, by a
  Sturm sequence in exact rational arithmetic on its (floating-point)
  coefficients, with their multiplicity; odd multiplicity is a sign change.
* :func:`analyse_segments`: the singularity check of :mod:`hexdesign.check`
  (kind ``"singularity"``) and its certified margin.
* :func:`singularity_free_region`: the designs for which no segment meets a
  singularity, as inner and outer polygons from a certified quadtree.

Examples
--------
>>> import hexdesign
>>> problem = hexdesign.example_problem("demo")
>>> verdict = hexdesign.check_design(problem, 25.0, 15.0, kinds=("singularity",))
>>> bool(verdict), verdict.items[0].kind
(True, 'singularity')
>>> unit_interval_roots([-0.25, 0.0, 1.0])  # lambda^2 - 1/4
[(0.5, 1)]
>>> unit_interval_roots([0.25, -1.0, 1.0])  # (lambda - 1/2)^2: a tangential root
[(0.5, 2)]
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexdesign.check.core import Batch, Bound, Context, register
from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions, segments
from hexdesign.model.problem import Problem

__all__ = [
    "BLOCK",
    "CHEB",
    "CHEB01",
    "DEGREE",
    "IDENTICALLY_SINGULAR",
    "TO_BERNSTEIN",
    "SegmentAnalysis",
    "SegmentTable",
    "analyse_segments",
    "cubic_critical_points",
    "det_coefficients",
    "jacobian",
    "leg_vectors",
    "normalised_det",
    "require_six_legs",
    "segment_table",
    "unit_interval_roots",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: The degree of ``det J`` in lambda on a segment at constant orientation.
DEGREE = 3

#: Below this value of ``max |det J~|`` over a segment (the normalised
#: determinant, Hadamard-bounded by 8) the segment is singular throughout: the
#: polynomial is rounding noise and its roots mean nothing.
IDENTICALLY_SINGULAR = 1e-12

#: Interpolation nodes in lambda (degree + 1 of them).
_NODES = np.array([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])
_FROM_VALUES = np.linalg.inv(np.polynomial.polynomial.polyvander(_NODES, DEGREE))

# Power basis -> Bernstein basis of degree 3 on [0, 1]: b_k = sum_j C(k, j) / C(3, j) a_j.
TO_BERNSTEIN = np.array(
    [
        [math.comb(k, j) / math.comb(DEGREE, j) if j <= k else 0.0 for j in range(4)]
        for k in range(4)
    ]
)

# Chebyshev nodes of the first kind on [-1, 1] and [0, 1], for the design tensor.
CHEB = np.cos((2 * np.arange(4) + 1) * np.pi / 8)
CHEB01 = (1.0 + CHEB) / 2.0

# Work in blocks of about this many numbers.
BLOCK = 1 << 18


# --------------------------------------------------------------------------- Jacobian


def jacobian(
    base: FloatArray, platform: FloatArray, R1: ArrayLike, r1: ArrayLike, centre: ArrayLike
) -> FloatArray:
    """The inverse kinematic Jacobian, rows ``[s_i, (r1 R b_i) x s_i]``, unnormalised.

    Parameters
    ----------
    base
        ``a_i``, shape (L, 3), base frame.
    platform
        ``R b_i``, shape (..., L, 3), base frame.
    R1, r1
        Radii, broadcastable to ``platform.shape[:-2]``.
    centre
        Platform centres ``C``, shape (..., 3), broadcastable likewise.

    Returns
    -------
    ndarray, shape (..., L, 6)
    """
    R1 = np.asarray(R1, float)[..., None, None]
    r1 = np.asarray(r1, float)[..., None, None]
    c = np.asarray(centre, float)[..., None, :]
    arm = r1 * platform
    s = c + arm - R1 * base
    return np.concatenate(np.broadcast_arrays(s, np.cross(arm, s)), axis=-1)


@dataclass(frozen=True)
class SegmentTable:
    """Every segment of every trajectory (a single pose is a segment of zero length).

    ``S`` segments, ``L`` legs; base frame.
    """

    start: FloatArray  # (S, 3) M1
    step: FloatArray  # (S, 3) d = M2 - M1
    base: FloatArray  # (L, 3) a_i
    platform: FloatArray  # (S, L, 3) R b_i
    trajectory: NDArray[np.intp]  # (S,)
    segment: NDArray[np.intp]  # (S,)

    @property
    def n_segments(self) -> int:
        return len(self.start)


def require_six_legs(problem: Problem, what: str = "a singularity check") -> None:
    """Raise :class:`hexdesign.model.errors.ProblemError` unless the robot has 6 legs.

    The Jacobian is square, and its determinant defined, only then.
    """
    if len(problem.legs) != 6:
        from hexdesign.model.errors import ProblemError

        raise ProblemError(
            f"expected 6 legs for {what} (a square Jacobian), got {len(problem.legs)}",
            source=problem.source,
            location="legs",
        )


def segment_table(problem: Problem) -> SegmentTable:
    """The :class:`SegmentTable` of ``problem``."""
    n_legs = len(problem.legs)
    base = base_directions(problem).reshape(n_legs, 3)
    b = platform_directions(problem).reshape(n_legs, 3)
    start, step, platform, traj, seg = [], [], [], [], []
    for t, trajectory in enumerate(problem.trajectories):
        m1, m2 = segments(trajectory)
        rot = matrix_from_euler(problem.euler, trajectory.orientation)
        start.append(m1)
        step.append(m2 - m1)
        platform.append(np.broadcast_to(b @ rot.T, (len(m1), n_legs, 3)))
        traj.append(np.full(len(m1), t, np.intp))
        seg.append(np.arange(len(m1), dtype=np.intp))
    return SegmentTable(
        np.concatenate(start),
        np.concatenate(step),
        base,
        np.concatenate(platform),
        np.concatenate(traj),
        np.concatenate(seg),
    )


def det_coefficients(
    base: FloatArray,
    platform: FloatArray,
    start: FloatArray,
    step: FloatArray,
    R1: ArrayLike,
    r1: ArrayLike,
) -> FloatArray:
    """Power coefficients ``c_0..c_3`` of ``det J(lambda)`` on each segment and design.

    ``det J(lambda) = sum_k c_k lambda^k`` exactly (it has degree at most 3, see
    the module notes), so the interpolation at the 4 nodes 0, 1/3, 2/3, 1 is exact
    up to the rounding of the determinants.

    Parameters
    ----------
    base : (L, 3)
    platform : (S, L, 3)
    start, step : (S, 3)
    R1, r1 : (n,)

    Returns
    -------
    ndarray, shape (n, S, 4)
    """
    R1 = np.atleast_1d(np.asarray(R1, float))
    r1 = np.atleast_1d(np.asarray(r1, float))
    centres = start[:, None, :] + _NODES[None, :, None] * step[:, None, :]  # (S, 4, 3)
    jac = jacobian(
        base,
        platform[None, :, None],
        R1[:, None, None],
        r1[:, None, None],
        centres[None],
    )  # (n, S, 4, L, 6)
    values = np.linalg.det(jac)  # (n, S, 4)
    return np.asarray(values @ _FROM_VALUES.T)


def normalised_det(
    coeffs: FloatArray,
    base: FloatArray,
    platform: FloatArray,
    start: FloatArray,
    step: FloatArray,
    R1: ArrayLike,
    r1: ArrayLike,
    lam: ArrayLike,
) -> FloatArray:
    """``det J~ = det J / (r1^3 prod_i rho_i)``: unit leg directions, moment arms ``R b_i``.

    This is the determinant of the Jacobian with unit ``s_i`` and the rotational
    part scaled by the characteristic length ``r1``: dimensionless, and at most 8
    in absolute value (Hadamard: each row has norm at most sqrt(2)).

    Parameters
    ----------
    coeffs : (n, S, 4)
        From :func:`det_coefficients`.
    lam : (K,) or (n, S, K)

    Returns
    -------
    ndarray, shape (n, S, K)
    """
    R1 = np.atleast_1d(np.asarray(R1, float))
    r1 = np.atleast_1d(np.asarray(r1, float))
    lam = np.asarray(lam, float)
    if lam.ndim == 1:
        lam = np.broadcast_to(lam, coeffs.shape[:2] + lam.shape)
    value = _horner(coeffs, lam)
    prod = _length_product(base, platform, start, step, R1, r1, lam)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = value / (r1[:, None, None] ** 3 * prod)
    return np.asarray(np.where(np.isfinite(out), out, 0.0))


def _horner(coeffs: FloatArray, lam: FloatArray) -> FloatArray:
    c = coeffs[..., None, :]
    return np.asarray(((c[..., 3] * lam + c[..., 2]) * lam + c[..., 1]) * lam + c[..., 0])


def leg_vectors(
    base: FloatArray,
    platform: FloatArray,
    start: FloatArray,
    R1: FloatArray,
    r1: FloatArray,
) -> FloatArray:
    """``s_i(0)``, shape (n, S, L, 3)."""
    return np.asarray(
        start[None, :, None, :]
        + r1[:, None, None, None] * platform[None]
        - R1[:, None, None, None] * base[None, None]
    )  # platform (S, L, 3) is shared by the designs


def _length_product(
    base: FloatArray,
    platform: FloatArray,
    start: FloatArray,
    step: FloatArray,
    R1: FloatArray,
    r1: FloatArray,
    lam: FloatArray,
) -> FloatArray:
    """``prod_i rho_i(lambda)``, shape (n, S, K) for lam (n, S, K)."""
    v0 = leg_vectors(base, platform, start, R1, r1)  # (n, S, L, 3)
    s = v0[:, :, None] + lam[..., None, None] * step[None, :, None, None, :]  # (n, S, K, L, 3)
    return np.asarray(np.prod(np.sqrt(np.sum(s * s, axis=-1)), axis=-1))


# --------------------------------------------------------------------------- exact roots


def _trim(p: list[Fraction]) -> list[Fraction]:
    while p and p[-1] == 0:
        p.pop()
    return p


def _peval(p: Sequence[Fraction], x: Fraction) -> Fraction:
    acc = Fraction(0)
    for c in reversed(p):
        acc = acc * x + c
    return acc


def _pderiv(p: Sequence[Fraction]) -> list[Fraction]:
    return _trim([i * p[i] for i in range(1, len(p))])


def _pdivmod(a: Sequence[Fraction], b: Sequence[Fraction]) -> tuple[list[Fraction], list[Fraction]]:
    rem = list(a)
    quot = [Fraction(0)] * max(len(a) - len(b) + 1, 1)
    while len(_trim(rem)) >= len(b):
        shift = len(rem) - len(b)
        factor = rem[-1] / b[-1]
        quot[shift] = factor
        for i, c in enumerate(b):
            rem[shift + i] -= factor * c
        rem.pop()  # the leading term is now exactly zero
    return _trim(quot), _trim(rem)


def _pgcd(a: Sequence[Fraction], b: Sequence[Fraction]) -> list[Fraction]:
    a, b = list(a), list(b)
    while b:
        a, b = b, _pdivmod(a, b)[1]
    return [c / a[-1] for c in a]


def _sturm(p: list[Fraction]) -> list[list[Fraction]]:
    chain = [p, _pderiv(p)]
    while chain[-1] and len(chain[-1]) > 1:
        rem = _pdivmod(chain[-2], chain[-1])[1]
        if not rem:
            break
        chain.append([-c for c in rem])
    return [c for c in chain if c]


def _variations(chain: list[list[Fraction]], x: Fraction) -> int:
    signs = [v for v in (_peval(p, x) for p in chain) if v != 0]
    return sum(1 for u, v in itertools.pairwise(signs) if (u > 0) != (v > 0))


def _count(chain: list[list[Fraction]], a: Fraction, b: Fraction) -> int:
    """Distinct roots in ``(a, b]`` (Sturm)."""
    return _variations(chain, a) - _variations(chain, b)


def unit_interval_roots(coeffs: Sequence[float] | FloatArray) -> list[tuple[float, int]]:
    """The roots in [0, 1] of ``sum_k coeffs[k] lambda^k``, exactly, with multiplicities.

    The floating-point coefficients are taken as the exact rationals they are;
    a Sturm sequence in rational arithmetic counts and isolates the distinct
    roots of the square-free part, each isolating interval is bisected (with
    exact Sturm counts) to below 2^-60, and the multiplicity is found from the
    gcd chain ``p, gcd(p, p'), ...``. An odd multiplicity is a sign change.

    Returns
    -------
    list of (lambda, multiplicity)
        Sorted by lambda; the lambda is the midpoint of an interval of width
        below 2^-60 holding the root (exact when the root is a dyadic rational).

    Raises
    ------
    ValueError
        For the zero polynomial (every lambda is a root).

    Examples
    --------
    >>> unit_interval_roots([1.0, 1.0])  # 1 + lambda: its root -1 is outside
    []
    >>> [(round(x, 12), m) for x, m in unit_interval_roots([0.0, -1.0, 0.0, 1.0])]
    [(0.0, 1), (1.0, 1)]
    """
    p = _trim([Fraction(float(c)) for c in np.asarray(coeffs, float).ravel()])
    if not p:
        raise ValueError("coeffs: expected a nonzero polynomial, got all zeros")
    if len(p) == 1:
        return []
    g = _pgcd(p, _pderiv(p))
    q = _pdivmod(p, g)[0] if len(g) > 1 else p  # square-free: simple roots only
    chain = _sturm(q)
    zero, one = Fraction(0), Fraction(1)
    intervals: list[tuple[Fraction, Fraction]] = []
    if _peval(q, zero) == 0:
        intervals.append((zero, zero))
    stack = [(zero, one)]
    while stack:
        a, b = stack.pop()
        n = _count(chain, a, b)
        if n == 0:
            continue
        if n == 1:
            intervals.append((a, b))
            continue
        mid = (a + b) / 2
        stack += [(mid, b), (a, mid)]
    roots = []
    for a, b in sorted(intervals):
        if a != b:
            a, b = _refine(q, chain, a, b)
        roots.append((float((a + b) / 2), _multiplicity(p, a, b)))
    return roots


def _refine(
    q: list[Fraction], chain: list[list[Fraction]], a: Fraction, b: Fraction
) -> tuple[Fraction, Fraction]:
    """Shrink ``(a, b]``, holding one simple root of ``q``, below 2^-60."""
    if _peval(q, b) == 0:
        return b, b
    tiny = Fraction(1, 1 << 60)
    while b - a > tiny:
        mid = (a + b) / 2
        if _peval(q, mid) == 0:
            return mid, mid
        if _count(chain, a, mid) == 1:
            b = mid
        else:
            a = mid
    return a, b


def _multiplicity(p: list[Fraction], a: Fraction, b: Fraction) -> int:
    """The multiplicity in ``p`` of its one distinct root in ``(a, b]`` (or ``a == b``).

    A root of multiplicity ``m`` of ``p`` is one of ``gcd(p, p')`` with multiplicity
    ``m - 1``: count how far down the gcd chain it stays a root.
    """
    m, g = 0, p
    while len(g) > 1 and (_peval(g, a) == 0 if a == b else _count(_sturm(g), a, b) > 0):
        m += 1
        g = _pgcd(g, _pderiv(g))
    return m


# --------------------------------------------------------------------------- segments


@dataclass(frozen=True)
class SegmentAnalysis:
    """The singularity check of ``n`` designs on ``S`` segments.

    Attributes
    ----------
    singular : (n, S) bool
        Whether ``det J`` vanishes somewhere on the segment (``lambda`` in [0, 1]).
    identically : (n, S) bool
        Singular all along the segment (``max |det J~| <= IDENTICALLY_SINGULAR``,
        or ``R1 = 0`` or ``r1 = 0``).
    roots : (n, S, 3)
        The roots in [0, 1], sorted, NaN-padded (NaN for ``identically``).
    crossing : (n, S, 3) bool
        Whether ``det J`` changes sign at the root (odd multiplicity).
    value : (n, S)
        Without a root: a certified lower bound of ``min |det J~|`` on the segment
        (within ``rtol`` of it, relative), ``> 0``. With a root: ``-min(P+, P-)`` with
        ``P+-`` the largest ``det J~`` of each sign, sampled on 257 lambdas (the
        negative float nearest 0 for a tangential root); ``-inf`` for a segment
        singular throughout.
    lam : (n, S)
        Where ``value`` is reached without a root; the first root otherwise.
    coeffs : (n, S, 4)
        The power coefficients of ``det J(lambda)`` (:func:`det_coefficients`).
    """

    singular: BoolArray
    identically: BoolArray
    roots: FloatArray
    crossing: BoolArray
    value: FloatArray
    lam: FloatArray
    coeffs: FloatArray


def cubic_critical_points(cubic: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The roots of the derivative of each cubic ``c0 + c1 x + c2 x^2 + c3 x^3`` (rows
    of coefficients, last axis), NaN where there is none: its critical points."""
    a3, a2, a1 = 3 * cubic[..., 3], 2 * cubic[..., 2], cubic[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = a2 * a2 - 4 * a3 * a1
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        quad = np.abs(a3) > 1e-300
        t1 = np.where(quad, (-a2 - root) / (2 * a3), -a1 / a2)
        t2 = np.where(quad, (-a2 + root) / (2 * a3), np.nan)
    return t1, t2


def analyse_segments(
    table: SegmentTable | Any, R1: ArrayLike, r1: ArrayLike, *, rtol: float = 1e-4
) -> SegmentAnalysis:
    """Check ``n`` designs for singularities on every segment of ``table``.

    ``table`` needs ``base`` (L, 3), ``platform`` (S, L, 3), ``start`` and
    ``step`` (S, 3) (a :class:`SegmentTable`, or the check module's table).

    The roots are exact for the interpolated polynomial (see
    :func:`unit_interval_roots`); a segment whose Bernstein coefficients on
    [0, 1] share a sign (beyond a rounding guard) has none, by the convex hull
    property, and skips the rational arithmetic. The margin without a root is
    certified by branch and bound on sub-intervals ``[l, u]``: ``|det J|`` is a
    cubic, whose minimum there is exact (ends and critical points), and each
    ``rho_i`` is convex in lambda, so ``prod_i max(rho_i(l), rho_i(u))`` bounds
    the denominator; pieces are split until every bound is within ``rtol``
    (relative) of the best value at a point (or a cap of 2^18 pieces; the bound
    stays certified, only looser).
    """
    R1 = np.atleast_1d(np.asarray(R1, float))
    r1 = np.atleast_1d(np.asarray(r1, float))
    base, platform = np.asarray(table.base), np.asarray(table.platform)
    start, step = np.asarray(table.start), np.asarray(table.step)
    n, S = len(R1), len(start)
    coeffs = det_coefficients(base, platform, start, step, R1, r1)
    degenerate = (R1 == 0.0) | (r1 == 0.0)
    # Singular throughout when |det J~| is below IDENTICALLY_SINGULAR at the 4 nodes:
    # det J is a cubic, at most 1.63 times (the Lebesgue constant of the nodes) its
    # largest node value on [0, 1]; the region's free cells bound it from below.
    at_nodes = normalised_det(coeffs, base, platform, start, step, R1, r1, _NODES)
    identically = (np.max(np.abs(at_nodes), axis=-1) <= IDENTICALLY_SINGULAR) | degenerate[:, None]

    bern = coeffs @ TO_BERNSTEIN.T  # (n, S, 4)
    # Far above the rounding of the conversion (the weights are in [0, 1]).
    guard = 1e-12 * np.sum(np.abs(coeffs), axis=-1)
    root_free = np.all(bern > guard[..., None], axis=-1) | np.all(bern < -guard[..., None], axis=-1)
    root_free &= ~identically

    roots = np.full((n, S, 3), np.nan)
    crossing = np.zeros((n, S, 3), bool)
    singular = identically.copy()
    for i, k in zip(*np.nonzero(~root_free & ~identically), strict=True):
        found = unit_interval_roots(coeffs[i, k])
        for j, (lam_root, mult) in enumerate(found[:3]):
            roots[i, k, j] = lam_root
            crossing[i, k, j] = mult % 2 == 1
        singular[i, k] = bool(found)

    value = np.empty((n, S))
    lam = np.zeros((n, S))
    ok = ~singular
    if ok.any():
        lo, where = _certified_min(
            coeffs, base, platform, start, step, R1, r1, np.nonzero(ok), rtol=rtol
        )
        value[ok] = lo
        lam[ok] = where
    bad = singular & ~identically
    if bad.any():
        di, si = np.nonzero(bad)
        v0 = leg_vectors(base, platform, start, R1, r1)[di, si]
        sampled = _item_normalised(
            coeffs[di, si], v0, step[si], r1[di], np.linspace(0.0, 1.0, 257)
        )  # (b, 257)
        pos = np.max(np.maximum(sampled, 0.0), axis=-1)
        neg = np.max(np.maximum(-sampled, 0.0), axis=-1)
        value[bad] = -np.maximum(np.minimum(pos, neg), _TINY)
        lam[bad] = roots[bad][:, 0]
    value[identically] = -math.inf
    lam[identically] = 0.0
    return SegmentAnalysis(singular, identically, roots, crossing, value, lam, coeffs)


_TINY = 5e-324  # the smallest positive float: a failing margin that is not a depth


def _length_quadratics(v0: FloatArray, d: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``rho_i(lambda)^2 = q0 + q1 lambda + q2 lambda^2`` for items ``v0`` (m, L, 3), ``d`` (m, 3)."""
    dd = d[:, None, :]
    return (
        np.sum(v0 * v0, axis=-1),
        2.0 * np.sum(v0 * dd, axis=-1),
        np.broadcast_to(np.sum(dd * dd, axis=-1), v0.shape[:2]),
    )


def _item_normalised(
    c: FloatArray, v0: FloatArray, d: FloatArray, r1: FloatArray, lam: FloatArray
) -> FloatArray:
    """``det J~`` for items (coefficients ``c`` (m, 4)) at lambdas (K,), shape (m, K)."""
    q0, q1, q2 = _length_quadratics(v0, d)
    x = lam[None, :, None]
    rho2 = (q2[:, None] * x + q1[:, None]) * x + q0[:, None]  # (m, K, L)
    prod = np.prod(np.sqrt(np.maximum(rho2, 0.0)), axis=-1)
    value = ((c[:, 3:4] * lam + c[:, 2:3]) * lam + c[:, 1:2]) * lam + c[:, 0:1]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = value / (r1[:, None] ** 3 * prod)
    return np.asarray(np.where(np.isfinite(out), out, 0.0))


def _certified_min(
    coeffs: FloatArray,
    base: FloatArray,
    platform: FloatArray,
    start: FloatArray,
    step: FloatArray,
    R1: FloatArray,
    r1: FloatArray,
    items: tuple[NDArray[np.intp], ...],
    *,
    rtol: float,
    pieces: int = 8,
    max_rounds: int = 60,
    max_pieces: int = 1 << 18,
) -> tuple[FloatArray, FloatArray]:
    """Certified ``min |det J~|`` on [0, 1] for root-free (design, segment) items."""
    di, si = items
    m = len(di)
    c = coeffs[di, si]  # (m, 4)
    v0 = leg_vectors(base, platform, start, R1, r1)[di, si]  # (m, L, 3)
    rho_quad = _length_quadratics(v0, step[si])
    scale = np.abs(r1[di]) ** 3
    slack = 1e-13 * np.sum(np.abs(c), axis=-1)

    def lengths(x: FloatArray, idx: NDArray[np.intp]) -> FloatArray:
        q0, q1, q2 = rho_quad[0][idx], rho_quad[1][idx], rho_quad[2][idx]
        xx = x[:, None]
        return np.sqrt(np.maximum((q2 * xx + q1) * xx + q0, 0.0))  # (p, L)

    def abs_det(x: FloatArray, idx: NDArray[np.intp]) -> FloatArray:
        cc = c[idx]
        return np.abs(((cc[:, 3] * x + cc[:, 2]) * x + cc[:, 1]) * x + cc[:, 0])

    owner = np.repeat(np.arange(m), pieces)
    lo_x = np.tile(np.arange(pieces) / pieces, m)
    hi_x = lo_x + 1.0 / pieces
    best = np.full(m, np.inf)
    best_at = np.zeros(m)
    lower = np.zeros(m)
    for _ in range(max_rounds):
        # The minimum of |cubic| on [l, u]: at an end or a critical point (no root inside).
        cand = [lo_x, hi_x]
        for t in cubic_critical_points(c[owner]):
            inside = (t > lo_x) & (t < hi_x)
            cand.append(np.where(inside, t, lo_x))
        xs = np.stack(cand, axis=-1)  # (p, 4)
        vals = np.stack([abs_det(xs[:, j], owner) for j in range(xs.shape[1])], axis=-1)
        jmin = np.argmin(vals, axis=-1)
        xmin = xs[np.arange(len(xs)), jmin]
        num = vals[np.arange(len(xs)), jmin]
        den_hi = np.prod(np.maximum(lengths(lo_x, owner), lengths(hi_x, owner)), axis=-1)
        # The rounded critical points can only overshoot the minimum, by a second-order
        # amount: the slack covers it (and the rounding of the cubic).
        lb = np.maximum(num - slack[owner], 0.0) / (scale[owner] * den_hi)
        ub = num / (scale[owner] * np.prod(lengths(xmin, owner), axis=-1))
        # Best value at a point per item, and the lowest bound over the live pieces.
        order = np.lexsort((ub, owner))
        first = order[np.r_[True, owner[order][1:] != owner[order][:-1]]]
        improved = ub[first] < best[owner[first]]
        best[owner[first][improved]] = ub[first][improved]
        best_at[owner[first][improved]] = xmin[first][improved]
        keep = lb <= best[owner]
        owner, lo_x, hi_x, lb = owner[keep], lo_x[keep], hi_x[keep], lb[keep]
        lower = np.full(m, np.inf)
        np.minimum.at(lower, owner, lb)
        # A piece whose bound is within rtol of the best value needs no split.
        live = lb < (1.0 - rtol) * best[owner]
        if not live.any() or len(owner) + np.count_nonzero(live) > max_pieces:
            break
        mid = (lo_x[live] + hi_x[live]) / 2
        owner = np.concatenate([owner[~live], owner[live], owner[live]])
        lo_x, hi_x = (
            np.concatenate([lo_x[~live], lo_x[live], mid]),
            np.concatenate([hi_x[~live], mid, hi_x[live]]),
        )
    lower = np.minimum(lower, best)
    return np.where(lower > 0, lower, best), best_at


# --------------------------------------------------------------------------- the check kind


@register("singularity")
def _check_singularity(context: Context) -> Batch:
    """No segment meets a singularity: ``det J(lambda) != 0`` for lambda in [0, 1]."""
    require_six_legs(context.problem)
    table = context.table
    n, n_seg, n_legs = len(context.R1), table.n_segments, table.n_legs
    result = analyse_segments(table, context.R1, context.r1)
    roots = result.roots  # (n, S, 3)
    failing = np.stack([roots, roots], axis=-1)  # (n, S, 3, 2)
    whole = np.full((3, 2), np.nan)
    whole[0] = (0.0, 1.0)
    failing = np.where(result.identically[..., None, None], whole, failing)
    point = table.start[None] + result.lam[..., None] * table.step[None]
    legs = tuple(range(1, n_legs + 1))
    lower: list[Bound] = ["lower"] * n_seg
    return Batch(
        kind="singularity",
        quantity="det J margin",
        constraint=("singular",) * n_seg,
        bound=lower,
        legs=[legs] * n_seg,
        trajectory=table.trajectory,
        segment=table.segment,
        value=result.value.reshape(n, n_seg),
        limit=np.zeros(n_seg),
        lam=result.lam.reshape(n, n_seg),
        point=point.reshape(n, n_seg, 3),
        failing=failing.reshape(n, n_seg, 3, 2),
    )
