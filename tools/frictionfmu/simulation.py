"""The one way to run a scenario: used by the runner, the sweeps, the studies and the benchmarks.

- **Engines**: :func:`resolve_engine` maps ``"fmpy"``, ``"native"`` or ``"auto"`` to the engine that runs
  here, with the one fallback message (the native engine needs a C compiler); :data:`ENGINES`.
- **One pool per process** of extracted FMUs and reusable instances: an FMU archive is unpacked once (into a
  ``frictionfmu-fmu-*`` directory of :mod:`frictionfmu.scratch`, removed at interpreter exit), and
  an instance (keyed by FMU file and instance name) is created once and FMI-reset between runs (one that
  cannot be reset is replaced). A master per scenario variant and engine is kept too, so a sweep point is
  a re-run of a built plan (:meth:`frictionfmu.plan.Plan.with_run`).
- **One "FMU not built" error**: :class:`frictionfmu.fmu.FmuNotBuiltError`, raised when a plan is built.
- :func:`simulate` runs once and returns a :class:`Run` (the result, what the FMUs logged, or the FMI
  error text if the run was refused); :func:`simulate_array` raises instead.

Instances are single-threaded: a process runs one simulation at a time (Dask workers have one thread).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import scratch
from .fmu import FmuError, FmuNotBuiltError, Slave
from .master import Master
from .native import NativeMaster, native_library
from .plan import COUPLINGS, build_plan, scenario_models
from .scenario import Scenario, ScenarioError, load

__all__ = ["ENGINES", "FmuNotBuiltError", "Run", "load_scenario", "pool_info", "refused_parameters",
           "resolve_engine", "simulate", "simulate_array"]

ENGINES = ("fmpy", "native", "auto")


@functools.lru_cache(maxsize=1)
def _native_problem() -> str:
    """Why the native engine cannot run here ("" if it can): the C loop must compile and load."""
    try:
        native_library()
    except Exception as exc:  # no compiler, or it rejected the source: the fmpy master does the same work
        return f"{type(exc).__name__}: {exc}"
    return ""


def resolve_engine(requested: str) -> tuple[str, str]:
    """The engine that runs for ``requested`` (``"fmpy"``, ``"native"`` or ``"auto"``) and the fallback
    message (``""`` when none happened).

    Raises
    ------
    ValueError
        If ``requested`` is none of :data:`ENGINES`.
    """
    if requested not in ENGINES:
        raise ValueError(f"engine = {requested!r}: must be one of {', '.join(ENGINES)}")
    if requested == "fmpy":
        return "fmpy", ""
    problem = _native_problem()
    if problem:
        return "fmpy", f"engine {requested!r} is not available ({problem}); falling back to the fmpy master"
    return "native", ""


# --- the pool ---------------------------------------------------------------------------------------------
_SCENARIOS: dict[tuple[str, float], Scenario] = {}
_UNZIPPED: dict[str, str] = {}
_SLAVES: dict[tuple[str, str], Slave] = {}
_MASTERS: dict[tuple[object, ...], Master] = {}


def load_scenario(path: str | Path) -> Scenario:
    """The scenario file ``path``, parsed once per version of the file (path and mtime) per process."""
    key = (str(Path(path).resolve()), os.path.getmtime(path))
    if key not in _SCENARIOS:
        _SCENARIOS[key] = load(path)
    return _SCENARIOS[key]


def _extracted(path: Path) -> str:
    key = str(path.resolve())
    if key not in _UNZIPPED:
        _UNZIPPED[key] = str(scratch.unzip(key, "fmu"))  # this process's: removed at exit (frictionfmu.scratch)
    return _UNZIPPED[key]


def _slave(path: Path, instance: str) -> Slave:
    """The pooled instance of ``path`` named ``instance``, FMI-reset if it has run (or a new one)."""
    key = (str(path.resolve()), instance)
    s = _SLAVES.get(key)
    if s is not None:
        s.log.clear()
        if not s.used:
            return s
        try:
            s.reset()
            return s
        except FmuError:  # an instance left in error cannot be reset: replace it
            _SLAVES.pop(key, None)
            s.free()
    s = Slave(path, instance_name=instance, unzipdir=_extracted(path))
    _SLAVES[key] = s
    return s


def pool_info() -> dict[str, int]:
    """How many FMUs this process has extracted, instances and masters it holds (for tests and logs)."""
    return {"extracted": len(_UNZIPPED), "instances": len(_SLAVES), "masters": len(_MASTERS), "pid": os.getpid()}


def _scenario_key(sc: Scenario) -> tuple[object, ...]:
    """What makes two scenarios the same plan structure (file, FMUs, start values, links, signals, record)."""
    fmus = tuple((i, f.fmu, tuple(f.parameters.items())) for i, f in sc.fmus.items())
    return (str(sc.file), sc.start, sc.stop, sc.step, sc.fmi_version, fmus, tuple(sc.connections),
            tuple(sc.signals), tuple(sc.record), tuple((c.name, c.variable, repr(c.options)) for c in sc.checks))


def _master(sc: Scenario, fmi_version: int, engine: str, coupling: str, record: tuple[str, ...] | None,
            record_extra: tuple[str, ...], record_checks: bool) -> Master:
    key = (_scenario_key(sc), fmi_version, engine, coupling, record, record_extra, record_checks)
    m = _MASTERS.get(key)
    if m is not None:
        fresh = [_slave(p, i) for i, p in zip(m.plan.instances, m.plan.fmus, strict=True)]
        if all(a is b for a, b in zip(fresh, m._list, strict=True)):
            return m
        _MASTERS.pop(key, None)  # an instance was replaced: marshal again
    plan = build_plan(sc, fmi_version, coupling=coupling, record=list(record) if record is not None else None,
                      record_extra=list(record_extra), record_checks=record_checks)
    slaves = {i: _slave(p, i) for i, p in zip(plan.instances, plan.fmus, strict=True)}
    cls = NativeMaster if engine == "native" else Master
    m = cls(sc, slaves=slaves, plan=plan)
    _MASTERS[key] = m
    return m


# --- running ------------------------------------------------------------------------------------------------
@dataclass
class Run:
    """One simulation: the recorded array and the warnings/errors each FMU logged.

    Attributes
    ----------
    res : numpy structured array
        ``time`` [s] and one field per recorded ``"instance.variable"``; empty if ``refused``.
    messages : dict
        Instance -> list of ``"STATUS: message"`` (warnings and errors only).
    refused : str
        The FMI error text if initialization or a step failed (e.g. an infeasible design), else ``""``.
    engine : str
        The engine that ran.
    """

    res: np.ndarray
    messages: dict[str, list[str]]
    refused: str = ""
    engine: str = "fmpy"


def simulate(sc: Scenario, fmi_version: int | None = None, engine: str = "fmpy",
             parameters: dict[str, float] | None = None, *, step: float | None = None, stop: float | None = None,
             every: int | None = None, record: list[str] | None = None, record_extra: list[str] | None = None,
             record_checks: bool = False, coupling: str = "gauss-seidel") -> Run:
    """Run ``sc`` once with pooled instances; an FMI error (e.g. a refused design) is returned, not raised.

    Parameters
    ----------
    sc : the validated scenario
    fmi_version : 2 or 3 (default: the scenario's)
    engine : ``"fmpy"``, ``"native"`` or ``"auto"`` (:func:`resolve_engine`; the fallback is silent here,
        callers that report it call :func:`resolve_engine` themselves)
    parameters : start-value overrides ``{"instance.name": value}``
    step, stop : communication step and stop time [s] (default: the scenario's)
    every : record every ``every``-th communication point (and the last)
    record : the recorded variables (default: the scenario's ``[record]``, else every Real output)
    record_extra : recorded besides those (e.g. a sweep's metric variables)
    record_checks : also record every variable the scenario's checks name
    coupling : ``"gauss-seidel"`` or ``"jacobi"``

    Raises
    ------
    ScenarioError
        For an invalid scenario or override (:class:`FmuNotBuiltError` for a missing FMU); ``ValueError`` for a
        value a master refuses to set.
    """
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling = {coupling!r}: must be one of {', '.join(COUPLINGS)}")
    eng, _ = resolve_engine(engine)
    v = int(fmi_version or sc.fmi_version)
    m = _master(sc, v, eng, coupling, tuple(record) if record is not None else None, tuple(record_extra or ()),
                record_checks)
    for s in m._list:
        s.log.clear()
    refused = ""
    res = np.zeros(0, dtype=[("time", "f8")])
    try:
        res = m.rerun(dict(parameters or {}), stop, step=step, every=every)
    except FmuError as exc:
        refused = str(exc)
    messages = {i: [f"{st}: {msg}" for st, _, msg in s.log if st in ("WARNING", "ERROR", "FATAL")]
                for i, s in m.slaves.items()}
    return Run(res, messages, refused, eng)


def simulate_array(sc: Scenario, fmi_version: int | None = None, engine: str = "fmpy",
                   parameters: dict[str, float] | None = None, **options: object) -> np.ndarray:
    """:func:`simulate`, returning the result array and raising :class:`FmuError` for a refused run."""
    run = simulate(sc, fmi_version, engine, parameters, **options)  # type: ignore[arg-type]
    if run.refused:
        raise FmuError(run.refused)
    return run.res


def refused_parameters(sc: Scenario, fmi_version: int | None = None) -> ScenarioError | None:
    """Why a run of ``sc`` was refused, if its own start values are the reason: each FMU alone, on a fresh
    instance, is given the scenario's ``parameters`` one by one (the first it refuses is named by its key
    ``fmus.<instance>.parameters.<name>``), then initialised (a refusal there names ``fmus.<instance>.parameters``:
    the values together, e.g. fs < fc). ``None`` when every FMU takes its values alone: the run failed for
    another reason (its inputs, a step). The FMU decides what it refuses; this only finds which key it was."""
    v = int(fmi_version or sc.fmi_version)
    models = scenario_models(sc, v)
    for inst, spec in sc.fmus.items():
        s = Slave(models[inst].path, instance_name=inst, unzipdir=_extracted(models[inst].path))
        key = f"fmus.{inst}.parameters"
        try:
            for name, value in spec.parameters.items():
                try:
                    s.set(name, value)
                except (FmuError, ValueError) as exc:
                    return ScenarioError(sc.file, f"{key}.{name}", f"{value!r} is refused: {exc}")
            try:
                s.setup(sc.start, sc.stop, {})
                s.exit_init()
            except FmuError as exc:
                return ScenarioError(sc.file, key, f"the values together are refused: {exc}")
        finally:
            s.free()
    return None
