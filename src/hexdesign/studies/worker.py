"""Imported first in a local worker process: one BLAS thread, hexdesign's engine loaded.

The local pool's forkserver preloads this module, so that every worker forked
from it starts with the engine imported (and a second pool in the same process
starts at once). The thread variables are set, unless the user set them, before
numpy is first imported; hexdesign's own products already keep to one thread,
this covers the rest of numpy and scipy, and hexdesign's own threads
(``HEXDESIGN_THREADS``, :mod:`hexdesign.sets.threads`: the workers already fill the cores).
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "HEXDESIGN_THREADS"):
    os.environ.setdefault(_name, "1")

import hexdesign  # noqa: E402
import hexdesign.design.kernels  # noqa: E402

__all__: list[str] = []

# Touching the public names imports their modules (hexdesign's lazy imports), whatever
# the package layout: what every variant needs is loaded once, here.
_LOADED = (
    hexdesign.parse_problem,
    hexdesign.allowable_region,
    hexdesign.best_design,
    hexdesign.performance,
)
# numba's own start and the conditioning kernel's code (about 0.7 s), once for all workers
hexdesign.design.kernels.load()
