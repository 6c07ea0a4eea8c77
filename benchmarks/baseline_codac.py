r"""The interval-analysis baseline: a SIVIA paving of the same region with Codac.

`Codac <https://codac.io>`_ (``pip install codac``, a benchmark-only dependency:
``pip install -e '.[bench]'``) paves a box with a *separator*: each box is
proven inside the set, outside it, or bisected until its largest side is at
most ``eps`` (``codac.pave(x0, sep, eps)``, Codac 2). The separator here is the
intersection (``SepInter``) of one ``SepInverse`` per constraint, each an
analytic function of ``x = (R1, r1)`` and the interval it must lie in:

* at every distinct path point and leg: ``|v|^2 in [-oo, rho_max^2]`` (the longest
  leg on a segment is at an end);
* on every segment and leg: ``|v(lambda*)|^2 in [rho_min^2, +oo]`` with the
  clamped closest approach ``lambda* = min(max(-v(0).d / d.d, 0), 1)``, written
  with Codac's ``min`` and ``max`` expressions;
* joint limits at every distinct point (both ends suffice, the cones being
  convex): ``v . W - c |v| in [0, +oo]``.

Interference is not modelled here (a crossing of two links at some lambda is
an existential constraint over lambda; a projection separator would do it, at
a cost far above the rest).

Accuracy: the boundary boxes of a paving at ``eps`` have sides at most
``eps``; a design is misclassified by the paving only within such a box, so
``eps = error_bound`` matches hexdesign's stated boundary error (within the
factor sqrt(2) of a box's diagonal). The paving's cost grows like ``1/eps``
(the number of boundary boxes); when that accuracy is out of reach in the
benchmark's time budget, the time is measured at coarser ``eps`` and
extrapolated with the fitted exponent, and the report says so.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexdesign.model.problem import Problem

__all__ = ["CodacPaving", "codac_available", "run_codac"]


def codac_available() -> tuple[bool, str]:
    """Whether ``codac`` imports, and its version or the reason it does not."""
    try:
        import codac
    except Exception as exc:  # ImportError, or a broken binary wheel
        return (
            False,
            f"codac is not installed ({type(exc).__name__}: {exc}); pip install -e '.[bench]'",
        )
    try:
        from importlib.metadata import version

        return True, version("codac")
    except Exception:  # pragma: no cover - metadata missing
        return True, str(getattr(codac, "__version__", "unknown"))


@dataclass(frozen=True)
class PavingResult:
    eps: float
    seconds: float
    n_boxes_inner: int
    n_boxes_boundary: int
    area_inner: float
    area_boundary: float


class CodacPaving:
    """The Codac separator of a problem's common region (lengths and joint limits).

    Parameters
    ----------
    problem
        The problem; interference is refused (see the module docstring).
    bounds
        The window ``(R1lo, r1lo, R1hi, r1hi)`` to pave.
    """

    def __init__(self, problem: Problem, bounds: tuple[float, float, float, float]) -> None:
        import codac as c
        from scipy.spatial.transform import Rotation

        from benchmarks.baseline_grid import GridBaseline

        if problem.interference is not None:
            raise NotImplementedError("the Codac baseline does not model link interference")
        self.c = c
        self.bounds = bounds
        x = c.VectorVar(2)
        R1, r1 = x[0], x[1]
        # The joint terms (v . W >= c |v|) come from the grid baseline's frames, per segment.
        grid = GridBaseline(problem, bounds, 1)
        seps = []
        k = 0
        seen: set[tuple[float, ...]] = set()
        for traj in problem.trajectories:
            path = np.asarray(traj.path, float).reshape(-1, 3)
            rot = Rotation.from_euler(problem.euler, traj.orientation, degrees=True).as_matrix()
            pairs = [(path[0], path[0])] if len(path) == 1 else list(itertools.pairwise(path))
            for p0, p1 in pairs:
                for end in (p0, p1):
                    key = (*np.round(end, 12), *np.round(rot.ravel(), 12))
                    fresh = key not in seen
                    seen.add(key)
                    for i, leg in enumerate(problem.legs):
                        v = _leg_vector(end, grid.a[i], rot @ _unit(leg.beta), R1, r1)
                        sq = c.sqr(v[0]) + c.sqr(v[1]) + c.sqr(v[2])
                        if fresh:
                            seps.append(_sep(c, x, sq, -c.oo, leg.rho_max**2))
                            for W, cc in grid.joint_terms:
                                w = W[i, k]
                                if not np.any(w):
                                    continue
                                h = v[0] * float(w[0]) + v[1] * float(w[1]) + v[2] * float(w[2])
                                expr = h - float(cc[i]) * c.sqrt(sq) if cc[i] else h
                                seps.append(_sep(c, x, expr, 0.0, c.oo))
                d = p1 - p0
                dd = float(d @ d)
                for i, leg in enumerate(problem.legs):
                    v0 = _leg_vector(p0, grid.a[i], rot @ _unit(leg.beta), R1, r1)
                    if dd > 0:
                        vd = v0[0] * float(d[0]) + v0[1] * float(d[1]) + v0[2] * float(d[2])
                        lam = c.min(c.max(-vd / dd, c.ScalarExpr(0.0)), c.ScalarExpr(1.0))
                        v = [v0[m] + lam * float(d[m]) for m in range(3)]
                    else:
                        v = v0
                    sq = c.sqr(v[0]) + c.sqr(v[1]) + c.sqr(v[2])
                    seps.append(_sep(c, x, sq, leg.rho_min**2, c.oo))
                k += 1
        self.n_constraints = len(seps)
        self.separator = c.SepInter(*seps)
        self.box = c.IntervalVector([[bounds[0], bounds[2]], [bounds[1], bounds[3]]])

    def pave(self, eps: float) -> PavingResult:
        """Pave the window at ``eps``; the time covers ``codac.pave`` alone."""
        c = self.c
        t0 = time.perf_counter()
        paving = c.pave(self.box, self.separator, eps)
        seconds = time.perf_counter() - t0
        inner = paving.boxes(c.PavingInOut.inner)
        bound = paving.boxes(c.PavingInOut.bound)
        return PavingResult(
            eps,
            seconds,
            len(inner),
            len(bound),
            float(sum(b.volume() for b in inner)),
            float(sum(b.volume() for b in bound)),
        )


def _unit(deg: float) -> NDArray[np.float64]:
    t = math.radians(deg)
    return np.array([math.cos(t), math.sin(t), 0.0])


def _leg_vector(P: Any, a: Any, q: Any, R1: Any, r1: Any) -> list[Any]:
    """``P - R1 a + r1 q`` as three Codac expressions."""
    return [float(P[m]) - float(a[m]) * R1 + float(q[m]) * r1 for m in range(3)]


def _sep(c: Any, x: Any, expr: Any, lo: float, hi: float) -> Any:
    return c.SepInverse(c.AnalyticFunction([x], expr), c.Interval(lo, hi))


def run_codac(
    problem: Problem,
    bounds: tuple[float, float, float, float],
    *,
    target_eps: float,
    eps_list: tuple[float, ...],
    budget_s: float,
    region_area: float,
) -> dict[str, Any]:
    """Pave at each ``eps`` (coarse to fine) while the time budget lasts; extrapolate to ``target_eps``.

    Returns a JSON-ready mapping: the measured points, the fitted exponent of
    ``time ~ eps^-k``, the (measured or extrapolated) time at ``target_eps``, and
    whether the pavings enclose the region's area (``inner <= area <= inner + boundary``).
    """
    ok, info = codac_available()
    if not ok:
        return {"status": "unavailable", "reason": info}
    import codac

    t0 = time.perf_counter()
    try:
        paving = CodacPaving(problem, bounds)
    except NotImplementedError as exc:
        return {"status": "unsupported", "reason": str(exc), "version": info}
    build = time.perf_counter() - t0
    paving.pave(max(eps_list) * 4)  # warm-up, excluded
    points: list[PavingResult] = []
    spent = 0.0
    for eps in sorted(eps_list, reverse=True):
        if eps < target_eps:
            continue
        res = paving.pave(eps)
        points.append(res)
        spent += res.seconds
        # The next eps costs about twice as much: stop before the budget would be overrun.
        if spent + 2.2 * res.seconds > budget_s:
            break
    eps_arr = np.array([p.eps for p in points])
    sec = np.array([p.seconds for p in points])
    if len(points) >= 2:
        k = float(-np.polyfit(np.log(eps_arr), np.log(sec), 1)[0])
        exponent_note = f"fitted on {len(points)} pavings"
    else:
        k = 1.0
        exponent_note = "assumed (one paving: boundary boxes ~ 1/eps in the plane)"
    finest = points[-1]
    measured = bool(np.isclose(finest.eps, target_eps))
    at_target = finest.seconds * (finest.eps / target_eps) ** k
    tol = 1e-6 * max(region_area, 1.0)
    encloses = all(
        p.area_inner <= region_area + tol and region_area <= p.area_inner + p.area_boundary + tol
        for p in points
    )
    return {
        "status": "ok",
        "version": info,
        "threads": int(codac.nb_threads()),
        "n_constraints": paving.n_constraints,
        "build_s": build,
        "points": [p.__dict__ for p in points],
        "exponent": k,
        "exponent_note": exponent_note,
        "target_eps": target_eps,
        "time_at_target_s": at_target,
        "extrapolated": not measured,
        "encloses_region_area": encloses,
    }
