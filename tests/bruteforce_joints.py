"""An independent brute-force reference for the passive-joint limits.

Nothing here imports hexdesign beyond the problem dataclasses: for each design the
3-D attachment points are built directly,

.. math:: A_i = R_1 a_i, \\qquad B_i = C + r_1 R b_i,

with ``a_i = (cos alpha_i, sin alpha_i, 0)``, ``b_i = (cos beta_i, sin beta_i, 0)`` and
``R = Rotation.from_euler(problem.euler, orientation, degrees=True)``
(``base_from_platform``). Then, for every joint limit of every leg:

* base joint: the direction ``A_i -> B_i`` in the base frame, against vectors given
  in the base frame, or in the radial frame turned by ``alpha_i`` about z;
* platform joint: the direction ``B_i -> A_i`` *in the platform frame*,
  ``R^T (A_i - B_i)``, against vectors given in the platform frame or turned by
  ``beta_i`` about the platform's z.

A face with outward normal ``n`` holds iff ``direction . n <= 0``; a cone iff the
angle between the direction and its axis is at most the half-angle, computed as
an angle (``arccos``) in degrees.

The end-point argument
----------------------
Along a segment the leg vector is affine in lambda. A face's test is affine in
the leg vector, and the cone is convex, so the set of lambda where a limit holds
is an interval: it holds on the whole segment iff it holds at both ends. The
validity of a design is therefore computed at the path points only
(:func:`joint_valid`); :func:`joint_valid_dense` samples lambda densely instead, for
the tests to confirm the argument.

Why a margin bounds the engine's errors
---------------------------------------
At one pose the constraint values, in length units, are

* face: ``g = -direction . n / |n|``;
* cone: ``g = direction . c - cos(h) |direction|`` (``c`` unit),

each ``>= 0`` exactly where the limit holds. As functions of the design they are
Lipschitz: ``direction = +-(C + M x)`` up to a rotation, with ``M = [-a_i, R b_i]``
whose columns are unit vectors, so ``|M| <= sqrt(2)``; the gradient of ``g`` in the
direction is ``n / |n|`` (norm 1) for a face and ``c - cos(h) d / |d|`` (norm at most
``1 + cos h``) for a cone. Hence ``g`` is ``L``-Lipschitz in (R1, r1) with
``L = sqrt(2)`` for a face and ``L = sqrt(2) (1 + cos h)`` for a cone.

The engine misclassifies a design only within ``eps = regions.error_bound`` of the
boundary of one face's or cone's set at one path point, where that ``g`` vanishes;
so such a design has ``|g| / L <= eps`` for that limit. :func:`joint_margin` returns
``min |g| / L`` over a leg's limits and path points: a lower bound of the design's
distance, in (R1, r1) units, to every boundary. A disagreement at a design whose
margin exceeds ``eps`` is a bug.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from hexdesign.model.problem import JointLimit, Problem

__all__ = [
    "Item",
    "joint_angles_dense",
    "joint_items",
    "joint_margin",
    "joint_valid",
    "joint_valid_dense",
    "joint_values",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_ELEMENTS_PER_CHUNK = 300_000


class Item(NamedTuple):
    """One face or cone of one leg's joint; ``vector`` in the joint's frame, after any radial turn."""

    leg: int
    joint: str  # "base" or "platform"
    face: int  # 0-based face, -1 for the cone
    vector: FloatArray
    half_angle: float  # degrees; 90 for faces (unused)

    @property
    def lipschitz(self) -> float:
        """The Lipschitz constant of this item's ``g`` in (R1, r1) (module docstring)."""
        k = (
            0.0
            if self.face >= 0 or self.half_angle >= 90.0
            else math.cos(math.radians(self.half_angle))
        )
        return math.sqrt(2.0) * (1.0 + k)


def _turned(limit: JointLimit, angle: float, vector: tuple[float, float, float]) -> FloatArray:
    v = np.asarray(vector, dtype=float)
    if limit.frame == "radial":
        return np.asarray(Rotation.from_euler("z", angle, degrees=True).apply(v), dtype=float)
    return v


def joint_items(problem: Problem) -> list[Item]:
    """Every face and cone of every leg, legs in order, base joint first."""
    items = []
    for i, leg in enumerate(problem.legs):
        for joint, limit, angle in (
            ("base", leg.base_joint, leg.alpha),
            ("platform", leg.platform_joint, leg.beta),
        ):
            if limit is None:
                continue
            for j, normal in enumerate(limit.pyramid or ()):
                items.append(Item(i, joint, j, _turned(limit, angle, normal), 90.0))
            if limit.cone is not None:
                axis = _turned(limit, angle, limit.cone.axis)
                items.append(Item(i, joint, -1, axis, float(limit.cone.half_angle)))
    return items


def _unit(angles_deg: list[float]) -> FloatArray:
    rad = np.radians(np.asarray(angles_deg, dtype=float))
    return np.stack([np.cos(rad), np.sin(rad), np.zeros_like(rad)], axis=-1)


def _poses(problem: Problem, dense: int = 0) -> tuple[FloatArray, FloatArray]:
    """Platform centres (P, 3) and rotations (P, 3, 3): the path points, or ``dense`` per segment."""
    centres, rotations = [], []
    for traj in problem.trajectories:
        path = np.asarray(traj.path, dtype=float).reshape(-1, 3)
        rot = Rotation.from_euler(problem.euler, traj.orientation, degrees=True).as_matrix()
        if dense and len(path) > 1:
            lam = np.linspace(0.0, 1.0, dense)
            pts = (
                path[:-1, None, :] + lam[None, :, None] * (path[1:] - path[:-1])[:, None, :]
            ).reshape(-1, 3)
        else:
            pts = path
        centres.append(pts)
        rotations.append(np.broadcast_to(rot, (len(pts), 3, 3)))
    return np.concatenate(centres), np.concatenate(rotations)


def joint_values(
    problem: Problem, R1: ArrayLike, r1: ArrayLike, *, dense: int = 0
) -> tuple[FloatArray, BoolArray, list[Item]]:
    """Constraint values ``g`` and validity of every item at every pose.

    Parameters
    ----------
    problem
        The robot, its joint limits and trajectories.
    R1, r1
        Designs (broadcast together and raveled), shape (n,).
    dense
        0: the path points (the end-point argument); otherwise ``dense`` equally
        spaced lambdas on every segment.

    Returns
    -------
    g : (n, n_items, n_poses)
        Length units, ``>= 0`` inside (module docstring).
    valid : (n, n_items, n_poses)
        The limit holds at that pose: ``direction . n <= 0`` for a face, the angle
        to the axis at most the half-angle for a cone (an angle comparison).
    items
        The items, as :func:`joint_items`.
    """
    big, small = np.broadcast_arrays(np.asarray(R1, dtype=float), np.asarray(r1, dtype=float))
    big, small = big.ravel(), small.ravel()
    items = joint_items(problem)
    centres, rotations = _poses(problem, dense)
    n, q, P = len(big), len(items), len(centres)
    g = np.zeros((n, q, P))
    valid = np.ones((n, q, P), dtype=bool)
    if not q:
        return g, valid, items
    a = _unit([leg.alpha for leg in problem.legs])
    b = _unit([leg.beta for leg in problem.legs])
    legs = np.array([it.leg for it in items])
    platform = np.array([it.joint == "platform" for it in items])
    cone = np.array([it.face < 0 for it in items])
    vec = np.stack([it.vector for it in items])
    unit = vec / np.linalg.norm(vec, axis=1, keepdims=True)
    half = np.array([it.half_angle for it in items])
    k = np.where(half >= 90.0, 0.0, np.cos(np.radians(half)))
    Rb = np.einsum("pij,lj->pli", rotations, b)  # (P, L, 3) R b_i, base frame
    n_legs = len(a)
    chunk = max(1, _ELEMENTS_PER_CHUNK // (max(q, n_legs) * P))
    for lo in range(0, n, chunk):
        hi = min(n, lo + chunk)
        A = big[lo:hi, None, None, None] * a[None, None]  # (m, 1, L, 3)
        B = centres[None, :, None, :] + small[lo:hi, None, None, None] * Rb[None]  # (m, P, L, 3)
        up = B - A  # A -> B, base frame
        down = np.matmul(-up, rotations[None])  # rows times R: R^T (A - B), platform frame
        d = np.where(
            platform[None, None, :, None], down[:, :, legs], up[:, :, legs]
        )  # (m, P, q, 3)
        along = d[..., 0] * unit[:, 0] + d[..., 1] * unit[:, 1] + d[..., 2] * unit[:, 2]
        norm = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + d[..., 2] ** 2)
        with np.errstate(invalid="ignore", divide="ignore"):
            angle = np.degrees(np.arccos(np.clip(along / norm, -1.0, 1.0)))
        face_ok = along <= 0.0
        cone_ok = np.where(norm > 0.0, angle <= half, True)
        ok = np.where(cone, cone_ok, face_ok)
        value = np.where(cone, along - k * norm, -along)
        g[lo:hi] = np.swapaxes(value, 1, 2)
        valid[lo:hi] = np.swapaxes(ok, 1, 2)
    return g, valid, items


def _per_leg(problem: Problem, items: list[Item], per_item: BoolArray) -> BoolArray:
    legs = np.array([it.leg for it in items], dtype=int)
    out = np.ones((per_item.shape[0], len(problem.legs)), dtype=bool)
    for k in range(len(problem.legs)):
        mine = legs == k
        if mine.any():
            out[:, k] = per_item[:, mine].all(axis=1)
    return out


def joint_valid(problem: Problem, R1: ArrayLike, r1: ArrayLike) -> tuple[BoolArray, BoolArray]:
    """Per leg (n, n_legs) and whole robot (n,): every joint limit holds along every trajectory.

    Exact by the end-point argument: the path points are checked.
    """
    _, valid, items = joint_values(problem, R1, r1)
    per_leg = _per_leg(problem, items, valid.all(axis=2))
    return per_leg, per_leg.all(axis=1)


def joint_valid_dense(
    problem: Problem, R1: ArrayLike, r1: ArrayLike, n_lambda: int = 101
) -> tuple[BoolArray, BoolArray]:
    """As :func:`joint_valid`, sampling ``n_lambda`` poses on every segment instead."""
    _, valid, items = joint_values(problem, R1, r1, dense=n_lambda)
    per_leg = _per_leg(problem, items, valid.all(axis=2))
    return per_leg, per_leg.all(axis=1)


def joint_margin(problem: Problem, R1: ArrayLike, r1: ArrayLike) -> FloatArray:
    """``min |g| / L`` over each leg's limits and path points, (n, n_legs); ``inf`` for no limits.

    A lower bound, in (R1, r1) units, of the distance from the design to the
    boundary of every face's and cone's set (module docstring).
    """
    g, _, items = joint_values(problem, R1, r1)
    lip = np.array([it.lipschitz for it in items])
    dist = np.abs(g) / lip[None, :, None] if items else g
    legs = np.array([it.leg for it in items], dtype=int)
    out = np.full((g.shape[0], len(problem.legs)), np.inf)
    for k in range(len(problem.legs)):
        mine = legs == k
        if mine.any() and g.shape[2]:
            out[:, k] = dist[:, mine].min(axis=(1, 2))
    return out


def joint_angles_dense(
    problem: Problem, R1: float, r1: float, trajectory: int, segment: int, n_lambda: int = 2001
) -> tuple[FloatArray, list[Item]]:
    """The check's angles of every item along one segment, sampled: (n_lambda, n_items), degrees.

    Faces: the angle of the direction outside the face plane, ``asin(d . n / |d||n|)``;
    cones: the angle between the direction and the axis.
    """
    traj = problem.trajectories[trajectory]
    path = np.asarray(traj.path, dtype=float).reshape(-1, 3)
    m1, m2 = (path[0], path[0]) if len(path) == 1 else (path[segment], path[segment + 1])
    lam = np.linspace(0.0, 1.0, n_lambda)
    centres = m1[None] + lam[:, None] * (m2 - m1)[None]
    rot = Rotation.from_euler(problem.euler, traj.orientation, degrees=True).as_matrix()
    items = joint_items(problem)
    a = _unit([leg.alpha for leg in problem.legs])
    b = _unit([leg.beta for leg in problem.legs])
    out = np.zeros((n_lambda, len(items)))
    for j, it in enumerate(items):
        A = R1 * a[it.leg]
        B = centres + r1 * (rot @ b[it.leg])
        d = B - A if it.joint == "base" else (A - B) @ rot  # rows: R^T (A - B)
        unit = it.vector / np.linalg.norm(it.vector)
        cos = d @ unit / np.linalg.norm(d, axis=1)
        if it.face >= 0:
            out[:, j] = np.degrees(np.arcsin(np.clip(cos, -1.0, 1.0)))
        else:
            out[:, j] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return out, items
