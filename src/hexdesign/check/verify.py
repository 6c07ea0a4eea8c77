"""The public verification calls: :func:`check_design` and :func:`check_designs`.

Each kind's checker registers itself in :data:`hexdesign.check.core.CHECKERS` when
its module is imported; this module imports them all, then runs the chosen ones
over chunks of designs.
"""

from __future__ import annotations

from collections.abc import Iterable

from numpy.typing import ArrayLike

# The kinds register themselves when imported (order: the registry's order).
from hexdesign.check import lengths  # noqa: F401  # isort: skip
from hexdesign.check import joints  # noqa: F401  # isort: skip
from hexdesign.check import interference  # noqa: F401  # isort: skip
from hexdesign.check import singularity as singularity_kind  # noqa: F401  # isort: skip
from hexdesign.check.core import (
    CHECKERS,
    CHUNK_ELEMENTS,
    Context,
    Verdict,
    as_designs,
    build_verdicts,
    resolve_kinds,
    segment_table,
)
from hexdesign.model.problem import Problem

__all__ = ["check_design", "check_designs", "check_kinds"]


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
    per_chunk = max(1, CHUNK_ELEMENTS // max(1, table.n_segments * table.n_legs))
    verdicts: list[Verdict] = []
    for start in range(0, len(pairs), per_chunk):
        chunk = pairs[start : start + per_chunk]
        context = Context(problem, table, chunk[:, 0].copy(), chunk[:, 1].copy())
        batches = [CHECKERS[kind](context) for kind in chosen]
        verdicts.extend(build_verdicts(chunk, batches, table.names, chosen))
    return verdicts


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
