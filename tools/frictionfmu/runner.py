"""Run one scenario into ``results/<name>/``: co-simulate, write CSV and plots, evaluate checks, run the
scenario's ``[analysis]`` study, and write ``checks.json``, the record the report is built from.

``checks.json`` holds: ``scenario``, ``file``, ``paper``, ``description``, ``fmi_version``, ``engine``,
``simulated`` (whether a time run was made), ``status`` (``PASS``, ``FAIL`` or ``ERROR``), ``error``
(message, or ``""``), ``error_kind`` (``"scenario"`` for an invalid scenario, ``"run"`` otherwise),
``checks`` (list of ``name, kind, expected, got, tolerance, passed, source``; ``source`` is
``"scenario"`` for ``[[checks]]`` and ``"analysis"`` for a study's), ``plots``, ``tables`` (paths relative
to the scenario's folder), ``notes`` and ``elapsed_s``.

Every variable a check names is recorded, besides the scenario's ``[record]`` (or the master's default:
every Real output). A scenario whose ``[analysis]`` does all the work (it has no ``[[checks]]`` and no
``[record]``) gets no time run of its own: the study's checks, plots and tables are the result.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .analyses import AnalysisContext, run_analysis
from .checks import CheckResult, evaluate_all
from .fmu import FmuError
from .plots import time_series
from .scenario import Scenario, ScenarioError
from .simulation import refused_parameters, resolve_engine, simulate
from .tables import write_array_csv


@dataclass
class Outcome:
    """What running one scenario produced (the content of its ``checks.json``)."""

    scenario: str
    file: str
    paper: str = ""
    description: str = ""
    fmi_version: int = 2
    engine: str = "fmpy"
    simulated: bool = False
    status: str = "PASS"
    error: str = ""
    error_kind: str = ""
    checks: list[dict[str, Any]] = field(default_factory=list)
    plots: list[str] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [c for c in self.checks if not c["passed"]]

    def finish(self) -> None:
        if self.error:
            self.status = "ERROR"
        elif self.failed:
            self.status = "FAIL"
        else:
            self.status = "PASS"


def _finite(x: float) -> float | str:
    return x if math.isfinite(x) else str(x)


def check_dict(c: CheckResult, source: str) -> dict[str, Any]:
    """A check result as JSON-ready dict (non-finite numbers as the strings ``inf``, ``nan``)."""
    d = asdict(c)
    d["got"] = _finite(float(c.got))
    d["passed"] = bool(c.passed)
    d["source"] = source
    return d


def check_row(d: dict[str, Any]) -> str:
    """One line for the terminal: ``[PASS] name: expected ..., got ... (tolerance)``."""
    got = d["got"]
    got_s = f"{got:.9g}" if isinstance(got, float) else str(got)
    mark = "PASS" if d["passed"] else "FAIL"
    return f"[{mark}] {d['name']}: expected {d['expected']}, got {got_s} ({d['tolerance']})"


def simulates(sc: Scenario) -> bool:
    """Whether a scenario has a time run of its own (see the module docstring)."""
    return not (sc.analysis and not sc.checks and not sc.record)


def _rel(p: Path | str, base: Path) -> str:
    return os.path.relpath(Path(p).resolve(), base.resolve())


def run_to_dir(sc: Scenario, out_root: Path, fmi_version: int | None = None, engine: str = "fmpy",
               scheduler: str | None = None, quick: bool = False,
               say: Callable[[str], None] = print) -> Outcome:
    """Run a scenario into ``out_root/<name>/`` and write its ``checks.json``; never raises for a run
    that fails (the outcome records the error)."""
    t0 = time.perf_counter()
    v = int(fmi_version or sc.fmi_version)
    out = Path(out_root) / sc.name
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("checks.json", "results.csv"):
        (out / stale).unlink(missing_ok=True)
    eng_name, msg = resolve_engine(engine)
    if msg:
        say(msg)
    oc = Outcome(scenario=sc.name, file=str(sc.file), paper=sc.paper, description=sc.description,
                 fmi_version=v, engine=eng_name, simulated=simulates(sc))
    try:
        run = None
        if oc.simulated:
            run = simulate(sc, v, eng_name, record_checks=True)
            if run.refused:
                raise refused_parameters(sc, v) or FmuError(run.refused)
            res = run.res
            oc.tables.append(_rel(write_array_csv(res, out / "results.csv"), out))
            oc.plots += [_rel(p, out) for p in time_series(sc, res, out)]
            oc.checks += [check_dict(c, "scenario") for c in evaluate_all(sc, res)]
        if sc.analysis:
            ar = run_analysis(sc, AnalysisContext(out_dir=out, fmi_version=v, engine=eng_name,
                                                  scheduler=scheduler, quick=quick, run=run))
            oc.checks += [check_dict(c, "analysis") for c in ar.checks]
            oc.plots += [_rel(p, out) for p in ar.plots]
            oc.tables += [_rel(p, out) for p in ar.tables]
            oc.notes += list(ar.notes)
    except ScenarioError as exc:
        oc.error, oc.error_kind = str(exc), "scenario"
    except Exception as exc:
        oc.error, oc.error_kind = f"{type(exc).__name__}: {exc}", "run"
    oc.elapsed_s = round(time.perf_counter() - t0, 3)
    oc.finish()
    write_outcome(oc, out / "checks.json")
    return oc


def write_outcome(oc: Outcome, path: Path) -> None:
    path.write_text(json.dumps(asdict(oc), indent=2) + "\n")


def read_outcome(path: Path) -> Outcome:
    d = json.loads(Path(path).read_text())
    return Outcome(**d)
