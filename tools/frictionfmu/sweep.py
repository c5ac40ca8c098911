"""The scenario-driven ``[sweep]`` study, on the generic map of :mod:`frictionfmu.parallel`.

:func:`scenario_sweep` runs a scenario's ``[sweep]`` table (schema in :mod:`frictionfmu.scenario`). Its
tasks are small dicts (the scenario file, the FMI version, the parameter values); a worker loads the
scenario and extracts each FMU once, keeps the instances in a per-process cache keyed by FMU path and
instance name, and reuses them through ``reset`` for every further point. FMU objects never travel.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .checks import evaluate_all
from .parallel import Point, Result, run_sweep
from .scenario import Metric, Scenario, ScenarioError, SweepSpec


# --------------------------------------------------------------------------------------------------
# Points of a [sweep] table
# --------------------------------------------------------------------------------------------------
def sweep_points(spec: SweepSpec) -> list[Point]:
    """The parameter values of every run: the grid's Cartesian product (first parameter slowest) or
    ``samples`` draws from ``numpy.random.default_rng(seed)``, parameter by parameter."""
    if spec.mode == "grid":
        grids = np.meshgrid(*[np.asarray(p.values) for p in spec.parameters], indexing="ij")
        flat = [g.ravel() for g in grids]
        return [{p.ref: float(f[i]) for p, f in zip(spec.parameters, flat, strict=True)}
                for i in range(flat[0].size)]
    rng = np.random.default_rng(spec.seed)
    cols: dict[str, np.ndarray] = {}
    for p in spec.parameters:
        o = p.options
        if p.distribution == "uniform":
            cols[p.ref] = rng.uniform(o["low"], o["high"], spec.samples)
        elif p.distribution == "loguniform":
            cols[p.ref] = np.exp(rng.uniform(math.log(o["low"]), math.log(o["high"]), spec.samples))
        else:
            cols[p.ref] = rng.normal(o["mean"], o["std"], spec.samples)
    return [{k: float(v[i]) for k, v in cols.items()} for i in range(spec.samples)]


# --------------------------------------------------------------------------------------------------
# Metrics of one run
# --------------------------------------------------------------------------------------------------
def metric_value(metric: Metric, res: np.ndarray, scenario: Scenario) -> float:
    """One metric of a result array of :class:`frictionfmu.master.Master` (see the scenario schema)."""
    if metric.kind == "checks_failed":
        return float(sum(not c.passed for c in evaluate_all(scenario, res)))
    y = np.asarray(res[metric.variable], dtype=float)
    t = np.asarray(res["time"], dtype=float)
    if metric.kind == "final":
        return float(y[-1])
    if metric.kind == "initial":
        return float(y[0])
    if metric.kind == "min":
        return float(np.min(y))
    if metric.kind == "max":
        return float(np.max(y))
    if metric.kind == "max_abs":
        return float(np.max(np.abs(y)))
    if metric.kind in ("mean", "rms"):
        span = t[-1] - t[0]
        if span <= 0:
            return float(y[0] if metric.kind == "mean" else abs(y[0]))
        if metric.kind == "mean":
            return float(np.trapezoid(y, t) / span)
        return float(math.sqrt(np.trapezoid(y * y, t) / span))
    if metric.kind == "at":
        i = int(np.searchsorted(t, metric.time - 1e-12 * max(1.0, abs(metric.time))))
        return float(y[min(i, len(y) - 1)])
    raise ValueError(f"unknown metric kind {metric.kind!r}")


# --------------------------------------------------------------------------------------------------
# Worker side: scenario and FMU instance caches, one per worker process
# --------------------------------------------------------------------------------------------------
_SCENARIOS: dict[tuple[str, float], Scenario] = {}
_UNZIPPED: dict[str, str] = {}
_SLAVES: dict[tuple[str, str], Any] = {}


def _scenario(path: str) -> Scenario:
    from .scenario import load

    key = (path, os.path.getmtime(path))
    if key not in _SCENARIOS:
        _SCENARIOS[key] = load(path)
    return _SCENARIOS[key]


def _slave(fmu: Path, instance: str) -> Any:
    """A cached, reset instance of ``fmu`` (extracted once per process), or a new one."""
    from fmpy import extract

    from .fmu import Slave

    key = (str(fmu), instance)
    s = _SLAVES.get(key)
    if s is not None:
        try:
            s.reset()
            return s
        except Exception:  # an instance left in error cannot be reset: replace it
            _SLAVES.pop(key, None)
    if str(fmu) not in _UNZIPPED:
        _UNZIPPED[str(fmu)] = extract(str(fmu))
    s = Slave(fmu, instance_name=instance, unzipdir=_UNZIPPED[str(fmu)])
    _SLAVES[key] = s
    return s


def cache_info() -> dict[str, int]:
    """How many FMUs this process has extracted and instances it holds (for tests and logs)."""
    return {"extracted": len(_UNZIPPED), "instances": len(_SLAVES), "pid": os.getpid()}


_RUN_SCENARIOS: dict[tuple[str, float, int], Scenario] = {}


def _run_scenario_for(path: str, sc: Scenario, fmi_version: int) -> Scenario:
    """``sc`` recording what its metrics (and, for ``checks_failed``, its checks) need; cached."""
    from .runner import default_record, with_checked_variables

    key = (path, os.path.getmtime(path), fmi_version)
    if key not in _RUN_SCENARIOS:
        spec = sc.sweep_spec
        assert spec is not None
        run_sc = with_checked_variables(sc, fmi_version) if any(
            m.kind == "checks_failed" for m in spec.metrics) else sc
        record = list(run_sc.record) or default_record(run_sc, fmi_version)
        extra = [m.variable for m in spec.metrics if m.variable and m.variable not in record]
        _RUN_SCENARIOS[key] = replace(run_sc, record=[*record, *dict.fromkeys(extra)]) if extra else run_sc
    return _RUN_SCENARIOS[key]


def scenario_point(task: Point) -> Result:
    """Run one point of a scenario sweep in this process and return its metrics.

    ``task`` holds ``scenario`` (the file), ``fmi_version``, ``parameters`` (``{"inst.var": value}``) and
    optionally ``engine`` (``"fmpy"``, the default, or ``"native"``: the C stepping loop);
    with ``cache_info = True`` the result also reports this worker's cache (``worker_pid``,
    ``worker_extracted``: FMU files unpacked, ``worker_instances``: instances held).
    """
    from .fmu import fmu_path
    from .master import Master

    sc = _scenario(task["scenario"])
    spec = sc.sweep_spec
    if spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    v = int(task.get("fmi_version") or sc.fmi_version)
    run_sc = _run_scenario_for(task["scenario"], sc, v)
    slaves = {inst: _slave(fmu_path(f.fmu, v), inst) for inst, f in sc.fmus.items()}
    master_cls: Any = Master
    if task.get("engine", "fmpy") == "native":
        from .native import NativeMaster

        master_cls = NativeMaster
    res = master_cls(run_sc, fmi_version=v, parameters=task["parameters"], slaves=slaves).run()
    out: Result = {m.name: metric_value(m, res, sc) for m in spec.metrics}
    if task.get("cache_info"):
        out.update({f"worker_{k}": val for k, val in cache_info().items()})
    return out


def check_parameter_names(sc: Scenario, fmi_version: int) -> None:
    """Fail early, naming the ``[sweep]`` key, when a swept or measured variable does not exist."""
    from fmpy import read_model_description

    from .fmu import fmu_path

    spec = sc.sweep_spec
    assert spec is not None
    known: dict[str, set[str]] = {}
    for inst, f in sc.fmus.items():
        p = fmu_path(f.fmu, fmi_version)
        if not p.exists():
            raise ScenarioError(sc.file, f"fmus.{inst}.fmu",
                                f"{p} does not exist (build ours with 'make fmus')")
        known[inst] = {v.name for v in read_model_description(str(p)).modelVariables}
    refs = [(f'sweep.parameters."{p.ref}"', p.ref) for p in spec.parameters]
    refs += [(f"sweep.metrics[{i}]", m.variable) for i, m in enumerate(spec.metrics) if m.variable]
    for key, ref in refs:
        inst, var = ref.split(".")
        if var not in known[inst]:
            raise ScenarioError(sc.file, key, f"{sc.fmus[inst].fmu} ({inst}) has no variable {var!r}")


def scenario_sweep(sc: Scenario, fmi_version: int | None = None, scheduler: str | None = None,
                   workers: int | None = None, progress: bool = True, engine: str = "fmpy") -> list[Result]:
    """Run a scenario's ``[sweep]``: one row per point with its parameters, metrics and ``error``.

    ``engine = "native"`` runs each point's stepping loop in C (:mod:`frictionfmu.native`); use
    :func:`frictionfmu.runner.resolve_engine` first to fall back when it is not available.
    """
    if sc.sweep_spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    v = int(fmi_version or sc.fmi_version)
    check_parameter_names(sc, v)
    points = sweep_points(sc.sweep_spec)
    tasks = [{"scenario": str(Path(sc.file).resolve()), "fmi_version": v, "parameters": p, "engine": engine}
             for p in points]
    rows = run_sweep(tasks, scenario_point, scheduler=scheduler, workers=workers, progress=progress)
    out = []
    for p, r in zip(points, rows, strict=True):
        row: Result = dict(p)
        for m in sc.sweep_spec.metrics:
            row[m.name] = r.get(m.name, math.nan)
        row["error"] = r.get("error", "")
        out.append(row)
    return out
