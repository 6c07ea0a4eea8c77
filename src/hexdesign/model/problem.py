"""The problem model: a robot, its limits and the trajectories it must follow.

The objects here are frozen and validated once, by :func:`load_problem` or
:func:`parse_problem`; the rest of the library trusts them.

Conventions (see ``docs/problem-format.md``):

* angles in degrees, lengths in any one unit;
* ``OA_i = R1 (cos alpha_i, sin alpha_i, 0)`` in the base frame;
* ``CB_i = r1 (cos beta_i, sin beta_i, 0)`` in the platform frame;
* orientation ``[psi, theta, phi]`` read with ``scipy.spatial.transform.Rotation.from_euler(euler, ..., degrees=True)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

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


@dataclass(frozen=True)
class Cone:
    """A spherical joint's limit: the direction makes at most ``half_angle`` degrees with ``axis``."""

    axis: Vec3
    half_angle: float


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


#: For thick links sharing a joint: the fraction of each link, from the shared
#: joint, left out of the clearance (see :mod:`hexdesign.constraints.interference`).
#: Shared by the regions and the independent check.
JOINT_FRACTION = 0.2


@dataclass(frozen=True)
class Interference:
    """Link interference is checked; ``link_diameter`` 0 means links of no thickness."""

    link_diameter: float = 0.0


@dataclass(frozen=True)
class Window:
    """The part of the (R1, r1) plane to compute in: ``R1`` and ``r1`` are (lo, hi)."""

    R1: tuple[float, float]
    r1: tuple[float, float]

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
    workspaces: tuple[Workspace, ...] = ()

    @property
    def turns(self) -> bool:
        """Whether a required motion turns the platform: a workspace, or a reorienting path."""
        return bool(self.workspaces) or any(t.reorients for t in self.trajectories)
