"""The design report and the paper's figures.

:func:`make_report` gathers, for one problem, everything a designer asks about:
the regions (plain, inner, outer, and the gap between the bounds), the chosen
design and its tolerance (:mod:`hexdesign.design`), its independent verification
(:func:`hexdesign.check_design`) grouped by constraint kind, the workspace cuts of
the chosen design with the trajectories (:mod:`hexdesign.workspace`), the paper's
Figure 3 for one leg, and which constraint bounds the region where
(:func:`boundary_attribution`). :func:`write_report` writes it as one
self-contained HTML page (PNG images embedded as base64 ``data:`` URIs, inline
CSS, no network), each figure as PNG and SVG, and the numbers as ``report.json``.

:func:`paper_figures` regenerates every figure the documentation shows
(``hexdesign figures --out docs/images``).
"""

from __future__ import annotations

import base64
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely

from hexdesign.design.attribution import BoundaryAttribution, boundary_attribution
from hexdesign.model.problem import Problem
from hexdesign.regions import DEFAULT_TOLERANCE, Regions

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from hexdesign.check import Verdict
    from hexdesign.design.choice import DesignChoice, Requirements

__all__ = [
    "REPORT_FORMAT",
    "Report",
    "ReportFigure",
    "is_report_file",
    "make_report",
    "paper_figures",
    "verification_table",
    "write_report",
]

#: ``progress(description, step, total)``: called before each step of a long run.
Progress = Callable[[str, int, int], None]


#: The version of report.json's format: 2 counts trajectories and segments from 1
#: (as ``check --json`` does); 1 counted them from 0.
REPORT_FORMAT = 2


def _counted_from_one(
    table: dict[str, list[dict[str, Any]]],
) -> dict[str, list[dict[str, Any]]]:
    """The rows of :func:`verification_table` with trajectories and segments counted from 1."""
    return {
        kind: [{**r, "trajectory": r["trajectory"] + 1, "segment": r["segment"] + 1} for r in rows]
        for kind, rows in table.items()
    }


def verification_table(verdict: Verdict) -> dict[str, list[dict[str, Any]]]:
    """The verdict's items as table rows, grouped by kind.

    * ``"length"``: one row per leg and segment: ``leg``, ``trajectory``,
      ``trajectory_name``, ``segment``, ``min_length``, ``max_length``, ``rho_min``,
      ``rho_max``, ``margin`` (the smaller of the two) and ``ok``;
    * any other kind (joint margins, link clearances): one row per item, ``legs``,
      ``trajectory``, ``trajectory_name``, ``segment``, ``constraint``,
      ``quantity``, ``value``, ``limit``, ``margin`` and ``ok``.

    Non-finite numbers are None. ``trajectory`` and ``segment`` are 0-based indexes,
    as everywhere in the library; report.json counts them from 1.
    """
    out: dict[str, list[dict[str, Any]]] = {}
    lengths: dict[tuple[Any, ...], dict[str, Any]] = {}
    for item in verdict.items:
        base = {
            "trajectory": item.trajectory,
            "trajectory_name": item.trajectory_name,
            "segment": item.segment,
        }
        if item.kind == "length" and len(item.legs) == 1:
            key = (item.legs, item.trajectory, item.segment)
            row = lengths.get(key)
            if row is None:
                row = lengths[key] = {"leg": item.legs[0], **base, "margin": math.inf, "ok": True}
                out.setdefault("length", []).append(row)
            if item.constraint == "rho_min":
                row["min_length"], row["rho_min"] = item.value, item.limit
            else:
                row["max_length"], row["rho_max"] = item.value, item.limit
            row["margin"] = min(row["margin"], item.margin)
            row["ok"] = row["ok"] and item.ok
            continue
        out.setdefault(item.kind, []).append(
            {
                "legs": list(item.legs),
                **base,
                "constraint": item.constraint,
                "quantity": item.quantity,
                "value": item.value,
                "limit": item.limit,
                "margin": item.margin,
                "ok": item.ok,
            }
        )
    for rows in out.values():
        for row in rows:
            for name, value in row.items():
                if isinstance(value, float):
                    row[name] = _json_float(value)
    return out


# --------------------------------------------------------------------------- the report


@dataclass(frozen=True)
class ReportFigure:
    """One figure of a report, rendered.

    ``name`` is the file stem (``regions`` gives ``regions.png`` and ``regions.svg``).
    """

    name: str
    title: str
    caption: str
    png: bytes = field(repr=False)
    svg: bytes = field(repr=False)


@dataclass(frozen=True)
class Report:
    """A rendered report: the numbers (:attr:`data`, JSON-ready) and the figures."""

    data: dict[str, Any]
    figures: tuple[ReportFigure, ...]
    choice: DesignChoice | None = field(default=None, repr=False)

    def to_json(self) -> str:
        """``report.json``: the numbers, with non-finite values as null."""
        return json.dumps(_finite(self.data), indent=2, allow_nan=False) + "\n"

    def to_html(self) -> str:
        """The self-contained HTML page."""
        return _html(self)

    def files(self) -> dict[str, str | bytes]:
        """Every file of the report by name: ``report.html``, ``report.json`` and the figures."""
        out: dict[str, str | bytes] = {"report.html": self.to_html(), "report.json": self.to_json()}
        for fig in self.figures:
            out[f"{fig.name}.png"] = fig.png
            out[f"{fig.name}.svg"] = fig.svg
        return out


#: The steps of :func:`make_report`, for progress bars.
REPORT_STEPS = (
    "regions",
    "inner bound",
    "outer bound",
    "design and verification",
    "boundary attribution",
    "workspace cuts",
    "figure: regions",
    "figure: design",
    "figure: workspace",
    "figure: robot",
    "figure: Figure 3",
    "figure: attribution",
)


def make_report(
    problem: Problem,
    *,
    tolerance: float | None = None,
    leg: int = 0,
    progress: Progress | None = None,
    requirements: Requirements | None = None,
) -> Report:
    """Compute and render the report of ``problem``.

    Parameters
    ----------
    problem
        A validated problem.
    tolerance
        The regions' boundary tolerance, relative to the window (default 1e-5).
    leg
        The 0-based leg of the Figure 3 panel.
    progress
        Called as ``progress(description, step, total)`` before each step.
    requirements
        Of the chosen design (default: buildable, :class:`hexdesign.design.choice.Requirements`).

    Returns
    -------
    Report
        Also for an empty region (then without design, workspace and robot).
    """
    from hexdesign.design.choice import best_design
    from hexdesign.design.workspace import default_z_levels, workspace_cuts
    from hexdesign.model.loading import problem_to_dict
    from hexdesign.regions import allowable_region

    if not 0 <= leg < len(problem.legs):
        raise ValueError(f"leg: expected 0 to {len(problem.legs) - 1}, got {leg}")
    tol = DEFAULT_TOLERANCE if tolerance is None else tolerance
    steps = iter(range(len(REPORT_STEPS)))
    shown = problem  # what the drawings and the workspace cuts show
    if problem.turns:  # motions that turn: at their extreme poses (sampled, not bounds)
        from hexdesign.motions import sample_problem

        shown = sample_problem(problem, resolution=1)

    def step() -> None:
        k = next(steps)
        if progress is not None:
            progress(REPORT_STEPS[k], k, len(REPORT_STEPS))

    step()
    plain = allowable_region(problem, tolerance=tol)
    step()
    inner = allowable_region(problem, tolerance=tol, bound="inner", window=plain.window)
    step()
    outer = allowable_region(problem, tolerance=tol, bound="outer", window=plain.window)
    step()
    choice = best_design(problem, regions=inner, requirements=requirements)
    step()
    attribution = boundary_attribution(plain)
    step()
    orientations = _orientations(shown)
    workspace = []
    if choice.found:
        best = choice.parts[0]  # in the regions' plane (signed radii), as the problem
        for orient, trajs in orientations:
            levels = default_z_levels(shown, orient)
            cuts = workspace_cuts(
                shown, best.R1, best.r1, levels, orientation=orient, tolerance=tol
            )
            workspace.append(
                {
                    "orientation": list(orient),
                    "trajectories": [k + 1 for k in trajs],
                    "names": [shown.trajectories[k].name or f"trajectory {k + 1}" for k in trajs],
                    "cuts": [cut.summary() for cut in cuts],
                }
            )

    from hexdesign import __version__

    verdict = choice.verdict
    data: dict[str, Any] = {
        "hexdesign": {"version": __version__, "report": REPORT_FORMAT},
        "source": problem.source,
        "problem": problem_to_dict(problem),
        "regions": _regions_data(plain, inner, outer),
        "design": choice.to_dict(),
        "verification": None
        if verdict is None
        else {
            "valid": verdict.valid,
            "margin": _json_float(verdict.margin),
            "kinds": list(verdict.kinds),
            "by_kind": _counted_from_one(verification_table(verdict)),
        },
        "workspace": workspace,
        "attribution": attribution.to_dict(),
    }
    figures = _report_figures(shown, plain, choice, attribution, leg, tol, step)
    data["figures"] = [
        {"name": f.name, "png": f"{f.name}.png", "svg": f"{f.name}.svg", "title": f.title}
        for f in figures
    ]
    return Report(data, tuple(figures), choice)


def write_report(report: Report, out_dir: str | Path) -> list[Path]:
    """Write the folder ``out_dir`` holding every file of ``report``, whole or not at all.

    The folder is built beside it and renamed into place (an earlier report there is
    replaced, none of its files left behind; a folder holding other files is refused:
    :func:`hexdesign.outputs.files.write_directory`). Returns the paths written,
    ``report.html`` first.
    """
    from hexdesign.outputs.files import write_directory

    return write_directory(out_dir, report.files(), accept=is_report_file)


def is_report_file(name: str) -> bool:
    """Whether ``name`` may be a file of a report folder (an earlier report is replaced whole)."""
    return name in ("report.html", "report.json") or name.endswith((".png", ".svg"))


def _regions_data(plain: Regions, inner: Regions, outer: Regions) -> dict[str, Any]:
    def brief(r: Regions) -> dict[str, Any]:
        return {
            "empty": r.is_empty,
            "area": r.area,
            "bounds": None if r.bounds is None else list(r.bounds),
            "legs": [{"leg": i + 1, "area": float(g.area)} for i, g in enumerate(r.legs)],
        }

    gap = None
    if not (inner.common.is_empty or outer.common.is_empty):
        gap = float(shapely.hausdorff_distance(inner.common, outer.common))
    return {
        "tolerance": plain.tolerance,
        "error_bound": plain.error_bound,
        "window": {"R1": list(plain.window.R1), "r1": list(plain.window.r1)},
        "kinds": list(plain.kinds),
        "plain": plain.summary(),
        "inner": brief(inner),
        "outer": brief(outer),
        "gap": {
            "hausdorff": gap,
            "area": outer.area - inner.area,
            "note": "discrete Hausdorff distance between the inner and outer common "
            "regions (shapely.hausdorff_distance, over their vertices); null when one is empty",
        },
    }


def _orientations(problem: Problem) -> list[tuple[tuple[float, float, float], list[int]]]:
    """The distinct orientations of the trajectories, in order, with their trajectories."""
    out: list[tuple[tuple[float, float, float], list[int]]] = []
    for k, traj in enumerate(problem.trajectories):
        for orient, members in out:
            if np.allclose(orient, traj.orientation, atol=1e-9):
                members.append(k)
                break
        else:
            out.append((tuple(float(v) for v in traj.orientation), [k]))  # type: ignore[arg-type]
    return out


def _render(fig: Figure) -> tuple[bytes, bytes]:
    """PNG and SVG of a figure (without dates, for reproducible files); closes it."""
    import matplotlib.pyplot as plt

    png, svg = io.BytesIO(), io.BytesIO()
    fig.savefig(png, format="png", dpi=120, bbox_inches="tight", metadata={"Software": None})
    fig.savefig(svg, format="svg", bbox_inches="tight", metadata={"Date": None})
    plt.close(fig)
    return png.getvalue(), svg.getvalue()


def figure_workspace(
    problem: Problem,
    choice: DesignChoice,
    *,
    with_design: bool = False,
    tolerance: float | None = None,
) -> Figure:
    """The workspace cuts of the chosen design, one panel per orientation (Figure 8).

    ``with_design`` adds a first panel with the region and the chosen design.
    """
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import plot_design, plot_workspace_cuts

    if choice.R1 is None or choice.r1 is None:
        raise ValueError("choice: expected a design, got an empty region's choice")
    orientations = _orientations(problem)
    n = len(orientations) + int(with_design)
    cols = n if n <= 2 else 2 if n == 4 else 3
    rows = -(-n // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(5.6 * cols, 6.2 * rows), squeeze=False, layout="constrained"
    )
    panels = list(axes.ravel())
    for ax in panels[n:]:
        ax.set_axis_off()
    if with_design:
        ax = panels.pop(0)
        plot_design(choice, ax)
        ax.title.set_fontsize("medium")
    for ax, (orient, _) in zip(panels[: len(orientations)], orientations, strict=True):
        plot_workspace_cuts(
            choice.built or problem,
            choice.R1,
            choice.r1,
            orientation=orient,
            ax=ax,
            tolerance=tolerance,
        )
    return fig


def _report_figures(
    problem: Problem,
    plain: Regions,
    choice: DesignChoice,
    attribution: BoundaryAttribution,
    leg: int,
    tol: float,
    step: Callable[[], None],
) -> list[ReportFigure]:
    import matplotlib.pyplot as plt

    from hexdesign.outputs.plotting import (
        plot_boundary_attribution,
        plot_design,
        plot_leg_construction,
        plot_regions,
        plot_robot,
    )

    figures = []

    def add(name: str, title: str, caption: str, fig: Figure) -> None:
        png, svg = _render(fig)
        figures.append(ReportFigure(name, title, caption, png, svg))

    step()
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    chosen = (choice.parts[0].R1, choice.parts[0].r1) if choice.parts else None
    plot_regions(plain, ax, design=chosen)
    add(
        "regions",
        "Allowable regions",
        "One outline per leg (each leg with its own radii), the whole robot filled"
        + (", the chosen design starred." if chosen else "."),
        fig,
    )
    step()
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    plot_design(choice, ax)
    add(
        "design",
        "Chosen design",
        "The inner common region (every point valid), the chosen design (star) and its "
        "tolerance circle; other parts' best designs dashed.",
        fig,
    )
    step()
    if choice.found:
        add(
            "workspace",
            "Workspace of the chosen design",
            "Horizontal cuts of the constant-orientation workspace, one panel per "
            "orientation of the trajectories, with the trajectories near those heights.",
            figure_workspace(problem, choice, tolerance=tol),
        )
    step()
    if choice.found:
        assert choice.R1 is not None and choice.r1 is not None
        fig = plt.figure(figsize=(6.5, 6.0))
        ax3 = fig.add_subplot(projection="3d")
        plot_robot(choice.built or problem, choice.R1, choice.r1, trajectory=0, lam=0.5, ax=ax3)
        add(
            "robot",
            "The robot",
            "The chosen design halfway along the first trajectory.",
            fig,
        )
    step()
    fig = plot_leg_construction(problem, leg=leg, trajectory=0, segment=0, tolerance=tol)
    add(
        "figure3",
        f"Figure 3 for leg {leg + 1}",
        "The paper's Figure 3: maximal and minimal ellipses at the ends of the first "
        "segment of the first trajectory, their intersection, the union of the minimal "
        "ellipses over the segment, and the leg's allowable region.",
        fig,
    )
    step()
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    plot_boundary_attribution(attribution, ax)
    add(
        "attribution",
        "Which constraint bounds the region",
        "Samples of the common region's boundary, coloured by the leg whose own region's "
        "boundary is nearest (black: the window's edge).",
        fig,
    )
    return figures


# --------------------------------------------------------------------------- HTML

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 72em; margin: 1em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.text, th.text { text-align: left; }
.ok { color: #176f2c; } .bad { color: #b00020; font-weight: bold; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
.summary { background: #f7f9fc; border: 1px solid #dde3ee; padding: 0.8em 1.2em; }
"""


def _fmt(x: Any, digits: int = 6) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _cell_class(value: Any, text: bool) -> str:
    cls = "text" if text else ""
    if isinstance(value, bool):
        cls += " ok" if value else " bad"
    return cls.strip()


def _html(report: Report) -> str:
    """The page, from the Jinja2 template ``templates/report.html.j2`` (autoescaped)."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("hexdesign.outputs", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=False,
    )
    template = env.get_template("report.html.j2")
    return template.render(**_html_context(report))


def _html_context(report: Report) -> dict[str, Any]:
    """Everything the template shows, as plain values and table rows."""
    d = report.data
    problem = d["problem"]
    units = problem.get("units")
    design, regions = d["design"], d["regions"]
    figures = {
        f.name: {
            "name": f.name,
            "title": f.title,
            "caption": f.caption,
            "data": base64.b64encode(f.png).decode("ascii"),
        }
        for f in report.figures
    }
    plain, inner, outer = regions["plain"], regions["inner"], regions["outer"]
    region_rows: list[list[Any]] = [
        ["whole robot", inner["area"], plain["area"], outer["area"], plain["empty_reason"] or ""]
    ]
    for i, leg in enumerate(plain["legs"]):
        region_rows.append(
            [
                f"leg {leg['leg']}",
                inner["legs"][i]["area"],
                leg["area"],
                outer["legs"][i]["area"],
                leg["empty_reason"],
            ]
        )
    attribution = d["attribution"]
    agreement = attribution.get("agreement")
    return {
        "name": problem.get("name") or d["source"],
        "source": d["source"],
        "version": d["hexdesign"]["version"],
        "css": _CSS,
        "u": f" {units}" if units else "",
        "up": f" ({units})" if units else "",
        "u2": f" ({units}²)" if units else "",
        "unit_name": units or "the problem's length unit (the file names none: add 'units:')",
        "fmt": _fmt,
        "cell_class": _cell_class,
        "figures": figures,
        "design": design,
        "facts": _design_facts(design, units),
        "missing": [k for k in design["kinds_modelled"] if k not in design["kinds_verified"]],
        "legs": _leg_rows(problem),
        "trajectories": _trajectory_rows(problem),
        "problem_notes": _problem_notes(problem),
        "regions": regions,
        "region_rows": region_rows,
        "requirements_text": _requirements_text(design, units),
        "part_rows": [
            [
                k + 1,
                p["R1"],
                p["r1"],
                p["tolerance"],
                p["accuracy"],
                p["area"],
                p["verified"],
                p["margin"],
            ]
            for k, p in enumerate(design["parts"])
        ],
        "verification": d["verification"],
        "worst_rows": _worst_rows(d["verification"], units),
        "verification_tables": _verification_tables(d["verification"], units),
        "workspace": _workspace_groups(d),
        "attribution": attribution,
        "agreement": None if agreement is None else 100 * agreement,
        "attribution_rows": [
            [r["leg"] or "window edge", r["kind"], r["constraint"] or "-", 100 * r["share"]]
            for r in attribution["shares"]
        ],
    }


def _design_facts(design: dict[str, Any], units: str | None) -> list[list[Any]]:
    if not design["found"]:
        return []
    u = f" {units}" if units else ""
    req = design["requirements"]
    return [
        ["tolerance", f"{_fmt(design['tolerance'], 4)}{u}: every design within this distance "
         f"meets every requirement; R1 and r1 may each be off by ±{_fmt(design['tolerance_each'], 4)}{u}"
         f" (floor {_fmt(req['tolerance_floor'], 4)}{u})"],
        ["worst condition number", f"{_fmt(design['condition'], 3)} (moment columns divided by "
         f"L = {_fmt(design['condition_length'], 4)}{u}; bound {_fmt(req['max_condition'])})"],
        ["singularity margin", f"{_fmt(design['singularity_margin'], 4)}{u} to the nearest "
         "design not certified singularity-free"],
        ["binding", design["binding"]],
    ]  # fmt: skip


def _requirements_text(design: dict[str, Any], units: str | None) -> str:
    req = design["requirements"]
    if not (req["positive"] or req["singularity_free"] or req["max_condition"]):
        return "none: the whole inner region"
    u = f" {units}" if units else ""
    return (
        f"positive radii, a tolerance of at least {_fmt(req['tolerance_floor'], 4)}{u}, "
        f"certified singularity-free, worst condition number at most {_fmt(req['max_condition'])}"
    )


def _joint_text(limit: Any) -> str:
    if limit is None:
        return "-"
    return ", ".join(f"{k} {v}" for k, v in limit.items() if k != "frame") or "-"


def _leg_rows(problem: dict[str, Any]) -> list[list[Any]]:
    joints = problem.get("joints", {})
    rows = []
    for k, leg in enumerate(problem["legs"], start=1):
        base = leg.get("base_joint", joints.get("base"))
        platform = leg.get("platform_joint", joints.get("platform"))
        rows.append(
            [k, leg["alpha"], leg["beta"], leg["rho_min"], leg["rho_max"],
             leg["rho_max"] / leg["rho_min"] if leg["rho_min"] > 0 else None,
             _joint_text(base), _joint_text(platform)]
        )  # fmt: skip
    return rows


def _trajectory_rows(problem: dict[str, Any]) -> list[list[Any]]:
    rows = []
    for k, t in enumerate(problem["trajectories"], start=1):
        path = np.asarray(t["path"], float)
        length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
        fmt3 = ", ".join
        rows.append(
            [t.get("name") or str(k), fmt3(_fmt(a, 4) for a in t["orientation"]), len(path),
             fmt3(_fmt(c, 5) for c in path[0]), fmt3(_fmt(c, 5) for c in path[-1]), length]
        )  # fmt: skip
    return rows


def _problem_notes(problem: dict[str, Any]) -> str:
    notes = [f"Euler angles {problem['euler']}"]
    if "interference" in problem:
        notes.append(
            f"link interference checked (link diameter {problem['interference']['link_diameter']})"
        )
    if "window" in problem:
        w = problem["window"]
        notes.append(f"window R1 in {w['R1']}, r1 in {w['r1']}")
    return "; ".join(notes) + "."


def _kind_unit(kind: str, units: str | None) -> str:
    if kind == "joints":
        return "degrees"
    if kind == "singularity":
        return "normalised det J"
    return units or "length units"


def _worst_rows(verification: dict[str, Any] | None, units: str | None) -> list[list[Any]]:
    if verification is None:
        return []
    rows = []
    for kind, table in verification["by_kind"].items():
        worst = min(table, key=lambda r: math.inf if r["margin"] is None else r["margin"])
        legs = worst.get("legs") or [worst.get("leg")]
        where = (
            f"leg{'s' if len(legs) > 1 else ''} {' and '.join(str(x) for x in legs)}, trajectory "
            f"{worst['trajectory_name'] or worst['trajectory']}, segment {worst['segment']}"
        )
        constraint = worst.get("constraint") or (
            "rho_min" if worst.get("min_length", 0) - (worst.get("rho_min") or 0) <= worst["margin"]
            else "rho_max"
        )  # fmt: skip
        rows.append(
            [kind, worst["margin"], _kind_unit(kind, units), constraint, where, worst["ok"]]
        )
    return rows


def _verification_tables(
    verification: dict[str, Any] | None, units: str | None
) -> list[tuple[str, dict[str, Any]]]:
    if verification is None:
        return []
    out = []
    for kind, table in verification["by_kind"].items():
        unit = _kind_unit(kind, units)
        if kind == "length":
            header = ["leg", "trajectory", "segment", "min length", "max length", "rho_min",
                      "rho_max", "margin", "ok"]  # fmt: skip
            rows = [
                [r["leg"], r["trajectory_name"] or r["trajectory"], r["segment"],
                 r.get("min_length"), r.get("max_length"), r.get("rho_min"), r.get("rho_max"),
                 r["margin"], r["ok"]]
                for r in table
            ]  # fmt: skip
            text: tuple[int, ...] = (1,)
        else:
            header = ["legs", "trajectory", "segment", "constraint", "quantity", "worst value",
                      "limit", "margin", "ok"]  # fmt: skip
            rows = [
                [" and ".join(str(leg) for leg in r["legs"]),
                 r["trajectory_name"] or r["trajectory"], r["segment"], r["constraint"],
                 r["quantity"], r["value"], r["limit"], r["margin"], r["ok"]]
                for r in table
            ]  # fmt: skip
            text = (1, 3, 4)
        failing = sum(1 for r in table if not r["ok"])
        out.append(
            (kind, {"header": header, "rows": rows, "text": text, "unit": unit,
                    "failing": failing, "ok": failing == 0})
        )  # fmt: skip
    return out


def _workspace_groups(d: dict[str, Any]) -> list[dict[str, Any]]:
    groups = []
    for group in d["workspace"]:
        names = ", ".join(group["names"])
        rows = [
            [c["z"], c["area"], c["error_bound"], ", ".join(c["clipped"]),
             ", ".join(c["not_clipped"]) or "-", c["empty_reason"]]
            for c in group["cuts"]
        ]  # fmt: skip
        groups.append(
            {"orientation": [_fmt(a) for a in group["orientation"]], "names": names, "rows": rows}
        )
    return groups


# --------------------------------------------------------------------------- paper figures


@dataclass(frozen=True)
class PaperFigure:
    """One documentation figure: its file name and what it shows."""

    file: str
    title: str


def paper_figures(out_dir: str | Path, *, progress: Progress | None = None) -> list[PaperFigure]:
    """Regenerate every figure of the documentation from the shipped examples.

    Writes PNG files into ``out_dir`` (created if missing), atomically, and returns
    what was written, in order. See ``docs/figures.md``.
    """
    import matplotlib.pyplot as plt

    from hexdesign.design.choice import best_design
    from hexdesign.model.loading import example_problem
    from hexdesign.outputs.plotting import (
        plot_design,
        plot_joint_construction,
        plot_leg_construction,
        plot_regions,
        plot_robot,
        plot_trajectory_regions,
        save_figure,
    )
    from hexdesign.regions import allowable_region

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    made: list[PaperFigure] = []
    demo = example_problem("demo")
    t0 = example_problem("merlet-trajectory0")
    chosen: list[DesignChoice] = []  # computed once, for the three figures of the demo's design

    def regions_figure(problem: Problem) -> Figure:
        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        plot_regions(allowable_region(problem), ax)
        return fig

    def figure4() -> Figure:
        problem = example_problem("merlet-figure4")
        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        plot_trajectory_regions(problem, ax=ax)
        return fig

    def figure6() -> Figure:
        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        plot_joint_construction(example_problem("merlet-pyramid"), leg=0, joint="base", ax=ax)
        return fig

    def figure7() -> Figure:
        from hexdesign.outputs.plotting import plot_interference_region

        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        plot_interference_region(example_problem("merlet-interference"), leg=0, ax=ax)
        return fig

    def choice() -> DesignChoice:
        if not chosen:
            chosen.append(best_design(demo))
        return chosen[0]

    def figure8() -> Figure:
        return figure_workspace(demo, choice(), with_design=True)

    def design_figure() -> Figure:
        fig, ax = plt.subplots(figsize=(6.5, 6.5))
        plot_design(choice(), ax)
        return fig

    def robot_figure() -> Figure:
        c = choice()
        assert c.R1 is not None and c.r1 is not None
        fig = plt.figure(figsize=(6.5, 6.0))
        plot_robot(demo, c.R1, c.r1, trajectory=0, lam=0.5, ax=fig.add_subplot(projection="3d"))
        return fig

    jobs: list[tuple[str, str, Callable[[], Figure]]] = [
        ("demo-regions.png", "The demo's allowable regions", lambda: regions_figure(demo)),
        ("merlet-trajectory0-regions.png", "The paper's trajectory 0: no common region",
         lambda: regions_figure(t0)),
        ("figure3-trajectory0.png", "The paper's Figure 3 (leg 1, trajectory 0)",
         lambda: plot_leg_construction(t0, leg=0, trajectory=0, segment=0)),
        ("figure4.png", "The paper's Figure 4: 64 trajectories", figure4),
        ("figure6.png", "The paper's Figure 6: a pyramid's half-planes (leg 1)", figure6),
        ("figure7.png", "The paper's Figure 7: where link 1 meets another link", figure7),
        ("figure8.png", "The paper's Figure 8: the chosen design's workspace", figure8),
        ("demo-design.png", "The demo's chosen design and its tolerance", design_figure),
        ("demo-robot.png", "The demo's chosen design in 3-D", robot_figure),
    ]  # fmt: skip
    for k, (file, title, build) in enumerate(jobs):
        if progress is not None:
            progress(file, k, len(jobs))
        save_figure(build(), out / file)
        made.append(PaperFigure(file, title))
    return made


# --------------------------------------------------------------------------- helpers


def _json_float(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _finite(value: Any) -> Any:
    """``value`` with non-finite floats replaced by None, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, np.floating):
        return _finite(float(value))
    if isinstance(value, np.integer):
        return int(value)
    return value
