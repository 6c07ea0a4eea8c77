"""The problem model: frozen dataclasses (:mod:`~hexdesign.model.problem`), the loading
and validation of problem files (:mod:`~hexdesign.model.loading`, pydantic at the
boundary) and the exceptions (:mod:`~hexdesign.model.errors`).

The lowest floor of the package: it imports nothing else of hexdesign.
"""
