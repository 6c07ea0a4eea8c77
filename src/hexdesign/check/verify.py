"""The public verification calls: :func:`check_design` and :func:`check_designs`.

Each kind's checker registers itself in :data:`hexdesign.check.core.CHECKERS` when
its module is imported; this module imports them all, then runs the chosen ones
over chunks of designs.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

# The kinds register themselves when imported (order: the registry's order).
from hexdesign.check import lengths  # noqa: F401  # isort: skip
from hexdesign.check import joints  # noqa: F401  # isort: skip
from hexdesign.check import interference  # noqa: F401  # isort: skip
from hexdesign.check import singularity as singularity_kind  # noqa: F401  # isort: skip
from hexdesign.check.core import (
    CHECKERS,
    CHUNK_ELEMENTS,
    Context,
    SegmentTable,
    Verdict,
    as_designs,
    build_verdicts,
    resolve_kinds,
    segment_table,
)
from hexdesign.model.problem import Problem

__all__ = ["DesignTable", "check_design", "check_designs", "check_kinds", "check_table"]


def check_design(
    problem: Problem, R1: float, r1: float, *, kinds: Iterable[str] | None = None
) -> Verdict:
    """Verify one design exactly along every trajectory segment.

    Parameters
    ----------
    problem
        The robot and its trajectories.
    R1, r1
        Base and platform radii, in the problem's length unit.
    kinds
        The constraint kinds to check; by default those the problem asks for.

    Returns
    -------
    Verdict
        Falsy if any constraint fails somewhere; see :meth:`Verdict.reasons`.
    """
    return check_designs(problem, [(R1, r1)], kinds=kinds)[0]


def check_designs(
    problem: Problem, designs: ArrayLike, *, kinds: Iterable[str] | None = None
) -> list[Verdict]:
    """Verify many designs at once, vectorised over designs, legs and segments.

    Parameters
    ----------
    problem
        The robot and its trajectories.
    designs
        Array-like of shape (n, 2): rows ``(R1, r1)``. Empty in, empty out.
    kinds
        The constraint kinds to check; all implemented ones by default.

    Returns
    -------
    list of Verdict
        One per row, in order; each equals ``check_design(problem, R1, r1)``.

    Raises
    ------
    ValueError
        If ``designs`` is not (n, 2) and finite, or a kind is unknown.
    """
    chosen = resolve_kinds(kinds, problem)
    pairs = as_designs(designs)
    if len(pairs) == 0:
        return []
    if problem.turns:  # workspaces or reorienting paths: certified branch and bound
        from hexdesign.check.motions import check_turning

        return check_turning(problem, pairs, chosen, lambda p, d, k: check_designs(p, d, kinds=k))
    table = segment_table(problem)
    verdicts: list[Verdict] = []
    for chunk in _chunks(pairs, table):
        context = Context(problem, table, chunk[:, 0].copy(), chunk[:, 1].copy())
        batches = [CHECKERS[kind](context) for kind in chosen]
        verdicts.extend(build_verdicts(chunk, batches, table.names, chosen))
    return verdicts


def _chunks(pairs: NDArray[np.float64], table: SegmentTable) -> Iterator[NDArray[np.float64]]:
    """Rows of ``pairs`` in pieces whose checker arrays stay cache-sized."""
    per_chunk = max(1, CHUNK_ELEMENTS // max(1, table.n_segments * table.n_legs))
    for start in range(0, len(pairs), per_chunk):
        yield pairs[start : start + per_chunk]


@dataclass(frozen=True)
class DesignTable:
    """The verdicts of many designs as arrays, without their items (:func:`check_table`).

    Attributes
    ----------
    R1, r1
        The designs, (n,) each, in the problem's length unit.
    valid
        (n,) bool: ``bool(check_design(problem, R1[i], r1[i]))``.
    margin
        (n,): the verdict's :attr:`~hexdesign.check.core.Verdict.margin` (each kind in
        its own unit; ``inf`` when no constraint is checked).
    kinds
        The constraint kinds that were checked.
    """

    R1: NDArray[np.float64]
    r1: NDArray[np.float64]
    valid: NDArray[np.bool_]
    margin: NDArray[np.float64]
    kinds: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.R1)


def check_table(
    problem: Problem, designs: ArrayLike, *, kinds: Iterable[str] | None = None
) -> DesignTable:
    """Verify many designs as :func:`check_designs` does, returning arrays, not verdicts.

    For bulk use (a million designs): the designs are checked in cache-sized chunks
    and only the validity and the worst margin of each is kept, so the memory is
    that of the input plus a few arrays of length n (no per-design objects).

    Parameters
    ----------
    problem
        The robot and its trajectories.
    designs
        Array-like of shape (n, 2): rows ``(R1, r1)``, of any length. Empty in, empty out.
    kinds
        The constraint kinds to check; by default those the problem asks for.

    Returns
    -------
    DesignTable
        ``valid[i]`` and ``margin[i]`` equal ``bool(v)`` and ``v.margin`` of
        ``v = check_design(problem, *designs[i])``.

    Raises
    ------
    ValueError
        If ``designs`` is not (n, 2) and finite, or a kind is unknown.

    Examples
    --------
    >>> from hexdesign.model.loading import example_problem
    >>> t = check_table(example_problem("demo"), [(37.5, 9.4), (5.0, 60.0)])
    >>> t.valid.tolist() == [bool(check_design(example_problem("demo"), 37.5, 9.4)), False]
    True
    """
    chosen = resolve_kinds(kinds, problem)
    pairs = as_designs(designs)
    n = len(pairs)
    valid = np.ones(n, bool)
    margin = np.full(n, np.inf)
    if n:
        table = segment_table(problem)
        start = 0
        for chunk in _chunks(pairs, table):
            part = slice(start, start + len(chunk))
            context = Context(problem, table, chunk[:, 0].copy(), chunk[:, 1].copy())
            for kind in chosen:
                batch = CHECKERS[kind](context)
                if batch.value.shape[1] == 0:
                    continue
                limit = np.broadcast_to(batch.limit, batch.value.shape)
                upper = np.array([b == "upper" for b in batch.bound], dtype=bool)
                m = np.where(upper, limit - batch.value, batch.value - limit)
                valid[part] &= np.all(m >= 0.0, axis=1)
                margin[part] = np.minimum(margin[part], m.min(axis=1))
            start += len(chunk)
    return DesignTable(pairs[:, 0].copy(), pairs[:, 1].copy(), valid, margin, chosen)


def check_kinds(singularity: bool, problem: Problem | None = None) -> tuple[str, ...] | None:
    """The ``kinds`` for :func:`hexdesign.check.check_designs` from a ``--singularity`` flag.

    None (the default kinds) when False; the default kinds (those ``problem`` asks
    for, or every registered one without a problem) plus ``"singularity"`` when True.

    >>> check_kinds(False) is None
    True
    >>> check_kinds(True)[-1]
    'singularity'
    """
    if not singularity:
        return None
    return (*resolve_kinds(None, problem), "singularity")
