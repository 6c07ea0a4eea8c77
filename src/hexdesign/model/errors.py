"""The exception hierarchy of hexdesign.

The library raises; only :mod:`hexdesign.cli` prints and exits.
"""

from __future__ import annotations

__all__ = ["HexdesignError", "ProblemError", "ProblemTooLargeError"]


class HexdesignError(Exception):
    """Base class of every error hexdesign raises on purpose."""


class ProblemError(HexdesignError, ValueError):
    """A problem file (or problem mapping) is malformed.

    Parameters
    ----------
    message
        What is wrong, in the form "expected ..., got ...".
    source
        The file name, or ``"<mapping>"`` for an in-memory problem.
    location
        The key path, for example ``"legs[2].rho_max"``; empty for the whole file.
    line
        1-based line number in the file, when known.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str = "<mapping>",
        location: str = "",
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.source = source
        self.location = location
        self.line = line
        self.column = column
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.source
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        if self.location:
            where += f": {self.location}"
        return f"{where}: {self.message}"


class ProblemTooLargeError(HexdesignError, ValueError):
    """A problem would need more memory or time than the stated limit."""
