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
import importlib.abc
import importlib.util
import sys
import types
import warnings
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

try:
    __version__ = version("hexdesign")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

_LAZY = {
    "load_problem": "model.loading",
    "parse_problem": "model.loading",
    "problem_to_dict": "model.loading",
    "example_problem": "model.loading",
    "example_names": "model.loading",
    "allowable_region": "regions",
    "Regions": "regions",
    "KindRegion": "regions",
    "check_design": "check",
    "check_designs": "check",
    "check_table": "check",
    "DesignTable": "check",
    "Verdict": "check",
    "save_problem": "outputs.files",
    "to_geojson": "outputs.geojson",
    "best_design": "design.choice",
    "DesignChoice": "design.choice",
    "workspace_cut": "design.workspace",
    "make_report": "outputs.report",
    "write_report": "outputs.report",
    "optimize_design": "design.optimize",
    "performance": "design.indices",
    "Load": "design.indices",
    "singularity_free_region": "design.singularity",
    "Problem": "model.problem",
    "Leg": "model.problem",
    "Trajectory": "model.problem",
    "JointLimit": "model.problem",
    "Cone": "model.problem",
    "Joints": "model.problem",
    "Interference": "model.problem",
    "Window": "model.problem",
    "study": "studies",
    "synthesize": "studies",
    "HexdesignError": "model.errors",
    "ProblemError": "model.errors",
    "ProblemTooLargeError": "model.errors",
}

__all__ = [
    "Cone",
    "DesignChoice",
    "DesignTable",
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
    "check_table",
    "example_names",
    "example_problem",
    "load_problem",
    "make_report",
    "optimize_design",
    "parse_problem",
    "performance",
    "problem_to_dict",
    "save_problem",
    "singularity_free_region",
    "study",
    "synthesize",
    "to_geojson",
    "workspace_cut",
    "write_report",
]

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.check import DesignTable, Verdict, check_design, check_designs, check_table
    from hexdesign.design.choice import DesignChoice, best_design
    from hexdesign.design.indices import Load, performance
    from hexdesign.design.optimize import optimize_design
    from hexdesign.design.singularity import singularity_free_region
    from hexdesign.design.workspace import workspace_cut
    from hexdesign.model.errors import HexdesignError, ProblemError, ProblemTooLargeError
    from hexdesign.model.loading import (
        example_names,
        example_problem,
        load_problem,
        parse_problem,
        problem_to_dict,
    )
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
    from hexdesign.outputs.files import save_problem
    from hexdesign.outputs.geojson import to_geojson
    from hexdesign.outputs.report import make_report, write_report
    from hexdesign.regions import KindRegion, Regions, allowable_region
    from hexdesign.studies import study, synthesize


#: Module paths of hexdesign 0.1, before the packages: each still imports, as the
#: module that replaced it (one target) or as a view of the modules its names went
#: to (several), with a DeprecationWarning naming the new place.
_MOVED: dict[str, tuple[str, ...]] = {
    "problem": ("model.problem",),
    "loading": ("model.loading",),
    "errors": ("model.errors",),
    "planar": ("sets.planar",),
    "overlay": ("sets.overlay",),
    "conics": ("sets.conics",),
    "workspace": ("design.workspace",),
    "indices": ("design.indices",),
    "optimize": ("design.optimize",),
    "plotting": ("outputs.plotting",),
    "singularity": ("design.singularity", "check.singularity", "check", "outputs.geojson"),
    "output": ("outputs.geojson", "outputs.files"),
    "report": ("outputs.report", "design.attribution"),
    "cli_design": ("cli.design", "cli.report", "cli.figures"),
    "cli_optimize": ("cli.optimize",),
}


def __getattr__(name: str) -> Any:
    if name in _MOVED:
        # hexdesign.plotting and the other old module paths, as attributes
        return importlib.import_module(f"{__name__}.{name}")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'hexdesign' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


class _MovedModule(types.ModuleType):
    """An old module path whose names went to several modules: looked up in order."""

    def __init__(self, name: str, targets: tuple[str, ...]) -> None:
        super().__init__(name)
        self.__targets = targets

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        for target in self.__targets:
            module = importlib.import_module(target)
            if hasattr(module, attr):
                return getattr(module, attr)
        places = ", ".join(self.__targets)
        raise AttributeError(
            f"{self.__name__}.{attr} is gone: the module moved to {places}, "
            f"which have no {attr!r} (see docs/architecture.md)"
        )


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``hexdesign.planar`` and the other old paths of :data:`_MOVED`."""

    def find_spec(self, fullname: str, path: Any, target: Any = None) -> Any:
        prefix, _, old = fullname.rpartition(".")
        if prefix != __name__ or old not in _MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: Any) -> types.ModuleType:
        targets = tuple(f"{__name__}.{t}" for t in _MOVED[spec.name.rpartition(".")[2]])
        warnings.warn(
            f"{spec.name} moved to {' and '.join(targets)}; the old path is kept for "
            "compatibility (see docs/architecture.md)",
            DeprecationWarning,
            stacklevel=2,
        )
        if len(targets) == 1:
            return importlib.import_module(targets[0])
        return _MovedModule(spec.name, targets)

    def exec_module(self, module: types.ModuleType) -> None:
        return None


sys.meta_path.append(_MovedFinder())
