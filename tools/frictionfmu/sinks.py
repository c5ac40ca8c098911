"""Sweep rows streamed to disk as points finish, in files that are consistent whenever the sweep stops.

Each row carries ``point`` (its index in the sweep) first, so rows may arrive in any order and a later
``--resume`` knows what is done. Two formats:

- **CSV** (small sweeps): one line per row, appended and flushed per finished batch; a line cut short by
  a killed client is dropped on resume. Floats are written with ``repr`` (read back bit for bit).
- **Parquet** (large sweeps, through pyarrow): a folder ``<name>.parquet/`` of part files of at most
  ``rows_per_part`` rows, each written to a temporary name and renamed when complete, so the folder is
  always a valid Parquet dataset (``pyarrow.dataset``, ``pandas.read_parquet`` read it as one table).
  Memory: one part's rows (20000 by default, a few MB).
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any

POINT = "point"


def _cell(v: Any) -> Any:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    return v


class CsvRows:
    """Rows appended to a CSV file with the header ``point, columns...``."""

    def __init__(self, path: Path, columns: list[str], resume: bool) -> None:
        self.path, self.columns = Path(path), [POINT, *columns]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.done: set[int] = self._recover() if resume and self.path.exists() else set()
        if not self.done:
            with open(self.path, "w", newline="") as f:
                csv.writer(f).writerow(self.columns)
        self._f = open(self.path, "a", newline="")  # closed by close()
        self._w = csv.writer(self._f)

    def _recover(self) -> set[int]:
        """The points already in the file; a trailing line without its newline (cut short) is removed."""
        data = self.path.read_bytes()
        header = data.split(b"\n", 1)[0].decode().strip().split(",")
        if header != self.columns:
            raise ValueError(f"{self.path}: columns {header} differ from this sweep's {self.columns}: "
                             f"it is not a partial result of this sweep (run without --resume)")
        end = data.rfind(b"\n") + 1
        if end < len(data):
            with open(self.path, "r+b") as f:
                f.truncate(end)
        with open(self.path, newline="") as f:
            return {int(r[POINT]) for r in csv.DictReader(f)}

    def write(self, rows: list[dict[str, Any]]) -> None:
        for r in rows:
            self._w.writerow([_cell(r.get(c, "")) for c in self.columns])
        self._f.flush()

    def close(self) -> None:
        self._f.close()


class ParquetRows:
    """Rows as a folder of Parquet part files (see the module docstring)."""

    def __init__(self, folder: Path, columns: list[str], text_columns: set[str], resume: bool,
                 rows_per_part: int = 20_000) -> None:
        import pyarrow as pa  # lazy: heavy optional (pyarrow), only large sweeps need it
        import pyarrow.parquet as pq  # lazy: as above

        self.folder, self.columns = Path(folder), [POINT, *columns]
        self._pa, self._pq = pa, pq
        self.schema = pa.schema([(POINT, pa.int64())] + [
            (c, pa.string() if c in text_columns else pa.float64()) for c in columns])
        self.rows_per_part = rows_per_part
        self.folder.mkdir(parents=True, exist_ok=True)
        parts = sorted(self.folder.glob("part-*.parquet"))
        for p in self.folder.glob("*.tmp"):
            p.unlink()
        if not resume:
            for p in parts:
                p.unlink()
            parts = []
        self.done: set[int] = set()
        for p in parts:
            t = pq.read_table(p)
            if t.schema.names != self.columns:
                raise ValueError(f"{p}: columns {t.schema.names} differ from this sweep's {self.columns}: "
                                 f"it is not a partial result of this sweep (run without --resume)")
            self.done.update(t.column(POINT).to_pylist())
        self._next = 1 + max((int(p.stem.split("-")[1]) for p in parts), default=-1)
        self._buf: list[dict[str, Any]] = []

    def write(self, rows: list[dict[str, Any]]) -> None:
        self._buf.extend(rows)
        while len(self._buf) >= self.rows_per_part:
            self._write_part(self._buf[: self.rows_per_part])
            self._buf = self._buf[self.rows_per_part:]

    def flush(self) -> None:
        if self._buf:
            self._write_part(self._buf)
            self._buf = []

    def _write_part(self, rows: list[dict[str, Any]]) -> None:
        cols = {c: [r.get(c) for r in rows] for c in self.columns}
        table = self._pa.table(cols, schema=self.schema)
        final = self.folder / f"part-{self._next:06d}.parquet"
        tmp = final.with_suffix(".tmp")
        self._pq.write_table(table, tmp)
        os.replace(tmp, final)
        self._next += 1

    def close(self) -> None:
        self.flush()


def read_parquet_rows(folder: Path) -> Any:
    """Every part of a :class:`ParquetRows` folder as one ``pyarrow.Table``, sorted by ``point``."""
    import pyarrow.dataset as ds  # lazy: heavy optional (pyarrow)

    return ds.dataset(str(folder), format="parquet").to_table().sort_by(POINT)


def parquet_row_count(folder: Path) -> int:
    """How many rows the parts of a :class:`ParquetRows` folder hold (from their metadata, reading no data)."""
    import pyarrow.dataset as ds  # lazy: heavy optional (pyarrow)

    return int(ds.dataset(str(folder), format="parquet").count_rows())
