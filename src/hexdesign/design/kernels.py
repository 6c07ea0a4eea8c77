"""Compiled kernels (numba) of the design's certificates.

:func:`free_cells` is the singularity-free certificate of a quadtree's cells
(``hexdesign.design.singularity``'s Bernstein coefficients of ``Q`` over each cell
and segment, and the bound on ``|det J~|``), cell by cell.

:func:`condition_box_classes` is the per-matrix work of
:func:`hexdesign.design.indices.condition_classes` (the leg rows of ``J_L`` at the
boxes' centres, how far they move over each box, ``J_L^T J_L``, ``sigma_max``'s
certified upper bound, both Weyl tests and the moment block's test), one box and
pose at a time in compiled code instead of about 150 numpy operations over every
box and pose: the cost of the certificate was numpy's per-operation overhead on
small arrays (about 2.5 microseconds a 6 x 6 matrix), not arithmetic.

This module imports numba (about 0.4 s): import it only where the kernel is
needed (:func:`hexdesign.design.indices.condition_classes` does, on its first
call). The compiled code is cached on disk (``cache=True``), so a new process
loads it instead of compiling it again.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

__all__ = ["condition_box_classes", "free_cells", "load", "singular_cells"]


@njit(cache=True, error_model="numpy")
def _definite(m: np.ndarray, k: int, shift: float, rows: np.ndarray) -> bool:  # pragma: no cover
    """Whether ``m[:k, :k] - shift I`` is positive definite: ``LDL^T`` without pivoting.

    The same operations, in the same order, as ``indices._positive_definite`` for
    one matrix (its lower triangle, updated in place in ``rows``); it stops at the
    first pivot that is not positive (NaN included).
    """
    for i in range(k):
        for c in range(i + 1):
            rows[i, c] = m[i, c]
        rows[i, i] = m[i, i] - shift
    for j in range(k):
        pivot = rows[j, j]
        if not pivot > 0.0:
            return False
        inverse = 1.0 / pivot
        for i in range(j + 1, k):
            factor = rows[i, j] * inverse
            for c in range(j + 1, i + 1):
                rows[i, c] = rows[i, c] - factor * rows[c, j]
    return True


@njit(cache=True, error_model="numpy")
def _square(m: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """``out = m @ m`` for a symmetric 6 x 6 ``m`` (the lower triangle computed, mirrored)."""
    for i in range(6):
        for j in range(i + 1):
            s = 0.0
            for c in range(6):
                s += m[i, c] * m[c, j]
            out[i, j] = s
            out[j, i] = s


@njit(cache=True, error_model="numpy")
def _gram(a: np.ndarray, n_rows: int, k: int, out: np.ndarray) -> None:  # pragma: no cover
    """``out[:k, :k] = a[:n_rows, :k]^T a[:n_rows, :k]`` (the lower triangle computed,
    mirrored; each entry summed over the rows in order)."""
    for i in range(k):
        for j in range(i + 1):
            s = 0.0
            for r in range(n_rows):
                s += a[r, i] * a[r, j]
            out[i, j] = s
            out[j, i] = s


def condition_box_classes(
    centre: FloatArray,
    platform: FloatArray,
    base: FloatArray,
    x: FloatArray,
    k0: FloatArray,
    dk: FloatArray,
    dist: FloatArray,
    reach: FloatArray,
    qn: FloatArray,
    ok: NDArray[np.bool_],
    moment_test: NDArray[np.bool_],
    good_at: float,
    bad_at: float,
) -> tuple[NDArray[np.int8], NDArray[np.bool_]]:
    """Each box's class (1 good, -1 bad, 0 undecided) and whether the kernel left it to
    the numpy path (its certificate of ``sigma_max`` failed, or a value is not finite).

    Parameters
    ----------
    centre, platform, base
        The poses: platform centres (P, 3), rotated platform directions ``q_i``
        (P, L, 3), base directions ``a_i`` (L, 3); C-contiguous float arrays.
    x
        (n, 2): the boxes' centres (R1, r1), length units.
    k0, dk
        (n,): ``k = r1 / L`` at the centres and its largest change over the boxes.
    dist
        (n,): the boxes' half-diagonals, length units.
    reach, qn
        (P, L): ``sqrt(lambda_max)`` of the Gram matrix of ``(a_i, q_i)`` and ``|q_i|``.
    ok
        (n,): where ``L > 0`` over the box (elsewhere the class is 0).
    moment_test
        (n,): whether the moment block's bound is asked of the box.
    good_at, bad_at
        The thresholds of the condition number.

    Returns
    -------
    classes, left
        (n,) int8 and (n,) bool. Where ``left`` is set, ``classes`` is 0 and
        meaningless: the caller decides those boxes by the numpy path.
    """
    kernel: Any = _box_classes  # a numba dispatcher
    classes, left = kernel(
        centre, platform, base, x, k0, dk, dist, reach, qn, ok, moment_test, good_at, bad_at
    )
    return classes, left


#: Set by :func:`load`: the certificates then use these kernels
#: (:func:`hexdesign.design.compiled.active`), the numpy paths before.
LOADED = False


def load() -> None:
    """Load (or compile) the kernels now, and use them from now on in this process
    (:mod:`hexdesign.design.compiled`): about 0.5 s on the first call of a process with
    the disk cache, 5 to 10 s without, nothing after. Every study chunk calls it, and the
    local pool's forkserver, so that the workers forked from it start with the
    compiled code."""
    global LOADED
    if LOADED:
        return
    empty = np.empty((0, 3))
    condition_box_classes(
        empty,
        np.empty((0, 0, 3)),
        np.empty((0, 3)),
        np.empty((0, 2)),
        np.empty(0),
        np.empty(0),
        np.empty(0),
        np.empty((0, 0)),
        np.empty((0, 0)),
        np.empty(0, np.bool_),
        np.empty(0, np.bool_),
        1.0,
        1.0,
    )
    free_cells(
        np.empty((0, 4, 4, 4)),
        np.empty(0),
        np.empty((0, 2)),
        np.empty((0, 2)),
        np.empty((1, 4, 4)),
        (np.empty((0, 2)), np.empty((0, 2))),
        (np.empty((0, 3)), np.empty((0, 0, 3)), np.empty((0, 3)), np.empty((0, 3))),
        np.eye(4),
        1.0,
    )
    singular_cells(
        np.empty((0, 4, 4, 4)), np.empty(0), np.empty((0, 2)), np.empty((0, 2)), np.eye(4)
    )
    LOADED = True


@njit(cache=True, error_model="numpy")
def _box_classes(
    centre: np.ndarray,
    platform: np.ndarray,
    base: np.ndarray,
    x: np.ndarray,
    k0: np.ndarray,
    dk: np.ndarray,
    dist: np.ndarray,
    reach: np.ndarray,
    qn: np.ndarray,
    ok: np.ndarray,
    moment_test: np.ndarray,
    good_at: float,
    bad_at: float,
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
    """:func:`condition_box_classes`, compiled."""
    n, n_poses, n_legs = x.shape[0], centre.shape[0], base.shape[0]
    classes = np.zeros(n, np.int8)
    left = np.zeros(n, np.bool_)
    jac = np.empty((n_legs, 6))
    mom = np.empty((n_legs, 3))
    du = np.empty(n_legs)
    gram = np.empty((6, 6))
    work = np.empty((3, 6, 6))
    mgram = np.empty((3, 3))
    v = np.empty(6)
    w = np.empty(6)
    for b in range(n):
        if not ok[b]:
            continue
        all_good, any_bad = True, False
        k = k0[b]
        kbig = abs(k) + dk[b]
        for p in range(n_poses):
            total, moved = _rows(
                centre[p], platform[p], base, x[b], k, dk[b], dist[b], reach[p], qn[p], jac, mom, du
            )
            if not total >= 0.0:  # a leg of length 0 or a value not finite
                left[b] = True
                break
            delta = math.sqrt(total)
            _gram(jac, n_legs, 6, gram)
            low = _top_candidate(gram, work, v, w)
            candidate = low * (1.0 + 1e-2)
            top_hi = candidate * (1.0 + 1e-12)
            # the certificate: candidate I - G positive definite (where it fails, the
            # numpy path's eigenvalue decomposition)
            for i in range(6):
                for c in range(6):
                    work[0, i, c] = -gram[i, c]
            if not (low >= 0.0 and _definite(work[0], 6, -candidate, work[1])):
                left[b] = True
                break
            # Weyl's inequality (see indices._weyl_shifts); each test only while its
            # answer can still change the box's class
            if all_good:
                t = delta + (math.sqrt(top_hi) + delta) / good_at
                all_good = _definite(gram, 6, t * t + 1e-12 * top_hi, work[1])
            if not any_bad:
                t = (math.sqrt(low * (1.0 - 1e-12)) - delta) / bad_at - delta
                any_bad = (
                    math.isfinite(t)
                    and math.isfinite(top_hi)
                    and t > 0.0
                    and not _definite(gram, 6, t * t - 1e-12 * top_hi, work[1])
                )
                if moment_test[b] and not any_bad:
                    any_bad = _moment_bad(
                        gram, mom, du, qn[p], kbig, moved, bad_at, mgram, work[1], w
                    )
            if any_bad and not all_good:
                break  # -1 whatever the other poses say
        if not left[b]:
            classes[b] = 1 if all_good else (-1 if any_bad else 0)
    return classes, left


@njit(cache=True, error_model="numpy")
def _rows(
    centre: np.ndarray,
    platform: np.ndarray,
    base: np.ndarray,
    x: np.ndarray,
    k: float,
    change: float,
    dist: float,
    reach: np.ndarray,
    qn: np.ndarray,
    jac: np.ndarray,
    mom: np.ndarray,
    du: np.ndarray,
) -> tuple[float, float]:  # pragma: no cover
    """The rows ``[u_i, k (q_i x u_i)]`` of ``J_L`` at one box's centre and pose (into
    ``jac``, ``q_i x u_i`` into ``mom``), ``|du_i|`` over the box (into ``du``), and
    ``(delta^2, |dU|^2)`` (see ``indices._row_changes``); ``(-1, -1)`` where a leg's
    length is 0 or not finite."""
    total, moved = 0.0, 0.0
    for i in range(base.shape[0]):
        s0 = centre[0] + x[1] * platform[i, 0] - x[0] * base[i, 0]
        s1 = centre[1] + x[1] * platform[i, 1] - x[0] * base[i, 1]
        s2 = centre[2] + x[1] * platform[i, 2] - x[0] * base[i, 2]
        rho = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        if not (rho > 0.0 and math.isfinite(rho)):
            return -1.0, -1.0
        u0, u1, u2 = s0 / rho, s1 / rho, s2 / rho
        q0, q1, q2 = platform[i, 0], platform[i, 1], platform[i, 2]
        mom[i, 0] = q1 * u2 - q2 * u1
        mom[i, 1] = q2 * u0 - q0 * u2
        mom[i, 2] = q0 * u1 - q1 * u0
        jac[i, 0], jac[i, 1], jac[i, 2] = u0, u1, u2
        jac[i, 3], jac[i, 4], jac[i, 5] = k * mom[i, 0], k * mom[i, 1], k * mom[i, 2]
        ratio = dist * reach[i] / rho  # sin theta
        if ratio < 1.0:
            d = ratio * math.sqrt(2.0 / (1.0 + math.sqrt(max(1.0 - ratio * ratio, 0.0))))
        else:
            d = 2.0
        du[i] = d
        dw = change * qn[i] + abs(k) * qn[i] * d
        total += d * d + dw * dw
        moved += d * d
    if not math.isfinite(total):
        return -1.0, -1.0
    return total, moved


@njit(cache=True, error_model="numpy")
def _top_candidate(
    gram: np.ndarray, work: np.ndarray, v: np.ndarray, w: np.ndarray
) -> float:  # pragma: no cover
    """A lower bound on ``lambda_max(gram)`` (6 x 6, PSD) to certify, as
    ``indices._top_candidates``: the Rayleigh quotient of ``G^24 e_j`` (``G^8`` by
    squaring, scaled by the trace; ``j`` its largest diagonal entry); -1 where the
    trace is not finite and positive."""
    trace = 0.0
    for i in range(6):
        trace += gram[i, i]
    if not (math.isfinite(trace) and trace > 0.0):
        return -1.0
    for i in range(6):
        for j in range(6):
            work[1, i, j] = gram[i, j] / trace
    _square(work[1], work[2])
    _square(work[2], work[1])
    _square(work[1], work[2])
    power = work[2]
    j = 0
    for i in range(1, 6):
        if power[i, i] > power[j, j]:
            j = i
    for i in range(6):
        v[i] = power[i, j]
    for _ in range(2):
        norm = 0.0
        for i in range(6):
            s = 0.0
            for c in range(6):
                s += power[i, c] * v[c]
            w[i] = s
            norm += s * s
        norm = math.sqrt(norm)
        if not norm > 0.0:
            norm = 1.0
        for i in range(6):
            v[i] = w[i] / norm
    num, den = 0.0, 0.0
    for i in range(6):
        s = 0.0
        for c in range(6):
            s += gram[i, c] * v[c]
        num += v[i] * s
        den += v[i] * v[i]
    return max(num / max(den, 1e-300), 0.0)


@njit(cache=True, error_model="numpy")
def _moment_bad(
    gram: np.ndarray,
    mom: np.ndarray,
    du: np.ndarray,
    qn: np.ndarray,
    kbig: float,
    moved: float,
    bad_at: float,
    mgram: np.ndarray,
    rows: np.ndarray,
    w: np.ndarray,
) -> bool:  # pragma: no cover
    """The moment block's test at one box and pose, as ``indices._small_moment_bad``:
    ``kappa >= top / (kbig (sigma_3(M) + |dM|)) >= bad_at`` with ``top = sigma_max(U) -
    |dU|``, ``sigma_max(U)^2`` bounded below by a Rayleigh quotient of ``U^T U``
    (``gram``'s upper-left block) and ``sigma_3(M)`` above ``t`` tested on ``M^T M``.
    ``moved`` is ``|dU|^2``."""
    n_legs = mom.shape[0]
    j = 0
    for i in range(1, 3):
        if gram[i, i] > gram[j, j]:
            j = i
    norm = math.sqrt(gram[0, j] * gram[0, j] + gram[1, j] * gram[1, j] + gram[2, j] * gram[2, j])
    if not norm > 0.0:
        norm = 1.0
    for i in range(3):
        w[i] = gram[i, j] / norm
    num, den = 0.0, 0.0
    for i in range(3):
        s = gram[i, 0] * w[0] + gram[i, 1] * w[1] + gram[i, 2] * w[2]
        num += s * w[i]
        den += w[i] * w[i]
    top = math.sqrt(max(num / max(den, 1e-300), 0.0) * (1.0 - 1e-12)) - math.sqrt(moved)
    if not top > 0.0:
        return False
    if kbig == 0.0:
        return True
    d_m = 0.0
    for i in range(n_legs):
        d_m += (qn[i] * du[i]) * (qn[i] * du[i])
    t = top / (kbig * bad_at) - math.sqrt(d_m)
    _gram(mom, n_legs, 3, mgram)
    trace = 0.0
    for i in range(3):
        trace += mgram[i, i]
    if not (math.isfinite(t) and math.isfinite(trace) and t > 0.0):
        return False
    return not _definite(mgram, 3, t * t - 1e-12 * trace, rows)


def free_cells(
    coeffs: FloatArray,
    guard: FloatArray,
    xs: FloatArray,
    ys: FloatArray,
    pieces: FloatArray,
    corners: tuple[FloatArray, FloatArray],
    segments: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    to_bernstein: FloatArray,
    smallest: float,
) -> NDArray[np.bool_]:
    """Which cells ``xs[n] x ys[n]`` are certified free of singularity on every segment:
    the certificate of ``design.singularity._certified_free``, cell by cell.

    Parameters
    ----------
    coeffs, guard
        ``Q``'s power coefficients (S, 4, 4, 4) in ``(X, Y, lambda)`` and the
        certificates' margins (S,).
    xs, ys
        (n, 2): the cells' ranges in ``X`` and ``Y`` (the window's unit coordinates).
    pieces
        (K, 4, 4): the matrices taking power coefficients in ``lambda`` to
        Bernstein ones on each lambda piece.
    corners
        ``(R1, r1)``, (n, 2) each: the cells' ranges in length units.
    segments
        ``(base, platform, start, step)``: (L, 3), (S, L, 3), (S, 3), (S, 3).
    to_bernstein
        (4, 4): power to Bernstein coefficients on [0, 1] (degree 3).
    smallest
        The least ``|det J~|`` asked for (``IDENTICALLY_SINGULAR``).

    Returns
    -------
    ndarray of bool, (n,)
        Free where, on every segment and lambda piece, the Bernstein coefficients
        of ``Q`` over the cell are all above ``guard`` or all below ``-guard``, and
        ``min |R1|^3 min |Q| / prod_i max rho_i`` is above ``smallest``.
    """
    kernel: Any = _free_cells
    base, platform, start, step = segments
    out: NDArray[np.bool_] = kernel(
        coeffs,
        guard,
        xs,
        ys,
        pieces,
        corners[0],
        corners[1],
        base,
        platform,
        start,
        step,
        to_bernstein,
        smallest,
    )
    return out


#: Binomial coefficients ``comb(i, j)``, (4, 4).
_COMB = np.array([[math.comb(i, j) for j in range(4)] for i in range(4)], float)


@njit(cache=True, error_model="numpy")
def _axis_matrix(
    lo: float, hi: float, to_bernstein: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover
    """``design.singularity._axis_matrices`` of one range: power coefficients in ``t`` to
    Bernstein ones in ``s`` on ``t = lo + (hi - lo) s``."""
    w = hi - lo
    shift = np.zeros((4, 4))
    for i in range(4):
        for j in range(i + 1):
            shift[j, i] = _COMB[i, j] * lo ** (i - j) * w**j
    for k in range(4):
        for i in range(4):
            s = 0.0
            for j in range(4):
                s += to_bernstein[k, j] * shift[j, i]
            out[k, i] = s


@njit(cache=True, error_model="numpy")
def _free_cells(
    coeffs: np.ndarray,
    guard: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    pieces: np.ndarray,
    R1: np.ndarray,
    r1: np.ndarray,
    base: np.ndarray,
    platform: np.ndarray,
    start: np.ndarray,
    step: np.ndarray,
    to_bernstein: np.ndarray,
    smallest: float,
) -> np.ndarray:  # pragma: no cover
    """:func:`free_cells`, compiled."""
    n, n_seg, n_pieces, n_legs = xs.shape[0], coeffs.shape[0], pieces.shape[0], base.shape[0]
    free = np.zeros(n, np.bool_)
    mx = np.empty((4, 4))
    my = np.empty((4, 4))
    t1 = np.empty((4, 4, 4))
    t2 = np.empty((4, 4, 4))
    for m in range(n):
        if R1[m, 0] <= 0.0 and R1[m, 1] >= 0.0:
            continue  # across R1 = 0: never free
        cube = min(abs(R1[m, 0]), abs(R1[m, 1])) ** 3
        _axis_matrix(xs[m, 0], xs[m, 1], to_bernstein, mx)
        _axis_matrix(ys[m, 0], ys[m, 1], to_bernstein, my)
        ok = True
        for s in range(n_seg):
            g = guard[s]
            qmin = np.inf
            for h in range(n_pieces):
                # B[a, b, c] = sum mx[a, i] my[b, j] pieces[h, c, k] coeffs[s, i, j, k]
                for i in range(4):
                    for j in range(4):
                        for c in range(4):
                            acc = 0.0
                            for k in range(4):
                                acc += pieces[h, c, k] * coeffs[s, i, j, k]
                            t1[i, j, c] = acc
                for i in range(4):
                    for b in range(4):
                        for c in range(4):
                            acc = 0.0
                            for j in range(4):
                                acc += my[b, j] * t1[i, j, c]
                            t2[i, b, c] = acc
                sign = 0
                for a in range(4):
                    for b in range(4):
                        for c in range(4):
                            acc = 0.0
                            for i in range(4):
                                acc += mx[a, i] * t2[i, b, c]
                            if acc > g:
                                sign |= 1
                            elif acc < -g:
                                sign |= 2
                            else:
                                sign = 3
                            qmin = min(qmin, abs(acc))
                if sign == 3:
                    ok = False
                    break
            if not ok:
                break
            # prod_i max rho_i over the cell x [0, 1]: at its 8 corners (rho_i convex)
            lengths = 1.0
            for leg in range(n_legs):
                top = 0.0
                for x in (R1[m, 0], R1[m, 1]):
                    for y in (r1[m, 0], r1[m, 1]):
                        v0 = start[s, 0] + y * platform[s, leg, 0] - x * base[leg, 0]
                        v1 = start[s, 1] + y * platform[s, leg, 1] - x * base[leg, 1]
                        v2 = start[s, 2] + y * platform[s, leg, 2] - x * base[leg, 2]
                        top = max(top, math.sqrt(v0 * v0 + v1 * v1 + v2 * v2))
                        v0, v1, v2 = v0 + step[s, 0], v1 + step[s, 1], v2 + step[s, 2]
                        top = max(top, math.sqrt(v0 * v0 + v1 * v1 + v2 * v2))
                lengths *= top
            if not cube * qmin / lengths > smallest:
                ok = False
                break
        free[m] = ok
    return free


def singular_cells(
    coeffs: FloatArray, guard: FloatArray, xs: FloatArray, ys: FloatArray, to_bernstein: FloatArray
) -> NDArray[np.bool_]:
    """Which cells ``xs[n] x ys[n]`` are certified singular throughout: the certificate of
    ``design.singularity._certified_singular``, cell by cell.

    For some segment, at the two lambdas where ``Q``'s cubic at the cell's centre is
    largest and smallest on [0, 1], the 2-D Bernstein coefficients over the cell are
    all above ``guard`` at the one and all below ``-guard`` at the other (every
    design of the cell then has a root between them). Arguments as :func:`free_cells`.
    """
    kernel: Any = _singular_cells
    out: NDArray[np.bool_] = kernel(coeffs, guard, xs, ys, to_bernstein)
    return out


@njit(cache=True, error_model="numpy")
def _extreme_lambdas(cubic: np.ndarray) -> tuple[float, float]:  # pragma: no cover
    """``design.singularity._extreme_lambdas`` of one cubic: the lambdas in [0, 1] where
    it is largest and smallest (the first of equal values, among 0, 1 and the
    critical points inside)."""
    c1, c2, c3 = cubic[1], cubic[2], cubic[3]
    a, b = 3 * c3, 2 * c2
    disc = b * b - 4 * a * c1
    root = math.sqrt(disc) if disc >= 0 else math.nan
    if abs(a) > 1e-300:
        t1, t2 = (-b - root) / (2 * a), (-b + root) / (2 * a)
    else:
        t1, t2 = -c1 / b, math.nan
    cands = (0.0, 1.0, t1 if 0 < t1 < 1 else 0.0, t2 if 0 < t2 < 1 else 0.0)
    hi = lo = 0.0
    v_hi = v_lo = 0.0
    for n in range(4):
        t = cands[n]
        v = cubic[0] + cubic[1] * t + cubic[2] * (t * t) + cubic[3] * (t * t * t)
        if n == 0 or v > v_hi:
            hi, v_hi = t, v
        if n == 0 or v < v_lo:
            lo, v_lo = t, v
    return hi, lo


@njit(cache=True, error_model="numpy")
def _singular_cells(
    coeffs: np.ndarray, guard: np.ndarray, xs: np.ndarray, ys: np.ndarray, to_bernstein: np.ndarray
) -> np.ndarray:  # pragma: no cover
    """:func:`singular_cells`, compiled."""
    n, n_seg = xs.shape[0], coeffs.shape[0]
    out = np.zeros(n, np.bool_)
    mx = np.empty((4, 4))
    my = np.empty((4, 4))
    cubic = np.empty(4)
    at = np.empty((4, 4))
    for m in range(n):
        xc, yc = (xs[m, 0] + xs[m, 1]) / 2, (ys[m, 0] + ys[m, 1]) / 2
        _axis_matrix(xs[m, 0], xs[m, 1], to_bernstein, mx)
        _axis_matrix(ys[m, 0], ys[m, 1], to_bernstein, my)
        for s in range(n_seg):
            for k in range(4):
                acc = 0.0
                for i in range(4):
                    for j in range(4):
                        acc += xc**i * yc**j * coeffs[s, i, j, k]
                cubic[k] = acc
            g = guard[s]
            both = True
            for which, lam in enumerate(_extreme_lambdas(cubic)):
                for i in range(4):
                    for j in range(4):
                        acc = 0.0
                        for k in range(4):
                            acc += lam**k * coeffs[s, i, j, k]
                        at[i, j] = acc
                for a in range(4):
                    for b in range(4):
                        acc = 0.0
                        for i in range(4):
                            for j in range(4):
                                acc += mx[a, i] * my[b, j] * at[i, j]
                        if not (acc > g if which == 0 else acc < -g):
                            both = False
                            break
                    if not both:
                        break
                if not both:
                    break
            if both:
                out[m] = True
                break
    return out
