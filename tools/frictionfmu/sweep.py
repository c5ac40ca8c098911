"""The scenario-driven ``[sweep]`` study, on the batched streaming map of :mod:`frictionfmu.streaming`.

:func:`stream_scenario_sweep` runs a scenario's ``[sweep]`` table (schema in :mod:`frictionfmu.scenario`).
Tasks carry content, not paths: the client packs the parsed scenario and the bytes of its FMU files once
(:mod:`frictionfmu.bundle`, content-addressed), sends that bundle to every worker as a worker plugin, and
each task is then a digest, an engine and a range of point indices (:class:`PointBatch`; the worker computes
the parameter values by :class:`PointSource`, as the client does), its result the batch's metric columns
(a dict of arrays: no object per point). A worker unpacks a bundle once per process, extracts each FMU
once, keeps the instances in a per-process cache and reuses them through ``reset`` for every further
point. Rows come back as batches finish; the same batch function runs in this process for ``workers = 0``,
so a cluster's rows equal a serial run's bit for bit.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm import tqdm

from . import bundle
from .checks import evaluate_all
from .fmu import FmuError
from .parallel import Point, Result
from .plan import scenario_models
from .scenario import Metric, Scenario, ScenarioError, SweepSpec
from .simulation import pool_info, simulate
from .streaming import batch_size, stream_map


# --------------------------------------------------------------------------------------------------
# Points of a [sweep] table
# --------------------------------------------------------------------------------------------------
class PointSource:
    """The parameter values of any points of a sweep, by index, as columns: the one rule for what point
    ``i`` is. A grid is the Cartesian product (first parameter slowest); a Monte Carlo sample is ``samples``
    draws from ``numpy.random.default_rng(seed)``, parameter by parameter (made up front: 8 bytes per run and
    parameter)."""

    def __init__(self, spec: SweepSpec) -> None:
        self.n = spec.size()
        self.refs = [p.ref for p in spec.parameters]
        self._axes: list[np.ndarray] = []
        self._draws: dict[str, np.ndarray] = {}
        if spec.mode == "grid":
            self._axes = [np.asarray(p.values, dtype=float) for p in spec.parameters]
            return
        rng = np.random.default_rng(spec.seed)
        for p in spec.parameters:
            o = p.options
            if p.distribution == "uniform":
                self._draws[p.ref] = rng.uniform(o["low"], o["high"], spec.samples)
            elif p.distribution == "loguniform":
                self._draws[p.ref] = np.exp(rng.uniform(math.log(o["low"]), math.log(o["high"]), spec.samples))
            else:
                self._draws[p.ref] = rng.normal(o["mean"], o["std"], spec.samples)

    def columns(self, index: np.ndarray) -> dict[str, np.ndarray]:
        """Each parameter's values (float64) at the points ``index``."""
        if self._axes:
            idx = np.unravel_index(index, tuple(len(a) for a in self._axes))
            return {r: a[j] for r, a, j in zip(self.refs, self._axes, idx, strict=True)}
        return {r: d[index] for r, d in self._draws.items()}

    def batches(self, size: int, done: np.ndarray | None = None) -> Iterator[PointBatch]:
        """The points not marked in ``done`` (a boolean mask over the sweep), ``size`` consecutive indices at a
        time (fewer where some are done; none empty)."""
        for start in range(0, self.n, size):
            stop = min(start + size, self.n)
            skip = done[start:stop] if done is not None else None
            if skip is None or not skip.any():
                yield PointBatch(start, stop)
            elif not skip.all():
                yield PointBatch(start, stop, np.packbits(skip).tobytes())


@functools.cache
def _source(digest: str) -> PointSource:
    """The point rule of a bundle's sweep, once per process (a Monte Carlo sample is drawn once)."""
    spec = bundle.scenario_of(digest).sweep_spec
    assert spec is not None
    return PointSource(spec)


def done_mask(n: int, done: Iterable[int] | np.ndarray) -> np.ndarray:
    """A boolean mask over ``n`` points, True at the indices in ``done`` (points a resumed sweep skips)."""
    mask = np.zeros(n, dtype=bool)
    idx = np.fromiter(done, dtype=np.int64) if not isinstance(done, np.ndarray) else done.astype(np.int64)
    mask[idx[(idx >= 0) & (idx < n)]] = True
    return mask


@dataclass(frozen=True)
class PointBatch:
    """What one task carries: a range of point indices ``[start, stop)`` less the points marked in ``skip``
    (``numpy.packbits`` of a mask over the range: those a resumed sweep has already), a few dozen bytes
    whatever the batch's size. The worker computes the parameter values from the sweep's rule
    (:class:`PointSource`, from the bundle), exactly as the client does.

    (Tasks must stay small: measured here, the client process of a local cluster (it hosts the scheduler)
    kept every finished task's argument alive, all 800 of an 800-task map, inside ``distributed``, holder
    not found: with the parameter columns inside, ~50 kB per task, +75 MiB over 10^6 points.)
    """

    start: int
    stop: int
    skip: bytes = b""

    def index(self) -> np.ndarray:
        """The indices of the batch's points (int64, ascending)."""
        idx = np.arange(self.start, self.stop, dtype=np.int64)
        if self.skip:
            idx = idx[~np.unpackbits(np.frombuffer(self.skip, dtype=np.uint8), count=len(idx)).astype(bool)]
        return idx

    def __len__(self) -> int:
        return len(self.index()) if self.skip else self.stop - self.start

    def singles(self) -> list[PointBatch]:
        return [PointBatch(int(i), int(i) + 1) for i in self.index()]

    def first(self) -> int:
        return int(self.index()[0])

    def failed(self, error: str) -> Columns:
        """The result of this batch when none of its points could run: ``error`` for each (no metrics)."""
        return {"point": self.index(), "error": [error] * len(self)}


Columns = dict[str, Any]  # "point" (int64 array), metric -> float64 array, "error" (list of str; "" = ok)


def sweep_points(spec: SweepSpec) -> list[Point]:
    """Every run's parameter values, in order (the rule: :class:`PointSource`)."""
    src = PointSource(spec)
    cols = src.columns(np.arange(src.n, dtype=np.int64))
    return [{r: float(c[k]) for r, c in cols.items()} for k in range(src.n)]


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


def scenario_batch(digest: str, engine: str, batch: PointBatch, with_cache_info: bool = False) -> Columns:
    """Run a batch of points of the bundle ``digest`` in this process; the result is columns: ``point`` (the
    indices), each metric (float64, NaN where a run failed) and ``error`` (``"<type>: <message>"`` of a point
    whose run raised, ``""`` when it succeeded).

    ``engine``: ``"fmpy"``, ``"native"`` (the C stepping loop) or ``"auto"``. With ``with_cache_info`` the
    result also has this process's caches after each point (``worker_pid``, ``worker_bundles``,
    ``worker_extracted``, ``worker_instances``, ``worker_masters``).
    """
    sc = bundle.scenario_of(digest)
    spec = sc.sweep_spec
    if spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    v = int(sc.fmi_version)
    index = batch.index()
    n = len(index)
    params = _source(digest).columns(index)
    values = {m.name: np.full(n, math.nan) for m in spec.metrics}
    errors = [""] * n
    info: dict[str, list[int]] = {}
    for k in range(n):
        try:
            for name, x in _run_point(sc, v, {r: float(c[k]) for r, c in params.items()}, engine).items():
                values[name][k] = x
        except Exception as exc:  # a failed point is a result, not a lost task
            errors[k] = f"{type(exc).__name__}: {exc}".strip()
        if with_cache_info:
            for key, val in cache_info().items():
                info.setdefault(f"worker_{key}", []).append(val)
    return {"point": index, **values, "error": errors, **{k: np.asarray(x) for k, x in info.items()}}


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
def stream_scenario_columns(sc: Scenario, on_columns: Callable[[Columns], None], fmi_version: int | None = None,
                            scheduler: str | None = None, workers: int | None = None, engine: str = "fmpy",
                            done: Iterable[int] | np.ndarray = (), points_per_task: int | None = None,
                            progress: bool = False) -> int:
    """Run the points of ``sc``'s ``[sweep]`` not in ``done``; ``on_columns`` gets each finished batch as
    columns (``point`` int64, each parameter and metric float64, ``error`` a list of str) as it finishes.
    Returns the number of points run.

    A task carries a range of point indices (:class:`PointBatch`) and returns columns: the client's work per
    point is a few array element copies, so it stays small against the runs (and its memory bounded: nothing
    per point is kept beyond its batch). ``workers = 0`` runs in this process (same batch function: the reference for a
    cluster's rows).
    """
    spec = sc.sweep_spec
    if spec is None:
        raise ScenarioError(sc.file, "sweep", "the scenario has no [sweep] table")
    v = int(fmi_version or sc.fmi_version)
    check_parameter_names(sc, v)
    digest, payload = bundle.shipped(sc, v)
    src = PointSource(spec)
    mask = done_mask(src.n, done)
    n = src.n - int(mask.sum())
    size = points_per_task or batch_size(n, workers or os.cpu_count() or 1)
    metrics = [m.name for m in spec.metrics]
    bar = tqdm(total=n, disable=not progress, desc="sweep", unit="run", leave=True)

    def columns_of(res: Columns) -> None:
        index = np.asarray(res["point"], dtype=np.int64)
        cols: Columns = {"point": index, **src.columns(index)}
        for m in metrics:
            cols[m] = np.asarray(res[m], dtype=float) if m in res else np.full(len(index), math.nan)
        cols["error"] = list(res["error"])
        on_columns(cols)
        bar.update(len(index))

    fn = functools.partial(scenario_batch, digest, engine)
    try:
        stream_map(src.batches(size, mask), fn, columns_of, scheduler=scheduler, workers=workers,
                   payloads=[payload])
    finally:
        bar.close()
    return n


def row_dicts(cols: Columns) -> list[Result]:
    """Columns as one dict per point (Python ``int`` / ``float`` / ``str`` values): for small sweeps."""
    names = list(cols)
    lists = [c.tolist() if isinstance(c, np.ndarray) else list(c) for c in cols.values()]
    return [dict(zip(names, vals, strict=True)) for vals in zip(*lists, strict=True)]


def stream_scenario_sweep(sc: Scenario, on_rows: Callable[[list[Result]], None], fmi_version: int | None = None,
                          scheduler: str | None = None, workers: int | None = None, engine: str = "fmpy",
                          done: Iterable[int] | np.ndarray = (), points_per_task: int | None = None,
                          progress: bool = False) -> int:
    """:func:`stream_scenario_columns` with each batch as rows (``point``, the parameters, the metrics,
    ``error``: one dict per point): for small sweeps and tests."""
    return stream_scenario_columns(sc, lambda c: on_rows(row_dicts(c)), fmi_version=fmi_version,
                                   scheduler=scheduler, workers=workers, engine=engine, done=done,
                                   points_per_task=points_per_task, progress=progress)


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
