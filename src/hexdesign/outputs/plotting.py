"""Figures with matplotlib (imported when a function here is called).

Every ``plot_*`` function takes ``ax=None`` (a new figure then) and returns the
artists it drew, so that tests and notebooks can inspect them.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import shapely

from hexdesign.model.problem import Problem, Trajectory

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from hexdesign.regions import Regions

__all__ = [
    "plot_geometry",
    "plot_leg_construction",
    "plot_regions",
    "save_figure",
]

LEG_COLORS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
)


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(6, 6))
    return ax


def _design_axes(
    ax: Axes, window: tuple[float, float, float, float], title: str = "", units: str | None = None
) -> None:
    ax.set_xlim(window[0], window[2])
    ax.set_ylim(window[1], window[3])
    ax.set_aspect("equal")
    unit = f", {units}" if units else ""
    ax.set_xlabel(f"$R_1$ (base radius{unit})")
    ax.set_ylabel(f"$r_1$ (platform radius{unit})")
    if title:
        ax.set_title(title)


def plot_geometry(
    geom: shapely.Geometry, ax: Axes | None = None, *, fill: bool = True, **kwargs: Any
) -> list[Any]:
    """Draw a (Multi)Polygon: filled patches (``fill``) or outlines; returns the artists.

    One patch per polygon (holes included), from :func:`shapely.plotting.patch_from_polygon`;
    parts that are not polygons (lines, points) and empty geometries draw nothing.
    """
    from shapely.plotting import patch_from_polygon

    ax = _axes(ax)
    style = dict(kwargs)
    if not fill:
        style.setdefault("facecolor", "none")
    artists: list[Any] = []
    for poly in shapely.get_parts(geom):
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        patch = patch_from_polygon(poly, **style)
        ax.add_patch(patch)
        artists.append(patch)
    return artists


def _one_legend_entry(drawn: list[Any]) -> list[Any]:
    """Keep the legend label on the first artist of a geometry only (its parts share it)."""
    for extra in drawn[1:]:
        extra.set_label("_nolegend_")
    return drawn


def _leg_outlines(geoms: Sequence[Any], ax: Axes) -> list[Any]:
    """Each leg's set outlined in its colour; an empty leg keeps a legend entry."""
    artists: list[Any] = []
    for i, geom in enumerate(geoms):
        color = LEG_COLORS[i % len(LEG_COLORS)]
        drawn = plot_geometry(
            geom, ax, fill=False, edgecolor=color, linewidth=1.2, label=f"leg {i + 1}"
        )
        if not drawn:  # keep the legend entry of an empty leg
            drawn = ax.plot([], [], color=color, label=f"leg {i + 1} (empty)")
        artists += _one_legend_entry(drawn)
    return artists


def plot_regions(
    regions: Regions,
    ax: Axes | None = None,
    *,
    legs: bool = True,
    title: str | None = None,
    design: tuple[float, float] | None = None,
) -> list[Any]:
    """The per-leg regions (outlines, one colour a leg) and the common region (filled);
    ``design`` ``(R1, r1)``, in the regions' plane, is marked with a star."""
    ax = _axes(ax)
    artists: list[Any] = []
    if legs:
        artists += _leg_outlines(regions.legs, ax)
    common = plot_geometry(
        regions.common,
        ax,
        facecolor="0.3",
        edgecolor="black",
        alpha=0.6,
        linewidth=1.5,
        label="all legs",
    )
    _one_legend_entry(common)
    artists += common
    if design is not None:
        artists += ax.plot(
            [design[0]], [design[1]], "*", color="tab:red", markersize=14,
            markeredgecolor="black", label=f"chosen design ({design[0]:.4g}, {design[1]:.4g})",
        )  # fmt: skip
    name = regions.problem.name or os.path.basename(regions.problem.source)
    if title is None:
        title = f"{name}: allowable region" + (" (empty)" if regions.is_empty else "")
    _design_axes(ax, regions.window.bounds, title, regions.problem.units)
    if artists:
        ax.legend(loc="upper right", fontsize="small")
    return artists


def plot_leg_construction(
    problem: Problem,
    *,
    leg: int = 0,
    trajectory: int = 0,
    segment: int = 0,
    fig: Figure | None = None,
    tolerance: float | None = None,
) -> Figure:
    """The paper's Figure 3 for one leg (0-based) and one segment, in four panels.

    1. maximal ellipses at the segment's ends (thin) and minimal ones (dashed);
    2. their intersection (the maximum-length region);
    3. the union of the minimal ellipses over the segment (exact, not sampled);
    4. the allowable region of the leg for this segment.
    """
    import matplotlib.pyplot as plt

    from hexdesign.constraints import Context
    from hexdesign.constraints.lengths import leg_sets
    from hexdesign.geometry import stacked_geometry
    from hexdesign.regions import DEFAULT_TOLERANCE, default_window

    traj = problem.trajectories[trajectory]
    path = traj.path
    ends = (path[segment], path[min(segment + 1, len(path) - 1)])
    one = Problem(
        legs=(problem.legs[leg],),
        trajectories=(Trajectory(path=ends, orientation=traj.orientation, name=traj.name),),
        euler=problem.euler,
        name=problem.name,
        source=problem.source,
    )
    geo = stacked_geometry(one)
    window = (problem.window or default_window(problem)).bounds
    eps = (tolerance or DEFAULT_TOLERANCE) * max(window[2] - window[0], window[3] - window[1])
    maximal, minimal = leg_sets(Context(one, geo, window, eps))
    inter = shapely.intersection_all(maximal[0])
    union = shapely.union_all(minimal[0])
    final = shapely.difference(inter, union)
    if fig is None:
        fig = plt.figure(figsize=(13, 3.8))
    axes = fig.subplots(1, 4)
    for geom in maximal[0]:
        plot_geometry(geom, axes[0], fill=False, edgecolor="black", linewidth=0.8)
    for geom in minimal[0][: len(geo.points)]:
        plot_geometry(geom, axes[0], fill=False, edgecolor="black", linewidth=0.8, linestyle="--")
    plot_geometry(inter, axes[1], facecolor="tab:blue", alpha=0.35, edgecolor="tab:blue")
    plot_geometry(union, axes[2], facecolor="tab:red", alpha=0.35, edgecolor="tab:red")
    plot_geometry(final, axes[3], facecolor="0.6", edgecolor="black", linewidth=2)
    titles = (
        "maximal (—) and minimal (--) ellipses",
        "intersection of maximal ellipses",
        "union of minimal ellipses",
        "allowable region",
    )
    for ax, title in zip(axes, titles, strict=True):
        _design_axes(ax, window, title, problem.units)
    label = traj.name or f"trajectory {trajectory + 1}"
    fig.suptitle(f"Leg {leg + 1}, {label}, segment {segment + 1}: leg-length constraints")
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str]) -> None:
    """Save ``fig`` (format from the suffix: .png, .svg, .pdf) atomically, then close it."""
    import matplotlib.pyplot as plt

    from hexdesign.outputs.files import write_atomic

    fmt = os.fspath(path).rsplit(".", 1)[-1].lower()
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=150, bbox_inches="tight")
    plt.close(fig)
    write_atomic(path, buf.getvalue())


# --------------------------------------------------------------------------- joint limits


def _joint_context(
    problem: Problem, leg: int, trajectory: int, segment: int, tolerance: float | None
) -> Any:
    """The one-leg, one-segment problem of a joint figure, with its context."""
    from hexdesign.constraints import Context
    from hexdesign.geometry import stacked_geometry
    from hexdesign.regions import DEFAULT_TOLERANCE, default_window

    traj = problem.trajectories[trajectory]
    path = traj.path
    ends = (path[segment], path[min(segment + 1, len(path) - 1)])
    one = Problem(
        legs=(problem.legs[leg],),
        trajectories=(Trajectory(path=ends, orientation=traj.orientation, name=traj.name),),
        euler=problem.euler,
        name=problem.name,
        source=problem.source,
    )
    window = (problem.window or default_window(problem)).bounds
    eps = (tolerance or DEFAULT_TOLERANCE) * max(window[2] - window[0], window[3] - window[1])
    return Context(one, stacked_geometry(one), window, eps)


def plot_joint_construction(
    problem: Problem,
    *,
    leg: int = 0,
    trajectory: int = 0,
    segment: int = 0,
    joint: str = "base",
    ax: Axes | None = None,
    tolerance: float | None = None,
) -> list[Any]:
    """The paper's Figure 6: one joint's allowable region for one leg and one segment.

    For each face of the joint's pyramid, the lines ``L0`` (thin) and ``L1``
    (dashed) where the leg lies in the face's plane at the segment's start and end
    (``lambda = 0, 1``), in the face's colour; for a cone, its conic at both ends
    (thin, dashed); and the closed allowable region of the joint (thick). ``leg``,
    ``trajectory`` and ``segment`` are 0-based; ``joint`` is ``"base"`` or ``"platform"``.

    Returns the artists drawn (lines, then the region's patches).
    """
    from hexdesign.constraints.joints import joint_sets

    if joint not in ("base", "platform"):
        raise ValueError(f"joint: expected 'base' or 'platform', got {joint!r}")
    ax = _axes(ax)
    ctx = _joint_context(problem, leg, trajectory, segment, tolerance)
    sets = joint_sets(ctx)
    table = sets.limits
    window = ctx.window
    xmin, ymin, xmax, ymax = window
    reach = 2.0 * np.hypot(xmax - xmin, ymax - ymin) + np.hypot(xmin + xmax, ymin + ymax)
    chosen = np.flatnonzero(table.joint[sets.limit] == joint)
    artists: list[Any] = []
    styles = ("-", "--")
    cone_arcs = sets.cones.arcs(window, ctx.eps) if len(sets.cone_rows) else []
    for row in chosen:
        lim = int(sets.limit[row])
        end = int(sets.point[row])  # 0: lambda = 0, 1: lambda = 1
        color = LEG_COLORS[lim % len(LEG_COLORS)]
        style = styles[min(end, 1)]
        label = (
            f"{table.label(lim)}, $L_{end}$"
            if table.face[lim] >= 0
            else f"{table.label(lim)}, $\\lambda = {end}$"
        )
        if table.face[lim] >= 0:
            ux, uy, level = sets.lines[row]
            if not np.isfinite(level):
                continue
            foot = level * np.array([ux, uy])
            along = np.array([-uy, ux])
            xy = np.stack([foot - reach * along, foot + reach * along])
        else:
            xy = cone_arcs[int(np.searchsorted(sets.cone_rows, row))]
            if not len(xy):
                continue
        (line,) = ax.plot(
            xy[:, 0], xy[:, 1], color=color, linestyle=style, linewidth=0.9, label=label
        )
        artists.append(line)
    region = shapely.intersection_all(
        np.asarray(list(sets.polygons[chosen]) or [ctx.window_polygon], dtype=object)
    )
    patches = plot_geometry(
        region, ax, facecolor="0.85", edgecolor="black", linewidth=2.5, label="allowable region"
    )
    _one_legend_entry(patches)
    artists += patches
    traj = problem.trajectories[trajectory]
    name = traj.name or f"trajectories[{trajectory}]"
    empty = " (empty)" if region.is_empty else ""
    _design_axes(ax, window, f"Leg {leg + 1}, {name}, segment {segment + 1}: {joint} joint{empty}")
    if artists:
        ax.legend(loc="upper right", fontsize="x-small")
    return artists


def plot_joint_region(
    regions: Regions, ax: Axes | None = None, *, title: str | None = None
) -> list[Any]:
    """The joint-limit regions alone: each leg's outline (one colour a leg) and all legs' (filled).

    Returns the artists drawn; nothing but the axes when the problem has no joint limits.
    """
    ax = _axes(ax)
    artists: list[Any] = []
    kind = regions.kinds.get("joints")
    if kind is not None:
        artists += _leg_outlines(kind.legs, ax)
        common = plot_geometry(
            kind.common,
            ax,
            facecolor="tab:cyan",
            edgecolor="black",
            alpha=0.5,
            linewidth=1.5,
            label="all legs",
        )
        _one_legend_entry(common)
        artists += common
    name = regions.problem.name or os.path.basename(regions.problem.source)
    if title is None:
        title = f"{name}: joint limits" + ("" if kind is not None else " (none)")
    _design_axes(ax, regions.window.bounds, title, regions.problem.units)
    if artists:
        ax.legend(loc="upper right", fontsize="small")
    return artists


# --------------------------------------------------------------------------- design, workspace, robot
# Added with hexdesign.design, hexdesign.workspace and hexdesign.report.

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.design.choice import DesignChoice
    from hexdesign.outputs.report import BoundaryAttribution

__all__ += [
    "plot_boundary_attribution",
    "plot_design",
    "plot_robot",
    "plot_trajectory_regions",
    "plot_workspace_cuts",
]


def plot_design(
    choice: DesignChoice, ax: Axes | None = None, *, title: str | None = None
) -> list[Any]:
    """The inner common region, each part's tolerance circle, and the chosen design.

    Returns the artists: the region's patches, then per part its circle and its
    centre's marker (the chosen design, best part, first). An empty choice draws
    the window only, with the reason in the title.
    """
    from matplotlib.patches import Circle

    ax = _axes(ax)
    regions = choice.regions
    artists: list[Any] = plot_geometry(
        regions.common, ax, facecolor="0.75", edgecolor="black", linewidth=1.2, label="inner region"
    )
    _one_legend_entry(artists)
    for k, part in enumerate(choice.parts):
        best = k == 0
        color = "tab:red" if best else "tab:blue"
        circle = Circle(
            (part.R1, part.r1),
            part.tolerance,
            fill=False,
            edgecolor=color,
            linewidth=1.5 if best else 1.0,
            linestyle="-" if best else "--",
            label=(
                f"tolerance {part.tolerance:.3g} (chosen)"
                if best
                else "other parts"
                if k == 1
                else None
            ),
        )
        ax.add_patch(circle)
        (marker,) = ax.plot(
            [part.R1],
            [part.r1],
            marker="*" if best else "o",
            markersize=12 if best else 5,
            color=color,
            linestyle="none",
            label=f"design R1 = {part.R1:.4g}, r1 = {part.r1:.4g}" if best else None,
        )
        artists += [circle, marker]
    name = regions.problem.name or os.path.basename(regions.problem.source)
    if title is None:
        title = f"{name}: chosen design" if choice.parts else f"{name}: no design (empty region)"
    _design_axes(ax, regions.window.bounds, title, regions.problem.units)
    if choice.parts:
        # Zoom on the region: the chosen design is what matters here.
        x0, y0, x1, y1 = regions.common.bounds
        pad = 0.08 * max(x1 - x0, y1 - y0)
        ax.set_xlim(max(regions.window.R1[0], x0 - pad), min(regions.window.R1[1], x1 + pad))
        ax.set_ylim(max(regions.window.r1[0], y0 - pad), min(regions.window.r1[1], y1 + pad))
        ax.legend(loc="best", fontsize="small")
    return artists


def plot_workspace_cuts(
    problem: Problem,
    R1: float,
    r1: float,
    *,
    orientation: tuple[float, float, float] | None = None,
    z_levels: Any = None,
    ax: Axes | None = None,
    tolerance: float | None = None,
) -> list[Any]:
    """The workspace of a design cut at several heights, with the trajectories near them.

    The paper's Figure 8: each level's cut is outlined in its own colour; the
    trajectories at ``orientation`` (default the first trajectory's) whose height
    comes within half a level spacing of a level are drawn projected on the
    plane: red when all of the trajectory is nearest to one level (its label
    gives its height), black when it spans several. Other orientations have other
    workspaces and are not drawn.

    Parameters
    ----------
    z_levels
        Heights of the cuts; default :func:`hexdesign.workspace.default_z_levels`.

    Returns
    -------
    list
        The cuts' patches (per level, in order; an empty level draws an empty
        legend line) then the trajectories' lines.
    """
    import matplotlib as mpl

    from hexdesign.design.workspace import cut_orientation, default_z_levels, workspace_cut
    from hexdesign.regions import DEFAULT_TOLERANCE

    ax = _axes(ax)
    orient = cut_orientation(problem, orientation)
    levels = [
        float(z) for z in (default_z_levels(problem, orient) if z_levels is None else z_levels)
    ]
    cmap = mpl.colormaps["viridis"]
    colors = [cmap(0.85 * k / max(len(levels) - 1, 1)) for k in range(len(levels))]
    half = 0.5 * (
        min(np.diff(sorted(levels))) if len(levels) > 1 else 0.1 * problem.legs[0].rho_max
    )
    near: list[tuple[int, Any, float, float]] = []  # trajectory, path, z range
    for k, traj in enumerate(problem.trajectories):
        if not np.allclose(traj.orientation, orient, atol=1e-9):
            continue
        path = np.asarray(traj.path, float).reshape(-1, 3)
        zlo, zhi = float(path[:, 2].min()), float(path[:, 2].max())
        if zhi >= min(levels) - half and zlo <= max(levels) + half:
            near.append((k, path, zlo, zhi))

    def nearest(z: float) -> int:
        return int(np.argmin([abs(z - level) for level in levels]))

    holding = {nearest(zlo) for _, _, zlo, zhi in near if nearest(zlo) == nearest(zhi)}
    artists: list[Any] = []
    boxes = []
    not_clipped: set[str] = set()
    for j, (z, color) in enumerate(zip(levels, colors, strict=True)):
        cut = workspace_cut(
            problem, R1, r1, z, orientation=orient, tolerance=tolerance or DEFAULT_TOLERANCE
        )
        not_clipped.update(cut.not_clipped)
        drawn = plot_geometry(
            cut.geometry,
            ax,
            fill=False,
            edgecolor=color,
            linewidth=2.8 if j in holding else 1.4,
            label=f"z = {z:g}",
        )
        if not drawn:
            drawn = ax.plot([], [], color=color, label=f"z = {z:g} (empty)")
        _one_legend_entry(drawn)
        artists += drawn
        if cut.bounds is not None:
            boxes.append(cut.bounds)
    for k, path, zlo, zhi in near:
        line_color = "tab:red" if nearest(zlo) == nearest(zhi) else "black"
        name = problem.trajectories[k].name or f"trajectories[{k}]"
        span = f"z = {zlo:g}" if zhi - zlo <= 1e-9 * max(1.0, abs(zhi)) else f"z {zlo:g} to {zhi:g}"
        (line,) = ax.plot(
            path[:, 0],
            path[:, 1],
            color=line_color,
            linewidth=3.5,
            solid_capstyle="round",
            marker="o",
            markersize=6,
            markerfacecolor="white",
            markeredgecolor=line_color,
            markeredgewidth=1.5,
            label=f"{name} ({span})",
            zorder=5,
        )
        artists.append(line)
        boxes.append((path[:, 0].min(), path[:, 1].min(), path[:, 0].max(), path[:, 1].max()))
    if boxes:
        b = np.asarray(boxes, float)
        x0, y0 = b[:, 0].min(), b[:, 1].min()
        x1, y1 = b[:, 2].max(), b[:, 3].max()
        pad = 0.05 * max(x1 - x0, y1 - y0, 1e-9)
        ax.set_xlim(x0 - pad, x1 + pad)
        ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    unit = f", {problem.units}" if problem.units else ""
    ax.set_xlabel(f"x (platform centre{unit})")
    ax.set_ylabel(f"y (platform centre{unit})")
    psi, theta, phi = orient
    note = f"; {', '.join(sorted(not_clipped))} not clipped" if not_clipped else ""
    ax.set_title(
        f"workspace of R1 = {R1:.4g}, r1 = {r1:.4g}\n"
        f"orientation ({psi:g}, {theta:g}, {phi:g}){note}",
        fontsize="medium",
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize="x-small")
    return artists


#: What :func:`plot_robot` can highlight.
Highlight = Literal["interference"]


def plot_robot(
    problem: Problem,
    R1: float,
    r1: float,
    *,
    trajectory: int = 0,
    lam: float | None = None,
    highlight: Highlight | None = None,
    ax: Any = None,
) -> list[Any]:
    """A 3-D view of the robot ``(R1, r1)`` at one pose of a trajectory.

    Draws the base polygon (the ``A_i`` in the order of ``alpha_i``), the platform
    polygon (the ``B_i`` in the order of ``beta_i``), the legs (one colour each,
    labelled with their lengths) and the path.

    Parameters
    ----------
    problem
        The robot and its trajectories.
    R1, r1
        The design, in the problem's length unit.
    trajectory
        Index of the trajectory (0-based, as in the problem file's list).
    lam
        The pose at this fraction (in [0, 1]) of the trajectory's length along its
        path (for a one-segment trajectory, the paper's ``lambda``). Default: the
        start, or with ``highlight`` the worst pose.
    highlight
        ``"interference"``: the two links closest to each other at the pose are drawn
        thick and red, their closest points joined by a dotted line; without ``lam``
        the pose is the worst one, where the clearance between two links is smallest
        along the trajectory (from :func:`hexdesign.check_design`, certified).
    ax
        A 3-D axes (``projection="3d"``); default a new figure.

    Returns
    -------
    list
        The base polygon's line, the platform's line, the legs' lines (in leg
        order), the path's line; with ``highlight``, then the closest points' line
        and markers.
    """
    import matplotlib.pyplot as plt

    from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions

    if not 0 <= trajectory < len(problem.trajectories):
        raise ValueError(
            f"trajectory: expected 0 to {len(problem.trajectories) - 1}, got {trajectory}"
        )
    if lam is not None and not 0.0 <= lam <= 1.0:
        raise ValueError(f"lam: expected a fraction in [0, 1], got {lam!r}")
    if highlight not in (None, "interference"):
        raise ValueError(f"highlight: expected None or 'interference', got {highlight!r}")
    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    elif not hasattr(ax, "zaxis"):
        raise ValueError("ax: expected a 3-D axes (projection='3d'), got a 2-D one")
    traj = problem.trajectories[trajectory]
    path = np.asarray(traj.path, float).reshape(-1, 3)
    closest = None
    if highlight is None:
        centre = _point_along(path, 0.0 if lam is None else lam)
    else:
        centre, closest = _closest_links(problem, R1, r1, trajectory, lam)
    rot = matrix_from_euler(problem.euler, traj.orientation)
    A = R1 * base_directions(problem)
    B = centre + r1 * platform_directions(problem) @ rot.T
    hot = closest.legs if closest is not None else ()
    artists = _draw_robot(ax, problem, R1, r1, A, B, hot)
    (line,) = ax.plot(
        path[:, 0], path[:, 1], path[:, 2], color="tab:gray", linestyle=":", linewidth=1.5,
        marker=".", label=traj.name or f"trajectories[{trajectory}]",
    )  # fmt: skip
    artists.append(line)
    if closest is not None and closest.item is not None:
        i, j = closest.legs
        P, Q = _closest_points(A[i], B[i], A[j], B[j])
        artists += ax.plot([P[0], Q[0]], [P[1], Q[1]], [P[2], Q[2]], "k:", linewidth=1.5)
        artists.append(ax.scatter(*np.stack([P, Q]).T, color="black", s=12))
    _robot_axes(ax, np.concatenate([A, B, path]), problem.units)
    if closest is None:
        psi, theta, phi = traj.orientation
        title = (
            f"robot at C = ({centre[0]:.3g}, {centre[1]:.3g}, {centre[2]:.3g}), "
            f"orientation ({psi:g}, {theta:g}, {phi:g})"
        )
    else:
        title = closest.title(R1, r1, traj.name or f"trajectories[{trajectory}]", lam)
    ax.set_title(title, fontsize="medium" if closest is None else "small")
    ax.legend(loc="upper left", bbox_to_anchor=(1.05, 1.0), fontsize="x-small")
    return artists


def plot_robot_3d(
    problem: Problem,
    R1: float,
    r1: float,
    *,
    trajectory: int = 0,
    lam: float | None = None,
    ax: Any = None,
) -> list[Any]:
    """:func:`plot_robot` with ``highlight="interference"``: the worst pose, closest links."""
    return plot_robot(
        problem, R1, r1, trajectory=trajectory, lam=lam, highlight="interference", ax=ax
    )


def _draw_robot(
    ax: Any, problem: Problem, R1: float, r1: float, A: Any, B: Any, hot: Sequence[int]
) -> list[Any]:
    """The base and platform polygons and the legs; the legs in ``hot`` thick and red."""
    artists: list[Any] = []
    for pts, angles, style in (
        (A, [leg.alpha for leg in problem.legs], {"color": "0.3", "label": f"base, R1 = {R1:.4g}"}),
        (
            B,
            [leg.beta for leg in problem.legs],
            {"color": "black", "label": f"platform, r1 = {r1:.4g}"},
        ),
    ):
        order = np.argsort(np.asarray(angles, float) % 360.0, kind="stable")
        loop = np.asarray(pts)[[*order, order[0]]]
        (line,) = ax.plot(loop[:, 0], loop[:, 1], loop[:, 2], linewidth=2, **style)
        artists.append(line)
    for i in range(len(problem.legs)):
        length = float(np.linalg.norm(B[i] - A[i]))
        red = i in hot
        (line,) = ax.plot(
            [A[i, 0], B[i, 0]],
            [A[i, 1], B[i, 1]],
            [A[i, 2], B[i, 2]],
            # highlighted legs red, the others grey; otherwise one colour a leg
            color="tab:red" if red else ("0.6" if hot else LEG_COLORS[i % len(LEG_COLORS)]),
            linewidth=3.5 if red else 2.0,
            marker="o",
            markersize=3,
            label=f"leg {i + 1}: {length:.4g}",
        )
        artists.append(line)
    return artists


def _robot_axes(ax: Any, pts: Any, units: str | None = None) -> None:
    """Equal scales on the three axes: the box's sides in proportion to the ranges."""
    from matplotlib.ticker import MaxNLocator

    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid = (lo + hi) / 2
    half = 0.55 * max(float(np.max(hi[:2] - lo[:2])), 1e-9)
    zlo, zhi = min(0.0, float(lo[2])), max(0.0, float(hi[2]))
    zpad = 0.05 * max(zhi - zlo, 1e-9)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(zlo - zpad, zhi + zpad)
    ax.set_box_aspect((2 * half, 2 * half, zhi - zlo + 2 * zpad))
    ax.zaxis.set_major_locator(MaxNLocator(4))
    unit = f" ({units})" if units else ""
    ax.set_xlabel(f"x{unit}")
    ax.set_ylabel(f"y{unit}")
    ax.set_zlabel(f"z{unit}")


@dataclass(frozen=True)
class _Closest:
    """The pair of links closest to each other at a pose, from the interference check."""

    item: Any  # the check's worst item (None for fewer than two legs)
    legs: tuple[int, int]  # 0-based, (-1, -1) without an item
    segment: int  # 0-based, of the whole path
    lam: float

    def title(self, R1: float, r1: float, name: str, lam: float | None) -> str:
        if self.item is None:
            return f"R1 = {R1:g}, r1 = {r1:g}"
        worst = self.item
        pair = f"legs {worst.legs[0]} and {worst.legs[1]}"
        if worst.value < 0.0:
            what = f"{pair} cross, {-worst.value:.3g} from the nearest link end"
        elif worst.limit > 0.0:
            relation = "<" if not worst.ok else ">="
            what = f"{pair} closest: clearance {worst.value:.3g} {relation} d = {worst.limit:g}"
        else:
            what = f"{pair} closest: clearance {worst.value:.3g}"
        where = f"pose at {lam:g} of the path" if lam is not None else "worst pose"
        return (
            f"R1 = {R1:g}, r1 = {r1:g}: {what}\n"
            f"{where} on {name}, segment {self.segment + 1}, lambda = {self.lam:.3g}"
        )


def _closest_links(
    problem: Problem, R1: float, r1: float, trajectory: int, lam: float | None
) -> tuple[Any, _Closest]:
    """The pose (the worst one, or at ``lam`` of the path) and the closest pair of links there."""
    import dataclasses

    from hexdesign.check import check_design
    from hexdesign.model.problem import Interference

    traj = problem.trajectories[trajectory]
    path = np.asarray(traj.path, float).reshape(-1, 3)
    if lam is not None:
        centre = _point_along(path, lam)
        segment, local = _segment_at(path, lam)
        here = (float(centre[0]), float(centre[1]), float(centre[2]))
        traj = Trajectory(path=(here,), orientation=traj.orientation, name=traj.name)
    interference = problem.interference or Interference(0.0)
    one = dataclasses.replace(problem, trajectories=(traj,), interference=interference)
    worst = check_design(one, R1, r1, kinds=("interference",)).worst
    if lam is None:
        segment, local = (worst.segment, worst.where.lam) if worst is not None else (0, 0.0)
        segs = path if len(path) > 1 else np.vstack([path, path])
        centre = segs[segment] + local * (segs[segment + 1] - segs[segment])
    legs = (worst.legs[0] - 1, worst.legs[1] - 1) if worst is not None else (-1, -1)
    return centre, _Closest(worst, legs, segment, local)


def _segment_at(path: Any, lam: float) -> tuple[int, float]:
    """The segment (0-based) and its lambda at the fraction ``lam`` of the path's length."""
    if len(path) == 1:
        return 0, 0.0
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    total = float(steps.sum())
    if total == 0.0:
        return 0, 0.0
    ends = np.cumsum(steps)
    k = min(int(np.searchsorted(ends, lam * total)), len(steps) - 1)
    before = ends[k] - steps[k]
    return k, 0.0 if steps[k] == 0.0 else min(max((lam * total - before) / steps[k], 0.0), 1.0)


def _point_along(path: Any, lam: float) -> Any:
    """The point at the fraction ``lam`` of the polyline's length."""
    if len(path) == 1:
        return path[0]
    k, local = _segment_at(path, lam)
    return path[k] + local * (path[k + 1] - path[k])


def plot_trajectory_regions(
    problem: Problem, regions: Regions | None = None, *, ax: Axes | None = None
) -> list[Any]:
    """Each trajectory's own allowable region (thin grey), the legs' and the common region.

    The paper's Figure 4: the designs that suit one trajectory, for every
    trajectory, and at the centre those that suit them all.

    Returns
    -------
    list
        The trajectories' outlines (one patch list per trajectory, flattened; an
        empty one draws nothing), then :func:`plot_regions`'s artists.
    """
    from dataclasses import replace

    from hexdesign.regions import allowable_region

    ax = _axes(ax)
    if regions is None:
        regions = allowable_region(problem)
    artists: list[Any] = []
    for k, traj in enumerate(problem.trajectories):
        one = allowable_region(
            replace(problem, trajectories=(traj,)),
            tolerance=regions.tolerance,
            window=regions.window,
        )
        drawn = plot_geometry(
            one.common, ax, fill=False, edgecolor="0.7", linewidth=0.4,
            label="one trajectory each" if k == 0 else "_nolegend_",
        )  # fmt: skip
        _one_legend_entry(drawn)
        artists += drawn
    n = len(problem.trajectories)
    name = problem.name or os.path.basename(problem.source)
    title = f"{name}\neach of the {n} trajectories alone (grey), all of them (filled)"
    artists += plot_regions(regions, ax, title=title)
    ax.title.set_fontsize("medium")
    ax.legend(loc="lower left", fontsize="small", framealpha=0.95)
    return artists


def plot_boundary_attribution(
    attribution: BoundaryAttribution, ax: Axes | None = None
) -> list[Any]:
    """The common region's boundary, each sample coloured by the leg that bounds it there.

    Returns the region's patches, then one scatter per leg (and one for the
    window's edges) in the order of the legend.
    """
    ax = _axes(ax)
    regions = attribution.regions
    artists: list[Any] = plot_geometry(regions.common, ax, facecolor="0.9", edgecolor="0.6")
    pts = attribution.points
    for leg in sorted(set(attribution.legs)):
        mask = np.asarray([a == leg for a in attribution.legs])
        if leg == 0:
            color, label = "black", "window edge"
        else:
            which = sorted(
                {
                    f"{kind} {constraint}".strip()
                    for kind, constraint, m in zip(
                        attribution.kinds, attribution.constraints, mask, strict=True
                    )
                    if m
                }
            )
            color = LEG_COLORS[(leg - 1) % len(LEG_COLORS)]
            label = f"leg {leg}: {', '.join(which)}"
        artists.append(
            ax.scatter(pts[mask, 0], pts[mask, 1], s=10, color=color, label=label, zorder=3)
        )
    name = regions.problem.name or os.path.basename(regions.problem.source)
    _design_axes(
        ax, regions.window.bounds, f"{name}: which leg bounds the region", regions.problem.units
    )
    if not regions.common.is_empty:
        x0, y0, x1, y1 = regions.common.bounds
        pad = 0.08 * max(x1 - x0, y1 - y0)
        ax.set_xlim(max(regions.window.R1[0], x0 - pad), min(regions.window.R1[1], x1 + pad))
        ax.set_ylim(max(regions.window.r1[0], y0 - pad), min(regions.window.r1[1], y1 + pad))
    if len(artists) > 1:
        ax.legend(loc="best", fontsize="small")
    return artists


# --------------------------------------------------------------------------- criterion maps


def plot_criterion_map(
    problem: Problem,
    criterion: str,
    *,
    regions: Regions | None = None,
    region: shapely.Geometry | None = None,
    ax: Axes | None = None,
    resolution: int = 60,
    levels: int = 12,
    cmap: str = "viridis",
    designs: dict[str, tuple[float, float]] | None = None,
    colorbar: bool = True,
    load: Any = None,
    sensor_error: Any = 1.0,
    actuator_speed: Any = 1.0,
    characteristic_length: float | None = None,
    samples: int = 17,
) -> list[Any]:
    """A filled contour map of one criterion over the region, clipped to it.

    Parameters
    ----------
    problem
        The robot and its trajectories (6 legs).
    criterion
        ``"dexterity"``, ``"accuracy"``, ``"force"`` or ``"velocity"``: the worst
        case over the trajectories (:func:`hexdesign.indices.criterion_values`,
        sampled at ``samples`` lambdas a segment).
    regions
        The allowable regions (default ``allowable_region(problem)``); the map
        covers ``regions.common`` unless ``region`` is given.
    region
        Any geometry of the (R1, r1) plane to map instead (for example a search
        region of :func:`hexdesign.optimize.search_region`).
    ax
        Where to draw; a new figure when None.
    resolution
        Grid points along the region's larger side.
    levels, cmap
        Contour levels (between the smallest and largest value met inside;
        logarithmic when these span more than a factor 20) and colours.
    designs
        Designs to mark, by label: ``{"best": (R1, r1)}``.
    colorbar
        Add a colour bar labelled with the criterion.
    load, sensor_error, actuator_speed, characteristic_length, samples
        Passed to :func:`hexdesign.indices.criterion_values`.

    Returns
    -------
    list
        The artists: the contour set, the region's outline patches, the markers
        and the colour bar (when drawn). An empty region draws no map.
    """
    from hexdesign.design.indices import CRITERIA

    if criterion not in CRITERIA:
        raise ValueError(f"criterion: expected one of {tuple(CRITERIA)}, got {criterion!r}")
    if resolution < 2:
        raise ValueError(f"resolution: expected an integer >= 2, got {resolution!r}")
    if region is None:
        if regions is None:
            from hexdesign.regions import allowable_region

            regions = allowable_region(problem)
        region = regions.common
    ax = _axes(ax)
    name = problem.name or os.path.basename(problem.source)
    sense, description = CRITERIA[criterion]
    title = f"{name}: {criterion} ({'lower' if sense == 'min' else 'higher'} is better)"
    artists: list[Any] = []
    if region.is_empty:
        window = problem.window.bounds if problem.window else (0.0, 0.0, 1.0, 1.0)
        _design_axes(ax, window, title + " - empty region")
        return artists
    X, Y, values = _criterion_grid(
        problem,
        criterion,
        region,
        resolution,
        load=load,
        sensor_error=sensor_error,
        actuator_speed=actuator_speed,
        characteristic_length=characteristic_length,
        samples=samples,
    )
    inside = shapely.contains_xy(region, X, Y) & np.isfinite(values)
    pool = values[inside] if inside.any() else values[np.isfinite(values)]
    x0, y0, x1, y1 = region.bounds
    if pool.size == 0:
        _design_axes(ax, (x0, y0, x1, y1), title + " - singular everywhere")
        return artists
    bounds, norm = _contour_levels(pool, levels)
    contour = ax.contourf(X, Y, values, levels=bounds, norm=norm, cmap=cmap, extend="both")
    from shapely.plotting import patch_from_polygon

    from hexdesign.sets.geoms import polygonal

    contour.set_clip_path(
        patch_from_polygon(polygonal(region), transform=ax.transData, facecolor="none")
    )
    artists.append(contour)
    artists += plot_geometry(region, ax, fill=False, edgecolor="black", linewidth=1.2)
    artists += _mark_designs(ax, designs or {})
    pad = 0.05 * max(x1 - x0, y1 - y0)
    _design_axes(ax, (x0 - pad, y0 - pad, x1 + pad, y1 + pad), title)
    if colorbar:
        label = f"{criterion}: {description}"
        artists.append(ax.figure.colorbar(contour, ax=ax, label=label, format="%.3g"))
    return artists


def _criterion_grid(
    problem: Problem, criterion: str, region: shapely.Geometry, resolution: int, **options: Any
) -> tuple[Any, Any, Any]:
    """The criterion on a grid over ``region``'s bounds: ``X, Y, values`` (NaN where singular)."""
    from hexdesign.design.indices import criterion_values

    x0, y0, x1, y1 = region.bounds
    step = max(x1 - x0, y1 - y0) / (resolution - 1)
    # Half a step off the region's bounds: R1 = 0 and r1 = 0, often bounds, are singular.
    gx = np.arange(x0 - step / 2, x1 + step, step)
    gy = np.arange(y0 - step / 2, y1 + step, step)
    X, Y = np.meshgrid(gx, gy)
    values = criterion_values(
        problem, np.stack([X.ravel(), Y.ravel()], axis=-1), criterion, **options
    ).reshape(X.shape)
    return X, Y, np.where(np.isfinite(values), values, np.nan)


def _contour_levels(pool: Any, levels: int) -> tuple[Any, Any]:
    """Contour bounds between the smallest and largest value, logarithmic over a factor 20."""
    lo, hi = float(np.min(pool)), float(np.max(pool))
    if hi <= lo:
        hi = lo + max(abs(lo), 1.0) * 1e-9
    # Values that span decades (near a singularity) get logarithmic levels.
    if lo > 0 and hi / lo > 20:
        from matplotlib.colors import LogNorm

        return np.geomspace(lo, hi, levels + 1), LogNorm(lo, hi)
    return np.linspace(lo, hi, levels + 1), None


def _mark_designs(ax: Axes, designs: dict[str, tuple[float, float]]) -> list[Any]:
    """One white marker per labelled design, and a legend when there are any."""
    artists: list[Any] = []
    for (label, (r, s)), marker in zip(designs.items(), "*oDsv^", strict=False):
        artists += ax.plot(
            [r],
            [s],
            marker=marker,
            color="white",
            markeredgecolor="black",
            linestyle="none",
            markersize=11,
            label=f"{label}: R1 = {r:.4g}, r1 = {s:.4g}",
        )
    if designs:
        ax.legend(loc="upper right", fontsize="small")
    return artists


__all__ += ["plot_criterion_map"]


# --------------------------------------------------------------------------- link interference


def plot_interference_region(
    problem: Problem, *, leg: int = 0, ax: Axes | None = None
) -> list[Any]:
    """The paper's Figure 7: the designs for which link ``leg`` (0-based) meets another link.

    The forbidden set of ``leg`` is filled; the part due to each other link is outlined
    in that link's colour (the sets overlap). Computed in the problem's window (or the
    default one) at the default tolerance, with the problem's ``interference`` entry.

    Raises
    ------
    ValueError
        If the problem has no ``interference`` entry or ``leg`` is out of range.
    """
    from hexdesign.constraints import Context
    from hexdesign.constraints.interference import pair_regions, pairs
    from hexdesign.geometry import stacked_geometry
    from hexdesign.regions import DEFAULT_TOLERANCE, default_window

    if problem.interference is None:
        raise ValueError(
            "problem: expected an 'interference' entry (true or {link_diameter: d}), got none"
        )
    if not 0 <= leg < len(problem.legs):
        raise ValueError(f"leg: expected an index in [0, {len(problem.legs) - 1}], got {leg!r}")
    ax = _axes(ax)
    geo = stacked_geometry(problem)
    window = (problem.window or default_window(problem, geo)).bounds
    eps = DEFAULT_TOLERANCE * max(window[2] - window[0], window[3] - window[1])
    regions = pair_regions(Context(problem, geo, window, eps))
    mine = [(p, g) for p, g in zip(pairs(problem), regions, strict=True) if leg in (p.i, p.j)]
    forbidden = (
        shapely.union_all(np.asarray([g for _, g in mine], dtype=object))
        if mine
        else shapely.Polygon()
    )
    artists = plot_geometry(
        forbidden, ax, facecolor="tab:red", alpha=0.35, edgecolor="black", linewidth=1.2,
        label=f"link {leg + 1} meets another link",
    )  # fmt: skip
    _one_legend_entry(artists)
    for p, g in mine:
        other = p.j if p.i == leg else p.i
        drawn = plot_geometry(
            g, ax, fill=False, edgecolor=LEG_COLORS[other % len(LEG_COLORS)], linewidth=1.0,
            linestyle="--", label=f"with link {other + 1}",
        )  # fmt: skip
        _one_legend_entry(drawn)
        artists += drawn
    for x in (0.0,):
        if window[0] < x < window[2]:
            artists.append(ax.axvline(x, color="0.5", linewidth=0.6))
        if window[1] < x < window[3]:
            artists.append(ax.axhline(x, color="0.5", linewidth=0.6))
    d = problem.interference.link_diameter
    kind = "links of no thickness" if d == 0 else f"links of diameter {d:g}"
    names = ", ".join(t.name or f"trajectories[{k}]" for k, t in enumerate(problem.trajectories))
    _design_axes(ax, window, f"Link {leg + 1} interferes with another link\n({kind}; {names})")
    if artists:
        ax.legend(loc="upper right", fontsize="small")
    return artists


def _closest_points(P0: Any, P1: Any, Q0: Any, Q1: Any) -> tuple[Any, Any]:
    """The closest points of segments ``P0P1`` and ``Q0Q1``: each parameter clamped in turn."""
    d1, d2, r = P1 - P0, Q1 - Q0, P0 - Q0
    a, e, b = float(d1 @ d1), float(d2 @ d2), float(d1 @ d2)
    c, f = float(d1 @ r), float(d2 @ r)
    den = a * e - b * b
    s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 1e-13 * a * e else 0.0
    t = (b * s + f) / e if e > 0.0 else 0.0
    if t < 0.0 or t > 1.0:
        t = min(max(t, 0.0), 1.0)
        s = min(max((b * t - c) / a, 0.0), 1.0) if a > 0.0 else 0.0
    return P0 + s * d1, Q0 + t * d2


__all__ += ["plot_interference_region", "plot_robot_3d"]
