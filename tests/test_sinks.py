"""Streamed sweep files: Parquet parts are complete or absent whenever a sweep stops, and resume reads
back exactly the rows written (bit for bit), CSV drops a line cut short."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from frictionfmu.sinks import CsvRows, ParquetRows, parquet_row_count, read_parquet_rows


def _rows(lo: int, hi: int) -> list[dict]:
    return [{"point": i, "k": i / 7.0, "m": math.nan if i % 5 == 0 else math.sin(i) * 1e-300,
             "error": "ValueError: k" if i % 5 == 0 else ""} for i in range(lo, hi)]


def _columns(lo: int, hi: int) -> dict:
    """The rows ``lo..hi-1`` as the columns a sweep hands its sink (numpy arrays, the errors as a list)."""
    rows = _rows(lo, hi)
    return {"point": np.arange(lo, hi), "k": np.array([r["k"] for r in rows]),
            "m": np.array([r["m"] for r in rows]), "error": [r["error"] for r in rows]}


def test_parquet_parts_survive_an_interruption_and_resume_reads_them_back_bit_for_bit(tmp_path: Path) -> None:
    folder = tmp_path / "sweep.parquet"
    s = ParquetRows(folder, ["k", "m", "error"], {"error"}, resume=False, rows_per_part=10)
    s.write(_columns(0, 25))  # two parts of 10 written, 5 rows buffered
    assert sorted(p.name for p in folder.iterdir()) == ["part-000000.parquet", "part-000001.parquet"]
    (folder / "part-000002.tmp").write_bytes(b"half a file")  # a part being written when the client died
    # ... the process dies here: the buffered rows 20..24 are lost, never half-written
    r = ParquetRows(folder, ["k", "m", "error"], {"error"}, resume=True, rows_per_part=10)
    assert r.done.tolist() == list(range(20)) and not list(folder.glob("*.tmp"))
    r.write(_columns(20, 27))
    r.write(_columns(27, 33))
    r.close()
    assert parquet_row_count(folder) == 33
    got = read_parquet_rows(folder).to_pylist()
    want = _rows(0, 33)
    assert [g["point"] for g in got] == list(range(33))
    for g, w in zip(got, want, strict=True):
        assert g["k"] == w["k"] and g["error"] == w["error"]
        assert (math.isnan(g["m"]) and math.isnan(w["m"])) or g["m"] == w["m"]
    with pytest.raises(ValueError, match="not a partial result of this sweep"):
        ParquetRows(folder, ["k", "other", "error"], {"error"}, resume=True)


def test_csv_resume_drops_a_line_cut_short_and_keeps_whole_rows(tmp_path: Path) -> None:
    path = tmp_path / "sweep.csv"
    s = CsvRows(path, ["k", "m", "error"], resume=False)
    s.write(_columns(0, 4))
    s.close()
    with open(path, "a") as f:
        f.write("4,0.57")
    r = CsvRows(path, ["k", "m", "error"], resume=True)
    assert r.done.tolist() == [0, 1, 2, 3]
    r.close()
    assert path.read_text().endswith("\n") and path.read_text().count("\n") == 5
