r"""Exact verification of given designs: Merlet's "trajectory verification".

This module answers, for one design ``(R1, r1)`` or many, the question the
allowable regions answer for all of them at once: does the robot follow every
trajectory without breaking a constraint? It is written from the 3-D geometry
alone, independently of :mod:`hexdesign.regions`, so that each can check the other.

On segment ``k`` of a trajectory the platform centre is
``C(lambda) = M1 + lambda (M2 - M1)``, ``lambda`` in [0, 1], and the leg vector of
leg ``i`` (base frame) is affine in ``lambda``:

.. math:: v(\lambda) = C(\lambda) + r_1 R b_i - R_1 a_i = v_0 + \lambda d,
          \qquad d = M_2 - M_1,

so ``rho(lambda)^2 = |v_0|^2 + 2 lambda v_0.d + lambda^2 |d|^2`` is a convex
quadratic. Its maximum over the segment is at an end, its minimum at
``clamp(-(v_0.d) / |d|^2, 0, 1)``, and the parts of the segment where a length
limit is broken are found by solving the quadratic: everything is closed form,
nothing is sampled.

The result is a :class:`Verdict`: a list of :class:`CheckItem`, one per constraint,
leg (or pair of legs) and segment, each with its worst value, where it occurs, its
margin (``>= 0`` means satisfied; a design exactly on a limit is valid) and the
``lambda`` intervals where it fails. A failing verdict is falsy and carries its
reasons.

Constraint kinds are checked by the functions in ``CHECKERS``; each turns the
designs into a batch of items with numpy, over designs, legs and segments at once.
The kinds are ``"length"`` (here), ``"joints"`` (``_check_joints``),
``"interference"`` (``_check_interference``) and the opt-in ``"singularity"``
(``_check_singularity``). By default a design is checked for the kinds its problem
asks for, as the regions are; :attr:`Verdict.kinds` says which kinds were checked.

Examples
--------
>>> from hexdesign.check import check_design
>>> from hexdesign.model.problem import Leg, Problem, Trajectory
>>> legs = tuple(Leg(alpha=a, beta=a, rho_min=45.0, rho_max=60.0) for a in range(0, 360, 60))
>>> problem = Problem(legs=legs, trajectories=(Trajectory(((0, 0, 40), (0, 0, 60)), name="T0"),))
>>> verdict = check_design(problem, 15.0, 10.0)
>>> bool(verdict)
False
>>> verdict.reasons()[0]
"leg 1, trajectory 'T0' segment 1: length 40.3113 < rho_min 45 for lambda in [0, 0.236068]"
>>> bool(check_design(problem, 15.0, 10.0, kinds=()))
True
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions, segments
from hexdesign.model.problem import Problem

__all__ = [
    "CHECKERS",
    "Batch",
    "CheckItem",
    "Checker",
    "Context",
    "SegmentTable",
    "Verdict",
    "Where",
    "as_designs",
    "build_verdicts",
    "cross_norm",
    "dot",
    "interval",
    "quadratic_roots",
    "register",
    "resolve_kinds",
    "segment_table",
    "verdicts_to_table",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]
Bound = Literal["upper", "lower"]
Vec3 = tuple[float, float, float]

# Work in chunks of designs so that the (designs, segments, legs, 3) arrays stay small.
CHUNK_ELEMENTS = 1 << 17


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class Where:
    """Where on a segment a value occurs.

    Attributes
    ----------
    lam
        The segment parameter, in [0, 1].
    point
        The platform centre ``C(lam) = M1 + lam (M2 - M1)``, base frame.
    """

    lam: float
    point: Vec3


@dataclass(frozen=True)
class CheckItem:
    """One constraint, on one leg (or pair of legs) and one trajectory segment.

    Attributes
    ----------
    kind
        The constraint family: ``"length"`` (later ``"joints"``, ``"interference"``).
    constraint
        The limit within the family, for example ``"rho_min"`` or ``"rho_max"``.
    quantity
        What ``value`` measures, for messages: ``"length"`` for the length kind.
    bound
        ``"upper"`` if ``value`` must be at most ``limit``, ``"lower"`` if at least.
    legs
        The leg numbers, 1-based: ``(3,)`` for one leg, ``(1, 2)`` for a pair.
    trajectory
        The index of the trajectory in ``problem.trajectories``, 0-based.
    trajectory_name
        Its name (may be empty).
    segment
        The segment index along the trajectory's path, 0-based.
    value
        The worst value over the segment: the largest length for ``rho_max``, the
        smallest for ``rho_min``.
    limit
        The limit it is compared with.
    margin
        ``limit - value`` for an upper bound, ``value - limit`` for a lower one, in
        the unit of ``value``: ``>= 0`` means satisfied.
    where
        Where on the segment ``value`` occurs.
    failing
        The closed ``lambda`` intervals, sorted and disjoint, where the constraint is
        broken (the closure of the failing set); empty when ``ok``.
    motion
        For a motion that turns (a workspace, a reorienting segment): its label,
        ``"workspaces[0] ('tilt')"``; '' otherwise (``trajectory`` is then ``-1 - k``
        for workspace ``k``).
    pose
        For a motion that turns: the pose of ``value``, ``(t_x, t_y, t_z, u, v, w)``
        (translation, angles in degrees) for a workspace, ``(lambda,)`` for a segment;
        for a failing item the witness, a pose where the constraint is broken.
    certain
        False when the verification could not decide within its tolerance
        (:data:`hexdesign.check.motions.TOLERANCE`): the item is then within that
        tolerance of its limit, counted as not ok, and ``margin`` is a lower bound.
    """

    kind: str
    constraint: str
    quantity: str
    bound: Bound
    legs: tuple[int, ...]
    trajectory: int
    trajectory_name: str
    segment: int
    value: float
    limit: float
    margin: float
    where: Where
    failing: tuple[tuple[float, float], ...] = ()
    motion: str = ""
    pose: tuple[float, ...] = ()
    certain: bool = True

    @property
    def ok(self) -> bool:
        """Whether the constraint holds all along the segment (``margin >= 0``)."""
        return self.margin >= 0.0 and self.certain

    def label(self) -> str:
        """Which legs and segment, 1-based, for example ``"leg 3, trajectory 'T0' segment 1"``
        (the first segment of trajectory T0)."""
        if len(self.legs) == 1:
            legs = f"leg {self.legs[0]}"
        else:
            legs = "legs " + " and ".join(str(leg) for leg in self.legs)
        if self.motion:
            return f"{legs}, {self.motion}"
        # For people, numbers count from 1 (the fields stay 0-based indexes).
        name = repr(self.trajectory_name) if self.trajectory_name else str(self.trajectory + 1)
        return f"{legs}, trajectory {name} segment {self.segment + 1}"

    def reason(self) -> str:
        """One line saying how the constraint is broken, or that it holds."""
        relation = (">" if self.bound == "upper" else "<") if not self.ok else "within"
        text = (
            f"{self.label()}: {self.quantity} {self.value:.6g} {relation} "
            f"{self.constraint} {self.limit:.6g}"
        )
        if self.motion:
            if len(self.pose) == 6:
                t, a = self.pose[:3], self.pose[3:]
                text += " at t = ({:.6g}, {:.6g}, {:.6g}), (u, v, w) = ({:.6g}, {:.6g}, {:.6g}) deg".format(
                    *t, *a
                )
            elif self.pose:
                text += f" at lambda = {self.pose[0]:.6g}"
            if not self.certain:
                text += " (undecided: within the check's tolerance of the limit)"
            return text
        if self.failing:
            intervals = " and ".join(f"[{lo:.6g}, {hi:.6g}]" for lo, hi in self.failing)
            text += f" for lambda in {intervals}"
        return text

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping of the fields, with ``ok`` added."""
        return {
            "kind": self.kind,
            "constraint": self.constraint,
            "quantity": self.quantity,
            "bound": self.bound,
            "legs": list(self.legs),
            "trajectory": self.trajectory,
            "trajectory_name": self.trajectory_name,
            "segment": self.segment,
            "value": _json_float(self.value),
            "limit": _json_float(self.limit),
            "margin": _json_float(self.margin),
            "ok": self.ok,
            "where": {"lambda": self.where.lam, "point": list(self.where.point)},
            "failing": [list(interval) for interval in self.failing],
            "motion": self.motion,
            "pose": list(self.pose),
            "certain": self.certain,
        }


@dataclass(frozen=True)
class Verdict:
    """The verification of one design ``(R1, r1)``: true iff every item holds.

    Attributes
    ----------
    R1, r1
        The design: base and platform radii.
    items
        One :class:`CheckItem` per constraint, legs and segment.
    kinds
        The constraint kinds that were checked, for example ``("length",)``.

    Notes
    -----
    ``bool(verdict)`` is :attr:`valid`, so a failing verdict is a falsy object
    that still carries its :meth:`reasons`.
    """

    R1: float
    r1: float
    items: tuple[CheckItem, ...]
    kinds: tuple[str, ...] = field(default=())

    @property
    def valid(self) -> bool:
        """Whether every constraint holds on every segment."""
        return all(item.ok for item in self.items)

    def __bool__(self) -> bool:
        return self.valid

    def __repr__(self) -> str:
        state = "valid" if self.valid else f"INVALID, {len(self.failures)} failing"
        return (
            f"Verdict(R1={self.R1:.6g}, r1={self.r1:.6g}: {state}, worst margin "
            f"{self.margin:.4g}, kinds {', '.join(self.kinds) or 'none'})"
        )

    def _repr_html_(self) -> str:
        """The verdict and its failures (or its worst item), for notebooks."""
        from html import escape

        state = "valid" if self.valid else "INVALID"
        lines = [item.reason() for item in self.failures[:20]]
        if self.valid and self.worst is not None:
            lines = [f"worst: {self.worst.reason()} (margin {self.worst.margin:.4g})"]
        items = "".join(f"<li>{escape(line)}</li>" for line in lines)
        return (
            f"<p><b>R1 = {self.R1:.6g}, r1 = {self.r1:.6g}: {state}</b> "
            f"(kinds {escape(', '.join(self.kinds) or 'none')})</p><ul>{items}</ul>"
        )

    @property
    def undecided(self) -> bool:
        """Whether some item could not be decided (near a limit, see :attr:`CheckItem.certain`)."""
        return any(not item.certain for item in self.items)

    @property
    def margin(self) -> float:
        """The smallest margin over the items (``inf`` when there are none).

        Margins of different kinds are in their own units (lengths, degrees).
        """
        return min((item.margin for item in self.items), default=math.inf)

    @property
    def worst(self) -> CheckItem | None:
        """The item with the smallest margin, or None when there are no items."""
        return min(self.items, key=lambda item: item.margin, default=None)

    @property
    def failures(self) -> tuple[CheckItem, ...]:
        """The items that fail, in the order of :attr:`items`."""
        return tuple(item for item in self.items if not item.ok)

    def reasons(self) -> list[str]:
        """One line per failing item; empty for a valid design."""
        return [item.reason() for item in self.failures]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping (non-finite numbers become None)."""
        return {
            "R1": self.R1,
            "r1": self.r1,
            "valid": self.valid,
            "margin": _json_float(self.margin),
            "kinds": list(self.kinds),
            "reasons": self.reasons(),
            "items": [item.to_dict() for item in self.items],
        }


def _json_float(x: float) -> float | None:
    return x if math.isfinite(x) else None


def verdicts_to_table(verdicts: Iterable[Verdict]) -> list[dict[str, Any]]:
    """One flat row per design, for a CSV or a terminal table.

    Columns: ``R1``, ``r1``, ``valid``, ``margin`` (None if no items),
    ``failures`` (how many items fail), ``worst_kind``, ``worst_constraint``
    and ``worst`` (the worst item's label, for example
    ``"leg 3, trajectory 'T0' segment 1"``); the three ``worst`` columns are empty
    strings when there are no items.
    """
    rows = []
    for verdict in verdicts:
        worst = verdict.worst
        rows.append(
            {
                "R1": verdict.R1,
                "r1": verdict.r1,
                "valid": verdict.valid,
                "margin": _json_float(verdict.margin),
                "failures": len(verdict.failures),
                "worst_kind": worst.kind if worst else "",
                "worst_constraint": worst.constraint if worst else "",
                "worst": worst.label() if worst else "",
            }
        )
    return rows


# --------------------------------------------------------------------------- machinery


@dataclass(frozen=True)
class SegmentTable:
    """Every segment of every trajectory, flattened, with the legs' directions.

    ``S`` segments, ``L`` legs; arrays in the base frame.
    """

    start: FloatArray  # (S, 3) M1
    step: FloatArray  # (S, 3) d = M2 - M1
    base: FloatArray  # (L, 3) a_i
    platform: FloatArray  # (S, L, 3) R b_i of the segment's trajectory
    trajectory: IntArray  # (S,)
    segment: IntArray  # (S,)
    names: tuple[str, ...]  # per trajectory

    @property
    def n_segments(self) -> int:
        return len(self.start)

    @property
    def n_legs(self) -> int:
        return len(self.base)


def segment_table(problem: Problem) -> SegmentTable:
    n_legs = len(problem.legs)
    base = base_directions(problem).reshape(n_legs, 3)
    b = platform_directions(problem).reshape(n_legs, 3)
    starts, steps, platforms, trajectory, segment = [], [], [], [], []
    for t, traj in enumerate(problem.trajectories):
        m1, m2 = segments(traj)
        rot = matrix_from_euler(problem.euler, traj.orientation)
        starts.append(m1)
        steps.append(m2 - m1)
        platforms.append(np.broadcast_to(b @ rot.T, (len(m1), n_legs, 3)))
        trajectory.append(np.full(len(m1), t, dtype=np.intp))
        segment.append(np.arange(len(m1), dtype=np.intp))
    if not starts:
        empty = np.zeros((0, 3))
        return SegmentTable(
            empty,
            empty,
            base,
            np.zeros((0, n_legs, 3)),
            np.zeros(0, np.intp),
            np.zeros(0, np.intp),
            (),
        )
    return SegmentTable(
        start=np.concatenate(starts),
        step=np.concatenate(steps),
        base=base,
        platform=np.concatenate(platforms),
        trajectory=np.concatenate(trajectory),
        segment=np.concatenate(segment),
        names=tuple(traj.name for traj in problem.trajectories),
    )


@dataclass(frozen=True)
class Context:
    """What a checker gets: the problem, its segments, and ``n`` designs."""

    problem: Problem
    table: SegmentTable
    R1: FloatArray  # (n,)
    r1: FloatArray  # (n,)

    def leg_vectors(self) -> FloatArray:
        """``v_0 = M1 + r1 R b_i - R1 a_i`` at ``lambda = 0``, shape (n, S, L, 3)."""
        t = self.table
        return (
            t.start[None, :, None, :]
            + self.r1[:, None, None, None] * t.platform[None]
            - self.R1[:, None, None, None] * t.base[None, None]
        )


@dataclass(frozen=True)
class Batch:
    """A checker's results for ``n`` designs and ``m`` items.

    Per-item metadata has length ``m``; numeric arrays have a leading design axis
    ``n`` (``limit`` may be anything that broadcasts to (n, m)). ``failing`` holds
    up to ``k`` intervals per item, rows of NaN where there are fewer.
    """

    kind: str
    quantity: str
    constraint: Sequence[str]  # (m,)
    bound: Sequence[Bound]  # (m,)
    legs: Sequence[tuple[int, ...]]  # (m,), 1-based
    trajectory: IntArray  # (m,)
    segment: IntArray  # (m,)
    value: FloatArray  # (n, m)
    limit: FloatArray  # broadcastable to (n, m)
    lam: FloatArray  # (n, m)
    point: FloatArray  # (n, m, 3)
    failing: FloatArray  # (n, m, k, 2)


Checker = Callable[[Context], Batch]
CHECKERS: dict[str, Checker] = {}


def register(kind: str) -> Callable[[Checker], Checker]:
    def decorate(checker: Checker) -> Checker:
        CHECKERS[kind] = checker
        return checker

    return decorate


def resolve_kinds(kinds: Iterable[str] | None, problem: Problem | None = None) -> tuple[str, ...]:
    if kinds is None and problem is None:
        return tuple(kind for kind in CHECKERS if kind != "singularity")
    if kinds is None:
        assert problem is not None
        # By default, the kinds the problem asks for (as the regions do); opt-in
        # kinds (singularity) do not change a design's validity by default.
        asked = {
            "length": True,
            "joints": any(leg.base_joint or leg.platform_joint for leg in problem.legs),
            "interference": problem.interference is not None,
        }
        return tuple(kind for kind in CHECKERS if asked.get(kind, False))
    chosen = (kinds,) if isinstance(kinds, str) else tuple(kinds)
    for kind in chosen:
        if kind not in CHECKERS:
            raise ValueError(f"kinds: expected names among {tuple(CHECKERS)}, got {kind!r}")
    return tuple(dict.fromkeys(chosen))


def as_designs(designs: ArrayLike) -> FloatArray:
    pairs = np.asarray(designs, dtype=float)
    if pairs.size == 0:
        return np.zeros((0, 2))
    if pairs.ndim != 2 or pairs.shape[1] != 2:
        raise ValueError(f"designs: expected an array of shape (n, 2), got shape {pairs.shape}")
    if not np.all(np.isfinite(pairs)):
        raise ValueError("designs: expected finite (R1, r1) values, got NaN or infinity")
    return pairs


def build_verdicts(
    designs: FloatArray,
    batches: Sequence[Batch],
    names: tuple[str, ...],
    kinds: tuple[str, ...],
) -> list[Verdict]:
    n = len(designs)
    columns = []
    for batch in batches:
        limit = np.broadcast_to(batch.limit, batch.value.shape)
        upper = np.array([b == "upper" for b in batch.bound], dtype=bool)
        margin = np.where(upper, limit - batch.value, batch.value - limit)
        columns.append(
            (
                batch,
                batch.trajectory.tolist(),
                [str(names[t]) for t in batch.trajectory.tolist()],
                batch.segment.tolist(),
                batch.value.tolist(),
                limit.tolist(),
                margin.tolist(),
                batch.lam.tolist(),
                batch.point.tolist(),
                batch.failing.tolist(),
            )
        )
    verdicts = []
    for i in range(n):
        items: list[CheckItem] = []
        for batch, trajectories, tnames, segs, value, limit, margin, lam, point, failing in columns:
            for j in range(len(batch.constraint)):
                where = Where(lam[i][j], tuple(point[i][j]))
                intervals: tuple[tuple[float, float], ...] = ()
                if margin[i][j] < 0.0:
                    intervals = tuple(
                        (min(max(lo, 0.0), 1.0), min(max(hi, 0.0), 1.0))
                        for lo, hi in failing[i][j]
                        if lo == lo  # not NaN
                    )
                    if not intervals:
                        # Rounding put the roots just outside [0, 1]; the worst point fails.
                        intervals = ((where.lam, where.lam),)
                items.append(
                    CheckItem(
                        kind=batch.kind,
                        constraint=batch.constraint[j],
                        quantity=batch.quantity,
                        bound=batch.bound[j],
                        legs=batch.legs[j],
                        trajectory=trajectories[j],
                        trajectory_name=tnames[j],
                        segment=segs[j],
                        value=value[i][j],
                        limit=limit[i][j],
                        margin=margin[i][j],
                        where=where,
                        failing=intervals,
                    )
                )
        verdicts.append(Verdict(float(designs[i, 0]), float(designs[i, 1]), tuple(items), kinds))
    return verdicts


# --------------------------------------------------------------------------- algebra


def dot(u: FloatArray, v: FloatArray) -> FloatArray:
    # Written out rather than einsum/sum so that results do not depend on batch size.
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def cross_norm(u: FloatArray, v: FloatArray) -> FloatArray:
    x = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    y = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    z = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return np.sqrt(x * x + y * y + z * z)


def quadratic_roots(
    a: FloatArray, half_b: FloatArray, c: FloatArray, quarter_disc: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Real roots ``lo <= hi`` of ``a x^2 + 2 half_b x + c``, elementwise.

    Uses the cancellation-free pair ``q / a``, ``c / q`` with
    ``q = -(half_b + sign(half_b) sqrt(half_b^2 - a c))``. ``quarter_disc``, if
    given, replaces ``half_b^2 - a c`` (callers often know a more accurate form).
    NaN where ``a <= 0`` or the discriminant is negative.
    """
    if quarter_disc is None:
        quarter_disc = half_b * half_b - a * c
    real = (a > 0.0) & (quarter_disc >= 0.0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        root = np.sqrt(np.where(real, quarter_disc, 0.0))
        q = -(half_b + np.where(half_b >= 0.0, root, -root))
        x1 = q / a
        x2 = np.where(q != 0.0, c / q, x1)  # q == 0: the double root 0
    lo = np.where(real, np.minimum(x1, x2), np.nan)
    hi = np.where(real, np.maximum(x1, x2), np.nan)
    return lo, hi


def interval(mask: BoolArray, lo: ArrayLike, hi: ArrayLike) -> FloatArray:
    """Intervals ``[lo, hi]`` where ``mask``, NaN elsewhere; shape ``mask.shape + (2,)``."""
    lo_b = np.broadcast_to(lo, mask.shape)
    hi_b = np.broadcast_to(hi, mask.shape)
    return np.where(mask[..., None], np.stack([lo_b, hi_b], axis=-1), np.nan)
