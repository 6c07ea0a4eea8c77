"""The compiled kernels (hexdesign.design.kernels) and the numpy paths decide the same.

The kernels are used once loaded (a study loads them); one design does not load
numba. Both paths must give the same classes, cell for cell, and the same regions.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import shapely

from hexdesign import example_problem
from hexdesign.design import kernels, singularity
from hexdesign.design.indices import condition_classes


@pytest.fixture
def compiled_off():
    before = kernels.LOADED
    kernels.load()  # compiled once, then switched off for the test
    kernels.LOADED = False
    yield
    kernels.LOADED = before


def _both(fn):
    """``fn()`` with the numpy paths, then with the kernels."""
    before = kernels.LOADED
    kernels.load()
    try:
        kernels.LOADED = False
        numpy_side = fn()
        kernels.LOADED = True
        compiled_side = fn()
    finally:
        kernels.LOADED = before
    return numpy_side, compiled_side


@pytest.mark.parametrize("name", ["demo", "merlet-both"])
def test_condition_classes_are_the_same_on_both_paths(name) -> None:
    from hexdesign.design.indices import criterion_values
    from hexdesign.regions import default_window

    problem = example_problem(name)
    win = problem.window or default_window(problem)
    rng = np.random.default_rng(2)
    (x0, x1), (y0, y1) = win.R1, win.r1
    centres = np.column_stack(
        [rng.uniform(x0 + 0.05 * (x1 - x0), x1, 3000), rng.uniform(y0, y1, 3000)]
    )
    halves = rng.uniform(0.0, 0.01 * win.size, (3000, 2))
    halves[::7] = 0.0  # points too
    kmax = float(np.median(criterion_values(problem, centres[:200], "dexterity", samples=9)))
    a, b = _both(lambda: condition_classes(problem, centres, halves, kmax, samples=9))
    assert (a == 1).sum() >= 50 and (a == -1).sum() >= 50 and (a == 0).sum() >= 10
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", ["demo", "merlet-both", "telescope-hexapod"])
def test_singularity_certificates_are_the_same_on_both_paths(name) -> None:
    problem = example_problem(name)
    if problem.turns:
        from hexdesign.motions import sample_problem

        problem = sample_problem(problem)
    from hexdesign.model.problem import Window
    from hexdesign.regions import default_window

    base = problem.window or default_window(problem)
    # Widened to negative radii: cells of both classes (R1 = 0 is singular).
    win = Window(R1=(-base.R1[1], base.R1[1]), r1=(-base.r1[1], base.r1[1]))
    poly = singularity._design_polynomials(problem, win)
    rng = np.random.default_rng(5)
    n = 600 if name == "telescope-hexapod" else 4000  # its sampled problem: many segments
    lo = rng.uniform(-1.0, 1.0, (n, 2))
    size = 2.0 ** -rng.integers(3, 9, (n, 1))
    xs = np.column_stack([lo[:, 0], np.minimum(lo[:, 0] + size[:, 0], 1.0)])
    ys = np.column_stack([lo[:, 1], np.minimum(lo[:, 1] + size[:, 0], 1.0)])
    free_np, free_c = _both(lambda: singularity._classify(poly, xs, ys))
    few = slice(0, 200)  # the numpy functions unblocked: (cells, segments, pieces, 64)
    for k in singularity.LAMBDA_PIECES:
        a = singularity._free_numpy(poly, xs[few], ys[few], singularity._pieces(k))
        b = singularity._certified_free(poly, xs[few], ys[few], singularity._pieces(k))
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(
        singularity._singular_numpy(poly, xs[few], ys[few]),
        singularity._certified_singular(poly, xs[few], ys[few]),
    )
    for x, y in zip(free_np, free_c, strict=True):
        np.testing.assert_array_equal(x, y)
    assert free_np[0].sum() >= 5 and (~free_np[0]).sum() >= 5  # free and not
    if name == "merlet-both":  # singular throughout: rare, but met
        assert free_np[1].sum() >= 1


def test_singularity_free_regions_are_the_same_on_both_paths() -> None:
    problem = example_problem("demo")
    a, b = _both(lambda: singularity.singularity_free_region(problem))
    assert not a.inner.is_empty
    assert shapely.equals_exact(shapely.normalize(a.inner), shapely.normalize(b.inner), 0.0)
    assert shapely.equals_exact(shapely.normalize(a.outer), shapely.normalize(b.outer), 0.0)


def test_one_design_does_not_load_numba() -> None:
    code = (
        "import sys, hexdesign\n"
        "c = hexdesign.best_design(hexdesign.example_problem('demo'))\n"
        "assert c.found\n"
        "print('numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_loading_the_kernels_switches_them_on(compiled_off) -> None:
    from hexdesign.design import compiled

    assert not compiled.active()
    kernels.load()
    assert compiled.active()
