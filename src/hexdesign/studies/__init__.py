"""Design studies: sweeps, actuator catalogues and synthesis, on all cores or a Dask cluster.

A study file names a base problem and the parameters to vary (numbers of the
problem addressed by paths, the semi-regular 6-6 layout family, an actuator
catalogue) as a grid, a zip or quasi-random samples. :func:`study` evaluates
every variant (regions, deepest design, criteria) on a local process pool or a
Dask cluster and returns the table; :func:`synthesize` searches the continuous
parameters with differential evolution over the same executors.

This package needs the optional dependencies ``pip install 'hexdesign[study]'``
(pandas, pyarrow; dask.distributed for clusters; jinja2 for the report).
See ``docs/studies.md``.
"""

from __future__ import annotations

from .model import (
    Actuator,
    Criterion,
    Layout,
    LoadCase,
    Parameter,
    Sampling,
    Study,
    StudyError,
    load_study,
    parse_study,
)
from .paths import PathError, format_path, locations, parse_path, set_value
from .run import study
from .synthesis import Synthesis, synthesize
from .table import ResultsMismatchError
from .variants import build_problem, problem_mapping, semi_regular_angles, variants

__all__ = [
    "Actuator",
    "Criterion",
    "Layout",
    "LoadCase",
    "Parameter",
    "PathError",
    "ResultsMismatchError",
    "Sampling",
    "Study",
    "StudyError",
    "Synthesis",
    "build_problem",
    "format_path",
    "load_study",
    "locations",
    "parse_path",
    "parse_study",
    "problem_mapping",
    "semi_regular_angles",
    "set_value",
    "study",
    "synthesize",
    "variants",
]
