"""The package's shape (docs/architecture.md): floors, no private imports, old paths.

Read from the source with :mod:`ast`, like ``shared/tools/layout_check.py``, so that a
change that breaks the layout fails here, in the default suite.
"""

from __future__ import annotations

import ast
import importlib
import warnings
from pathlib import Path

import pytest

import hexdesign

SRC = Path(hexdesign.__file__).parent

#: The floors of docs/architecture.md, lowest first.
FLOORS = (
    "model",
    "geometry",
    "sets",
    "constraints",
    "motions",
    "regions",
    "check",
    "design",
    "studies",
    "outputs",
    "cli",
    "explore",
)


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(path: Path, name: str) -> list[tuple[str, str]]:
    """(imported module, imported name) for every import outside ``if TYPE_CHECKING``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(sub) for sub in ast.walk(node)}
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*up, *([base] if base else [])])
            found += [(base, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            found += [(a.name, "") for a in node.names]
    return [(m, n) for m, n in found if m == "hexdesign" or m.startswith("hexdesign.")]


def _floor(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2 or parts[1] not in FLOORS:
        return None
    return FLOORS.index(parts[1])


MODULES = _modules()


def test_the_floors_cover_every_package() -> None:
    tops = {m.split(".")[1] for m in MODULES if m.count(".") >= 1}
    assert tops - set(FLOORS) <= {"__main__", "examples"}, tops - set(FLOORS)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_a_module_imports_only_from_its_floor_or_below(name: str) -> None:
    mine = _floor(name)
    for module, imported in _imports(MODULES[name], name):
        target = f"{module}.{imported}" if f"{module}.{imported}" in MODULES else module
        theirs = _floor(target)
        if mine is not None and theirs is not None:
            assert theirs <= mine, f"{name} (floor {FLOORS[mine]}) imports {target}"
        if name.startswith("hexdesign.check"):
            assert not target.startswith(("hexdesign.regions", "hexdesign.sets")), (
                f"{name} imports {target}: check/ must stay independent of regions and sets"
            )


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_imports_another_modules_private_names(name: str) -> None:
    for module, imported in _imports(MODULES[name], name):
        if module in MODULES and module != name and f"{module}.{imported}" not in MODULES:
            assert not (imported.startswith("_") and not imported.startswith("__")), (
                f"{name} imports {module}.{imported}"
            )


@pytest.mark.parametrize(
    ("old", "new", "attribute"),
    [
        ("hexdesign.planar", "hexdesign.sets.planar", "quadratic_sets"),
        ("hexdesign.problem", "hexdesign.model.problem", "Problem"),
        ("hexdesign.loading", "hexdesign.model.loading", "load_problem"),
        ("hexdesign.plotting", "hexdesign.outputs.plotting", "plot_regions"),
        ("hexdesign.singularity", None, "analyse_segments"),
        ("hexdesign.singularity", None, "singularity_free_region"),
        ("hexdesign.report", None, "BoundaryAttribution"),
        ("hexdesign.output", None, "write_atomic"),
    ],
)
def test_old_module_paths_still_import_with_a_warning(
    old: str, new: str | None, attribute: str
) -> None:
    import sys

    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match="moved to"):
        module = importlib.import_module(old)
    if new is not None:
        assert module is importlib.import_module(new)
    assert callable(getattr(module, attribute))


def test_a_name_that_went_nowhere_names_the_new_places() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        module = importlib.import_module("hexdesign.singularity")
    with pytest.raises(AttributeError, match=r"hexdesign\.design\.singularity"):
        _ = module.no_such_name


def test_plotting_is_an_attribute_after_import_hexdesign() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        assert hexdesign.plotting.plot_regions is not None
