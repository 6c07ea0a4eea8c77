"""Parameter paths: addressing numbers of a problem mapping.

A path names numeric fields of a problem *mapping* (the form of
:func:`hexdesign.problem_to_dict` and of the problem file), with keys separated
by dots and list items in brackets:

* ``legs[2].alpha``: the third leg's ``alpha`` (list indices are **0-based**, as
  in the problem file's error messages; ``-1`` is the last item);
* ``legs[*].rho_max``: every leg's ``rho_max`` (``*`` is every item of the list);
* ``joints.platform.cone.half_angle``: a key path through mappings;
* ``trajectories[*].path[*][2]``: the z coordinate of every path point;
* ``workspaces[0].rotation.x``: any mapping or list the problem holds.

The machinery knows nothing of the problem format: it walks mappings and lists,
so that a path works for every field the format has or will have.

>>> data = {"legs": [{"alpha": 35.0}, {"alpha": 145.0}], "t": [{"p": [[0, 0, 20], [1, 1, 21]]}]}
>>> path = parse_path("legs[*].alpha")
>>> format_path(path)
'legs[*].alpha'
>>> [format_path(loc) for loc in locations(data, path)]
['legs[0].alpha', 'legs[1].alpha']
>>> set_value(data, parse_path("t[0].p[*][2]"), 5.0, shift=True)
>>> data["t"][0]["p"]
[[0, 0, 25.0], [1, 1, 26.0]]
>>> parse_path("legs[two].alpha")
Traceback (most recent call last):
    ...
ValueError: expected a path such as legs[*].rho_max or joints.platform.cone.half_angle, got 'legs[two].alpha' (bad at character 5)
"""

from __future__ import annotations

import numbers
import re
from collections.abc import Iterator, Mapping, MutableMapping, MutableSequence, Sequence
from typing import Any

__all__ = ["ANY", "PathError", "Step", "format_path", "locations", "parse_path", "set_value"]


class _Any:
    """The ``[*]`` step: every item of a list."""

    def __repr__(self) -> str:
        return "ANY"

    def __reduce__(self) -> str:
        return "ANY"


#: The wildcard step ``[*]``.
ANY = _Any()

#: One step of a path: a mapping key, a list index, or :data:`ANY`.
Step = str | int | _Any

_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_INDEX = re.compile(r"\[(\*|-?[0-9]+)\]")


class PathError(LookupError):
    """A path does not lead to a number of the mapping; the message says where it stops."""


def parse_path(text: str) -> tuple[Step, ...]:
    """The steps of a path such as ``legs[*].rho_max``.

    Parameters
    ----------
    text
        Keys (letters, digits and underscores, not starting with a digit) joined by
        dots, each followed by any number of ``[i]`` (an integer, 0-based; negative
        counts from the end) or ``[*]``.

    Returns
    -------
    tuple
        Keys as ``str``, indices as ``int``, wildcards as :data:`ANY`.

    Raises
    ------
    ValueError
        When ``text`` is not such a path.
    """
    steps: list[Step] = []
    pos = 0
    expect_key = True
    while pos < len(text):
        if expect_key:
            match = _KEY.match(text, pos)
            if match is None:
                break
            steps.append(match.group())
            pos = match.end()
            expect_key = False
            continue
        match = _INDEX.match(text, pos)
        if match is not None:
            value = match.group(1)
            steps.append(ANY if value == "*" else int(value))
            pos = match.end()
        elif text[pos] == "." and pos + 1 < len(text):
            pos += 1
            expect_key = True
        else:
            break
    if pos != len(text) or expect_key or not steps:
        raise ValueError(
            "expected a path such as legs[*].rho_max or joints.platform.cone.half_angle,"
            f" got {text!r} (bad at character {pos + 1})"
        )
    return tuple(steps)


def format_path(steps: Sequence[Step]) -> str:
    """The text of a path (the inverse of :func:`parse_path`)."""
    out = ""
    for step in steps:
        if isinstance(step, str):
            out += f".{step}" if out else step
        elif step is ANY:
            out += "[*]"
        else:
            out += f"[{step}]"
    return out


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def locations(data: Any, steps: Sequence[Step]) -> list[tuple[Step, ...]]:
    """Every concrete location (no wildcard, non-negative indices) that ``steps`` names.

    Raises
    ------
    PathError
        When a key or an item is missing, a wildcard meets an empty list or a
        non-list, or a location holds something other than a number.
    """
    out = list(_walk(data, tuple(steps), ()))
    return out


def _walk(node: Any, steps: tuple[Step, ...], done: tuple[Step, ...]) -> Iterator[tuple[Step, ...]]:
    if not steps:
        if not _is_number(node):
            raise PathError(f"{format_path(done)}: expected a number, got {_kind(node)}")
        yield done
        return
    step, rest = steps[0], steps[1:]
    where = format_path(done) or "the problem"
    if isinstance(step, str):
        if not isinstance(node, Mapping):
            raise PathError(f"{where}: expected a mapping with key {step!r}, got {_kind(node)}")
        if step not in node:
            keys = ", ".join(sorted(str(k) for k in node)) or "none"
            raise PathError(f"{where}: no key {step!r} (keys: {keys})")
        yield from _walk(node[step], rest, (*done, step))
        return
    if not isinstance(node, list | tuple):
        raise PathError(f"{where}: expected a list, got {_kind(node)}")
    if step is ANY:
        if not node:
            raise PathError(f"{where}: expected a non-empty list for [*], got an empty list")
        for i, item in enumerate(node):
            yield from _walk(item, rest, (*done, i))
        return
    assert isinstance(step, int)
    n = len(node)
    if not -n <= step < n:
        raise PathError(f"{where}: no item [{step}] (the list has {n} item{'s' * (n != 1)})")
    i = step % n
    yield from _walk(node[i], rest, (*done, i))


def _kind(node: object) -> str:
    if node is None:
        return "null"
    if isinstance(node, Mapping):
        return "a mapping"
    if isinstance(node, list | tuple):
        return f"a list of {len(node)} items"
    if isinstance(node, bool):
        return f"boolean {str(node).lower()}"
    if isinstance(node, str):
        return f"string {node!r}"
    return f"a {type(node).__name__}"


def set_value(data: Any, steps: Sequence[Step], value: float, *, shift: bool = False) -> None:
    """Set (or, with ``shift``, add ``value`` to) every number that ``steps`` names, in place.

    Raises
    ------
    PathError
        As :func:`locations`; nothing is changed then.
    """
    for loc in locations(data, steps):
        parent: Any = data
        for step in loc[:-1]:
            parent = parent[step]
        last = loc[-1]
        if not isinstance(parent, MutableMapping | MutableSequence):
            raise PathError(f"{format_path(loc)}: its container cannot be changed (a tuple)")
        parent[last] = float(parent[last]) + float(value) if shift else float(value)  # type: ignore[index]
