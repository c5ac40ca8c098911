"""Result files: CSV of recorded arrays, CSV (and Parquet when pyarrow is installed) of sweep tables.

Numbers are written with 17 significant digits so that a file read back gives the same doubles.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np


def write_array_csv(res: np.ndarray, path: Path) -> Path:
    """A structured array (``time`` and ``instance.variable`` fields) as CSV with a header row."""
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(res.dtype.names or ())
    data = np.column_stack([np.asarray(res[n], dtype=float) for n in names]) if len(res) else np.zeros((0, 0))
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    return path


def read_array_csv(path: Path) -> np.ndarray:
    """Read back a file of :func:`write_array_csv` as a structured array."""
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    out = np.zeros(data.shape[0], dtype=[(n, "f8") for n in names])
    for i, n in enumerate(names):
        out[n] = data[:, i]
    return out


def _cell(v: Any) -> Any:
    if isinstance(v, float):  # numpy floats too (a float subclass, whose repr is "np.float64(...)")
        return repr(float(v)) if math.isfinite(v) else str(float(v))
    return v


def write_rows(rows: list[dict[str, Any]], columns: list[str], path: Path) -> list[Path]:
    """Rows of a table as ``path`` (CSV) and, if pyarrow imports, ``path.with_suffix('.parquet')``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([_cell(r.get(c, "")) for c in columns])
    files = [path]
    try:  # lazy: pyarrow is a heavy optional dependency (the Parquet copy), ~0.3 s to import
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return files
    table = pa.table({c: [r.get(c) for r in rows] for c in columns})
    pq.write_table(table, path.with_suffix(".parquet"))
    files.append(path.with_suffix(".parquet"))
    return files


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Read back a CSV of :func:`write_rows`; numbers become floats, the rest stay strings."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        d: dict[str, Any] = {}
        for k, v in r.items():
            try:
                d[k] = float(v) if k != "error" else v
            except ValueError:
                d[k] = v
        out.append(d)
    return out
