"""The study table on disk: Parquet and CSV, appended as variants end, resumable.

Layout of an output folder ``DIR``:

``DIR/study.json``
    The study's fingerprint, size and columns: a rerun into ``DIR`` must be the
    same study (else :class:`ResultsMismatchError`, before anything is written).
``DIR/parts/part-*.parquet``
    Rows of finished variants while the study runs, one file per flush (at most
    every second, and at the end or on an interruption), each written to a
    temporary name and renamed, so that a file is whole or absent.
``DIR/results.csv``
    Every finished row, appended (and flushed) as each result arrives; rewritten
    sorted by ``variant`` when the study is complete, and rewritten from the
    Parquet rows when a study resumes (so that it never holds a duplicate or a
    half-written line).
``DIR/results.parquet``
    The whole table, sorted by ``variant``, written when the study is complete
    (the parts are then removed).

The Parquet rows are the truth: a resumed study skips the variants they hold; a
row appended to the CSV but not yet flushed to Parquet when the process was
killed is computed again (and written once).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import time
import uuid
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import hexdesign

__all__ = ["ResultStore", "ResultsMismatchError", "to_frame"]

FLUSH_SECONDS = 1.0
"""Parquet parts are written at most this often (and at the end)."""


class ResultsMismatchError(hexdesign.HexdesignError):
    """The output folder holds the results of another study."""


def _arrow_schema(columns: Sequence[tuple[str, str]]) -> Any:
    import pyarrow as pa

    kinds = {"int": pa.int64(), "float": pa.float64(), "str": pa.string(), "bool": pa.bool_()}
    return pa.schema([(name, kinds[kind]) for name, kind in columns])


def to_frame(rows: Iterable[dict[str, Any]], columns: Sequence[tuple[str, str]]) -> Any:
    """A pandas DataFrame of ``rows``, sorted by ``variant``, one dtype per column kind."""
    import pyarrow as pa

    table = pa.Table.from_pylist(list(rows), schema=_arrow_schema(columns))
    frame = table.to_pandas()
    return frame.sort_values("variant", kind="stable").reset_index(drop=True)


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("" if math.isnan(value) else str(value))
    return str(value)


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    with open(tmp, "wb") as stream:
        stream.write(data)
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, path)


class ResultStore:
    """The table of one study in one folder (see the module notes).

    Parameters
    ----------
    out
        The folder (created by :meth:`open`).
    fingerprint, size, columns
        Of the study (:meth:`hexdesign.studies.Study.fingerprint`, its number of
        variants, :func:`hexdesign.studies.evaluate.columns`).
    name
        For ``study.json``.
    """

    def __init__(
        self,
        out: str | os.PathLike[str],
        *,
        fingerprint: str,
        size: int,
        columns: Sequence[tuple[str, str]],
        name: str = "",
    ) -> None:
        self.out = Path(out)
        self.fingerprint = fingerprint
        self.size = size
        self.columns = list(columns)
        self.name = name
        self._buffer: list[dict[str, Any]] = []
        self._last_flush = time.monotonic()
        self._csv: io.TextIOWrapper | None = None
        self._csv_writer: Any = None

    # ------------------------------------------------------------------ paths

    @property
    def meta_path(self) -> Path:
        return self.out / "study.json"

    @property
    def parts_dir(self) -> Path:
        return self.out / "parts"

    @property
    def csv_path(self) -> Path:
        return self.out / "results.csv"

    @property
    def parquet_path(self) -> Path:
        return self.out / "results.parquet"

    # ------------------------------------------------------------------ reading

    def check(self) -> None:
        """Refuse a folder that holds another study's results (nothing is written)."""
        if self.out.exists() and not self.out.is_dir():
            raise ResultsMismatchError(f"{self.out}: exists and is not a directory")
        if not self.meta_path.exists():
            if self.parquet_path.exists() or self.parts_dir.exists():
                raise ResultsMismatchError(
                    f"{self.out}: holds study results without study.json; use another folder"
                )
            return
        try:
            meta = json.loads(self.meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ResultsMismatchError(f"{self.meta_path}: cannot read it: {exc}") from None
        if meta.get("fingerprint") != self.fingerprint:
            raise ResultsMismatchError(
                f"{self.out}: holds the results of another study ({meta.get('source', '?')},"
                f" fingerprint {meta.get('fingerprint')}, this one {self.fingerprint});"
                " use another --out folder or remove it"
            )

    def table(self) -> Any:
        """The rows already stored (Parquet) as a pyarrow Table: each variant once, sorted."""
        import numpy as np
        import pyarrow as pa
        import pyarrow.parquet as pq

        files = []
        if self.parquet_path.exists():
            files.append(self.parquet_path)
        if self.parts_dir.is_dir():
            files += sorted(self.parts_dir.glob("part-*.parquet"))
        schema = _arrow_schema(self.columns)
        if not files:
            return schema.empty_table()
        table = pa.concat_tables([pq.read_table(file, schema=schema) for file in files])
        ids = table.column("variant").to_numpy()
        _, first = np.unique(ids, return_index=True)  # sorted ids, first occurrence of each
        return table.take(pa.array(first))

    def existing_ids(self) -> set[int]:
        """The variants already stored."""
        return {int(v) for v in self.table().column("variant").to_pylist()}

    def frame(self) -> Any:
        """The stored table as a pandas DataFrame (as :func:`to_frame` makes it)."""
        return self.table().to_pandas().reset_index(drop=True)

    def complete(self) -> bool:
        """True when ``results.parquet`` holds every variant."""
        if not self.meta_path.exists():
            return False
        meta = json.loads(self.meta_path.read_text(encoding="utf-8"))
        return bool(meta.get("complete"))

    # ------------------------------------------------------------------ writing

    def open(self, *, source: str = "") -> None:
        """Create the folder, ``study.json``, and the CSV of the rows already stored."""
        self.out.mkdir(parents=True, exist_ok=True)
        self._write_meta(source=source, complete=False)
        self._write_csv(self.table())
        self._csv = open(self.csv_path, "a", encoding="utf-8", newline="")
        self._csv_writer = csv.writer(self._csv)
        self._source = source

    def _write_meta(self, *, source: str, complete: bool) -> None:
        meta = {
            "fingerprint": self.fingerprint,
            "name": self.name,
            "source": source,
            "variants": self.size,
            "columns": [{"name": n, "kind": k} for n, k in self.columns],
            "complete": complete,
            "hexdesign": hexdesign.__version__,
        }
        _atomic_write(self.meta_path, (json.dumps(meta, indent=2) + "\n").encode())

    def _write_csv(self, table: Any) -> None:
        """Write ``table`` (pyarrow) as the CSV, batch by batch, to a temporary name, renamed."""
        tmp = self.csv_path.with_name(f".{self.csv_path.name}.{uuid.uuid4().hex}.tmp")
        names = [name for name, _ in self.columns]
        with open(tmp, "w", encoding="utf-8", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(names)
            for batch in table.to_batches(max_chunksize=65536):
                for row in batch.to_pylist():
                    writer.writerow([_cell(row[name]) for name in names])
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, self.csv_path)

    def add(self, rows: Sequence[dict[str, Any]]) -> None:
        """Store finished rows: appended to the CSV now, to Parquet at the next flush."""
        assert self._csv_writer is not None and self._csv is not None, "open() first"
        for row in rows:
            self._csv_writer.writerow([_cell(row[name]) for name, _ in self.columns])
        self._csv.flush()
        self._buffer.extend(rows)
        if time.monotonic() - self._last_flush >= FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as one Parquet part (whole or absent)."""
        self._last_flush = time.monotonic()
        if not self._buffer:
            return
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.parts_dir.mkdir(exist_ok=True)
        table = pa.Table.from_pylist(self._buffer, schema=_arrow_schema(self.columns))
        name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        _atomic_write(self.parts_dir / name, sink.getvalue().to_pybytes())
        self._buffer = []

    def close(self) -> None:
        """Flush and close the CSV (after an interruption too)."""
        self.flush()
        if self._csv is not None:
            self._csv.close()
            self._csv = None
            self._csv_writer = None

    def finish(self) -> Any:
        """Consolidate: the sorted ``results.parquet`` and ``results.csv``; returns the DataFrame."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.close()
        table = self.table()
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        _atomic_write(self.parquet_path, sink.getvalue().to_pybytes())
        self._write_csv(table)
        if self.parts_dir.is_dir():
            for part in self.parts_dir.glob("part-*.parquet"):
                part.unlink()
            self.parts_dir.rmdir()
        self._write_meta(source=getattr(self, "_source", ""), complete=table.num_rows == self.size)
        return table.to_pandas().reset_index(drop=True)
