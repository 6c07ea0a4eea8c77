"""An independent brute-force reference for the leg-length constraints.

The region engine works in the (R1, r1) plane with conics (Merlet's maximal and
minimal ellipses); this module does not. For each design it builds the 3-D
attachment points and the leg vectors directly,

.. math:: A_i = R_1 a_i, \\qquad B_i(\\lambda) = C(\\lambda) + r_1 R b_i, \\qquad
          C(\\lambda) = M_1 + \\lambda (M_2 - M_1), \\quad \\lambda \\in [0, 1],

with ``a_i = (cos alpha_i, sin alpha_i, 0)``, ``b_i = (cos beta_i, sin beta_i, 0)``
(degrees) and ``R = Rotation.from_euler(problem.euler, trajectory.orientation,
degrees=True).as_matrix()`` (``base_from_platform``). Every pair of consecutive
points of a trajectory's path is one segment; a single-point path is one pose (a
segment of zero length). The leg vector ``v(lambda) = P + lambda d`` with
``P = M_1 + r_1 R b_i - R_1 a_i`` and ``d = M_2 - M_1`` is affine in lambda, so over a
segment the longest leg is at an end and the shortest is at the clamped
closest-approach parameter ``lambda* = clip(-P.d / d.d, 0, 1)`` (0 when ``d = 0``).
Nothing here imports hexdesign beyond the problem dataclasses.

Why a margin bounds the engine's errors
---------------------------------------
For one leg and one segment the two constraint values are
``g_max = max_lambda rho - rho_max`` and ``g_min = min_lambda rho - rho_min``;
the design is allowable for that leg iff ``g_max <= 0`` and ``g_min >= 0`` on every
segment of every trajectory. As a function of the design, the leg length at a fixed
pose is ``rho = |C + r_1 R b - R_1 a|`` with unit ``a`` and ``R b``, so

.. math:: |\\rho(p) - \\rho(q)| \\le |\\Delta R_1| + |\\Delta r_1| \\le \\sqrt{2}\\,|p - q|,

that is rho is sqrt(2)-Lipschitz in (R1, r1). The maximum and the minimum over
lambda of sqrt(2)-Lipschitz functions are sqrt(2)-Lipschitz, hence so are
``g_max`` and ``g_min``, their absolute values and the minimum of those over
segments: the leg's *margin* (:func:`length_margin`).

The engine reports an ``error_bound`` eps: every design it misclassifies lies within
eps of a constraint boundary, a point ``q`` where some constraint value vanishes.
If the engine misclassifies design ``p`` for leg ``k``, then some constraint of
leg ``k`` vanishes at a ``q`` with ``|p - q| <= eps``, and the Lipschitz bound gives
``margin_k(p) <= sqrt(2) * eps``. For the whole robot (every leg) the same holds for
at least one leg. A disagreement between the engine and this reference at a design
whose margin exceeds ``sqrt(2) * eps`` is therefore a bug in one of the two; that is
what the cross-check tests assert.

Shapes: ``n`` designs, ``n_legs`` legs, ``n_segments`` segments in total (over all
trajectories, in the order of the trajectories and of their paths).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from hexdesign.model.problem import Problem

__all__ = [
    "SQRT2",
    "Segments",
    "grid",
    "length_extremes",
    "length_margin",
    "length_valid",
    "segment_table",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

SQRT2 = math.sqrt(2.0)

# Designs handled at once, so that the (chunk, n_legs, n_segments, 3) arrays stay small.
_ELEMENTS_PER_CHUNK = 1_000_000


class Segments(NamedTuple):
    """Every segment of every trajectory, flattened.

    ``start``, ``end``: (n_segments, 3) platform-centre positions, base frame.
    ``rotation``: (n_segments, 3, 3) ``base_from_platform`` of the segment's trajectory.
    ``trajectory``: (n_segments,) index of the trajectory the segment belongs to.
    """

    start: FloatArray
    end: FloatArray
    rotation: FloatArray
    trajectory: NDArray[np.int64]


def segment_table(problem: Problem) -> Segments:
    """The segments of all trajectories, with their rotations; see :class:`Segments`."""
    starts, ends, rotations, owners = [], [], [], []
    for index, trajectory in enumerate(problem.trajectories):
        path = np.asarray(trajectory.path, dtype=float).reshape(-1, 3)
        if len(path) == 1:
            first, second = path, path
        else:
            first, second = path[:-1], path[1:]
        rot = Rotation.from_euler(
            problem.euler, np.asarray(trajectory.orientation, dtype=float), degrees=True
        ).as_matrix()
        starts.append(first)
        ends.append(second)
        rotations.append(np.broadcast_to(rot, (len(first), 3, 3)))
        owners.append(np.full(len(first), index, dtype=np.int64))
    if not starts:
        empty = np.zeros((0, 3))
        return Segments(empty, empty.copy(), np.zeros((0, 3, 3)), np.zeros(0, dtype=np.int64))
    return Segments(
        np.concatenate(starts),
        np.concatenate(ends),
        np.concatenate(rotations),
        np.concatenate(owners),
    )


def _designs(R1: ArrayLike, r1: ArrayLike) -> tuple[FloatArray, FloatArray]:
    big, small = np.broadcast_arrays(np.asarray(R1, dtype=float), np.asarray(r1, dtype=float))
    return big.ravel(), small.ravel()


def _unit(angles_deg: list[float]) -> FloatArray:
    rad = np.radians(np.asarray(angles_deg, dtype=float))
    return np.stack([np.cos(rad), np.sin(rad), np.zeros_like(rad)], axis=-1)


def length_extremes(
    problem: Problem, R1: ArrayLike, r1: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Shortest and longest length of every leg over every segment.

    Parameters
    ----------
    problem
        The robot and its trajectories.
    R1, r1
        Designs, arrays of shape (n,) (anything that broadcasts together and is raveled).

    Returns
    -------
    shortest, longest
        Arrays of shape (n, n_legs, n_segments), in length units.
    """
    R1, r1 = _designs(R1, r1)
    seg = segment_table(problem)
    a = _unit([leg.alpha for leg in problem.legs])  # (L, 3) base frame
    b = _unit([leg.beta for leg in problem.legs])  # (L, 3) platform frame
    q = np.einsum("sij,lj->lsi", seg.rotation, b)  # (L, S, 3) R b, base frame
    d = seg.end - seg.start  # (S, 3)
    dd = np.einsum("si,si->s", d, d)
    n, n_legs, n_seg = len(R1), len(a), len(d)
    shortest = np.empty((n, n_legs, n_seg))
    longest = np.empty((n, n_legs, n_seg))
    chunk = max(1, _ELEMENTS_PER_CHUNK // max(1, n_legs * n_seg))
    for lo in range(0, n, chunk):
        hi = min(n, lo + chunk)
        big = R1[lo:hi, None, None, None]
        small = r1[lo:hi, None, None, None]
        base_point = big * a[None, :, None, :]  # A_i, (m, L, 1, 3)
        offset = small * q[None]  # B_i - C, (m, L, S, 3)
        at_start = seg.start[None, None] + offset - base_point  # A_iB_i at lambda = 0
        at_end = seg.end[None, None] + offset - base_point  # A_iB_i at lambda = 1
        along = np.einsum("mlsi,si->mls", at_start, d)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(dd > 0, -along / np.where(dd > 0, dd, 1.0), 0.0)
        lam = np.clip(lam, 0.0, 1.0)
        closest = at_start + lam[..., None] * d[None, None]
        shortest[lo:hi] = np.linalg.norm(closest, axis=-1)
        longest[lo:hi] = np.maximum(
            np.linalg.norm(at_start, axis=-1), np.linalg.norm(at_end, axis=-1)
        )
    return shortest, longest


def _limits(problem: Problem) -> tuple[FloatArray, FloatArray]:
    rho_min = np.array([leg.rho_min for leg in problem.legs], dtype=float)
    rho_max = np.array([leg.rho_max for leg in problem.legs], dtype=float)
    return rho_min[None, :, None], rho_max[None, :, None]


def length_valid(problem: Problem, R1: ArrayLike, r1: ArrayLike) -> tuple[BoolArray, BoolArray]:
    """Which designs keep every leg within its limits along every trajectory.

    Returns
    -------
    per_leg
        Boolean (n, n_legs): ``rho_min <= rho <= rho_max`` for that leg at every pose
        of every segment of every trajectory.
    common
        Boolean (n,): the same for all legs.
    """
    shortest, longest = length_extremes(problem, R1, r1)
    rho_min, rho_max = _limits(problem)
    per_leg = np.all((shortest >= rho_min) & (longest <= rho_max), axis=2)
    return per_leg, np.all(per_leg, axis=1)


def length_margin(problem: Problem, R1: ArrayLike, r1: ArrayLike) -> FloatArray:
    """Distance, in length units, of each leg's constraint values to their limits.

    ``min`` over segments of ``min(|longest - rho_max|, |shortest - rho_min|)``,
    shape (n, n_legs); ``inf`` when there are no segments. It is sqrt(2)-Lipschitz
    in (R1, r1) (module docstring), so a design misclassified by a region whose
    boundary error is at most ``eps`` has a margin of at most ``sqrt(2) * eps`` for
    the leg concerned.
    """
    shortest, longest = length_extremes(problem, R1, r1)
    rho_min, rho_max = _limits(problem)
    gap = np.minimum(np.abs(longest - rho_max), np.abs(shortest - rho_min))
    if gap.shape[2] == 0:
        return np.full(gap.shape[:2], np.inf)
    return np.min(gap, axis=2)


def grid(window_bounds: tuple[float, float, float, float], n: int) -> tuple[FloatArray, FloatArray]:
    """An ``n`` x ``n`` grid of designs at the cell centres of a window.

    Parameters
    ----------
    window_bounds
        ``(R1_lo, r1_lo, R1_hi, r1_hi)``, shapely's bounds order (``Window.bounds``).
    n
        Cells per side.

    Returns
    -------
    R1, r1
        Flattened arrays of shape (n * n,); ``reshape(n, n)[i, j]`` is the design
        ``(R1_i, r1_j)``. Cell centres never lie on the window's edges.
    """
    big_lo, small_lo, big_hi, small_hi = (float(v) for v in window_bounds)
    centres = (np.arange(n) + 0.5) / n
    big = big_lo + centres * (big_hi - big_lo)
    small = small_lo + centres * (small_hi - small_lo)
    R1, r1 = np.meshgrid(big, small, indexing="ij")
    return R1.ravel(), r1.ravel()
