"""Whether the design's certificates run in their compiled kernels.

The kernels of :mod:`hexdesign.design.kernels` (numba) decide the conditioning and
singularity certificates several times faster than the numpy paths, but numba's
import and the kernels' load cost about 0.8 s of CPU a process: worth it for a study
of many variants, not for one design. So the kernels are used once loaded
(:func:`hexdesign.design.kernels.load`, which every study chunk and the study
workers call), the numpy paths otherwise. Both give the same answers
(``tests/design/test_kernels.py``). Checking costs no import: this module imports
nothing of numba.
"""

from __future__ import annotations

import sys

__all__ = ["active"]


def active() -> bool:
    """True when :func:`hexdesign.design.kernels.load` has run in this process."""
    kernels = sys.modules.get("hexdesign.design.kernels")
    return bool(getattr(kernels, "LOADED", False))
