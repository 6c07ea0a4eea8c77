r"""Sample poses of the motions that turn, and the margins that make them certain.

A *turning motion* is a workspace (a box of translations times a box of rotation
angles) or one segment of a trajectory whose two ends have different
orientations (the orientation follows the slerp between them). Each is
parameterised by a box ``P`` of at most three parameters (the angles
``u, v, w`` in radians; ``lambda`` for a segment), split into a uniform grid of
cells. The grid's nodes are the *sample poses*.

For a design ``x = (R1, r1)`` and a pose ``p`` the leg vector is
``v(p) = C(p) + t + R(p) b r1 - a R1`` (translation ``t`` in the workspace's box,
0 for a segment). On a cell of widths ``w_k`` with nodes ``p_s``:

* every constraint ``G(v) <= 0`` with ``G`` convex and ``L``-Lipschitz in the leg
  vector (maximal length, pyramid faces, cones up to 90 degrees) satisfies
  ``G(v(p)) <= max_s G(v(p_s)) + L sum_k w_k^2 / 8 sup |d^2 v / dp_k^2|`` (the
  multilinear interpolant of ``v`` is a convex combination of the node values,
  and it is within ``sum_k w_k^2 / 8 sup |d_kk v|`` of ``v``); the same for the
  platform-frame vector ``y = -R^T v`` of the platform joints;
* the squared distance ``h`` from ``-v`` at ``t = 0`` to the translation box
  (the minimal length's worst translation) has ``h'' <= 2 |v'|^2 + 2 d |v''|``
  (``d <= rho_max`` for a design that keeps its maximal length) and so
  ``h(p) >= min_s h(p_s) - sum_k w_k^2 / 8 (2 V1_k^2 + 2 rho_max V2_k)``.

:class:`Grid` holds the nodes and these margins, bounded over the design window.
See ``docs/method.md``, "Motions that turn".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hexdesign.geometry import matrix_from_euler, platform_directions
from hexdesign.model.problem import Problem, Trajectory, Workspace

__all__ = [
    "Grid",
    "Motion",
    "cells_for",
    "constant_part",
    "grid",
    "sample_problem",
    "turning_motions",
    "workspace_rotations",
]

FloatArray = NDArray[np.float64]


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
    """The sample poses of one motion at one resolution, and their margins.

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
    cells
        Cells per parameter.
    e_base
        Margin for a 1-Lipschitz convex function of the leg vector (length unit).
    e_platform
        The same for the leg vector in the platform frame.
    e_min : (n_legs,)
        Margin on the squared distance of the minimal length (squared length unit).
    """

    motion: Motion
    rotations: FloatArray
    centres: FloatArray
    box: FloatArray
    cells: tuple[int, ...]
    e_base: float
    e_platform: float
    e_min: FloatArray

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


def grid(
    problem: Problem,
    motion: Motion,
    n: int,
    design_max: tuple[float, float],
) -> Grid:
    """Sample ``motion`` with ``n`` cells along its widest parameter.

    ``design_max`` bounds ``|R1|`` and ``|r1|`` over the designs considered (the
    window); the margins hold for every design within it.
    """
    R1max, r1max = design_max
    cells = cells_for(motion, n)
    rho_max = np.array([leg.rho_max for leg in problem.legs], float)
    if motion.workspace is not None:
        return _workspace_grid(problem, motion, cells, R1max, r1max, rho_max)
    return _segment_grid(problem, motion, cells[0], R1max, r1max, rho_max)


def _workspace_grid(
    problem: Problem,
    motion: Motion,
    cells: tuple[int, ...],
    R1max: float,
    r1max: float,
    rho_max: FloatArray,
) -> Grid:
    ws = motion.workspace
    assert ws is not None
    lo = np.radians([r[0] for r in ws.rotation])
    hi = np.radians([r[1] for r in ws.rotation])
    axes = [np.linspace(lo[k], hi[k], cells[k] + 1) for k in range(3)]
    mesh = np.meshgrid(*axes, indexing="ij")
    angles = np.stack([m.reshape(-1) for m in mesh], axis=-1)
    rot = workspace_rotations(ws, problem.euler, angles)
    nominal = matrix_from_euler(problem.euler, ws.orientation)
    q = np.asarray(ws.pivot, float)
    pivot = np.asarray(ws.centre, float) + nominal @ q
    centres = pivot[None, :] - rot @ q
    box = np.array([[t[0] for t in ws.translation], [t[1] for t in ws.translation]])
    w = np.array([(hi[k] - lo[k]) / cells[k] if cells[k] else 0.0 for k in range(3)])
    # z = b r1 - q: the platform-frame vector the rotation turns; its derivatives in each
    # angle (and their derivatives) are at most |z| long.
    b = platform_directions(problem)
    z = np.max(np.linalg.norm(b[:, None, :] * np.array([-r1max, r1max])[None, :, None] - q, axis=2))
    corners = np.stack(np.meshgrid(*box.T, indexing="ij"), axis=-1).reshape(-1, 3)
    y = float(np.max(np.linalg.norm(pivot + corners, axis=1))) + R1max
    s2 = float(np.sum(w**2)) / 8.0
    e_min = s2 * (2.0 * z * z + 2.0 * rho_max * z)
    return Grid(motion, rot, centres, box, cells, s2 * z, s2 * y, e_min)


def _segment_grid(
    problem: Problem, motion: Motion, n: int, R1max: float, r1max: float, rho_max: FloatArray
) -> Grid:
    from scipy.spatial.transform import Rotation, Slerp

    assert motion.ends is not None and motion.rotations is not None
    p0, p1 = (np.asarray(e, float) for e in motion.ends)
    r0, r1 = motion.rotations
    n = max(n, 1)
    lam = np.linspace(0.0, 1.0, n + 1)
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([r0, r1])))
    rot = np.asarray(slerp(lam).as_matrix())
    centres = p0[None, :] + lam[:, None] * (p1 - p0)[None, :]
    phi = float(Rotation.from_matrix(r0.T @ r1).magnitude()) / n  # turn per cell
    step = float(np.linalg.norm(p1 - p0)) / n  # displacement per cell
    # v = C(s) + R(s) b r1 - a R1 on a cell, s in [0, 1]: |v'| <= step + phi r1, |v''| <= phi^2 r1.
    v1 = step + phi * r1max
    v2 = phi * phi * r1max
    # y = -R^T (C - a R1) - b r1: |y''| <= phi^2 (|C| + R1) + 2 phi step.
    cmax = float(max(np.linalg.norm(p0), np.linalg.norm(p1)))
    y2 = phi * phi * (cmax + R1max) + 2.0 * phi * step
    e_min = (2.0 * v1 * v1 + 2.0 * rho_max * v2) / 8.0
    return Grid(motion, rot, centres, np.zeros((2, 3)), (n,), v2 / 8.0, y2 / 8.0, e_min)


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
