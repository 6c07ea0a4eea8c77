r"""Exact verification of passive-joint limits (the ``"joints"`` kind of :mod:`hexdesign.check`).

Written from the 3-D geometry, independently of :mod:`hexdesign.constraints.joints`.
On a segment the leg vector (base frame) is ``w(lambda) = v_0 + lambda d``. The
direction tested at the base joint is ``w``; at the platform joint it is
``R^T (-w)`` in the platform frame, so a platform vector ``p`` (face normal or cone
axis, after the radial turn by ``beta_i``) is compared with ``w`` as ``-R p``; a base
vector (after the turn by ``alpha_i``) as itself. With a unit vector ``u`` for it:

* **Face** ``j`` (outward normal ``u``): allowed iff ``u . w <= 0``. The item's
  ``value`` is the largest, over the segment, of the angle in degrees by which the
  direction leaves the face plane, ``asin(u . w / |w|)`` (positive outside); its
  ``limit`` is 0, so ``margin = -value`` is the smallest angle between the
  direction and the face plane, positive inside.
* **Cone** (axis ``u``, half-angle ``h``): ``value`` is the largest angle in degrees
  between the direction and the axis, ``limit = h``, ``margin = h - value``.

Both margins are angles in degrees (the angular distance from the direction to
the face plane, or to the cone). ``u . w / |w|`` is the cosine of the angle between
``u`` and a point moving on a line; its derivative in lambda vanishes where
``(u.d)|w|^2 = (u.w)(w.d)``, which is *linear* in lambda (the quadratic terms
cancel), so the extremes over ``[0, 1]`` are among ``lambda = 0``, ``1`` and that one
root: exact, nothing sampled. The failing lambda are where ``u . w > 0`` (a linear
inequality) for a face; for a cone, the complement of the interval where
``u . w >= cos h |w|``, whose ends are roots of ``(u . w)^2 - cos^2 h |w|^2`` (a
quadratic) or of ``u . w``. Where ``w = 0`` (a leg of zero length) the direction is
undefined: that pose is skipped for the angle and counts as allowed.

Items are ordered by segment, leg, joint (base first), then the pyramid's faces
in order and the cone; constraints are named ``"base pyramid face 2"`` (1-based
faces) or ``"platform cone"``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from hexdesign.check.core import (
    Batch,
    BoolArray,
    Context,
    FloatArray,
    dot,
    quadratic_roots,
    register,
)
from hexdesign.geometry import joint_frame, matrix_from_euler

__all__: list[str] = []


def _items(context: Context) -> tuple[list[tuple[int, str, int, FloatArray, float]], FloatArray]:
    """Every face and cone as ``(leg, joint, face or -1, vector in the joint frame, h)``."""
    items = []
    for i, leg in enumerate(context.problem.legs):
        for joint, limit, turn in (
            ("base", leg.base_joint, leg.alpha),
            ("platform", leg.platform_joint, leg.beta),
        ):
            if limit is None:
                continue
            rz = joint_frame(limit, turn)
            for j, normal in enumerate(limit.pyramid or ()):
                items.append((i, joint, j, rz @ np.asarray(normal, float), 90.0))
            if limit.cone is not None:
                cone = limit.cone
                items.append((i, joint, -1, rz @ np.asarray(cone.axis, float), cone.half_angle))
    rotations = np.stack(
        [
            matrix_from_euler(context.problem.euler, t.orientation)
            for t in context.problem.trajectories
        ]
    )
    return items, rotations


def _extreme_cosines(
    v0: FloatArray, d: FloatArray, u: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Largest and smallest ``u . w / |w|`` over ``lambda`` in [0, 1], with their lambdas.

    Arrays (..., 3) broadcast together; poses with ``w = 0`` are skipped.
    """
    a, b = dot(u, v0), dot(u, d)
    vd, dd, vv = dot(v0, d), dot(d, d), dot(v0, v0)
    with np.errstate(divide="ignore", invalid="ignore"):
        num = b * vv - a * vd
        den = a * dd - b * vd
        star = np.where(den != 0.0, num / np.where(den != 0.0, den, 1.0), 0.0)
    star = np.clip(star, 0.0, 1.0)
    lams = np.stack(np.broadcast_arrays(np.zeros_like(star), np.ones_like(star), star), axis=-1)
    w = v0[..., None, :] + lams[..., None] * d[..., None, :]
    norm = np.sqrt(dot(w, w))
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = dot(u[..., None, :], w) / norm
    defined = norm > 0.0
    hi = np.where(defined, cos, -np.inf)
    lo = np.where(defined, cos, np.inf)
    i_hi = np.argmax(hi, axis=-1)[..., None]
    i_lo = np.argmin(lo, axis=-1)[..., None]
    top = np.take_along_axis(hi, i_hi, -1)[..., 0]
    bottom = np.take_along_axis(lo, i_lo, -1)[..., 0]
    return (
        top,
        np.take_along_axis(lams, i_hi, -1)[..., 0],
        bottom,
        np.take_along_axis(lams, i_lo, -1)[..., 0],
    )


def _face_failing(a: FloatArray, b: FloatArray) -> FloatArray:
    """Closed lambda interval in [0, 1] where ``a + lambda b > 0``: (..., 1, 2), NaN if none."""
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.where(b != 0.0, -a / np.where(b != 0.0, b, 1.0), np.nan)
    whole = (b == 0.0) & (a > 0.0)
    rising = (b > 0.0) & (root < 1.0)
    falling = (b < 0.0) & (root > 0.0)
    lo = np.where(rising, np.maximum(root, 0.0), 0.0)
    hi = np.where(falling, np.minimum(root, 1.0), 1.0)
    some = whole | rising | falling
    out = np.where(some[..., None], np.stack([lo, hi], axis=-1), np.nan)
    return out[..., None, :]


def _cone_failing(v0: FloatArray, d: FloatArray, u: FloatArray, k: FloatArray) -> FloatArray:
    """Closed lambda intervals in [0, 1] where ``u . w < k |w|``: (..., 2, 2), NaN rows if fewer.

    The allowed lambda form an interval (the cone is convex); its ends are among the
    roots of ``(u.w)^2 - k^2 |w|^2`` and of ``u.w``. Each piece between consecutive
    candidates is tested at its midpoint.
    """
    a, b = dot(u, v0), dot(u, d)
    A = b * b - k * k * dot(d, d)
    B = a * b - k * k * dot(v0, d)
    C = a * a - k * k * dot(v0, v0)
    r1, r2 = quadratic_roots(A, B, C)
    # A <= 0 leaves quadratic_roots without roots: solve -A, -B, -C then.
    s1, s2 = quadratic_roots(-A, -B, -C)
    r1 = np.where(np.isnan(r1), s1, r1)
    r2 = np.where(np.isnan(r2), s2, r2)
    with np.errstate(divide="ignore", invalid="ignore"):
        lin_q = np.where((A == 0.0) & (B != 0.0), -C / (2.0 * np.where(B != 0.0, B, 1.0)), np.nan)
        lin = np.where(b != 0.0, -a / np.where(b != 0.0, b, 1.0), np.nan)
    cand = np.stack([r1, r2, lin_q, lin], axis=-1)
    cand = np.where((cand > 0.0) & (cand < 1.0), cand, np.nan)
    cand = np.sort(cand, axis=-1)  # NaN last
    cand = np.where(np.isnan(cand), 1.0, cand)
    edges = np.concatenate([np.zeros_like(cand[..., :1]), cand, np.ones_like(cand[..., :1])], -1)
    left, right = edges[..., :-1], edges[..., 1:]
    mid = 0.5 * (left + right)
    w = v0[..., None, :] + mid[..., None] * d[..., None, :]
    ok = dot(u[..., None, :], w) >= k[..., None] * np.sqrt(dot(w, w))
    ok &= right > left
    lo = np.where(ok, left, np.inf).min(axis=-1)
    hi = np.where(ok, right, -np.inf).max(axis=-1)
    allowed = lo <= hi
    first = np.where(
        (allowed & (lo > 0.0))[..., None],
        np.stack([np.zeros_like(lo), lo], -1),
        np.where(
            (~allowed)[..., None], np.stack([np.zeros_like(lo), np.ones_like(lo)], -1), np.nan
        ),
    )
    second = np.where(
        (allowed & (hi < 1.0))[..., None], np.stack([hi, np.ones_like(hi)], -1), np.nan
    )
    return np.stack([first, second], axis=-2)


@register("joints")
def _check_joints(context: Context) -> Batch:
    """Joint limits on every segment: pyramids' faces and cones, base and platform."""
    table = context.table
    n, n_seg = len(context.R1), table.n_segments
    items, rotations = _items(context)
    q = len(items)
    if q == 0 or n_seg == 0:
        empty = np.zeros((n, 0))
        return Batch(
            "joints", "angle", (), (), [], np.zeros(0, np.intp), np.zeros(0, np.intp),
            empty, np.zeros(0), empty, np.zeros((n, 0, 3)), np.zeros((n, 0, 2, 2)),
        )  # fmt: skip
    leg = np.array([it[0] for it in items], dtype=np.intp)
    platform: BoolArray = np.array([it[1] == "platform" for it in items])
    is_cone: BoolArray = np.array([it[2] < 0 for it in items])
    vec = np.stack([it[3] for it in items])
    vec = vec / np.linalg.norm(vec, axis=1, keepdims=True)
    half = np.array([it[4] for it in items], dtype=float)
    k = np.where(half >= 90.0, 0.0, np.cos(np.radians(half)))

    # The vector each item compares w with, per segment: (S, q, 3).
    rot = rotations[table.trajectory]
    turned = -np.einsum("sij,qj->sqi", rot, vec)
    u = np.where(platform[None, :, None], turned, vec[None])

    v0 = context.leg_vectors()[:, :, leg]  # (n, S, q, 3)
    d = np.broadcast_to(table.step[None, :, None, :], v0.shape)
    ub = np.broadcast_to(u[None], v0.shape)
    top, lam_top, bottom, lam_bottom = _extreme_cosines(v0, d, ub)

    # Faces: the largest angle outside the plane; cones: the largest angle to the axis.
    face_value = np.degrees(np.arcsin(np.clip(np.where(np.isfinite(top), top, 0.0), -1.0, 1.0)))
    cone_value = np.degrees(
        np.arccos(np.clip(np.where(np.isfinite(bottom), bottom, 1.0), -1.0, 1.0))
    )
    value = np.where(is_cone, cone_value, face_value)
    lam = np.where(is_cone, lam_bottom, lam_top)
    limit = np.where(is_cone, half, 0.0)

    kk = np.broadcast_to(k, v0.shape[:-1])
    a, b = dot(ub, v0), dot(ub, d)
    face_fail = np.concatenate([_face_failing(a, b), np.full((*a.shape, 1, 2), np.nan)], axis=-2)
    cone_fail = _cone_failing(v0, d, ub, kk)
    failing = np.where(is_cone[:, None, None], cone_fail, face_fail)  # (n, S, q, 2, 2)

    m = n_seg * q
    point = table.start[None, :, None, :] + lam[..., None] * table.step[None, :, None, :]
    names = [
        f"{joint} cone" if face < 0 else f"{joint} pyramid face {face + 1}"
        for _, joint, face, _, _ in items
    ]
    bounds: list[Literal["upper", "lower"]] = ["upper"] * m
    return Batch(
        kind="joints",
        quantity="angle",
        constraint=names * n_seg,
        bound=bounds,
        legs=[(int(i) + 1,) for _ in range(n_seg) for i in leg],
        trajectory=np.repeat(table.trajectory, q),
        segment=np.repeat(table.segment, q),
        value=value.reshape(n, m),
        limit=np.tile(limit, n_seg),
        lam=lam.reshape(n, m),
        point=point.reshape(n, m, 3),
        failing=failing.reshape(n, m, 2, 2),
    )
