"""An independent brute-force reference for link interference.

Like :mod:`bruteforce`, this builds the 3-D robot for each design and imports nothing
of hexdesign but the problem dataclasses: ``A_i = R1 a_i``, ``B_i(lambda) = C(lambda) + r1 R
b_i``, ``C(lambda) = M1 + lambda (M2 - M1)``, with ``R`` from scipy's
``Rotation.from_euler(problem.euler, orientation, degrees=True)``.

* **No thickness.** On each segment the triple product
  ``det[A_j - A_i, B_i - A_i, B_j - A_j]`` is affine in lambda (it vanishes at
  ``lambda_c = F(0) / (F(0) - F(1))``); at ``lambda_c`` the lines are coplanar and the
  segments meet iff the least-squares solution of ``A_i + s u_i = A_j + t u_j`` has no
  residual and ``s, t`` in [0, 1] (the closed-form crossing test). When the triple
  product vanishes along the whole segment (parallel chords, legs in one plane), the
  same test runs at ``COPLANAR_SAMPLES`` values of lambda.
* **Thickness d.** The clearance of a pair is the smallest distance between the axis
  segments over ``n_lambda`` equally spaced lambdas per segment, with the classic
  clamped segment-segment distance. It is an upper bound of the true minimum and
  exceeds it by at most ``|M2 - M1| / (2 (n_lambda - 1))`` (the distance is
  ``|M2 - M1|``-Lipschitz in lambda): :func:`sampling_error`.
* **Shared joints** (equal alpha or equal beta, compared as unit vectors): links of no
  thickness never count; thick links are measured as ``JOINT_FRACTION`` says (the
  distance from link j to link i without its first fraction from the joint, and the
  same swapped; the smaller of the two). Legs with both angles equal coincide: they
  always interfere.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bruteforce import segment_table
from hexdesign.model.problem import Problem

__all__ = [
    "COPLANAR_SAMPLES",
    "JOINT_FRACTION",
    "LegPair",
    "clearance",
    "crossing",
    "leg_pairs",
    "per_leg",
    "sampling_error",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: The documented shared-joint rule for thick links (``docs/interference.md``).
JOINT_FRACTION = 0.2
COPLANAR_SAMPLES = 65

_CHUNK = 200_000


class LegPair(NamedTuple):
    i: int
    j: int
    shared: str  # "", "base", "platform" or "both"


def _unit(angles_deg: list[float]) -> FloatArray:
    rad = np.radians(np.asarray(angles_deg, dtype=float))
    return np.stack([np.cos(rad), np.sin(rad), np.zeros_like(rad)], axis=-1)


def leg_pairs(problem: Problem) -> list[LegPair]:
    """Every pair ``i < j`` (0-based) and the joint it shares."""
    a = _unit([leg.alpha for leg in problem.legs])
    b = _unit([leg.beta for leg in problem.legs])
    out = []
    for i in range(len(a)):
        for j in range(i + 1, len(a)):
            base = np.linalg.norm(a[i] - a[j]) < 1e-9
            plat = np.linalg.norm(b[i] - b[j]) < 1e-9
            out.append(
                LegPair(
                    i,
                    j,
                    "both" if base and plat else "base" if base else "platform" if plat else "",
                )
            )
    return out


def _designs(R1: ArrayLike, r1: ArrayLike) -> tuple[FloatArray, FloatArray]:
    big, small = np.broadcast_arrays(np.asarray(R1, dtype=float), np.asarray(r1, dtype=float))
    return big.ravel(), small.ravel()


def _ends(problem: Problem, R1: FloatArray, r1: FloatArray, pair: LegPair, M1, M2, rot, lam):
    a = _unit([leg.alpha for leg in problem.legs])
    b = _unit([leg.beta for leg in problem.legs])
    p = b @ rot.T
    C = M1 + np.asarray(lam)[..., None] * (M2 - M1)
    Ai = R1[:, None] * a[pair.i]
    Aj = R1[:, None] * a[pair.j]
    Bi = C + r1[:, None] * p[pair.i]
    Bj = C + r1[:, None] * p[pair.j]
    return Ai, Bi, Aj, Bj


def _meet(Ai: FloatArray, Bi: FloatArray, Aj: FloatArray, Bj: FloatArray) -> BoolArray:
    """Whether coplanar segments ``AiBi`` and ``AjBj`` meet: least squares for (s, t)."""
    ui, uj, w = Bi - Ai, Bj - Aj, Aj - Ai
    M = np.stack([ui, -uj], axis=-1)  # (n, 3, 2)
    MtM = np.einsum("nki,nkj->nij", M, M)
    Mtw = np.einsum("nki,nk->ni", M, w)
    det = MtM[:, 0, 0] * MtM[:, 1, 1] - MtM[:, 0, 1] ** 2
    ok = det > 1e-12 * MtM[:, 0, 0] * MtM[:, 1, 1]
    safe = np.where(ok, det, 1.0)
    s = (MtM[:, 1, 1] * Mtw[:, 0] - MtM[:, 0, 1] * Mtw[:, 1]) / safe
    t = (MtM[:, 0, 0] * Mtw[:, 1] - MtM[:, 0, 1] * Mtw[:, 0]) / safe
    resid = np.linalg.norm(Ai + s[:, None] * ui - Aj - t[:, None] * uj, axis=1)
    scale = np.linalg.norm(ui, axis=1) + np.linalg.norm(uj, axis=1) + np.linalg.norm(w, axis=1)
    eps = 1e-12
    inside = (s >= -eps) & (s <= 1 + eps) & (t >= -eps) & (t <= 1 + eps)
    return ok & inside & (resid <= 1e-9 * scale)


def crossing(problem: Problem, R1: ArrayLike, r1: ArrayLike) -> BoolArray:
    """Whether links of no thickness meet on some segment: (n, n_pairs), pairs as :func:`leg_pairs`."""
    R1, r1 = _designs(R1, r1)
    seg = segment_table(problem)
    pairs = leg_pairs(problem)
    out = np.zeros((len(R1), len(pairs)), dtype=bool)
    for k, pair in enumerate(pairs):
        if pair.shared == "both":
            out[:, k] = True
            continue
        if pair.shared:
            continue
        for M1, M2, rot in zip(seg.start, seg.end, seg.rotation, strict=True):
            zero = np.zeros(len(R1))

            def triple(lam, M1=M1, M2=M2, rot=rot, pair=pair):
                Ai, Bi, Aj, Bj = _ends(problem, R1, r1, pair, M1, M2, rot, lam)
                F = np.einsum("ni,ni->n", Aj - Ai, np.cross(Bi - Ai, Bj - Aj))
                size = (
                    np.linalg.norm(Aj - Ai, axis=1)
                    * np.linalg.norm(Bi - Ai, axis=1)
                    * np.linalg.norm(Bj - Aj, axis=1)
                )
                return F, size

            F0, s0 = triple(zero)
            F1, s1 = triple(zero + 1.0)
            flat = (np.abs(F0) <= 1e-11 * s0) & (np.abs(F1) <= 1e-11 * s1)
            with np.errstate(divide="ignore", invalid="ignore"):
                lam_c = np.where(F0 != F1, F0 / (F0 - F1), -1.0)
            once = ~flat & (lam_c >= 0.0) & (lam_c <= 1.0)
            hit = np.zeros(len(R1), dtype=bool)
            if once.any():
                Ai, Bi, Aj, Bj = _ends(
                    problem, R1, r1, pair, M1, M2, rot, np.where(once, lam_c, 0.0)
                )
                hit |= once & _meet(Ai, Bi, Aj, Bj)
            if flat.any():
                for lam in np.linspace(0.0, 1.0, COPLANAR_SAMPLES):
                    Ai, Bi, Aj, Bj = _ends(problem, R1, r1, pair, M1, M2, rot, zero + lam)
                    hit |= flat & _meet(Ai, Bi, Aj, Bj)
            out[:, k] |= hit
    return out


def _segment_distance(P0: FloatArray, P1: FloatArray, Q0: FloatArray, Q1: FloatArray) -> FloatArray:
    """The classic clamped segment-segment distance (Lumelsky), vectorised over rows."""
    d1, d2, r = P1 - P0, Q1 - Q0, P0 - Q0
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    b = np.einsum("...i,...i", d1, d2)
    c = np.einsum("...i,...i", d1, r)
    f = np.einsum("...i,...i", d2, r)
    den = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(den > 1e-12 * a * e, np.clip((b * f - c * e) / den, 0, 1), 0.0)
        t = np.where(e > 0, (b * s + f) / e, 0.0)
        s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
        s = np.where(a > 0, np.nan_to_num(s), 0.0)
        t = np.clip(np.nan_to_num(t), 0, 1)
    gap = P0 + s[..., None] * d1 - Q0 - t[..., None] * d2
    return np.sqrt(np.einsum("...i,...i", gap, gap))


def clearance(problem: Problem, R1: ArrayLike, r1: ArrayLike, n_lambda: int = 129) -> FloatArray:
    """Smallest sampled distance between the axis segments of every pair: (n, n_pairs)."""
    R1, r1 = _designs(R1, r1)
    seg = segment_table(problem)
    pairs = leg_pairs(problem)
    out = np.full((len(R1), len(pairs)), np.inf)
    lams = np.linspace(0.0, 1.0, n_lambda) if n_lambda > 1 else np.zeros(1)
    f = JOINT_FRACTION
    for k, pair in enumerate(pairs):
        if pair.shared == "both":
            out[:, k] = -np.inf
            continue
        for M1, M2, rot in zip(seg.start, seg.end, seg.rotation, strict=True):
            moving = np.any(M1 != M2)
            for lam in lams if moving else lams[:1]:
                Ai, Bi, Aj, Bj = _ends(problem, R1, r1, pair, M1, M2, rot, np.full(len(R1), lam))
                if pair.shared == "base":
                    dist = np.minimum(
                        _segment_distance(Ai + f * (Bi - Ai), Bi, Aj, Bj),
                        _segment_distance(Ai, Bi, Aj + f * (Bj - Aj), Bj),
                    )
                elif pair.shared == "platform":
                    dist = np.minimum(
                        _segment_distance(Ai, Bi - f * (Bi - Ai), Aj, Bj),
                        _segment_distance(Ai, Bi, Aj, Bj - f * (Bj - Aj)),
                    )
                else:
                    dist = _segment_distance(Ai, Bi, Aj, Bj)
                out[:, k] = np.minimum(out[:, k], dist)
    return out


def sampling_error(problem: Problem, n_lambda: int = 129) -> float:
    """How much :func:`clearance` may exceed the true minimum: ``max |M2 - M1| / (2 (n - 1))``."""
    seg = segment_table(problem)
    if len(seg.start) == 0:
        return 0.0
    longest = float(np.max(np.linalg.norm(seg.end - seg.start, axis=1)))
    return longest / (2 * max(n_lambda - 1, 1))


def per_leg(problem: Problem, per_pair: BoolArray) -> BoolArray:
    """Per leg: whether any pair involving it is marked, (n, n_legs)."""
    pairs = leg_pairs(problem)
    out = np.zeros((per_pair.shape[0], len(problem.legs)), dtype=bool)
    for k, pair in enumerate(pairs):
        out[:, pair.i] |= per_pair[:, k]
        out[:, pair.j] |= per_pair[:, k]
    return out
