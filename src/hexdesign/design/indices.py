r"""Performance indices of a design over its required trajectories.

The Jacobian
------------
At a pose (centre ``C``, orientation ``R``) with unit leg directions
``u_i = s_i / rho_i`` (``s_i = C + r_1 R b_i - R_1 a_i``) and moment arms
``p_i = r_1 R b_i``, the leg rates are ``rho' = J t`` for the platform twist
``t = (v, omega)`` at ``C`` (base frame), with

.. math:: J = \begin{pmatrix} u_i^T & (p_i \times u_i)^T \end{pmatrix}_{i=1..6}
          \in \mathbb{R}^{6 \times 6}.

Its rows are the normalised Plücker lines of :mod:`hexdesign.singularity`.

The indices (each a worst case over the trajectories)
-----------------------------------------------------
``dexterity``
    The largest 2-norm condition number ``sigma_max / sigma_min`` of
    ``J_L = [u_i, (p_i x u_i) / L]``: the rotational part scaled by a
    characteristic length ``L`` (default the neutral length ``(R1 + r1) / 2``,
    :func:`neutral_length`: a length that does not shrink with ``r1`` alone),
    which makes ``J_L`` the map from ``(v, L omega)``. 1 is isotropic; ``inf`` at a singularity. Minimised.
``accuracy``
    For sensor errors ``|d rho_i| <= e_i``, the first-order bound on the platform
    position error: ``max |J^-1_pos d rho|_2`` over that box, where ``J^-1_pos``
    is the position block (first three rows) of ``J^-1``. This is the
    infinity-to-2 norm of ``J^-1_pos diag(e)``, computed **exactly** by
    enumerating the box's vertices (a convex function is largest at a vertex:
    2^5 = 32 sign patterns up to sign). ``accuracy_orientation`` is the same for
    the orientation block (radians). ``accuracy_axis`` is the largest error on one
    axis, ``max_j sum_i |J^-1_ji| e_i`` (the max row sum: the infinity-to-infinity
    norm). In length units; minimised (``position`` is the criterion).
``force``
    The largest actuator force ``max_i |tau_i|`` that holds a load: the external
    wrench at ``C`` is ``w = (f + m g, t + (R c) x m g)`` (mass ``m`` at ``c`` in
    the platform frame, gravity ``g`` and force ``f`` and torque ``t`` in the base
    frame) and the legs balance it, ``J^T tau = -w``, so ``tau = -J^-T w``
    (``tau_i > 0`` pushes the platform away from the base). Minimised.
``velocity``
    The largest speed at which the platform can follow each required segment, at
    its constant orientation, with actuator speeds ``|rho'_i| <= v_i``: a
    translation at speed ``s`` along the unit direction ``d`` asks
    ``rho'_i = s u_i . d``, so ``s = min_i v_i / |u_i . d|``. Worst (smallest) over
    the segments' poses; single poses have no direction and are left out.
    Maximised. (The largest speed in any direction with every actuator at full
    speed is ``accuracy`` with ``e = v``: the same norm, so not a separate index.)

Worst cases are **sampled**: each segment is evaluated at ``samples`` equally
spaced lambdas (ends included; a single pose once). They are not certified: a
worse value between two samples can be missed. :class:`Indices` records the
number of samples and where each worst case is.

Examples
--------
>>> import hexdesign
>>> problem = hexdesign.example_problem("demo")
>>> ind = performance(problem, 25.0, 15.0, samples=9)
>>> ind.dexterity.value > 1.0, ind.sampled, ind.samples
(True, True, 9)
>>> ind.velocity.value >= min(ind.actuator_speed)  # the platform is never slower than a leg
True
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexdesign.design import compiled
from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions, segments
from hexdesign.model.problem import Problem

__all__ = [
    "CRITERIA",
    "DEFAULT_SAMPLES",
    "Criterion",
    "IndexValue",
    "Indices",
    "Load",
    "Poses",
    "condition_bounds",
    "condition_classes",
    "criterion_values",
    "evaluate",
    "neutral_length",
    "performance",
    "poses",
]

FloatArray = NDArray[np.float64]
Vec3 = tuple[float, float, float]
Criterion = Literal["dexterity", "accuracy", "force", "velocity"]

#: Lambdas per segment for the sampled worst cases.
DEFAULT_SAMPLES = 33

#: Each criterion: ``"min"`` or ``"max"`` (what is better), what it measures.
CRITERIA: dict[str, tuple[str, str]] = {
    "dexterity": ("min", "worst condition number of the Jacobian"),
    "accuracy": ("min", "worst platform position error"),
    "force": ("min", "largest actuator force"),
    "velocity": ("max", "smallest top speed along the trajectories"),
}

# A Jacobian whose singular values spread more than this is singular.
_SINGULAR_RATIO = 1e-12
_CHUNK = 1 << 15  # poses x designs per block


@dataclass(frozen=True)
class Load:
    """What the platform carries, for the ``force`` index.

    Attributes
    ----------
    mass
        Of the load (with the platform, if wanted), in mass units.
    com
        Its centre of mass in the platform frame, relative to ``C``.
    gravity
        The gravity vector in the base frame (the default is -z, 9.81 units).
    force, torque
        An extra external force at ``C`` and torque, base frame.
    """

    mass: float = 0.0
    com: Vec3 = (0.0, 0.0, 0.0)
    gravity: Vec3 = (0.0, 0.0, -9.81)
    force: Vec3 = (0.0, 0.0, 0.0)
    torque: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        values = [self.mass, *self.com, *self.gravity, *self.force, *self.torque]
        if not all(math.isfinite(float(v)) for v in values):
            raise ValueError(f"load: expected finite numbers, got {self}")
        if self.mass < 0:
            raise ValueError(f"load.mass: expected a mass >= 0, got {self.mass}")

    @property
    def is_zero(self) -> bool:
        """True when the load exerts no wrench at all."""
        weight = self.mass * float(np.linalg.norm(self.gravity))
        return weight == 0.0 and not any(self.force) and not any(self.torque)

    def wrench(self, rotation: FloatArray) -> FloatArray:
        """The external wrench at ``C``, ``(force, torque)``, base frame, shape (..., 6).

        ``rotation`` is ``base_from_platform``, shape (..., 3, 3).
        """
        weight = self.mass * np.asarray(self.gravity, float)
        arm = rotation @ np.asarray(self.com, float)  # (..., 3)
        force = np.broadcast_to(weight + np.asarray(self.force, float), arm.shape)
        torque = np.cross(arm, weight) + np.asarray(self.torque, float)
        return np.concatenate([force, torque], axis=-1)


@dataclass(frozen=True)
class Poses:
    """The sampled poses of every trajectory.

    ``P`` poses, ``L`` legs; base frame.
    """

    centre: FloatArray  # (P, 3)
    platform: FloatArray  # (P, L, 3) R b_i
    rotation: FloatArray  # (P, 3, 3)
    direction: FloatArray  # (P, 3) unit segment direction, 0 for a single pose
    trajectory: NDArray[np.intp]  # (P,)
    segment: NDArray[np.intp]  # (P,)
    lam: FloatArray  # (P,)
    base: FloatArray  # (L, 3) a_i
    samples: int


def poses(problem: Problem, *, samples: int = DEFAULT_SAMPLES) -> Poses:
    """Sample every segment at ``samples`` equally spaced lambdas (ends included).

    Motions that turn (workspaces, reorienting segments) are sampled at the poses of
    :func:`hexdesign.motions.sample_problem` (``min(samples, 6)`` cells along each motion's
    widest parameter): the indices are then worst cases over samples, not bounds.
    """
    if samples < 2:
        raise ValueError(f"samples: expected an integer >= 2, got {samples!r}")
    if problem.turns:
        from hexdesign.motions import sample_problem

        problem = sample_problem(problem, resolution=min(samples, 6))
    n_legs = len(problem.legs)
    base = base_directions(problem).reshape(n_legs, 3)
    b = platform_directions(problem).reshape(n_legs, 3)
    parts: dict[str, list[Any]] = {k: [] for k in ("c", "p", "R", "d", "t", "s", "l")}
    lams = np.linspace(0.0, 1.0, samples)
    for t, traj in enumerate(problem.trajectories):
        rot = matrix_from_euler(problem.euler, traj.orientation)
        m1, m2 = segments(traj)
        for k, (start, end) in enumerate(zip(m1, m2, strict=True)):
            step = end - start
            norm = float(np.linalg.norm(step))
            lam = lams if norm > 0 else np.zeros(1)
            parts["c"].append(start + lam[:, None] * step)
            parts["p"].append(np.broadcast_to(b @ rot.T, (len(lam), n_legs, 3)))
            parts["R"].append(np.broadcast_to(rot, (len(lam), 3, 3)))
            unit = step / norm if norm > 0 else np.zeros(3)
            parts["d"].append(np.broadcast_to(unit, (len(lam), 3)))
            parts["t"].append(np.full(len(lam), t, np.intp))
            parts["s"].append(np.full(len(lam), k, np.intp))
            parts["l"].append(lam)
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    return Poses(
        cat["c"], cat["p"], cat["R"], cat["d"], cat["t"], cat["s"], cat["l"], base, samples
    )


# --------------------------------------------------------------------------- evaluation


def neutral_length(designs: ArrayLike) -> FloatArray:
    """``L = (|R1| + |r1|) / 2`` for each design ``(R1, r1)``, shape (n,).

    The length that divides the Jacobian's moment columns by default: the mean
    of the two radii, so that a design's conditioning compares translations with
    rotations at the robot's own size (``L = r1`` would let a vanishing platform
    score well).

    >>> neutral_length([(30.0, 10.0)])
    array([20.])
    """
    x = np.asarray(designs, float).reshape(-1, 2)
    return np.asarray((np.abs(x[:, 0]) + np.abs(x[:, 1])) / 2.0)


def _options(
    problem: Problem,
    sensor_error: ArrayLike,
    actuator_speed: ArrayLike,
    characteristic_length: float | None,
) -> tuple[FloatArray, FloatArray]:
    n_legs = len(problem.legs)
    if n_legs != 6:
        from hexdesign.check.singularity import require_six_legs

        require_six_legs(problem, "performance indices")
    e = np.broadcast_to(np.asarray(sensor_error, float), (n_legs,)).copy()
    v = np.broadcast_to(np.asarray(actuator_speed, float), (n_legs,)).copy()
    if not (np.all(np.isfinite(e)) and np.all(e >= 0)):
        raise ValueError(f"sensor_error: expected numbers >= 0, got {sensor_error!r}")
    if not (np.all(np.isfinite(v)) and np.all(v > 0)):
        raise ValueError(f"actuator_speed: expected numbers > 0, got {actuator_speed!r}")
    if characteristic_length is not None and not (
        math.isfinite(characteristic_length) and characteristic_length > 0
    ):
        raise ValueError(
            f"characteristic_length: expected a length > 0, got {characteristic_length!r}"
        )
    return e, v


def evaluate(
    problem: Problem,
    designs: ArrayLike,
    *,
    load: Load | None = None,
    sensor_error: ArrayLike = 1.0,
    actuator_speed: ArrayLike = 1.0,
    characteristic_length: float | None = None,
    samples: int = DEFAULT_SAMPLES,
    pose_set: Poses | None = None,
    keys: tuple[str, ...] | None = None,
) -> dict[str, FloatArray]:
    """Every index at every sampled pose, for ``n`` designs.

    Parameters
    ----------
    problem
        A 6-legged robot and its trajectories.
    designs
        Shape (n, 2): rows ``(R1, r1)``.
    load
        For ``force``; no load gives forces 0.
    sensor_error
        ``e``: the bound on each leg's length error (scalar or one per leg).
    actuator_speed
        ``v``: each actuator's top speed (scalar or one per leg).
    characteristic_length
        ``L`` for ``dexterity``; default each design's neutral length
        ``(R1 + r1) / 2`` (:func:`neutral_length`).
    samples
        Lambdas per segment.
    pose_set
        Precomputed :func:`poses` (then ``samples`` is ignored).
    keys
        The indices to compute (default all).

    Returns
    -------
    dict of str to ndarray (n, P)
        ``dexterity``, ``accuracy`` (position), ``accuracy_orientation``,
        ``accuracy_axis``, ``force`` and ``velocity`` (``inf`` at single poses,
        which have no direction); ``inf`` where the Jacobian is singular
        (``|det J|`` below 1e-12 of the product of its row norms).
    """
    e, v = _options(problem, sensor_error, actuator_speed, characteristic_length)
    ps = pose_set if pose_set is not None else poses(problem, samples=samples)
    x = np.asarray(designs, float).reshape(-1, 2)
    n, P = len(x), len(ps.centre)
    per = max(1, _CHUNK // max(P, 1))
    load = load or Load()
    wrench = load.wrench(ps.rotation)  # (P, 6)
    signs = np.array(list(itertools.product((1.0, -1.0), repeat=len(e) - 1)))
    signs = np.concatenate([np.ones((len(signs), 1)), signs], axis=1) * e  # (32, 6)
    wanted = _KEYS if keys is None else tuple(keys)
    for key in wanted:
        if key not in _KEYS:
            raise ValueError(f"keys: expected names among {_KEYS}, got {key!r}")
    out = {k: np.empty((n, P)) for k in wanted}
    for a in range(0, n, per):
        chunk = x[a : a + per]
        found = _evaluate_chunk(ps, chunk, wrench, signs, e, v, characteristic_length, wanted)
        for key, value in found:
            out[key][a : a + per] = value
    return out


_KEYS = ("dexterity", "accuracy", "accuracy_orientation", "accuracy_axis", "force", "velocity")


def _evaluate_chunk(
    ps: Poses,
    x: FloatArray,
    wrench: FloatArray,
    signs: FloatArray,
    e: FloatArray,
    v: FloatArray,
    length: float | None,
    keys: tuple[str, ...],
) -> list[tuple[str, FloatArray]]:
    R1 = x[:, 0][:, None, None, None]
    r1 = x[:, 1][:, None, None, None]
    arm = r1 * ps.platform[None]  # (n, P, L, 3)
    s = ps.centre[None, :, None, :] + arm - R1 * ps.base[None, None]
    rho = np.sqrt(np.sum(s * s, axis=-1))  # (n, P, L)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = s / rho[..., None]
    u = np.where(np.isfinite(u), u, 0.0)
    out: list[tuple[str, FloatArray]] = []
    if "velocity" in keys:
        along = np.abs(np.sum(u * ps.direction[None, :, None, :], axis=-1))  # (n, P, L)
        with np.errstate(divide="ignore"):
            speed = np.min(v / along, axis=-1)
        moving = np.any(ps.direction != 0.0, axis=-1)[None]
        out.append(("velocity", np.where(moving, speed, np.inf)))
    moment = np.cross(arm, u)
    if "dexterity" in keys:
        # The moment columns divided by L (default the neutral length (R1 + r1) / 2,
        # which, unlike r1, does not let a vanishing platform score well).
        lengths = neutral_length(x) if length is None else np.full(len(x), float(length))
        degenerate = ~(lengths > 0.0)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            scaled = np.concatenate(
                [u, moment / np.where(degenerate, 1.0, lengths[:, None])[..., None, None]],
                axis=-1,
            )
        sv = np.linalg.svd(scaled, compute_uv=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            kappa = sv[..., 0] / sv[..., -1]
        flat = (sv[..., -1] <= _SINGULAR_RATIO * sv[..., 0]) | degenerate
        out.append(("dexterity", np.where(flat, np.inf, kappa)))
    if not {"accuracy", "accuracy_orientation", "accuracy_axis", "force"} & set(keys):
        return out
    jac = np.concatenate([u, moment], axis=-1)  # (n, P, 6, 6)
    # Singular where |det J| is negligible against Hadamard's bound (prod of row norms).
    hadamard = np.prod(np.sqrt(np.sum(jac * jac, axis=-1)), axis=-1)
    singular = np.abs(np.linalg.det(jac)) <= _SINGULAR_RATIO * hadamard
    jinv = np.linalg.inv(np.where(singular[..., None, None], np.eye(6), jac))
    with np.errstate(invalid="ignore", over="ignore"):
        if "accuracy" in keys:
            pos = np.max(np.linalg.norm(jinv[..., :3, :] @ signs.T, axis=-2), axis=-1)
            out.append(("accuracy", np.where(singular, np.inf, pos)))
        if "accuracy_orientation" in keys:
            ori = np.max(np.linalg.norm(jinv[..., 3:, :] @ signs.T, axis=-2), axis=-1)
            out.append(("accuracy_orientation", np.where(singular, np.inf, ori)))
        if "accuracy_axis" in keys:
            axis = np.max(np.abs(jinv[..., :3, :]) @ e, axis=-1)
            out.append(("accuracy_axis", np.where(singular, np.inf, axis)))
        if "force" in keys:
            tau = -np.einsum("npji,pj->npi", jinv, wrench)  # tau = -J^-T w
            out.append(("force", np.where(singular, np.inf, np.max(np.abs(tau), axis=-1))))
    return out


def condition_bounds(
    problem: Problem,
    centres: ArrayLike,
    half_sides: ArrayLike,
    *,
    characteristic_length: float | None = None,
    samples: int = DEFAULT_SAMPLES,
    pose_set: Poses | None = None,
) -> tuple[FloatArray, FloatArray]:
    r"""Certified bounds on ``dexterity`` over every design of each box: (lower, upper), (n,) each.

    The box ``k`` is ``centres[k] +- half_sides[k]`` in the (R1, r1) plane; the
    bound holds at every design of it, at the sampled poses (the same poses as
    :func:`criterion_values` with the same ``samples``: a bound on that sampled
    worst condition number, not on the continuous one). At each pose, with
    ``J_L(x) = [u_i, k (q_i x u_i)]`` (``q_i = R b_i``, ``k = r1 / L``) and
    ``d`` the box's half-diagonal, every row moves by at most

    * ``|du_i| <= 2 sin(theta / 2)`` with ``sin theta = |ds_i| / rho_i``,
      ``|ds_i| <= d sqrt(lambda_max([[|a_i|^2, -a_i.q_i], [-a_i.q_i, |q_i|^2]]))``
      (``s_i = C + r1 q_i - R1 a_i``);
    * ``|d(k q_i x u_i)| <= |dk| |q_i| + |k| |q_i| |du_i|``, ``k``'s range over
      the box from its corners (``k`` is monotonic in ``r1`` and in ``|R1|``);

    so ``||J_L(x) - J_L(x0)||_2 <= delta``, the Frobenius norm of those bounds, and
    by Weyl's inequality the condition number at ``x`` is at most
    ``(sigma_max + delta) / (sigma_min - delta)`` of ``J_L(x0)`` (``inf`` where
    that does not bound it: ``sigma_min <= delta``, or ``L`` reaches 0) and at
    least ``(sigma_max - delta) / (sigma_min + delta)``; the worst case over the
    poses is at most the largest upper bound and at least the largest lower bound.
    The singular values come from the eigenvalues of ``J_L^T J_L``, widened by
    1e-12 of the largest against their rounding.

    Parameters
    ----------
    problem
        A 6-legged robot and its trajectories.
    centres, half_sides
        Shape (n, 2) each: the boxes' centres and half-sides, length units.
    characteristic_length
        ``L``; default each design's neutral length (:func:`neutral_length`).
    samples, pose_set
        As :func:`evaluate`.

    Examples
    --------
    >>> import hexdesign
    >>> problem = hexdesign.example_problem("demo")
    >>> kappa = criterion_values(problem, [(340.0, 220.0)], "dexterity", samples=9)[0]
    >>> low, high = condition_bounds(problem, [(340.0, 220.0)], [(1.0, 1.0)], samples=9)
    >>> bool(0.9 * kappa < low[0] <= kappa <= high[0] < 1.1 * kappa)
    True
    """
    ps = pose_set if pose_set is not None else poses(problem, samples=samples)
    x = np.asarray(centres, float).reshape(-1, 2)
    h = np.abs(np.asarray(half_sides, float).reshape(-1, 2))
    n = len(x)
    if n == 0 or len(ps.centre) == 0:
        return np.ones(n), np.ones(n) if len(ps.centre) == 0 else np.full(n, np.inf)
    k0, dk, ok = _moment_scale_range(x, h, characteristic_length)
    u, mom, rho = _leg_rows(ps, x)
    jac = np.concatenate([u, k0[:, None, None, None] * mom], axis=-1)
    eig = np.linalg.eigvalsh(np.swapaxes(jac, -1, -2) @ jac)  # (n, P, 6), ascending
    top = eig[..., -1]
    smax = np.sqrt(top * (1.0 + 1e-12))
    smin = np.sqrt(np.maximum(eig[..., 0] - 1e-12 * top, 0.0))
    smin_hi = np.sqrt(np.maximum(eig[..., 0] + 1e-12 * top, 0.0))
    smax_lo = np.sqrt(top * (1.0 - 1e-12))
    du, qn, delta = _row_changes(ps, h, rho, k0, dk)
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = np.where(smin > delta, (smax + delta) / (smin - delta), np.inf)
        lower = np.maximum(smax_lo - delta, 0.0) / (smin_hi + delta)
    lower = np.maximum(lower, _small_moment_bound(u, mom, du, qn, np.abs(k0) + dk))
    high = np.max(upper, axis=-1)
    low = np.max(np.where(np.isnan(lower), 1.0, lower), axis=-1)  # inf: singular throughout
    high = np.where(ok & np.isfinite(high), high, np.inf)
    return np.asarray(np.where(ok, np.maximum(low, 1.0), 1.0)), np.asarray(high)


def _leg_rows(ps: Poses, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``u_i``, ``q_i x u_i`` (n, P, L, 3) and ``rho_i`` (n, P, L) at the designs ``x`` (n, 2)."""
    q, a = ps.platform, ps.base  # (P, L, 3), (L, 3)
    s = (
        ps.centre[None, :, None, :]
        + x[:, 1, None, None, None] * q[None]
        - x[:, 0, None, None, None] * a[None, None]
    )
    rho = np.sqrt(np.sum(s * s, axis=-1))  # (n, P, L)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = s / rho[..., None]
    u = np.where(np.isfinite(u), u, 0.0)
    # (n, P, L, 3): the moment block M, rows q_i x u_i (np.cross's own products)
    mom = np.empty_like(u)
    for c, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        mom[..., c] = q[None, ..., i] * u[..., j] - q[None, ..., j] * u[..., i]
    return u, mom, rho


def _row_changes(
    ps: Poses, h: FloatArray, rho: FloatArray, k0: FloatArray, dk: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """How far the rows of ``J_L`` move over the boxes of half-sides ``h``.

    ``|du_i|`` (n, P, L), ``|q_i|`` (1, P, L) and ``delta`` (n, P), the bound on
    ``||J_L(x) - J_L(x0)||_2`` (see :func:`condition_bounds`).
    """
    reach, qn = _row_scales(ps)
    d = np.hypot(h[:, 0], h[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = d[:, None, None] * reach[None] / rho  # sin theta
        du = np.where(
            ratio < 1.0,
            ratio * np.sqrt(2.0 / (1.0 + np.sqrt(np.maximum(1.0 - ratio * ratio, 0.0)))),
            2.0,
        )
    qn = qn[None]
    dw = dk[:, None, None] * qn + np.abs(k0)[:, None, None] * qn * du
    delta = np.sqrt(np.sum(du * du + dw * dw, axis=-1))  # (n, P)
    return du, qn, delta


def _row_scales(ps: Poses) -> tuple[FloatArray, FloatArray]:
    """``sqrt(lambda_max)`` of the Gram matrix of ``(a_i, q_i)`` and ``|q_i|``, (P, L) each:
    ``|ds_i| <= d sqrt(lambda_max)`` over a box of half-diagonal ``d``."""
    q, a = ps.platform, ps.base
    aa = np.sum(a * a, axis=-1)[None]  # (1, L)
    qq = np.sum(q * q, axis=-1)  # (P, L)
    aq = np.sum(a[None] * q, axis=-1)
    lam = (aa + qq) / 2.0 + np.sqrt(((aa - qq) / 2.0) ** 2 + aq * aq)
    return np.sqrt(lam), np.sqrt(qq)


def condition_classes(
    problem: Problem,
    centres: ArrayLike,
    half_sides: ArrayLike,
    max_condition: float,
    *,
    characteristic_length: float | None = None,
    samples: int = DEFAULT_SAMPLES,
    pose_set: Poses | None = None,
    margin: float = 1e-9,
) -> NDArray[np.int8]:
    """Which boxes are certainly well or badly conditioned: 1, -1 or 0 (undecided), (n,).

    The decision of :func:`condition_bounds` against ``max_condition``, without its
    eigenvalues: 1 where its upper bound is at most ``max_condition * (1 - margin)``
    (every design of the box has a sampled worst condition number at most that),
    -1 where its lower bound is at least ``max_condition * (1 + margin)`` (every
    design of the box is worse), 0 otherwise. The bounds are the same (Weyl's
    inequality and the moment block's), each compared with the threshold by a
    positive-definiteness test of ``J_L^T J_L - t^2 I`` (an ``LDL^T``
    factorisation, box by box and pose by pose in the compiled kernel of
    :mod:`hexdesign.design.kernels` once it is loaded (:mod:`hexdesign.design.compiled`:
    studies load it); otherwise, and for the boxes it leaves, where a value is not
    finite or ``sigma_max``'s certificate fails, by the same tests vectorised
    with numpy), with
    ``sigma_max`` from a few power iterations whose upper bound is certified the
    same way (an eigenvalue decomposition where that fails). The tests are widened
    by 1e-12 of ``sigma_max^2`` against rounding, as the eigenvalues are. The
    upper bound of ``sigma_max`` is up to 1 % above it, so a box whose bound is
    within about 1 % of the threshold can be left undecided where
    :func:`condition_bounds` decides it: a decision is never wrong, only
    sometimes missing.

    Parameters are those of :func:`condition_bounds`; ``max_condition`` >= 1.

    Examples
    --------
    >>> import hexdesign
    >>> problem = hexdesign.example_problem("demo")
    >>> kappa = criterion_values(problem, [(340.0, 220.0)], "dexterity", samples=9)[0]
    >>> def decide(kmax):
    ...     return int(condition_classes(problem, [(340.0, 220.0)], [(1.0, 1.0)], kmax, samples=9)[0])
    >>> decide(1.2 * kappa), decide(0.8 * kappa), decide(kappa)
    (1, -1, 0)
    """
    if not (max_condition >= 1.0):
        raise ValueError(f"max_condition: expected a number >= 1, got {max_condition!r}")
    ps = pose_set if pose_set is not None else poses(problem, samples=samples)
    x = np.asarray(centres, float).reshape(-1, 2)
    h = np.abs(np.asarray(half_sides, float).reshape(-1, 2))
    n, n_poses = len(x), len(ps.centre)
    good_at, bad_at = max_condition * (1.0 - margin), max_condition * (1.0 + margin)
    length = characteristic_length
    if n == 0 or n_poses == 0:  # no pose: a condition number of 1 (condition_bounds)
        value = 1 if 1.0 <= good_at else (-1 if 1.0 >= bad_at else 0)
        return np.full(n, value if n_poses == 0 else 0, np.int8)
    per = max(1, _CLASS_BLOCK // n_poses)  # boxes per block of the numpy path
    # The moment block's bound is asked of every box of a block of the numpy path
    # that has a box of some size (at a point, Weyl's bounds are the condition number).
    sized = np.repeat(np.add.reduceat(h.any(axis=1), np.arange(0, n, per)) > 0, per)[:n]
    if not compiled.active():  # numpy alone (the kernels are loaded for studies)
        return np.concatenate(
            [
                _condition_classes(
                    ps, x[a : a + per], h[a : a + per], sized[a : a + per], good_at, bad_at, length
                )
                for a in range(0, n, per)
            ]
        )
    from hexdesign.design.kernels import condition_box_classes

    k0, dk, ok = _moment_scale_range(x, h, length)
    reach, qn = _row_scales(ps)
    c = np.ascontiguousarray
    classes, left = condition_box_classes(
        c(ps.centre, float),
        c(ps.platform, float),
        c(ps.base, float),
        c(x),
        c(k0),
        c(dk),
        np.hypot(h[:, 0], h[:, 1]),
        c(reach),
        c(qn),
        c(ok),
        c(sized),
        float(good_at),
        float(bad_at),
    )
    if left.any():  # a failed certificate of sigma_max, or values that are not finite
        where = np.flatnonzero(left)
        for a in range(0, len(where), per):
            part = where[a : a + per]
            classes[part] = _condition_classes(
                ps, x[part], h[part], sized[part], good_at, bad_at, length
            )
    return classes


#: Boxes x poses per block of :func:`condition_classes`'s numpy path.
_CLASS_BLOCK = 1024


def _condition_classes(
    ps: Poses,
    x: FloatArray,
    h: FloatArray,
    sized: NDArray[np.bool_],
    good_at: float,
    bad_at: float,
    length: float | None,
) -> NDArray[np.int8]:
    """:func:`condition_classes` with numpy, for the boxes the kernel leaves to it
    (``sized``: where the moment block's bound is asked)."""
    n, n_poses = len(x), len(ps.centre)
    k0, dk, ok = _moment_scale_range(x, h, length)
    u, mom, rho = _leg_rows(ps, x)
    du, qn, delta = _row_changes(ps, h, rho, k0, dk)
    shape = (n, n_poses)
    flat = n * n_poses
    jac = np.concatenate([u, k0[:, None, None, None] * mom], axis=-1).reshape(flat, -1, 6)
    stack = _grams(jac)  # (N, 6, 6): J_L^T J_L per box and pose
    gram = _columns(stack)
    delta = delta.reshape(flat)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # One factorisation pass for the three tests: the certificate of sigma_max's
        # bound (high I - G, see _top_candidates) and the Weyl tests computed with that
        # bound; where the certificate fails (rare), the tests are redone below with
        # the eigenvalue decomposition's bounds.
        top_lo, top_hi, candidate, finite_trace = _top_candidates(stack)
        good_shift, bad_shift, bad_possible = _weyl_shifts(top_lo, top_hi, delta, good_at, bad_at)
        tests = _positive_definite(
            np.concatenate([-gram, gram, gram], axis=-1),
            np.concatenate([-candidate, good_shift, bad_shift]),
        )
        sure, good, bad = tests[:flat], tests[flat : 2 * flat], tests[2 * flat :]
        bad = bad_possible & ~bad
        redo = ~sure & finite_trace
        if redo.any():
            top = np.linalg.eigvalsh(stack[redo])[:, -1]
            top_hi[redo] = top * (1.0 + 1e-12)
            top_lo[redo] = np.minimum(top_lo[redo], top)
            g_shift, b_shift, b_possible = _weyl_shifts(
                top_lo[redo], top_hi[redo], delta[redo], good_at, bad_at
            )
            sub = gram[..., redo]
            good[redo] = _positive_definite(sub, g_shift)
            bad[redo] = b_possible & ~_positive_definite(sub, b_shift)
    if sized.any():
        small = _small_moment_bad(stack, mom, du, qn, np.abs(k0) + dk, bad_at)
        bad |= small & np.repeat(sized, n_poses)
    good_box = ok & np.all(good.reshape(shape), axis=1)
    bad_box = ok & np.any(bad.reshape(shape), axis=1)
    return np.where(good_box, 1, np.where(bad_box, -1, 0)).astype(np.int8)


def _small_moment_bad(
    stack: FloatArray,
    mom: FloatArray,
    du: FloatArray,
    qn: FloatArray,
    kbig: FloatArray,
    bad_at: float,
) -> NDArray[np.bool_]:
    """Where :func:`_small_moment_bound` is at least ``bad_at``, per box and pose (N,).

    Only worth asking of boxes: at a point (no size) Weyl's bounds are the
    condition number itself, and this one is never above it.
    """
    flat, n_poses = len(stack), mom.shape[1]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # kappa >= top / (kbig (sigma_3(M) + |dM|)) with top = sigma_max(U) - |dU|.
        d_u = np.sqrt(np.sum(du * du, axis=-1)).reshape(flat)
        d_m = np.sqrt(np.sum((qn * du) ** 2, axis=-1)).reshape(flat)
        top = np.sqrt(_rayleigh_top(stack[:, :3, :3]) * (1.0 - 1e-12)) - d_u
        mgram = _columns(_grams(mom.reshape(flat, -1, 3)))
        k = np.repeat(kbig, n_poses)
        t = top / (k * bad_at) - d_m
        trace = mgram[0, 0] + mgram[1, 1] + mgram[2, 2]
        finite = np.isfinite(t) & np.isfinite(trace)
        small = finite & (t > 0.0) & ~_positive_definite(mgram, t * t - 1e-12 * trace)
        return np.asarray((top > 0.0) & ((k == 0.0) | small))


def _grams(rows: FloatArray) -> FloatArray:
    """``A^T A`` of each of N matrices ``A`` (N, m, k), shape (N, k, k)."""
    return np.ascontiguousarray(np.swapaxes(rows, -1, -2)) @ rows


def _positive_definite(gram: FloatArray, shift: FloatArray) -> NDArray[np.bool_]:
    """Whether ``gram - shift I`` is positive definite, for each of N symmetric matrices.

    ``gram`` is (k, k, N), ``shift`` (N,). An ``LDL^T`` factorisation without
    pivoting (Cholesky's, without the square roots), vectorised over the N
    matrices: positive definite iff every pivot is positive. In floating point a
    success means positive definite up to about ``k^2`` units of rounding of the
    largest entry, and so does a failure the other way; callers widen the shift by
    more than that. NaN entries fail.
    """
    k = gram.shape[0]
    rows = [[gram[i, j] - shift if i == j else gram[i, j] for j in range(i + 1)] for i in range(k)]
    ok = np.ones(gram.shape[-1], bool)
    for j in range(k):
        pivot = rows[j][j]
        ok &= pivot > 0.0
        if j + 1 == k:
            break
        inverse = 1.0 / np.where(pivot > 0.0, pivot, 1.0)
        for i in range(j + 1, k):
            factor = rows[i][j] * inverse
            for c in range(j + 1, i + 1):
                rows[i][c] = rows[i][c] - factor * rows[c][j]
    return ok


def _top_candidates(
    stack: FloatArray, *, slack: float = 1e-2
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
    """Bounds on the largest eigenvalue of each of N symmetric PSD matrices, before their
    certificate: ``(low, high, candidate, finite)``.

    ``stack`` is (N, k, k). ``low`` is the Rayleigh quotient of ``G^24 e_j``
    (``G^8`` by squaring, scaled by its trace; ``j`` the largest diagonal entry of
    ``G^8``); ``candidate`` is ``low (1 + slack)``, the bound to certify (``high I - G``
    positive definite with ``high = candidate``); ``high`` is ``candidate``
    widened by 1e-12 (infinite where the trace is not finite, ``low`` 0 there);
    ``finite`` is where the trace is finite. Where the certificate fails, the
    caller replaces ``high`` and ``low`` by the eigenvalue decomposition's.
    """
    trace = np.trace(stack, axis1=1, axis2=2)
    power = stack / np.where(trace > 0.0, trace, 1.0)[:, None, None]
    for _ in range(3):
        power = power @ power
    # The column of G^8 of largest diagonal: its Rayleigh quotient under G^8 is at
    # least lambda_max^8 / k, so the iterations start well inside the top eigenspace.
    diagonal = np.diagonal(power, axis1=1, axis2=2)
    v = power[np.arange(len(power)), :, np.argmax(diagonal, axis=1)]
    for _ in range(2):
        v = np.einsum("nij,nj->ni", power, v)
        norm = np.sqrt(np.sum(v * v, axis=-1))
        v = v / np.where(norm > 0.0, norm, 1.0)[:, None]
    w = np.einsum("nij,nj->ni", stack, v)
    low = np.sum(v * w, axis=-1) / np.maximum(np.sum(v * v, axis=-1), 1e-300)
    low = np.maximum(low, 0.0)
    candidate = low * (1.0 + slack)
    high = candidate * (1.0 + 1e-12)
    finite = np.isfinite(trace)
    high[~finite] = np.inf
    low[~finite] = 0.0
    return low, high, candidate, finite


def _weyl_shifts(
    top_lo: FloatArray, top_hi: FloatArray, delta: FloatArray, good_at: float, bad_at: float
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """The shifts of :func:`_condition_classes`'s two tests of ``J_L^T J_L``, and where the
    second can decide.

    Weyl: ``kappa <= (smax + delta) / (smin - delta) <= good_at`` where
    ``smin >= t`` with ``t = delta + (smax_hi + delta) / good_at`` (good where
    ``gram - (t^2 + 1e-12 top_hi) I`` is positive definite); ``kappa >= (smax -
    delta) / (smin + delta) >= bad_at`` where ``smin <= t`` with ``t = (smax_lo -
    delta) / bad_at - delta`` (bad where that ``t`` is finite and positive and
    ``gram - (t^2 - 1e-12 top_hi) I`` is not positive definite).
    """
    t = delta + (np.sqrt(top_hi) + delta) / good_at
    good_shift = t * t + 1e-12 * top_hi
    t = (np.sqrt(top_lo * (1.0 - 1e-12)) - delta) / bad_at - delta
    possible = np.isfinite(t) & np.isfinite(top_hi) & (t > 0.0)
    return good_shift, t * t - 1e-12 * top_hi, possible


def _rayleigh_top(stack: FloatArray, iterations: int = 1) -> FloatArray:
    """A lower bound on the largest eigenvalue of each of N symmetric PSD matrices (N, k, k).

    The Rayleigh quotient of ``G^iterations e_j``, ``j`` the largest diagonal entry
    (any Rayleigh quotient is at most the largest eigenvalue).
    """
    diagonal = np.diagonal(stack, axis1=1, axis2=2)
    v = stack[np.arange(len(stack)), :, np.argmax(diagonal, axis=1)]
    for _ in range(iterations):
        norm = np.sqrt(np.sum(v * v, axis=-1))
        v = v / np.where(norm > 0.0, norm, 1.0)[:, None]
        w = np.einsum("nij,nj->ni", stack, v)
        v, w = w, v
    # v = G w with w of norm 1 (or 0)
    return np.maximum(np.sum(v * w, axis=-1) / np.maximum(np.sum(w * w, axis=-1), 1e-300), 0.0)


def _columns(stack: FloatArray) -> FloatArray:
    """(N, k, k) as a contiguous (k, k, N) array (one entry of every matrix per row)."""
    return np.ascontiguousarray(np.moveaxis(stack, 0, -1))


def _small_moment_bound(
    u: FloatArray, mom: FloatArray, du: FloatArray, qn: FloatArray, kbig: FloatArray
) -> FloatArray:
    """A lower bound on the condition number over each box, at each pose, shape (n, P).

    With ``U`` and ``M`` the direction and moment blocks (``J_L = [U, k M]``):
    ``sigma_min(J_L(x)) <= |k(x)| |M(x) v|`` for ``v`` the last right singular
    vector of ``M`` at the centre, at most ``kbig (sigma_3(M) + |dM|)``, and
    ``sigma_max(J_L(x)) >= sigma_max(U(x)) >= sigma_max(U) - |dU|``. Sharp where
    ``k = r1 / L`` is small (near ``r1 = 0``), where Weyl's bound on the whole
    matrix is not.
    """
    ug = np.linalg.eigvalsh(np.swapaxes(u, -1, -2) @ u)  # (n, P, 3)
    mg = np.linalg.eigvalsh(np.swapaxes(mom, -1, -2) @ mom)
    d_u = np.sqrt(np.sum(du * du, axis=-1))
    d_m = np.sqrt(np.sum((qn * du) ** 2, axis=-1))
    top = np.sqrt(ug[..., -1] * (1.0 - 1e-12)) - d_u
    low = np.sqrt(np.maximum(mg[..., 0] + 1e-12 * mg[..., -1], 0.0)) + d_m
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(top > 0.0, top / (kbig[:, None] * low), 0.0)
    return np.asarray(np.where(np.isnan(out), 0.0, out))


def _moment_scale_range(
    x: FloatArray, h: FloatArray, length: float | None
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """``k = r1 / L`` at the boxes' centres, its largest change over them, and where ``L > 0``."""
    n = len(x)
    # k = r1 / L over each box: with L = (|R1| + |r1|) / 2, k increases with r1 and
    # is monotonic in |R1|, so its range is that of the corners r1 in {lo, hi},
    # |R1| in {smallest, largest} over the box; with a fixed L, that of r1.
    lo, hi = x - h, x + h
    mag_lo = np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    mag_hi = np.maximum(np.abs(lo), np.abs(hi))
    with np.errstate(divide="ignore", invalid="ignore"):
        if length is None:
            k0 = x[:, 1] / neutral_length(x)
            ends = np.stack(
                [
                    2.0 * y / (m + np.abs(y))
                    for y in (lo[:, 1], hi[:, 1])
                    for m in (mag_lo[:, 0], mag_hi[:, 0])
                ]
            )
            ok = mag_lo.sum(axis=1) > 0.0
        else:
            k0 = x[:, 1] / length
            ends = np.stack([lo[:, 1], hi[:, 1]]) / length
            ok = np.ones(n, bool)
    dk = np.maximum(np.max(ends, axis=0) - k0, k0 - np.min(ends, axis=0))  # (n,)
    return k0, dk, ok


def criterion_values(
    problem: Problem,
    designs: ArrayLike,
    criterion: str,
    *,
    load: Load | None = None,
    sensor_error: ArrayLike = 1.0,
    actuator_speed: ArrayLike = 1.0,
    characteristic_length: float | None = None,
    samples: int = DEFAULT_SAMPLES,
    pose_set: Poses | None = None,
) -> FloatArray:
    """The worst case of ``criterion`` over the sampled poses, for each design, shape (n,).

    Worst is the largest for the minimised criteria and the smallest for
    ``velocity``. ``velocity`` is ``inf`` when the problem has no segment of
    positive length.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion: expected one of {tuple(CRITERIA)}, got {criterion!r}")
    values = evaluate(
        problem,
        designs,
        load=load,
        sensor_error=sensor_error,
        actuator_speed=actuator_speed,
        characteristic_length=characteristic_length,
        samples=samples,
        pose_set=pose_set,
        keys=(criterion,),
    )[criterion]
    if CRITERIA[criterion][0] == "max":
        return np.asarray(np.min(values, axis=-1))
    return np.asarray(np.max(values, axis=-1))


# --------------------------------------------------------------------------- one design


@dataclass(frozen=True)
class IndexValue:
    """The worst value of one index and where it is reached."""

    value: float
    trajectory: int
    segment: int
    lam: float
    point: Vec3

    def to_dict(self) -> dict[str, Any]:
        return {
            "value": self.value if math.isfinite(self.value) else None,
            "trajectory": self.trajectory,
            "segment": self.segment,
            "lambda": self.lam,
            "point": list(self.point),
        }


@dataclass(frozen=True)
class Indices:
    """The performance indices of one design, worst cases over sampled trajectories.

    Attributes
    ----------
    R1, r1
        The design.
    dexterity, accuracy, accuracy_orientation, accuracy_axis, force, velocity
        See the module notes; each an :class:`IndexValue`. ``velocity`` is None
        when no trajectory has a segment of positive length.
    characteristic_length
        ``L`` used for ``dexterity``.
    sensor_error, actuator_speed, load
        The inputs of ``accuracy``, ``velocity`` and ``force``.
    samples
        Lambdas per segment; ``sampled`` is True: worst cases are not certified.
    """

    R1: float
    r1: float
    dexterity: IndexValue
    accuracy: IndexValue
    accuracy_orientation: IndexValue
    accuracy_axis: IndexValue
    force: IndexValue
    velocity: IndexValue | None
    characteristic_length: float
    sensor_error: tuple[float, ...]
    actuator_speed: tuple[float, ...]
    load: Load = field(default_factory=Load)
    samples: int = DEFAULT_SAMPLES
    sampled: bool = True

    def value(self, criterion: str) -> float:
        """The value of one criterion (``velocity``: ``inf`` when it is None)."""
        if criterion not in CRITERIA:
            raise ValueError(f"criterion: expected one of {tuple(CRITERIA)}, got {criterion!r}")
        index = getattr(self, criterion)
        return math.inf if index is None else float(index.value)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (non-finite values as None)."""
        out: dict[str, Any] = {"R1": self.R1, "r1": self.r1}
        for key in _KEYS:
            index = getattr(self, key)
            out[key] = None if index is None else index.to_dict()
        out["units"] = {
            "dexterity": "1 (condition number)",
            "accuracy": "length",
            "accuracy_orientation": "rad",
            "accuracy_axis": "length",
            "force": "force (mass x gravity units)",
            "velocity": "length / time",
        }
        out["characteristic_length"] = self.characteristic_length
        out["sensor_error"] = list(self.sensor_error)
        out["actuator_speed"] = list(self.actuator_speed)
        out["load"] = {
            "mass": self.load.mass,
            "com": list(self.load.com),
            "gravity": list(self.load.gravity),
            "force": list(self.load.force),
            "torque": list(self.load.torque),
        }
        out["sampled"] = self.sampled
        out["samples"] = self.samples
        return out


def performance(
    problem: Problem,
    R1: float,
    r1: float,
    *,
    load: Load | None = None,
    sensor_error: ArrayLike = 1.0,
    actuator_speed: ArrayLike = 1.0,
    characteristic_length: float | None = None,
    samples: int = DEFAULT_SAMPLES,
) -> Indices:
    """Every performance index of one design, worst case over the sampled trajectories.

    Parameters are those of :func:`evaluate`. Returns an :class:`Indices`.
    """
    ps = poses(problem, samples=samples)
    load = load or Load()
    values = evaluate(
        problem,
        [(R1, r1)],
        load=load,
        sensor_error=sensor_error,
        actuator_speed=actuator_speed,
        characteristic_length=characteristic_length,
        pose_set=ps,
    )
    e, v = _options(problem, sensor_error, actuator_speed, characteristic_length)

    def worst(key: str, largest: bool = True) -> IndexValue:
        row = values[key][0]
        j = int(np.argmax(row) if largest else np.argmin(row))
        point = tuple(float(c) for c in ps.centre[j])
        return IndexValue(
            float(row[j]),
            int(ps.trajectory[j]),
            int(ps.segment[j]),
            float(ps.lam[j]),
            point,  # type: ignore[arg-type]
        )

    moving = bool(np.any(ps.direction != 0.0))
    return Indices(
        R1=float(R1),
        r1=float(r1),
        dexterity=worst("dexterity"),
        accuracy=worst("accuracy"),
        accuracy_orientation=worst("accuracy_orientation"),
        accuracy_axis=worst("accuracy_axis"),
        force=worst("force"),
        velocity=worst("velocity", largest=False) if moving else None,
        characteristic_length=float(characteristic_length or neutral_length([(R1, r1)])[0]),
        sensor_error=tuple(float(c) for c in e),
        actuator_speed=tuple(float(c) for c in v),
        load=load,
        samples=samples,
    )
