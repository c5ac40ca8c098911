"""The generic parallel map: a function over a list of points, on Dask or in this process.

:func:`run_sweep` maps a function over a list of points on a ``dask.distributed`` cluster: by default an
in-process :class:`distributed.LocalCluster` with one single-threaded worker process per core, or an
existing cluster given by its scheduler address. A point whose run raises is kept, with the error text in
its ``error`` field; no point is ever dropped, and results come back in the order of the points.
:func:`run_serial` is the same map in this process (the reference for tests, and the quick path).

This module knows nothing of scenarios or FMUs: the studies (``frictionfmu.sweep``, ``frictionfmu.analyses``)
sit above it.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterable
from typing import Any

import dask.config
from tqdm import tqdm

from . import scratch

Point = dict[str, Any]
Result = dict[str, Any]
Payload = tuple[str, Callable[[Any], None], Any]  # (unique name, setup function, its argument)


def _guarded(fn: Callable[[Point], Result], point: Point) -> Result:
    """Run ``fn(point)``; an exception becomes ``{"error": "<type>: <message>"}``."""
    try:
        out = dict(fn(point))
        out.setdefault("error", "")
        return out
    except Exception as exc:  # a failed point is a result, not a lost task
        return {"error": f"{type(exc).__name__}: {exc}".strip()}


def _merge(point: Point, out: Result) -> Result:
    return {**point, **{k: v for k, v in out.items() if k not in point}}


def _bar(total: int, progress: bool, desc: str) -> Any:
    return tqdm(total=total, disable=not progress, desc=desc, unit="run", leave=True)


def run_serial(points: list[Point], fn: Callable[[Point], Result], progress: bool = True) -> list[Result]:
    """The same as :func:`run_sweep`, in this process without Dask (the reference for tests)."""
    results = []
    with _bar(len(points), progress, "sweep (serial)") as bar:
        for p in points:
            results.append(_merge(p, _guarded(fn, p)))
            bar.update(1)
    return results


# The cluster machinery's own periodic work, slowed or off: an idle 2-worker LocalCluster costs 0.16 CPU s/s
# with Dask's defaults (a 20 ms event-loop tick in every process, a 10 ms sampling profiler in every worker,
# 100 ms memory and 500 ms system monitors, work stealing) and 0.02 with these; measured here, against a
# sweep's 2 CPU s/s of runs that is about 7 % of overhead saved (benchmarks/sweep_scale.py reports the idle rate).
QUIET = {"distributed.admin.tick.interval": "1s", "distributed.worker.profile.enabled": False,
         "distributed.worker.memory.monitor-interval": "1s", "distributed.admin.system-monitor.interval": "2s",
         "distributed.scheduler.work-stealing": False}


def local_cluster(workers: int | None = None, fail_fast: bool = False) -> Any:
    """An in-process ``LocalCluster``: ``workers`` processes (default: the machine's cores), 1 thread each.

    One thread per worker because FMU instances in a worker's cache are not thread-safe; the dashboard
    (if any) listens on a free port, so several clusters on one machine do not collide; its periodic
    bookkeeping is slowed (:data:`QUIET`: it would cost more than a tenth of a short-run sweep); Dask's own
    files and the workers' scratch directories go to a ``frictionfmu-dask-*`` directory of this process
    (:mod:`frictionfmu.scratch`: removed at its exit, also what a killed worker left; Dask would leave a
    ``dask-scratch-space`` folder behind). ``fail_fast``: for
    :func:`frictionfmu.streaming.stream_map`, which handles worker deaths itself (see below); otherwise
    Dask's defaults (a task whose worker died is re-run, up to 3 deaths).
    """
    from distributed import LocalCluster  # lazy: heavy optional (dask.distributed, ~1 s to import)

    if workers is not None and workers < 0:
        raise ValueError(f"workers = {workers}: must be >= 0 (0: the machine's cores)")
    n = workers or os.cpu_count() or 1
    # fail_fast (frictionfmu.streaming): a task whose worker dies is given up at once (KilledWorker) and the
    # client decides (split a batch, retry a point on its own); one task per worker thread at a time, so a
    # dying worker takes down only the task it was running, never a queued neighbour.
    faults = {"distributed.scheduler.allowed-failures": 0, "distributed.scheduler.worker-saturation": 1.0}
    # Dask's files (the scheduler's temporary-directory, the workers' local_directory) and the workers' own scratch
    # directories (scratch.ROOT_ENV) in one directory of this process: removed with it, even a killed worker's
    files = str(scratch.make("dask"))
    with dask.config.set({**QUIET, **(faults if fail_fast else {}), "temporary-directory": files}):
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                            silence_logs=40, local_directory=files, env={scratch.ROOT_ENV: files})


@functools.cache
def _payload_plugin() -> type:
    """A Dask worker plugin class that calls ``setup(payload)`` in every worker process it reaches, and removes
    the worker's scratch directories (:func:`frictionfmu.scratch.remove_all`) when the worker closes."""
    from distributed.diagnostics.plugin import WorkerPlugin  # lazy: heavy optional (dask.distributed)

    class PayloadPlugin(WorkerPlugin):
        idempotent = True  # the name is the content's: registering it again changes nothing

        def __init__(self, name: str, setup: Callable[[Any], None], payload: Any) -> None:
            self.name, self._setup, self._payload = name, setup, payload

        def setup(self, worker: Any) -> None:
            self._setup(self._payload)

        def teardown(self, worker: Any) -> None:
            scratch.remove_all()  # also at the process's exit; a worker may outlive its close (a nanny restart)

    return PayloadPlugin


def send_payloads(client: Any, payloads: Iterable[Payload]) -> None:
    """``setup(payload)`` once in every worker process of ``client``'s cluster, before its tasks, including
    workers that join later (a restarted one): each payload travels once per worker, as a worker plugin."""
    for name, setup, payload in payloads:
        client.register_plugin(_payload_plugin()(name, setup, payload))


def set_up_here(payloads: Iterable[Payload]) -> None:
    """``setup(payload)`` in this process: what a serial run does instead of :func:`send_payloads`."""
    for _, setup, payload in payloads:
        setup(payload)


def run_sweep(points: list[Point], fn: Callable[[Point], Result], scheduler: str | None = None,
              workers: int | None = None, progress: bool = True, payloads: Iterable[Payload] = ()) -> list[Result]:
    """Map ``fn`` over ``points`` on a Dask cluster; one result per point, in the points' order.

    Parameters
    ----------
    points : the inputs, each a dict of plain (picklable) values
    fn : ``point -> dict`` of results; must be picklable (a module-level function, or anything
        cloudpickle handles); it runs in worker processes
    scheduler : address of an existing scheduler (``"tcp://host:8786"``), or None for a local cluster
    workers : size of the local cluster (default: the machine's cores); ``0`` runs serially in this process
    progress : show a tqdm progress bar
    payloads : what ``fn`` needs in every process, sent once per worker (:func:`send_payloads`; set up in
        this process for a serial run), e.g. a scenario's bundle of content: points then name it, not a file

    Returns
    -------
    list of dicts: the point's keys, then ``fn``'s keys, and ``error`` (``""`` when the run succeeded,
    else the exception's type and message; the point's other result keys are then absent).
    """
    if workers == 0 and scheduler is None:
        set_up_here(payloads)
        return run_serial(points, fn, progress)
    from distributed import Client, as_completed  # lazy: heavy (see local_cluster)

    cluster = None
    if scheduler is None:
        cluster = local_cluster(workers)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    results: list[Result | None] = [None] * len(points)
    try:
        send_payloads(client, payloads)
        futures = client.map(_guarded, [fn] * len(points), points, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        with _bar(len(points), progress, "sweep") as bar:
            for fut in as_completed(futures):
                i = index[fut.key]
                try:
                    out = fut.result()
                except Exception as exc:  # the worker died or the task could not be run
                    out = {"error": f"{type(exc).__name__}: {exc}".strip()}
                results[i] = _merge(points[i], out)
                bar.update(1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return [r if r is not None else _merge(points[i], {"error": "no result returned"})
            for i, r in enumerate(results)]
