"""Hypothesis strategies that draw whole random problems.

:func:`problems` draws a complete :class:`~hexdesign.model.problem.Problem`, as the loader
would build it (per-leg joint limits already resolved), covering

* 1 to 8 legs with irregular attachment angles, and on purpose the special ones:
  ``beta = alpha`` (strips at zero tilt), ``beta = alpha + 180`` (``R b = -a``),
  legs sharing a base or a platform attachment (3-6 and 3-3 platforms);
* 1 to 3 trajectories, each a polyline of 1 to 4 points (a single pose, general,
  horizontal, vertical and zero-length segments, repeated points);
* every Euler convention scipy accepts (intrinsic ``ZXZ``, ``XYZ``, ... and extrinsic
  ``xyz``, ``zxz``, ...), with platform tilts up to 60 degrees: a rotation is drawn
  (level, tilted about a horizontal axis, or three small angles) and written in the
  drawn convention with scipy's ``as_euler``;
* leg limits drawn relative to the trajectories' heights, so that most legs can
  reach and most regions are neither empty nor the whole window;
* joint limits: pyramids (circumscribing a lean direction, or a few random faces)
  and cones (half-angles up to 90, exactly 90 included), both at once, in every
  frame (``radial``, ``base``, ``platform``), global and per-leg overrides (``null``
  included);
* link interference off, of no thickness, or with small link diameters (then
  attachments closer than :data:`SAME_ATTACHMENT` but not equal are made equal);
* no window (the engine's default), windows that hold the region, windows that
  cut it, windows beyond it, and windows reaching negative radii.

Everything is drawn from hypothesis primitives, so examples shrink and replay.
"""

from __future__ import annotations

import math
import warnings
from typing import Literal

import numpy as np
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hexdesign.model.problem import (
    Cone,
    Interference,
    JointLimit,
    Joints,
    Leg,
    Problem,
    Trajectory,
    Window,
)

__all__ = [
    "EULER_SEQUENCES",
    "MAX_TILT",
    "joint_limits",
    "orientations",
    "problems",
    "tilt_of",
    "trajectories",
]

Vec3 = tuple[float, float, float]

#: Every convention of ``Rotation.from_euler``: upper case intrinsic, lower case extrinsic.
EULER_SEQUENCES: tuple[str, ...] = tuple(
    a + b + c
    for case in (str.upper, str.lower)
    for a, b, c in (
        (case(x), case(y), case(z)) for x in "xyz" for y in "xyz" for z in "xyz" if x != y != z
    )
)

#: Largest platform tilt drawn, degrees (angle between the platform's and the base's z).
MAX_TILT = 60.0


def _floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


def _vec(v: np.ndarray) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def tilt_of(euler: str, orientation: Vec3) -> float:
    """The platform tilt, degrees: the angle between ``R z`` and ``z``."""
    R = Rotation.from_euler(euler, orientation, degrees=True).as_matrix()
    return math.degrees(math.acos(max(-1.0, min(1.0, float(R[2, 2])))))


@st.composite
def orientations(draw: st.DrawFn, euler: str, max_tilt: float = MAX_TILT) -> Vec3:
    """Angles ``[psi, theta, phi]`` in the convention ``euler`` whose tilt is at most ``max_tilt``."""
    mode = draw(st.sampled_from(["tilted", "small", "level", "tilted", "small", "zero"]))
    if mode == "zero":
        return (0.0, 0.0, 0.0)
    if mode == "small":
        # A composition of three rotations of at most max_tilt / 3 each turns by at
        # most max_tilt, so it tilts by at most that.
        third = max_tilt / 3.0
        return (
            draw(_floats(-third, third)),
            draw(_floats(-third, third)),
            draw(_floats(-third, third)),
        )
    spin = Rotation.from_euler("z", draw(_floats(-180.0, 180.0)), degrees=True)
    if mode == "level":
        rot = spin
    else:
        tilt = math.radians(draw(_floats(0.0, max_tilt)))
        azimuth = math.radians(draw(_floats(0.0, 360.0)))
        rot = (
            Rotation.from_rotvec(tilt * np.array([math.cos(azimuth), math.sin(azimuth), 0.0]))
            * spin
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock: any of the equivalent angle sets will do
        angles = rot.as_euler(euler, degrees=True)
    return _vec(angles)


@st.composite
def trajectories(draw: st.DrawFn, euler: str, *, max_points: int = 4) -> Trajectory:
    """A polyline of 1 to ``max_points`` platform centres at one orientation."""
    height = draw(_floats(15.0, 45.0))
    point = np.array([draw(_floats(-10.0, 10.0)), draw(_floats(-10.0, 10.0)), height])
    path = [_vec(point)]
    for _ in range(draw(st.integers(0, max_points - 1))):
        kind = draw(st.sampled_from(["general", "general", "horizontal", "vertical", "repeat"]))
        step = np.array(
            [draw(_floats(-8.0, 8.0)), draw(_floats(-8.0, 8.0)), draw(_floats(-6.0, 6.0))]
        )
        if kind == "horizontal":
            step[2] = 0.0
        elif kind == "vertical":
            step[:2] = 0.0
        elif kind == "repeat":
            step[:] = 0.0
        point = point + step
        point[2] = max(point[2], 2.0)  # the platform stays above the base
        path.append(_vec(point))
    orientation = draw(orientations(euler))
    name = draw(st.sampled_from(["", "", "T", "path 'b'"]))
    return Trajectory(path=tuple(path), orientation=orientation, name=name)


def _lean(draw: st.DrawFn, joint: Literal["base", "platform"], frame: str) -> np.ndarray:
    """A direction the joint's leg roughly follows: up from the base, down from the platform.

    In the radial frame a leg usually leans inwards at its base joint (x < 0: the base
    is the larger circle) and outwards at its platform joint.
    """
    if frame != "radial":
        x = draw(_floats(-0.6, 0.6))
    elif joint == "base":
        x = draw(_floats(-0.9, 0.3))
    else:
        x = draw(_floats(-0.3, 0.9))
    return np.array([x, draw(_floats(-0.5, 0.5)), 1.0 if joint == "base" else -1.0])


def _circumscribed(axis: np.ndarray, half: float, faces: int, phase: float) -> tuple[Vec3, ...]:
    """Outward normals of a pyramid whose faces touch the cone (axis, half) along ``faces`` generators."""
    c = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(c[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(c, helper)
    u /= np.linalg.norm(u)
    v = np.cross(c, u)
    h = math.radians(half)
    out = []
    for j in range(faces):
        t = phase + 2.0 * math.pi * j / faces
        out.append(_vec(-math.sin(h) * c + math.cos(h) * (math.cos(t) * u + math.sin(t) * v)))
    return tuple(out)


@st.composite
def joint_limits(draw: st.DrawFn, joint: Literal["base", "platform"]) -> JointLimit:
    """A pyramid, a cone or both, in the radial frame or the joint's own frame."""
    own = "base" if joint == "base" else "platform"
    frame = draw(st.sampled_from(["radial", own]))
    what = draw(st.sampled_from(["pyramid", "cone", "both"]))
    lean = _lean(draw, joint, frame)
    pyramid = cone = None
    if what in ("pyramid", "both"):
        if draw(st.integers(0, 5)) == 0:
            # A few faces of any orientation (normals of any length, none zero).
            normals = []
            for _ in range(draw(st.integers(1, 3))):
                n = np.array([draw(_floats(-1.0, 1.0)) for _ in range(3)])
                if np.linalg.norm(n) < 0.05:
                    n = n + np.array([0.0, 0.0, 0.5])
                normals.append(_vec(n * draw(st.sampled_from([1.0, 0.1, 30.0]))))
            pyramid = tuple(normals)
        else:
            pyramid = _circumscribed(
                lean, draw(_floats(20.0, 60.0)), draw(st.integers(3, 6)), draw(_floats(0.0, 6.3))
            )
    if what in ("cone", "both"):
        # Mostly wide enough for the leg to stay inside along a path; sometimes narrow.
        low = 15.0 if frame == "radial" else 25.0
        half = draw(
            st.one_of(_floats(low, 90.0), st.just(90.0), _floats(80.0, 90.0), _floats(3.0, low))
        )
        cone = Cone(axis=_vec(lean), half_angle=half)
    return JointLimit(frame=frame, pyramid=pyramid, cone=cone)  # type: ignore[arg-type]


def _angle(draw: st.DrawFn) -> float:
    return draw(
        st.one_of(_floats(0.0, 360.0), st.sampled_from([0.0, 30.0, 90.0, 120.0, 180.0, 270.0]))
    )


@st.composite
def _legs(
    draw: st.DrawFn, n: int, heights: tuple[float, float]
) -> list[tuple[float, float, float, float]]:
    """(alpha, beta, rho_min, rho_max) of ``n`` legs; limits relative to the heights (low, high)."""
    low, high = heights
    shared_limits = draw(st.booleans())
    limits = None
    out: list[tuple[float, float, float, float]] = []
    for i in range(n):
        alpha = _angle(draw)
        mode = draw(st.sampled_from(["free", "free", "free", "same", "opposite", "near", "share"]))
        beta = _angle(draw)
        if mode == "same":
            beta = alpha
        elif mode == "opposite":
            beta = (alpha + 180.0) % 360.0
        elif mode == "near":
            beta = alpha + draw(_floats(-3.0, 3.0))
        elif mode == "share" and i > 0:
            # A 3-6 or 3-3 platform: this leg shares an attachment with an earlier one.
            other = out[draw(st.integers(0, i - 1))]
            if draw(st.booleans()):
                alpha = other[0]
            else:
                beta = other[1]
        if limits is None or not shared_limits:
            rho_max = high + draw(_floats(1.0, 30.0))
            rho_min = min(low * draw(_floats(0.0, 1.2)), rho_max - 0.5)
            limits = (max(rho_min, 0.0), rho_max)
        out.append((alpha, beta, *limits))
    return out


#: Attachments (and orientation angles) closer than this, in degrees, to a special
#: value but not equal are made equal when links are checked. Links of no thickness
#: from nearly the same joints, or with R b = -a up to 1e-9 rad, pass within rounding
#: of each other: whether they meet is decided by rounding, and the engine, the check
#: and bruteforce_interference.py each decide it their own way. (The brute force takes
#: links closer than 1e-6 rad to parallel as parallel: at R1 = 0.4 and legs of 15 that
#: is attachments 0.002 degrees apart.)
SAME_ATTACHMENT = 0.1


# Snapped attachments are multiples of 2^-32 degrees (see _snap_attachments).
_GRID = 2.0**32


def _gap(a: float, b: float) -> float:
    """The angle between two directions given in degrees, in [0, 180]."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


def _near(a: float, b: float) -> bool:
    """Whether two angles (degrees) differ, by less than :data:`SAME_ATTACHMENT`."""
    return 0.0 < _gap(a, b) < SAME_ATTACHMENT


def _unsnapped(legs: tuple[Leg, ...]) -> list[str]:
    """The attachments of ``legs`` that :func:`_snap_attachments` would still make equal."""
    out = []
    for i, leg in enumerate(legs):
        for shift in (0.0, 180.0):
            if _near(leg.beta, leg.alpha + shift):
                out.append(f"leg {i + 1}: beta {leg.beta!r} ~ alpha {leg.alpha!r} + {shift:g}")
        for j, other in enumerate(legs[:i]):
            if _near(leg.alpha, other.alpha):
                out.append(f"legs {j + 1}, {i + 1}: alpha {other.alpha!r} ~ {leg.alpha!r}")
            if _near(leg.beta, other.beta):
                out.append(f"legs {j + 1}, {i + 1}: beta {other.beta!r} ~ {leg.beta!r}")
    return out


def _clusters(values: list[float]) -> list[tuple[int, float]]:
    """For the alphas then betas of ``n`` legs, each angle's cluster (its first member) and
    its offset from it (a multiple of 180), as :func:`_snap_attachments` describes."""
    n = len(values) // 2
    parent = list(range(2 * n))
    shift = [0.0] * (2 * n)  # value[k] = value[parent[k]] + shift[k] (mod 360)

    def find(k: int) -> tuple[int, float]:
        total = 0.0
        while parent[k] != k:
            total += shift[k]
            k = parent[k]
        return k, total

    def join(k: int, m: int, offset: float) -> None:
        # value[k] ~ value[m] + offset
        (rk, sk), (rm, sm) = find(k), find(m)
        if rk == rm:
            assert _gap(sk, sm + offset) == 0.0, "a cluster wraps half a turn"
            return
        if rk < rm:
            parent[rm], shift[rm] = rk, (sk - sm - offset) % 360.0
        else:
            parent[rk], shift[rk] = rm, (sm + offset - sk) % 360.0

    def close(a: float, b: float) -> bool:
        return _gap(a, b) < SAME_ATTACHMENT

    for i in range(n):
        for j in range(i):
            if close(values[i], values[j]):
                join(i, j, 0.0)
            if close(values[n + i], values[n + j]):
                join(n + i, n + j, 0.0)
        for offset in (0.0, 180.0):
            if close(values[n + i], values[i] + offset):
                join(n + i, i, offset)
    return [find(k) for k in range(2 * n)]


def _snap_attachments(legs: tuple[Leg, ...]) -> tuple[Leg, ...]:
    """Near-equal attachments made equal: between legs, and ``beta`` to ``alpha`` or ``alpha + 180``.

    The relations are those of :func:`_unsnapped`: ``alpha_i ~ alpha_j``, ``beta_i ~ beta_j``
    and ``beta_i ~ alpha_i (+ 180)``. Snapping them one after the other can undo an earlier
    one (a beta snapped to another leg's, then to its own alpha, a hair away), so the
    attachments are clustered instead: each relation closer than :data:`SAME_ATTACHMENT`
    (or equal up to a turn) joins two angles into one cluster, at a fixed offset of 0 or
    180 degrees, and every angle of a cluster of several is set to its first member's
    (alphas first, in leg order; on a grid of ``2^-32`` degrees) plus its offset, reduced
    to [0, 360). That can bring two clusters within the threshold, so it is repeated
    until nothing changes: each repetition that changes an angle merges clusters, so
    there are at most ``2 n`` rounds.
    Afterwards :func:`_unsnapped` finds nothing, and attachments equal up to a turn are
    equal as floats.
    """
    n = len(legs)
    values = [leg.alpha for leg in legs] + [leg.beta for leg in legs]  # alphas, then betas
    for _ in range(2 * n + 1):
        roots = _clusters(values)
        size = [0] * (2 * n)
        for r, _ in roots:
            size[r] += 1
        new = list(values)
        for k, (r, s) in enumerate(roots):
            if size[r] > 1:
                # On a grid of 2^-32 degrees in [0, 360), adding 180 and reducing are exact:
                # a beta set to alpha + 180 is alpha + 180.0 to the last bit, and equal
                # directions are equal floats.
                root = round((values[r] % 360.0) * _GRID) / _GRID % 360.0
                new[k] = (root + s) % 360.0
        if new == values:
            break
        values = new
    out = tuple(
        Leg(values[i], values[n + i], leg.rho_min, leg.rho_max, leg.base_joint, leg.platform_joint)
        for i, leg in enumerate(legs)
    )
    assert not _unsnapped(out), _unsnapped(out)
    return out


def _snap_orientation(trajectory: Trajectory) -> Trajectory:
    """Angles below :data:`SAME_ATTACHMENT` made 0: ``R b = -a`` up to 1e-9 rad is no test case."""
    angles = tuple(0.0 if abs(a) < SAME_ATTACHMENT else a for a in trajectory.orientation)
    return Trajectory(trajectory.path, angles, trajectory.name)  # type: ignore[arg-type]


WindowMode = Literal["default", "holds", "cuts", "beyond", "negative"]


def _window(draw: st.DrawFn, reach: float, mode: WindowMode) -> Window | None:
    if mode == "default":
        return None
    if mode == "holds":
        # Radii beyond 2 reach leave every leg too long (unless R b = a, where the
        # region is a band: then the window cuts it, which is fine too).
        size = 2.0 * reach * draw(_floats(1.0, 1.5))
        return Window(R1=(0.0, size), r1=(0.0, size))
    if mode == "cuts":
        lo = [draw(_floats(0.0, reach)), draw(_floats(0.0, reach))]
        side = [draw(_floats(0.05, 1.0)) * reach, draw(_floats(0.05, 1.0)) * reach]
        return Window(R1=(lo[0], lo[0] + side[0]), r1=(lo[1], lo[1] + side[1]))
    if mode == "beyond":
        lo = draw(_floats(2.5, 4.0)) * reach
        return Window(R1=(lo, lo + reach), r1=(0.0, reach))
    half = draw(_floats(0.3, 1.5)) * reach
    return Window(R1=(-half, half), r1=(-half, half))


@st.composite
def problems(
    draw: st.DrawFn,
    *,
    min_legs: int = 1,
    max_legs: int = 8,
    max_trajectories: int = 3,
    max_points: int = 4,
    joints: bool | None = None,
    interference: bool | Literal["zero", "thick"] | None = False,
    windows: tuple[WindowMode, ...] = ("default", "holds", "holds", "cuts", "beyond", "negative"),
) -> Problem:
    """A whole random problem (see the module docstring for what it covers).

    Parameters
    ----------
    min_legs, max_legs, max_trajectories, max_points
        Sizes: ``min_legs`` to ``max_legs`` legs, 1 to ``max_trajectories`` trajectories of 1 to
        ``max_points`` points.
    joints
        True: at least one joint limit; False: none; None: either.
    interference
        False: off; True: of no thickness or thick; ``"zero"`` or ``"thick"``: that
        one; None: any of these.
    windows
        The window modes to draw from: ``"default"`` (no window: the engine's),
        ``"holds"`` (a square from 0 holding every allowed design), ``"cuts"`` (a box
        that cuts the region), ``"beyond"`` (radii too large for any leg),
        ``"negative"`` (centred on the origin).
    """
    euler = draw(st.sampled_from(EULER_SEQUENCES))
    trajs = tuple(
        draw(trajectories(euler, max_points=max_points))
        for _ in range(draw(st.integers(1, max_trajectories)))
    )
    z = [p[2] for t in trajs for p in t.path]
    far = max(math.dist(p, (0.0, 0.0, 0.0)) for t in trajs for p in t.path)
    n_legs = draw(st.integers(min_legs, max_legs))
    specs = draw(_legs(n_legs, (min(z), max(z))))

    use_joints = draw(st.integers(0, 2)) > 0 if joints is None else joints
    glob = Joints()
    own: list[dict[str, JointLimit | None]] = [{} for _ in range(n_legs)]
    if use_joints:
        glob = Joints(
            base=draw(st.none() | joint_limits("base")),
            platform=draw(st.none() | joint_limits("platform")),
        )
        for entry in own:
            for key, joint in (("base_joint", "base"), ("platform_joint", "platform")):
                choice = draw(st.sampled_from(["global", "global", "global", "own", "none"]))
                if choice == "own":
                    entry[key] = draw(joint_limits(joint))  # type: ignore[arg-type]
                elif choice == "none":
                    entry[key] = None
    legs = tuple(
        Leg(
            alpha=a,
            beta=b,
            rho_min=lo,
            rho_max=hi,
            base_joint=own[i].get("base_joint", glob.base),
            platform_joint=own[i].get("platform_joint", glob.platform),
        )
        for i, (a, b, lo, hi) in enumerate(specs)
    )
    if use_joints and not any(leg.base_joint or leg.platform_joint for leg in legs):
        first = legs[0]
        limit = draw(joint_limits("base"))
        legs = (Leg(first.alpha, first.beta, first.rho_min, first.rho_max, limit, None), *legs[1:])

    which = interference
    if which is None:
        which = draw(st.sampled_from([False, "zero", "thick"]))
    elif which is True:
        which = draw(st.sampled_from(["zero", "thick"]))
    links = None
    if which == "zero":
        links = Interference(0.0)
    elif which == "thick":
        links = Interference(draw(_floats(0.2, 2.0)))
    if links is not None:
        legs = _snap_attachments(legs)
        trajs = tuple(_snap_orientation(t) for t in trajs)

    reach = max(leg.rho_max for leg in legs) + far
    window = _window(draw, reach, draw(st.sampled_from(windows)))
    return Problem(
        legs=legs,
        trajectories=trajs,
        euler=euler,
        joints=glob,
        interference=links,
        window=window,
        name=draw(st.sampled_from(["", "random robot"])),
        source="<hypothesis>",
    )
