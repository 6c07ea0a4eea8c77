"""The variants of a study and the problem of each.

A variant is a mapping of parameter names to values (and ``actuator`` to a
catalogue name). Its problem is built from the base problem's mapping, through
the public API only: the layout first, then the actuator, then each path
parameter in the study file's order (so that ``legs[2].alpha`` overrides the
layout); then :func:`hexdesign.parse_problem` validates it.

>>> semi_regular_angles(10, 10, 0)[0]
(35.0, 145.0, 155.0, 265.0, 275.0, 25.0)
>>> semi_regular_angles(10, 10, 0)[1]
(85.0, 95.0, 205.0, 215.0, 325.0, 335.0)
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Mapping
from typing import Any

import hexdesign

from .model import Study
from .paths import parse_path, set_value

__all__ = ["build_problem", "problem_mapping", "semi_regular_angles", "variants"]

#: Centres of the base and platform attachment pairs in the semi-regular 6-6 layout (degrees).
BASE_CENTRES = (30.0, 150.0, 270.0)
PLATFORM_CENTRES = (90.0, 210.0, 330.0)


def semi_regular_angles(
    base_separation: float, platform_separation: float, platform_offset: float = 0.0
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The attachment angles ``(alphas, betas)`` of a semi-regular 6-6 hexapod, in degrees.

    The base points are pairs ``base_separation`` apart around 30, 150 and 270
    degrees, the platform points pairs ``platform_separation`` apart around 90,
    210 and 330 degrees plus ``platform_offset``. Leg ``2k`` (0-based) joins the
    upper point of base pair ``k`` to the lower point of platform pair ``k``; leg
    ``2k + 1`` joins the lower point of base pair ``k + 1`` to the upper point of
    platform pair ``k`` (the paper's numbering: 10, 10, 0 give its appendix angles).
    Angles are reduced to [0, 360).
    """
    s, p = base_separation / 2.0, platform_separation / 2.0
    alphas: list[float] = []
    betas: list[float] = []
    for k in range(3):
        platform = PLATFORM_CENTRES[k] + platform_offset
        alphas += [BASE_CENTRES[k] + s, BASE_CENTRES[(k + 1) % 3] - s]
        betas += [platform - p, platform + p]
    return tuple(a % 360.0 for a in alphas), tuple(b % 360.0 for b in betas)


def variants(study: Study) -> list[dict[str, Any]]:
    """Every variant of ``study``, in its fixed order (the ``variant`` column is the index).

    Grids vary the last parameter fastest; the actuator catalogue is an outer
    loop over all the rest. Samples are :mod:`scipy.stats.qmc` points (scrambled,
    seeded by ``sampling.seed``) scaled to each parameter's range.
    """
    params = study.parameters
    method = study.sampling.method
    points: list[tuple[float, ...]]
    if not params:
        points = [()]
    elif method == "grid":
        points = list(itertools.product(*(p.values or () for p in params)))
    elif method == "zip":
        points = list(zip(*(p.values or () for p in params), strict=True))
    else:
        from scipy.stats import qmc

        d = len(params)
        engine = (
            qmc.Sobol(d, scramble=True, rng=study.sampling.seed)
            if method == "sobol"
            else qmc.Halton(d, scramble=True, rng=study.sampling.seed)
        )
        unit = engine.random(study.sampling.n)
        lo = [p.range[0] for p in params if p.range is not None]
        hi = [p.range[1] for p in params if p.range is not None]
        points = [tuple(float(v) for v in row) for row in qmc.scale(unit, lo, hi)]
    names = [p.name for p in params]
    out: list[dict[str, Any]] = []
    for actuator in study.actuators or (None,):
        for point in points:
            row: dict[str, Any] = dict(zip(names, (float(v) for v in point), strict=True))
            if actuator is not None:
                row["actuator"] = actuator.name
            out.append(row)
    return out


def problem_mapping(study: Study, variant: Mapping[str, Any]) -> dict[str, Any]:
    """The problem mapping of one variant (not validated yet)."""
    data = copy.deepcopy(dict(study.problem))
    layout = study.layout
    if layout is not None:
        values = {
            "base_separation": layout.base_separation,
            "platform_separation": layout.platform_separation,
            "platform_offset": layout.platform_offset,
        }
        for p in study.parameters:
            if p.layout:
                values[p.layout] = float(variant[p.name])
        alphas, betas = semi_regular_angles(**values)
        for leg, alpha, beta in zip(data["legs"], alphas, betas, strict=True):
            leg["alpha"], leg["beta"] = alpha, beta
    if study.actuators:
        actuator = next(a for a in study.actuators if a.name == variant["actuator"])
        for leg in data["legs"]:
            leg["rho_min"], leg["rho_max"] = actuator.rho_min, actuator.rho_max
    for p in study.parameters:
        if p.path:
            set_value(data, parse_path(p.path), float(variant[p.name]), shift=p.shift)
    name = ", ".join(
        f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in variant.items()
    )
    data["name"] = f"{study.problem.get('name', '') or 'study'} [{name}]"
    return data


def build_problem(study: Study, variant: Mapping[str, Any]) -> Any:
    """The validated problem of one variant (:func:`hexdesign.parse_problem`).

    Raises
    ------
    hexdesign.ProblemError
        When the combination is not a valid problem (``rho_max <= rho_min``, ...).
    """
    return hexdesign.parse_problem(problem_mapping(study, variant), source="variant")
