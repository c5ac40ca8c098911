"""A batched, streaming map on Dask that loses no point: for sweeps of any size.

A batch is a group of numbered points (any :class:`Splittable`: a list of ``(index, point)`` pairs,
:class:`PointList`, or the columns of :class:`frictionfmu.sweep.PointBatch`); one task per batch keeps
Dask's per-task cost small against short runs. :func:`stream_map` keeps only a bounded number of batches
in flight (batches are drawn from an iterator as others finish, so neither the client nor the scheduler
holds the whole sweep), and hands each finished batch's result (what ``fn`` returned for it: e.g. a few
columns of numbers, cheap to send and to write) to ``on_rows`` as it finishes, once.

Faults:

- a worker process that dies (killed, out of memory) loses its running batch; the scheduler gives it up
  (``KilledWorker``: at once on ``frictionfmu.parallel.local_cluster(fail_fast=True)``, after its ``allowed-failures``
  on another scheduler) and the batch is split into single points, each run again on its own; every
  point still finishes once, so no row is lost or doubled;
- a single point whose worker dies twice more (an FMU that crashes its process) ends as that point's
  error (bounded: its batch's run, then two runs of its own) while its neighbours finish normally (the
  second run of its own spares a neighbour that a scheduler had queued on the same dying worker);
- a cluster left without any worker (nothing restarts them) for ``no_worker_timeout`` seconds ends the
  map with :class:`NoWorkersError` instead of waiting forever;
- Ctrl-C (``KeyboardInterrupt``) cancels what is in flight and propagates; every batch handed to
  ``on_rows`` before it is complete, so the caller's files hold a consistent partial result.

This module knows nothing of scenarios or FMUs (``fn`` does); what every worker process needs before
its first task (e.g. a sweep's bundle of scenario and FMU files) goes in ``payloads``: each is sent once,
as a Dask worker plugin, to every worker, including those that join later (a restarted one).
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol, Self

from .parallel import Payload, local_cluster, send_payloads, set_up_here

Point = dict[str, Any]
Result = dict[str, Any]
Rows = list[tuple[int, Result]]


class Splittable(Protocol):
    """What :func:`stream_map` needs of a batch: its size, its single points, the result of a batch none of
    whose points could run, and the index of its first point (which names a single point)."""

    def __len__(self) -> int: ...

    def singles(self) -> list[Self]: ...

    def failed(self, error: str) -> Any: ...

    def first(self) -> int: ...


class PointList(list[tuple[int, Point]]):
    """A batch as a list of ``(index, point)``; its result is a list of ``(index, result dict)``."""

    def singles(self) -> list[PointList]:
        return [PointList([pt]) for pt in self]

    def failed(self, error: str) -> Rows:
        return [(i, {"error": error}) for i, _ in self]

    def first(self) -> int:
        return int(self[0][0])


WATCH_S = 5.0  # how often a client with nothing finished asks the scheduler whether any worker is left


class NoWorkersError(RuntimeError):
    """The cluster had no worker for longer than ``no_worker_timeout``: the sweep stops instead of hanging."""


SINGLE_RUNS = 2  # runs on its own after which a point whose worker dies each time is reported as an error


def batch_size(n_points: int, workers: int, target_tasks_per_worker: int = 50, cap: int = 2000) -> int:
    """Points per task: about ``target_tasks_per_worker`` tasks per worker, at most ``cap`` points each.

    Enough tasks for load balance, streaming and cheap re-runs after a fault; few enough that Dask's
    cost per task (about a millisecond) stays small against the runs it carries.
    """
    return max(1, min(cap, math.ceil(n_points / max(1, workers * target_tasks_per_worker))))


def batches(points: Iterable[tuple[int, Point]], size: int) -> Iterator[PointList]:
    it = iter(points)
    while chunk := PointList(itertools.islice(it, size)):
        yield chunk


def _splittable(b: Any) -> Splittable:
    return PointList(b) if type(b) is list else b


def _died(batch: Splittable, exc: BaseException) -> Any:
    return batch.failed(f"the worker process died each time this point ran ({SINGLE_RUNS} runs on its own "
                        f"after its batch's): {type(exc).__name__}: {exc}".strip())


def run_batches_serial(batch_iter: Iterable[Any], fn: Callable[[Any], Any], on_rows: Callable[[Any], None]) -> None:
    """The same map in this process, batch after batch (the reference for tests, and ``workers = 0``)."""
    for b in batch_iter:
        on_rows(fn(_splittable(b)))


def stream_map(batch_iter: Iterable[Any], fn: Callable[[Any], Any], on_rows: Callable[[Any], None],
               scheduler: str | None = None, workers: int | None = None, payloads: Iterable[Payload] = (),
               in_flight_per_thread: int = 4, no_worker_timeout: float = 300.0) -> None:
    """Run ``fn`` over batches on a Dask cluster, ``on_rows`` for each finished batch (see the module doc).

    batch_iter : :class:`Splittable` batches (a plain list of ``(index, point)`` is taken as a :class:`PointList`)
    scheduler : address of an existing scheduler, or None for a local cluster of ``workers`` processes
    workers : local cluster size (default: the machine's cores); ``0`` runs serially in this process
    payloads : ``(name, setup, payload)``: ``setup(payload)`` runs once in every worker process before its
        tasks (in this process too for a serial run)
    no_worker_timeout : seconds without any worker after which :class:`NoWorkersError` ends the map (the
        rows handed over so far stay valid)
    """
    if workers == 0 and scheduler is None:
        set_up_here(payloads)
        run_batches_serial(batch_iter, fn, on_rows)
        return
    from distributed import Client, wait  # lazy: heavy optional (dask.distributed)
    from distributed.scheduler import KilledWorker  # lazy: as above

    cluster = None
    if scheduler is None:
        cluster = local_cluster(workers, fail_fast=True)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    pending: dict[str, tuple[Splittable, Any]] = {}
    strikes: dict[int, int] = {}  # point index -> its runs on its own that killed the worker
    try:
        send_payloads(client, payloads)
        threads = max(1, sum(client.nthreads().values()) or (workers or os.cpu_count() or 1))
        window = threads * in_flight_per_thread
        source: Iterator[Any] | None = iter(batch_iter)
        retry: list[Splittable] = []  # single points split off a batch that killed its workers

        def submit(b: Splittable) -> Any:
            f = client.submit(fn, b, pure=False)
            pending[f.key] = (b, f)
            return f

        def next_batch() -> Splittable | None:
            nonlocal source
            if retry:
                return retry.pop()
            b = next(source, None) if source is not None else None
            if b is None:
                source = None
                return None
            return _splittable(b)

        while len(pending) < window and (b := next_batch()) is not None:
            submit(b)
        no_workers_s = 0.0
        while pending:
            try:
                done = wait([f for _, f in pending.values()], timeout=WATCH_S, return_when="FIRST_COMPLETED").done
            except TimeoutError:  # nothing finished for WATCH_S: is anyone left to run it?
                no_workers_s = 0.0 if client.scheduler_info().get("workers") else no_workers_s + WATCH_S
                if no_workers_s >= no_worker_timeout:
                    raise NoWorkersError(f"no worker in the cluster for {no_workers_s:.0f} s with {len(pending)} "
                                         f"tasks unfinished; every finished row is kept") from None
                continue
            for fut in done:
                b, _ = pending.pop(fut.key)
                rows: Any = None
                try:
                    rows = fut.result()
                except KilledWorker as exc:
                    if len(b) > 1:
                        retry.extend(b.singles())
                    else:
                        i = b.first()
                        strikes[i] = strikes.get(i, 0) + 1
                        if strikes[i] < SINGLE_RUNS:
                            retry.append(b)
                        else:
                            rows = _died(b, exc)
                except Exception as exc:  # the task could not run at all (fn guards each point itself)
                    rows = b.failed(f"{type(exc).__name__}: {exc}".strip())
                fut.release()
                if rows is not None:
                    on_rows(rows)
            while len(pending) < window and (b := next_batch()) is not None:
                submit(b)
    finally:
        if pending:  # interrupted: nothing left running for a client that is gone
            client.cancel([f for _, f in pending.values()])
        client.close()
        if cluster is not None:
            cluster.close()
