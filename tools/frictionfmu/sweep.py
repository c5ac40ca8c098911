"""The scenario-driven ``[sweep]`` study, on the batched streaming map of :mod:`frictionfmu.streaming`.

:func:`stream_scenario_sweep` runs a scenario's ``[sweep]`` table (schema in :mod:`frictionfmu.scenario`).
Tasks carry content, not paths: the client packs the parsed scenario and the bytes of its FMU files once
(:mod:`frictionfmu.bundle`, content-addressed), sends that bundle to every worker as a worker plugin, and
each task is then a digest, an engine and a batch of numbered parameter points. A worker unpacks a bundle
once per process, extracts each FMU once, keeps the instances in a per-process cache and reuses them
through ``reset`` for every further point. Rows come back as batches finish; the same batch function runs
in this process for ``workers = 0``, so a cluster's rows equal a serial run's bit for bit.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Iterator

import numpy as np
from tqdm import tqdm

from . import bundle
from .checks import evaluate_all
from .fmu import FmuError
from .parallel import Point, Result
from .plan import scenario_models
from .scenario import Metric, Scenario, ScenarioError, SweepSpec
from .simulation import pool_info, simulate
from .streaming import Batch, Rows, batch_size, batches, stream_map


# --------------------------------------------------------------------------------------------------
# Points of a [sweep] table
# --------------------------------------------------------------------------------------------------
def point_count(spec: SweepSpec) -> int:
    """How many runs the sweep has."""
    return math.prod(len(p.values) for p in spec.parameters) if spec.mode == "grid" else int(spec.samples)


def iter_points(spec: SweepSpec, skip: set[int] | frozenset[int] = frozenset()) -> Iterator[tuple[int, Point]]:
    """``(index, parameter values)`` of every run not in ``skip``, drawn lazily: the grid's Cartesian product
    (first parameter slowest) or ``samples`` draws from ``numpy.random.default_rng(seed)``, parameter by
    parameter (the draws are made up front: 8 bytes per run and parameter)."""
    n = point_count(spec)
    if spec.mode == "grid":
        axes = [np.asarray(p.values, dtype=float) for p in spec.parameters]
        shape = tuple(len(a) for a in axes)
        for i in range(n):
            if i in skip:
                continue
            idx = np.unravel_index(i, shape)
            yield i, {p.ref: float(a[j]) for p, a, j in zip(spec.parameters, axes, idx, strict=True)}
        return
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
    for i in range(n):
        if i not in skip:
            yield i, {k: float(v[i]) for k, v in cols.items()}


def sweep_points(spec: SweepSpec) -> list[Point]:
    """Every run's parameter values, in order (see :func:`iter_points`)."""
    return [p for _, p in iter_points(spec)]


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
# Worker side: batches of points through the process's simulation pool (frictionfmu.simulation); the
# scenario and its FMU files arrive once per process as a bundle (frictionfmu.bundle)
# --------------------------------------------------------------------------------------------------
def cache_info() -> dict[str, int]:
    """Bundles unpacked, FMUs extracted, instances and masters held by this process (for tests and logs)."""
    return {"bundles": bundle.unpacked_count(), **pool_info()}


def _run_point(sc: Scenario, v: int, parameters: Point, engine: str) -> Result:
    spec = sc.sweep_spec
    assert spec is not None
    extra = [m.variable for m in spec.metrics if m.variable]
    run = simulate(sc, v, engine, parameters, record_extra=extra,
                   record_checks=any(m.kind == "checks_failed" for m in spec.metrics))
    if run.refused:
        raise FmuError(run.refused)
    return {m.name: metric_value(m, run.res, sc) for m in spec.metrics}


def scenario_batch(digest: str, engine: str, batch: Batch, with_cache_info: bool = False) -> Rows:
    """Run a batch of numbered points of the bundle ``digest`` in this process: ``(index, metrics)`` each,
    a point whose run raises keeping ``error`` (``"<type>: <message>"``; ``""`` when it succeeded).

    ``engine``: ``"fmpy"``, ``"native"`` (the C stepping loop) or ``"auto"``. With ``with_cache_info`` each
    result also reports this process's caches (``worker_pid``, ``worker_bundles``, ``worker_extracted``,
    ``worker_instances``, ``worker_masters``).
    """
    sc = bundle.scenario_of(digest)
    if sc.sweep_spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    v = int(sc.fmi_version)
    out: Rows = []
    for i, params in batch:
        try:
            r = _run_point(sc, v, params, engine)
            r["error"] = ""
        except Exception as exc:  # a failed point is a result, not a lost task
            r = {"error": f"{type(exc).__name__}: {exc}".strip()}
        if with_cache_info:
            r.update({f"worker_{k}": val for k, val in cache_info().items()})
        out.append((i, r))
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


# --------------------------------------------------------------------------------------------------
# Client side
# --------------------------------------------------------------------------------------------------
def stream_scenario_sweep(sc: Scenario, on_rows: Callable[[list[Result]], None], fmi_version: int | None = None,
                          scheduler: str | None = None, workers: int | None = None, engine: str = "fmpy",
                          done: set[int] | frozenset[int] = frozenset(), points_per_task: int | None = None,
                          progress: bool = False) -> int:
    """Run the points of ``sc``'s ``[sweep]`` not in ``done``; ``on_rows`` gets each finished batch's rows
    (``point``, the parameters, the metrics, ``error``) as it finishes. Returns the number of points run.

    ``workers = 0`` runs in this process (same batch function: the reference for a cluster's rows).
    """
    spec = sc.sweep_spec
    if spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    v = int(fmi_version or sc.fmi_version)
    check_parameter_names(sc, v)
    b = bundle.pack(sc, v)
    bundle.register(b)
    n = point_count(spec) - len(done)
    size = points_per_task or batch_size(n, workers or os.cpu_count() or 1)
    params: dict[int, Point] = {}  # the parameters of the points in flight, by index
    metrics = [m.name for m in spec.metrics]
    bar = tqdm(total=n, disable=not progress, desc="sweep", unit="run", leave=True)

    def rows_of(batch_rows: Rows) -> None:
        out = []
        for i, r in batch_rows:
            row: Result = {"point": i, **params.pop(i)}
            for m in metrics:
                row[m] = r.get(m, math.nan)
            row["error"] = r.get("error", "")
            out.append(row)
        on_rows(out)
        bar.update(len(out))

    def keep(points: Iterator[tuple[int, Point]]) -> Iterator[tuple[int, Point]]:
        for i, p in points:
            params[i] = p  # held only while its batch is queued or running (bounded by the window)
            yield i, p

    fn = functools.partial(scenario_batch, b.digest, engine)
    try:
        stream_map(batches(keep(iter_points(spec, done)), size), fn, rows_of, scheduler=scheduler,
                   workers=workers, payloads=[(f"frictionfmu-bundle-{b.digest[:16]}", bundle.install, b)])
    finally:
        bar.close()
    return n


def scenario_sweep(sc: Scenario, fmi_version: int | None = None, scheduler: str | None = None,
                   workers: int | None = None, progress: bool = True, engine: str = "fmpy") -> list[Result]:
    """Run a scenario's ``[sweep]``: one row per point, in the points' order, with its parameters, metrics
    and ``error`` (in memory: for small sweeps; :func:`frictionfmu.sweep_study.sweep_to_dir` streams to disk).

    ``engine = "native"`` runs each point's stepping loop in C (:mod:`frictionfmu.native`); use
    :func:`frictionfmu.simulation.resolve_engine` first to report a fallback.
    """
    rows: list[Result] = []
    stream_scenario_sweep(sc, rows.extend, fmi_version=fmi_version, scheduler=scheduler, workers=workers,
                          engine=engine, progress=progress)
    rows.sort(key=lambda r: r["point"])
    return [{k: v for k, v in r.items() if k != "point"} for r in rows]
