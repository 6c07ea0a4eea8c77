"""Evaluating variants: one row of the study table each.

A row holds the variant's parameters and

* ``status``: ``ok`` (a design, verified by :func:`hexdesign.check_design`),
  ``empty`` (no buildable design: ``empty_reason`` says why, and ``requirement``
  names the buildable requirement that left none, ``""`` when the allowable
  region itself is empty; see :class:`hexdesign.Requirements`),
  ``unverified`` (a design that failed its independent check: a bug in
  hexdesign) or ``failed`` (the variant raised: ``reason`` says what);
* ``area`` of the inner common region, ``R1``, ``r1`` and ``tolerance`` of the
  deepest design (:func:`hexdesign.best_design`), ``verified``;
* with a ``criterion``: its value ``criterion`` at the deepest design (or at the
  optimum, ``criterion_R1``, ``criterion_r1``);
* with actuators: ``price``, ``mass``, the platform's ``top_speed`` at the
  actuator's peak speed; with a load as well, ``required_force`` (the largest
  actuator force holding the load), ``force_ok`` (within the actuator's peak force)
  and ``speed_ok`` (top speed at least the load case's ``speed``).

Failures never escape: :func:`evaluate_variant` returns a row for every variant.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Mapping
from typing import Any

import hexdesign

from .model import Study
from .variants import build_problem

__all__ = ["columns", "evaluate_chunk", "evaluate_variant", "failed_rows"]


def columns(study: Study) -> list[tuple[str, str]]:
    """The table's columns and their kinds (``int``, ``float``, ``str``, ``bool``), in order."""
    cols: list[tuple[str, str]] = [("variant", "int")]
    cols += [(p.name, "float") for p in study.parameters]
    if study.actuators:
        cols.append(("actuator", "str"))
    cols += [
        ("status", "str"),
        ("reason", "str"),
        ("area", "float"),
        ("empty_reason", "str"),
        ("requirement", "str"),
        ("R1", "float"),
        ("r1", "float"),
        ("tolerance", "float"),
        ("verified", "bool"),
    ]
    if study.criterion is not None:
        cols.append(("criterion", "float"))
        if study.criterion.at == "optimum":
            cols += [("criterion_R1", "float"), ("criterion_r1", "float")]
    if study.actuators:
        cols += [("price", "float"), ("mass", "float"), ("top_speed", "float")]
        if study.load_case is not None:
            cols += [("required_force", "float"), ("force_ok", "bool"), ("speed_ok", "bool")]
    return cols


_DEFAULTS = {"int": 0, "float": math.nan, "str": "", "bool": False}


def _blank(study: Study, index: int, variant: Mapping[str, Any]) -> dict[str, Any]:
    row = {name: _DEFAULTS[kind] for name, kind in columns(study)}
    row["variant"] = index
    row.update(variant)
    return row


def _one_line(text: str, limit: int = 300) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def evaluate_variant(study: Study, index: int, variant: Mapping[str, Any]) -> dict[str, Any]:
    """The table row of one variant; an exception becomes a ``failed`` row with its reason."""
    row = _blank(study, index, variant)
    actuator = None
    if study.actuators:
        actuator = next(a for a in study.actuators if a.name == variant["actuator"])
        row["price"], row["mass"] = actuator.price, actuator.mass
    try:
        _evaluate(study, variant, row, actuator)
    except Exception as exc:  # a variant's failure is data, not the end of the study
        row = {
            **_blank(study, index, variant),
            **{k: row[k] for k in ("price", "mass") if k in row},
        }
        row["status"] = "failed"
        row["reason"] = _one_line(f"{type(exc).__name__}: {exc}")
    return row


def _evaluate(study: Study, variant: Mapping[str, Any], row: dict[str, Any], actuator: Any) -> None:
    problem = build_problem(study, variant)
    with warnings.catch_warnings(record=True):
        # best_design warns when its check fails: the row says so (status "unverified")
        warnings.simplefilter("always", RuntimeWarning)
        choice = hexdesign.best_design(problem, tolerance=study.tolerance, lean=True)
    regions = choice.regions
    row["area"] = float(regions.area)
    if not choice.found:
        row["status"] = "empty"
        row["empty_reason"] = _one_line(choice.empty_reason)
        row["requirement"] = choice.requirement
        return
    assert choice.R1 is not None and choice.r1 is not None and choice.tolerance is not None
    row["R1"], row["r1"], row["tolerance"] = choice.R1, choice.r1, choice.tolerance
    row["verified"] = choice.verified
    row["status"] = "ok" if choice.verified else "unverified"
    if not choice.verified:
        row["reason"] = _one_line("; ".join(choice.reasons()[:2]))
    criterion = study.criterion
    load = study.load_case.load if study.load_case is not None else None
    speed = actuator.peak_speed if actuator is not None else 1.0
    samples = criterion.samples if criterion is not None else 33
    indices = None
    if actuator is not None or (criterion is not None and criterion.at == "deepest"):
        indices = hexdesign.performance(
            problem, choice.R1, choice.r1, load=load, actuator_speed=speed, samples=samples
        )
    if criterion is not None:
        if criterion.at == "deepest":
            assert indices is not None
            row["criterion"] = indices.value(criterion.name)
        else:
            best = hexdesign.optimize_design(
                problem,
                criterion.name,
                load=load,
                actuator_speed=speed,
                samples=samples,
                regions=regions,
                margin=criterion.margin,
            )
            if best:
                row["criterion"] = float(best.value)
                row["criterion_R1"], row["criterion_r1"] = float(best.R1), float(best.r1)
            else:
                row["reason"] = _one_line(f"criterion: {best.reason}")
    if actuator is not None:
        assert indices is not None
        row["top_speed"] = indices.value("velocity")
        if study.load_case is not None:
            force = float(indices.force.value)
            row["required_force"] = force
            row["force_ok"] = bool(force <= actuator.peak_force)
            row["speed_ok"] = bool(row["top_speed"] >= study.load_case.speed)


def evaluate_chunk(
    study: Study, chunk: Iterable[tuple[int, Mapping[str, Any]]]
) -> list[dict[str, Any]]:
    """The rows of a chunk of ``(index, variant)`` pairs, in order (one task of an executor).

    The design's compiled kernels are loaded first (once a process: about 0.8 s, paid
    back within some 80 variants; :mod:`hexdesign.design.compiled`)."""
    from hexdesign.design import kernels

    kernels.load()
    return [evaluate_variant(study, index, variant) for index, variant in chunk]


def failed_rows(
    study: Study, chunk: Iterable[tuple[int, Mapping[str, Any]]], reason: str
) -> list[dict[str, Any]]:
    """``failed`` rows for a chunk whose task failed as a whole (its worker process died, ...)."""
    out = []
    for index, variant in chunk:
        row = _blank(study, index, variant)
        if study.actuators:
            actuator = next(a for a in study.actuators if a.name == variant["actuator"])
            row["price"], row["mass"] = actuator.price, actuator.mass
        row["status"], row["reason"] = "failed", _one_line(reason)
        out.append(row)
    return out
