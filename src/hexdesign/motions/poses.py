r"""Sample poses of the motions that turn, and the margins that make them certain.

A *turning motion* is a workspace (a box of translations times a box of rotation
angles) or one segment of a trajectory whose two ends have different
orientations (the orientation follows the slerp between them). Each is
parameterised by a box ``P`` of at most three parameters (the angles
``u, v, w`` in radians; ``lambda`` for a segment), cut into cells
(:class:`Cells`: a uniform grid, then a tree whose cells split in two along
every parameter of positive width). The cells' corners are the *sample poses*.

For a design ``x = (R1, r1)`` and a pose ``p`` the leg vector is
``v(p) = C(p) + t + R(p) b r1 - a R1`` (translation ``t`` in the workspace's box,
0 for a segment). On a cell of widths ``w_k`` with corners ``p_s``, and
``E = sum_k w_k^2 / 8 sup |d^2 v / dp_k^2|`` (on a workspace at most
``(w_u^2 + w_v^2) / 8 |z| + w_w^2 / 8 |z_xy|``, ``z = b r1 - q``: every factor of
``R`` turns about a unit axis, and the last, ``Rz(w)``, only turns ``z_xy``):

* ``v(p)`` is within ``E`` of the multilinear interpolant of the corner values, a
  convex combination of them: so a convex constraint (maximal length, pyramid
  faces, cones up to 90 degrees) holds on the cell when the corner values lie in
  the set *eroded* by ``E``: ``|v| <= rho_max - E``, ``n . v <= -E``, the cone
  with its apex moved ``E / sin h`` along its axis; the same for the
  platform-frame vector ``y = -R^T v``, whose second derivatives are at most
  ``Y``, the largest ``|c + t - a R1|`` (``c`` the pivot point, base frame), and in
  ``w`` at most ``Y_w``, the largest part of ``c + t - a R1`` across the platform's
  normal (:func:`_across_normal`); a cone about the platform's normal sees
  ``Rz(w) y`` instead, whose second derivative in ``w`` is at most ``|z_xy|``
  (:attr:`Grid.e_axial`);
* for every translation ``|v_0 + t|^2 = |c + t - a R1|^2 + |z|^2 + 2 (c + t - a R1) . R z``
  has second derivatives at most ``2 |(c + t - a R1) . d^2 (R z) / dp_k^2|``, so the
  minimal length's squared distance ``h(p) = min_t |v_0 + t|^2`` is at least
  ``min_s h(p_s) - E_min``, ``E_min = 2 ((w_u^2 + w_v^2) / 8 Y |z| + w_w^2 / 8 Y_w |z_xy|)``.
  On a segment ``h'' <= 2 |v'|^2 + 2 rho_max |v''|`` as the squared distance to a
  convex set.

The margins are bounded per leg over a box of designs (``design_max``); a cell
of level ``l`` has ``4^-l`` of a first cell's. :class:`Grid` holds the corners and
their margins (each that of the coarsest cell it is a corner of). See
``docs/method.md``, "Motions that turn".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions
from hexdesign.model.problem import Problem, Trajectory, Workspace

__all__ = [
    "DEPTH",
    "SPAN",
    "Cells",
    "Grid",
    "Motion",
    "cells_for",
    "constant_part",
    "grid",
    "refined_grid",
    "sample_problem",
    "turning_motions",
    "workspace_rotations",
]

FloatArray = NDArray[np.float64]

#: Deepest level of a cell (a level-0 cell split ``DEPTH`` times along each parameter).
DEPTH = 24

#: Lattice steps per level-0 cell.
SPAN = 1 << DEPTH


@dataclass(frozen=True)
class Motion:
    """One turning motion: a workspace, or a reorienting segment of a trajectory.

    ``workspace`` is set for a workspace; otherwise ``trajectory`` and ``segment``
    name the segment (0-based) and ``ends``/``rotations`` give its end points and
    end orientations (base_from_platform).
    """

    label: str
    workspace: Workspace | None = None
    index: int = 0
    segment: int = -1
    ends: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    rotations: tuple[FloatArray, FloatArray] | None = None

    @property
    def widths(self) -> FloatArray:
        """The parameter box's widths: radians for a workspace, 1 (lambda) for a segment."""
        if self.workspace is None:
            return np.array([1.0])
        return np.radians([hi - lo for lo, hi in self.workspace.rotation])


def _label(kind: str, index: int, name: str) -> str:
    return f"{kind}[{index}]" + (f" ({name!r})" if name else "")


def turning_motions(problem: Problem) -> list[Motion]:
    """Every workspace, then every reorienting segment, of ``problem``."""
    out = [
        Motion(_label("workspaces", k, w.name), workspace=w, index=k)
        for k, w in enumerate(problem.workspaces)
    ]
    for k, traj in enumerate(problem.trajectories):
        if not traj.reorients:
            continue
        orient = traj.orientations
        for s in range(len(traj.path) - 1):
            if orient[s] == orient[s + 1]:
                continue
            r0 = matrix_from_euler(problem.euler, orient[s])
            r1 = matrix_from_euler(problem.euler, orient[s + 1])
            label = f"{_label('trajectories', k, traj.name)} segment {s}"
            out.append(
                Motion(
                    label,
                    index=k,
                    segment=s,
                    ends=(traj.path[s], traj.path[s + 1]),
                    rotations=(r0, r1),
                )
            )
    return out


def constant_part(problem: Problem) -> Problem | None:
    """The problem's motions of constant orientation, as a problem of today's kind.

    Trajectories that keep their orientation stay as they are; a reorienting one
    is cut into its runs of equal orientation (a run may be a single point, which
    then counts as a pose). None when nothing is left (workspaces only, or paths
    that turn at every segment).
    """
    from dataclasses import replace

    kept: list[Trajectory] = []
    for traj in problem.trajectories:
        if not traj.reorients:
            kept.append(replace(traj, turns=()))
            continue
        orient = traj.orientations
        start = 0
        for s in range(1, len(traj.path) + 1):
            if s == len(traj.path) or orient[s] != orient[start]:
                if s - start > 1:
                    kept.append(Trajectory(traj.path[start:s], orient[start], traj.name, turns=()))
                start = s
    if not kept:
        return None
    return replace(problem, trajectories=tuple(kept), workspaces=())


def workspace_rotations(workspace: Workspace, euler: str, angles: FloatArray) -> FloatArray:
    """``R = R_n Rx(u) Ry(v) Rz(w)`` for rows of angles (radians), shape (n, 3, 3)."""
    from scipy.spatial.transform import Rotation

    nominal = matrix_from_euler(euler, workspace.orientation)
    turn = Rotation.from_euler("XYZ", np.asarray(angles, float).reshape(-1, 3)).as_matrix()
    return np.asarray(np.einsum("ij,njk->nik", nominal, turn))


@dataclass(frozen=True)
class Grid:
    """The sample poses of one motion (the corners of its cells), and their margins.

    Attributes
    ----------
    motion
        The motion sampled.
    rotations : (n, 3, 3)
        Orientation of each node, base_from_platform.
    centres : (n, 3)
        Platform centre of each node at zero translation, base frame.
    box : (2, 3)
        The translation box (lo, hi), base frame; zero for a segment.
    level : (n,) int
        The level of the coarsest cell each node is a corner of (its margins').
    unit_base, unit_platform, unit_min : (n_legs,)
        Per leg, the margins of a level-0 cell (see :attr:`e_base`); a cell of
        level ``l`` has ``4^-l`` of them.
    unit_axial : (n_legs,)
        The same for a platform limit that turns with the platform about its normal
        (a cone whose axis is the normal), see :attr:`e_axial`.
    leaves
        The cells.
    leaf_nodes : (m, 2^d) int
        The nodes at each leaf's corners (rows of ``rotations``).
    lattice : (n, d) int, optional
        Each node's point of the cells' lattice (None for poses not on it).
    """

    motion: Motion
    rotations: FloatArray
    centres: FloatArray
    box: FloatArray
    level: NDArray[np.int64]
    unit_base: FloatArray
    unit_platform: FloatArray
    unit_min: FloatArray
    unit_axial: FloatArray
    leaves: Cells
    leaf_nodes: NDArray[np.intp]
    lattice: NDArray[np.int64] | None = None

    @property
    def cells(self) -> tuple[int, ...]:
        """Level-0 cells per parameter."""
        return self.leaves.base

    @property
    def e_base(self) -> FloatArray:
        """Per node and leg, the margin of a 1-Lipschitz convex function of the leg
        vector (length), (n, n_legs)."""
        return self.unit_base[None, :] * 0.25 ** self.level[:, None]

    @property
    def e_platform(self) -> FloatArray:
        """Per node and leg, the same for the leg vector in the platform frame."""
        return self.unit_platform[None, :] * 0.25 ** self.level[:, None]

    @property
    def e_axial(self) -> FloatArray:
        """Per node and leg, the platform margin of a set that turns with the platform
        about its normal (a cone about the normal): the last angle ``w`` turns the
        platform about it, so the set sees ``Rz(w) y``, which ``w`` moves only through
        ``Rz(w) z``: ``|z_xy|`` in place of ``Y_w`` (see :func:`_unit_margins`)."""
        return self.unit_axial[None, :] * 0.25 ** self.level[:, None]

    @property
    def e_min(self) -> FloatArray:
        """Per node and leg, the margin on the minimal length's squared distance, (n, n_legs)."""
        return self.unit_min[None, :] * 0.25 ** self.level[:, None]

    def subset(self, rows: NDArray[np.intp]) -> Grid:
        """The nodes ``rows`` alone (as poses: without the leaves)."""
        return replace(
            self,
            rotations=self.rotations[rows],
            centres=self.centres[rows],
            level=self.level[rows],
            leaf_nodes=np.zeros((0, self.leaf_nodes.shape[1]), np.intp),
            lattice=None if self.lattice is None else self.lattice[rows],
        )

    @property
    def corners(self) -> FloatArray:
        """The distinct corners of the translation box, (k, 3), k in 1, 2, 4, 8."""
        lo, hi = self.box
        axes = [np.unique([lo[j], hi[j]]) for j in range(3)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.reshape(-1) for m in mesh], axis=-1)

    def edges(self) -> tuple[FloatArray, FloatArray]:
        """The box's edges of positive length as (starts, ends), each (e, 3); a point if none."""
        c = self.corners
        starts, ends = [], []
        for i in range(len(c)):
            for j in range(len(c)):
                diff = c[j] - c[i]
                if np.count_nonzero(diff) == 1 and diff[np.flatnonzero(diff)[0]] > 0:
                    starts.append(c[i])
                    ends.append(c[j])
        if not starts:
            return c[:1].copy(), c[:1].copy()
        return np.array(starts), np.array(ends)


def cells_for(motion: Motion, n: int) -> tuple[int, ...]:
    """Cells per parameter for a resolution ``n`` (the widest parameter gets ``n``)."""
    widths = motion.widths
    top = float(widths.max(initial=0.0))
    if top <= 0.0:
        return tuple(0 for _ in widths)
    return tuple(math.ceil(n * w / top) if w > 0 else 0 for w in widths)


@dataclass(frozen=True)
class Cells:
    """The leaves of a tree of cells over a motion's parameter box.

    Level 0 is a uniform grid of ``base[k]`` cells along parameter ``k`` (0 for a
    parameter of zero width); a cell of level ``l`` is ``2^-l`` of a level-0 cell
    along every parameter of positive width, and splits into ``2^d`` children
    (``d`` such parameters). Corners are integer points of the finest lattice,
    ``2^DEPTH`` steps per level-0 cell, so that cells share their corners exactly.

    Attributes
    ----------
    motion
        The motion.
    base
        Level-0 cells per parameter.
    lo : (m, n_params) int
        Each leaf's lower corner, lattice units.
    level : (m,) int
        Each leaf's level.
    """

    motion: Motion
    base: tuple[int, ...]
    lo: NDArray[np.int64]
    level: NDArray[np.int64]

    @classmethod
    def uniform(cls, motion: Motion, n: int) -> Cells:
        """The level-0 cells of a resolution ``n`` (:func:`cells_for`)."""
        if motion.workspace is None:
            base: tuple[int, ...] = (max(n, 1),)
        else:
            base = cells_for(motion, n)
        axes = [np.arange(max(c, 1), dtype=np.int64) * SPAN for c in base]
        mesh = np.meshgrid(*axes, indexing="ij")
        lo = np.stack([m.reshape(-1) for m in mesh], axis=-1)
        return cls(motion, base, lo, np.zeros(len(lo), np.int64))

    @property
    def active(self) -> NDArray[np.bool_]:
        """The parameters of positive width (the ones cells split along)."""
        return np.array([c > 0 for c in self.base])

    def offsets(self) -> NDArray[np.int64]:
        """The corners of a cell of size 1 along the active parameters, (2^d, n_params)."""
        act = self.active
        axes = [np.array([0, 1]) if a else np.array([0]) for a in act]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.reshape(-1) for m in mesh], axis=-1).astype(np.int64)

    def size(self) -> NDArray[np.int64]:
        """Each leaf's side, lattice units, (m,)."""
        return np.int64(SPAN) >> self.level

    def corners(self) -> NDArray[np.int64]:
        """Each leaf's corners, lattice units, (m, 2^d, n_params)."""
        return self.lo[:, None, :] + self.size()[:, None, None] * self.offsets()[None]

    def split(self, mask: NDArray[np.bool_]) -> Cells:
        """The leaves with those of ``mask`` split into their ``2^d`` children.

        Leaves at level :data:`DEPTH` stay whole.
        """
        mask = mask & (self.level < DEPTH)
        keep = ~mask
        half = self.size()[mask] // 2
        kids = self.lo[mask][:, None, :] + half[:, None, None] * self.offsets()[None]
        n_kids = kids.shape[1]
        lo = np.concatenate([self.lo[keep], kids.reshape(-1, self.lo.shape[1])])
        level = np.concatenate([self.level[keep], np.repeat(self.level[mask] + 1, n_kids)])
        return Cells(self.motion, self.base, lo, level)

    def parameters(self, points: NDArray[np.int64]) -> FloatArray:
        """Lattice points (n, n_params) as parameters: radians, or lambda in [0, 1]."""
        motion = self.motion
        frac = points / (np.maximum(np.array(self.base), 1) * float(SPAN))
        if motion.workspace is None:
            return np.asarray(frac, float)
        ws = motion.workspace
        lo = np.radians([r[0] for r in ws.rotation])
        hi = np.radians([r[1] for r in ws.rotation])
        # lo (1 - f) + hi f: the ends exactly, and 0 exactly at the middle of a
        # symmetric range (a pose of the nominal orientation, as a uniform grid has it:
        # a rotation off by rounding makes nearly degenerate conics).
        return np.asarray(lo * (1.0 - frac) + hi * frac, float)


def grid(
    problem: Problem,
    motion: Motion,
    n: int,
    design_max: tuple[float, float] | FloatArray,
) -> Grid:
    """Sample ``motion`` with ``n`` cells along its widest parameter (a uniform grid).

    ``design_max`` bounds ``|R1|`` and ``|r1|`` over the designs considered (the
    window), for all legs or per leg (n_legs, 2); the margins hold for every design
    within it.
    """
    return refined_grid(problem, Cells.uniform(motion, n), design_max)


def refined_grid(
    problem: Problem, cells: Cells, design_max: tuple[float, float] | FloatArray
) -> Grid:
    """The sample poses of the leaves ``cells`` (their corners), with their margins.

    ``design_max`` as for :func:`grid`.
    """
    motion = cells.motion
    corners = cells.corners()
    flat = corners.reshape(-1, corners.shape[-1])
    points, inverse = np.unique(flat, axis=0, return_inverse=True)
    leaf_nodes = inverse.reshape(corners.shape[0], corners.shape[1])
    # A node's margin is that of the coarsest leaf it is a corner of.
    level = np.full(len(points), DEPTH + 1, np.int64)
    np.minimum.at(level, leaf_nodes.reshape(-1), np.repeat(cells.level, leaf_nodes.shape[1]))
    params = cells.parameters(points)
    dmax = np.broadcast_to(np.asarray(design_max, float), (len(problem.legs), 2))
    units = _unit_margins(problem, motion, cells.base, dmax)
    if motion.workspace is not None:
        rot, centres, box = _workspace_poses(problem, motion.workspace, params)
    else:
        rot, centres = _segment_poses(motion, params[:, 0])
        box = np.zeros((2, 3))
    e_base, e_platform, e_min, e_axial = units
    return Grid(
        motion,
        rot,
        centres,
        box,
        level,
        e_base,
        e_platform,
        e_min,
        e_axial,
        cells,
        leaf_nodes,
        points,
    )


def pose_at(problem: Problem, motion: Motion, params: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rotations (n, 3, 3) and platform centres at zero translation (n, 3) at parameters
    (n, n_params): radians of a workspace, or lambda of a segment."""
    if motion.workspace is not None:
        rot, centres, _ = _workspace_poses(problem, motion.workspace, params)
        return rot, centres
    return _segment_poses(motion, np.asarray(params, float)[:, 0])


def _workspace_poses(
    problem: Problem, ws: Workspace, angles: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    rot = workspace_rotations(ws, problem.euler, angles)
    nominal = matrix_from_euler(problem.euler, ws.orientation)
    q = np.asarray(ws.pivot, float)
    pivot = np.asarray(ws.centre, float) + nominal @ q
    centres = pivot[None, :] - rot @ q
    box = np.array([[t[0] for t in ws.translation], [t[1] for t in ws.translation]])
    return rot, centres, box


def _segment_poses(motion: Motion, lam: FloatArray) -> tuple[FloatArray, FloatArray]:
    from scipy.spatial.transform import Rotation, Slerp

    assert motion.ends is not None and motion.rotations is not None
    p0, p1 = (np.asarray(e, float) for e in motion.ends)
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack(motion.rotations)))
    rot = np.asarray(slerp(np.clip(lam, 0.0, 1.0)).as_matrix()).reshape(-1, 3, 3)
    return rot, p0[None, :] + lam[:, None] * (p1 - p0)[None, :]


def _unit_margins(
    problem: Problem, motion: Motion, base: tuple[int, ...], design_max: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per leg, the margins (base, platform, minimal length, platform about the
    normal) of a level-0 cell.

    ``design_max`` (n_legs, 2) bounds each leg's ``|R1|`` and ``|r1|``; see the module doc.
    """
    R1max, r1max = design_max[:, 0], design_max[:, 1]
    b = platform_directions(problem)
    if motion.workspace is None:
        rho_max = np.array([leg.rho_max for leg in problem.legs], float)
        from scipy.spatial.transform import Rotation

        assert motion.ends is not None and motion.rotations is not None
        p0, p1 = (np.asarray(e, float) for e in motion.ends)
        r0, r1 = motion.rotations
        n = base[0]
        phi = float(Rotation.from_matrix(r0.T @ r1).magnitude()) / n  # turn per cell
        step = float(np.linalg.norm(p1 - p0)) / n  # displacement per cell
        # v = C(s) + R(s) b r1 - a R1 on a cell, s in [0, 1]: |v'| <= step + phi r1,
        # |v''| <= phi^2 r1.
        v1 = step + phi * r1max
        v2 = phi * phi * r1max
        # y = -R^T (C - a R1) - b r1: |y''| <= phi^2 |C - a R1| + 2 phi step (C on the
        # segment, a horizontal: largest at an end).
        cmax = np.maximum(_reach(p0, R1max), _reach(p1, R1max))
        y2 = phi * phi * cmax + 2.0 * phi * step
        return v2 / 8.0, y2 / 8.0, (2.0 * v1 * v1 + 2.0 * rho_max * v2) / 8.0, y2 / 8.0
    ws = motion.workspace
    width = motion.widths
    w = np.array([width[k] / base[k] if base[k] else 0.0 for k in range(3)])
    nominal = matrix_from_euler(problem.euler, ws.orientation)
    q = np.asarray(ws.pivot, float)
    pivot = np.asarray(ws.centre, float) + nominal @ q
    # z = b r1 - q: the platform-frame vector the rotation turns; its second derivative
    # in each angle is at most |z| long (each factor of R turns about a unit axis), and
    # in w, the last factor, it is R K_z^2 z: |z_xy| long (z's part across the axis).
    ends = b[:, None, :] * (np.array([-1.0, 1.0])[None, :, None] * r1max[:, None, None]) - q
    z = np.linalg.norm(ends, axis=2).max(axis=1)
    z_w = np.linalg.norm(ends[..., :2], axis=2).max(axis=1)
    box = np.array([[t[0] for t in ws.translation], [t[1] for t in ws.translation]])
    corners = np.stack(np.meshgrid(*box.T, indexing="ij"), axis=-1).reshape(-1, 3)
    # y = -R^T (pivot + t - a R1) - z: second derivatives at most |pivot + t - a R1|.
    y = np.max([_reach(pivot + t, R1max) for t in corners], axis=0)
    # In w (about the platform's normal n = R_n Rx(u) Ry(v) e_z) only the part of
    # pivot + t - a R1 across n turns: at most y_w (see _across_normal).
    y_w = np.minimum(y, _across_normal(ws, nominal, pivot, corners, problem, R1max, y))
    uv, ww = float(w[0] ** 2 + w[1] ** 2) / 8.0, float(w[2] ** 2) / 8.0
    e_v = uv * z + ww * z_w  # sum_k w_k^2 / 8 sup |d^2 v / dp_k^2|
    # |v_0 + t|^2 = |pivot + t - a R1|^2 + |z|^2 + 2 (pivot + t - a R1) . R z for every
    # translation t: second derivatives at most 2 |(pivot + t - a R1) . d^2 (R z) / dp_k^2|,
    # and d^2 (R z) / dw^2 lies across n, |z_xy| long.
    # A set that turns with the platform about its normal sees Rz(w) y = -U(u, v) - Rz(w) z
    # (U = Ry^T Rx^T R_n^T (pivot + t - a R1)): in w only Rz(w) z moves, |z_xy| long.
    axial = uv * y + ww * np.minimum(y_w, z_w)
    return e_v, uv * y + ww * y_w, 2.0 * (uv * y * z + ww * y_w * z_w), axial


def _across_normal(
    ws: Workspace,
    nominal: FloatArray,
    pivot: FloatArray,
    corners: FloatArray,
    problem: Problem,
    R1max: FloatArray,
    y: FloatArray,
) -> FloatArray:
    """Per leg, a bound on ``|W x n|`` over the box: ``W = pivot + t - a R1`` (``t`` a
    translation, ``|R1| <= R1max``, ``|W| <= y``) and ``n = R_n Rx(u) Ry(v) e_z``.

    ``|W x n| <= |W x n0| + |W| |n - n0|`` with ``n0`` the normal at the middle of the
    ``u`` and ``v`` ranges. ``|W x n0|`` is convex in ``(t, R1)``, so its largest value
    is at a corner of the translation box with ``R1 = +-R1max``. With ``v`` within
    +-90 degrees and ``u`` over at most 180, ``n . n0 = sin v sin v0 + cos v cos v0
    cos(u - u0)`` is least at ``|u - u0|`` the half range and, as ``K cos(v - phi)``
    with ``|phi| <= 90`` degrees, at an end of the ``v`` range; otherwise
    ``|n - n0| <= 2``.
    """
    lo = np.radians([r[0] for r in ws.rotation])
    hi = np.radians([r[1] for r in ws.rotation])
    mid = 0.5 * (lo + hi)
    n0 = nominal @ np.array(
        [np.sin(mid[1]), -np.sin(mid[0]) * np.cos(mid[1]), np.cos(mid[0]) * np.cos(mid[1])]
    )
    if max(abs(lo[1]), abs(hi[1])) <= 0.5 * np.pi and hi[0] - lo[0] <= np.pi:
        cos_u = np.cos(0.5 * (hi[0] - lo[0]))
        least = min(
            np.sin(v) * np.sin(mid[1]) + np.cos(v) * np.cos(mid[1]) * cos_u for v in (lo[1], hi[1])
        )
        apart = float(np.sqrt(max(2.0 - 2.0 * least, 0.0)))
    else:
        apart = 2.0
    a = base_directions(problem)  # (n_legs, 3)
    ends = np.array([-1.0, 1.0])
    W = (
        pivot[None, None, None, :]
        + corners[None, :, None, :]
        - a[:, None, None, :] * (ends[None, None, :, None] * R1max[:, None, None, None])
    )  # (n_legs, corners, 2, 3)
    across = np.linalg.norm(np.cross(W, n0), axis=-1).reshape(len(a), -1).max(axis=1)
    return np.asarray(across + y * apart, float)


def _reach(point: FloatArray, R1max: FloatArray) -> FloatArray:
    """The largest ``|point - a R1|`` over horizontal unit ``a`` and ``|R1| <= R1max``."""
    return np.asarray(np.hypot(np.hypot(point[0], point[1]) + R1max, point[2]), float)


def sample_problem(problem: Problem, *, resolution: int = 4) -> Problem:
    """``problem`` with each turning motion replaced by sample poses, at constant orientations.

    Every node of a grid of ``resolution`` cells along each motion's widest
    parameter, with every corner of a workspace's translation box, becomes a
    one-point trajectory (its orientation written back in the problem's Euler
    convention, to rounding). For what may be *sampled* (the performance indices,
    drawings): it is no guarantee between the samples.
    """
    import warnings
    from dataclasses import replace

    from scipy.spatial.transform import Rotation

    constant = constant_part(problem)
    kept = list(constant.trajectories) if constant is not None else []
    for motion in turning_motions(problem):
        g = grid(problem, motion, resolution, (0.0, 0.0))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # gimbal lock: the angles still give the matrix
            angles = Rotation.from_matrix(g.rotations).as_euler(problem.euler, degrees=True)
        for k, (centre, angle) in enumerate(zip(g.centres, angles, strict=True)):
            for t in g.corners:
                point = tuple(float(c) for c in centre + t)
                kept.append(
                    Trajectory(
                        (point,),  # type: ignore[arg-type]
                        tuple(float(a) for a in angle),  # type: ignore[arg-type]
                        f"{motion.label} pose {k}",
                    )
                )
    return replace(problem, trajectories=tuple(kept), workspaces=())
