"""An independent brute force for motions that turn, written from the 3-D geometry.

Dense poses (a grid of angles with the translation box's corners, random poses),
then local refinement of the worst ones with ``scipy.optimize.minimize``. It
finds violations; it proves nothing (it is the tests' reference, not a method).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation, Slerp

from hexdesign.model.problem import Problem, Workspace


def _rz(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def workspace_poses(
    problem: Problem, ws: Workspace, x: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Poses at rows ``x = (t_x, t_y, t_z, u, v, w)`` (angles in degrees): R (n,3,3), C (n,3)."""
    x = np.atleast_2d(x)
    rn = Rotation.from_euler(problem.euler, ws.orientation, degrees=True)
    turn = Rotation.from_euler("XYZ", x[:, 3:], degrees=True)
    R = (rn * turn).as_matrix().reshape(-1, 3, 3)
    q = np.array(ws.pivot)
    C = np.array(ws.centre) + x[:, :3] + rn.as_matrix() @ q - R @ q
    return R, C


def segment_poses(
    problem: Problem, traj_index: int, seg: int, lam: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    t = problem.trajectories[traj_index]
    o = t.orientations
    rots = Rotation.from_euler(problem.euler, [o[seg], o[seg + 1]], degrees=True)
    lam = np.atleast_1d(lam).astype(float)
    R = Slerp([0.0, 1.0], rots)(np.clip(lam, 0.0, 1.0)).as_matrix().reshape(-1, 3, 3)
    p0, p1 = np.array(t.path[seg]), np.array(t.path[seg + 1])
    return R, p0 + lam[:, None] * (p1 - p0)


def violations(
    problem: Problem, R1: float, r1: float, R: np.ndarray, C: np.ndarray, only: int | None = None
) -> dict[tuple[int, str], np.ndarray]:
    """Per (0-based leg, constraint): how much each pose breaks it (> 0 fails).

    Lengths in length units, joints in degrees (angle outside the face or cone).
    ``only``: that leg alone.
    """
    out: dict[tuple[int, str], np.ndarray] = {}
    for i, leg in enumerate(problem.legs):
        if only is not None and i != only:
            continue
        a = np.array([np.cos(np.radians(leg.alpha)), np.sin(np.radians(leg.alpha)), 0.0])
        b = np.array([np.cos(np.radians(leg.beta)), np.sin(np.radians(leg.beta)), 0.0])
        A = R1 * a
        B = C + r1 * (R @ b)
        v = B - A  # A -> B, base frame
        n = np.linalg.norm(v, axis=1)
        out[(i, "rho_max")] = n - leg.rho_max
        out[(i, "rho_min")] = leg.rho_min - n
        for joint, limit, turn in (
            ("base", leg.base_joint, leg.alpha),
            ("platform", leg.platform_joint, leg.beta),
        ):
            if limit is None:
                continue
            rz = _rz(turn) if limit.frame == "radial" else np.eye(3)
            if joint == "base":
                d = v / n[:, None]
            else:
                d = np.einsum("nji,nj->ni", R, -v) / n[:, None]  # R^T (A - B)
            for f, normal in enumerate(limit.pyramid or ()):
                u = rz @ np.array(normal, float)
                u /= np.linalg.norm(u)
                out[(i, f"{joint} pyramid face {f + 1}")] = np.degrees(
                    np.arcsin(np.clip(d @ u, -1, 1))
                )
            if limit.cone is not None:
                u = rz @ np.array(limit.cone.axis, float)
                u /= np.linalg.norm(u)
                out[(i, f"{joint} cone")] = (
                    np.degrees(np.arccos(np.clip(d @ u, -1, 1))) - limit.cone.half_angle
                )
    return out


def _ws_samples(ws: Workspace, k: int, n_random: int, rng: np.random.Generator) -> np.ndarray:
    t = np.array(ws.translation)
    a = np.array(ws.rotation)
    axes = [np.unique(t[j]) for j in range(3)] + [
        np.linspace(a[j, 0], a[j, 1], k if a[j, 1] > a[j, 0] else 1) for j in range(3)
    ]
    mesh = np.meshgrid(*axes, indexing="ij")
    grid = np.stack([m.reshape(-1) for m in mesh], axis=1)
    box = np.concatenate([t, a])
    rand = box[:, 0] + rng.random((n_random, 6)) * (box[:, 1] - box[:, 0])
    return np.concatenate([grid, rand])


def worst(
    problem: Problem,
    R1: float,
    r1: float,
    *,
    k: int = 7,
    n_random: int = 400,
    refine: int = 3,
    seed: int = 0,
    near: float = 1.0,
) -> dict[tuple[int, str], tuple[float, tuple]]:
    """Per (leg, constraint): the largest violation found over every turning motion, and where.

    The ``refine`` worst samples of each constraint that comes within ``near`` of its
    limit (length units or degrees) are refined by local maximisation.
    """
    rng = np.random.default_rng(seed)
    found: dict[tuple[int, str], tuple[float, tuple]] = {}

    def keep(key, value, where):
        if key not in found or value > found[key][0]:
            found[key] = (float(value), where)

    for w_i, ws in enumerate(problem.workspaces):
        x = _ws_samples(ws, k, n_random, rng)
        vals = violations(problem, R1, r1, *workspace_poses(problem, ws, x))
        box = np.concatenate([np.array(ws.translation), np.array(ws.rotation)])
        for key, val in vals.items():
            order = np.argsort(val)[::-1][:refine]
            keep(key, val[order[0]], ("ws", w_i, tuple(x[order[0]])))
            free = box[:, 1] > box[:, 0]
            if not free.any() or val[order[0]] < -near:
                continue
            for j in order:
                x0 = x[j].copy()

                def f(z, x0=x0, key=key, free=free, ws=ws):
                    y = x0.copy()
                    y[free] = z
                    return -violations(
                        problem, R1, r1, *workspace_poses(problem, ws, y), only=key[0]
                    )[key][0]

                res = minimize(f, x0[free], method="L-BFGS-B", bounds=[tuple(b) for b in box[free]])
                y = x0.copy()
                y[free] = res.x
                keep(key, -res.fun, ("ws", w_i, tuple(y)))
    for ti, traj in enumerate(problem.trajectories):
        o = traj.orientations
        for s in range(len(traj.path) - 1):
            if o[s] == o[s + 1]:
                continue
            lam = np.concatenate([np.linspace(0, 1, 8 * k), rng.random(n_random // 4)])
            vals = violations(problem, R1, r1, *segment_poses(problem, ti, s, lam))
            for key, val in vals.items():
                order = np.argsort(val)[::-1][:refine]
                keep(key, val[order[0]], ("seg", ti, s, float(lam[order[0]])))
                if val[order[0]] < -near:
                    continue
                for j in order:

                    def f(z, key=key, ti=ti, s=s):
                        poses = segment_poses(problem, ti, s, z)
                        return -violations(problem, R1, r1, *poses, only=key[0])[key][0]

                    res = minimize(f, [lam[j]], method="L-BFGS-B", bounds=[(0.0, 1.0)])
                    keep(key, -res.fun, ("seg", ti, s, float(res.x[0])))
    return found
