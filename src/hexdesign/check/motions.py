r"""Certified verification over motions that turn: workspaces and reorienting segments.

Written from the 3-D geometry, independently of :mod:`hexdesign.motions` and of
the regions. A turning motion is a box of parameters ``p``: the angles
``(u, v, w)`` (radians) of a workspace, whose orientation is
``R = R_n Rx(u) Ry(v) Rz(w)`` and centre ``C = c + t + R_n q - R q`` for every
translation ``t`` of its box; or ``lambda`` in [0, 1] on a segment whose
orientation follows the slerp ``R_0 exp(lambda Omega)`` while its centre moves on
the line. For one design, the leg vector ``v(p) = C + R b r1 - a R1`` is smooth in
``p`` and affine in ``t``.

The box is split into cells, bisected where needed (branch and bound, vectorised
over cells). On a cell with widths ``w_k`` and corners ``p_s``:

* every constraint ``G(v) <= 0`` with ``G`` convex and ``L``-Lipschitz (maximal
  length ``|v| - rho_max``, a face ``n . v``, a cone ``cos h |v| - c . v``; the
  platform joints on ``y = -R^T v``) obeys ``G(v(p)) <= max_s G(v(p_s)) + L E``,
  ``E = sum_k w_k^2 / 8 sup |d^2 v / dp_k^2|``: the multilinear interpolant of
  ``v`` is a convex combination of corner values and lies within ``E`` of ``v``.
  Translations need only the box's corners (``v`` is affine in ``t``).
* the minimal length: ``h(p) = dist(-v_0(p), T)^2`` (``v_0`` at ``t = 0``, ``T`` the
  translation box; the worst translation is the clip of ``-v_0`` to the box) has
  ``h'' <= 2 |v_0'|^2 + 2 dist |v_0''|``, so ``h >= min_s h(p_s) - E_min``.

For a rotation about a unit axis, ``|d(R z)/dp| <= |z|`` and
``|d^2(R z)/dp^2| <= |z|`` (each factor of ``R`` turns by one angle); on a segment
``|Omega|`` and ``|Omega|^2`` multiply them.

A cell whose bounds all hold is done; a corner that breaks a limit is a *witness*
(the pose, the leg, the constraint: the item fails, exactly); otherwise the cell
is bisected. Cells whose margin term falls below :data:`TOLERANCE` (relative to
the leg's ``rho_max``) without a decision leave the item *undecided*: it is then
within that tolerance of its limit, and is reported as not ok
(``certain=False``), never as valid.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from hexdesign.check.core import CheckItem, FloatArray, Verdict, Where
from hexdesign.check.turning_links import link_items, link_motions
from hexdesign.geometry import base_directions, joint_frame, matrix_from_euler, platform_directions
from hexdesign.model.errors import ProblemError
from hexdesign.model.problem import Problem, Trajectory

__all__ = ["MAX_CELLS", "TOLERANCE", "check_turning"]

#: Undecided below this margin term, relative to the leg's rho_max.
TOLERANCE = 1e-9

#: Largest number of live cells per motion before the rest are left undecided.
MAX_CELLS = 200_000


@dataclass(frozen=True)
class _Motion:
    label: str
    kind: str  # "workspace" or "segment"
    lo: FloatArray  # parameter box
    hi: FloatArray
    nominal: FloatArray  # R_n (workspace) or R_0 (segment)
    omega: FloatArray  # rotation vector of R_0^T R_1 (segment)
    origin: FloatArray  # pivot point c + R_n q (workspace) or M1 (segment)
    q: FloatArray  # pivot (workspace)
    step: FloatArray  # M2 - M1 (segment)
    box: FloatArray  # (2, 3) translation box
    trajectory: int
    segment: int


def _motions(problem: Problem) -> list[_Motion]:
    from scipy.spatial.transform import Rotation

    out = []
    zero = np.zeros(3)
    for k, ws in enumerate(problem.workspaces):
        rn = matrix_from_euler(problem.euler, ws.orientation)
        q = np.asarray(ws.pivot, float)
        out.append(
            _Motion(
                # for people: 1-based or a name
                f"workspace {ws.name!r}" if ws.name else f"workspace {k + 1}",
                "workspace",
                np.radians([r[0] for r in ws.rotation]),
                np.radians([r[1] for r in ws.rotation]),
                rn,
                zero,
                np.asarray(ws.centre, float) + rn @ q,
                q,
                zero,
                np.array([[t[0] for t in ws.translation], [t[1] for t in ws.translation]]),
                -1 - k,
                0,
            )
        )
    for k, traj in enumerate(problem.trajectories):
        orient = traj.orientations
        for s in range(len(traj.path) - 1):
            if orient[s] == orient[s + 1]:
                continue
            r0 = matrix_from_euler(problem.euler, orient[s])
            r1 = matrix_from_euler(problem.euler, orient[s + 1])
            omega = Rotation.from_matrix(r0.T @ r1).as_rotvec()
            m1 = np.asarray(traj.path[s], float)
            out.append(
                _Motion(
                    "trajectory "
                    + (repr(traj.name) if traj.name else str(k + 1))
                    + f" (segment {s + 1}, turning)",
                    "segment",
                    np.zeros(1),
                    np.ones(1),
                    r0,
                    omega,
                    m1,
                    zero,
                    np.asarray(traj.path[s + 1], float) - m1,
                    np.zeros((2, 3)),
                    k,
                    s,
                )
            )
    return out


def _poses(m: _Motion, p: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rotations (n, 3, 3) and centres at zero translation (n, 3) at parameters ``p`` (n, d)."""
    from scipy.spatial.transform import Rotation

    if m.kind == "workspace":
        rot = np.einsum("ij,njk->nik", m.nominal, Rotation.from_euler("XYZ", p).as_matrix())
        return rot, m.origin[None, :] - rot @ m.q
    lam = p[:, 0]
    turn = Rotation.from_rotvec(lam[:, None] * m.omega[None, :]).as_matrix()
    rot = np.einsum("ij,njk->nik", m.nominal, turn)
    return rot, m.origin[None, :] + lam[:, None] * m.step[None, :]


@dataclass(frozen=True)
class _Rows:
    """Every constraint of every leg: rho_max, rho_min, then faces and cones."""

    leg: list[int]
    name: list[str]
    kind: list[str]  # "length" or "joints"
    joint: list[str]  # "" for lengths, "base" or "platform"
    vector: FloatArray  # (m, 3) joint-frame vector (faces, cones)
    half: FloatArray  # (m,) cone half-angle, degrees (90 for faces, NaN for lengths)
    limit: FloatArray  # (m,) rho for lengths


def _rows(problem: Problem, kinds: tuple[str, ...]) -> _Rows:
    leg, name, kind, joint, vector, half, limit = [], [], [], [], [], [], []

    def add(i: int, n: str, k: str, j: str, v: FloatArray, h: float, lim: float) -> None:
        leg.append(i)
        name.append(n)
        kind.append(k)
        joint.append(j)
        vector.append(v)
        half.append(h)
        limit.append(lim)

    for i, spec in enumerate(problem.legs):
        if "length" in kinds:
            add(i, "rho_max", "length", "", np.zeros(3), math.nan, spec.rho_max)
            add(i, "rho_min", "length", "", np.zeros(3), math.nan, spec.rho_min)
        if "joints" not in kinds:
            continue
        for jname, lim, turn in (
            ("base", spec.base_joint, spec.alpha),
            ("platform", spec.platform_joint, spec.beta),
        ):
            if lim is None:
                continue
            rz = joint_frame(lim, turn)
            for f, normal in enumerate(lim.pyramid or ()):
                u = rz @ np.asarray(normal, float)
                add(
                    i,
                    f"{jname} pyramid face {f + 1}",
                    "joints",
                    jname,
                    u / np.linalg.norm(u),
                    90.0,
                    0.0,
                )
            if lim.cone is not None:
                u = rz @ np.asarray(lim.cone.axis, float)
                add(
                    i,
                    f"{jname} cone",
                    "joints",
                    jname,
                    u / np.linalg.norm(u),
                    lim.cone.half_angle,
                    0.0,
                )
    return _Rows(
        leg,
        name,
        kind,
        joint,
        np.asarray(vector, float).reshape(-1, 3),
        np.asarray(half, float),
        np.asarray(limit, float),
    )


@dataclass(frozen=True)
class _Design:
    """One design's constants on one motion: the directions and the derivative bounds."""

    a: FloatArray  # (L, 3)
    b: FloatArray  # (L, 3)
    R1: float
    r1: float
    v1: FloatArray  # (L,) bound on |dv/dp| per unit parameter
    v2: FloatArray  # (L,) bound on |d^2 v/dp^2|
    y2: FloatArray  # (L,) bound on |d^2 y/dp^2|, y = -R^T v


def _design(m: _Motion, problem: Problem, R1: float, r1: float) -> _Design:
    a = base_directions(problem).reshape(-1, 3)
    b = platform_directions(problem).reshape(-1, 3)
    if m.kind == "workspace":
        z = np.linalg.norm(b * r1 - m.q[None, :], axis=1)
        lo, hi = m.box
        corners = np.stack(np.meshgrid(*np.stack([lo, hi], 1), indexing="ij"), -1).reshape(-1, 3)
        u = m.origin[None, None, :] + corners[None, :, :] - R1 * a[:, None, :]
        y2 = np.max(np.linalg.norm(u, axis=2), axis=1)
        return _Design(a, b, R1, r1, z, z, y2)
    phi = float(np.linalg.norm(m.omega))
    step = float(np.linalg.norm(m.step))
    n = len(a)
    ends = np.stack([m.origin, m.origin + m.step])
    umax = np.max(np.linalg.norm(ends[None, :, :] - R1 * a[:, None, :], axis=2), axis=1)
    v1 = np.full(n, step + phi * abs(r1))
    v2 = np.full(n, phi * phi * abs(r1))
    return _Design(a, b, R1, r1, v1, v2, phi * phi * umax + 2.0 * phi * step)


def _corner_values(
    m: _Motion, rows: _Rows, dz: _Design, lo: FloatArray, hi: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """For each cell (K) and row (m): the worst corner value of ``G``, its corner, its
    translation, the bound on ``G`` over the cell, and the largest ``|v|`` seen.

    ``G <= 0`` is allowed: ``|v| - rho_max``, ``rho_min - dist`` (squared form for the
    bound), ``u . v``, ``cos h |v| - u . v``.
    """
    K, d = lo.shape
    width = hi - lo
    active = np.flatnonzero(np.any(width > 0, axis=0))
    bits = np.zeros((1 << len(active), d))
    for j, k in enumerate(active):
        bits[:, k] = (np.arange(1 << len(active)) >> j) & 1
    S = len(bits)
    P = lo[:, None, :] + bits[None] * width[:, None, :]  # (K, S, d)
    rot, cen = _poses(m, P.reshape(-1, d))
    pb = np.einsum("nij,lj->nli", rot, dz.b)  # (KS, L, 3)
    v0 = cen[:, None, :] + dz.r1 * pb - dz.R1 * dz.a[None]  # (KS, L, 3)
    tlo, thi = m.box
    tc = np.stack(np.meshgrid(*np.stack([tlo, thi], 1), indexing="ij"), -1).reshape(-1, 3)
    tc = np.unique(tc, axis=0)
    nt = len(tc)
    v = v0[:, None, :, :] + tc[None, :, None, :]  # (KS, nt, L, 3)
    norm = np.linalg.norm(v, axis=-1)  # (KS, nt, L)
    s2 = np.sum(width**2, axis=1) / 8.0  # (K,)
    wsum = np.sum(width, axis=1)
    vmax = norm.reshape(K, S * nt, -1).max(axis=1)  # (K, L)
    n_rows = len(rows.leg)
    worst = np.empty((K, n_rows))
    arg = np.empty((K, n_rows), dtype=np.intp)
    trans = np.zeros((K, n_rows, 3))
    bound = np.empty((K, n_rows))
    leg = np.asarray(rows.leg, dtype=np.intp)
    for r in range(n_rows):
        i = leg[r]
        name = rows.name[r]
        if name == "rho_max":
            g = (norm[:, :, i] - rows.limit[r]).reshape(K, S * nt)
            e = s2 * dz.v2[i]
        elif name == "rho_min":
            foot = np.clip(-v0[:, i, :], tlo, thi)  # (KS, 3): the worst translation
            dist = np.linalg.norm(v0[:, i, :] + foot, axis=-1).reshape(K, S)
            k = np.argmin(dist, axis=1)
            dmin = dist[np.arange(K), k]
            D = dmin + dz.v1[i] * wsum
            emin = s2 * (2.0 * dz.v1[i] ** 2 + 2.0 * D * dz.v2[i])
            h_lb = dmin * dmin - emin
            worst[:, r] = rows.limit[r] - dmin
            arg[:, r] = k
            trans[:, r] = foot.reshape(K, S, 3)[np.arange(K), k]
            bound[:, r] = rows.limit[r] - np.sqrt(np.maximum(h_lb, 0.0))
            continue
        else:
            u = rows.vector[r]
            ub = np.broadcast_to(u, (K * S, 3)) if rows.joint[r] == "base" else -(rot @ u)
            dot = np.einsum("ntj,nj->nt", v[:, :, i, :], ub)  # (KS, nt)
            e_v = dz.v2[i] if rows.joint[r] == "base" else dz.y2[i]
            if math.isclose(rows.half[r], 90.0) and "face" in name:
                g = dot.reshape(K, S * nt)
                e = s2 * e_v
            else:
                ch = math.cos(math.radians(rows.half[r]))
                g = (ch * norm[:, :, i] - dot).reshape(K, S * nt)
                e = s2 * e_v * (1.0 + ch)
        k = np.argmax(g, axis=1)
        worst[:, r] = g[np.arange(K), k]
        arg[:, r] = k // nt
        trans[:, r] = tc[k % nt]
        bound[:, r] = worst[:, r] + e
    params = P[np.arange(K)[:, None], arg]  # (K, m, d)
    return worst, params, trans, bound, vmax[:, leg]


def _split(lo: FloatArray, hi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Bisect each cell along its widest parameter."""
    width = hi - lo
    k = np.argmax(width, axis=1)
    mid = lo[np.arange(len(lo)), k] + 0.5 * width[np.arange(len(lo)), k]
    lo2, hi2 = lo.copy(), hi.copy()
    hi1 = hi.copy()
    hi1[np.arange(len(lo)), k] = mid
    lo2[np.arange(len(lo)), k] = mid
    return np.concatenate([lo, lo2]), np.concatenate([hi1, hi2])


def _initial_cells(m: _Motion, n: int = 4) -> tuple[FloatArray, FloatArray]:
    axes = []
    for k in range(len(m.lo)):
        cuts = 1 if m.hi[k] == m.lo[k] else n
        edges = np.linspace(m.lo[k], m.hi[k], cuts + 1)
        axes.append(
            np.stack([edges[:-1], edges[1:]], 1) if cuts > 1 else np.array([[m.lo[k], m.hi[k]]])
        )
    mesh = np.meshgrid(*[np.arange(len(ax)) for ax in axes], indexing="ij")
    idx = np.stack([g.reshape(-1) for g in mesh], 1)
    lo = np.stack([axes[k][idx[:, k], 0] for k in range(len(axes))], 1)
    hi = np.stack([axes[k][idx[:, k], 1] for k in range(len(axes))], 1)
    return lo, hi


def _run(
    m: _Motion, rows: _Rows, dz: _Design, scale: FloatArray
) -> tuple[NDArray[np.intp], FloatArray, list[tuple[FloatArray, FloatArray]], FloatArray]:
    """Branch and bound over the motion's cells for every row.

    Returns per row: the status (1 valid, -1 invalid, 0 undecided), the value
    (certified bound of ``G`` over the motion, or the witness's ``G``), the pose
    (parameters, translation) of that value, and the largest ``|v|`` bound.
    """
    n_rows = len(rows.leg)
    lo, hi = _initial_cells(m)
    best_bound = np.full(n_rows, -np.inf)
    best_pose: list[tuple[FloatArray, FloatArray]] = [(lo[0], m.box[0])] * n_rows
    witness = np.full(n_rows, -np.inf)
    witness_pose: list[tuple[FloatArray, FloatArray]] = [(lo[0], m.box[0])] * n_rows
    undecided = np.zeros(n_rows, bool)
    vmax = np.zeros(n_rows)
    live_rows = np.ones((len(lo), n_rows), bool)
    while len(lo):
        worst, params, trans, bound, vm = _corner_values(m, rows, dz, lo, hi)
        vmax = np.maximum(vmax, vm.max(axis=0, initial=0.0))
        fails = (worst > 1e-12 * scale) & live_rows
        for r in np.flatnonzero(fails.any(axis=0)):
            c = int(np.argmax(np.where(fails[:, r], worst[:, r], -np.inf)))
            if worst[c, r] > witness[r]:
                witness[r] = worst[c, r]
                witness_pose[r] = (params[c, r], trans[c, r])
        done_rows = witness > -np.inf
        ok = (bound <= 0.0) & live_rows
        # Certified cells: their bounds count.
        masked = np.where(ok, bound, -np.inf)
        for r in np.flatnonzero(ok.any(axis=0)):
            c = int(np.argmax(masked[:, r]))
            if masked[c, r] > best_bound[r]:
                best_bound[r] = masked[c, r]
                best_pose[r] = (params[c, r], trans[c, r])
        open_ = live_rows & ~ok & ~done_rows[None, :]
        term = bound - worst  # the margin term of each cell and row
        tiny = term <= TOLERANCE * scale
        final = open_ & tiny
        for r in np.flatnonzero(final.any(axis=0)):
            undecided[r] = True
            c = int(np.argmax(np.where(final[:, r], bound[:, r], -np.inf)))
            if bound[c, r] > best_bound[r]:
                best_bound[r] = bound[c, r]
                best_pose[r] = (params[c, r], trans[c, r])
        open_ &= ~tiny
        keep = np.flatnonzero(open_.any(axis=1))
        if len(keep) * 2 > MAX_CELLS:
            for r in np.flatnonzero(open_.any(axis=0)):
                undecided[r] = True
                c = int(np.argmax(np.where(open_[:, r], bound[:, r], -np.inf)))
                if bound[c, r] > best_bound[r]:
                    best_bound[r] = bound[c, r]
                    best_pose[r] = (params[c, r], trans[c, r])
            break
        lo, hi = _split(lo[keep], hi[keep])
        live_rows = np.concatenate([open_[keep], open_[keep]])
    status = np.where(witness > -np.inf, -1, np.where(undecided, 0, 1))
    value = np.where(status == -1, witness, best_bound)
    pose = [witness_pose[r] if status[r] == -1 else best_pose[r] for r in range(n_rows)]
    return status, value, pose, vmax


def _pose_of(m: _Motion, p: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    rot, cen = _poses(m, p[None, :])
    return rot[0], cen[0] + t


def _items(m: _Motion, problem: Problem, rows: _Rows, R1: float, r1: float) -> list[CheckItem]:
    dz = _design(m, problem, R1, r1)
    scale = np.array([problem.legs[i].rho_max for i in rows.leg], float)
    status, value, pose, vmax = _run(m, rows, dz, scale)
    reach = dz.v1 * float(np.sum(m.hi - m.lo))  # |v| grows at most this much from a corner
    out = []
    for r in range(len(rows.leg)):
        i = rows.leg[r]
        params, t = pose[r]
        rot, centre = _pose_of(m, params, t)
        g = float(value[r])
        name = rows.name[r]
        if rows.kind[r] == "length":
            upper = name == "rho_max"
            val = rows.limit[r] + g if upper else rows.limit[r] - g
            quantity, limit = "length", float(rows.limit[r])
        else:
            v = centre + r1 * (rot @ dz.b[i]) - R1 * dz.a[i]
            vb = max(float(vmax[r]) + float(reach[i]), 1e-300)
            if status[r] == -1:  # the witness: its exact angle
                u = rows.vector[r] if rows.joint[r] == "base" else -(rot @ rows.vector[r])
                cos = float(np.dot(u, v) / max(np.linalg.norm(v), 1e-300))
                if "face" in name:
                    val = math.degrees(math.asin(max(-1.0, min(1.0, cos))))
                else:
                    val = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
            elif "face" in name:
                val = -math.degrees(math.asin(max(-1.0, min(1.0, -g / vb))))
            else:
                ch = math.cos(math.radians(rows.half[r]))
                val = math.degrees(math.acos(max(-1.0, min(1.0, ch - g / vb))))
            upper, quantity = True, "angle"
            limit = 0.0 if "face" in name else float(rows.half[r])
        margin = limit - val if upper else val - limit
        if status[r] == 1:
            margin = max(margin, 0.0)  # certified: rounding must not flip it
        if m.kind == "workspace":
            pose_t = (*(float(x) for x in t), *(math.degrees(float(x)) for x in params))
            lam = 0.0
        else:
            pose_t = (float(params[0]),)
            lam = float(params[0])
        out.append(
            CheckItem(
                kind=rows.kind[r],
                constraint=name,
                quantity=quantity,
                bound="upper" if upper else "lower",
                legs=(i + 1,),
                trajectory=m.trajectory,
                trajectory_name=m.label,
                segment=m.segment,
                value=float(val),
                limit=limit,
                margin=float(margin) if status[r] != 0 else min(float(margin), -0.0),
                where=Where(lam, (float(centre[0]), float(centre[1]), float(centre[2]))),
                failing=((lam, lam),) if status[r] == -1 else (),
                motion=m.label,
                pose=pose_t,
                certain=bool(status[r] != 0),
            )
        )
    return out


def _constant_part(problem: Problem) -> Problem | None:
    kept: list[Trajectory] = []
    for traj in problem.trajectories:
        orient = traj.orientations
        start = 0
        for s in range(1, len(traj.path) + 1):
            if s == len(traj.path) or orient[s] != orient[start]:
                if s - start > 1 or len(traj.path) == 1:
                    kept.append(Trajectory(traj.path[start:s], orient[start], traj.name))
                start = s
    if not kept:
        return None
    return replace(problem, trajectories=tuple(kept), workspaces=())


def check_turning(
    problem: Problem,
    designs: FloatArray,
    kinds: tuple[str, ...],
    check_constant: Callable[[Problem, FloatArray, tuple[str, ...]], list[Verdict]],
) -> list[Verdict]:
    """Verdicts of ``designs`` (n, 2) over every motion of a problem that turns.

    The constant-orientation motions are checked by ``check_constant`` (today's
    closed form, :func:`hexdesign.check.check_designs`); each
    workspace and reorienting segment by branch and bound (certified; see the
    module's text).

    Raises
    ------
    ProblemError
        For the kinds not verified over turning motions (singularity). Link
        interference: :mod:`hexdesign.check.turning_links`.
    """
    other = [k for k in kinds if k not in ("length", "joints", "interference")]
    if other:
        raise ProblemError(
            f"the {' and '.join(other)} check over workspaces and reorienting paths is not"
            " implemented yet: check only lengths and joints (kinds=('length', 'joints'))",
            source=problem.source,
        )
    constant = _constant_part(problem)
    base = check_constant(constant, designs, kinds) if constant is not None else None
    motions = _motions(problem)
    rows = _rows(problem, kinds)
    verdicts = []
    for j, (R1, r1) in enumerate(np.asarray(designs, float)):
        items = list(base[j].items) if base is not None else []
        for m in motions:
            items.extend(_items(m, problem, rows, float(R1), float(r1)))
        if "interference" in kinds:  # hexdesign.check.turning_links
            for lm in link_motions(problem):
                items.extend(link_items(problem, lm, float(R1), float(r1), check_constant))
        verdicts.append(Verdict(float(R1), float(r1), tuple(items), kinds))
    return verdicts
