"""Imported first in a local worker process: one BLAS thread, hexdesign's engine loaded.

The local pool's forkserver preloads this module, so that every worker forked
from it starts with the engine imported (and a second pool in the same process
starts at once). The thread variables are set, unless the user set them, before
numpy is first imported; hexdesign's own products already keep to one thread
(:mod:`hexdesign._linalg`), this covers the rest of numpy and scipy.
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import hexdesign.design  # noqa: E402
import hexdesign.indices  # noqa: E402
import hexdesign.regions  # noqa: E402

__all__: list[str] = []

# the modules above are imported for their side effect (loaded once, in the forkserver)
_LOADED = (hexdesign.design, hexdesign.indices, hexdesign.regions)
