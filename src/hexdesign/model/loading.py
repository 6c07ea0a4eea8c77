"""Reading, validating and writing problem files.

A problem file is YAML (JSON is accepted too) in the format described in
``docs/problem-format.md``. Validation happens once, here, with private pydantic
models; the result is the frozen :class:`~hexdesign.problem.Problem`, which the
rest of the library trusts.

Every failure raises :class:`~hexdesign.model.errors.ProblemError` with one line of the
form ``file:line:col: key.path: expected ..., got ...``. Key paths use 0-based
list indices, for example ``legs[2].rho_max``.

This module imports pydantic and PyYAML; :mod:`hexdesign` imports it lazily so that
the command-line tool starts fast.

>>> problem = parse_problem({
...     "legs": [{"alpha": 35, "beta": 85, "rho_min": 30, "rho_max": 40}],
...     "trajectories": [{"path": [[0, 0, 20], [10, 10, 20]]}],
... })
>>> problem.legs[0].rho_max, problem.trajectories[0].orientation
(40.0, (0.0, 0.0, 0.0))
>>> parse_problem({"legs": [], "trajectories": [{"path": [[0, 0, 20]]}]})
Traceback (most recent call last):
    ...
hexdesign.model.errors.ProblemError: <mapping>: legs: expected at least one leg, got an empty list
"""

from __future__ import annotations

import difflib
import math
import os
import re
import stat
import types
from collections.abc import Callable, Iterator, Mapping, Sequence
from importlib import resources
from typing import Annotated, Any, BinaryIO, Literal, Union, cast, get_args, get_origin

import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from hexdesign.model.errors import ProblemError
from hexdesign.model.problem import (
    Cone,
    Interference,
    JointLimit,
    Joints,
    Leg,
    Problem,
    Trajectory,
    Window,
    Workspace,
)
from hexdesign.model.validation import (
    MAX_MAGNITUDE,
    TINY_COMPONENT,
    Invalid,
    number,
    trusted,
    well_scaled,
)
from hexdesign.model.validation import describe as _describe
from hexdesign.model.validation import format_number as _format_number
from hexdesign.model.validation import key_text as _key_text
from hexdesign.model.validation import quote as _quote

__all__ = [
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_MAGNITUDE",
    "MAX_NODES",
    "TINY_COMPONENT",
    "dump_problem",
    "example_names",
    "example_problem",
    "load_problem",
    "load_problem_stream",
    "parse_problem",
    "problem_to_dict",
    "read_yaml_file",
    "well_scaled",
    "yaml_position",
]

MAX_FILE_BYTES = 16 * 1024 * 1024
"""Largest problem file read, in bytes (16 MiB); larger files are refused unread."""

MAX_NODES = 1_000_000
"""Largest number of YAML nodes (scalars, lists and mappings) in one problem file."""

MAX_DEPTH = 32
"""Deepest nesting of lists and mappings in a problem file (the format needs 6)."""


_EXAMPLES_PACKAGE = "hexdesign"
_EXAMPLES_DIR = "examples"

Loc = tuple[str | int, ...]

# ----------------------------------------------------------------------------
# Describing values in messages
# ----------------------------------------------------------------------------


def _fail(message: str) -> PydanticCustomError:
    # Messages go through the context, not the template: they may contain braces.
    return PydanticCustomError("hexdesign", "{message}", {"message": message})


# ----------------------------------------------------------------------------
# Field validators
# ----------------------------------------------------------------------------


def _number(value: object) -> float:
    """Accept int and float (not bool, not str), finite and of sane magnitude."""
    try:
        return number(value)
    except Invalid as exc:
        raise _fail(str(exc)) from None


def _non_negative(value: float) -> float:
    if value < 0:
        raise _fail(f"expected a length >= 0, got {_format_number(value)}")
    return value


def _half_angle(value: float) -> float:
    if not 0 < value <= 90:
        raise _fail(f"expected 0 < half_angle <= 90 degrees, got {_format_number(value)}")
    return value


def _text(value: object) -> str:
    if not isinstance(value, str):
        raise _fail(f"expected a string, got {_describe(value)}")
    return value


def _list_of(length: int, what: str) -> Callable[[object], object]:
    """A before-validator: a list (or tuple) of exactly ``length`` items."""

    def check(value: object) -> object:
        if not isinstance(value, (list, tuple)):
            raise _fail(f"expected a list of {length} {what}, got {_describe(value)}")
        if len(value) != length:
            raise _fail(f"expected {length} {what}, got {len(value)}")
        return value

    return check


def _non_zero(value: list[float]) -> list[float]:
    if math.hypot(*value) == 0:
        raise _fail("expected a non-zero vector, got [0, 0, 0]")
    return well_scaled(value)


def _increasing(value: list[float]) -> list[float]:
    lo, hi = value
    if not lo < hi:
        raise _fail(
            f"expected [lo, hi] with lo < hi, got [{_format_number(lo)}, {_format_number(hi)}]"
        )
    return value


def _ordered(value: list[float]) -> list[float]:
    lo, hi = value
    if not lo <= hi:
        raise _fail(
            f"expected [lo, hi] with lo <= hi, got [{_format_number(lo)}, {_format_number(hi)}]"
        )
    return value


def _orientations(value: object) -> object:
    """One triple (constant orientation) or a list of triples (one per path point).

    Returns ``[[psi, theta, phi]]`` for a triple and ``[[...], [...], ...]`` plus a
    marker for a list, as ``{"one": triple}`` or ``{"many": list}``.
    """
    if not isinstance(value, (list, tuple)):
        raise _fail(
            "expected a list of 3 angles [psi, theta, phi], got"
            f" {_describe(value)} (or give one such list per path point)"
        )
    if value and all(isinstance(v, (list, tuple)) for v in value):
        out = []
        for i, item in enumerate(value):
            if len(item) != 3:
                raise _fail(f"point {i}: expected 3 angles [psi, theta, phi], got {len(item)}")
            out.append([_indexed_number(x, f"point {i}: ") for x in item])
        return {"many": out}
    if len(value) != 3:
        raise _fail(
            f"expected 3 angles [psi, theta, phi], got {len(value)}"
            " (or give one such list per path point)"
        )
    return {"one": [_indexed_number(x, "") for x in value]}


def _indexed_number(value: object, prefix: str) -> float:
    try:
        return _number(value)
    except PydanticCustomError as exc:
        raise _fail(prefix + str((exc.context or {}).get("message", exc))) from None


def _non_empty(what: str) -> Callable[[list[Any]], list[Any]]:
    def check(value: list[Any]) -> list[Any]:
        if not value:
            raise _fail(f"expected at least one {what}, got an empty list")
        return value

    return check


_EULER = re.compile(r"[xyz]{3}|[XYZ]{3}")


def _euler(value: str) -> str:
    # scipy's own check, without importing scipy: 3 axes, one case, no repeated neighbour.
    if not _EULER.fullmatch(value) or value[0] == value[1] or value[1] == value[2]:
        raise _fail(
            "expected 3 axes from x, y, z, all upper case (intrinsic) or all lower case"
            f" (extrinsic), no two consecutive equal, such as 'ZXZ'; got {_quote(value)}"
        )
    return value


def _frame(own: str, other: str) -> Callable[[object], str]:
    choices = ("radial", own)

    def check(value: object) -> str:
        if isinstance(value, str) and value in choices:
            return value
        hint = f" (the frame {other!r} is for {other} joints)" if value == other else ""
        raise _fail(f"expected one of 'radial', {own!r}{hint}, got {_describe(value)}")

    return check


def _interference(value: object) -> object:
    """``true`` means links of no thickness, ``false`` (or null) no check."""
    if value is True:
        return {}
    if value is False or value is None:
        return None
    if not isinstance(value, Mapping):
        raise _fail(f"expected true, false or {{link_diameter: d}}, got {_describe(value)}")
    return value


_Number = Annotated[float, BeforeValidator(_number)]
_Length = Annotated[_Number, AfterValidator(_non_negative)]
_Text = Annotated[str, BeforeValidator(_text)]
_Point = Annotated[list[_Number], BeforeValidator(_list_of(3, "coordinates [x, y, z]"))]
_Angles = Annotated[list[_Number], BeforeValidator(_list_of(3, "angles [psi, theta, phi]"))]
_Direction = Annotated[
    list[_Number], BeforeValidator(_list_of(3, "components [x, y, z]")), AfterValidator(_non_zero)
]
_Range = Annotated[
    list[_Number], BeforeValidator(_list_of(2, "numbers [lo, hi]")), AfterValidator(_increasing)
]
_Span = Annotated[
    list[_Number], BeforeValidator(_list_of(2, "numbers [lo, hi]")), AfterValidator(_ordered)
]


# ----------------------------------------------------------------------------
# The schema (private: the public objects are the dataclasses of problem.py)
# ----------------------------------------------------------------------------


class _Schema(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _ConeSchema(_Schema):
    axis: _Direction
    half_angle: Annotated[_Number, AfterValidator(_half_angle)]


class _JointSchema(_Schema):
    frame: str = "radial"  # each subclass says which frames it accepts
    pyramid: Annotated[list[_Direction], AfterValidator(_non_empty("face normal"))] | None = None
    cone: _ConeSchema | None = None

    @model_validator(mode="after")
    def _pyramid_or_cone(self) -> _JointSchema:
        if self.pyramid is None and self.cone is None:
            raise _fail("expected at least one of 'pyramid', 'cone', got neither")
        return self


class _BaseJointSchema(_JointSchema):
    frame: Annotated[str, BeforeValidator(_frame("base", "platform"))] = "radial"


class _PlatformJointSchema(_JointSchema):
    frame: Annotated[str, BeforeValidator(_frame("platform", "base"))] = "radial"


class _JointsSchema(_Schema):
    base: _BaseJointSchema | None = None
    platform: _PlatformJointSchema | None = None


class _LegSchema(_Schema):
    alpha: _Number
    beta: _Number
    rho_min: _Length
    rho_max: _Number
    base_joint: _BaseJointSchema | None = None
    platform_joint: _PlatformJointSchema | None = None

    @field_validator("rho_max")
    @classmethod
    def _above_rho_min(cls, value: float, info: ValidationInfo) -> float:
        rho_min = info.data.get("rho_min")
        if rho_min is not None and not value > rho_min:
            raise _fail(
                f"expected rho_max > rho_min = {_format_number(rho_min)},"
                f" got {_format_number(value)}"
            )
        return value


class _TrajectorySchema(_Schema):
    name: _Text = ""
    orientation: Annotated[Any, BeforeValidator(_orientations)] = {"one": [0.0, 0.0, 0.0]}
    path: Annotated[list[_Point], AfterValidator(_non_empty("point"))]

    @model_validator(mode="after")
    def _one_orientation_per_point(self) -> _TrajectorySchema:
        many = self.orientation.get("many")
        if many is not None and len(many) != len(self.path):
            raise PydanticCustomError(
                "hexdesign_at",
                "{message}",
                {
                    "message": f"expected one orientation per path point ({len(self.path)}),"
                    f" got {len(many)}",
                    "at": "orientation",
                },
            )
        return self


class _AxesSchema(_Schema):
    x: _Span = [0.0, 0.0]
    y: _Span = [0.0, 0.0]
    z: _Span = [0.0, 0.0]


def _rotation_span(value: _AxesSchema) -> _AxesSchema:
    for axis in ("x", "y", "z"):
        lo, hi = getattr(value, axis)
        if hi - lo > 360:
            raise _fail(f"{axis}: expected a range of at most 360 degrees, got {hi - lo:g}")
    return value


class _WorkspaceSchema(_Schema):
    name: _Text = ""
    centre: _Point
    orientation: _Angles = [0.0, 0.0, 0.0]
    translation: _AxesSchema = _AxesSchema()
    rotation: Annotated[_AxesSchema, AfterValidator(_rotation_span)] = _AxesSchema()
    pivot: _Point = [0.0, 0.0, 0.0]


def _trajectories(value: list[Any] | None, info: ValidationInfo) -> list[Any]:
    workspaces = (info.context or {}).get("workspaces")
    if value is None:  # absent
        if workspaces:
            return []
        raise PydanticCustomError("missing", "Field required")
    if not value and not workspaces:
        raise _fail("expected at least one trajectory, got an empty list (or give 'workspaces')")
    return value


class _InterferenceSchema(_Schema):
    link_diameter: _Length = 0.0


class _WindowSchema(_Schema):
    R1: _Range
    r1: _Range


class _ProblemSchema(_Schema):
    name: _Text = ""
    euler: Annotated[str, BeforeValidator(_text), AfterValidator(_euler)] = "ZXZ"
    legs: Annotated[list[_LegSchema], AfterValidator(_non_empty("leg"))]
    trajectories: Annotated[list[_TrajectorySchema] | None, AfterValidator(_trajectories)] = Field(
        default=None, validate_default=True
    )
    joints: _JointsSchema | None = None
    interference: Annotated[_InterferenceSchema | None, BeforeValidator(_interference)] = None
    window: _WindowSchema | None = None
    units: _Text | None = None
    workspaces: list[_WorkspaceSchema] = []


def _model_at(loc: Loc) -> type[BaseModel] | None:
    """The schema model that validates the mapping at ``loc``, if any."""
    annotation: Any = _ProblemSchema
    for part in loc:
        annotation = _unwrap(annotation)
        if isinstance(part, str):
            if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
                return None
            field = annotation.model_fields.get(part)
            if field is None:
                return None
            annotation = field.annotation
        elif get_origin(annotation) is list:
            annotation = get_args(annotation)[0]
        else:
            return None
    annotation = _unwrap(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def _unwrap(annotation: Any) -> Any:
    """Strip ``Annotated`` and ``X | None`` down to the type that validates."""
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation = get_args(annotation)[0]
        elif origin is Union or origin is types.UnionType:
            members = [a for a in get_args(annotation) if a is not type(None)]
            annotation = members[0]
        else:
            return annotation


# ----------------------------------------------------------------------------
# Pydantic errors -> one ProblemError
# ----------------------------------------------------------------------------


def _format_loc(loc: Sequence[str | int]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = _key_text(str(part))
            out += f".{text}" if out else text
    return out


def _valid_keys(loc: Loc) -> list[str]:
    model = _model_at(loc)
    return list(model.model_fields) if model is not None else []


def _message(error: Mapping[str, Any]) -> str:
    kind = error["type"]
    loc: Loc = tuple(error["loc"])
    got = _describe(error.get("input"))
    if kind in ("hexdesign", "hexdesign_at"):
        return str(error["ctx"]["message"])
    if kind == "missing":
        return f"missing required key {loc[-1]!r}"
    if kind == "extra_forbidden":
        keys = _valid_keys(loc[:-1])
        close = difflib.get_close_matches(str(loc[-1]), keys, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        return f"unknown key {_quote(str(loc[-1]))}{hint}; valid keys: {', '.join(keys)}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        keys = _valid_keys(loc)
        return f"expected a mapping with keys {', '.join(keys)}; got {got}"
    if kind == "list_type":
        return f"expected a list, got {got}"
    if kind == "invalid_key":
        return f"expected keys that are strings, got {got}"
    return f"{error['msg']}; got {got}"  # pragma: no cover - every kind we produce is above


def _raise_validation(exc: ValidationError, *, source: str, root: yaml.Node | None) -> None:
    candidates: list[tuple[bool, float, float, int, ProblemError]] = []
    for index, error in enumerate(exc.errors()):
        loc: Loc = tuple(error["loc"])
        if error["type"] == "hexdesign_at":  # a model's check about one of its keys
            loc = (*loc, error["ctx"]["at"])
        where, at, key = loc, loc, error["type"] == "extra_forbidden"
        if error["type"] == "invalid_key":
            # loc ends with the key, sometimes as a string: the input is the key itself
            where = loc[:-1]
            at, key = (*where, error["input"]), True
        line, column = _position(root, at, key=key)
        problem_error = ProblemError(
            _message(error), source=source, location=_format_loc(where), line=line, column=column
        )
        # A missing key goes last: next to a misspelt key, the "did you mean" says more.
        missing = error["type"] == "missing"
        candidates.append((missing, line or math.inf, column or math.inf, index, problem_error))
    candidates.sort(key=lambda c: c[:4])
    raise candidates[0][4] from None


# ----------------------------------------------------------------------------
# Schema -> frozen dataclasses
# ----------------------------------------------------------------------------


def _vec3(values: Sequence[float]) -> tuple[float, float, float]:
    x, y, z = values
    return (float(x), float(y), float(z))


def _joint_limit(schema: _JointSchema | None) -> JointLimit | None:
    if schema is None:
        return None
    frame = cast(Literal["radial", "base", "platform"], schema.frame)
    pyramid = None if schema.pyramid is None else tuple(_vec3(n) for n in schema.pyramid)
    cone = None
    if schema.cone is not None:
        cone = Cone(axis=_vec3(schema.cone.axis), half_angle=schema.cone.half_angle)
    return JointLimit(frame=frame, pyramid=pyramid, cone=cone)


def _build(schema: _ProblemSchema, source: str) -> Problem:
    # Validated by the schema: the objects do not check every number again.
    with trusted():
        return _build_trusted(schema, source)


def _build_trusted(schema: _ProblemSchema, source: str) -> Problem:
    joints = Joints()
    if schema.joints is not None:
        joints = Joints(
            base=_joint_limit(schema.joints.base), platform=_joint_limit(schema.joints.platform)
        )
    legs = []
    for leg in schema.legs:
        given = leg.model_fields_set
        legs.append(
            Leg(
                alpha=leg.alpha,
                beta=leg.beta,
                rho_min=leg.rho_min,
                rho_max=leg.rho_max,
                base_joint=_joint_limit(leg.base_joint) if "base_joint" in given else joints.base,
                platform_joint=(
                    _joint_limit(leg.platform_joint)
                    if "platform_joint" in given
                    else joints.platform
                ),
            )
        )
    trajectories = tuple(_trajectory(t) for t in schema.trajectories or ())
    workspaces = tuple(_workspace(w) for w in schema.workspaces)
    interference = None
    if schema.interference is not None:
        interference = Interference(link_diameter=schema.interference.link_diameter)
    window = None
    if schema.window is not None:
        window = Window(R1=_pair(schema.window.R1), r1=_pair(schema.window.r1))
    return Problem(
        legs=tuple(legs),
        trajectories=trajectories,
        euler=schema.euler,
        joints=joints,
        interference=interference,
        window=window,
        name=schema.name,
        source=source,
        units=schema.units or None,
        workspaces=workspaces,
    )


def _trajectory(t: _TrajectorySchema) -> Trajectory:
    path = tuple(_vec3(p) for p in t.path)
    many = t.orientation.get("many")
    if many is None:
        return Trajectory(path=path, orientation=_vec3(t.orientation["one"]), name=t.name)
    turns = tuple(_vec3(o) for o in many)
    return Trajectory(path=path, orientation=turns[0], name=t.name, turns=turns)


def _axes(
    axes: _AxesSchema,
) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    return (_pair(axes.x), _pair(axes.y), _pair(axes.z))


def _workspace(w: _WorkspaceSchema) -> Workspace:
    return Workspace(
        centre=_vec3(w.centre),
        translation=_axes(w.translation),
        rotation=_axes(w.rotation),
        orientation=_vec3(w.orientation),
        pivot=_vec3(w.pivot),
        name=w.name,
    )


def _pair(values: Sequence[float]) -> tuple[float, float]:
    lo, hi = values
    return (float(lo), float(hi))


def _validate(data: object, *, source: str, root: yaml.Node | None) -> Problem:
    if not isinstance(data, Mapping):
        line, column = _position(root, ())
        got = "an empty document" if data is None and root is None else _describe(data)
        raise ProblemError(
            f"expected a mapping at the top level, got {got}",
            source=source,
            line=line,
            column=column,
        )
    try:
        given = data.get("workspaces")
        context = {"workspaces": isinstance(given, (list, tuple)) and len(given) > 0}
        schema = _ProblemSchema.model_validate(data, context=context)
    except ValidationError as exc:
        _raise_validation(exc, source=source, root=root)
        raise  # pragma: no cover - _raise_validation always raises
    return _build(schema, source)


def parse_problem(data: Mapping[str, Any], *, source: str = "<mapping>") -> Problem:
    """Validate a problem given as a mapping (as read from YAML or JSON).

    Parameters
    ----------
    data
        The problem, in the form of ``docs/problem-format.md``. Vectors may be lists
        or tuples; numbers int or float (not bool, not str).
    source
        The name used in error messages and kept as ``Problem.source``.

    Returns
    -------
    Problem
        The validated, frozen problem; per-leg joint limits already resolved.

    Raises
    ------
    ProblemError
        On the first thing wrong, with its key path (no line numbers for mappings).

    Examples
    --------
    >>> data = {"legs": [{"alpha": 0, "beta": 0, "rho_min": 30, "rho_max": 30}],
    ...         "trajectories": [{"path": [[0, 0, 20]]}]}
    >>> parse_problem(data, source="robot")
    Traceback (most recent call last):
        ...
    hexdesign.model.errors.ProblemError: robot: legs[0].rho_max: expected rho_max > rho_min = 30, got 30
    """
    return _validate(data, source=source, root=None)


# ----------------------------------------------------------------------------
# YAML
# ----------------------------------------------------------------------------

_STR_TAG = "tag:yaml.org,2002:str"

_BaseLoader: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_BaseLoader):  # type: ignore[valid-type,misc]
    """The safe loader, with numbers as a person reads them (docs/problem-format.md).

    PyYAML follows YAML 1.1: ``020`` is octal (16), ``1:30`` is base 60 (90) and a float
    needs a dot and a signed exponent. Here integers are decimal (``020`` is 20;
    ``0x1F`` and ``0o17`` are hexadecimal and octal as written), ``1:30`` is text (and
    so refused where a number is expected), and JSON's ``1e-05`` and ``2E3`` are numbers.
    """


_INT_TAG = "tag:yaml.org,2002:int"
_FLOAT_TAG = "tag:yaml.org,2002:float"
_INT = re.compile(r"^[-+]?(?:[0-9][0-9_]*|0x[0-9a-fA-F_]+|0o[0-7_]+)$")
_FLOAT = re.compile(
    r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)[eE][-+]?[0-9]+
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)

_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in (_INT_TAG, _FLOAT_TAG)]
    for first, resolvers in _BaseLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(_INT_TAG, _INT, list("-+0123456789"))
_Loader.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list("-+0123456789."))


def _construct_int(loader: yaml.SafeLoader, node: yaml.Node) -> int:
    text = str(loader.construct_scalar(node)).replace("_", "")  # type: ignore[arg-type]
    sign, digits = (-1, text[1:]) if text[:1] == "-" else (1, text.lstrip("+"))
    try:
        if digits[:2] in ("0x", "0X"):
            return sign * int(digits[2:], 16)
        if digits[:2] in ("0o", "0O"):
            return sign * int(digits[2:], 8)
        return sign * int(digits, 10)  # "020" is twenty, as a person reads it
    except ValueError:
        raise yaml.constructor.ConstructorError(
            None, None, f"expected an integer, got {_quote(text)}", node.start_mark
        ) from None


def _construct_float(loader: yaml.SafeLoader, node: yaml.Node) -> float:
    text = str(loader.construct_scalar(node))  # type: ignore[arg-type]
    if ":" in text:  # an explicit !!float 1:30: base 60 is not read
        raise yaml.constructor.ConstructorError(
            None, None, f"expected a number, got {_quote(text)} (base-60 numbers are not read)",
            node.start_mark,
        )  # fmt: skip
    return float(yaml.constructor.SafeConstructor.construct_yaml_float(loader, node))  # type: ignore[arg-type]


_Loader.add_constructor(_INT_TAG, _construct_int)
_Loader.add_constructor(_FLOAT_TAG, _construct_float)


class _Dumper(yaml.SafeDumper):
    """The safe dumper with the loader's resolvers: text that would read as a number is quoted."""


_Dumper.yaml_implicit_resolvers = _Loader.yaml_implicit_resolvers


def _mark_position(mark: Any) -> tuple[int | None, int | None]:
    if mark is None:
        return None, None
    return mark.line + 1, mark.column + 1


def _yaml_error(exc: yaml.YAMLError, source: str, text: str) -> ProblemError:
    if isinstance(exc, yaml.MarkedYAMLError):
        problem, context = exc.problem or "", exc.context or ""
        if context and problem.startswith("but "):
            what = f"{context}, {problem}"
        elif context:
            what = f"{problem} ({context})"
        else:
            what = problem
        if len(what) > 200 or not what.isprintable():
            # PyYAML quotes the input (a tag, an anchor): keep the message one short line.
            what = repr(what if len(what) <= 200 else what[:197] + "...")[1:-1]
        line, column = _mark_position(exc.problem_mark or exc.context_mark)
        if "maximum nesting depth" in what:
            # Recent PyYAML refuses deep nesting itself: say it as our own limit does.
            return ProblemError(
                f"expected lists and mappings nested at most {MAX_DEPTH} deep, got deeper",
                source=source,
                line=line,
                column=column,
            )
        if line is not None and column is not None and _char_at(text, line, column) == "\t":
            what += "; it is a tab, and YAML indents with spaces"
        return ProblemError(f"invalid YAML: {what}", source=source, line=line, column=column)
    if isinstance(exc, yaml.reader.ReaderError):
        before = text[: exc.position]
        line = before.count("\n") + 1
        column = exc.position - (before.rfind("\n") + 1) + 1
        return ProblemError(
            f"invalid YAML: {exc.reason}, got character #x{exc.character:04x}",
            source=source,
            line=line,
            column=column,
        )
    return ProblemError(f"invalid YAML: {exc}", source=source)  # pragma: no cover


def _char_at(text: str, line: int, column: int) -> str:
    lines = text.split("\n", line)
    if len(lines) < line or column > len(lines[line - 1]):
        return ""
    return lines[line - 1][column - 1]


def _scan(text: str, source: str) -> None:
    """Refuse alias bombs, recursive aliases, deep nesting and huge documents before
    building nodes.

    The check runs on the event stream, so it costs no memory. Anchors and aliases
    (and merge keys, ``<<: *base``) are read, and counted as expanded: every alias
    adds the values and the depth of what it names, so a few lines that expand to a
    billion values are refused here, before anything is built.
    """
    depth = nodes = 0
    # Per anchor: its expanded size and depth. Per open collection: its anchor, the
    # count of values when it opened, the depth below it.
    sizes: dict[str, tuple[int, int]] = {}
    stack: list[list[Any]] = []

    def where(event: Any) -> dict[str, Any]:
        line, column = _mark_position(event.start_mark)
        return {"source": source, "line": line, "column": column}

    def child(sub_depth: int) -> None:
        if stack:
            stack[-1][2] = max(stack[-1][2], sub_depth + 1)

    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, yaml.AliasEvent):
            if any(entry[0] == event.anchor for entry in stack):
                raise ProblemError(
                    f"expected an alias to a finished value, got *{_key_text(str(event.anchor))}"
                    " inside the value it names (a recursive alias)",
                    **where(event),
                )
            size, sub = sizes.get(str(event.anchor), (0, 0))  # undefined: the composer says so
            nodes += size
            child(sub)
            if nodes > MAX_NODES:
                raise ProblemError(
                    f"expected at most {MAX_NODES:,} YAML values with aliases expanded, got more"
                    " (an alias bomb?)",
                    **where(event),
                )
            if depth + sub > MAX_DEPTH:
                raise ProblemError(
                    f"expected lists and mappings nested at most {MAX_DEPTH} deep with aliases"
                    " expanded, got deeper",
                    **where(event),
                )
            continue
        if isinstance(event, yaml.ScalarEvent):
            child(0)
            if event.anchor is not None:
                sizes[event.anchor] = (1, 0)
        elif isinstance(event, yaml.CollectionStartEvent):
            stack.append([event.anchor, nodes, 0])
        elif isinstance(event, yaml.CollectionEndEvent):
            anchor, start, sub = stack.pop()
            child(sub)
            if anchor is not None:
                sizes[anchor] = (nodes - start, sub)
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                line, column = _mark_position(event.start_mark)
                raise ProblemError(
                    f"expected lists and mappings nested at most {MAX_DEPTH} deep, got deeper",
                    source=source,
                    line=line,
                    column=column,
                )
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1
        if isinstance(event, yaml.ScalarEvent) and event.implicit[0] and len(event.value) > 100:
            digits = event.value.lstrip("+-").replace("_", "")
            if digits.isdigit():
                # int() refuses more than 4300 digits; say what is wrong, and where
                line, column = _mark_position(event.start_mark)
                raise ProblemError(
                    "expected a number of magnitude at most 1e12,"
                    f" got an integer of {len(digits)} digits",
                    source=source,
                    line=line,
                    column=column,
                )
        if isinstance(event, (yaml.ScalarEvent, yaml.CollectionStartEvent)):
            nodes += 1
            if nodes > MAX_NODES:
                line, column = _mark_position(event.start_mark)
                raise ProblemError(
                    f"expected at most {MAX_NODES:,} YAML values, got more",
                    source=source,
                    line=line,
                    column=column,
                )


def _check_duplicates(node: yaml.Node, loc: Loc, source: str) -> None:
    if isinstance(node, yaml.MappingNode):
        seen: dict[tuple[str, str], yaml.Node] = {}
        for key, value in node.value:
            child = loc
            if isinstance(key, yaml.ScalarNode):
                ident = (key.tag, key.value)
                if ident in seen:
                    first = seen[ident].start_mark.line + 1
                    line, column = _mark_position(key.start_mark)
                    raise ProblemError(
                        f"expected each key once, got {_quote(key.value)} again"
                        f" (first given on line {first})",
                        source=source,
                        location=_format_loc((*loc, key.value)),
                        line=line,
                        column=column,
                    )
                seen[ident] = key
                child = (*loc, key.value)
            _check_duplicates(value, child, source)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _check_duplicates(item, (*loc, index), source)


def _untab_json(text: str) -> str:
    """Turn tabs outside quoted strings into spaces, in flow (JSON-like) documents only.

    PyYAML refuses tabs as whitespace, so JSON indented with tabs would fail; in a
    document that starts with ``{`` or ``[`` they are only separators. Line and
    column numbers are unchanged.
    """
    if "\t" not in text or not text.lstrip(" \t\r\n\ufeff").startswith(("{", "[")):
        return text
    out = list(text)
    quote = ""
    previous = "\n"
    i = 0
    while i < len(text):
        char = text[i]
        if not quote:
            if char == "\t":
                out[i] = " "
            elif char in "\"'":
                quote = char
            elif char == "#" and previous in " \t\r\n":
                end = text.find("\n", i)
                if end < 0:
                    break
                i, char = end, "\n"
        elif quote == '"' and char == "\\":
            i += 1
        elif char == quote:
            quote = ""
        previous = char
        i += 1
    return "".join(out)


def _parse_yaml(text: str, source: str) -> tuple[yaml.Node | None, object]:
    """The composed node tree (for line numbers) and the data it constructs."""
    text = _untab_json(text)
    try:
        _scan(text, source)
        loader = _Loader(text)
        try:
            root = loader.get_single_node()
            if root is None:
                return None, None
            _check_duplicates(root, (), source)
            data = loader.construct_document(root)
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, source, text) from None
    except ProblemError:
        raise
    except ValueError as exc:  # pragma: no cover - _scan refuses the cases we know of
        raise ProblemError(f"invalid YAML value: {exc}", source=source) from None
    return root, data


def _children(node: yaml.Node, part: object, *, key: bool) -> yaml.Node | None:
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            if isinstance(key_node, yaml.ScalarNode) and _key_matches(key_node, part):
                return cast(yaml.Node, key_node if key else value_node)
        return None
    if isinstance(node, yaml.SequenceNode) and type(part) is int:
        if 0 <= part < len(node.value):
            return cast(yaml.Node, node.value[part])
    return None


def _key_matches(key_node: yaml.ScalarNode, part: object) -> bool:
    if isinstance(part, str):
        return bool(key_node.tag == _STR_TAG and key_node.value == part)
    # a non-string key (pydantic's invalid_key): compare the constructed values
    if key_node.tag == _STR_TAG:
        return False
    try:
        value = yaml.constructor.SafeConstructor().construct_object(key_node)
    except (yaml.YAMLError, ValueError):  # pragma: no cover - it was constructed once already
        return False
    return bool(value == part and type(value) is type(part))


def _position(
    root: yaml.Node | None, loc: Sequence[object], *, key: bool = False
) -> tuple[int | None, int | None]:
    """Line and column (1-based) of the node at ``loc``, or of its nearest existing parent.

    With ``key``, the last step gives the key rather than its value.
    """
    if root is None:
        return None, None
    node = root
    for i, part in enumerate(loc):
        child = _children(node, part, key=key and i == len(loc) - 1)
        if child is None:
            break
        node = child
    return _mark_position(node.start_mark)


# ----------------------------------------------------------------------------
# Files
# ----------------------------------------------------------------------------


def _read_text(path: str, source: str, what: str = "problem file") -> str:
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ProblemError(f"expected a {what}, got no such file", source=source) from None
    except OSError as exc:
        raise ProblemError(f"cannot read the file: {exc.strerror}", source=source) from None
    if stat.S_ISDIR(info.st_mode):
        raise ProblemError(f"expected a {what}, got a directory", source=source)
    limit = f"{MAX_FILE_BYTES // 2**20} MiB"
    if info.st_size > MAX_FILE_BYTES:
        raise ProblemError(
            f"expected a file of at most {limit}, got {info.st_size / 2**20:.1f} MiB",
            source=source,
        )
    try:
        with open(path, "rb") as stream:
            # bounded even when st_size lies (pipes, /dev/zero)
            raw = stream.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ProblemError(f"cannot read the file: {exc.strerror}", source=source) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ProblemError(f"expected a file of at most {limit}, got more", source=source)
    return _decode(raw, source)


def _decode(raw: bytes, source: str) -> str:
    def position(offset: int) -> tuple[int, int]:
        line = raw.count(b"\n", 0, offset) + 1
        return line, offset - (raw.rfind(b"\n", 0, offset) + 1) + 1

    nul = raw.find(b"\0")
    if nul >= 0:
        line, column = position(nul)
        raise ProblemError(
            f"expected a UTF-8 text file, got binary data (a NUL byte at offset {nul})",
            source=source,
            line=line,
            column=column,
        )
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line, column = position(exc.start)
        raise ProblemError(
            f"expected a UTF-8 text file, got the byte 0x{raw[exc.start]:02x}"
            f" at offset {exc.start}",
            source=source,
            line=line,
            column=column,
        ) from None


def read_yaml_file(
    path: str | os.PathLike[str], *, what: str = "problem file"
) -> tuple[yaml.Node | None, object]:
    """Read a YAML (or JSON) file as problem files are read: the node tree and its data.

    The rules of :func:`load_problem` (size, UTF-8 with or without a byte-order mark,
    anchors within a bound, numbers as a person reads them, each key once), for
    other files of the project (study files). ``what`` names the file in messages.
    Positions in the tree are found with :func:`yaml_position`.

    Raises
    ------
    ProblemError
        With the file, line and column of the first thing wrong.
    """
    source = os.fsdecode(os.fspath(path))
    return _parse_yaml(_read_text(source, source, what), source)


def yaml_position(
    root: yaml.Node | None, loc: Sequence[object], *, key: bool = False
) -> tuple[int | None, int | None]:
    """Line and column (1-based) of the value at key path ``loc`` in a tree of
    :func:`read_yaml_file`, or of its nearest existing parent (its key with ``key``)."""
    return _position(root, loc, key=key)


def load_problem(path: str | os.PathLike[str]) -> Problem:
    """Read and validate a problem file (YAML, or JSON).

    Parameters
    ----------
    path
        The file. At most :data:`MAX_FILE_BYTES` (16 MiB), UTF-8, one YAML document
        without anchors or aliases, at most :data:`MAX_NODES` values nested at most
        :data:`MAX_DEPTH` deep.

    Returns
    -------
    Problem
        The validated, frozen problem, with ``source`` set to ``path``.

    Raises
    ------
    ProblemError
        On the first thing wrong: ``file:line:col: key.path: expected ..., got ...``.
    """
    source = os.fsdecode(os.fspath(path))
    return _load_text(_read_text(source, source), source)


def load_problem_stream(stream: BinaryIO, *, source: str = "<stdin>") -> Problem:
    """Read and validate a problem from a binary stream (standard input for ``-``).

    The same rules as :func:`load_problem`; at most :data:`MAX_FILE_BYTES` are read,
    and errors name ``source``.
    """
    try:
        raw = stream.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ProblemError(f"cannot read: {exc.strerror or exc}", source=source) from None
    if len(raw) > MAX_FILE_BYTES:
        limit = f"{MAX_FILE_BYTES // 2**20} MiB"
        raise ProblemError(f"expected at most {limit}, got more", source=source)
    return _load_text(_decode(raw, source), source)


def _load_text(text: str, source: str) -> Problem:
    root, data = _parse_yaml(text, source)
    return _validate(data, source=source, root=root)


# ----------------------------------------------------------------------------
# Writing back
# ----------------------------------------------------------------------------


def _joint_to_dict(limit: JointLimit) -> dict[str, Any]:
    out: dict[str, Any] = {"frame": limit.frame}
    if limit.pyramid is not None:
        out["pyramid"] = [[float(c) for c in n] for n in limit.pyramid]
    if limit.cone is not None:
        out["cone"] = {
            "axis": [float(c) for c in limit.cone.axis],
            "half_angle": float(limit.cone.half_angle),
        }
    return out


def _workspace_to_dict(w: Workspace) -> dict[str, Any]:
    out: dict[str, Any] = {"name": w.name} if w.name else {}
    out["centre"] = [float(c) for c in w.centre]
    out["orientation"] = [float(a) for a in w.orientation]
    axes = ("x", "y", "z")
    out["translation"] = {
        a: [float(lo), float(hi)] for a, (lo, hi) in zip(axes, w.translation, strict=False)
    }
    out["rotation"] = {
        a: [float(lo), float(hi)] for a, (lo, hi) in zip(axes, w.rotation, strict=False)
    }
    out["pivot"] = [float(c) for c in w.pivot]
    return out


def problem_to_dict(problem: Problem) -> dict[str, Any]:
    """The normalised mapping of a problem: plain dicts, lists, floats and strings.

    ``parse_problem(problem_to_dict(p))`` equals ``p`` but for ``source``. Keys at
    their "absent" default are left out (``joints``, ``interference``, ``window``,
    empty names); a leg gets ``base_joint`` / ``platform_joint`` only where its limit
    differs from the global one (``None`` then written as null).

    Examples
    --------
    >>> p = example_problem("merlet-trajectory0")
    >>> d = problem_to_dict(p)
    >>> sorted(d)
    ['euler', 'legs', 'name', 'trajectories']
    >>> d["legs"][0]
    {'alpha': 35.0, 'beta': 85.0, 'rho_min': 30.0, 'rho_max': 40.0}
    """
    out: dict[str, Any] = {}
    if problem.name:
        out["name"] = problem.name
    if problem.units:
        out["units"] = problem.units
    out["euler"] = problem.euler
    joints = problem.joints
    legs = []
    for leg in problem.legs:
        entry: dict[str, Any] = {
            "alpha": float(leg.alpha),
            "beta": float(leg.beta),
            "rho_min": float(leg.rho_min),
            "rho_max": float(leg.rho_max),
        }
        for key, limit, default in (
            ("base_joint", leg.base_joint, joints.base),
            ("platform_joint", leg.platform_joint, joints.platform),
        ):
            if limit != default:
                entry[key] = None if limit is None else _joint_to_dict(limit)
        legs.append(entry)
    out["legs"] = legs
    trajectories = []
    for trajectory in problem.trajectories:
        item: dict[str, Any] = {}
        if trajectory.name:
            item["name"] = trajectory.name
        if trajectory.turns:
            item["orientation"] = [[float(a) for a in o] for o in trajectory.turns]
        else:
            item["orientation"] = [float(a) for a in trajectory.orientation]
        item["path"] = [[float(c) for c in point] for point in trajectory.path]
        trajectories.append(item)
    out["trajectories"] = trajectories
    if problem.workspaces:
        out["workspaces"] = [_workspace_to_dict(w) for w in problem.workspaces]
    if joints.base is not None or joints.platform is not None:
        out["joints"] = {
            key: _joint_to_dict(limit)
            for key, limit in (("base", joints.base), ("platform", joints.platform))
            if limit is not None
        }
    if problem.interference is not None:
        out["interference"] = {"link_diameter": float(problem.interference.link_diameter)}
    if problem.window is not None:
        out["window"] = {
            "R1": [float(v) for v in problem.window.R1],
            "r1": [float(v) for v in problem.window.r1],
        }
    return out


def dump_problem(problem: Problem) -> str:
    """The problem as YAML text that :func:`load_problem` reads back unchanged (but ``source``).

    Written from :func:`problem_to_dict`, with the loader's own rules for numbers: a
    name that would read as a number is quoted, floats keep every digit.

    >>> p = example_problem("demo")
    >>> _load_text(dump_problem(p), p.source) == p
    True
    """
    header = "# hexdesign problem file (docs/problem-format.md)\n"
    body = yaml.dump(
        problem_to_dict(problem),
        Dumper=_Dumper,
        sort_keys=False,
        allow_unicode=True,
        default_flow_style=None,
        width=100,
    )
    return header + body


# ----------------------------------------------------------------------------
# Packaged examples
# ----------------------------------------------------------------------------


def _example_files() -> Iterator[Any]:
    folder = resources.files(_EXAMPLES_PACKAGE) / _EXAMPLES_DIR
    for entry in folder.iterdir():
        if entry.name.endswith(".yaml") and entry.is_file():
            yield entry


def example_names() -> list[str]:
    """Names of the packaged example problems, sorted.

    >>> {"merlet-both", "merlet-trajectory0", "merlet-trajectory2"} <= set(example_names())
    True
    """
    return sorted(entry.name.removesuffix(".yaml") for entry in _example_files())


def example_problem(name: str) -> Problem:
    """A packaged example problem, by name (see :func:`example_names`).

    Its ``source`` is ``"hexdesign:examples/<name>.yaml"``.

    >>> example_problem("merlet-trajectory2").trajectories[0].orientation
    (0.0, 20.0, 0.0)
    """
    names = example_names()
    if name not in names:
        raise ProblemError(
            f"expected one of {', '.join(names)}, got {_quote(name)}",
            source="hexdesign examples",
        )
    entry = resources.files(_EXAMPLES_PACKAGE) / _EXAMPLES_DIR / f"{name}.yaml"
    source = f"hexdesign:{_EXAMPLES_DIR}/{name}.yaml"
    return _load_text(_decode(entry.read_bytes(), source), source)
