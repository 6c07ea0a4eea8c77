"""Attachment points, rotations and leg vectors, as numpy arrays.

The leg vector of leg ``i`` at platform position ``C`` and orientation ``R`` is

.. math:: \\mathbf{A_iB_i} = C + r_1 R b_i - R_1 a_i = C + M_i (R_1, r_1)^T,
          \\qquad M_i = [-a_i,\\; R b_i] \\in \\mathbb{R}^{3\\times 2},

with ``a_i = (cos alpha_i, sin alpha_i, 0)`` and ``b_i = (cos beta_i, sin beta_i, 0)``:
an affine map of the design ``(R1, r1)``. Everything else is built on it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexdesign.model.problem import JointLimit, Problem, Trajectory

__all__ = [
    "StackedGeometry",
    "base_directions",
    "joint_frame",
    "leg_matrices",
    "matrix_from_euler",
    "platform_directions",
    "row_labels",
    "segments",
    "stacked_geometry",
]

FloatArray = NDArray[np.float64]


def matrix_from_euler(seq: str, angles_deg: tuple[float, float, float] | FloatArray) -> FloatArray:
    """Rotation matrix ``base_from_platform`` for Euler angles in degrees.

    ``seq`` is scipy's: upper case intrinsic, lower case extrinsic.
    Returns a (3, 3) array (a new one at each call). One set of three angles is
    remembered (the last 256 asked for): a study asks for the same few
    orientations thousands of times, and scipy's conversion costs about 50
    microseconds.
    """
    angles = np.asarray(angles_deg, float)
    if angles.shape != (3,):
        return _rotation(seq, angles)
    # keyed by the bytes: -0.0 and 0.0 stay apart, as scipy's results for them may
    return _cached_rotation(seq, angles.tobytes()).copy()


def _rotation(seq: str, angles: FloatArray) -> FloatArray:
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_euler(seq, angles, degrees=True).as_matrix())


@functools.lru_cache(maxsize=256)
def _cached_rotation(seq: str, angles: bytes) -> FloatArray:
    matrix = _rotation(seq, np.frombuffer(angles, float))
    matrix.flags.writeable = False
    return matrix


def joint_frame(limit: JointLimit, turn: float) -> FloatArray:
    """The joint limit's frame in its body's frame, (3, 3): the turn by the attachment
    angle ``turn`` (degrees: alpha at the base, beta at the platform) about z in the
    ``radial`` frame, the identity in the ``body`` frame."""
    angle = np.radians(turn) if limit.frame == "radial" else 0.0
    cz, sz = np.cos(angle), np.sin(angle)
    return np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])


def base_directions(problem: Problem) -> FloatArray:
    """Unit vectors ``a_i`` of the base attachments, shape (n_legs, 3), base frame."""
    alpha = np.radians([leg.alpha for leg in problem.legs])
    return np.stack([np.cos(alpha), np.sin(alpha), np.zeros_like(alpha)], axis=-1)


def platform_directions(problem: Problem) -> FloatArray:
    """Unit vectors ``b_i`` of the platform attachments, shape (n_legs, 3), platform frame."""
    beta = np.radians([leg.beta for leg in problem.legs])
    return np.stack([np.cos(beta), np.sin(beta), np.zeros_like(beta)], axis=-1)


def leg_matrices(problem: Problem, trajectory: Trajectory) -> FloatArray:
    """The matrices ``M_i = [-a_i, R b_i]`` of every leg, shape (n_legs, 3, 2), base frame."""
    rot = matrix_from_euler(problem.euler, trajectory.orientation)
    a = base_directions(problem)
    p = platform_directions(problem) @ rot.T
    return np.stack([-a, p], axis=-1)


def segments(trajectory: Trajectory) -> tuple[FloatArray, FloatArray]:
    """Start points and end points of the trajectory's segments, each (n_segments, 3).

    A single pose is one segment of zero length.
    """
    path = np.asarray(trajectory.path, dtype=float).reshape(-1, 3)
    if len(path) == 1:
        return path.copy(), path.copy()
    return path[:-1].copy(), path[1:].copy()


@dataclass(frozen=True)
class StackedGeometry:
    """Every trajectory of a problem, stacked for vectorised constraint building.

    Attributes
    ----------
    M : (n_trajectories, n_legs, 3, 2)
        ``M[t, i]`` maps the design (R1, r1) to leg ``i``'s vector, minus ``C``, at
        trajectory ``t``'s orientation (base frame).
    rotations : (n_trajectories, 3, 3)
        ``base_from_platform`` of each trajectory.
    points, point_traj : (n_points, 3), (n_points,)
        Every path point (the ends of every segment, each once) and its trajectory.
    starts, ends, segment_traj : (n_segments, 3), (n_segments, 3), (n_segments,)
        Every segment of positive length (above rounding) and its trajectory.
    convex_groups : (n_trajectories,) or None
        Optional group labels: the trajectories of one group share a rotation and
        their paths are the edges (or the one point) of one convex set of centres
        (a translation box at one rotation, for motions that turn). Every leg's
        minimal-length forbidden set over a group is then convex (the designs whose
        leg vector comes within ``rho_min`` of a convex set of centres: an affine
        preimage of a convex set), which the leg-length kind uses to replace the
        union of the group's pieces by their convex hull. None: no such grouping.
    cache
        Arrays derived from the others that several steps need (the default window
        and the leg-length kind both use the maximal ellipses): computed once, by
        the first that asks. Not part of equality.
    """

    M: FloatArray
    rotations: FloatArray
    points: FloatArray
    point_traj: NDArray[np.intp]
    starts: FloatArray
    ends: FloatArray
    segment_traj: NDArray[np.intp]
    convex_groups: NDArray[np.intp] | None = None
    cache: dict[Any, Any] = field(default_factory=dict, compare=False, repr=False)


def row_labels(rows: FloatArray) -> NDArray[np.intp]:
    """Equal rows get equal labels 0, 1, ...: ``np.unique(rows, axis=0, return_inverse=True)``, faster.

    >>> row_labels(np.array([[1.0, 2.0], [0.0, 5.0], [1.0, 2.0]])).tolist()
    [1, 0, 1]
    """
    if not len(rows):
        return np.zeros(0, dtype=np.intp)
    order = np.lexsort(rows.T[::-1])
    srt = rows[order]
    new = np.concatenate([[False], np.any(srt[1:] != srt[:-1], axis=1)])
    labels = np.empty(len(rows), dtype=np.intp)
    labels[order] = np.cumsum(new)
    return labels


def stacked_geometry(problem: Problem) -> StackedGeometry:
    """Build the :class:`StackedGeometry` of ``problem`` (one call per region computation)."""
    a = base_directions(problem)
    b = platform_directions(problem)
    from scipy.spatial.transform import Rotation

    angles = np.array([t.orientation for t in problem.trajectories], float).reshape(-1, 3)
    # One rotation per distinct orientation (thousands of trajectories often share one).
    labels = row_labels(angles)
    first = np.zeros(int(labels.max(initial=-1)) + 1, dtype=np.intp)
    first[labels] = np.arange(len(labels))  # any row of a label: they are equal
    distinct = np.asarray(
        Rotation.from_euler(problem.euler, angles[first], degrees=True).as_matrix()
    ).reshape(-1, 3, 3)
    rotations = distinct[labels]
    p = np.einsum("tij,lj->tli", rotations, b)
    M = np.stack([np.broadcast_to(-a, p.shape), p], axis=-1)
    # Every path point in one conversion; a point starts a segment unless it ends its path.
    counts = np.array([len(t.path) for t in problem.trajectories], dtype=np.intp)
    points = np.array([q for t in problem.trajectories for q in t.path], float).reshape(-1, 3)
    point_traj = np.repeat(np.arange(len(counts)), counts)
    last = np.cumsum(counts) - 1
    opens = np.ones(len(points), dtype=bool)
    opens[last] = False
    starts, ends = points[opens], points[np.flatnonzero(opens) + 1]
    segment_traj = point_traj[opens]
    # Segments shorter than rounding (relative to their distance from the origin) are
    # poses: their two ends are points of the path already. So are those below 1e-150
    # (in any unit): the square of their length would underflow to zero.
    scale = np.maximum(
        np.abs(starts).max(axis=1, initial=0.0), np.abs(ends).max(axis=1, initial=0.0)
    )
    keep = np.abs(ends - starts).max(axis=1, initial=0.0) > np.maximum(1e-12 * scale, 1e-150)
    return StackedGeometry(
        M, rotations, points, point_traj, starts[keep], ends[keep], segment_traj[keep]
    )
