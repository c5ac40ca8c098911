"""A scenario's ``[sweep]`` into ``results/<name>/``, streamed to disk as points finish.

Small sweeps (at most :data:`CSV_MAX_POINTS` = 10000 points): ``sweep.csv``, rewritten in the points' order when
the sweep completes, with ``sweep.parquet``, ``sweep_map.png`` and ``sweep.json``. Large sweeps: a Parquet
folder ``sweep.parquet/`` (part files, :class:`frictionfmu.sinks.ParquetRows`) and ``sweep.json``; memory
stays bounded (no row list, no map). Every point has a row (``point`` is its index); a failed run keeps its
parameters, NaN metrics and its error text. Interrupted (Ctrl-C), the files hold every row finished so far;
``resume = True`` runs only the missing points.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .plots import sweep_map
from .scenario import Scenario, ScenarioError
from .sinks import CsvRows, ParquetRows, parquet_row_count, read_parquet_rows
from .sweep import stream_scenario_columns
from .tables import read_rows, write_rows


@dataclass
class SweepOutcome:
    """The summary of one sweep (the content of its ``sweep.json``)."""

    scenario: str
    mode: str
    points: int
    failed: int
    parameters: list[str]
    metrics: list[str]
    files: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)  # the first few distinct error texts
    elapsed_s: float = 0.0
    engine: str = "fmpy"
    ranges: dict[str, list[float]] = field(default_factory=dict)  # metric -> [min, max] over successful runs
    resumed: int = 0  # points found done in the files of an interrupted run


CSV_MAX_POINTS = 10_000


class _Totals:
    """Counts, the first distinct errors and each metric's range, updated as rows stream by."""

    def __init__(self, metrics: list[str]) -> None:
        self.metrics, self.rows, self.failed = metrics, 0, 0
        self.errors: dict[str, None] = {}
        self.ranges: dict[str, list[float]] = {}

    def add(self, cols: dict[str, Any]) -> None:
        """Count a batch of rows given as columns (``error`` and each metric)."""
        errors = list(cols["error"])
        self.rows += len(errors)
        ok = np.array([not e for e in errors], dtype=bool)
        self.failed += int(len(errors) - ok.sum())
        for e in errors:
            if e and len(self.errors) < 5:
                self.errors[e] = None
        for m in self.metrics:
            v = np.asarray(cols[m], dtype=float)[ok]
            v = v[np.isfinite(v)]
            if len(v):
                lo, hi = float(v.min()), float(v.max())
                lo_hi = self.ranges.setdefault(m, [lo, hi])
                lo_hi[0], lo_hi[1] = min(lo_hi[0], lo), max(lo_hi[1], hi)


def sweep_to_dir(sc: Scenario, out_root: Path, fmi_version: int | None = None,
                 scheduler: str | None = None, workers: int | None = None,
                 progress: bool = True, engine: str = "fmpy", resume: bool = False,
                 points_per_task: int | None = None) -> tuple[SweepOutcome, list[dict[str, Any]]]:
    """Run ``sc``'s sweep, streaming its rows to disk; returns the summary and (small sweeps) the rows."""

    spec = sc.sweep_spec
    if spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    t0 = time.perf_counter()
    out = Path(out_root) / sc.name
    out.mkdir(parents=True, exist_ok=True)
    params = [p.ref for p in spec.parameters]
    metrics = [m.name for m in spec.metrics]
    n = spec.size()
    small = n <= CSV_MAX_POINTS
    sink: Any = (CsvRows(out / "sweep.csv", [*params, *metrics, "error"], resume) if small else
                 ParquetRows(out / "sweep.parquet", [*params, *metrics, "error"], {"error"}, resume))
    totals = _Totals(metrics)
    resumed = len(sink.done)
    if resume and resumed:
        totals.add(_done_rows(sink, small, metrics))

    def write(cols: dict[str, Any]) -> None:
        sink.write(cols)
        totals.add(cols)

    try:
        stream_scenario_columns(sc, write, fmi_version=fmi_version, scheduler=scheduler, workers=workers,
                              engine=engine, done=sink.done, points_per_task=points_per_task, progress=progress)
    finally:
        sink.close()  # an interrupted sweep leaves every finished row on disk
    rows: list[dict[str, Any]] = []
    if small:
        rows = sorted(read_rows(out / "sweep.csv"), key=lambda r: r["point"])
        for r in rows:
            r["point"] = int(r["point"])
        files = write_rows(rows, ["point", *params, *metrics, "error"], out / "sweep.csv")
        shape = tuple(len(p.values) for p in spec.parameters) if spec.mode == "grid" else None
        title = f"{sc.name}: {spec.mode} sweep, {len(rows)} runs"
        files.append(sweep_map(rows, params, metrics, title, out / "sweep_map.png", grid_shape=shape))
    else:
        files = [out / "sweep.parquet"]
        got = parquet_row_count(out / "sweep.parquet")
        if got != n:
            raise RuntimeError(f"{out / 'sweep.parquet'}: {got} rows for {n} points")
    so = SweepOutcome(scenario=sc.name, mode=spec.mode, points=totals.rows, failed=totals.failed,
                      parameters=params, metrics=metrics, files=[f.name for f in files],
                      errors=list(totals.errors), elapsed_s=round(time.perf_counter() - t0, 3), engine=engine,
                      ranges=totals.ranges, resumed=resumed)
    (out / "sweep.json").write_text(json.dumps(asdict(so), indent=2) + "\n")
    return so, rows


def _done_rows(sink: Any, small: bool, metrics: list[str]) -> dict[str, Any]:
    """The rows an interrupted run left, as columns (for the totals of a resumed one)."""
    if small:
        rows = read_rows(sink.path)
        return {k: [r[k] for r in rows] for k in [*metrics, "error"]}
    t = read_parquet_rows(sink.folder)
    return {**{m: t.column(m).to_numpy() for m in metrics}, "error": t.column("error").to_pylist()}


def summary_lines(so: SweepOutcome) -> list[str]:
    """Terminal summary: counts, files and the range of each metric over the successful runs."""
    resumed = f" ({so.resumed} done before, resumed)" if so.resumed else ""
    lines = [f"{so.scenario}: {so.points} runs ({so.mode}){resumed}, {so.failed} failed, {so.elapsed_s:.1f} s"]
    for m in so.metrics:
        if m in so.ranges:
            lo, hi = so.ranges[m]
            lines.append(f"  {m}: min {lo:.6g}, max {hi:.6g}")
    for e in so.errors:
        lines.append(f"  error: {e}")
    lines.append(f"  files: {', '.join(so.files)}")
    return lines


def read_sweep_outcome(path: Path) -> SweepOutcome:
    return SweepOutcome(**json.loads(Path(path).read_text()))
