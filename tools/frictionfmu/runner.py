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
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import plan
from .checks import CheckResult, evaluate_all
from .scenario import Scenario, ScenarioError

Engine = Callable[[Scenario, int | None, dict[str, float] | None], np.ndarray]
ENGINES = ("fmpy", "native")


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


def fmpy_engine(sc: Scenario, fmi_version: int | None, parameters: dict[str, float] | None) -> np.ndarray:
    """The Python master over fmpy."""
    from .master import run_scenario

    return run_scenario(sc, fmi_version=fmi_version, parameters=parameters)


def resolve_engine(name: str) -> tuple[Engine, str, str]:
    """The engine to use, its name, and a message when a fallback happened (else ``""``).

    ``native`` is ``frictionfmu.native.run_scenario(scenario, fmi_version=..., parameters=...)`` (the C
    stepping loop over the same FMUs); when that module or function is missing, the fmpy master runs.
    """
    if name not in ENGINES:
        raise ValueError(f"engine {name!r}: must be one of {', '.join(ENGINES)}")
    if name == "fmpy":
        return fmpy_engine, "fmpy", ""
    try:
        from . import native  # type: ignore[attr-defined]
    except Exception as exc:
        return fmpy_engine, "fmpy", (f"engine 'native' is not available ({type(exc).__name__}: {exc}); "
                                     "falling back to the fmpy master")
    fn = getattr(native, "run_scenario", None)
    if fn is None:
        return fmpy_engine, "fmpy", ("engine 'native': frictionfmu.native has no run_scenario(scenario, "
                                     "fmi_version, parameters); falling back to the fmpy master")

    def native_engine(sc: Scenario, v: int | None, p: dict[str, float] | None) -> np.ndarray:
        return fn(sc, fmi_version=v, parameters=p)

    return native_engine, "native", ""


def default_record(sc: Scenario, fmi_version: int) -> list[str]:
    """What the master records without a ``[record]`` table (the plan's rule: every Real output)."""
    return plan.default_record(sc, plan.scenario_models(sc, fmi_version))


def with_checked_variables(sc: Scenario, fmi_version: int) -> Scenario:
    """``sc`` recording, besides its ``[record]`` (or the default), every variable its checks name.

    (A check on an Integer output such as ``ctrl.samples`` needs it recorded; the default records Real
    outputs only.)
    """
    record = list(sc.record) or default_record(sc, fmi_version)
    missing = [r for r in plan.checked_variables(sc) if r not in record]
    return replace(sc, record=[*record, *missing]) if missing else sc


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
    eng, eng_name, msg = resolve_engine(engine)
    if msg:
        say(msg)
    oc = Outcome(scenario=sc.name, file=str(sc.file), paper=sc.paper, description=sc.description,
                 fmi_version=v, engine=eng_name, simulated=simulates(sc))
    try:
        if oc.simulated:
            from .plots import time_series
            from .tables import write_array_csv

            res = eng(with_checked_variables(sc, v), v, None)
            oc.tables.append(_rel(write_array_csv(res, out / "results.csv"), out))
            oc.plots += [_rel(p, out) for p in time_series(sc, res, out)]
            oc.checks += [check_dict(c, "scenario") for c in evaluate_all(sc, res)]
        if sc.analysis:
            from .analyses import AnalysisContext, run_analysis

            ar = run_analysis(sc, AnalysisContext(out_dir=out, fmi_version=v, engine=eng_name,
                                                  scheduler=scheduler, quick=quick))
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
