"""Motions that turn: workspaces (boxes of poses) and reorienting paths.

:mod:`~hexdesign.motions.poses` samples them (the corners of a tree of cells)
and bounds what lies between the samples; :mod:`~hexdesign.motions.sets` turns
the samples into inner and outer planar sets with today's exact machinery;
:mod:`~hexdesign.motions.refine` finds the cells that bind the inner sets, and
:mod:`~hexdesign.motions.build` splits them and assembles the kinds. See
``docs/method.md``, "Motions that turn".
"""

from hexdesign.motions.build import (
    MAX_NODES,
    START,
    TurningKinds,
    band_width,
    sample_geometry,
    turning_kinds,
)
from hexdesign.motions.poses import (
    Cells,
    Grid,
    Motion,
    constant_part,
    sample_problem,
    turning_motions,
)

__all__ = [
    "MAX_NODES",
    "START",
    "Cells",
    "Grid",
    "Motion",
    "TurningKinds",
    "band_width",
    "constant_part",
    "sample_geometry",
    "sample_problem",
    "turning_kinds",
    "turning_motions",
]
