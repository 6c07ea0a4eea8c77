"""Figures and the HTML report of a study.

* :func:`plot_heatmap`: a value (tolerance, area, ...) over two parameters; on a
  grid each cell is the best (largest) value over the other parameters, for
  samples each point is one variant.
* :func:`pareto_front` and :func:`plot_pareto`: the variants that no other beats
  on both the tolerance (larger is better) and a criterion or the price.
* :func:`write_study_report`: those figures as PNG files and ``report.html``
  (a jinja2 template shipped with the package, autoescaped, images embedded).

matplotlib is imported when a figure is drawn (Agg when no backend is chosen).
Plot functions take ``ax=None`` and return the axes.
"""

from __future__ import annotations

import base64
import io
import math
import os
from pathlib import Path
from typing import Any

import hexdesign

from .model import Study

__all__ = ["pareto_front", "plot_heatmap", "plot_pareto", "study_figures", "write_study_report"]


def _axes(ax: Any) -> Any:
    if ax is not None:
        return ax
    import matplotlib

    if "matplotlib.pyplot" not in __import__("sys").modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(6.4, 5.0))
    return ax


def plot_heatmap(frame: Any, x: str, y: str, value: str = "tolerance", *, ax: Any = None) -> Any:
    """Draw ``value`` over the parameters ``x`` and ``y``; returns the axes.

    Rows without a finite ``value`` (no design, failed) are left blank. With
    more than two varied parameters, a grid cell shows the largest value over the others.
    """
    import numpy as np

    ax = _axes(ax)
    data = frame[[x, y, value]].astype(float)
    xs, ys = np.unique(data[x]), np.unique(data[y])
    is_grid = len(xs) * len(ys) <= len(data) and len(xs) > 1 and len(ys) > 1
    if is_grid:
        table = data.pivot_table(index=y, columns=x, values=value, aggfunc="max", dropna=False)
        table = table.reindex(index=ys, columns=xs)
        grid = table.to_numpy(dtype=float)
        mesh = ax.pcolormesh(
            _edges(xs), _edges(ys), np.ma.masked_invalid(grid), shading="flat", cmap="viridis"
        )
        artist = mesh
    else:
        finite = data[np.isfinite(data[value])]
        artist = ax.scatter(finite[x], finite[y], c=finite[value], cmap="viridis", s=18)
        blank = data[~np.isfinite(data[value])]
        ax.scatter(blank[x], blank[y], marker="x", color="0.6", s=12, label="no design")
        if len(blank):
            ax.legend(loc="best", fontsize="small")
    ax.figure.colorbar(artist, ax=ax, label=value)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"{value} over {x} and {y}")
    return ax


def _edges(centres: Any) -> Any:
    import numpy as np

    c = np.asarray(centres, float)
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def pareto_front(frame: Any, other: str, *, sense: str = "min") -> Any:
    """The rows no other row beats on both ``tolerance`` (larger) and ``other`` (``sense``).

    Rows without a finite tolerance or ``other`` are left out. Sorted by tolerance.

    >>> import pandas as pd
    >>> f = pd.DataFrame({"tolerance": [1.0, 2.0, 3.0, 2.5], "price": [10.0, 20.0, 40.0, 50.0]})
    >>> pareto_front(f, "price")["price"].tolist()
    [10.0, 20.0, 40.0]
    """
    import numpy as np

    if sense not in ("min", "max"):
        raise ValueError(f"sense: expected 'min' or 'max', got {sense!r}")
    data = frame[
        np.isfinite(frame["tolerance"].astype(float)) & np.isfinite(frame[other].astype(float))
    ]
    t = data["tolerance"].to_numpy(float)
    o = data[other].to_numpy(float) * (1.0 if sense == "min" else -1.0)
    # i is dominated when some j is at least as good on both and better on one
    better_eq = (t[None, :] >= t[:, None]) & (o[None, :] <= o[:, None])
    strictly = (t[None, :] > t[:, None]) | (o[None, :] < o[:, None])
    dominated = np.any(better_eq & strictly, axis=1)
    return data[~dominated].sort_values("tolerance", kind="stable")


def plot_pareto(frame: Any, other: str, *, sense: str = "min", ax: Any = None) -> Any:
    """Every variant's tolerance against ``other``, the Pareto front drawn over them."""
    import numpy as np

    ax = _axes(ax)
    data = frame[
        np.isfinite(frame["tolerance"].astype(float)) & np.isfinite(frame[other].astype(float))
    ]
    ax.scatter(data[other], data["tolerance"], s=14, color="0.6", label="variants")
    front = pareto_front(frame, other, sense=sense).sort_values(other)
    ax.plot(front[other], front["tolerance"], "o-", color="C3", label="Pareto front")
    ax.set_xlabel(f"{other} ({'smaller' if sense == 'min' else 'larger'} is better)")
    ax.set_ylabel("tolerance (larger is better)")
    ax.set_title(f"tolerance against {other}")
    ax.legend(loc="best", fontsize="small")
    return ax


def _criterion_sense(name: str) -> str:
    return "max" if name == "velocity" else "min"


def study_figures(frame: Any, study: Study) -> tuple[list[dict[str, Any]], list[str]]:
    """The report's figures (``key, title, caption, file, png``) and notes on what is left out."""
    import matplotlib

    if "matplotlib.pyplot" not in __import__("sys").modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figures: list[dict[str, Any]] = []
    notes: list[str] = []

    def add(key: str, title: str, caption: str, fig: Any) -> None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        figures.append(
            {
                "key": key,
                "title": title,
                "caption": caption,
                "file": f"{key}.png",
                "png": buf.getvalue(),
            }
        )

    numeric = [p.name for p in study.parameters]
    pair = study.heatmap or (tuple(numeric[:2]) if len(numeric) >= 2 else None)
    if pair is not None:
        x, y = pair
        for value, what in (
            ("tolerance", "the deepest design's tolerance"),
            ("area", "the inner region's area"),
        ):
            fig, ax = plt.subplots(figsize=(6.4, 5.0))
            plot_heatmap(frame, x, y, value, ax=ax)
            caption = f"{what.capitalize()} over {x} and {y}; blank: no design."
            if len(numeric) > 2 or study.actuators:
                caption += " Each cell is the largest over the other parameters."
            add(f"heatmap-{value}", f"{value} over {x} and {y}", caption, fig)
    else:
        notes.append("No heat map: the study varies fewer than two numeric parameters.")
    others: list[tuple[str, str]] = []
    if study.criterion is not None:
        others.append(("criterion", _criterion_sense(study.criterion.name)))
    if study.actuators and any(math.isfinite(a.price) for a in study.actuators):
        others.append(("price", "min"))
    for other, sense in others:
        fig, ax = plt.subplots(figsize=(6.4, 5.0))
        plot_pareto(frame, other, sense=sense, ax=ax)
        label = study.criterion.name if other == "criterion" and study.criterion else other
        add(
            f"pareto-{other}",
            f"Pareto front: tolerance against {label}",
            f"Each point is a variant with a design; the line joins those no other beats on both"
            f" tolerance and {label}.",
            fig,
        )
    if not others:
        notes.append("No Pareto front: the study has no criterion and no actuator prices.")
    return figures, notes


def _cell(value: Any) -> dict[str, Any]:
    if isinstance(value, float):
        return {"value": "" if math.isnan(value) else f"{value:.6g}", "text": False}
    if isinstance(value, bool | int):
        return {"value": str(value), "text": False}
    return {"value": str(value), "text": True}


def write_study_report(frame: Any, study: Study, out: str | os.PathLike[str]) -> list[Path]:
    """Write the figures (PNG) and ``report.html`` into ``out``; returns the files written."""
    import jinja2

    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    figures, notes = study_figures(frame, study)
    written: list[Path] = []
    for fig in figures:
        path = out_dir / fig["file"]
        path.write_bytes(fig["png"])
        written.append(path)
    designs = frame[frame["status"] == "ok"].sort_values("tolerance", ascending=False).head(20)
    names = ["variant", *study.parameter_names, "tolerance", "R1", "r1", "area"]
    if study.criterion is not None:
        names.append("criterion")
    if study.actuators:
        names += ["price"] + (["force_ok", "speed_ok"] if study.load_case is not None else [])
    failed = frame[frame["status"] == "failed"]
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("hexdesign.studies", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
    )
    html = env.get_template("study.html.j2").render(
        title=study.name or Path(study.source).stem,
        source=study.source,
        problem=study.problem.get("name", "") or "(unnamed)",
        variants=len(frame),
        sampling=study.sampling.method,
        version=hexdesign.__version__,
        counts=sorted(frame["status"].value_counts().items()),
        parameters=list(study.parameter_names),
        best_columns=names,
        best=[[_cell(row[n]) for n in names] for row in designs.to_dict("records")],
        figures=[{**f, "data": base64.b64encode(f["png"]).decode()} for f in figures],
        notes=notes,
        failures=list(zip(failed["variant"].head(20), failed["reason"].head(20), strict=True)),
        more_failures=max(0, len(failed) - 20),
    )
    path = out_dir / "report.html"
    path.write_text(html, encoding="utf-8")
    written.append(path)
    return written
