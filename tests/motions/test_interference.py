"""Link interference over motions that turn, against an independent brute force.

The brute force is written here from the 3-D geometry: dense poses of each motion
(a grid of the angles and translations, random poses), the distance between every
two legs' axis segments in closed form (clamped closest points), then local
refinement of the closest poses. It finds interference; it proves nothing.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely
from scipy.optimize import minimize

import hexdesign
from hexdesign.model.loading import parse_problem
from hexdesign.model.problem import Problem

from . import bruteforce as bf
from .cases import legs, workspace

TOL = 3e-3
WINDOW = {"R1": [0, 60], "r1": [0, 60]}


def _segment_distance(P0, P1, Q0, Q1):
    """Distance between segments P0P1 and Q0Q1, rows of (n, 3) arrays (Ericson's clamping)."""
    u, v, w = P1 - P0, Q1 - Q0, P0 - Q0
    a, b, c = (u * u).sum(1), (u * v).sum(1), (v * v).sum(1)
    d, e = (u * w).sum(1), (v * w).sum(1)
    den = a * c - b * b
    tiny = 1e-14 * np.maximum(a * c, 1e-300)
    s = np.where(den > tiny, np.clip((b * e - c * d) / np.where(den > tiny, den, 1.0), 0, 1), 0.0)
    t = (b * s + e) / np.where(c > 0, c, 1.0)
    # t outside [0, 1]: clamp it and recompute s.
    t_lo, t_hi = t < 0, t > 1
    t = np.clip(t, 0, 1)
    s = np.where(t_lo, np.clip(-d / np.where(a > 0, a, 1.0), 0, 1), s)
    s = np.where(t_hi, np.clip((b - d) / np.where(a > 0, a, 1.0), 0, 1), s)
    return np.linalg.norm(w + s[:, None] * u - t[:, None] * v, axis=1)


def test_segment_distance_against_sampling() -> None:
    rng = np.random.default_rng(0)
    P0, P1, Q0, Q1 = (rng.normal(size=(200, 3)) for _ in range(4))
    Q1[:20] = Q0[:20] + 2.0 * (P1[:20] - P0[:20])  # parallel segments
    got = _segment_distance(P0, P1, Q0, Q1)
    g = np.linspace(0, 1, 201)
    S, T = np.meshgrid(g, g)
    X = P0[:, None] + S.reshape(-1)[None, :, None] * (P1 - P0)[:, None]
    Y = Q0[:, None] + T.reshape(-1)[None, :, None] * (Q1 - Q0)[:, None]
    sampled = np.linalg.norm(X - Y, axis=2).min(axis=1)
    assert np.all(got <= sampled + 1e-12)
    assert np.all(got >= sampled - 0.02)


def _attachments(problem: Problem, R1: float, r1: float):
    al = np.radians([leg.alpha for leg in problem.legs])
    be = np.radians([leg.beta for leg in problem.legs])
    A = R1 * np.column_stack([np.cos(al), np.sin(al), np.zeros_like(al)])
    b = r1 * np.column_stack([np.cos(be), np.sin(be), np.zeros_like(be)])
    return A, b


def clearance(problem: Problem, R1: float, r1: float, R: np.ndarray, C: np.ndarray) -> np.ndarray:
    """The least distance between two legs' axes at each pose (R (n, 3, 3), C (n, 3))."""
    A, b = _attachments(problem, R1, r1)
    B = C[:, None, :] + np.einsum("nij,lj->nli", R, b)  # (n, L, 3)
    n = len(C)
    out = np.full(n, np.inf)
    for i, j in itertools.combinations(range(len(problem.legs)), 2):
        Ai, Aj = np.broadcast_to(A[i], (n, 3)), np.broadcast_to(A[j], (n, 3))
        out = np.minimum(out, _segment_distance(Ai, B[:, i], Aj, B[:, j]))
    return out


def least_clearance(problem: Problem, R1: float, r1: float, *, k: int = 5, seed: int = 0):
    """The least clearance found over every turning motion (dense poses, then refinement)."""
    rng = np.random.default_rng(seed)
    best = np.inf
    for ws in problem.workspaces:
        box = np.concatenate([np.array(ws.translation), np.array(ws.rotation)])
        axes = [np.linspace(lo, hi, k if hi > lo else 1) for lo, hi in box]
        grid = np.stack([m.reshape(-1) for m in np.meshgrid(*axes, indexing="ij")], axis=1)
        x = np.concatenate([grid, box[:, 0] + rng.random((300, 6)) * (box[:, 1] - box[:, 0])])
        g = clearance(problem, R1, r1, *bf.workspace_poses(problem, ws, x))
        best = min(best, float(g.min()))
        free = box[:, 1] > box[:, 0]
        for j in np.argsort(g)[:3]:
            if not free.any():
                break
            x0 = x[j].copy()

            def f(z, x0=x0, free=free, ws=ws):
                y = x0.copy()
                y[free] = z
                return float(clearance(problem, R1, r1, *bf.workspace_poses(problem, ws, y))[0])

            res = minimize(f, x0[free], method="L-BFGS-B", bounds=[tuple(b) for b in box[free]])
            best = min(best, float(res.fun))
    for ti, traj in enumerate(problem.trajectories):
        o = traj.orientations
        for s in range(len(traj.path) - 1):
            if o[s] == o[s + 1]:
                continue
            lam = np.concatenate([np.linspace(0, 1, 40 * k), rng.random(100)])
            g = clearance(problem, R1, r1, *bf.segment_poses(problem, ti, s, lam))
            best = min(best, float(g.min()))
            for j in np.argsort(g)[:3]:

                def h(z, ti=ti, s=s):
                    return float(
                        clearance(problem, R1, r1, *bf.segment_poses(problem, ti, s, z))[0]
                    )

                res = minimize(h, [lam[j]], method="L-BFGS-B", bounds=[(0.0, 1.0)])
                best = min(best, float(res.fun))
    return best


def _problem(d: float, **over) -> Problem:
    data = {
        "legs": legs(),
        "workspaces": [workspace(**over)],
        "interference": {"link_diameter": d},
        "window": WINDOW,
    }
    return parse_problem(data)


def _segment_problem(d: float) -> Problem:
    return parse_problem(
        {
            "legs": legs(),
            "trajectories": [
                {"path": [[0, 0, 36], [2, 1, 40]], "orientation": [[0, 0, 0], [20, 6, -20]]}
            ],
            "interference": {"link_diameter": d},
            "window": WINDOW,
        }
    )


def _designs(geom: shapely.Geometry, n: int, seed: int) -> np.ndarray:
    """Random designs inside ``geom`` and vertices of its boundary (where it binds)."""
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = geom.bounds
    pts = np.column_stack([rng.uniform(xmin, xmax, 50 * n), rng.uniform(ymin, ymax, 50 * n)])
    pts = pts[shapely.contains_xy(geom, pts[:, 0], pts[:, 1])][:n]
    verts = shapely.get_coordinates(geom.boundary)
    verts = verts[rng.choice(len(verts), min(n, len(verts)), replace=False)]
    return np.concatenate([pts, verts])


def _regions(problem: Problem):
    inner = hexdesign.allowable_region(problem, tolerance=TOL, bound="inner")
    outer = hexdesign.allowable_region(problem, tolerance=TOL, bound="outer")
    return inner, outer


@pytest.fixture(scope="module")
def thick():
    problem = _problem(2.0)
    return (problem, *_regions(problem))


def test_bounds_are_nested_and_the_margin_is_stated(thick) -> None:
    _, inner, outer = thick
    ki, ko = inner.kinds["interference"], outer.kinds["interference"]
    assert ki.feature == "forbidden"
    for a, b in zip(ki.legs, ko.legs, strict=True):
        assert a.difference(b).area <= 1e-9 * max(b.area, 1.0)
    assert 0.0 < ki.common.area < ko.common.area
    assert not inner.common.is_empty
    assert 0.0 < inner.interference_margin == outer.interference_margin
    assert inner.summary()["interference_margin"] == inner.interference_margin
    assert inner.error_bound >= inner.gap > 0.0


@pytest.mark.parametrize("scope", ["kind", "leg", "common"])
def test_inner_holds_no_interfering_design(thick, scope) -> None:
    problem, inner, _ = thick
    geom = {
        "kind": inner.kinds["interference"].common,
        "leg": inner.kinds["interference"].legs[1],
        "common": inner.common,
    }[scope]
    d = problem.interference.link_diameter
    for R1, r1 in _designs(geom, 6, seed=2):
        assert least_clearance(problem, R1, r1) >= d - 1e-9, (R1, r1)


def test_outer_holds_every_design_found_clear_outside_the_band(thick) -> None:
    problem, _, outer = thick
    kind = outer.kinds["interference"]
    d = problem.interference.link_diameter
    forbidden = kind.feature_geometry()
    rng = np.random.default_rng(4)
    # Designs near the outer region's boundary, on both sides.
    line = kind.common.boundary
    pts = [line.interpolate(t, normalized=True) for t in rng.random(40)]
    offsets = rng.normal(scale=0.05 * outer.window.size, size=(40, 2))
    designs = [(p.x + o[0], p.y + o[1]) for p, o in zip(pts, offsets, strict=True)]
    clear_seen = 0
    for R1, r1 in designs:
        p = shapely.Point(R1, r1)
        if not shapely.box(*outer.window.bounds).contains(p):
            continue
        if least_clearance(problem, R1, r1, k=4) < d:
            continue
        clear_seen += 1
        inside = kind.common.contains(p) or kind.common.boundary.distance(p) <= outer.error_bound
        assert inside, (R1, r1, forbidden.distance(p))
    assert clear_seen > 0


def test_thin_links_inner_is_clear() -> None:
    problem = _problem(0.0)
    inner, outer = _regions(problem)
    kind = inner.kinds["interference"]
    assert 0.0 < kind.common.area <= outer.kinds["interference"].common.area
    for R1, r1 in _designs(kind.common, 5, seed=6):
        assert least_clearance(problem, R1, r1) > 1e-9, (R1, r1)


def test_reorienting_segment_inner_is_clear() -> None:
    problem = _segment_problem(2.0)
    inner, outer = _regions(problem)
    kind = inner.kinds["interference"]
    assert 0.0 < kind.common.area <= outer.kinds["interference"].common.area + 1e-9
    for R1, r1 in _designs(kind.common, 6, seed=8):
        assert least_clearance(problem, R1, r1) >= 2.0 - 1e-9, (R1, r1)


def test_equal_end_orientations_give_todays_region() -> None:
    base = {"legs": legs(), "interference": {"link_diameter": 2.0}, "window": WINDOW}
    path = [[0, 0, 36], [2, 1, 40]]
    same = parse_problem(
        {**base, "trajectories": [{"path": path, "orientation": [[10, 5, -10]] * 2}]}
    )
    const = parse_problem({**base, "trajectories": [{"path": path, "orientation": [10, 5, -10]}]})
    for bound in ("inner", "outer"):
        a = hexdesign.allowable_region(same, tolerance=TOL, bound=bound)
        b = hexdesign.allowable_region(const, tolerance=TOL, bound=bound, window=a.window)
        ka, kb = a.kinds["interference"].common, b.kinds["interference"].common
        assert ka.symmetric_difference(kb).area <= 1e-9 * kb.area, bound


def test_a_workspace_of_one_pose_is_todays_pose() -> None:
    ws = workspace(translation={}, rotation={}, orientation=[20, 7, -20], pivot=[1, 2, 9])
    for d in (0.0, 2.0):
        base = {"legs": legs(), "interference": {"link_diameter": d}, "window": WINDOW}
        one = parse_problem({**base, "workspaces": [ws]})
        path = [{"path": [ws["centre"]], "orientation": [20, 7, -20]}]
        pose = parse_problem({**base, "trajectories": path})
        for bound in ("inner", "outer"):
            a = hexdesign.allowable_region(one, tolerance=TOL, bound=bound)
            b = hexdesign.allowable_region(pose, tolerance=TOL, bound=bound)
            assert a.interference_margin == 0.0
            ka, kb = a.kinds["interference"].common, b.kinds["interference"].common
            # The same pose and diameter: exact (d = 0), or the quadtree's tolerance.
            assert ka.symmetric_difference(kb).area <= (0.02 if d else 1e-9) * kb.area, (d, bound)


@pytest.mark.parametrize(
    "over",
    [
        {"rotation": {"z": [-10, 10]}, "translation": {}},  # about one axis, no translation
        {"rotation": {"x": [3, 3], "y": [-2, 2]}, "translation": {"y": [0, 0], "z": [0, 1]}},
        {"pivot": [0, 0, 0]},  # the pivot at the platform centre
    ],
)
def test_degenerate_workspaces_inner_is_clear(over) -> None:
    problem = _problem(1.5, **over)
    inner = hexdesign.allowable_region(problem, tolerance=1e-2, bound="inner")
    kind = inner.kinds["interference"].common
    assert not kind.is_empty
    for R1, r1 in _designs(kind, 4, seed=9):
        assert least_clearance(problem, R1, r1, k=4) >= 1.5 - 1e-9, (R1, r1)


def _pair_clearance(problem: Problem, R1, r1, item) -> float:
    """The test's own clearance of the item's pair at the item's pose."""
    if problem.workspaces:
        R, C = bf.workspace_poses(problem, problem.workspaces[0], np.array(item.pose))
    else:
        R, C = bf.segment_poses(problem, 0, item.segment, np.array(item.pose))
    A, b = _attachments(problem, R1, r1)
    i, j = (k - 1 for k in item.legs)
    B = C[0][None, :] + b @ R[0].T  # (L, 3)
    return float(_segment_distance(A[i : i + 1], B[i : i + 1], A[j : j + 1], B[j : j + 1])[0])


def _crossing_problem() -> Problem:
    """Links of no thickness whose chords cross: they meet for most designs."""
    crossing = [
        {"alpha": 120 * k + 15 * s, "beta": 120 * k - 25 * s, "rho_min": 30, "rho_max": 46}
        for k in range(3)
        for s in (-1, 1)
    ]
    return parse_problem(
        {"legs": crossing, "workspaces": [workspace()], "interference": True, "window": WINDOW}
    )


@pytest.mark.parametrize(
    ("case", "verdicts"),
    [
        ("workspace", (True, False)),
        ("segment", (True, False)),
        ("thin", (True,)),
        ("crossing", (False,)),
    ],
)
def test_check_is_certified_against_the_brute_force(case, verdicts) -> None:
    problem = {
        "workspace": lambda: _problem(2.0),
        "segment": lambda: _segment_problem(2.0),
        "thin": lambda: _problem(0.0),
        "crossing": _crossing_problem,
    }[case]()
    d = problem.interference.link_diameter
    rng = np.random.default_rng(11)
    # Links of no thickness that nearly touch take many cells: fewer, less extreme designs.
    n, lo, hi = (14, 3, 40) if d else (4, 10, 30)
    designs = np.column_stack([rng.uniform(lo, hi, n), rng.uniform(lo, hi, n)])
    seen = {True: 0, False: 0}
    for R1, r1 in designs:
        verdict = hexdesign.check_design(problem, R1, r1, kinds=("interference",))
        items = [it for it in verdict.items if it.motion]
        assert len(items) == 15 and all(it.kind == "interference" for it in items)
        found = least_clearance(problem, R1, r1, k=4)
        for it in items:
            if not it.certain:
                continue
            if it.margin >= 0:  # certified: a lower bound of the least clearance
                assert it.value <= found + 1e-9 or it.value <= _pair_clearance(problem, R1, r1, it)
            else:  # the witness really interferes
                got = _pair_clearance(problem, R1, r1, it)
                assert got < d or (d == 0 and got <= 1e-9 * 40), (R1, r1, it)
        if all(it.certain for it in items):
            seen[bool(verdict)] += 1
            if bool(verdict):
                assert found >= d - 1e-9 and (d > 0 or found > 0)
    assert all(seen[v] for v in verdicts), seen


def test_cli_check_prints_the_witness_pose(tmp_path, capsys) -> None:
    import yaml

    from hexdesign.cli import main
    from hexdesign.model.loading import problem_to_dict

    path = tmp_path / "crossing.yaml"
    path.write_text(yaml.safe_dump(problem_to_dict(_crossing_problem())))
    assert main(["check", str(path), "--R1", "12", "--r1", "8"]) == 1
    out = capsys.readouterr().out
    assert "INVALID" in out
    assert "FAILS: link_diameter of legs 1 and 2 over workspace " in out
    assert "at the pose (t_x, t_y, t_z, u, v, w) = (" in out
