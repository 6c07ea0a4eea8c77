"""Study files: reading and validating them, with ``file:line:col`` errors.

A study file (YAML, see ``docs/studies.md``) names a base problem and the
parameters to vary. :func:`load_study` and :func:`parse_study` validate it once,
completely (every parameter path is resolved against the base problem), and
return a frozen :class:`Study`; every failure raises :class:`StudyError` with
one line ``file:line:col: key.path: expected ..., got ...``.

>>> study = parse_study({
...     "problem": {"example": "demo"},
...     "parameters": {"stroke": {"path": "legs[*].rho_max", "values": [45, 50]}},
... })
>>> study.size, study.parameters[0].name, study.parameters[0].path
(2, 'stroke', 'legs[*].rho_max')
>>> parse_study({"problem": {"example": "demo"}, "parameters": {"x": {"path": "legs[9].alpha", "values": [1]}}})
Traceback (most recent call last):
    ...
hexdesign.studies.model.StudyError: <mapping>: parameters.x.path: legs: no item [9] (the list has 6 items)
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import numbers
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)
from pydantic_core import PydanticCustomError

import hexdesign
from hexdesign.model.loading import read_yaml_file, yaml_position

from .paths import PathError, locations, parse_path

__all__ = [
    "LAYOUT_PARAMETERS",
    "RESULT_COLUMNS",
    "Actuator",
    "Criterion",
    "Layout",
    "LoadCase",
    "Parameter",
    "Sampling",
    "Study",
    "StudyError",
    "load_study",
    "parse_study",
]

#: The parameters of the semi-regular 6-6 layout family (degrees).
LAYOUT_PARAMETERS = ("base_separation", "platform_separation", "platform_offset")

#: Columns every study table has (parameter columns come first, after ``variant``).
RESULT_COLUMNS = (
    "variant",
    "status",
    "reason",
    "area",
    "empty_reason",
    "requirement",
    "R1",
    "r1",
    "tolerance",
    "verified",
)
_RESERVED = {
    *RESULT_COLUMNS,
    "actuator",
    "criterion",
    "criterion_R1",
    "criterion_r1",
    "required_force",
    "force_ok",
    "top_speed",
    "speed_ok",
    "price",
    "mass",
}

MAX_VARIANTS = 10**8
"""Largest number of variants one study may have."""


class StudyError(hexdesign.ProblemError):
    """A study file (or study mapping) is malformed.

    The same fields as :class:`hexdesign.ProblemError` (``source``, ``location``,
    ``line``, ``column``), so that it prints as ``file:line:col: key.path: message``.
    """


# ----------------------------------------------------------------------------
# The frozen study
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Parameter:
    """One varied quantity.

    Attributes
    ----------
    name
        Its column in the table.
    path
        A path into the problem mapping (:mod:`hexdesign.studies.paths`), or ''.
    layout
        One of :data:`LAYOUT_PARAMETERS`, or '' (exactly one of ``path``, ``layout``).
    values
        The values a grid or zip takes (``range`` and ``steps`` expanded), or None
        for a parameter given only by its ``range`` (sampled).
    range
        ``(lo, hi)``, the bounds of samples and of :func:`hexdesign.synthesize`, or None.
    shift
        Values are added to the base problem's numbers instead of replacing them.
    """

    name: str
    path: str = ""
    layout: str = ""
    values: tuple[float, ...] | None = None
    range: tuple[float, float] | None = None
    shift: bool = False

    @property
    def continuous(self) -> bool:
        """True when the parameter has bounds (sampled and synthesised continuously)."""
        return self.range is not None


@dataclass(frozen=True)
class Actuator:
    """A catalogue actuator: ``rho_min = retracted_length``, ``rho_max = retracted_length + stroke``.

    Lengths in the problem's unit, force in force units (that of :class:`hexdesign.Load`),
    speed in length per time; mass and price optional (NaN when not given).
    """

    name: str
    retracted_length: float
    stroke: float
    peak_force: float
    peak_speed: float
    mass: float = math.nan
    price: float = math.nan

    @property
    def rho_min(self) -> float:
        return self.retracted_length

    @property
    def rho_max(self) -> float:
        return self.retracted_length + self.stroke


@dataclass(frozen=True)
class Layout:
    """The fixed values of the semi-regular 6-6 layout (degrees); see :func:`semi_regular_angles`."""

    base_separation: float = 10.0
    platform_separation: float = 10.0
    platform_offset: float = 0.0


@dataclass(frozen=True)
class Sampling:
    """How variants are drawn: ``grid`` (all combinations), ``zip``, ``sobol`` or ``halton``."""

    method: Literal["grid", "zip", "sobol", "halton"] = "grid"
    n: int = 0
    seed: int = 0


@dataclass(frozen=True)
class LoadCase:
    """The load the actuators must hold (:class:`hexdesign.Load`) and the platform speed needed."""

    load: Any  # hexdesign.Load
    speed: float = 0.0


@dataclass(frozen=True)
class Criterion:
    """A performance criterion computed for each variant (:func:`hexdesign.performance`)."""

    name: Literal["dexterity", "accuracy", "force", "velocity"]
    at: Literal["deepest", "optimum"] = "deepest"
    margin: float = 0.0
    samples: int = 33


@dataclass(frozen=True)
class Study:
    """A validated study: the base problem's mapping and what to vary.

    Attributes
    ----------
    problem
        The base problem as a mapping (:func:`hexdesign.problem_to_dict`).
    parameters, actuators, layout, sampling, criterion, load_case
        As in the study file; ``layout`` is None when the layout family is unused.
    tolerance
        The regions' boundary tolerance (relative to the window).
    name, source
        The study's name and file.
    """

    problem: Mapping[str, Any] = field(repr=False)
    parameters: tuple[Parameter, ...] = ()
    actuators: tuple[Actuator, ...] = ()
    layout: Layout | None = None
    sampling: Sampling = field(default_factory=Sampling)
    criterion: Criterion | None = None
    load_case: LoadCase | None = None
    tolerance: float = 1e-5
    name: str = ""
    source: str = "<mapping>"
    heatmap: tuple[str, str] | None = None

    @property
    def size(self) -> int:
        """The number of variants."""
        if self.sampling.method in ("sobol", "halton"):
            n = self.sampling.n
        elif not self.parameters:
            n = 1
        elif self.sampling.method == "zip":
            n = len(self.parameters[0].values or ())
        else:
            n = math.prod(len(p.values or ()) for p in self.parameters)
        return n * max(1, len(self.actuators))

    @property
    def parameter_names(self) -> tuple[str, ...]:
        names = tuple(p.name for p in self.parameters)
        return (*names, "actuator") if self.actuators else names

    def fingerprint(self) -> str:
        """A hash of everything that decides the table (not the name or the file)."""
        payload = {
            "problem": self.problem,
            "parameters": [p.__dict__ for p in self.parameters],
            "actuators": [a.__dict__ for a in self.actuators],
            "layout": None if self.layout is None else self.layout.__dict__,
            "sampling": self.sampling.__dict__,
            "criterion": None if self.criterion is None else self.criterion.__dict__,
            "load": None
            if self.load_case is None
            else {"load": self.load_case.load.__dict__, "speed": self.load_case.speed},
            "tolerance": self.tolerance,
        }
        text = json.dumps(payload, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------
# The schema (private)
# ----------------------------------------------------------------------------


def _fail(message: str) -> PydanticCustomError:
    return PydanticCustomError("study", "{message}", {"message": message})


def _describe(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, numbers.Real):
        return f"number {value!r}"
    if isinstance(value, str):
        return f"string {value[:40]!r}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return f"a list of {len(value)} items"
    return f"a value of type {type(value).__name__}"


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _fail(f"expected a number, got {_describe(value)}")
    number = float(value)
    if not math.isfinite(number) or abs(number) > 1e12:
        raise _fail(f"expected a finite number of magnitude at most 1e12, got {value!r}")
    return number


def _positive(value: float) -> float:
    if not value > 0:
        raise _fail(f"expected a number > 0, got {value!r}")
    return value


def _non_negative(value: float) -> float:
    if value < 0:
        raise _fail(f"expected a number >= 0, got {value!r}")
    return value


def _integer(low: int, high: int) -> Any:
    def check(value: object) -> int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise _fail(f"expected an integer from {low} to {high}, got {_describe(value)}")
        if not low <= int(value) <= high:
            raise _fail(f"expected an integer from {low} to {high}, got {value}")
        return int(value)

    return BeforeValidator(check)


def _text(value: object) -> str:
    if not isinstance(value, str):
        raise _fail(f"expected a string, got {_describe(value)}")
    return value


def _choice(*choices: str) -> Any:
    def check(value: object) -> str:
        if isinstance(value, str) and value in choices:
            return value
        raise _fail(f"expected one of {', '.join(map(repr, choices))}, got {_describe(value)}")

    return BeforeValidator(check)


def _list(value: object) -> object:
    if not isinstance(value, list | tuple):
        raise _fail(f"expected a list, got {_describe(value)}")
    if not value:
        raise _fail("expected at least one value, got an empty list")
    return value


def _vector(value: object) -> object:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise _fail(f"expected a list of 3 numbers [x, y, z], got {_describe(value)}")
    return value


def _range(value: object) -> object:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise _fail(f"expected [lo, hi], got {_describe(value)}")
    return value


def _increasing(value: list[float]) -> list[float]:
    if not value[0] < value[1]:
        raise _fail(f"expected [lo, hi] with lo < hi, got [{value[0]!r}, {value[1]!r}]")
    return value


_Number = Annotated[float, BeforeValidator(_number)]
_Positive = Annotated[_Number, AfterValidator(_positive)]
_NonNegative = Annotated[_Number, AfterValidator(_non_negative)]
_Text = Annotated[str, BeforeValidator(_text)]
_Vector = Annotated[list[_Number], BeforeValidator(_vector)]


class _Schema(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _ParameterSchema(_Schema):
    path: _Text | None = None
    layout: Annotated[str, _choice(*LAYOUT_PARAMETERS)] | None = None
    values: Annotated[list[_Number], BeforeValidator(_list)] | None = None
    range: Annotated[list[_Number], BeforeValidator(_range), AfterValidator(_increasing)] | None = (
        None
    )
    steps: Annotated[int, _integer(2, 10**6)] | None = None
    shift: Annotated[bool, BeforeValidator(lambda v: _bool(v))] = False

    @model_validator(mode="after")
    def _one_target_and_values(self) -> _ParameterSchema:
        if (self.path is None) == (self.layout is None):
            raise _fail("expected exactly one of 'path', 'layout'")
        if self.values is None and self.range is None:
            raise _fail("expected 'values', or 'range' (with 'steps' for a grid), got neither")
        if self.values is not None and self.range is not None:
            raise _fail("expected either 'values' or 'range', got both")
        if self.steps is not None and self.range is None:
            raise _fail("'steps' goes with 'range' (values are listed already)")
        if self.layout is not None and self.shift:
            raise _fail("'shift' applies to paths, not to layout parameters")
        return self


def _bool(value: object) -> bool:
    if not isinstance(value, bool):
        raise _fail(f"expected true or false, got {_describe(value)}")
    return value


class _ActuatorSchema(_Schema):
    name: _Text
    retracted_length: _Positive
    stroke: _Positive
    peak_force: _Positive
    peak_speed: _Positive
    mass: _NonNegative | None = None
    price: _NonNegative | None = None


class _LayoutSchema(_Schema):
    family: Annotated[str, _choice("semi-regular-6-6")] = "semi-regular-6-6"
    base_separation: _Number = 10.0
    platform_separation: _Number = 10.0
    platform_offset: _Number = 0.0


class _SamplingSchema(_Schema):
    method: Annotated[str, _choice("grid", "zip", "sobol", "halton")]
    n: Annotated[int, _integer(1, MAX_VARIANTS)] | None = None
    seed: Annotated[int, _integer(0, 2**63 - 1)] = 0

    @model_validator(mode="after")
    def _n_for_samples(self) -> _SamplingSchema:
        if self.method in ("sobol", "halton") and self.n is None:
            raise _fail(f"expected 'n', the number of {self.method} samples")
        if self.method in ("grid", "zip") and self.n is not None:
            raise _fail(f"'n' is for sobol and halton samples, not for a {self.method}")
        return self


def _sampling(value: object) -> object:
    return {"method": value} if isinstance(value, str) else value


class _LoadSchema(_Schema):
    mass: _NonNegative = 0.0
    com: _Vector = [0.0, 0.0, 0.0]
    gravity: _Vector = [0.0, 0.0, -9.81]
    force: _Vector = [0.0, 0.0, 0.0]
    torque: _Vector = [0.0, 0.0, 0.0]
    speed: _NonNegative = 0.0


class _CriterionSchema(_Schema):
    name: Annotated[str, _choice("dexterity", "accuracy", "force", "velocity")]
    at: Annotated[str, _choice("deepest", "optimum")] = "deepest"
    margin: _NonNegative = 0.0
    samples: Annotated[int, _integer(2, 10_000)] = 33


def _tolerance(value: float) -> float:
    if not 0 < value < 0.1:
        raise _fail(f"expected a number in (0, 0.1), got {value!r}")
    return value


def _problem_ref(value: object) -> object:
    if isinstance(value, str | Mapping):
        return value
    raise _fail(
        f"expected a file name, {{example: NAME}} or a problem mapping, got {_describe(value)}"
    )


class _FiguresSchema(_Schema):
    heatmap: Annotated[list[_Text], BeforeValidator(_range)] | None = None


class _StudySchema(_Schema):
    name: _Text = ""
    problem: Annotated[Any, BeforeValidator(_problem_ref)]
    parameters: dict[str, _ParameterSchema] = Field(default_factory=dict)
    layout: _LayoutSchema | None = None
    actuators: Annotated[list[_ActuatorSchema], BeforeValidator(_list)] | None = None
    sampling: Annotated[_SamplingSchema, BeforeValidator(_sampling)] = _SamplingSchema(
        method="grid"
    )
    tolerance: Annotated[_Number, AfterValidator(_tolerance)] = 1e-5
    load: _LoadSchema | None = None
    criterion: _CriterionSchema | None = None
    figures: _FiguresSchema | None = None


# ----------------------------------------------------------------------------
# Errors with places
# ----------------------------------------------------------------------------

Loc = tuple[str | int, ...]


def _format_loc(loc: Sequence[str | int]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _message(error: Mapping[str, Any]) -> str:
    kind = error["type"]
    if kind == "study":
        return str(error["ctx"]["message"])
    if kind == "missing":
        return f"missing required key {error['loc'][-1]!r}"
    if kind == "extra_forbidden":
        return f"unknown key {str(error['loc'][-1])[:40]!r}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return f"expected a mapping, got {_describe(error.get('input'))}"
    if kind == "list_type":
        return f"expected a list, got {_describe(error.get('input'))}"
    return f"{error['msg']}; got {_describe(error.get('input'))}"


def _error(
    message: str, *, source: str, root: yaml.Node | None, loc: Loc, key: bool = False
) -> StudyError:
    line, column = yaml_position(root, loc, key=key)
    return StudyError(message, source=source, location=_format_loc(loc), line=line, column=column)


def _raise_validation(exc: ValidationError, *, source: str, root: yaml.Node | None) -> None:
    candidates = []
    for index, err in enumerate(exc.errors()):
        loc: Loc = tuple(err["loc"])
        key = err["type"] == "extra_forbidden"
        failure = _error(_message(err), source=source, root=root, loc=loc, key=key)
        candidates.append(
            (
                err["type"] == "missing",
                failure.line or math.inf,
                failure.column or math.inf,
                index,
                failure,
            )
        )
    candidates.sort(key=lambda c: c[:4])
    raise candidates[0][4] from None


# ----------------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------------


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and validate a study file (YAML, or JSON).

    A base ``problem`` given as a file name is read relative to the study file's folder.

    Raises
    ------
    StudyError
        On the first thing wrong: ``file:line:col: key.path: expected ..., got ...``.
    hexdesign.ProblemError
        When the base problem file is malformed (with its own file, line and column).
    """
    source = os.fsdecode(os.fspath(path))
    try:
        root, data = read_yaml_file(source, what="study file")
    except hexdesign.ProblemError as exc:  # the study file's own reading, as a StudyError
        raise StudyError(
            exc.message, source=exc.source, location=exc.location, line=exc.line, column=exc.column
        ) from None
    return _validate(data, source=source, root=root, folder=Path(source).parent)


def parse_study(
    data: Mapping[str, Any], *, source: str = "<mapping>", folder: str | os.PathLike[str] = "."
) -> Study:
    """Validate a study given as a mapping (the study file's content).

    ``folder`` is where a base problem given as a file name is looked for.

    Raises
    ------
    StudyError
        On the first thing wrong, with its key path.
    """
    return _validate(data, source=source, root=None, folder=Path(folder))


def _validate(data: object, *, source: str, root: yaml.Node | None, folder: Path) -> Study:
    if not isinstance(data, Mapping):
        raise _error(
            f"expected a mapping at the top level, got {_describe(data)}",
            source=source,
            root=root,
            loc=(),
        )
    try:
        schema = _StudySchema.model_validate(data)
    except ValidationError as exc:
        _raise_validation(exc, source=source, root=root)
        raise  # pragma: no cover

    def fail(message: str, *loc: str | int, key: bool = False) -> StudyError:
        return _error(message, source=source, root=root, loc=loc, key=key)

    problem = _base_problem(schema.problem, folder, fail)
    parameters = _parameters(schema, problem, fail)
    uses_layout = schema.layout is not None or any(p.layout for p in parameters)
    if uses_layout and len(problem["legs"]) != 6:
        raise fail(
            f"the semi-regular 6-6 layout needs a problem of 6 legs, got {len(problem['legs'])}",
            "layout" if schema.layout is not None else "parameters",
        )
    layout = None
    if uses_layout:
        given = schema.layout or _LayoutSchema()
        layout = Layout(given.base_separation, given.platform_separation, given.platform_offset)
    sampling = Sampling(
        method=schema.sampling.method,  # type: ignore[arg-type]
        n=schema.sampling.n or 0,
        seed=schema.sampling.seed,
    )
    _check_sampling(parameters, sampling, fail)
    actuators = _actuators(schema, fail)
    load_case = _load_case(schema)
    criterion = None
    if schema.criterion is not None:
        c = schema.criterion
        criterion = Criterion(c.name, c.at, c.margin, c.samples)  # type: ignore[arg-type]
    heatmap = None
    if schema.figures is not None and schema.figures.heatmap is not None:
        known = [p.name for p in parameters]
        for i, name in enumerate(schema.figures.heatmap):
            if name not in known:
                raise fail(
                    f"expected a parameter name ({', '.join(known) or 'none'}), got {name!r}",
                    "figures",
                    "heatmap",
                    i,
                )
        heatmap = (schema.figures.heatmap[0], schema.figures.heatmap[1])
    study = Study(
        problem=problem,
        parameters=tuple(parameters),
        actuators=actuators,
        layout=layout,
        sampling=sampling,
        criterion=criterion,
        load_case=load_case,
        tolerance=schema.tolerance,
        name=schema.name,
        source=source,
        heatmap=heatmap,
    )
    if study.size > MAX_VARIANTS:
        raise fail(
            f"expected at most {MAX_VARIANTS:.0e} variants, got {study.size:,}", "parameters"
        )
    return study


def _parameters(schema: _StudySchema, problem: Any, fail: Any) -> list[Parameter]:
    """The study's parameters, each path checked against the base problem."""
    parameters = []
    for name, spec in schema.parameters.items():
        if not name.isidentifier() or name in _RESERVED:
            raise fail(
                f"expected a parameter name of letters, digits and underscores that is not"
                f" a result column ({', '.join(sorted(_RESERVED))}), got {name[:40]!r}",
                "parameters",
                name,
                key=True,
            )
        if spec.path is not None:
            try:
                locations(problem, parse_path(spec.path))
            except (ValueError, PathError) as exc:
                raise fail(str(exc), "parameters", name, "path") from None
        values: tuple[float, ...] | None = None
        if spec.values is not None:
            values = tuple(spec.values)
        elif spec.steps is not None:
            assert spec.range is not None
            lo, hi = spec.range
            values = tuple(lo + (hi - lo) * k / (spec.steps - 1) for k in range(spec.steps))
        parameters.append(
            Parameter(
                name=name,
                path=spec.path or "",
                layout=spec.layout or "",
                values=values,
                range=None if spec.range is None else (spec.range[0], spec.range[1]),
                shift=spec.shift,
            )
        )
    return parameters


def _actuators(schema: _StudySchema, fail: Any) -> tuple[Actuator, ...]:
    """The catalogue, each name once."""
    actuators = tuple(
        Actuator(
            name=a.name,
            retracted_length=a.retracted_length,
            stroke=a.stroke,
            peak_force=a.peak_force,
            peak_speed=a.peak_speed,
            mass=math.nan if a.mass is None else a.mass,
            price=math.nan if a.price is None else a.price,
        )
        for a in schema.actuators or ()
    )
    names = [a.name for a in actuators]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise fail(
                f"expected each actuator name once, got {name!r} again", "actuators", i, "name"
            )
    return actuators


def _load_case(schema: _StudySchema) -> LoadCase | None:
    """The load case the actuators' force and speed are checked against, if any."""
    load_case = None
    if schema.load is not None:
        ld = schema.load
        load_case = LoadCase(
            hexdesign.Load(
                mass=ld.mass,
                com=tuple(ld.com),  # type: ignore[arg-type]
                gravity=tuple(ld.gravity),  # type: ignore[arg-type]
                force=tuple(ld.force),  # type: ignore[arg-type]
                torque=tuple(ld.torque),  # type: ignore[arg-type]
            ),
            speed=ld.speed,
        )
    return load_case


def _check_sampling(parameters: Sequence[Parameter], sampling: Sampling, fail: Any) -> None:
    if sampling.method in ("sobol", "halton"):
        for p in parameters:
            if p.range is None:
                raise fail(
                    f"{sampling.method} samples need a 'range' [lo, hi] for each parameter,"
                    " got 'values'",
                    "parameters",
                    p.name,
                )
        if not parameters:
            raise fail(f"{sampling.method} samples need at least one parameter", "sampling")
        return
    for p in parameters:
        if p.values is None:
            raise fail(
                f"a {sampling.method} needs 'values' or 'range' with 'steps', got only 'range'"
                " (or use sampling: {method: sobol, n: N})",
                "parameters",
                p.name,
            )
    if sampling.method == "zip" and parameters:
        n = len(parameters[0].values or ())
        for p in parameters[1:]:
            if len(p.values or ()) != n:
                raise fail(
                    f"a zip needs lists of one length: {parameters[0].name!r} has {n} values,"
                    f" {p.name!r} has {len(p.values or ())}",
                    "parameters",
                    p.name,
                )


def _base_problem(value: Any, folder: Path, fail: Any) -> dict[str, Any]:
    """The base problem's normalised mapping."""
    if isinstance(value, str):
        path = Path(value)
        if not path.is_absolute():
            path = folder / path
        problem = hexdesign.load_problem(path)
    elif isinstance(value, Mapping) and set(value) == {"example"}:
        name = value["example"]
        if not isinstance(name, str) or name not in hexdesign.example_names():
            raise fail(
                f"expected one of {', '.join(hexdesign.example_names())}, got {_describe(name)}",
                "problem",
                "example",
            )
        problem = hexdesign.example_problem(name)
    else:
        try:
            problem = hexdesign.parse_problem(copy.deepcopy(dict(value)), source="problem")
        except hexdesign.ProblemError as exc:
            loc: list[str | int] = ["problem"]
            try:
                loc += [s for s in parse_path(exc.location) if isinstance(s, str | int)]
            except ValueError:
                pass
            raise fail(exc.message, *loc) from None
    return hexdesign.problem_to_dict(problem)
