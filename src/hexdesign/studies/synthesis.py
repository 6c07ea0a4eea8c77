"""Synthesis: the best variant of a study, searched by differential evolution.

:func:`synthesize` searches the study's parameters within their bounds with
:func:`scipy.optimize.differential_evolution`, whose population is evaluated
through the same executors as :func:`hexdesign.study` (its ``workers=`` takes a
map-like callable; here it hands chunks of the population to a local pool, a
caller's executor or a Dask cluster):

* a parameter with a ``range`` is continuous within it;
* a parameter given by ``values`` is an integer index into them (DE's
  ``integrality``), and so is the actuator catalogue;
* the objective is the deepest design's tolerance (maximised); with a
  ``criterion`` in the study, it is the criterion at the deepest design, among
  the variants whose tolerance is at least ``min_tolerance`` (and, with
  actuators and a load case, whose actuator holds the load at the required speed).
  Variants outside are penalised, so that the search prefers any feasible one.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .evaluate import evaluate_variant
from .executors import Backend, backend_for, chunks
from .model import Study
from .run import as_study
from .variants import build_problem

__all__ = ["Synthesis", "objective_value", "synthesize"]

#: Added to the objective of an infeasible variant (larger than any criterion value).
PENALTY = 1e12


def _sense(study: Study) -> float:
    if study.criterion is None:
        return -1.0  # tolerance is maximised
    return -1.0 if study.criterion.name == "velocity" else 1.0


def objective_value(study: Study, row: Mapping[str, Any], min_tolerance: float = 0.0) -> float:
    """The minimised objective of a table row (see the module notes).

    >>> objective_value(Study(problem={}), {"tolerance": 2.5, "status": "ok"})
    -2.5
    >>> objective_value(Study(problem={}), {"tolerance": float("nan"), "status": "empty"})
    0.0
    """
    tolerance = float(row.get("tolerance", math.nan))
    has_design = row.get("status") in ("ok", "unverified") and math.isfinite(tolerance)
    if study.criterion is None:
        return -tolerance if has_design else 0.0
    feasible = has_design and tolerance >= min_tolerance
    if study.actuators and study.load_case is not None:
        feasible = feasible and bool(row.get("force_ok")) and bool(row.get("speed_ok"))
    value = float(row.get("criterion", math.nan))
    if feasible and math.isfinite(value):
        return _sense(study) * value
    shortfall = min_tolerance - tolerance if math.isfinite(tolerance) else min_tolerance + 1.0
    return PENALTY + max(shortfall, 0.0)


@dataclass(frozen=True)
class _Objective:
    """A picklable ``x -> (objective, variant)`` of one study (what the workers run)."""

    study: Study
    min_tolerance: float = 0.0

    def variant(self, x: Iterable[float]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        values = list(x)
        for p, v in zip(self.study.parameters, values, strict=False):
            if p.range is not None:
                out[p.name] = float(min(max(v, p.range[0]), p.range[1]))
            else:
                assert p.values is not None
                out[p.name] = float(p.values[_index(v, len(p.values))])
        if self.study.actuators:
            out["actuator"] = self.study.actuators[
                _index(values[-1], len(self.study.actuators))
            ].name
        return out

    def __call__(self, x: Iterable[float]) -> float:
        from hexdesign.design import kernels

        kernels.load()  # many variants: the compiled certificates (once a process)
        row = evaluate_variant(self.study, -1, self.variant(x))
        return objective_value(self.study, row, self.min_tolerance)


def _index(value: float, n: int) -> int:
    return int(min(max(round(float(value)), 0), n - 1))


def _objective_chunk(objective: _Objective, chunk: list[Any]) -> list[float]:
    return [objective(x) for x in chunk]


class _Mapper:
    """The ``workers=`` of differential evolution: ``map(func, population)`` over a backend."""

    def __init__(self, backend: Backend, objective: _Objective) -> None:
        self.backend, self.objective = backend, objective
        self.evaluations = 0

    def __call__(self, func: Callable[[Any], float], population: Iterable[Any]) -> list[float]:
        # ``func`` is scipy's wrapper of the objective: the workers run the same
        # objective, unwrapped, so that only the population travels.
        xs = [list(map(float, x)) for x in population]
        size = max(1, math.ceil(len(xs) / (2 * self.backend.workers)))
        pieces = list(chunks(xs, size))
        for key, piece in enumerate(pieces):
            self.backend.submit(key, piece)
        results: dict[int, list[float]] = {}
        while len(results) < len(pieces):
            for key, result in self.backend.finished():
                if isinstance(result, BaseException):
                    raise result
                results[key] = result
        self.evaluations += len(xs)
        return [v for key in range(len(pieces)) for v in results[key]]


@dataclass(frozen=True)
class Synthesis:
    """The result of :func:`synthesize`.

    Attributes
    ----------
    variant, row
        The best variant found and its table row (:func:`hexdesign.study`'s columns).
    objective
        Its objective value (minimised: ``-tolerance``, or the criterion's value).
    problem
        Its validated problem (None when it failed to build).
    evaluations, iterations
        Variants evaluated by the search, its generations.
    baseline
        The best row of the given study table, or None.
    margin
        How much better the best variant is than ``baseline``, in the objective's
        own unit (tolerance, or the criterion), positive when better; NaN without
        a baseline.
    message
        scipy's.
    """

    variant: dict[str, Any]
    row: dict[str, Any]
    objective: float
    problem: Any = field(repr=False, default=None)
    evaluations: int = 0
    iterations: int = 0
    baseline: dict[str, Any] | None = None
    margin: float = math.nan
    message: str = ""

    @property
    def found(self) -> bool:
        """True when the best variant is feasible (not penalised)."""
        return self.objective < PENALTY and self.row.get("status") in ("ok", "unverified")

    def to_dict(self) -> dict[str, Any]:
        def clean(value: Any) -> Any:
            if isinstance(value, float) and not math.isfinite(value):
                return None
            if isinstance(value, dict):
                return {k: clean(v) for k, v in value.items()}
            return value

        return clean(
            {
                "found": self.found,
                "variant": self.variant,
                "row": self.row,
                "objective": self.objective,
                "evaluations": self.evaluations,
                "iterations": self.iterations,
                "baseline": self.baseline,
                "margin": self.margin,
                "message": self.message,
            }
        )


def synthesize(
    spec: Study | str | os.PathLike[str] | Mapping[str, Any],
    *,
    min_tolerance: float = 0.0,
    executor: Any = None,
    workers: int | None = None,
    baseline: Any = None,
    maxiter: int = 30,
    popsize: int = 8,
    seed: int = 0,
) -> Synthesis:
    """The study's best variant, by differential evolution over its parameters.

    Parameters
    ----------
    spec
        A :class:`Study`, a study file or a study mapping; it needs at least one
        parameter or an actuator catalogue.
    min_tolerance
        With a criterion: the least tolerance a variant must have (length).
    executor, workers
        As for :func:`hexdesign.study`.
    baseline
        A study table (:func:`hexdesign.study`'s DataFrame) to compare with: its
        best row by the same objective gives :attr:`Synthesis.margin`.
    maxiter, popsize, seed
        Of :func:`scipy.optimize.differential_evolution` (``popsize`` times the
        number of parameters per generation; ``seed`` makes it reproducible).

    Returns
    -------
    Synthesis
    """
    from scipy.optimize import differential_evolution

    the_study = as_study(spec)
    if not (math.isfinite(min_tolerance) and min_tolerance >= 0):
        raise ValueError(f"min_tolerance: expected a length >= 0, got {min_tolerance!r}")
    bounds: list[tuple[float, float]] = []
    integrality: list[bool] = []
    for p in the_study.parameters:
        if p.range is not None:
            bounds.append(p.range)
            integrality.append(False)
        else:
            bounds.append((0.0, float(len(p.values or ()) - 1)))
            integrality.append(True)
    if the_study.actuators:
        bounds.append((0.0, float(len(the_study.actuators) - 1)))
        integrality.append(True)
    if not bounds:
        raise ValueError("synthesize: the study varies nothing (no parameters, no actuators)")
    objective = _Objective(the_study, min_tolerance)
    backend = backend_for(executor, _objective_chunk, objective, workers=workers)
    mapper = _Mapper(backend, objective)
    # A bound of zero width (one value) is fixed: DE needs lo < hi.
    fixed = [lo == hi for lo, hi in bounds]
    search = [(lo, hi if hi > lo else lo + 1.0) for lo, hi in bounds]
    try:
        result = differential_evolution(
            _Fixed(objective, bounds, fixed),
            search,
            workers=_FixedMap(mapper, bounds, fixed),
            updating="deferred",
            polish=False,
            maxiter=maxiter,
            popsize=popsize,
            rng=seed,
            integrality=integrality,
            tol=1e-6,
        )
    finally:
        backend.close()
    x = [lo if f else v for v, (lo, _), f in zip(result.x, bounds, fixed, strict=True)]
    variant = objective.variant(x)
    row = evaluate_variant(the_study, -1, variant)
    row.pop("variant", None)
    value = objective_value(the_study, row, min_tolerance)
    try:
        problem = build_problem(the_study, variant)
    except Exception:
        problem = None
    best_base = None
    margin = math.nan
    if baseline is not None and len(baseline):
        records = baseline.to_dict("records")
        scores = [objective_value(the_study, r, min_tolerance) for r in records]
        k = min(range(len(scores)), key=scores.__getitem__)
        best_base = records[k]
        if scores[k] < PENALTY and value < PENALTY:
            margin = scores[k] - value  # both minimised: positive when the search is better
    return Synthesis(
        variant=variant,
        row=row,
        objective=value,
        problem=problem,
        evaluations=mapper.evaluations,
        iterations=int(result.nit),
        baseline=best_base,
        margin=margin,
        message=str(result.message),
    )


@dataclass(frozen=True)
class _Fixed:
    """The objective with fixed coordinates put back at their single value."""

    objective: _Objective
    bounds: list[tuple[float, float]]
    fixed: list[bool]

    def restore(self, x: Iterable[float]) -> list[float]:
        return [
            lo if f else float(v) for v, (lo, _), f in zip(x, self.bounds, self.fixed, strict=True)
        ]

    def __call__(self, x: Iterable[float]) -> float:
        return self.objective(self.restore(x))


class _FixedMap:
    def __init__(
        self, mapper: _Mapper, bounds: list[tuple[float, float]], fixed: list[bool]
    ) -> None:
        self.mapper, self.restore = mapper, _Fixed(mapper.objective, bounds, fixed).restore

    def __call__(self, func: Callable[[Any], float], population: Iterable[Any]) -> list[float]:
        return self.mapper(func, [self.restore(x) for x in population])
