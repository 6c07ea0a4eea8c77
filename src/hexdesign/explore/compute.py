"""What the explorer's server computes: requests in, JSON-ready answers out.

No web framework here: each function takes the decoded request body (a mapping)
and returns a mapping, or raises :class:`InputError` naming the field (the
``location`` of :class:`hexdesign.ProblemError`, for example ``legs[2].rho_max``).
Every result comes from the library's public calls, the ones the command line
makes: :func:`hexdesign.parse_problem`, :func:`hexdesign.allowable_region`,
:func:`hexdesign.best_design`, :func:`hexdesign.check_design`,
:func:`hexdesign.to_geojson`, :func:`hexdesign.make_report` and
:func:`hexdesign.design.attribution.boundary_attribution`.

A request body holds

* ``problem``: the problem mapping, as in a problem file (numbers the user typed
  badly arrive as strings and are refused by :func:`hexdesign.parse_problem`);
* ``kinds`` (optional): ``{"joints": false, ...}`` turns a constraint kind off: the
  region, the check and the exports are then those of the problem without it;
* ``tolerance`` (optional): the regions' boundary error relative to the window.

Units: lengths in the problem's length unit, angles in degrees.
"""

from __future__ import annotations

import copy
import math
import threading
import time
from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from hexdesign.model.problem import Problem, Window
    from hexdesign.regions import Regions
    from hexdesign.sets.planar import Bound

__all__ = [
    "ATTRIBUTION_SAMPLES",
    "DEFAULT_MAX_SETS",
    "MAX_BODY_BYTES",
    "Generations",
    "InputError",
    "check",
    "details",
    "effective_problem",
    "export_geojson",
    "export_report",
    "export_yaml",
    "initial_state",
    "region",
]

#: Largest request body accepted, in bytes (a problem file of ~30 000 path points).
MAX_BODY_BYTES = 1 << 20

#: Default limit on legs x (path points + segments) for one interactive request: the
#: ``max_sets`` of :func:`hexdesign.allowable_region` (whose own default, 2 million,
#: is meant for batch runs). Larger problems are refused before any work.
DEFAULT_MAX_SETS = 20_000

#: Kinds that can be turned off, and the problem keys that ask for them.
_KIND_KEYS = {"joints": ("joints",), "interference": ("interference",)}
_LEG_KIND_KEYS = {"joints": ("base_joint", "platform_joint")}

#: Samples of the region's boundary attributed to a leg and kind (the report uses 240;
#: half is plenty on a screen and halves the checks).
ATTRIBUTION_SAMPLES = 120

#: At most this many failure reasons are sent for one design.
_MAX_REASONS = 40


class InputError(Exception):
    """A request the explorer refuses: ``message`` says why, ``location`` where.

    ``status`` is the HTTP status the server answers with (422 bad input, 413 too
    large, 400 malformed request).
    """

    def __init__(self, message: str, *, location: str = "", status: int = 422) -> None:
        self.message = message
        self.location = location
        self.status = status
        super().__init__(f"{location}: {message}" if location else message)

    def to_dict(self) -> dict[str, Any]:
        return {"message": self.message, "location": self.location, "text": str(self)}


# --------------------------------------------------------------------------- generations


class Generations:
    """Drops stale work: each client numbers its requests, the newest one wins.

    A request whose generation is older than the newest one seen from the same
    client (and channel, e.g. ``"region"``) is stale: the server skips it before
    computing and drops its result after. Thread-safe; remembers at most
    ``max_clients`` clients.
    """

    def __init__(self, max_clients: int = 256) -> None:
        self._latest: OrderedDict[tuple[str, str], int] = OrderedDict()
        self._lock = threading.Lock()
        self._max = max_clients

    def note(self, client: str, channel: str, generation: int) -> None:
        """Record that ``generation`` arrived."""
        key = (client, channel)
        with self._lock:
            self._latest[key] = max(generation, self._latest.get(key, generation))
            self._latest.move_to_end(key)
            while len(self._latest) > self._max:
                self._latest.popitem(last=False)

    def is_stale(self, client: str, channel: str, generation: int) -> bool:
        """Whether a newer generation than ``generation`` has arrived."""
        with self._lock:
            return self._latest.get((client, channel), generation) > generation


# --------------------------------------------------------------------------- parsing


def _mapping(body: object, key: str) -> Mapping[str, Any]:
    if not isinstance(body, Mapping):
        raise InputError(f"expected a JSON object, got {type(body).__name__}", status=400)
    value = body.get(key)
    if not isinstance(value, Mapping):
        raise InputError(
            f"expected an object, got {type(value).__name__}", location=key, status=400
        )
    return value


def _kinds_off(body: Mapping[str, Any]) -> set[str]:
    kinds = body.get("kinds") or {}
    if not isinstance(kinds, Mapping):
        raise InputError("expected an object of booleans", location="kinds", status=400)
    off = set()
    for name, on in kinds.items():
        if not isinstance(on, bool):
            raise InputError(f"expected true or false, got {on!r}", location=f"kinds.{name}")
        if not on:
            if name not in _KIND_KEYS:
                raise InputError(
                    f"expected one of {sorted(_KIND_KEYS)} (the kinds that can be turned "
                    f"off), got {name!r}",
                    location="kinds",
                )
            off.add(name)
    return off


def _tolerance(body: Mapping[str, Any]) -> float:
    from hexdesign.regions import DEFAULT_TOLERANCE

    value = body.get("tolerance", DEFAULT_TOLERANCE)
    if value is None:
        return DEFAULT_TOLERANCE
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"expected a number in (0, 0.1), got {value!r}", location="tolerance")
    if not (0.0 < value < 0.1):
        raise InputError(f"expected a number in (0, 0.1), got {value!r}", location="tolerance")
    return float(value)


def effective_problem(data: Mapping[str, Any], off: set[str]) -> dict[str, Any]:
    """The problem mapping without the constraint kinds in ``off`` (a deep copy).

    >>> d = {"legs": [{"alpha": 0, "base_joint": None}], "joints": {}, "trajectories": []}
    >>> effective_problem(d, {"joints"})
    {'legs': [{'alpha': 0}], 'trajectories': []}
    """
    out = copy.deepcopy(dict(data))
    for kind in off:
        for key in _KIND_KEYS[kind]:
            out.pop(key, None)
        legs = out.get("legs")
        if isinstance(legs, list):
            for leg in legs:
                if isinstance(leg, dict):
                    for key in _LEG_KIND_KEYS.get(kind, ()):
                        leg.pop(key, None)
    return out


def _parse(body: object) -> tuple[Problem, Problem, set[str]]:
    """(the whole edited problem, the problem computed with, the kinds turned off)."""
    from hexdesign.model.errors import ProblemError
    from hexdesign.model.loading import parse_problem

    data = _mapping(body, "problem")
    off = _kinds_off(body)  # type: ignore[arg-type]
    try:
        # The whole problem first: a bad field is reported even in a kind turned off.
        whole = parse_problem(data, source="explorer")
        used = parse_problem(effective_problem(data, off), source="explorer") if off else whole
    except ProblemError as exc:
        raise InputError(exc.message, location=exc.location) from None
    except RecursionError:
        raise InputError("expected a problem nested less deeply", status=400) from None
    return whole, used, off


class _Cache:
    """The last few regions computed, by (problem, tolerance, bound, window, max_sets).

    :func:`region` and :func:`details` of one edit then compute the regions once.
    Problems are frozen dataclasses: equal problems are equal keys.
    """

    def __init__(self, size: int = 8) -> None:
        self._items: OrderedDict[tuple[Any, ...], Regions] = OrderedDict()
        self._lock = threading.Lock()
        self._size = size

    def get(self, key: tuple[Any, ...]) -> Regions | None:
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
            return value

    def put(self, key: tuple[Any, ...], value: Regions) -> None:
        with self._lock:
            self._items[key] = value
            while len(self._items) > self._size:
                self._items.popitem(last=False)


_CACHE = _Cache()


def _regions(
    problem: Problem,
    tolerance: float,
    max_sets: int,
    *,
    bound: Bound = "plain",
    window: Window | None = None,
) -> Regions:
    from hexdesign.model.errors import ProblemTooLargeError
    from hexdesign.regions import allowable_region

    key: tuple[Any, ...] = (problem, tolerance, bound, window, max_sets)
    try:
        cached = _CACHE.get(key)
    except TypeError:  # pragma: no cover - an unhashable problem: compute every time
        key, cached = (), None
    if cached is not None:
        return cached
    try:
        regions = allowable_region(
            problem, tolerance=tolerance, bound=bound, window=window, max_sets=max_sets
        )
    except ProblemTooLargeError as exc:
        message = str(exc).removeprefix("explorer: ")
        message = message.replace(
            "or raise max_sets)", "or start hexdesign explore with a larger --max-sets)"
        )
        raise InputError(message, status=413) from None
    if key:
        _CACHE.put(key, regions)
    return regions


# --------------------------------------------------------------------------- answers


def _geometry(geom: Any) -> dict[str, Any]:
    from hexdesign.outputs.geojson import geojson_geometry

    return geojson_geometry(geom)


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def initial_state(problem: Problem, *, max_sets: int = DEFAULT_MAX_SETS) -> dict[str, Any]:
    """What the page starts from: the problem mapping, the examples, the limits."""
    from hexdesign.constraints import KINDS
    from hexdesign.model.loading import example_names, problem_to_dict
    from hexdesign.regions import DEFAULT_TOLERANCE

    return {
        "problem": problem_to_dict(problem),
        "source": problem.source,
        "examples": example_names(),
        "kinds": list(KINDS),
        "switchable": sorted(_KIND_KEYS),
        "tolerance": DEFAULT_TOLERANCE,
        "limits": {"max_sets": max_sets, "max_body_bytes": MAX_BODY_BYTES},
    }


def region(body: object, *, max_sets: int = DEFAULT_MAX_SETS) -> dict[str, Any]:
    """The regions of the edited problem: what the plane redraws first.

    Returns a mapping with ``units`` (the problem's length unit, None when it has
    none), ``window``, ``area`` (of the whole robot's plain region,
    squared length units), ``common``, ``legs`` (GeoJSON geometries in (R1, r1)),
    ``inner`` (the guaranteed inner bound) and its area, ``kinds`` (each kind's area
    for the whole robot), ``empty_reason``, ``leg_reasons`` and ``compute_ms`` (the
    server's computing time, milliseconds).
    """
    t0 = time.perf_counter()
    _, problem, off = _parse(body)
    tolerance = _tolerance(body)  # type: ignore[arg-type]
    plain = _regions(problem, tolerance, max_sets)
    inner = _regions(problem, tolerance, max_sets, bound="inner", window=plain.window)
    summary = plain.summary()
    return {
        "units": problem.units,
        "window": summary["window"],
        "area": plain.area,
        "inner_area": inner.area,
        "bounds": plain.bounds,
        "error_bound": plain.error_bound,
        "tolerance": tolerance,
        "empty_reason": plain.empty_reason,
        "common": _geometry(plain.common),
        "inner": _geometry(inner.common),
        "legs": [_geometry(g) for g in plain.legs],
        "leg_areas": [float(g.area) for g in plain.legs],
        "leg_reasons": [leg["empty_reason"] for leg in summary["legs"]],
        "kinds": {name: k["area"] for name, k in summary["kinds"].items()},
        "kinds_off": sorted(off),
        "compute_ms": 1000.0 * (time.perf_counter() - t0),
    }


def details(body: object, *, max_sets: int = DEFAULT_MAX_SETS) -> dict[str, Any]:
    """The design to build for the edited problem and which constraint bounds the region where.

    Returns ``design`` (:func:`hexdesign.best_design` with its default, buildable
    requirements, as ``hexdesign design`` chooses it; None when no design meets
    them): ``R1``, ``r1`` (the radii to build, positive), ``plane`` (the design's
    point in the regions' (R1, r1) plane, where the page marks it: ``[-R1, r1]``
    etc. when attachments are turned by 180 degrees), ``turned``, the tolerance
    radius, ``condition``, whether it was verified and buildable; then
    ``design_empty_reason`` and ``design_requirement`` (the requirement that
    leaves no design, or ""), ``attribution``
    (:func:`hexdesign.design.attribution.boundary_attribution`: ``points`` as rows ``[R1, r1,
    leg (0 for the window's edge), kind, constraint]`` and ``shares``) and
    ``compute_ms``. The regions come from the cache :func:`region` filled.

    This is the slow answer (the buildable design's search, about half a second on
    the demo): the page asks for it after the region is drawn, in its own channel.
    """
    from hexdesign.design.attribution import boundary_attribution
    from hexdesign.design.choice import best_design

    t0 = time.perf_counter()
    _, problem, _ = _parse(body)
    tolerance = _tolerance(body)  # type: ignore[arg-type]
    plain = _regions(problem, tolerance, max_sets)
    inner = _regions(problem, tolerance, max_sets, bound="inner", window=plain.window)
    choice = best_design(problem, regions=inner)
    attribution = boundary_attribution(plain, samples=ATTRIBUTION_SAMPLES)
    design = None
    if choice.found and choice.best is not None and choice.R1 is not None and choice.r1 is not None:
        best = choice.best
        design = {
            "R1": choice.R1,
            "r1": choice.r1,
            "plane": [best.R1, best.r1],
            "turned": {"base": choice.turned[0], "platform": choice.turned[1]},
            "tolerance": best.tolerance,
            "condition": _finite(choice.condition),
            "verified": choice.verified,
            "buildable": choice.buildable,
            "parts": len(choice.parts),
        }
    return {
        "design": design,
        "design_empty_reason": choice.empty_reason,
        "design_requirement": choice.requirement,
        "attribution": {
            "points": [
                [float(p[0]), float(p[1]), int(leg), kind, constraint]
                for p, leg, kind, constraint in zip(
                    attribution.points,
                    attribution.legs,
                    attribution.kinds,
                    attribution.constraints,
                    strict=True,
                )
            ],
            "shares": attribution.shares(),
        },
        "compute_ms": 1000.0 * (time.perf_counter() - t0),
    }


def _design(body: object) -> tuple[float, float]:
    assert isinstance(body, Mapping)
    out = []
    for key in ("R1", "r1"):
        value = body.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"expected a number, got {value!r}", location=key)
        if not math.isfinite(value) or abs(value) > 1e12:
            raise InputError(f"expected a finite number below 1e12, got {value!r}", location=key)
        out.append(float(value))
    return out[0], out[1]


def check(body: object) -> dict[str, Any]:
    """The exact verdict of one design ``(R1, r1)`` and what the 3-D view needs.

    Returns ``verdict`` (valid, worst margin, the binding constraint and where,
    reasons), ``legs`` (per leg and kind, the smallest margin: length units for
    ``length`` and ``interference``, degrees for ``joints``) and ``robot``: the base
    attachment points ``A_i`` (base frame), the leg limits, and per trajectory its
    path and the platform points ``R b_i r1`` relative to the platform centre (base
    frame), so that the page places the platform at any point of the path.
    """
    import numpy as np

    from hexdesign.check import check_design
    from hexdesign.geometry import base_directions, matrix_from_euler, platform_directions

    t0 = time.perf_counter()
    _, problem, _ = _parse(body)
    R1, r1 = _design(body)
    verdict = check_design(problem, R1, r1)
    worst = verdict.worst
    n_legs = len(problem.legs)
    per_leg: list[dict[str, float]] = [
        {kind: math.inf for kind in verdict.kinds} for _ in range(n_legs)
    ]
    for item in verdict.items:
        for leg in item.legs:
            row = per_leg[leg - 1]
            row[item.kind] = min(row.get(item.kind, math.inf), item.margin)
    legs = [{kind: _finite(m) for kind, m in row.items()} for row in per_leg]
    a = base_directions(problem) * R1
    b = platform_directions(problem) * r1
    trajectories = []
    for t in problem.trajectories:
        rot = matrix_from_euler(problem.euler, t.orientation)
        trajectories.append(
            {
                "name": t.name,
                "orientation": list(t.orientation),
                "path": [list(p) for p in t.path],
                "platform": (b @ rot.T).tolist(),
            }
        )
    reasons = verdict.reasons()
    return {
        "R1": R1,
        "r1": r1,
        "valid": verdict.valid,
        "margin": _finite(verdict.margin),
        "kinds": list(verdict.kinds),
        "worst": None
        if worst is None
        else {
            "text": worst.reason(),
            "kind": worst.kind,
            "constraint": worst.constraint,
            "legs": list(worst.legs),
            "trajectory": worst.trajectory,
            "trajectory_name": worst.trajectory_name,
            "segment": worst.segment,
            "lambda": worst.where.lam,
            "point": list(worst.where.point),
            "margin": _finite(worst.margin),
        },
        "reasons": reasons[:_MAX_REASONS],
        "more_reasons": max(0, len(reasons) - _MAX_REASONS),
        "legs": legs,
        "robot": {
            "base": np.asarray(a).tolist(),
            "rho_min": [leg.rho_min for leg in problem.legs],
            "rho_max": [leg.rho_max for leg in problem.legs],
            "trajectories": trajectories,
        },
        "compute_ms": 1000.0 * (time.perf_counter() - t0),
    }


# --------------------------------------------------------------------------- exports


def export_yaml(body: object, out_dir: Path) -> tuple[str, Path]:
    """The edited problem (kinds turned off left out) as YAML, written to ``out_dir/problem.yaml``.

    The text is :func:`hexdesign.problem_to_dict` dumped by ``yaml.safe_dump``; before
    it is returned, the written file is loaded back with :func:`hexdesign.load_problem`
    and must give the same problem (a :class:`RuntimeError` otherwise: a bug).
    """
    import yaml

    from hexdesign.model.loading import load_problem, problem_to_dict

    _, problem, _ = _parse(body)
    data = problem_to_dict(problem)
    text = "# written by the hexdesign explorer\n" + yaml.safe_dump(
        data, sort_keys=False, default_flow_style=None, allow_unicode=True, width=100
    )
    path = _inside(out_dir, "problem.yaml")
    from hexdesign.outputs.files import write_atomic

    write_atomic(path, text)
    back = problem_to_dict(load_problem(path))
    if back != data:
        raise RuntimeError(f"the exported YAML does not load back unchanged ({path})")
    return text, path


def export_geojson(
    body: object, out_dir: Path, *, max_sets: int = DEFAULT_MAX_SETS
) -> tuple[str, Path]:
    """The regions (plain, with the inner and outer bounds) as GeoJSON, in ``out_dir/regions.geojson``."""
    import json

    from hexdesign.outputs.files import write_atomic
    from hexdesign.outputs.geojson import to_geojson

    _, problem, _ = _parse(body)
    tolerance = _tolerance(body)  # type: ignore[arg-type]
    plain = _regions(problem, tolerance, max_sets)
    bounds = [
        _regions(problem, tolerance, max_sets, bound=b, window=plain.window)
        for b in ("inner", "outer")
    ]
    text = json.dumps(to_geojson(plain, bounds=bounds)) + "\n"
    path = _inside(out_dir, "regions.geojson")
    write_atomic(path, text)
    return text, path


def export_report(
    body: object, out_dir: Path, *, max_sets: int = DEFAULT_MAX_SETS
) -> tuple[str, Path]:
    """The HTML report of the edited problem, written with its files to ``out_dir/report/``."""
    import warnings

    import matplotlib

    from hexdesign.outputs.report import make_report, write_report

    _, problem, _ = _parse(body)
    tolerance = _tolerance(body)  # type: ignore[arg-type]
    _regions(problem, tolerance, max_sets)  # refuses a problem too large before any figure
    matplotlib.use("Agg")
    with warnings.catch_warnings():
        # A failed verification is stated in the report itself.
        warnings.simplefilter("ignore", RuntimeWarning)
        report = make_report(problem, tolerance=tolerance)
    folder = _inside(out_dir, "report")
    written = write_report(report, folder)
    return report.to_html(), written[0]


def _inside(out_dir: Path, name: str) -> Path:
    """``out_dir / name``, refusing anything that would land outside ``out_dir``."""
    root = out_dir.resolve()
    path = (root / name).resolve()
    if path.parent != root:
        raise RuntimeError(f"refusing to write {path}: outside the output folder {root}")
    root.mkdir(parents=True, exist_ok=True)
    return path
