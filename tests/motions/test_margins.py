"""The second-order margins of the cells, against dense poses; the cells and their refinement.

The lemma behind every inner set over a turning motion: on a cell of widths
``w_k``, the leg vector ``v`` (base frame), its platform-frame ``y = -R^T v`` and
the squared distance ``|v_0 + t|^2`` stay within the cell's margins of their
multilinear interpolants of the corner values. Checked here on dense random
poses of random cells, written from the 3-D geometry (``bruteforce``), not from
the engine's own poses.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexdesign.motions import build, turning_motions
from hexdesign.motions.poses import Cells, refined_grid

from . import bruteforce as bf
from .cases import joints_problem, lengths_problem, workspace


def _leg_vectors(problem, R, C, R1, r1):
    """(n, n_legs, 3): v = C + R b r1 - a R1 for each pose."""
    a = np.array(
        [[np.cos(np.radians(g.alpha)), np.sin(np.radians(g.alpha)), 0] for g in problem.legs]
    )
    b = np.array(
        [[np.cos(np.radians(g.beta)), np.sin(np.radians(g.beta)), 0] for g in problem.legs]
    )
    return C[:, None, :] + r1 * np.einsum("nij,lj->nli", R, b) - R1 * a[None]


def _rz(deg):
    """Rotations about z by ``deg`` degrees, (n, 3, 3)."""
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    out = np.zeros((len(c), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    return out


def _check_cell(problem, cells, leaf, R1, r1, n=400, seed=0):
    """The interpolation errors at ``n`` random poses of ``leaf``, against its margins."""
    ws = problem.workspaces[0]
    g = refined_grid(problem, cells, np.array([abs(R1), abs(r1)]))
    scale = 0.25 ** cells.level[leaf]
    corners = cells.corners()[leaf]  # lattice points
    ang = np.degrees(cells.parameters(corners))  # (c, 3) degrees
    lo, hi = ang.min(axis=0), ang.max(axis=0)
    rng = np.random.default_rng(seed)
    frac = rng.uniform(0, 1, (n, 3))
    frac[: min(n, 8)] = rng.integers(0, 2, (min(n, 8), 3))  # corners too
    pts = lo + frac * (hi - lo)
    # Multilinear weights of each corner at each point.
    off = (ang > lo + 1e-12 * (1 + abs(lo))).astype(float)  # (c, 3): 0 at lo, 1 at hi
    wid = hi > lo
    wts = np.ones((n, len(ang)))
    for k in np.flatnonzero(wid):
        wts *= np.where(off[None, :, k] > 0, frac[:, None, k], 1 - frac[:, None, k])
    for t in g.corners:
        x_in = np.column_stack([np.broadcast_to(t, (n, 3)), pts])
        x_c = np.column_stack([np.broadcast_to(t, (len(ang), 3)), ang])
        R, C = bf.workspace_poses(problem, ws, x_in)
        Rc, Cc = bf.workspace_poses(problem, ws, x_c)
        v = _leg_vectors(problem, R, C, R1, r1)
        vc = _leg_vectors(problem, Rc, Cc, R1, r1)
        interp = np.einsum("nc,cli->nli", wts, vc)
        err = np.linalg.norm(v - interp, axis=-1).max(axis=0)
        assert np.all(err <= g.unit_base * scale * (1 + 1e-9) + 1e-12), (err, g.unit_base * scale)
        y = -np.einsum("nji,nlj->nli", R, v)
        yc = -np.einsum("nji,nlj->nli", Rc, vc)
        err_y = np.linalg.norm(y - np.einsum("nc,cli->nli", wts, yc), axis=-1).max(axis=0)
        assert np.all(err_y <= g.unit_platform * scale * (1 + 1e-9) + 1e-12)
        # A set about the platform's normal holds y where it holds y turned back by the
        # last angle: its margin bounds the error of one of the two.
        turned = np.einsum("nij,nlj->nli", _rz(pts[:, 2]), y)
        turned_c = np.einsum("nij,nlj->nli", _rz(ang[:, 2]), yc)
        err_a = np.linalg.norm(turned - np.einsum("nc,cli->nli", wts, turned_c), axis=-1)
        either = np.minimum(err_y, err_a.max(axis=0))
        assert np.all(either <= g.unit_axial * scale * (1 + 1e-9) + 1e-12)
        h = np.sum(v**2, axis=-1)
        hc = np.sum(vc**2, axis=-1)
        below = (wts @ hc - h).max(axis=0)  # how far h dips under its interpolant
        # (rounding: of the order of 1e-16 times h itself, where the margin is 0)
        assert np.all(below <= g.unit_min * scale * (1 + 1e-9) + 1e-13 * (1 + h.max()))


def _random_problem(angles, pivot, orientation, heave):
    rot = {axis: [lo, lo + w] for axis, (lo, w) in zip("xyz", angles, strict=True)}
    ws = workspace(
        rotation=rot,
        pivot=pivot,
        orientation=orientation,
        translation={"z": [-heave, heave], "x": [0, heave / 2]},
    )
    return lengths_problem(workspaces=[ws])


@settings(max_examples=25, deadline=None)
@given(
    angles=st.lists(
        st.tuples(st.floats(-30, 30), st.sampled_from([0.0, 0.5, 3.0, 12.0, 40.0])),
        min_size=3,
        max_size=3,
    ),
    pivot=st.lists(st.floats(-20, 20), min_size=3, max_size=3),
    orientation=st.lists(st.floats(-40, 40), min_size=3, max_size=3),
    heave=st.floats(0, 3),
    design=st.tuples(st.floats(-60, 60), st.floats(-60, 60)),
    n=st.integers(1, 3),
    splits=st.integers(0, 2),
    seed=st.integers(0, 100),
)
def test_margins_bound_the_interpolation_error_on_random_cells(
    angles, pivot, orientation, heave, design, n, splits, seed
) -> None:
    problem = _random_problem(angles, pivot, orientation, heave)
    cells = Cells.uniform(turning_motions(problem)[0], n)
    rng = np.random.default_rng(seed)
    for _ in range(splits):
        cells = cells.split(rng.uniform(size=len(cells.level)) < 0.5)
    leaf = int(rng.integers(len(cells.level)))
    _check_cell(problem, cells, leaf, *design, n=200, seed=seed)


@pytest.mark.parametrize(
    "ws",
    [
        workspace(pivot=[0, 0, 0]),  # the pivot at the platform centre
        workspace(rotation={"z": [-10, 10]}),  # about one axis only
        workspace(rotation={"x": [3, 3], "y": [-2, 2]}, translation={"y": [0, 0]}),  # zero widths
        workspace(rotation={}, translation={}),  # one pose
        workspace(rotation={"x": [-25, 25], "y": [-25, 25], "z": [-25, 25]}, pivot=[3, -2, 40]),
        # Past the bounds' own ranges (v beyond 90 degrees, u over more than 180): the
        # part across the normal falls back to |n - n0| <= 2.
        workspace(rotation={"x": [-5, 5], "y": [60, 100], "z": [-30, 30]}, pivot=[0, 0, 20]),
        workspace(
            rotation={"x": [-100, 100], "y": [-5, 5], "z": [-30, 30]},
            pivot=[1, 0, 20],
            orientation=[15, -10, 30],
        ),
    ],
)
def test_margins_hold_in_the_degenerate_cases(ws) -> None:
    problem = lengths_problem(workspaces=[ws])
    cells = Cells.uniform(turning_motions(problem)[0], 2)
    cells = cells.split(np.arange(len(cells.level)) == 0)
    for leaf in range(len(cells.level)):
        _check_cell(problem, cells, leaf, 40.0, -25.0, n=300, seed=leaf)


@pytest.mark.parametrize(
    "ws",
    [
        # Turns mostly about the platform's normal, the pivot far above: the part
        # of c + t - a R1 across the normal is much shorter than the vector.
        workspace(rotation={"x": [-5, 5], "y": [-3, 5], "z": [-40, 40]}, pivot=[0, 0, 30]),
        workspace(
            rotation={"x": [-5, 5], "y": [20, 28], "z": [-40, 40]},
            pivot=[1, 2, 30],
            orientation=[10, -20, 5],
        ),
    ],
)
def test_the_margins_across_the_normal_are_smaller_and_still_hold(ws) -> None:
    problem = lengths_problem(workspaces=[ws])
    motion = turning_motions(problem)[0]
    cells = Cells.uniform(motion, 2)
    dmax = np.array([5.0, 3.0])
    g = refined_grid(problem, cells, dmax)
    # The bound with Y in every angle (the one before the part across the normal).
    w = motion.widths / np.array(cells.base)
    pivot = np.array(ws["centre"], float) + np.array(ws["pivot"], float)
    box = np.array([[-1.0, 0.0, -2.0], [1.0, 0.0, 2.0]])
    corners = np.stack(np.meshgrid(*box.T, indexing="ij"), axis=-1).reshape(-1, 3)
    Y = max(np.hypot(np.hypot(*(pivot + t)[:2]) + dmax[0], (pivot + t)[2]) for t in corners)
    if ws.get("orientation") is None:  # R_n = I: pivot as given
        assert np.all(g.unit_platform < 0.5 * np.sum(w**2) / 8 * Y)
        assert np.all(g.unit_axial < 0.5 * g.unit_platform)  # |z_xy| <= 3 + 3 here
    for leaf in range(len(cells.level)):
        _check_cell(problem, cells, leaf, 5.0, -3.0, n=400, seed=leaf)


def test_one_pose_has_no_margin() -> None:
    problem = lengths_problem(workspaces=[workspace(rotation={}, translation={})])
    g = refined_grid(problem, Cells.uniform(turning_motions(problem)[0], 4), np.array([50.0, 50.0]))
    assert len(g.rotations) == 1
    assert np.all(g.e_base == 0) and np.all(g.e_platform == 0) and np.all(g.e_min == 0)


def test_cells_share_their_corners_and_split_into_quarters_of_the_margin() -> None:
    problem = lengths_problem()
    motion = turning_motions(problem)[0]
    cells = Cells.uniform(motion, 3)
    g = refined_grid(problem, cells, np.array([50.0, 50.0]))
    assert len(g.rotations) == np.prod([c + 1 for c in cells.base])
    split = cells.split(np.arange(len(cells.level)) == 0)
    h = refined_grid(problem, split, np.array([50.0, 50.0]))
    # One cell into 8: 27 corners, 8 of them old.
    assert len(h.rotations) == len(g.rotations) + 19
    assert len(split.level) == len(cells.level) + 7
    kids = split.level == 1
    assert kids.sum() == 8
    # The children's corners carry the children's margin, but for those an unsplit cell
    # shares: 19 new corners and the box's corner, which only the split cell had.
    new = h.level == 1
    assert new.sum() == 20
    assert np.allclose(h.e_base[new], g.e_base[0] / 4)


def test_the_eroded_cone_keeps_a_ball_inside_the_cone() -> None:
    rng = np.random.default_rng(3)
    for half in (5.0, 30.0, 45.0, 89.0, 90.0):
        h = np.radians(half)
        e = 0.7
        c = np.array([0.0, 0.0, 1.0])
        # Points of the cone whose apex moved by e / sin h along c ...
        d = rng.normal(size=(2000, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        keep = d @ c >= np.cos(h)
        p = e / np.sin(h) * c + rng.uniform(0, 20, (2000, 1)) * d
        p = p[keep]
        # ... with any offset of length at most e stay in the original cone.
        off = rng.normal(size=p.shape)
        off *= e / np.linalg.norm(off, axis=1, keepdims=True)
        q = p + off
        ang = np.arccos(np.clip((q @ c) / np.linalg.norm(q, axis=1), -1, 1))
        assert np.all(ang <= h + 1e-12), half


def _gap(problem, tolerance, **kw):
    """The widest bands between the outer and inner sets, relative to the window: the
    robot's (as the regions' gap) and the legs' widest, and the kinds."""
    from hexdesign.regions import _turning_window
    from hexdesign.sets import overlay

    win = _turning_window(problem)
    kinds = build.turning_kinds(problem, win.bounds, tolerance * win.size, **kw)
    scale = overlay.scale_of(win.bounds)
    outer, inner = [], []
    for i in range(len(problem.legs)):
        outer.append(
            overlay.intersection_all([k.legs[i] for k in kinds.outer.values()], scale=scale)
        )
        inner.append(
            overlay.intersection_all([k.legs[i] for k in kinds.inner.values()], scale=scale)
        )
    legs = max(build.band_width(a, b, scale=scale) for a, b in zip(outer, inner, strict=True))
    robot = build.band_width(
        overlay.intersection_all(outer, scale=scale),
        overlay.intersection_all(inner, scale=scale),
        scale=scale,
    )
    return robot / win.size, legs / win.size, kinds


def test_refinement_reduces_the_gap_within_the_budget() -> None:
    problem = joints_problem()
    # The robot's region is refined first: a small budget already halves its band.
    tol = 1e-4
    coarse, _, k0 = _gap(problem, tol, resolution=build.START)
    small, _, k1 = _gap(problem, tol, max_nodes=40)
    assert k0.nodes < k1.nodes <= 40 * len(k1.grids)
    assert small < 0.5 * coarse
    # Refined to the end (no cell holds a boundary back by more than 2 eps, as
    # estimated: the robot's region, then each leg's), the bands are of the order of
    # the tolerance: the polygons alone (inner ones inside, outer ones outside) leave
    # up to 2.5 of it.
    tol = 3e-4
    coarse, coarse_legs, k0 = _gap(problem, tol, resolution=build.START)
    full, full_legs, k2 = _gap(problem, tol)
    assert k0.nodes < k2.nodes
    assert full <= coarse and full <= 12 * tol
    assert full_legs <= 12 * tol < coarse_legs


def test_the_budget_counts_the_corners_a_split_adds() -> None:
    """Neighbouring cells share the corners their splits add: counted exactly, a budget
    that stops the refinement is used to within one split (at most 3^3 - 2^3 = 19 new
    corners), never passed."""
    problem = joints_problem()
    for budget in (60, 150):
        kinds = _gap(problem, 1e-4, max_nodes=budget)[-1]
        limit = budget * len(kinds.grids)
        assert limit - 19 < kinds.nodes <= limit


def test_refined_inner_stays_inside_the_outer_of_more_poses() -> None:
    """The refined inner sets hold no design that a dense uniform grid's outer sets refuse."""
    import shapely

    problem = lengths_problem(workspaces=[workspace(rotation={"x": [-8, 8], "y": [-6, 6]})])
    refined = _gap(problem, 2e-3, max_nodes=400)[-1]
    dense = _gap(problem, 2e-3, resolution=14)[-1]
    for i in range(len(problem.legs)):
        a = refined.inner["length"].legs[i]
        b = dense.outer["length"].legs[i]
        assert shapely.difference(a, b).area <= 1e-9 * max(b.area, 1e-12)


def _length_pairs(one, two):
    """Each leg's inner, then outer, length sets of two ``TurningKinds``, side by side."""
    for bound in ("inner", "outer"):
        yield from zip(
            getattr(one, bound)["length"].legs, getattr(two, bound)["length"].legs, strict=True
        )


def test_length_sets_drawn_in_chunks_are_the_same(monkeypatch) -> None:
    """The length sets of many sample rotations, drawn a few at a time and intersected,
    are those drawn at once."""
    import shapely

    from hexdesign.motions import sets

    problem = joints_problem()
    whole = _gap(problem, 3e-3, resolution=3)[-1]
    monkeypatch.setattr(sets, "CHUNK", 7)
    chunked = _gap(problem, 3e-3, resolution=3)[-1]
    x0, y0, x1, y1 = whole.outer["length"].window
    eps = 3e-3 * max(x1 - x0, y1 - y0)
    for a, b in _length_pairs(whole, chunked):
        assert not a.is_empty
        # The same sets, each drawn within eps (the drawings follow what is cut).
        assert shapely.hausdorff_distance(a.boundary, b.boundary) <= 2 * eps


def test_chunks_kept_between_rounds_are_the_sets_drawn_afresh(monkeypatch) -> None:
    """The refinement keeps each chunk's inner length sets between its rounds (keyed by
    the chunk's nodes, levels and margins): the same regions as drawing every chunk
    at every round."""
    import shapely

    from hexdesign.motions import sets

    problem = joints_problem()
    kept = _gap(problem, 1e-3, max_nodes=200)[-1]
    monkeypatch.setattr(sets, "_chunk_key", lambda *a: None)
    fresh = _gap(problem, 1e-3, max_nodes=200)[-1]
    assert kept.nodes == fresh.nodes
    for a, b in zip(kept.inner["length"].legs, fresh.inner["length"].legs, strict=True):
        assert not a.is_empty
        assert shapely.equals_exact(shapely.normalize(a), shapely.normalize(b), 0.0)


@pytest.mark.parametrize(
    ("case", "tol", "budget"),
    [
        ("lengths", 1e-4, 400),  # the budget stops the refinement: new nodes at the end
        ("joints", 3e-4, None),  # refined to the end: the last test's near nodes alone
    ],
)
def test_outer_sets_at_the_near_nodes_hold_the_outer_at_all_and_keep_the_gap(
    monkeypatch, case, tol, budget
) -> None:
    """The final outer sets are drawn at the nodes near a boundary (and the new ones):
    fewer poses, so they hold the outer sets at every node (they are outer too), and
    the bands are about as narrow. While the robot's region is refined, the nodes are
    tested at its vertices alone, so a leg's outer set may widen where its boundary is
    not the robot's: here the robot's band widens by 0.06 %, on the motion base and the
    telescope hexapod not at all."""
    import shapely

    if case == "lengths":
        problem = lengths_problem(
            workspaces=[workspace(rotation={"x": [-8, 8], "y": [-6, 6], "z": [-10, 10]})]
        )
    else:
        problem = joints_problem()
    chosen_nodes: list[int] = []
    of = build._NearNodes.of

    def counted(self, g):
        out = of(self, g)
        chosen_nodes.append(len(out.rotations))
        return out

    monkeypatch.setattr(build._NearNodes, "of", counted)
    near = _gap(problem, tol, max_nodes=budget)
    monkeypatch.setattr(build._NearNodes, "of", lambda self, g: g)
    every = _gap(problem, tol, max_nodes=budget)
    assert near[-1].nodes == every[-1].nodes
    if budget is not None:  # the selection leaves nodes out (refined to the end, few)
        assert sum(chosen_nodes) < 0.6 * near[-1].nodes
    x0, y0, x1, y1 = every[-1].outer["length"].window
    eps = tol * max(x1 - x0, y1 - y0)
    for name in every[-1].outer:
        for a, b in zip(near[-1].outer[name].legs, every[-1].outer[name].legs, strict=True):
            # Each drawn within eps of its exact set, and the exact sets nested.
            assert shapely.difference(b, a.buffer(eps)).area <= 1e-12 * max(a.area, 1e-12)
    for k in (0, 1):  # the robot's band, the legs' widest (to rounding, never narrower)
        assert (1 - 1e-9) * every[k] <= near[k] <= 1.01 * every[k]


def test_exempt_sets_clipped_to_the_window_change_nothing(monkeypatch) -> None:
    """The rotation-free sets are cut to the window before the chunks use them (every
    chunk's sets lie in it): the regions are those drawn with the whole sets."""
    import shapely

    from hexdesign.motions import sets

    problem = lengths_problem()
    clipped = _gap(problem, 1e-3, max_nodes=150)[-1]
    monkeypatch.setattr(sets, "_within_window", lambda exempt, window, cache: exempt)
    whole = _gap(problem, 1e-3, max_nodes=150)[-1]
    assert clipped.nodes == whole.nodes
    for a, b in _length_pairs(clipped, whole):
        assert not a.is_empty
        assert shapely.symmetric_difference(a, b).area <= 1e-12 * a.area


def test_threads_change_nothing(monkeypatch) -> None:
    """The kinds' regions drawn on one thread and on several are the same polygons."""
    from hexdesign.sets import threads

    problem = joints_problem()
    monkeypatch.setenv(threads.ENV, "1")
    one = _gap(problem, 1e-3, max_nodes=120)[-1]
    monkeypatch.setenv(threads.ENV, "3")
    many = _gap(problem, 1e-3, max_nodes=120)[-1]
    assert one.nodes == many.nodes
    for bound in ("inner", "outer"):
        for name, kind in getattr(one, bound).items():
            for a, b in zip(kind.legs, getattr(many, bound)[name].legs, strict=True):
                assert not a.is_empty
                assert a.equals_exact(b, 0.0)
