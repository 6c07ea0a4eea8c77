r"""Certified link interference of one design over a motion that turns.

Written from the 3-D geometry, independently of :mod:`hexdesign.motions` and the
regions. Leg ``i`` runs from ``A_i = R1 a_i`` to ``B_i = c + t + R z_i``
(``z_i = r1 b_i - q``, ``q`` the pivot; ``c`` the pivot point, ``t`` the translation);
a point of it is ``X_i(s) = A_i + s (B_i - A_i)`` and
``D = X_i(s) - X_j(u) = const + (s - u)(c + t) + R (s z_i - u z_j)``: a rotation moves
``D`` by at most ``|R - R'| V``, ``V = max(|z_i|, |z_j|, |r1| |b_i - b_j|)``, and
``|R - R'| <= sum_k 2 sin(|p_k - p'_k| / 2)`` (each factor turns by one angle).

**Branch and bound.** A workspace's box of angles and of its two narrower
translation axes is split into cells; each corner of a cell is a *node*, the segment
of centres along the widest translation axis at that corner's rotation: a set of real
poses, whose least clearance the constant-orientation check
(:mod:`hexdesign.check.interference`) gives exactly, for each pair. On a cell of
widths ``w_k`` (angles) and ``w_j`` (translations) with least node clearance ``g``:

* every pose is within ``w / 2`` of a corner: ``G >= g - V sum_k 2 sin(w_k / 4) -
  sqrt(sum_j w_j^2 / 4)``;
* ``G^2 >= g^2 - E``, ``E = sum_k w_k^2 / 8 (2 V^2 + 2 (d + V sum w_k + sum w_j) V) +
  sum_j w_j^2 / 4`` (the multilinear interpolant of each ``|D|^2`` is a convex
  combination of corner values; its second derivatives are at most
  ``2 V^2 + 2 |D| V`` in an angle and 2 in a translation; ``|D|`` stays within
  ``d + V sum w_k + sum w_j`` over the cell for a configuration closer than ``d``
  somewhere in it).

A pair whose bound is at least the link diameter ``d`` on a cell is cleared there; a
node whose clearance is below ``d`` is a *witness* (a real pose: the item fails);
otherwise the cell is bisected along its widest weighted parameter. On a
reorienting segment, a cell ``[lambda_0, lambda_1]`` is bounded from its sub-segment
of centres at the middle orientation (``D`` moves by at most
``V 2 sin(|Omega| (lambda_1 - lambda_0) / 4)``, ``q = 0``), and its end poses are the
witnesses. Cells whose bound's margin term falls below ``TOLERANCE`` times the
scale, or more than :data:`MAX_CELLS` of them, leave the pair *undecided*.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from hexdesign.check.core import CheckItem, FloatArray, Verdict, Where
from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions
from hexdesign.model.problem import Problem, Trajectory, Workspace

__all__ = ["MAX_CELLS", "TOLERANCE", "LinkMotion", "link_items", "link_motions"]

#: Undecided below this margin term, relative to the scale (the largest leg length).
TOLERANCE = 1e-6

#: Largest number of live cells per motion before the rest are left undecided.
MAX_CELLS = 4096

Checker = Callable[[Problem, FloatArray, tuple[str, ...]], list[Verdict]]


@dataclass(frozen=True)
class LinkMotion:
    """A turning motion as this module sees it: a box of parameters and its poses."""

    label: str
    workspace: Workspace | None
    trajectory: int
    segment: int
    lo: FloatArray  # angles (3) and the two narrower translations (2); or lambda (1)
    hi: FloatArray
    ends: FloatArray  # (2, 3) a segment's end points
    rotations: FloatArray  # (2, 3, 3) a segment's end orientations


def link_motions(problem: Problem) -> list[LinkMotion]:
    """Every workspace and every reorienting segment of ``problem``."""
    out = []
    for k, ws in enumerate(problem.workspaces):
        tlo = np.array([t[0] for t in ws.translation])
        thi = np.array([t[1] for t in ws.translation])
        along = int(np.argmax(thi - tlo))
        others = [j for j in range(3) if j != along]
        lo = np.concatenate([np.radians([r[0] for r in ws.rotation]), tlo[others]])
        hi = np.concatenate([np.radians([r[1] for r in ws.rotation]), thi[others]])
        label = f"workspace {ws.name!r}" if ws.name else f"workspace {k + 1}"
        out.append(LinkMotion(label, ws, -1 - k, 0, lo, hi, np.zeros((2, 3)), np.zeros((2, 3, 3))))
    for k, traj in enumerate(problem.trajectories):
        orient = traj.orientations
        for s in range(len(traj.path) - 1):
            if orient[s] == orient[s + 1]:
                continue
            rot = np.stack([matrix_from_euler(problem.euler, orient[j]) for j in (s, s + 1)])
            name = repr(traj.name) if traj.name else str(k + 1)
            out.append(
                LinkMotion(
                    f"trajectory {name} (segment {s + 1}, turning)",
                    None,
                    k,
                    s,
                    np.zeros(1),
                    np.ones(1),
                    np.array([traj.path[s], traj.path[s + 1]], float),
                    rot,
                )
            )
    return out


def _workspace_nodes(
    problem: Problem, m: LinkMotion, p: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rotations (n, 3, 3), starts and ends (n, 3) of the node segments at parameters ``p``."""
    from scipy.spatial.transform import Rotation

    ws = m.workspace
    assert ws is not None
    nominal = matrix_from_euler(problem.euler, ws.orientation)
    rot = np.einsum("ij,njk->nik", nominal, Rotation.from_euler("XYZ", p[:, :3]).as_matrix())
    q = np.asarray(ws.pivot, float)
    centre = (np.asarray(ws.centre, float) + nominal @ q)[None, :] - rot @ q
    tlo = np.array([t[0] for t in ws.translation])
    thi = np.array([t[1] for t in ws.translation])
    along = int(np.argmax(thi - tlo))
    others = [j for j in range(3) if j != along]
    off = np.zeros((len(p), 3))
    off[:, others] = p[:, 3:]
    a, b = off.copy(), off.copy()
    a[:, along], b[:, along] = tlo[along], thi[along]
    return rot, centre + a, centre + b


def _segment_nodes(m: LinkMotion, lam: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rotations (slerp) and centres at ``lam``."""
    from scipy.spatial.transform import Rotation, Slerp

    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(m.rotations))
    rot = np.asarray(slerp(np.clip(lam, 0.0, 1.0)).as_matrix()).reshape(-1, 3, 3)
    return rot, m.ends[0][None, :] + lam[:, None] * (m.ends[1] - m.ends[0])[None, :]


def _clearances(
    problem: Problem,
    R1: float,
    r1: float,
    rot: FloatArray,
    starts: FloatArray,
    ends: FloatArray,
    check: Checker,
) -> tuple[FloatArray, FloatArray]:
    """Least clearance (n, pairs) over each node segment, and where on it (lambda), exactly.

    The node segments become constant-orientation trajectories of the constant check
    (orientations written back in the problem's Euler convention, to rounding).
    """
    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock: the angles still give the matrix
        angles = Rotation.from_matrix(rot).as_euler(problem.euler, degrees=True)
    trajs = tuple(
        Trajectory(
            (tuple(s), tuple(e)) if np.any(s != e) else (tuple(s),),
            tuple(a),
        )
        for s, e, a in zip(starts.tolist(), ends.tolist(), angles.tolist(), strict=True)
    )
    syn = replace(problem, trajectories=trajs, workspaces=())
    verdict = check(syn, np.array([[R1, r1]]), ("interference",))[0]
    n_legs = len(problem.legs)
    index = {(i, j): k for k, (i, j) in enumerate(_pair_list(n_legs))}
    value = np.full((len(trajs), len(index)), np.inf)
    where = np.zeros((len(trajs), len(index)))
    for item in verdict.items:
        i, j = item.legs
        k = index[(i - 1, j - 1)]
        if item.value < value[item.trajectory, k]:
            value[item.trajectory, k] = item.value
            where[item.trajectory, k] = item.where.lam
    return value, where


def _pair_list(n: int) -> list[tuple[int, int]]:
    return [(i, j) for i in range(n) for j in range(i + 1, n)]


def _speeds(problem: Problem, r1: float, q: FloatArray) -> FloatArray:
    b = platform_directions(problem)
    z = np.linalg.norm(r1 * b - q[None, :], axis=1)
    return np.array(
        [
            max(z[i], z[j], abs(r1) * float(np.linalg.norm(b[i] - b[j])))
            for i, j in _pair_list(len(problem.legs))
        ]
    )


def _corners(lo: FloatArray, hi: FloatArray) -> FloatArray:
    """Every corner of each cell, (K, S, d), the zero-width axes once."""
    width = hi - lo
    active = np.flatnonzero(np.any(width > 0, axis=0))
    bits = np.zeros((1 << len(active), lo.shape[1]))
    for j, k in enumerate(active):
        bits[:, k] = (np.arange(1 << len(active)) >> j) & 1
    return lo[:, None, :] + bits[None] * width[:, None, :]


def _bounds(
    m: LinkMotion, width: FloatArray, g: FloatArray, V: FloatArray, d: float
) -> tuple[FloatArray, FloatArray]:
    """Lower bounds of the clearance on each cell and pair, and the margin terms."""
    if m.workspace is None:
        term = V[None, :] * 2.0 * np.sin(width[:, :1] * _turn(m) / 4.0)
        return g - term, term
    w, u = width[:, :3], width[:, 3:]
    first = V[None, :] * np.sum(2.0 * np.sin(w / 4.0), axis=1)[:, None]
    first = first + np.sqrt(np.sum(u**2, axis=1) / 4.0)[:, None]
    reach = d + V[None, :] * np.sum(w, axis=1)[:, None] + np.sum(u, axis=1)[:, None]
    e = np.sum(w**2, axis=1)[:, None] / 8.0 * (2.0 * V**2 + 2.0 * reach * V)
    e = e + np.sum(u**2, axis=1)[:, None] / 4.0
    rest = np.maximum(g, 0.0) ** 2 - e
    # Only a positive rest bounds the clearance away from 0 (G^2 >= rest > 0).
    second = np.where(rest > 0.0, np.sqrt(np.maximum(rest, 0.0)), -np.inf)
    lower = np.maximum(g - first, second)
    return lower, np.minimum(first, np.sqrt(e))


def _turn(m: LinkMotion) -> float:
    """The turn of a reorienting segment, radians (0 for a workspace)."""
    from scipy.spatial.transform import Rotation

    if m.workspace is not None:
        return 0.0
    return float(Rotation.from_matrix(m.rotations[0].T @ m.rotations[1]).magnitude())


@dataclass
class _Best:
    status: NDArray[np.intp]  # per pair: 1 valid, -1 invalid, 0 undecided
    value: FloatArray
    pose: list[tuple[FloatArray, float]]  # parameters and lambda along the node segment


def _round(
    problem: Problem,
    m: LinkMotion,
    R1: float,
    r1: float,
    lo: FloatArray,
    hi: FloatArray,
    check: Checker,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per cell and pair: the bound, the margin term, the least real-pose clearance, and
    its corner's parameters and lambda."""
    d = float(problem.interference.link_diameter) if problem.interference else 0.0
    K = len(lo)
    if m.workspace is not None:
        P = _corners(lo, hi)
        S = P.shape[1]
        rot, a, b = _workspace_nodes(problem, m, P.reshape(-1, P.shape[2]))
        val, where = _clearances(problem, R1, r1, rot, a, b, check)
        val, where = val.reshape(K, S, -1), where.reshape(K, S, -1)
        g = val.min(axis=1)
        k = np.argmin(val, axis=1)
        V = _speeds(problem, r1, np.asarray(m.workspace.pivot, float))
        lower, term = _bounds(m, hi - lo, g, V, d)
        params = P[np.arange(K)[:, None], k]
        lam = np.take_along_axis(where, k[:, None, :], axis=1)[:, 0]
        return lower, term, g, params, lam
    lam = np.concatenate([lo[:, 0], hi[:, 0]])
    rot_e, cen_e = _segment_nodes(m, lam)
    real, _ = _clearances(problem, R1, r1, rot_e, cen_e, cen_e, check)
    real = real.reshape(2, K, -1)
    rot_m, _ = _segment_nodes(m, 0.5 * (lo[:, 0] + hi[:, 0]))
    _, c0 = _segment_nodes(m, lo[:, 0])
    _, c1 = _segment_nodes(m, hi[:, 0])
    sub, _ = _clearances(problem, R1, r1, rot_m, c0, c1, check)
    V = _speeds(problem, r1, np.zeros(3))
    lower, term = _bounds(m, hi - lo, sub, V, d)
    side = np.argmin(real, axis=0)  # (K, pairs): 0 the cell's start, 1 its end
    g = np.min(real, axis=0)
    at = np.where(side == 0, lo[:, :1], hi[:, :1])
    return lower, term, g, at[:, :, None], np.zeros_like(g)


def _split(lo: FloatArray, hi: FloatArray, scale: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Bisect each cell along its widest parameter, weighted by ``scale``."""
    width = (hi - lo) * scale[None, :]
    k = np.argmax(width, axis=1)
    rows = np.arange(len(lo))
    mid = lo[rows, k] + 0.5 * (hi - lo)[rows, k]
    hi1, lo2 = hi.copy(), lo.copy()
    hi1[rows, k] = mid
    lo2[rows, k] = mid
    return np.concatenate([lo, lo2]), np.concatenate([hi1, hi])


def _search(problem: Problem, m: LinkMotion, R1: float, r1: float, check: Checker) -> _Best:
    d = float(problem.interference.link_diameter) if problem.interference else 0.0
    n_pairs = len(_pair_list(len(problem.legs)))
    scale = max(leg.rho_max for leg in problem.legs)
    tol = TOLERANCE * scale
    weight = np.ones(len(m.lo))
    if m.workspace is not None:
        weight[:3] = max(float(_speeds(problem, r1, np.asarray(m.workspace.pivot)).max()), 1e-300)
    best = _Best(np.ones(n_pairs, np.intp), np.full(n_pairs, np.inf), [(m.lo, 0.0)] * n_pairs)
    witness = np.full(n_pairs, np.inf)
    undecided = np.zeros(n_pairs, bool)
    lo, hi = m.lo[None, :].copy(), m.hi[None, :].copy()
    live = np.ones((1, n_pairs), bool)
    while len(lo):
        lower, term, g, params, lam = _round(problem, m, R1, r1, lo, hi, check)
        for p in range(n_pairs):
            rows = np.flatnonzero(live[:, p])
            if not len(rows):
                continue
            c = rows[int(np.argmin(g[rows, p]))]
            if g[c, p] < d and g[c, p] < witness[p]:
                witness[p] = g[c, p]
                best.pose[p] = (params[c, p], float(lam[c, p]))
        # Links of no thickness: a positive clearance only (they must not meet).
        ok = live & ((lower > d) | ((lower >= d) & (d > 0.0)))
        low = np.where(ok | (live & (term <= tol)), lower, np.inf)
        for p in map(int, np.flatnonzero(np.isfinite(low).any(axis=0))):
            c = int(np.argmin(low[:, p]))
            if low[c, p] < best.value[p] and witness[p] == np.inf:
                best.value[p] = low[c, p]
                best.pose[p] = (params[c, p], float(lam[c, p]))
        open_ = live & ~ok & (witness[None, :] == np.inf)
        small = open_ & (term <= tol)
        undecided |= small.any(axis=0)
        open_ &= ~small
        keep = np.flatnonzero(open_.any(axis=1))
        if 2 * len(keep) > MAX_CELLS:
            for p in map(int, np.flatnonzero(open_.any(axis=0))):
                undecided[p] = True
                c = int(np.argmin(np.where(open_[:, p], lower[:, p], np.inf)))
                best.value[p] = min(best.value[p], float(lower[c, p]))
            break
        lo, hi = _split(lo[keep], hi[keep], weight)
        live = np.concatenate([open_[keep], open_[keep]])
    best.status = np.where(witness < np.inf, -1, np.where(undecided, 0, 1)).astype(np.intp)
    best.value = np.where(witness < np.inf, witness, best.value)
    return best


def link_items(
    problem: Problem, m: LinkMotion, R1: float, r1: float, check: Checker
) -> list[CheckItem]:
    """One item per pair of legs over motion ``m``: the certified least clearance.

    ``check`` is the constant-orientation check (:func:`hexdesign.check.check_designs`).
    """
    d = float(problem.interference.link_diameter) if problem.interference else 0.0
    best = _search(problem, m, R1, r1, check)
    a, b = base_directions(problem), platform_directions(problem)
    out = []
    for p, (i, j) in enumerate(_pair_list(len(problem.legs))):
        params, lam = best.pose[p]
        if m.workspace is not None:
            rot, s, e = _workspace_nodes(problem, m, params[None, :])
            centre = s[0] + lam * (e[0] - s[0])
            ws = m.workspace
            t = centre - (
                np.asarray(ws.centre, float)
                + matrix_from_euler(problem.euler, ws.orientation) @ np.asarray(ws.pivot)
                - rot[0] @ np.asarray(ws.pivot)
            )
            pose = (*(float(x) for x in t), *(math.degrees(float(x)) for x in params[:3]))
            where = Where(0.0, (float(centre[0]), float(centre[1]), float(centre[2])))
        else:
            _, c = _segment_nodes(m, params[:1])
            pose = (float(params[0]),)
            where = Where(float(params[0]), (float(c[0, 0]), float(c[0, 1]), float(c[0, 2])))
        value = float(best.value[p])
        status: int = int(best.status[p])
        margin = value - d
        if status == 1:
            margin = max(margin, 0.0)
        elif status == 0:
            margin = min(margin, -0.0)
        shared = bool(np.linalg.norm(a[i] - a[j]) <= 1e-9 or np.linalg.norm(b[i] - b[j]) <= 1e-9)
        out.append(
            CheckItem(
                kind="interference",
                constraint="link_diameter beyond the shared joint" if shared else "link_diameter",
                quantity="clearance",
                bound="lower",
                legs=(i + 1, j + 1),
                trajectory=m.trajectory,
                trajectory_name=m.label,
                segment=m.segment,
                value=value,
                limit=d,
                margin=float(margin),
                where=where,
                failing=((where.lam, where.lam),) if status == -1 else (),
                motion=m.label,
                pose=pose,
                certain=status != 0,
            )
        )
    return out
