"""A large sweep of the Budai & Kovacs loop (short runs) on a local Dask cluster, streamed to Parquet.

    .venv/bin/python benchmarks/sweep_scale.py --points 100000 [--workers 2] [--out build/sweep-scale]

Measures, side by side in one run (minutes; not part of ``make bench``):

- **serial**: the same batch function (``frictionfmu.sweep.scenario_batch``) over a sample of the points
  (40 blocks of consecutive points spread across the grid), as plain serial loops in ``--workers``
  processes side by side (no Dask; the same sharing of the cores as the workers': two loops on a 2-core
  machine each run slower than one alone, which is no cost of Dask), half of the sample before and half
  after the Dask run (the shared machine's load changes): wall and CPU time per point; also one loop
  alone in this process;
- **dask**: ``frictionfmu.sweep_study.sweep_to_dir`` on a LocalCluster of ``--workers`` single-threaded
  worker processes (batched tasks, rows streamed to ``sweep.parquet/``): wall time, CPU time of the workers
  and of the client process (which hosts the scheduler), peak RSS of the workers and of the client (sampled
  during the sweep, and its lifetime peak before the check), the client's RSS at 10 % and at the end of the
  sweep (bounded memory: no growth with the rows), rows lost or doubled (read back from the Parquet files,
  as arrays);
- **overhead of Dask per point**: CPU of workers + client against the serial CPU for as many points, also
  net of the idle cluster's own CPU per second (measured for ``--idle-s`` before the sweep: it grows with
  wall time, i.e. with how busy a shared machine is), and the wall-clock form ``workers x wall / serial``;
- **the same, measured inside the sweep** (robust on a shared machine, whose load changes the serial
  figures by tens of percent between two minutes): each worker times its task function (the serial loop
  of its batch: ``scenario_batch``) with its thread's CPU clock and the wall clock; the overhead is what
  the cluster spent beyond that (all worker CPU + client/scheduler CPU, and ``workers x wall``), per the
  time in the task functions.

The grid is ``kp x tau`` (square, ``--points`` rounded to a square); each run is 20 ms of simulated time
(40 communication steps). Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import resource
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.compute as pc
from common import budai_loop
from frictionfmu import bundle, parallel, sweep
from frictionfmu.scenario import Scenario
from frictionfmu.sinks import read_parquet_rows
from frictionfmu.sweep_study import sweep_to_dir

ROOT = Path(__file__).resolve().parents[1]


def _scenario(side: int) -> Scenario:
    """The Budai & Kovacs point A loop (benchmarks/common), 20 ms a run, on a ``side`` x ``side`` grid of kp x tau."""
    grid = {"mode": "grid", "metrics": ["final(plant.x)", "max_abs(plant.x)"],
            "parameters": {"ctrl.kp": {"start": 0.05, "stop": 1.0, "num": side},
                           "ctrl.tau": {"start": 5e-4, "stop": 5e-3, "num": side}}}
    return budai_loop(2, step=5e-4, stop=0.02, record=["plant.x"], name="bk_scale", sweep=grid)


def _cpu(times: os.times_result) -> float:
    return times.user + times.system


def _rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


class _RssSampler(threading.Thread):
    """This process's RSS every ``period`` seconds while the sweep runs: (seconds since start, MiB)."""

    def __init__(self, period: float = 0.5) -> None:
        super().__init__(daemon=True)
        self.period, self.samples, self._stop_ev = period, [(0.0, _rss_mib())], threading.Event()
        self._t0 = time.perf_counter()

    def run(self) -> None:
        while not self._stop_ev.wait(self.period):
            self.samples.append((time.perf_counter() - self._t0, _rss_mib()))

    def stop(self) -> list[tuple[float, float]]:
        self._stop_ev.set()
        self.join()
        return self.samples


def _serial(digest: str, engine: str, blocks: list[tuple[int, int]]) -> tuple[float, float]:
    t0, c0 = time.perf_counter(), _cpu(os.times())
    for start, stop in blocks:
        sweep.scenario_batch(digest, engine, sweep.PointBatch(start, stop))
    return time.perf_counter() - t0, _cpu(os.times()) - c0


def _points(blocks: list[tuple[int, int]]) -> int:
    return sum(stop - start for start, stop in blocks)


_BARRIER: Any = None


def _loop_init(barrier: Any) -> None:
    global _BARRIER
    _BARRIER = barrier


def _loop_process(sc: Scenario, engine: str, blocks: list[tuple[int, int]]) -> tuple[float, float]:
    """In a plain process: the serial loop over ``blocks`` (after a warm-up; started with the other loops)."""
    b = bundle.pack(sc, 2)
    bundle.install(b)
    sweep.scenario_batch(b.digest, engine, sweep.PointBatch(blocks[0][0], blocks[0][0] + 20))
    _BARRIER.wait()
    return _serial(b.digest, engine, blocks)


def _serial_loops(sc: Scenario, engine: str, blocks: list[tuple[int, int]], workers: int) -> tuple[float, float]:
    """Wall and CPU seconds per point of ``workers`` serial loops side by side over shares of ``blocks``."""
    ctx = multiprocessing.get_context("spawn")
    shares = [blocks[k::workers] for k in range(workers)]
    with ctx.Pool(workers, initializer=_loop_init, initargs=(ctx.Barrier(workers),)) as pool:
        got = pool.starmap(_loop_process, [(sc, engine, sh) for sh in shares], chunksize=1)
    return sum(w for w, _ in got) / _points(blocks), sum(c for _, c in got) / _points(blocks)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--serial-sample", type=int, default=5000)
    ap.add_argument("--engine", default="native")
    ap.add_argument("--idle-s", type=float, default=20.0, help="seconds to measure the idle cluster's CPU")
    ap.add_argument("--out", default=str(ROOT / "build" / "sweep-scale"))
    a = ap.parse_args()
    side = round(math.sqrt(a.points))
    n = side * side
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    sc = _scenario(side)

    # serial: the same batch function in this process, over points spread across the grid
    b = bundle.pack(sc, 2)
    bundle.install(b)
    # 40 blocks of consecutive points spread evenly over the grid (every kp row is sampled across the taus)
    blk = max(1, a.serial_sample // 40)
    blocks = [(int(s0), int(s0) + blk) for s0 in np.linspace(0, n - blk, 40).astype(np.int64)]
    sweep.scenario_batch(b.digest, a.engine, sweep.PointBatch(0, 20))  # warm: extract, instantiate, compile
    alone = _serial(b.digest, a.engine, blocks[::4])
    serial_before = _serial_loops(sc, a.engine, blocks[0::2], a.workers)

    # dask: a local cluster, rows streamed to Parquet parts
    from distributed import Client  # lazy: heavy (dask.distributed)

    cluster = parallel.local_cluster(a.workers, fail_fast=True)
    try:
        with Client(cluster) as client:
            # the idle cost of the cluster machinery (heartbeats, monitors) per second, to tell it apart
            # from the cost per task (it grows with wall time, i.e. with how busy the shared machine is)
            i0, ic0, ti = client.run(os.times), _cpu(os.times()), time.perf_counter()
            time.sleep(a.idle_s)
            i1, ic1 = client.run(os.times), _cpu(os.times())
            idle_rate = (sum(_cpu(i1[k]) - _cpu(i0[k]) for k in i1) + ic1 - ic0) / (time.perf_counter() - ti)
            client.run(_instrument)
            w0 = {k: _cpu(v) for k, v in client.run(os.times).items()}
            c_client0 = _cpu(os.times())
            sampler = _RssSampler()
            sampler.start()
            t0 = time.perf_counter()
            so, _ = sweep_to_dir(sc, out / "results", scheduler=cluster.scheduler_address, progress=False,
                                 engine=a.engine, workers=a.workers)
            wall = time.perf_counter() - t0
            c_client = _cpu(os.times()) - c_client0
            rss_trace = sampler.stop()
            w1 = {k: _cpu(v) for k, v in client.run(os.times).items()}
            tasks = client.run(_task_times)
            rss = client.run(resource.getrusage, resource.RUSAGE_SELF)
    finally:
        cluster.close()
    client_peak_before_check = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    serial_after = _serial_loops(sc, a.engine, blocks[1::2], a.workers)
    serial_wall = (serial_before[0] + serial_after[0]) / 2  # per point, one loop's
    serial_cpu = (serial_before[1] + serial_after[1]) / 2
    table = read_parquet_rows(out / "results" / "bk_scale" / "sweep.parquet").select(["point"])
    distinct = pc.count_distinct(table.column("point")).as_py()
    in_range = pc.sum(pc.and_(pc.greater_equal(table.column("point"), 0), pc.less(table.column("point"), n))).as_py()
    worker_cpu = sum(w1[k] - w0.get(k, 0.0) for k in w1)
    task_cpu, task_wall, n_tasks = (sum(t[j] for t in tasks.values()) for j in range(3))
    serial_total_cpu = serial_cpu * n
    res = {
        "points": n, "workers": a.workers, "engine": a.engine, "simulated_s_per_run": 0.02,
        "serial_sample": _points(blocks), "serial_loops": a.workers,
        "serial_wall_us_before_after": [serial_before[0] * 1e6, serial_after[0] * 1e6],
        "serial_alone_wall_cpu_us_per_point": [alone[0] / _points(blocks[::4]) * 1e6,
                                               alone[1] / _points(blocks[::4]) * 1e6],
        "serial_wall_us_per_point": serial_wall * 1e6,
        "serial_cpu_us_per_point": serial_cpu * 1e6,
        "dask_wall_s": wall, "dask_points_per_s": n / wall,
        "worker_cpu_s": worker_cpu, "client_and_scheduler_cpu_s": c_client,
        "overhead_cpu": (worker_cpu + c_client - serial_total_cpu) / serial_total_cpu,
        "overhead_worker_cpu_only": (worker_cpu - serial_total_cpu) / serial_total_cpu,
        "idle_cluster_cpu_s_per_s": idle_rate,
        "overhead_cpu_net_of_idle": (worker_cpu + c_client - idle_rate * wall - serial_total_cpu) / serial_total_cpu,
        "overhead_wall": (a.workers * wall - serial_wall * n) / (serial_wall * n),
        "tasks": n_tasks, "points_per_task": n / max(1, n_tasks),
        "in_task_cpu_us_per_point": task_cpu / n * 1e6, "in_task_wall_us_per_point": task_wall / n * 1e6,
        "overhead_cpu_vs_in_task": (worker_cpu + c_client - task_cpu) / task_cpu,
        "overhead_worker_cpu_vs_in_task": (worker_cpu - task_cpu) / task_cpu,
        "overhead_wall_vs_in_task": (a.workers * wall - task_wall) / task_wall,
        "peak_rss_client_MiB": client_peak_before_check,
        "rss_client_during_sweep_MiB": {"start": rss_trace[0][1], "at_10pct": _at(rss_trace, 0.1 * wall),
                                        "at_50pct": _at(rss_trace, 0.5 * wall), "end": rss_trace[-1][1],
                                        "max": max(r for _, r in rss_trace)},
        "peak_rss_workers_MiB": sorted(r.ru_maxrss / 1024 for r in rss.values()),
        "rows": table.num_rows, "rows_lost": n - distinct, "rows_doubled": table.num_rows - distinct,
        "rows_out_of_range": table.num_rows - in_range,
        "failed": so.failed, "load_average": os.getloadavg(),
        "parquet_MiB": sum(p.stat().st_size for p in (out / "results" / "bk_scale" / "sweep.parquet").glob("*"))
        / 2**20,
    }
    print(json.dumps(res, indent=1))


def _instrument() -> None:
    """In a worker: time every call of the task function (thread CPU and wall), summed in
    ``sweep.bench_task_times`` (CPU s, wall s, calls): the task function looked up by name when a task's
    ``functools.partial`` is unpickled, so every task of the sweep goes through the timer."""
    real = sweep.scenario_batch
    if getattr(real, "timed", False):
        return
    acc = [0.0, 0.0, 0]

    def timed(*args: Any, **kw: Any) -> Any:
        c0, t0 = time.thread_time(), time.perf_counter()
        try:
            return real(*args, **kw)
        finally:
            acc[0] += time.thread_time() - c0
            acc[1] += time.perf_counter() - t0
            acc[2] += 1

    timed.timed = True  # type: ignore[attr-defined]
    sweep.scenario_batch = timed  # type: ignore[assignment]
    sweep.bench_task_times = acc  # type: ignore[attr-defined]


def _task_times() -> list[float]:
    return list(sweep.bench_task_times)  # type: ignore[attr-defined]


def _at(trace: list[tuple[float, float]], t: float) -> float:
    return min(trace, key=lambda s: abs(s[0] - t))[1]


if __name__ == "__main__":
    main()
