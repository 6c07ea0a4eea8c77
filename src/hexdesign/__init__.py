"""hexdesign: exact design regions for Gough-Stewart platforms.

Given a robot's attachment angles, leg-length limits, passive-joint limits and the
trajectories it must follow (segments at constant platform orientation), hexdesign
computes every base radius R1 and platform radius r1 that works, per leg and for
the whole robot, as exact regions of the (R1, r1) plane (J-P. Merlet, 1995).

>>> import hexdesign
>>> problem = hexdesign.example_problem("demo")
>>> region = hexdesign.allowable_region(problem)
>>> bool(region)
True

The public names are imported lazily, so that ``import hexdesign`` and the
command-line tool start fast.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

try:
    __version__ = version("hexdesign")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

_LAZY = {
    "load_problem": "loading",
    "parse_problem": "loading",
    "problem_to_dict": "loading",
    "example_problem": "loading",
    "example_names": "loading",
    "allowable_region": "regions",
    "Regions": "regions",
    "KindRegion": "regions",
    "check_design": "check",
    "check_designs": "check",
    "Verdict": "check",
    "to_geojson": "output",
    "best_design": "design",
    "DesignChoice": "design",
    "workspace_cut": "workspace",
    "make_report": "report",
    "write_report": "report",
    "optimize_design": "optimize",
    "performance": "indices",
    "Load": "indices",
    "singularity_free_region": "singularity",
    "Problem": "problem",
    "Leg": "problem",
    "Trajectory": "problem",
    "JointLimit": "problem",
    "Cone": "problem",
    "Joints": "problem",
    "Interference": "problem",
    "Window": "problem",
    "study": "studies",
    "synthesize": "studies",
    "HexdesignError": "errors",
    "ProblemError": "errors",
    "ProblemTooLargeError": "errors",
}

__all__ = [
    "Cone",
    "DesignChoice",
    "HexdesignError",
    "Interference",
    "JointLimit",
    "Joints",
    "KindRegion",
    "Leg",
    "Load",
    "Problem",
    "ProblemError",
    "ProblemTooLargeError",
    "Regions",
    "Trajectory",
    "Verdict",
    "Window",
    "__version__",
    "allowable_region",
    "best_design",
    "check_design",
    "check_designs",
    "example_names",
    "example_problem",
    "load_problem",
    "make_report",
    "optimize_design",
    "parse_problem",
    "performance",
    "problem_to_dict",
    "singularity_free_region",
    "study",
    "synthesize",
    "to_geojson",
    "workspace_cut",
    "write_report",
]

if TYPE_CHECKING:  # pragma: no cover
    from .check import Verdict, check_design, check_designs
    from .design import DesignChoice, best_design
    from .errors import HexdesignError, ProblemError, ProblemTooLargeError
    from .indices import Load, performance
    from .loading import (
        example_names,
        example_problem,
        load_problem,
        parse_problem,
        problem_to_dict,
    )
    from .optimize import optimize_design
    from .output import to_geojson
    from .problem import Cone, Interference, JointLimit, Joints, Leg, Problem, Trajectory, Window
    from .regions import KindRegion, Regions, allowable_region
    from .report import make_report, write_report
    from .singularity import singularity_free_region
    from .studies import study, synthesize
    from .workspace import workspace_cut


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'hexdesign' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
