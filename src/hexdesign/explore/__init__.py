"""The design explorer: a local web page where the allowable region follows your hands.

``hexdesign explore [PROBLEM]`` starts it (see ``docs/explore.md``). The package is a
thin server over the library (:mod:`hexdesign.explore.compute` turns requests into
the same public calls as the command line; :mod:`hexdesign.explore.server` serves
them and the static page) and needs the optional extra ``hexdesign[explore]``
(Starlette and uvicorn). Importing this package imports neither.
"""

from __future__ import annotations

__all__ = ["EXTRA_HINT", "missing_dependencies"]

#: How to install what the explorer needs, for error messages.
EXTRA_HINT = "pip install 'hexdesign[explore]'"


def missing_dependencies() -> list[str]:
    """The explorer's optional dependencies that are not installed (empty when all are).

    >>> isinstance(missing_dependencies(), list)
    True
    """
    from importlib.util import find_spec

    return [name for name in ("starlette", "uvicorn") if find_spec(name) is None]
