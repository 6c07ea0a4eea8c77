"""The problem model: a robot, its limits and the trajectories it must follow.

The objects here are frozen and validated once: by :func:`load_problem` or
:func:`parse_problem` (with file, line and key path), or, when built from Python,
by their own ``__post_init__``, with the same messages (``rho_min > rho_max``, NaN,
a list where a number belongs are refused: :class:`~hexdesign.model.errors.ProblemError`
with source ``"<python>"``). The rest of the library trusts them.

Conventions (see ``docs/problem-format.md``):

* angles in degrees, lengths in any one unit;
* ``OA_i = R1 (cos alpha_i, sin alpha_i, 0)`` in the base frame;
* ``CB_i = r1 (cos beta_i, sin beta_i, 0)`` in the platform frame;
* orientation ``[psi, theta, phi]`` read with ``scipy.spatial.transform.Rotation.from_euler(euler, ..., degrees=True)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from hexdesign.model.errors import ProblemError
from hexdesign.model.validation import (
    MAX_MAGNITUDE,
    Invalid,
    describe,
    format_number,
    is_trusted,
    number,
    well_scaled,
)

__all__ = [
    "JOINT_FRACTION",
    "Cone",
    "Interference",
    "JointLimit",
    "Joints",
    "Leg",
    "Problem",
    "Trajectory",
    "Window",
    "Workspace",
]

Vec3 = tuple[float, float, float]

#: The source named by errors of objects built from Python.
PYTHON_SOURCE = "<python>"


def _refuse(where: str, message: str) -> ProblemError:
    return ProblemError(message, source=PYTHON_SOURCE, location=where)


def _num(obj: object, name: str, *, length: bool = False) -> None:
    """Check the number field ``name`` of ``obj`` and store it as a float."""
    try:
        value = number(getattr(obj, name))
    except Invalid as exc:
        raise _refuse(f"{type(obj).__name__}.{name}", str(exc)) from None
    if length and value < 0:
        raise _refuse(
            f"{type(obj).__name__}.{name}", f"expected a length >= 0, got {format_number(value)}"
        )
    object.__setattr__(obj, name, value)


def _vector(where: str, value: Any, size: int, what: str) -> tuple[float, ...]:
    if (
        type(value) is tuple
        and len(value) == size
        and all(type(c) is float and -MAX_MAGNITUDE <= c <= MAX_MAGNITUDE for c in value)
    ):
        return value  # the common case, already right (NaN and inf fail the comparison)
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise _refuse(where, f"expected a list of {size} {what}, got {describe(value)}")
    if len(value) != size:
        raise _refuse(where, f"expected {size} {what}, got {len(value)}")
    out = []
    for k, item in enumerate(value):
        try:
            out.append(number(item))
        except Invalid as exc:
            raise _refuse(f"{where}[{k}]", str(exc)) from None
    return tuple(out)


def _direction(where: str, value: Any) -> Vec3:
    x, y, z = _vector(where, value, 3, "components [x, y, z]")
    if math.hypot(x, y, z) == 0:
        raise _refuse(where, "expected a non-zero vector, got [0, 0, 0]")
    a, b, c = well_scaled([x, y, z])
    return (a, b, c)


@dataclass(frozen=True)
class Cone:
    """A spherical joint's limit: the direction makes at most ``half_angle`` degrees with ``axis``."""

    axis: Vec3
    half_angle: float

    def __post_init__(self) -> None:
        if is_trusted():
            return
        object.__setattr__(self, "axis", _direction("Cone.axis", self.axis))
        _num(self, "half_angle")
        if not 0 < self.half_angle <= 90:
            raise _refuse(
                "Cone.half_angle",
                f"expected 0 < half_angle <= 90 degrees, got {format_number(self.half_angle)}",
            )


@dataclass(frozen=True)
class JointLimit:
    """Limits on the direction of a leg at one joint.

    ``frame`` is ``"radial"`` (vectors turned by alpha_i, or beta_i, about z),
    ``"base"`` (base joint, as written) or ``"platform"`` (platform joint, as written).
    ``pyramid`` holds outward face normals (allowed iff ``direction . n <= 0`` for each);
    ``cone`` a circular cone. Either or both may be given; both must then hold.
    """

    frame: Literal["radial", "base", "platform"] = "radial"
    pyramid: tuple[Vec3, ...] | None = None
    cone: Cone | None = None

    def __post_init__(self) -> None:
        if is_trusted():
            return
        if self.frame not in ("radial", "base", "platform"):
            raise _refuse(
                "JointLimit.frame",
                f"expected one of 'radial', 'base', 'platform', got {describe(self.frame)}",
            )
        if self.pyramid is not None:
            if isinstance(self.pyramid, (str, bytes)) or not isinstance(self.pyramid, Sequence):
                raise _refuse(
                    "JointLimit.pyramid", f"expected a list, got {describe(self.pyramid)}"
                )
            if not self.pyramid:
                raise _refuse(
                    "JointLimit.pyramid", "expected at least one face normal, got an empty list"
                )
            normals = tuple(
                _direction(f"JointLimit.pyramid[{k}]", n) for k, n in enumerate(self.pyramid)
            )
            object.__setattr__(self, "pyramid", normals)
        if self.cone is not None and not isinstance(self.cone, Cone):
            raise _refuse("JointLimit.cone", f"expected a Cone, got {describe(self.cone)}")
        if self.pyramid is None and self.cone is None:
            raise _refuse("JointLimit", "expected at least one of 'pyramid', 'cone', got neither")


@dataclass(frozen=True)
class Joints:
    """The global joint limits, each optional."""

    base: JointLimit | None = None
    platform: JointLimit | None = None


@dataclass(frozen=True)
class Leg:
    """One leg: attachment angles (degrees), length limits, and its effective joint limits.

    ``base_joint`` and ``platform_joint`` are already resolved: the per-leg override
    when the file gives one, the global ``joints`` entry otherwise, or None.
    """

    alpha: float
    beta: float
    rho_min: float
    rho_max: float
    base_joint: JointLimit | None = None
    platform_joint: JointLimit | None = None

    def __post_init__(self) -> None:
        if is_trusted():
            return
        _num(self, "alpha")
        _num(self, "beta")
        _num(self, "rho_min", length=True)
        _num(self, "rho_max")
        if not self.rho_max > self.rho_min:
            raise _refuse(
                "Leg.rho_max",
                f"expected rho_max > rho_min = {format_number(self.rho_min)},"
                f" got {format_number(self.rho_max)}",
            )
        for name in ("base_joint", "platform_joint"):
            limit = getattr(self, name)
            if limit is not None and not isinstance(limit, JointLimit):
                raise _refuse(f"Leg.{name}", f"expected a JointLimit, got {describe(limit)}")


@dataclass(frozen=True)
class Trajectory:
    """A polyline of platform-centre positions and the platform's orientation (degrees).

    ``orientation`` is the orientation at the first point. ``turns``, when not
    empty, holds one orientation per path point (``turns[0] == orientation``):
    between two points the centre moves linearly and the orientation follows the
    shortest rotation between theirs (slerp), with the same parameter lambda.
    Empty ``turns`` means the paper's constant orientation.
    """

    path: tuple[Vec3, ...]
    orientation: Vec3 = (0.0, 0.0, 0.0)
    name: str = ""
    turns: tuple[Vec3, ...] = ()

    @property
    def orientations(self) -> tuple[Vec3, ...]:
        """The orientation at every path point (``orientation`` repeated when constant)."""
        return self.turns if self.turns else (self.orientation,) * len(self.path)

    @property
    def reorients(self) -> bool:
        """Whether two consecutive points have different orientation angles."""
        return any(o != self.turns[0] for o in self.turns[1:])

    def __post_init__(self) -> None:
        if is_trusted():
            return
        path = self.path
        if isinstance(path, (str, bytes)) or not isinstance(path, Sequence):
            raise _refuse("Trajectory.path", f"expected a list, got {describe(path)}")
        if not path:
            raise _refuse("Trajectory.path", "expected at least one point, got an empty list")
        points = tuple(
            _vector(f"Trajectory.path[{k}]", p, 3, "coordinates [x, y, z]")
            for k, p in enumerate(path)
        )
        object.__setattr__(self, "path", points)
        angles = _vector("Trajectory.orientation", self.orientation, 3, "angles [psi, theta, phi]")
        object.__setattr__(self, "orientation", angles)
        if not isinstance(self.name, str):
            raise _refuse("Trajectory.name", f"expected a string, got {describe(self.name)}")
        if self.turns:
            turns = tuple(
                _vector(f"Trajectory.turns[{k}]", o, 3, "angles [psi, theta, phi]")
                for k, o in enumerate(self.turns)
            )
            if len(turns) != len(points):
                raise _refuse(
                    "Trajectory.turns",
                    f"expected one orientation per path point ({len(points)}), got {len(turns)}",
                )
            object.__setattr__(self, "turns", turns)


@dataclass(frozen=True)
class Workspace:
    """A box of poses that must all be reachable (see ``docs/problem-format.md``).

    A pose is a translation ``t`` (base frame, each axis in ``translation``) and
    angles ``(u, v, w)`` in degrees (each in ``rotation``): the orientation is
    ``R = R_n Rx(u) Ry(v) Rz(w)`` with ``R_n`` the nominal ``orientation`` (the
    problem's Euler convention), and the platform centre is
    ``C = centre + t + R_n q - R q`` with ``q`` the ``pivot`` (platform frame,
    from the platform centre). Every combination counts.
    """

    centre: Vec3
    translation: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = (
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
    )
    rotation: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = (
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
    )
    orientation: Vec3 = (0.0, 0.0, 0.0)
    pivot: Vec3 = (0.0, 0.0, 0.0)
    name: str = ""

    def __post_init__(self) -> None:
        if is_trusted():
            return
        for name in ("centre", "orientation", "pivot"):
            what = "angles [psi, theta, phi]" if name == "orientation" else "coordinates [x, y, z]"
            object.__setattr__(
                self, name, _vector(f"Workspace.{name}", getattr(self, name), 3, what)
            )
        for name in ("translation", "rotation"):
            ranges = getattr(self, name)
            if (
                isinstance(ranges, (str, bytes))
                or not isinstance(ranges, Sequence)
                or len(ranges) != 3
            ):
                raise _refuse(
                    f"Workspace.{name}", f"expected three ranges (x, y, z), got {describe(ranges)}"
                )
            spans = []
            for axis, span in zip("xyz", ranges, strict=True):
                lo, hi = _vector(f"Workspace.{name}.{axis}", span, 2, "a range [lo, hi]")
                if lo > hi:
                    raise _refuse(
                        f"Workspace.{name}.{axis}",
                        f"expected lo <= hi, got [{format_number(lo)}, {format_number(hi)}]",
                    )
                spans.append((lo, hi))
            object.__setattr__(self, name, tuple(spans))
        if not isinstance(self.name, str):
            raise _refuse("Workspace.name", f"expected a string, got {describe(self.name)}")


#: For thick links sharing a joint: the fraction of each link, from the shared
#: joint, left out of the clearance (see :mod:`hexdesign.constraints.interference`).
#: Shared by the regions and the independent check.
JOINT_FRACTION = 0.2


@dataclass(frozen=True)
class Interference:
    """Link interference is checked; ``link_diameter`` 0 means links of no thickness."""

    link_diameter: float = 0.0

    def __post_init__(self) -> None:
        if not is_trusted():
            _num(self, "link_diameter", length=True)


@dataclass(frozen=True)
class Window:
    """The part of the (R1, r1) plane to compute in: ``R1`` and ``r1`` are (lo, hi)."""

    R1: tuple[float, float]
    r1: tuple[float, float]

    def __post_init__(self) -> None:
        if is_trusted():
            return
        for name in ("R1", "r1"):
            lo, hi = _vector(f"Window.{name}", getattr(self, name), 2, "numbers [lo, hi]")
            if not lo < hi:
                raise _refuse(
                    f"Window.{name}",
                    f"expected [lo, hi] with lo < hi, got [{format_number(lo)}, {format_number(hi)}]",
                )
            object.__setattr__(self, name, (lo, hi))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(R1_lo, r1_lo, R1_hi, r1_hi)``, shapely's bounds order."""
        return (self.R1[0], self.r1[0], self.R1[1], self.r1[1])

    @property
    def size(self) -> float:
        """The larger side of the window."""
        return max(self.R1[1] - self.R1[0], self.r1[1] - self.r1[0])


@dataclass(frozen=True)
class Problem:
    """A whole design problem, validated."""

    legs: tuple[Leg, ...]
    trajectories: tuple[Trajectory, ...]
    euler: str = "ZXZ"
    joints: Joints = field(default_factory=Joints)
    interference: Interference | None = None
    window: Window | None = None
    name: str = ""
    source: str = "<mapping>"
    units: str | None = None
    workspaces: tuple[Workspace, ...] = ()

    def __post_init__(self) -> None:
        if is_trusted():
            return
        for name, kind, what in (("legs", Leg, "leg"), ("trajectories", Trajectory, "trajectory")):
            items = getattr(self, name)
            if isinstance(items, (str, bytes)) or not isinstance(items, Sequence):
                raise _refuse(f"Problem.{name}", f"expected a list, got {describe(items)}")
            if not items and not (name == "trajectories" and self.workspaces):
                # a problem needs one motion at least: a trajectory or a workspace
                what = what if name == "legs" else "trajectory or workspace"
                raise _refuse(f"Problem.{name}", f"expected at least one {what}, got an empty list")
            for k, item in enumerate(items):
                if not isinstance(item, kind):
                    raise _refuse(
                        f"Problem.{name}[{k}]", f"expected a {kind.__name__}, got {describe(item)}"
                    )
            object.__setattr__(self, name, tuple(items))
        euler = self.euler
        if (
            not isinstance(euler, str)
            or len(euler) != 3
            or not (set(euler) <= set("xyz") or set(euler) <= set("XYZ"))
            or euler[0] == euler[1]
            or euler[1] == euler[2]
        ):
            raise _refuse(
                "Problem.euler",
                "expected 3 axes from x, y, z, all upper case (intrinsic) or all lower case"
                f" (extrinsic), no two consecutive equal, such as 'ZXZ'; got {describe(euler)}",
            )

    @property
    def turns(self) -> bool:
        """Whether a required motion turns the platform: a workspace, or a reorienting path."""
        return bool(self.workspaces) or any(t.reorients for t in self.trajectories)
