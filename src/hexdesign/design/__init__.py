"""Choosing and judging a design inside the allowable region.

* :mod:`~hexdesign.design.choice`: the deepest design and its tolerance (:func:`best_design`);
* :mod:`~hexdesign.design.attribution`: which constraint bounds the region where;
* :mod:`~hexdesign.design.workspace`: the workspace cuts of one design;
* :mod:`~hexdesign.design.singularity`: the certified singularity-free region;
* :mod:`~hexdesign.design.indices`: performance indices (dexterity, accuracy, force, velocity);
* :mod:`~hexdesign.design.optimize`: the best design for one criterion.

``from hexdesign.design import best_design`` keeps working (the names of
:mod:`~hexdesign.design.choice`, imported on first use).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["DesignChoice", "best_design"]


def __getattr__(name: str) -> Any:
    choice = importlib.import_module("hexdesign.design.choice")
    if name in choice.__all__:
        return getattr(choice, name)
    raise AttributeError(f"module 'hexdesign.design' has no attribute {name!r}")
