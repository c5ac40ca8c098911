"""Sweep rows streamed to disk as points finish, in files that are consistent whenever the sweep stops.

Each row carries ``point`` (its index in the sweep) first, so rows may arrive in any order and a later
``--resume`` knows what is done (``done``: the indices found, an int64 array). Rows arrive as columns
(a dict ``name -> array or list``, one entry per row; the shape of :func:`frictionfmu.sweep.scenario_batch`'s
results). Two formats:

- **CSV** (small sweeps): one line per row, appended and flushed per finished batch; a line cut short by
  a killed client is dropped on resume. Floats are written with ``repr`` (read back bit for bit).
- **Parquet** (large sweeps, through pyarrow): a folder ``<name>.parquet/`` of part files of at most
  ``rows_per_part`` rows, each written to a temporary name and renamed when complete, so the folder is
  always a valid Parquet dataset (``pyarrow.dataset``, ``pandas.read_parquet`` read it as one table).
  Memory: one part's rows (20000 by default, a few MB), as Arrow columns.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

POINT = "point"
Columns = dict[str, Any]  # column name -> array or list, one entry per row


def _column(cols: Columns, name: str, n: int) -> list[Any]:
    c = cols.get(name)
    if c is None:
        return [""] * n
    return c.tolist() if isinstance(c, np.ndarray) else list(c)


def _cell(v: Any) -> Any:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    return v


class CsvRows:
    """Rows appended to a CSV file with the header ``point, columns...``."""

    def __init__(self, path: Path, columns: list[str], resume: bool) -> None:
        self.path, self.columns = Path(path), [POINT, *columns]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.done = self._recover() if resume and self.path.exists() else np.zeros(0, dtype=np.int64)
        if not len(self.done):
            with open(self.path, "w", newline="") as f:
                csv.writer(f).writerow(self.columns)
        self._f = open(self.path, "a", newline="")  # closed by close()
        self._w = csv.writer(self._f)

    def _recover(self) -> np.ndarray:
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
            return np.unique(np.array([int(r[POINT]) for r in csv.DictReader(f)], dtype=np.int64))

    def write(self, cols: Columns) -> None:
        n = len(cols[POINT])
        for row in zip(*(_column(cols, c, n) for c in self.columns), strict=True):
            self._w.writerow([_cell(v) for v in row])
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
        done = []
        for p in parts:
            names = pq.read_schema(p).names
            if names != self.columns:
                raise ValueError(f"{p}: columns {names} differ from this sweep's {self.columns}: "
                                 f"it is not a partial result of this sweep (run without --resume)")
            done.append(pq.read_table(p, columns=[POINT]).column(POINT).to_numpy())
        self.done = np.unique(np.concatenate(done)) if done else np.zeros(0, dtype=np.int64)
        self._next = 1 + max((int(p.stem.split("-")[1]) for p in parts), default=-1)
        self._buf: list[Any] = []  # pyarrow record batches not yet in a part
        self._buffered = 0

    def write(self, cols: Columns) -> None:
        n = len(cols[POINT])
        arrays = [self._pa.array(cols[c] if c in cols else [""] * n, type=f.type)
                  for c, f in zip(self.columns, self.schema, strict=True)]
        self._buf.append(self._pa.RecordBatch.from_arrays(arrays, schema=self.schema))
        self._buffered += n
        while self._buffered >= self.rows_per_part:
            table = self._pa.Table.from_batches(self._buf, schema=self.schema)
            self._write_part(table.slice(0, self.rows_per_part))
            rest = table.slice(self.rows_per_part)
            self._buf, self._buffered = rest.to_batches(), rest.num_rows

    def flush(self) -> None:
        if self._buffered:
            self._write_part(self._pa.Table.from_batches(self._buf, schema=self.schema))
        self._buf, self._buffered = [], 0

    def _write_part(self, table: Any) -> None:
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
