r"""Constant-orientation workspace cuts of one design (the paper's section 5, Figure 8).

For a chosen design ``(R1, r1)`` and a platform orientation ``R``, the workspace
is the set of platform-centre positions ``C`` at which every leg meets its
limits. This module cuts it with a horizontal plane ``z = z0`` (Gosselin's
construction): with ``p_i = r1 R b_i - R1 a_i`` the leg vector is

.. math:: w_i = A_iB_i = C + p_i, \qquad C = (x, y, z_0),

so ``rho_min <= |w_i| <= rho_max`` is, in the plane, the **annulus** centred at
``-(p_i)_{xy} = (R1 a_i - r1 R b_i)_{xy}`` with radii
``sqrt(rho^2 - dz_i^2)``, ``dz_i = z_0 + (p_i)_z`` (an empty outer disc when
``|dz_i| > rho_max``, no hole when ``|dz_i| >= rho_min``). The cut is the
intersection of the annuli over the legs.

Joint limits clip it (when the problem has them, :class:`hexdesign.problem.JointLimit`):

* a **pyramid face** ``w . v <= 0`` (``v`` the face normal turned to the base
  frame; ``-R n`` for a platform joint, whose direction is ``B -> A`` in the
  platform frame) is the half-plane ``v_x x + v_y y <= -(v_z z_0 + v . p_i)``:
  exact;
* a **cone** ``angle(w, c) <= h`` is a plane section of a cone, a conic in
  ``(x, y)``: polygons within the error bound, from inside or outside, by
  :mod:`hexdesign.conics` (``w = C' + M (x, y)`` with ``M = [e_x, e_y]``).

The frames (``radial``: turned by ``alpha_i`` or ``beta_i`` about z) are read as
the joints kind reads them (:func:`hexdesign.constraints.joints.limit_table`).
Link interference is *not* clipped: :attr:`WorkspaceCut.not_clipped` says so
whenever the problem asks for it.

Error bound
-----------
Circles become polygons as in :mod:`hexdesign.planar` (the same code): a chord
spanning the angle ``delta`` of a circle of radius ``s`` lies within
``s (1 - cos(delta / 2))`` of its arc, a tangent corner within
``s (1 / cos(delta / 2) - 1)``; chords are refined until this is at most
``eps = tolerance * window size``. Straight edges are exact. Hence a position
classified differently from the exact answer lies within ``eps`` of the
boundary of one of the constraint sets (:attr:`WorkspaceCut.error_bound`).
Since ``|w_i|`` is 1-Lipschitz in ``(x, y)``, such a position has, for length
limits, a leg whose length is within ``eps`` of a limit; that is what the tests
check against a brute force on a dense grid. With ``bound="inner"`` every point
of the cut is in the workspace, with ``"outer"`` the cut holds it.

Examples
--------
>>> import hexdesign
>>> problem = hexdesign.example_problem("demo")
>>> cut = workspace_cut(problem, 346.6, 219.2, 430.0)  # mm
>>> bool(cut), cut.contains(0.0, 0.0), cut.contains(1000.0, 0.0)
(True, True, False)
>>> workspace_cut(problem, 346.6, 219.2, 700.0).empty_reason
'leg 1: at z = 700 it cannot reach: its base joint is 700 below the platform joint, more than rho_max 650'
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray

from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions
from hexdesign.model.problem import Problem
from hexdesign.regions import DEFAULT_TOLERANCE
from hexdesign.sets.planar import EMPTY, Bound, Strips, polygonal, quadratic_sets, strip_polygons

__all__ = ["WorkspaceCut", "cut_orientation", "default_z_levels", "workspace_cut", "workspace_cuts"]

FloatArray = NDArray[np.float64]
Vec3 = tuple[float, float, float]
Box = tuple[float, float, float, float]

# The window around the legs' reachable discs is padded by this fraction.
_PAD = 0.02


@dataclass(frozen=True)
class WorkspaceCut:
    """The workspace of one design at one orientation, cut by the plane ``z = z``.

    Attributes
    ----------
    R1, r1
        The design: base and platform radii.
    z
        Height of the cutting plane, base frame.
    orientation
        ``[psi, theta, phi]`` in degrees, read with ``problem.euler``.
    geometry
        The platform-centre positions ``(x, y)`` (base frame) where every leg meets
        every clipped constraint: a shapely (Multi)Polygon, possibly empty.
    legs
        For each leg, the positions where that leg meets its constraints.
    window
        ``(xmin, ymin, xmax, ymax)``: the box computed in, which holds every leg's
        reachable disc's intersection; everything is clipped to it.
    error_bound
        Absolute, in length units: a position classified differently from the exact
        answer lies within this distance of a constraint boundary.
    bound
        ``"plain"`` (vertices on the exact boundaries), ``"inner"`` (every point is in
        the workspace) or ``"outer"`` (holds the workspace's cut).
    clipped
        The constraints applied: ``"length"``, and ``"base pyramid"``,
        ``"base cone"``, ``"platform pyramid"``, ``"platform cone"`` when present.
    not_clipped
        Constraints of the problem that this cut ignores (``"interference"``).
    empty_reason
        Why the cut is empty ('' if it is not).
    """

    problem: Problem = field(repr=False)
    R1: float
    r1: float
    z: float
    orientation: Vec3
    geometry: shapely.Geometry
    legs: tuple[shapely.Geometry, ...] = field(repr=False)
    window: Box
    error_bound: float
    bound: Bound
    clipped: tuple[str, ...]
    not_clipped: tuple[str, ...] = ()
    empty_reason: str = ""

    @property
    def is_empty(self) -> bool:
        """True when no platform position at this height is reachable."""
        return bool(self.geometry.is_empty)

    def __bool__(self) -> bool:
        return not self.is_empty

    @property
    def area(self) -> float:
        """Area of the cut, in squared length units."""
        return float(self.geometry.area)

    @property
    def bounds(self) -> Box | None:
        """``(xmin, ymin, xmax, ymax)`` of the cut, None when empty."""
        if self.is_empty:
            return None
        return tuple(float(v) for v in self.geometry.bounds)  # type: ignore[return-value]

    def contains(self, x: float, y: float) -> bool:
        """Whether the position ``(x, y, z)`` is in the cut (boundary included)."""
        return bool(shapely.intersects_xy(self.geometry, x, y))

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers: ``z``, ``empty``, ``area``, ``bounds``, ``error_bound``,
        ``bound``, ``clipped``, ``not_clipped``, ``empty_reason``."""
        return {
            "z": self.z,
            "empty": self.is_empty,
            "area": self.area,
            "bounds": None if self.bounds is None else list(self.bounds),
            "error_bound": self.error_bound,
            "bound": self.bound,
            "clipped": list(self.clipped),
            "not_clipped": list(self.not_clipped),
            "empty_reason": self.empty_reason,
        }


def workspace_cut(
    problem: Problem,
    R1: float,
    r1: float,
    z: float,
    *,
    orientation: Sequence[float] | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    bound: Bound = "plain",
    window: Box | None = None,
) -> WorkspaceCut:
    """The workspace of the design ``(R1, r1)`` cut by the plane ``z``, at one orientation.

    Parameters
    ----------
    problem
        The robot (angles, limits, joints); its trajectories only give the default
        orientation.
    R1, r1
        Base and platform radii.
    z
        Height of the platform centre, base frame.
    orientation
        ``[psi, theta, phi]`` in degrees (``problem.euler``); default the first
        trajectory's.
    tolerance
        Boundary error relative to the window's larger side.
    bound
        ``"plain"``, ``"inner"`` or ``"outer"`` (see :class:`WorkspaceCut`).
    window
        ``(xmin, ymin, xmax, ymax)`` to compute in; default a box holding the cut.

    Returns
    -------
    WorkspaceCut
        Always one; an empty cut is falsy and says why.
    """
    if not (0.0 < tolerance < 0.1):
        raise ValueError(f"tolerance: expected a number in (0, 0.1), got {tolerance!r}")
    if bound not in ("plain", "inner", "outer"):
        raise ValueError(f"bound: expected 'plain', 'inner' or 'outer', got {bound!r}")
    if not all(np.isfinite((R1, r1, z))):
        raise ValueError(f"R1, r1, z: expected finite numbers, got {(R1, r1, z)!r}")
    orient = cut_orientation(problem, orientation)
    rot = matrix_from_euler(problem.euler, orient)
    n_legs = len(problem.legs)
    p = r1 * platform_directions(problem) @ rot.T - R1 * base_directions(problem)  # (L, 3)
    centre = -p[:, :2]
    dz = z + p[:, 2]
    rho_min = np.array([leg.rho_min for leg in problem.legs], float)
    rho_max = np.array([leg.rho_max for leg in problem.legs], float)
    outer2 = rho_max**2 - dz**2
    inner2 = rho_min**2 - dz**2
    clipped = ("length", *_joint_labels(problem))
    not_clipped = ("interference",) if problem.interference is not None else ()
    forbidden: Bound = {"plain": "plain", "inner": "outer", "outer": "inner"}[bound]  # type: ignore[assignment]

    def empty(win: Box, reason: str) -> WorkspaceCut:
        return WorkspaceCut(
            problem, float(R1), float(r1), float(z), orient, EMPTY, (EMPTY,) * n_legs, win,
            0.0, bound, clipped, not_clipped, reason,
        )  # fmt: skip

    unreachable = np.flatnonzero(outer2 <= 0.0)
    if len(unreachable):
        i = int(unreachable[0])
        side = "below" if dz[i] > 0 else "above"
        return empty(
            window or (0.0, 0.0, 0.0, 0.0),
            f"leg {i + 1}: at z = {z:g} it cannot reach: its base joint is "
            f"{abs(dz[i]):.6g} {side} the platform joint, more than rho_max {rho_max[i]:g}",
        )
    win = window or _default_window(centre, np.sqrt(outer2))
    if not (win[2] > win[0] and win[3] > win[1]):
        return empty(
            win, f"at z = {z:g} the legs' reachable discs have no point in common (bounding boxes)"
        )
    eps = tolerance * max(win[2] - win[0], win[3] - win[1])
    eye = np.broadcast_to(np.eye(2), (n_legs, 2, 2))
    outer_polys = quadratic_sets(eye, -centre, outer2).polygons(win, eps, bound)
    hole_polys = quadratic_sets(eye, -centre, inner2).polygons(win, eps, forbidden)
    joint_polys = _joint_polygons(problem, rot, p, z, win, eps, bound)
    legs = []
    for i in range(n_legs):
        geom = shapely.difference(outer_polys[i], hole_polys[i])
        if joint_polys[i]:
            geom = shapely.intersection_all(np.array([geom, *joint_polys[i]], dtype=object))
        legs.append(polygonal(geom))
    common = polygonal(shapely.intersection_all(np.array(legs, dtype=object)))
    reason = "" if not common.is_empty else _reason(legs, z)
    return WorkspaceCut(
        problem, float(R1), float(r1), float(z), orient, common, tuple(legs), win, eps, bound,
        clipped, not_clipped, reason,
    )  # fmt: skip


def workspace_cuts(
    problem: Problem,
    R1: float,
    r1: float,
    z_levels: Sequence[float],
    *,
    orientation: Sequence[float] | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    bound: Bound = "plain",
) -> list[WorkspaceCut]:
    """:func:`workspace_cut` at each height of ``z_levels``, in order (empty in, empty out)."""
    return [
        workspace_cut(
            problem, R1, r1, float(z), orientation=orientation, tolerance=tolerance, bound=bound
        )
        for z in z_levels
    ]


def default_z_levels(
    problem: Problem, orientation: Sequence[float] | None = None, *, count: int = 5
) -> list[float]:
    """Heights worth cutting at: spread over the trajectories at ``orientation``.

    The trajectories whose orientation is ``orientation`` (default the first
    trajectory's) span ``z`` in ``[lo, hi]``; the levels are ``count`` heights from
    ``lo`` to ``hi``, or, when the trajectories are horizontal (``lo == hi``),
    centred on that height and ``0.1 * mean(rho_max)`` apart.

    >>> import hexdesign
    >>> default_z_levels(hexdesign.example_problem("merlet-trajectory0"))
    [12.0, 16.0, 20.0, 24.0, 28.0]
    """
    if count < 1:
        raise ValueError(f"count: expected at least 1, got {count}")
    orient = cut_orientation(problem, orientation)
    zs = [
        point[2]
        for t in problem.trajectories
        if np.allclose(t.orientation, orient, atol=1e-9)
        for point in t.path
    ]
    if not zs:
        zs = [point[2] for t in problem.trajectories for point in t.path]
    lo, hi = float(min(zs)), float(max(zs))
    if hi - lo > 1e-9 * max(1.0, abs(hi)):
        return [float(v) for v in np.linspace(lo, hi, count)]
    step = 0.1 * float(np.mean([leg.rho_max for leg in problem.legs]))
    offsets = np.arange(count) - (count - 1) / 2
    return [float(round(lo + k * step, 12)) for k in offsets]


# --------------------------------------------------------------------------- helpers


def cut_orientation(problem: Problem, orientation: Sequence[float] | None) -> Vec3:
    """The orientation of a cut: ``orientation`` checked, or the first trajectory's."""
    if orientation is None:
        orientation = problem.trajectories[0].orientation
    values = [float(v) for v in orientation]
    if len(values) != 3 or not all(np.isfinite(values)):
        raise ValueError(
            f"orientation: expected three finite angles [psi, theta, phi], got {orientation!r}"
        )
    return (values[0], values[1], values[2])


def _default_window(centre: FloatArray, radius: FloatArray) -> Box:
    """The intersection of the legs' outer discs' boxes (the cut is inside it), padded."""
    lo = (centre - radius[:, None]).max(axis=0)
    hi = (centre + radius[:, None]).min(axis=0)
    if np.any(hi <= lo):
        return (float(lo[0]), float(lo[1]), float(lo[0]), float(lo[1]))
    pad = _PAD * float(np.max(hi - lo))
    return (float(lo[0] - pad), float(lo[1] - pad), float(hi[0] + pad), float(hi[1] + pad))


def _joint_labels(problem: Problem) -> tuple[str, ...]:
    labels: list[str] = []
    for leg in problem.legs:
        for name, limit in (("base", leg.base_joint), ("platform", leg.platform_joint)):
            if limit is None:
                continue
            if limit.pyramid:
                labels.append(f"{name} pyramid")
            if limit.cone is not None:
                labels.append(f"{name} cone")
    order = ("base pyramid", "base cone", "platform pyramid", "platform cone")
    return tuple(label for label in order if label in labels)


def _joint_polygons(
    problem: Problem,
    rot: FloatArray,
    p: FloatArray,
    z: float,
    win: Box,
    eps: float,
    bound: Bound,
) -> list[list[shapely.Geometry]]:
    """Each leg's joint-limit sets in the plane ``z``: half-planes (exact) and cone sections."""
    out: list[list[shapely.Geometry]] = [[] for _ in problem.legs]
    if not any(leg.base_joint or leg.platform_joint for leg in problem.legs):
        return out
    # The joints kind owns the reading of frames; imported only when needed.
    from hexdesign.constraints.joints import limit_table
    from hexdesign.sets.conics import cone_sections

    table = limit_table(problem)
    vec = table.base_vectors(rot[None])[0]  # (q, 3): w . v <= 0, or angle(w, v) <= h
    offset = p[table.leg] + np.array([0.0, 0.0, z])  # w = offset + (x, y, 0)
    faces = np.flatnonzero(~table.is_cone)
    if len(faces):
        unit = vec[faces] / np.linalg.norm(vec[faces], axis=1, keepdims=True)
        level = -np.einsum("ni,ni->n", offset[faces], unit)
        strips = Strips.from_linear(unit[:, :2], np.full(len(faces), -np.inf), level)
        for row, poly in zip(faces, strip_polygons(strips, win), strict=True):
            out[int(table.leg[row])].append(poly)
    cones = np.flatnonzero(table.is_cone)
    if len(cones):
        plane = np.broadcast_to(np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]), (len(cones), 3, 2))
        sections = cone_sections(vec[cones], table.half_angle[cones], offset[cones], plane)
        for row, poly in zip(cones, sections.polygons(win, eps, bound), strict=True):
            out[int(table.leg[row])].append(poly)
    return out


def _reason(legs: list[shapely.Geometry], z: float) -> str:
    for i, geom in enumerate(legs):
        if geom.is_empty:
            return f"leg {i + 1}: no position at z = {z:g} meets its limits"
    acc = legs[0]
    for k in range(1, len(legs)):
        acc = shapely.intersection(acc, legs[k])
        if acc.is_empty or acc.area == 0.0:
            return (
                f"at z = {z:g} every leg reaches some positions, but legs 1 to {k + 1} "
                "have none in common"
            )
    return f"at z = {z:g} the legs have no position in common"  # pragma: no cover
