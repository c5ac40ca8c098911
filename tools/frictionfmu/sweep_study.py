"""A scenario's ``[sweep]`` into ``results/<name>/``: ``sweep.csv`` (and ``sweep.parquet`` with pyarrow),
``sweep_map.png`` and ``sweep.json`` (summary for the report: points, failures and their errors, files).

Every point has a row; a failed run keeps its parameters, NaN metrics and its error text.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .plots import sweep_map
from .scenario import Scenario, ScenarioError
from .sweep import scenario_sweep
from .tables import write_rows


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


def sweep_to_dir(sc: Scenario, out_root: Path, fmi_version: int | None = None,
                 scheduler: str | None = None, workers: int | None = None,
                 progress: bool = True, engine: str = "fmpy") -> tuple[SweepOutcome, list[dict[str, Any]]]:
    """Run ``sc``'s sweep and write its files; returns the summary and the rows."""

    spec = sc.sweep_spec
    if spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    t0 = time.perf_counter()
    out = Path(out_root) / sc.name
    out.mkdir(parents=True, exist_ok=True)
    rows = scenario_sweep(sc, fmi_version=fmi_version, scheduler=scheduler, workers=workers,
                          progress=progress, engine=engine)
    params = [p.ref for p in spec.parameters]
    metrics = [m.name for m in spec.metrics]
    files = write_rows(rows, [*params, *metrics, "error"], out / "sweep.csv")
    shape = tuple(len(p.values) for p in spec.parameters) if spec.mode == "grid" else None
    title = f"{sc.name}: {spec.mode} sweep, {len(rows)} runs"
    files.append(sweep_map(rows, params, metrics, title, out / "sweep_map.png", grid_shape=shape))
    failed = [r for r in rows if r["error"]]
    so = SweepOutcome(scenario=sc.name, mode=spec.mode, points=len(rows), failed=len(failed),
                      parameters=params, metrics=metrics, files=[f.name for f in files],
                      errors=list(dict.fromkeys(r["error"] for r in failed))[:5],
                      elapsed_s=round(time.perf_counter() - t0, 3), engine=engine)
    (out / "sweep.json").write_text(json.dumps(asdict(so), indent=2) + "\n")
    return so, rows


def summary_lines(so: SweepOutcome, rows: list[dict[str, Any]]) -> list[str]:
    """Terminal summary: counts, files and the range of each metric over the successful runs."""
    lines = [f"{so.scenario}: {so.points} runs ({so.mode}), {so.failed} failed, {so.elapsed_s:.1f} s"]
    for m in so.metrics:
        vals = [r[m] for r in rows if not r["error"] and isinstance(r[m], float) and math.isfinite(r[m])]
        if vals:
            lines.append(f"  {m}: min {min(vals):.6g}, max {max(vals):.6g}")
    for e in so.errors:
        lines.append(f"  error: {e}")
    lines.append(f"  files: {', '.join(so.files)}")
    return lines


def read_sweep_outcome(path: Path) -> SweepOutcome:
    return SweepOutcome(**json.loads(Path(path).read_text()))
