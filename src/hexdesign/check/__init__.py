"""Exact verification of given designs, written from the 3-D geometry alone.

Independent of :mod:`hexdesign.regions` and :mod:`hexdesign.sets`, so that the
regions and the checks can judge each other. One module per check kind, mirroring
:mod:`hexdesign.constraints`: ``lengths``, ``joints``, ``interference`` and the
opt-in ``singularity``; they share the small public core in
:mod:`hexdesign.check.core` (the segment table, the :class:`~hexdesign.check.core.Context`
a checker gets, the :class:`~hexdesign.check.core.Batch` it returns, and
:func:`~hexdesign.check.core.register`). :mod:`hexdesign.check.verify` runs them.

>>> import hexdesign
>>> verdict = hexdesign.check_design(hexdesign.example_problem("demo"), 37.5, 9.4)
>>> isinstance(bool(verdict), bool)
True
"""

from hexdesign.check.core import CheckItem, Verdict, Where, verdicts_to_table
from hexdesign.check.verify import (
    DesignTable,
    check_design,
    check_designs,
    check_kinds,
    check_table,
)

__all__ = [
    "CheckItem",
    "DesignTable",
    "Verdict",
    "Where",
    "check_design",
    "check_designs",
    "check_kinds",
    "check_table",
    "verdicts_to_table",
]
