"""Checks shared by the problem file's schema and the problem objects built from Python.

A problem read from a file (:mod:`hexdesign.model.loading`) and one built from the
dataclasses of :mod:`hexdesign.model.problem` are refused with the same messages:
both call these functions. They raise :class:`Invalid` with the message only; the
caller adds where (a file, line and key path, or the field of an object).
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar

__all__ = [
    "MAX_MAGNITUDE",
    "SEXAGESIMAL",
    "TINY_COMPONENT",
    "Invalid",
    "describe",
    "format_number",
    "is_trusted",
    "key_text",
    "number",
    "quote",
    "trusted",
    "well_scaled",
]

MAX_MAGNITUDE = 1e12
"""Largest absolute value of any number in a problem."""
MAX_MAGNITUDE_TEXT = "1e12"


#: Base 60 as YAML 1.1 reads it (``1:30`` is 90 there): refused, never read as a number.
SEXAGESIMAL = re.compile(r"^[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?$")


class Invalid(ValueError):
    """A value that a problem cannot hold; the message reads "expected ..., got ..."."""


_TRUSTED: ContextVar[bool] = ContextVar("hexdesign_trusted", default=False)


@contextmanager
def trusted() -> Iterator[None]:
    """Within this block, problem objects skip their checks: the loader has made them.

    The loader validates a whole file once (with lines and columns); building the
    frozen objects from it does not check every number a second time.
    """
    token = _TRUSTED.set(True)
    try:
        yield
    finally:
        _TRUSTED.reset(token)


def is_trusted() -> bool:
    """Whether the objects being built were validated already (see :func:`trusted`)."""
    return _TRUSTED.get()


def describe(value: object) -> str:
    """A short description of an input value, for "got ..." (never its full repr)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, numbers.Integral):
        number = int(value)
        if abs(number) < 10**15:
            return f"integer {number}"
        digits = int(number.bit_length() * math.log10(2)) + 1
        return f"an integer of about {digits} digits"
    if isinstance(value, numbers.Real):
        return f"number {format_number(float(value))}"
    if isinstance(value, str):
        return f"string {quote(value)}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        n = len(value)
        return "an empty list" if n == 0 else f"a list of {n} item{'s' if n != 1 else ''}"
    return f"a value of type {type(value).__name__}"


def quote(text: str, limit: int = 40) -> str:
    """``text`` quoted for a message: its repr (control characters escaped), cut past ``limit``."""
    return repr(text if len(text) <= limit else text[: limit - 3] + "...")


def key_text(key: str) -> str:
    """A key as shown in a key path: as written, or quoted when it could garble the message.

    A file's keys are the user's text: a newline, a terminal escape or ten thousand
    characters in an unknown key must not reach the screen as they are.
    """
    if len(key) <= 40 and key.isprintable() and not any(c in key for c in " .[]'\""):
        return key
    return quote(key)


def format_number(value: float) -> str:
    """The shortest text that reads back as ``value`` (as written in the file): 40, 1e13."""
    text = repr(float(value)).removesuffix(".0")
    return re.sub(r"e([+-])0*(\d)", lambda m: f"e{m[1].strip('+')}{m[2]}", text)


def number(value: object) -> float:
    """Accept int and float (not bool, not str), finite and of sane magnitude."""
    if isinstance(value, str) and SEXAGESIMAL.match(value):
        raise Invalid(
            f"expected a number, got {describe(value)}: base-60 numbers are not read"
            " (YAML 1.1 would make 1:30 ninety); write it in decimal, such as 1.5"
        )
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise Invalid(f"expected a number, got {describe(value)}")
    if isinstance(value, numbers.Integral):
        if abs(int(value)) > MAX_MAGNITUDE:
            raise Invalid(
                f"expected a number of magnitude at most {MAX_MAGNITUDE_TEXT}, got {describe(value)}"
            )
        return float(value)
    number = float(value)
    if not math.isfinite(number):
        raise Invalid(f"expected a finite number, got {format_number(number)}")
    if abs(number) > MAX_MAGNITUDE:
        raise Invalid(
            f"expected a number of magnitude at most {MAX_MAGNITUDE_TEXT}, got {format_number(number)}"
        )
    return number


#: Directions whose largest component is below this are rescaled (:func:`well_scaled`).
TINY_COMPONENT = 1e-100


def well_scaled(value: Sequence[float]) -> list[float]:
    """A non-zero direction, multiplied by a power of two when its components are tiny.

    Only the direction of a cone axis or a face normal matters; components of 1e-200
    would underflow when squared (a norm of 0, then NaN). Multiplying by a power of
    two is exact, so the direction is kept to the last bit.

    >>> well_scaled([1e-200, 0.0, -1e-200])
    [0.7654505172902097, 0.0, -0.7654505172902097]
    >>> well_scaled([0.0, 0.0, 2.0])
    [0.0, 0.0, 2.0]
    """
    big = max(abs(float(c)) for c in value)
    if big == 0.0 or big >= TINY_COMPONENT:
        return [float(c) for c in value]
    exponent = math.frexp(big)[1]
    return [math.ldexp(float(c), -exponent) for c in value]
