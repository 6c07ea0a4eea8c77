"""Motions that turn: the region and the check of a motion base, against sampled brute force.

Run ``python -m benchmarks.motions`` (about a minute). The case is the packaged
example ``motion-base``: six legs, lengths and cones, a workspace of +-12 degrees
about all three axes (pivot: the driver's head, 1 m above the platform) with
+-0.1 m of heave.

* **region**: ``allowable_region(bound="inner")`` at ``tolerance=1e-4`` (both bounds
  are computed inside; the gap between them, ``Regions.gap``, the robot's, is printed
  relative to the window, with the legs' widest band, ``Regions.leg_gaps``), with the
  default node budget ``hexdesign.motions.MAX_NODES``.
* **the (time, gap) curve**: the same at other node budgets (``--budgets``, at
  ``--tolerance``; ``--curve-only`` stops after it) (wall and CPU seconds of one
  run; the sample rotations reached; the gap and the error bound), for the
  refinement's cost of precision.
* **the target**: the issue asks for an *error bound* of 1e-4 of the window, and
  ``Regions.error_bound = eps + gap + snap terms`` with ``eps = tolerance * size``:
  at ``tolerance=1e-4`` it cannot be under 1e-4 whatever the gap, so the target is
  measured at the default tolerance (``1e-5``: the polygons then leave a band of up to
  ``2.5e-5``), at the default budget and at 4000 rotations: the median wall time of 3
  runs (the time a user waits; the threads of ``HEXDESIGN_THREADS``, by default the
  cores, :mod:`hexdesign.sets.threads`) against 2 s, and their CPU time.
* **check**: ``check_design`` of one design of the inner region (median of runs).
* **sampled brute force of equal guarantee**: a sampled check certifies a margin
  only through a Lipschitz bound: poses spaced ``delta`` apart leave
  ``|dv/dp| delta / 2`` unknown between them, with ``|dv/dp| <= |q| + r1`` per
  radian. For the check's own tolerance (``1e-9 rho_max``) that is a grid of
  ``(width |dv/dp| / (2 tol))^3`` rotations (times the heave's corners); its time is
  extrapolated from the measured cost of evaluating 2e5 poses with numpy. For the
  region, a sampled region of the same gap needs such a check at every design of
  a grid of spacing ``gap`` over the window: extrapolated the same way, with
  poses spaced for the gap's margin.
"""

from __future__ import annotations

import statistics
import time

import numpy as np


def _median_time(fn, repeats: int) -> float:
    fn()
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t)
    return statistics.median(samples)


def _pose_cost(problem, n: int = 200_000) -> float:
    """Seconds per pose of a plain numpy evaluation of the six legs' lengths and cones."""
    from scipy.spatial.transform import Rotation

    ws = problem.workspaces[0]
    rng = np.random.default_rng(0)
    ang = rng.uniform(-12, 12, (n, 3))
    q = np.array(ws.pivot)
    a = np.array(
        [[np.cos(np.radians(leg.alpha)), np.sin(np.radians(leg.alpha)), 0] for leg in problem.legs]
    )
    b = np.array(
        [[np.cos(np.radians(leg.beta)), np.sin(np.radians(leg.beta)), 0] for leg in problem.legs]
    )

    def run() -> None:
        R = Rotation.from_euler("XYZ", ang, degrees=True).as_matrix()
        C = np.array(ws.centre) + q - R @ q
        v = C[:, None, :] + 1.0 * np.einsum("nij,lj->nli", R, b) - 1.5 * a[None]
        n_ = np.linalg.norm(v, axis=-1)
        _ = (n_ < 2.62) & (n_ > 1.62) & (v[..., 2] > np.cos(np.radians(45)) * n_)

    return _median_time(run, 3) / n


def _region(problem, tolerance: float, repeats: int = 1):
    """The inner region from scratch: (regions, wall seconds, CPU seconds, sample
    rotations reached), the times the medians of ``repeats`` runs."""
    import hexdesign
    from hexdesign.regions import _cached_turning

    walls, cpus = [], []
    for _ in range(repeats):
        _cached_turning.cache_clear()
        t = time.perf_counter()
        c = time.process_time()
        r = hexdesign.allowable_region(problem, tolerance=tolerance, bound="inner")
        cpus.append(time.process_time() - c)
        walls.append(time.perf_counter() - t)
    turning = _cached_turning(problem, r.window.bounds, tolerance * r.window.size)[0]
    return r, statistics.median(walls), statistics.median(cpus), turning.nodes


def main(argv: list[str] | None = None) -> None:
    import argparse
    import os

    parser = argparse.ArgumentParser(prog="python -m benchmarks.motions")
    parser.add_argument(
        "--tolerance", type=float, default=1e-4, help="the curve's tolerance (default 1e-4)"
    )
    parser.add_argument(
        "--budgets",
        type=int,
        nargs="+",
        default=[1000, 2000, 3000, 4000, 8000],
        help="the curve's node budgets",
    )
    parser.add_argument(
        "--curve-only", action="store_true", help="the (time, gap) curve alone, then stop"
    )
    args = parser.parse_args(argv)

    import hexdesign
    from hexdesign.check import check_design
    from hexdesign.check.motions import TOLERANCE
    from hexdesign.motions import build
    from hexdesign.regions import _cached_turning

    problem = hexdesign.example_problem("motion-base")
    tolerance = 1e-4
    print(f"load average {os.getloadavg()[0]:.2f}")
    print("motion base, +-12 deg on 3 axes, heave +-0.1 m, 6 legs, lengths and cones")
    hexdesign.allowable_region(problem, tolerance=1e-2, bound="inner")  # imports, outside the times
    budget = build.MAX_NODES
    print(f"curve at tolerance {args.tolerance:g}:")
    for nodes in args.budgets:
        build.MAX_NODES = nodes
        r, wall, cpu, reached = _region(problem, args.tolerance)
        print(
            f"  budget {nodes:5d} nodes: {wall:5.2f} s wall, {cpu:5.2f} s CPU, {reached:5d} rotations, "
            f"gap {r.gap / r.window.size:.2e}, error bound {r.error_bound / r.window.size:.2e}"
            f" of the window (legs' widest band {max(r.leg_gaps) / r.window.size:.2e})"
        )
    build.MAX_NODES = budget
    print(f"load average {os.getloadavg()[0]:.2f}")
    if args.curve_only:
        return
    _cached_turning.cache_clear()
    t = time.perf_counter()
    c = time.process_time()
    inner = hexdesign.allowable_region(problem, tolerance=tolerance, bound="inner")
    t_region = time.perf_counter() - t
    cpu_region = time.process_time() - c
    size = inner.window.size
    print(
        f"region (inner, tolerance {tolerance:g}, budget {budget} nodes): {t_region:.2f} s wall, "
        f"{cpu_region:.2f} s CPU (one run; target 2 s)"
    )
    print(
        f"  window size {size:.4g} m, gap inner/outer {inner.gap:.3g} m = {inner.gap / size:.2e} "
        f"of the window (the robot's region; the legs' widest {max(inner.leg_gaps) / size:.2e})"
    )
    print(
        f"  error bound {inner.error_bound:.3g} m = {inner.error_bound / size:.2e} of the window "
        f"(target 1e-4; it is at least the tolerance, {tolerance:g})"
    )
    print(f"  inner area {inner.area:.4g} m^2")
    from hexdesign.regions import DEFAULT_TOLERANCE
    from hexdesign.sets.threads import thread_count

    fine = DEFAULT_TOLERANCE
    for nodes in sorted({budget, 4000}):
        build.MAX_NODES = nodes
        r, wall, cpu, reached = _region(problem, fine, repeats=3)
        bound_ok = r.error_bound <= 1e-4 * r.window.size
        met = (
            "met"
            if bound_ok and wall <= 2.0
            else ("error bound met, time not" if bound_ok else "not met")
        )
        print(
            f"target: tolerance {fine:g}, budget {nodes}: {wall:.2f} s wall (median of 3, "
            f"{thread_count()} threads), {cpu:.2f} s CPU, {reached} rotations, "
            f"gap {r.gap / r.window.size:.2e}, error bound {r.error_bound / r.window.size:.2e} "
            f"of the window: {met}"
        )
    build.MAX_NODES = budget
    point = inner.common.representative_point()
    R1, r1 = point.x, point.y
    verdict = check_design(problem, R1, r1)
    t_check = _median_time(lambda: check_design(problem, R1, r1), 7)
    print(
        f"check of ({R1:.4f}, {r1:.4f}): {'VALID' if verdict.valid else 'not valid'}, margin {verdict.margin:.4g}, "
        f"median {1000 * t_check:.1f} ms (target 50 ms)"
    )
    per_pose = _pose_cost(problem)
    ws = problem.workspaces[0]
    lipschitz = float(np.linalg.norm(ws.pivot)) + r1  # |dv/dp| per radian
    width = np.radians(24.0)
    tol = TOLERANCE * max(leg.rho_max for leg in problem.legs)
    per_axis = width * lipschitz / (2 * tol)
    poses = per_axis**3 * 2  # two heave corners
    t_brute = poses * per_pose
    print(
        f"sampled check of equal guarantee ({tol:.2g} m): {poses:.3g} poses x {per_pose * 1e9:.0f} ns "
        f"= {t_brute:.3g} s (extrapolated); ratio {t_brute / t_check:.3g}"
    )
    per_axis_r = width * lipschitz / (2 * max(inner.gap, 1e-12) / 2)
    designs = (size / max(inner.gap, 1e-12)) ** 2
    t_brute_r = designs * per_axis_r**3 * 2 * per_pose
    print(
        f"sampled region of equal gap: {designs:.3g} designs x {per_axis_r**3 * 2:.3g} poses "
        f"= {t_brute_r:.3g} s (extrapolated); ratio {t_brute_r / t_region:.3g}"
    )


if __name__ == "__main__":
    main()
