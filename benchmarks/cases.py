"""The benchmark problems: a robot and N rays from one point to a sphere around it.

Every case uses the six legs of Merlet's appendix (alpha and beta below, in
degrees) with leg lengths 40 to 65, and N trajectories, each one segment at
zero orientation from ``CENTRE = (0, 0, 50)`` to a point of the sphere of radius
5 around it, the points spread by the Fibonacci (golden-angle) lattice. So N
rays are N trajectories and N segments, the shape of "thousands of
trajectories" in issue 6.

A case names the constraint kinds it asks for; the joint limits and link
interference are those of :data:`BASE_CONE`, :data:`PLATFORM_CONE` and
zero-thickness links.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hexdesign.model.problem import Cone, Interference, JointLimit, Leg, Problem, Trajectory

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.regions import Regions

ROOT = Path(__file__).resolve().parents[1]

__all__ = [
    "ALPHA",
    "BASE_CONE",
    "BETA",
    "CASES",
    "CENTRE",
    "PLATFORM_CONE",
    "RADIUS",
    "Case",
    "fibonacci_sphere",
    "rays_problem",
]

ALPHA = (35.0, 145.0, 155.0, 265.0, 275.0, 25.0)
BETA = (85.0, 95.0, 205.0, 215.0, 325.0, 335.0)
RHO_MIN, RHO_MAX = 40.0, 65.0
CENTRE = (0.0, 0.0, 50.0)
RADIUS = 5.0

#: Base joints: the leg A_i -> B_i within 30 degrees of the vertical. Alone it leaves
#: about half of the leg-length region (the legs lean up to 38 degrees there).
BASE_CONE = JointLimit(frame="radial", cone=Cone(axis=(0.0, 0.0, 1.0), half_angle=30.0))
#: Platform joints: B_i -> A_i within 35 degrees of an axis leaning inwards from -z_r
#: (radial frame: x_r points outwards through B_i). With the base cone, both cut.
PLATFORM_CONE = JointLimit(frame="radial", cone=Cone(axis=(-0.3, 0.0, -1.0), half_angle=35.0))


def fibonacci_sphere(n: int) -> NDArray[np.float64]:
    """``n`` unit vectors spread evenly on the sphere (golden-angle lattice), shape (n, 3).

    >>> u = fibonacci_sphere(64)
    >>> u.shape, bool(np.allclose(np.linalg.norm(u, axis=1), 1.0))
    ((64, 3), True)
    """
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def rays_problem(
    n: int, *, joints: tuple[str, ...] = (), interference: bool = False, name: str = ""
) -> Problem:
    """The robot with ``n`` one-segment trajectories from :data:`CENTRE` to the sphere.

    Parameters
    ----------
    n
        Number of rays (trajectories, segments).
    joints
        Joint limits to add: ``"base"`` (:data:`BASE_CONE`), ``"platform"`` (:data:`PLATFORM_CONE`).
    interference
        Ask for link interference with links of no thickness.
    """
    base = BASE_CONE if "base" in joints else None
    platform = PLATFORM_CONE if "platform" in joints else None
    legs = tuple(
        Leg(a, b, RHO_MIN, RHO_MAX, base_joint=base, platform_joint=platform)
        for a, b in zip(ALPHA, BETA, strict=True)
    )
    c = np.asarray(CENTRE)
    ends = c + RADIUS * fibonacci_sphere(n)
    trajectories = tuple(
        Trajectory(path=(CENTRE, (float(e[0]), float(e[1]), float(e[2]))), name=f"ray {k}")
        for k, e in enumerate(ends)
    )
    return Problem(
        legs=legs,
        trajectories=trajectories,
        interference=Interference(0.0) if interference else None,
        name=name or f"{n} rays",
        source="<benchmark>",
    )


@dataclass(frozen=True)
class Case:
    """One benchmark case.

    Attributes
    ----------
    id
        Short name, used on the command line (``--cases``) and in the JSON.
    n
        Number of rays (segments).
    kinds
        Constraint kinds the case asks for: ``"length"``, ``"joints"``, ``"interference"``.
    target_time
        Median time the issue asks for, in seconds (None: no target, a scaling point).
    target_memory_mb
        Peak resident memory the issue asks for, in MB (None: no target).
    repeats, quick_repeats
        Timed runs (after one warm-up run), in the full and the quick mode.
    codac
        Seconds of Codac paving in the full mode (0: the Codac baseline is not run).
    scaling
        The scaling series this case is a point of ('' if none).
    joints
        The joint limits of :func:`rays_problem` (``"base"``, ``"platform"``).
    file
        A problem file (relative to the repository) instead of the rays: the thick-link
        reproducers of issue 15 and the shipped examples.
    bounds
        The bounds computed per call: ``("plain",)``, or all three as ``region --bounds`` does.
    """

    id: str
    n: int
    kinds: tuple[str, ...]
    description: str
    target_time: float | None = None
    target_memory_mb: float | None = None
    repeats: int = 20
    quick_repeats: int = 3
    codac: float = 0.0
    scaling: str = ""
    joints: tuple[str, ...] = field(default=())
    file: str = ""
    bounds: tuple[str, ...] = ("plain",)

    def problem(self) -> Problem:
        if self.file:
            from hexdesign.model.loading import load_problem

            return load_problem(ROOT / self.file)
        return rays_problem(
            self.n, joints=self.joints, interference="interference" in self.kinds, name=self.id
        )

    def compute(self, problem: Problem) -> Regions:
        """The regions of one timed call: every bound of :attr:`bounds`; the first is returned.

        Each call starts from scratch: the thick-link quadtrees kept by an earlier call are
        forgotten (within the call, the bounds share them, as ``region --bounds`` does).
        """
        from hexdesign.constraints.interference.thick import clear_cache
        from hexdesign.regions import allowable_region

        clear_cache()

        first = allowable_region(problem, bound=self.bounds[0])  # type: ignore[arg-type]
        for bound in self.bounds[1:]:
            allowable_region(problem, bound=bound, window=first.window)  # type: ignore[arg-type]
        return first


def _thick(id: str, file: str, description: str, **kw: object) -> Case:
    """A thick-link case of issue 15 (target: under 2 s and 300 MB, the same certified bound)."""
    return Case(
        id=id,
        n=0,
        kinds=("length", "interference"),
        description=description,
        target_time=2.0,
        target_memory_mb=300.0,
        repeats=3,
        quick_repeats=1,
        file=file,
        **kw,  # type: ignore[arg-type]
    )


def _scaling(n: int, series: str, joints: tuple[str, ...], **kw: object) -> Case:
    kinds = ("length", "joints") if joints else ("length",)
    label = " + ".join(kinds).replace("length", "leg lengths").replace("joints", "joint limits")
    return Case(
        id=f"rays{n}-{series}",
        n=n,
        kinds=kinds,
        description=f"{n} rays, {label}",
        scaling=series,
        joints=joints,
        repeats=max(5, min(30, 30_000 // max(n, 1))),
        **kw,  # type: ignore[arg-type]
    )


JOINTS = ("base", "platform")

#: Every case, in the order they run. The three issue targets first.
CASES: tuple[Case, ...] = (
    Case(
        id="rays64-length",
        n=64,
        kinds=("length",),
        description="64 rays, leg lengths: common and per-leg regions",
        target_time=0.005,
        repeats=30,
        quick_repeats=5,
        codac=90.0,
    ),
    Case(
        id="rays512-length-cone-interference",
        n=512,
        kinds=("length", "joints", "interference"),
        description="512 rays, leg lengths + base cone + zero-thickness interference",
        target_time=0.150,
        repeats=15,
        joints=("base",),
    ),
    _scaling(10_000, "length-joints", JOINTS, target_time=1.5, target_memory_mb=500.0),
    # The scaling curves: 10 to 10,000 segments.
    *(_scaling(n, "length-joints", JOINTS) for n in (10, 100, 1_000)),
    _scaling(10, "length", (), codac=30.0),
    *(_scaling(n, "length", ()) for n in (100, 1_000)),
    # Leg lengths alone under the 10,000-segment budget: necessary for the target
    # above, not sufficient; it is what can be measured while joints are not implemented.
    _scaling(10_000, "length", (), target_time=1.5, target_memory_mb=500.0),
    # Thick links (issue 15): the shipped example and the three reproducers.
    _thick(
        "thick-links-example",
        "src/hexdesign/examples/thick-links.yaml",
        "thick-links example: 6 legs, 17 segments, links of diameter 3",
    ),
    _thick(
        "thick-8legs",
        "tests/data/slow_thick_links_8legs.yaml",
        "8 legs (28 pairs), 2 segments, diameter 0.447; several legs left empty",
    ),
    _thick(
        "thick-7legs-bounds",
        "tests/data/slow_thick_links_7legs.yaml",
        "7 legs, joint limits, 2 segments, diameter 2.35: plain, inner and outer (--bounds)",
        bounds=("plain", "inner", "outer"),
    ),
    _thick(
        "thick-flat",
        "tests/data/slow_flat_thick.yaml",
        "3 legs in the base plane, 1 segment, diameter 1",
    ),
)


def engine_status(case: Case, problem: Any) -> tuple[Any, str]:
    """Run the warm-up call; return (regions, '') or (None, why the case is skipped)."""
    from hexdesign.model.errors import HexdesignError

    try:
        regions = case.compute(problem)
    except (HexdesignError, NotImplementedError) as exc:
        return None, f"allowable_region raised {type(exc).__name__}: {exc}"
    missing = [k for k in case.kinds if k not in regions.kinds]
    if missing:
        return None, (
            f"the engine does not compute {', '.join(missing)} yet (left out of Regions.kinds: "
            "its constraints/ module does not apply); measured once it lands"
        )
    return regions, ""
