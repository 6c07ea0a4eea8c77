"""Blocked products: the same as numpy's, whichever side is long."""

from __future__ import annotations

import numpy as np
import pytest

from hexdesign.sets import linalg as _linalg


@pytest.mark.parametrize("shape", [(3, 2, 4), (50_000, 3, 64), (6, 5, 40_000), (1, 1, 1)])
def test_blocked_products_equal_numpys(shape):
    p, k, q = shape
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(p, k)), rng.normal(size=(k, q))
    # equal up to the order of the k-term sums (BLAS kernels may differ by block)
    assert np.allclose(_linalg.matmul(a, b), a @ b, rtol=1e-13, atol=1e-13)
    out = np.empty((p, q))
    assert _linalg.matmul(a, b, out=out) is out
    assert np.allclose(out, a @ b, rtol=1e-13, atol=1e-13)
