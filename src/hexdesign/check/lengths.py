"""The check kind ``"length"``: ``rho_min <= |v(lambda)| <= rho_max`` on every segment.

Closed form (see :mod:`hexdesign.check.core`): ``rho(lambda)^2`` is a convex
quadratic on each segment, its maximum at an end, its minimum at the clamped foot
of the perpendicular, and the failing lambdas are the roots of a quadratic.
"""

from __future__ import annotations

import numpy as np

from hexdesign.check.core import (
    Batch,
    Context,
    FloatArray,
    cross_norm,
    dot,
    interval,
    quadratic_roots,
    register,
)

__all__: list[str] = []


@register("length")
def _check_lengths(context: Context) -> Batch:
    """Leg-length limits: ``rho_min <= |v(lambda)| <= rho_max`` on every segment."""
    table = context.table
    legs = context.problem.legs
    n, n_seg, n_legs = len(context.R1), table.n_segments, table.n_legs
    rho_min = np.array([leg.rho_min for leg in legs], dtype=float)
    rho_max = np.array([leg.rho_max for leg in legs], dtype=float)

    v0 = context.leg_vectors()  # (n, S, L, 3)
    d = np.broadcast_to(table.step[None, :, None, :], v0.shape)
    aa = dot(d, d)  # |d|^2, (n, S, L)
    moving = aa > 0.0
    vd = dot(v0, d)
    len0 = np.sqrt(dot(v0, v0))
    len1 = np.sqrt(dot(v0 + d, v0 + d))

    # Maximum: rho is convex in lambda, so at an end.
    lam_hi = np.where(len1 > len0, 1.0, 0.0)
    value_hi = np.maximum(len0, len1)

    # Minimum: at the clamped foot of the perpendicular from A_i to the line B_i runs on.
    with np.errstate(divide="ignore", invalid="ignore"):
        foot = np.where(moving, -vd / np.where(moving, aa, 1.0), 0.0)
    lam_lo = np.clip(foot, 0.0, 1.0)
    v_lo = v0 + lam_lo[..., None] * d
    value_lo = np.sqrt(dot(v_lo, v_lo))

    # rho(lambda)^2 - rho_lim^2 = aa lambda^2 + 2 vd lambda + (len0^2 - rho_lim^2); its
    # quarter-discriminant is |d|^2 (rho_lim^2 - dist^2), dist = |v0 x d| / |d| the
    # distance from the line to the joint, written as products to avoid cancellation.
    norm_d = np.sqrt(aa)
    cross = cross_norm(v0, d)

    def roots(limit: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        c = (len0 - limit) * (len0 + limit)
        disc = (norm_d * limit - cross) * (norm_d * limit + cross)
        lo, hi = quadratic_roots(aa, vd, c, disc)
        return lo, hi, disc

    # rho > rho_max: outside the roots; all of it if the line never comes within rho_max.
    lo, hi, disc = roots(rho_max)
    whole = np.where(moving, disc <= 0.0, len0 > rho_max)
    split = moving & (disc > 0.0)
    first = split & (lo > 0.0)
    second = split & (hi < 1.0)
    touching = first & second & (np.minimum(lo, 1.0) >= np.maximum(hi, 0.0))
    whole = whole | touching
    first = first & ~touching
    second = second & ~touching
    fail_max = np.stack(
        [
            np.where(whole[..., None], [0.0, 1.0], interval(first, 0.0, np.minimum(lo, 1.0))),
            interval(second, np.maximum(hi, 0.0), 1.0),
        ],
        axis=-2,
    )  # (n, S, L, 2, 2)

    # rho < rho_min: between the roots.
    lo, hi, disc = roots(rho_min)
    inside = moving & (disc > 0.0) & (lo < 1.0) & (hi > 0.0)
    below = interval(inside, np.maximum(lo, 0.0), np.minimum(hi, 1.0))
    below = np.where((~moving & (len0 < rho_min))[..., None], [0.0, 1.0], below)
    fail_min = np.stack([below, np.full_like(below, np.nan)], axis=-2)

    # Items ordered by segment, then leg, then (rho_min, rho_max).
    m = n_seg * n_legs * 2
    value = np.stack([value_lo, value_hi], axis=-1).reshape(n, m)
    lam = np.stack([lam_lo, lam_hi], axis=-1).reshape(n, m)
    point = (
        table.start[None, :, None, None, :]
        + lam.reshape(n, n_seg, n_legs, 2)[..., None] * table.step[None, :, None, None, :]
    )
    limit = np.broadcast_to(np.stack([rho_min, rho_max], axis=-1), (n_seg, n_legs, 2))
    failing = np.stack([fail_min, fail_max], axis=3)  # (n, S, L, 2, 2, 2)
    return Batch(
        kind="length",
        quantity="length",
        constraint=("rho_min", "rho_max") * (n_seg * n_legs),
        bound=("lower", "upper") * (n_seg * n_legs),
        legs=[(leg + 1,) for _ in range(n_seg) for leg in range(n_legs) for _ in range(2)],
        trajectory=np.repeat(table.trajectory, n_legs * 2),
        segment=np.repeat(table.segment, n_legs * 2),
        value=value,
        limit=limit.reshape(m),
        lam=lam,
        point=point.reshape(n, m, 3),
        failing=failing.reshape(n, m, 2, 2),
    )
