"""Small dense products that stay on one OpenBLAS thread.

OpenBLAS splits a matrix product over its threads once it is large enough; for the
thin products here (a few columns by many rows, or the reverse) the threads cost
far more than they save, tens of times more on a loaded machine. So products are
made in blocks of at most :data:`GEMM_SIZE` multiply-adds, below OpenBLAS's
threading threshold.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["GEMM_SIZE", "matmul"]

#: Multiply-adds per product below which OpenBLAS stays on one thread.
GEMM_SIZE = 1 << 17


def matmul(
    a: NDArray[np.float64], b: NDArray[np.float64], out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """``a @ b`` for 2-D ``a`` (p, k) and ``b`` (k, q), by blocks of ``a``'s rows or ``b``'s
    columns (whichever is longer), each product at most :data:`GEMM_SIZE` multiply-adds.

    >>> a, b = np.arange(6.0).reshape(3, 2), np.ones((2, 4))
    >>> bool(np.array_equal(matmul(a, b), a @ b))
    True
    """
    p, k = a.shape
    q = b.shape[1]
    if out is None:
        out = np.empty((p, q))
    if p * k * q <= GEMM_SIZE:
        np.matmul(a, b, out=out)
    elif p >= q:
        step = max(1, GEMM_SIZE // max(1, k * q))
        for lo in range(0, p, step):
            np.matmul(a[lo : lo + step], b, out=out[lo : lo + step])
    else:
        step = max(1, GEMM_SIZE // max(1, p * k))
        for lo in range(0, q, step):
            np.matmul(a, b[:, lo : lo + step], out=out[:, lo : lo + step])
    return out
