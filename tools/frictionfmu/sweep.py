"""The scenario-driven ``[sweep]`` study, on the generic map of :mod:`frictionfmu.parallel`.

:func:`scenario_sweep` runs a scenario's ``[sweep]`` table (schema in :mod:`frictionfmu.scenario`). Its
tasks are small dicts (the scenario file, the FMI version, the parameter values); a worker runs each
through :func:`frictionfmu.simulation.simulate`, whose per-process pool extracts each FMU once and reuses
the instances (FMI reset) for every further point. FMU objects never travel.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .checks import evaluate_all
from .fmu import FmuError
from .parallel import Point, Result, run_sweep
from .plan import scenario_models
from .scenario import Metric, Scenario, ScenarioError, SweepSpec
from .simulation import load_scenario, pool_info, simulate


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
# Worker side: one point, through the process's simulation pool (frictionfmu.simulation)
# --------------------------------------------------------------------------------------------------
def scenario_point(task: Point) -> Result:
    """Run one point of a scenario sweep in this process and return its metrics.

    ``task`` holds ``scenario`` (the file), ``fmi_version``, ``parameters`` (``{"inst.var": value}``) and
    optionally ``engine`` (``"fmpy"``, the default, ``"native"``: the C stepping loop, or ``"auto"``);
    with ``cache_info = True`` the result also reports this worker's pool (``worker_pid``,
    ``worker_extracted``: FMU files unpacked, ``worker_instances``: instances held, ``worker_masters``).
    """
    sc = load_scenario(task["scenario"])
    spec = sc.sweep_spec
    if spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    v = int(task.get("fmi_version") or sc.fmi_version)
    extra = [m.variable for m in spec.metrics if m.variable]
    run = simulate(sc, v, str(task.get("engine", "fmpy")), task["parameters"], record_extra=extra,
                   record_checks=any(m.kind == "checks_failed" for m in spec.metrics))
    if run.refused:
        raise FmuError(run.refused)
    out: Result = {m.name: metric_value(m, run.res, sc) for m in spec.metrics}
    if task.get("cache_info"):
        out.update({f"worker_{k}": val for k, val in pool_info().items()})
    return out


def check_parameter_names(sc: Scenario, fmi_version: int) -> None:
    """Fail early, naming the ``[sweep]`` key, when a swept or measured variable does not exist."""
    spec = sc.sweep_spec
    assert spec is not None
    models = scenario_models(sc, fmi_version)
    refs = [(f'sweep.parameters."{p.ref}"', p.ref) for p in spec.parameters]
    refs += [(f"sweep.metrics[{i}]", m.variable) for i, m in enumerate(spec.metrics) if m.variable]
    for key, ref in refs:
        inst, var = ref.split(".")
        if var not in models[inst].vars:
            raise ScenarioError(sc.file, key, f"{sc.fmus[inst].fmu} ({inst}) has no variable {var!r}")


def scenario_sweep(sc: Scenario, fmi_version: int | None = None, scheduler: str | None = None,
                   workers: int | None = None, progress: bool = True, engine: str = "fmpy") -> list[Result]:
    """Run a scenario's ``[sweep]``: one row per point with its parameters, metrics and ``error``.

    ``engine = "native"`` runs each point's stepping loop in C (:mod:`frictionfmu.native`); use
    :func:`frictionfmu.simulation.resolve_engine` first to report a fallback.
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
