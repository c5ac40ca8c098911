"""Paper-specific studies that a scenario's ``[analysis]`` table asks for (sweeps, maps, figures).

A study is a function ``(scenario, context) -> AnalysisResult`` registered under a name with
:func:`register`; ``[analysis] kind = "<name>"`` selects it and its other keys are its options, which the
study declares (:mod:`frictionfmu.analyses.options`: types, ranges, defaults) and registers with it. Each
study module lives in this package (one per paper or figure) and is imported by :func:`load_all`.
The co-simulation itself goes through :mod:`frictionfmu.simulation`; the expected values come from
:mod:`frictionfmu.analytic`.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..checks import CheckResult
from ..scenario import Scenario
from ..simulation import Run, simulate
from .options import Spec


@dataclass
class AnalysisContext:
    """Where a study writes its files and how it should run.

    out_dir : results/<scenario name>/ (created)
    fmi_version : 2 or 3
    engine : "fmpy" (the Python master) or "native" (the C stepping loop), when a study co-simulates
    scheduler : a Dask scheduler address for sweeps, or None for a local cluster
    quick : smaller grids (for tests)
    run : the runner's own run of the scenario (with this FMI version and engine), if it made one: a study
        that needs exactly that run takes it through :func:`scenario_run` instead of running again
    """

    out_dir: Path
    fmi_version: int = 2
    engine: str = "fmpy"
    scheduler: str | None = None
    quick: bool = False
    run: Run | None = None


@dataclass
class AnalysisResult:
    """What a study produced: checks (expected vs got), plots and tables (paths), and notes for the report."""

    checks: list[CheckResult] = field(default_factory=list)
    plots: list[Path] = field(default_factory=list)
    tables: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


Study = Callable[[Scenario, AnalysisContext], AnalysisResult]
ANALYSES: dict[str, Study] = {}
OPTIONS: dict[str, Spec] = {}  # the options each study declares (a study registered without them: none known)


def register(name: str, options: Spec | None = None) -> Callable[[Study], Study]:
    """Decorator: make a study available as ``[analysis] kind = name``; ``options``: the ``[analysis]`` keys it
    reads (it checks them itself, through :class:`~frictionfmu.analyses.options.Options`)."""

    def deco(fn: Study) -> Study:
        ANALYSES[name] = fn
        if options is not None:
            OPTIONS[name] = options
        return fn

    return deco


def load_all() -> dict[str, Study]:
    """Import every study module of this package and return the registry."""
    for m in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{m.name}")
    return ANALYSES


def scenario_run(sc: Scenario, ctx: AnalysisContext) -> Run:
    """The scenario's own run: the runner's (``ctx.run``) when it made one, else one now, as the runner would."""
    if ctx.run is not None:
        return ctx.run
    return simulate(sc, ctx.fmi_version, ctx.engine, record_checks=True)


def run_analysis(scenario: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Run the study a scenario's ``[analysis]`` table names; a clear error if it names none we know."""
    kind: Any = scenario.analysis.get("kind")
    studies = load_all()
    if kind not in studies:
        raise scenario.error("analysis.kind", f"unknown study {kind!r}; known: {', '.join(sorted(studies))}")
    ctx.out_dir.mkdir(parents=True, exist_ok=True)
    return studies[kind](scenario, ctx)
