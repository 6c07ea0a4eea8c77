r"""The brute-force baseline: a grid of designs, each checked in closed form, vectorised.

For every design ``(R1, r1)`` of an ``n`` x ``n`` grid of cell centres over the
window, and every leg ``i`` and segment ``C(lambda) = P0 + lambda d`` (lambda in
[0, 1]) at orientation ``R``, the leg vector is affine in lambda,

.. math:: v(\lambda) = P_0 + \lambda d - R_1 a_i + r_1 q_i, \qquad q_i = R b_i,

so each constraint has a closed-form test on the segment, written here from the
3-D geometry and sharing no code with hexdesign's region engine (only the
problem dataclasses are used):

* **lengths**: ``rho^2(lambda)`` is a convex quadratic: the longest leg is at an
  end, the shortest at the clamped closest approach
  ``lambda* = clip(-v(0).d / d.d, 0, 1)``;
* **joint limits** (cones of half-angle <= 90 degrees and pyramids): the allowed
  directions form a convex cone, and ``v(lambda)`` runs along a segment between
  ``v(0)`` and ``v(1)``, so the leg is within the limit all along iff it is at
  both ends. A base joint limits ``v``; a platform joint limits ``-R^T v`` in the
  platform frame;
* **interference of links of no thickness** (pairs ``i < j``): the lines
  ``A_i B_i`` and ``A_j B_j`` are coplanar iff
  ``det(v_i, v_j, A_j - A_i) = R1 r1 (v_i(lambda) . n) = 0`` with
  ``n = (q_j - q_i) x (a_j - a_i)``, affine in lambda: one root ``lambda_c``;
  at it the links cross iff the intersection parameters ``t``, ``s`` of both
  segments lie in [0, 1]. When ``n = 0`` (``A_iA_j`` parallel to ``B_iB_j``: a
  trapezoid, coplanar at every lambda) the links cross iff the trapezoid is
  crossed, ``(a_j - a_i) . (q_j - q_i) < 0``.

Every test is evaluated with numpy over a chunk of designs times every
(leg, segment) at once, with in-place arithmetic on cache-sized work arrays and
the per-problem coefficients computed once. The expansions
``|v|^2 = R1^2 + r1^2 + |P|^2 - 2 R1 a.P + 2 r1 q.P - 2 R1 r1 a.q`` (unit ``a``, ``q``)
keep the arrays two-dimensional, (designs, legs x segments).

The grid classifies the cell centres exactly; its precision as a picture of
the region is the grid step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from hexdesign.model.problem import JointLimit, Problem

__all__ = [
    "GridBaseline",
    "GridResult",
    "explained_by_error_bound",
    "grid_designs",
    "sampled_check",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Elements (designs x legs x segments) per chunk: 128 kB work arrays stay in the
#: processor's cache (measured: 2**14 ran 1.5 to 2 times faster than 2**21).
_CHUNK = 1 << 14


def grid_designs(
    bounds: tuple[float, float, float, float], n: int
) -> tuple[FloatArray, FloatArray, float]:
    """Cell centres of an ``n`` x ``n`` grid over ``(R1lo, r1lo, R1hi, r1hi)``, and the grid step.

    >>> R1, r1, step = grid_designs((0.0, 0.0, 2.0, 1.0), 2)
    >>> R1.tolist(), r1.tolist(), step
    ([0.5, 0.5, 1.5, 1.5], [0.25, 0.75, 0.25, 0.75], 1.0)
    """
    x0, y0, x1, y1 = bounds
    c = (np.arange(n) + 0.5) / n
    R1, r1 = np.meshgrid(x0 + c * (x1 - x0), y0 + c * (y1 - y0), indexing="ij")
    return R1.ravel(), r1.ravel(), max(x1 - x0, y1 - y0) / n


def _unit(deg: float) -> FloatArray:
    t = math.radians(deg)
    return np.array([math.cos(t), math.sin(t), 0.0])


def _rz(deg: float) -> FloatArray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class GridResult:
    """The brute-force classification of the grid designs.

    ``per_leg``: (n*n, n_legs), leg ``i`` meets every requirement (interference:
    leg ``i`` crosses no other leg); ``common``: (n*n,), the whole robot does.
    """

    R1: FloatArray
    r1: FloatArray
    step: float
    per_leg: BoolArray
    common: BoolArray


class GridBaseline:
    """Closed-form brute-force classifier of a grid of designs for one problem.

    Construction does only the per-problem work; :meth:`classify` does the rest,
    so timing ``GridBaseline(...).classify()`` times the whole baseline.

    Parameters
    ----------
    problem
        The problem (leg lengths always; joint limits and interference when asked for).
    bounds
        The window ``(R1lo, r1lo, R1hi, r1hi)``.
    n
        Grid cells per side.
    designs
        Classify these designs ``(R1, r1)`` instead of the grid (``step`` is then 0).
    """

    def __init__(
        self,
        problem: Problem,
        bounds: tuple[float, float, float, float],
        n: int = 200,
        *,
        designs: tuple[FloatArray, FloatArray] | None = None,
    ) -> None:
        if problem.interference is not None and problem.interference.link_diameter != 0.0:
            raise NotImplementedError("the grid baseline handles links of no thickness only")
        self.problem = problem
        if designs is None:
            self.R1, self.r1, self.step = grid_designs(bounds, n)
        else:
            self.R1 = np.asarray(designs[0], float).ravel()
            self.r1 = np.asarray(designs[1], float).ravel()
            self.step = 0.0
        legs = problem.legs
        self.n_legs = len(legs)
        starts, ends, rots = [], [], []
        for traj in problem.trajectories:
            path = np.asarray(traj.path, float).reshape(-1, 3)
            p0, p1 = (path, path) if len(path) == 1 else (path[:-1], path[1:])
            rot = Rotation.from_euler(problem.euler, traj.orientation, degrees=True).as_matrix()
            starts.append(p0)
            ends.append(p1)
            rots.append(np.broadcast_to(rot, (len(p0), 3, 3)))
        P0, P1 = np.concatenate(starts), np.concatenate(ends)
        R = np.concatenate(rots)  # (S, 3, 3) base_from_platform
        d = P1 - P0
        self.n_seg = len(P0)
        a = np.array([_unit(leg.alpha) for leg in legs])  # (L, 3)
        b = np.array([_unit(leg.beta) for leg in legs])
        q = np.einsum("sij,lj->lsi", R, b)  # (L, S, 3) R b_i, base frame
        self.a, self.q, self.P0, self.P1, self.d, self.R = a, q, P0, P1, d, R
        # Coefficients of |v|^2 at both ends and of v(0).d, flattened over (leg, segment).
        dot = np.einsum
        self.caq = dot("li,lsi->ls", a, q).ravel()
        self.ends = []
        for P in (P0, P1):
            self.ends.append(
                (
                    np.tile(dot("si,si->s", P, P), self.n_legs),
                    dot("li,si->ls", a, P).ravel(),
                    dot("lsi,si->ls", q, P).ravel(),
                )
            )
        self.cd = np.tile(dot("si,si->s", P0, d), self.n_legs)
        self.cad = dot("li,si->ls", a, d).ravel()
        self.cqd = dot("lsi,si->ls", q, d).ravel()
        dd = np.tile(dot("si,si->s", d, d), self.n_legs)
        self.inv_dd = np.where(dd > 0, 1.0 / np.where(dd > 0, dd, 1.0), 0.0)
        self.dd = dd
        self.rmin2 = np.repeat([leg.rho_min**2 for leg in legs], self.n_seg)
        self.rmax2 = np.repeat([leg.rho_max**2 for leg in legs], self.n_seg)
        self.joint_terms = self._joint_terms()
        # The coefficients of the tests, premultiplied, each (legs x segments,).
        (c0, ca0, cq0), (c1, ca1, cq1) = self.ends
        self._coef = {
            "m2aq": -2.0 * self.caq,
            "c0": c0,
            "m2a0": -2.0 * ca0,
            "p2q0": 2.0 * cq0,
            "c1": c1,
            "m2a1": -2.0 * ca1,
            "p2q1": 2.0 * cq1,
            "cd": self.cd,
            "mad": -self.cad,
            "qd": self.cqd,
            "minv_dd": -self.inv_dd,
        }
        self._joints = []
        for W, c in self.joint_terms:
            self._joints.append(
                (
                    -np.einsum("li,lsi->ls", a, W).ravel(),
                    np.einsum("lsi,lsi->ls", q, W).ravel(),
                    [np.einsum("si,lsi->ls", P, W).ravel() for P in (P0, P1)],
                    np.repeat(c * c, self.n_seg),
                )
            )

    # ------------------------------------------------------------------ joints

    def _joint_terms(self) -> list[tuple[FloatArray, FloatArray]]:
        """Per term: ``W`` (L, S, 3) and ``c`` (L,): the end must have ``v.W >= |v| c``."""
        per_leg: list[list[tuple[FloatArray, float]]] = []
        for i, leg in enumerate(self.problem.legs):
            terms: list[tuple[FloatArray, float]] = []
            for limit, at_base in ((leg.base_joint, True), (leg.platform_joint, False)):
                if limit is not None:
                    terms += self._limit_terms(limit, at_base, i)
            per_leg.append(terms)
        width = max((len(t) for t in per_leg), default=0)
        out = []
        zero = np.zeros((self.n_seg, 3))
        for k in range(width):
            W = np.stack([t[k][0] if k < len(t) else zero for t in per_leg])
            c = np.array([t[k][1] if k < len(t) else 0.0 for t in per_leg])
            out.append((W, c))
        return out

    def _limit_terms(
        self, limit: JointLimit, at_base: bool, leg: int
    ) -> list[tuple[FloatArray, float]]:
        """A joint limit as terms ``v . W >= |v| c`` with ``W`` in the base frame, (S, 3)."""
        spin = self.problem.legs[leg].alpha if at_base else self.problem.legs[leg].beta
        turn = _rz(spin) if limit.frame == "radial" else np.eye(3)

        def to_base(vec: tuple[float, float, float]) -> FloatArray:
            w = turn @ np.asarray(vec, float)
            if at_base:  # limits v = A -> B, in the base frame
                return np.broadcast_to(w, (self.n_seg, 3))
            # limits B -> A = -v, in the platform frame: (-v) . w = v . (-R w)
            return -np.einsum("sij,j->si", self.R, w)

        terms = []
        for normal in limit.pyramid or ():
            terms.append((-to_base(normal), 0.0))  # d . n <= 0  <=>  d . (-n) >= 0
        if limit.cone is not None:
            axis = np.asarray(limit.cone.axis, float)
            axis = axis / np.linalg.norm(axis)
            terms.append((to_base(tuple(axis)), math.cos(math.radians(limit.cone.half_angle))))
        return terms

    # ------------------------------------------------------------------ classify

    def classify(self) -> GridResult:
        """Classify every grid design; see :class:`GridResult`."""
        n = len(self.R1)
        K = self.n_legs * self.n_seg
        ok = np.empty((n, self.n_legs), dtype=bool)
        m = max(1, _CHUNK // max(K, 1))
        for lo in range(0, n, m):
            hi = min(n, lo + m)
            ok[lo:hi] = self._chunk(self.R1[lo:hi, None], self.r1[lo:hi, None])
        if self.problem.interference is not None:
            ok &= ~self._interference()
        return GridResult(self.R1, self.r1, self.step, ok, ok.all(axis=1))

    def _chunk(self, R: FloatArray, r: FloatArray) -> BoolArray:
        """Lengths and joint limits for designs (m, 1): (m, n_legs).

        In-place arithmetic on a few (m, legs x segments) work arrays: the
        baseline is bound by memory traffic, about a dozen passes per design.
        """
        k = self._coef
        rr = R * R + r * r
        base = np.multiply(R * r, k["m2aq"])  # -2 R r a.q
        base += rr
        s0 = R * k["m2a0"]
        s0 += r * k["p2q0"]
        s0 += base
        s0 += k["c0"]
        s1 = R * k["m2a1"]
        s1 += r * k["p2q1"]
        s1 += base
        s1 += k["c1"]
        ok = s0 <= self.rmax2
        ok &= s1 <= self.rmax2
        t = R * k["mad"]  # v(0) . d = P0.d - R a.d + r q.d
        t += r * k["qd"]
        t += k["cd"]
        lam = np.multiply(t, k["minv_dd"], out=base)
        np.clip(lam, 0.0, 1.0, out=lam)
        # |v(lam)|^2 = s0 + lam (2 t + lam d.d)
        t *= 2.0
        t += lam * self.dd
        t *= lam
        t += s0
        ok &= t >= self.rmin2
        for aw, qw, pws, c2 in self._joints:
            for pw, sq in zip(pws, (s0, s1), strict=True):
                h = R * aw
                h += r * qw
                h += pw  # v . W at this end
                ok &= h >= 0.0
                h *= h
                ok &= h >= c2 * sq
        return ok.reshape(len(R), self.n_legs, self.n_seg).all(axis=2)

    # ------------------------------------------------------------------ interference

    def _interference(self) -> BoolArray:
        """(n*n, n_legs): leg ``i`` crosses some other leg somewhere on some segment."""
        n = len(self.R1)
        hit = np.zeros((n, self.n_legs), dtype=bool)
        a, q, P0, d = self.a, self.q, self.P0, self.d
        m = max(1, _CHUNK // max(self.n_seg, 1))
        for i, j in combinations(range(self.n_legs), 2):
            da = a[j] - a[i]  # (3,)
            dq = q[j] - q[i]  # (S, 3)
            nrm = np.cross(dq, da)  # (S, 3)
            scale = np.linalg.norm(dq, axis=1) * np.linalg.norm(da)
            parallel = np.linalg.norm(nrm, axis=1) <= 1e-12 * np.maximum(scale, 1e-300)
            crossed = parallel & (np.einsum("si,i->s", dq, da) < 0.0)
            # Coplanarity: (P0 - R1 a_i + r1 q_i) . n + lambda d . n = 0.
            pn = np.einsum("si,si->s", P0, nrm)
            an = nrm @ a[i]
            qn = np.einsum("si,si->s", q[i], nrm)
            dn = np.einsum("si,si->s", d, nrm)
            generic = ~parallel & (np.abs(dn) > 0.0)
            inv_dn = np.where(generic, 1.0 / np.where(generic, dn, 1.0), 0.0)
            for lo in range(0, n, m):
                hi = min(n, lo + m)
                R, r = self.R1[lo:hi, None], self.r1[lo:hi, None]
                found = np.broadcast_to(crossed & (R > 0) & (r > 0), (hi - lo, self.n_seg)).copy()
                lam = -(pn - R * an + r * qn) * inv_dn
                live = generic & (lam >= 0.0) & (lam <= 1.0)
                k, s = np.nonzero(live)
                if len(k):
                    Rk, rk, lk = self.R1[lo + k], self.r1[lo + k], lam[k, s]
                    C = P0[s] + lk[:, None] * d[s]
                    vi = C - Rk[:, None] * a[i] + rk[:, None] * q[i][s]
                    vj = C - Rk[:, None] * a[j] + rk[:, None] * q[j][s]
                    w = Rk[:, None] * da
                    cr = np.cross(vi, vj)
                    c2 = np.einsum("ki,ki->k", cr, cr)
                    good = c2 > 0.0
                    inv = np.where(good, 1.0 / np.where(good, c2, 1.0), 0.0)
                    t = np.einsum("ki,ki->k", np.cross(w, vj), cr) * inv
                    u = np.einsum("ki,ki->k", np.cross(w, vi), cr) * inv
                    found[k, s] |= good & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
                row = found.any(axis=1)
                hit[lo:hi, i] |= row
                hit[lo:hi, j] |= row
        return hit


def explained_by_error_bound(
    problem: Problem,
    R1: FloatArray,
    r1: FloatArray,
    leg: NDArray[np.intp],
    radius: float,
    *,
    n_ring: int = 32,
) -> BoolArray:
    """Whether the exact classification changes within ``radius`` of each design.

    A design the region engine classifies differently from the exact answer must
    lie within its ``error_bound`` of a constraint boundary; this looks for a
    design of the other class on two rings (``radius`` and ``radius / 2``) around
    each one. ``leg[k]`` is the leg concerned (0-based), or -1 for the whole robot.
    """
    t = 2 * np.pi * np.arange(n_ring) / n_ring
    ring = np.concatenate(
        [
            radius * np.stack([np.cos(t), np.sin(t)], 1),
            0.5 * radius * np.stack([np.cos(t), np.sin(t)], 1),
        ]
    )
    out = np.zeros(len(R1), dtype=bool)
    for k in range(len(R1)):
        centre = np.array([R1[k], r1[k]])
        x = np.vstack([centre, centre + ring])
        res = GridBaseline(problem, (0.0, 0.0, 1.0, 1.0), designs=(x[:, 0], x[:, 1])).classify()
        cls = res.common if leg[k] < 0 else res.per_leg[:, leg[k]]
        out[k] = bool(np.any(cls[1:] != cls[0]))
    return out


def sampled_check(
    problem: Problem, R1: FloatArray, r1: FloatArray, *, n_lambda: int = 513
) -> tuple[BoolArray, FloatArray]:
    """An independent check of :class:`GridBaseline` by sampling lambda densely.

    Returns, for each design, whether lengths and joint limits hold at every
    sample, and a margin: the smallest distance of a sampled length to its
    limits (a design with a margin above the sampling error must agree with
    the closed-form tests). Interference is not sampled (a crossing of links
    of no thickness happens at one lambda).
    """
    lam = np.linspace(0.0, 1.0, n_lambda)
    base = GridBaseline(problem, (0.0, 0.0, 1.0, 1.0), 1)
    ok = np.ones(len(R1), dtype=bool)
    margin = np.full(len(R1), np.inf)
    for k in range(len(R1)):
        C = base.P0[:, None, :] + lam[None, :, None] * base.d[:, None, :]  # (S, T, 3)
        for i, leg in enumerate(problem.legs):
            v = C - R1[k] * base.a[i] + r1[k] * base.q[i][:, None, :]
            rho = np.linalg.norm(v, axis=-1)
            ok[k] &= bool(np.all((rho >= leg.rho_min) & (rho <= leg.rho_max)))
            gap = np.minimum(np.abs(rho - leg.rho_min), np.abs(rho - leg.rho_max))
            margin[k] = min(margin[k], float(gap.min()))
            for W, c in base.joint_terms:
                h = np.einsum("sti,si->st", v, W[i])
                ok[k] &= bool(np.all((h >= 0) & (h * h >= c[i] ** 2 * rho**2)))
    return ok, margin
