"""A large sweep of the Budai & Kovacs loop (short runs) on a local Dask cluster, streamed to Parquet.

    .venv/bin/python benchmarks/sweep_scale.py --points 100000 [--workers 2] [--out build/sweep-scale]

Measures, side by side in one run (minutes; not part of ``make bench``):

- **serial**: the same batch function (``frictionfmu.sweep.scenario_batch``) over a sample of the points in
  this process: wall and CPU time per point;
- **dask**: ``frictionfmu.sweep_study.sweep_to_dir`` on a LocalCluster of ``--workers`` single-threaded
  worker processes (batched tasks, rows streamed to ``sweep.parquet/``): wall time, CPU time of the workers
  and of the client process (which hosts the scheduler), peak RSS of client and workers, rows lost or
  doubled (read back from the Parquet files);
- **overhead of Dask per point**: CPU of workers + client against the serial CPU for as many points, also
  net of the idle cluster's own CPU per second (measured for ``--idle-s`` before the sweep: it grows with
  wall time, i.e. with how busy a shared machine is), and the wall-clock form ``workers x wall / serial``.

The grid is ``kp x tau`` (square, ``--points`` rounded to a square); each run is 20 ms of simulated time
(40 communication steps). Prints one JSON object.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import resource
import time
from pathlib import Path

from frictionfmu import bundle, parallel, sweep
from frictionfmu.scenario import load
from frictionfmu.sinks import read_parquet_rows
from frictionfmu.sweep_study import sweep_to_dir

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = """
[scenario]
name = "bk_scale"
start = 0.0
stop = 0.02
step = 5e-4
fmi_version = 2
[fmus.plant]
fmu = "FrictionMass"
parameters = {{ m = 7.58e-5, b = 1e-4, fc = 1.05e-2, fs = 1.05e-2, x0 = 0.4, v0 = 0.0 }}
[fmus.ctrl]
fmu = "SampledPController"
parameters = {{ kp = 0.5, tau = 2e-3, x_ref = 0.0 }}
[[connections]]
from = "plant.x"
to = "ctrl.x"
[[connections]]
from = "ctrl.u"
to = "plant.u"
[record]
variables = ["plant.x"]
[sweep]
mode = "grid"
metrics = ["final(plant.x)", "max_abs(plant.x)"]
[sweep.parameters."ctrl.kp"]
start = 0.05
stop = 1.0
num = {side}
[sweep.parameters."ctrl.tau"]
start = 5e-4
stop = 5e-3
num = {side}
"""


def _cpu(times: os.times_result) -> float:
    return times.user + times.system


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
    scen = out / "bk_scale.toml"
    scen.write_text(SCENARIO.format(side=side))
    sc = load(scen)

    # serial: the same batch function in this process, over points spread across the grid
    b = bundle.pack(sc, 2)
    bundle.install(b)
    spec = sc.sweep_spec
    assert spec is not None
    step = max(1, n // a.serial_sample)
    sample = list(itertools.islice(sweep.iter_points(spec), 0, n, step))[: a.serial_sample]
    sweep.scenario_batch(b.digest, a.engine, sample[:20])  # warm: extract, instantiate, compile
    t0, c0 = time.perf_counter(), _cpu(os.times())
    sweep.scenario_batch(b.digest, a.engine, sample)
    serial_wall = (time.perf_counter() - t0) / len(sample)
    serial_cpu = (_cpu(os.times()) - c0) / len(sample)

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
            w0 = {k: _cpu(v) for k, v in client.run(os.times).items()}
            c_client0 = _cpu(os.times())
            t0 = time.perf_counter()
            so, _ = sweep_to_dir(sc, out / "results", scheduler=cluster.scheduler_address, progress=False,
                                 engine=a.engine, workers=a.workers)
            wall = time.perf_counter() - t0
            c_client = _cpu(os.times()) - c_client0
            w1 = {k: _cpu(v) for k, v in client.run(os.times).items()}
            rss = client.run(resource.getrusage, resource.RUSAGE_SELF)
    finally:
        cluster.close()
    table = read_parquet_rows(out / "results" / "bk_scale" / "sweep.parquet")
    points = table.column("point").to_pylist()
    worker_cpu = sum(w1[k] - w0.get(k, 0.0) for k in w1)
    serial_total_cpu = serial_cpu * n
    res = {
        "points": n, "workers": a.workers, "engine": a.engine, "simulated_s_per_run": 0.02,
        "serial_sample": len(sample), "serial_wall_us_per_point": serial_wall * 1e6,
        "serial_cpu_us_per_point": serial_cpu * 1e6,
        "dask_wall_s": wall, "dask_points_per_s": n / wall,
        "worker_cpu_s": worker_cpu, "client_and_scheduler_cpu_s": c_client,
        "overhead_cpu": (worker_cpu + c_client - serial_total_cpu) / serial_total_cpu,
        "overhead_worker_cpu_only": (worker_cpu - serial_total_cpu) / serial_total_cpu,
        "idle_cluster_cpu_s_per_s": idle_rate,
        "overhead_cpu_net_of_idle": (worker_cpu + c_client - idle_rate * wall - serial_total_cpu) / serial_total_cpu,
        "overhead_wall": (a.workers * wall - serial_wall * n) / (serial_wall * n),
        "peak_rss_client_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "peak_rss_workers_MiB": sorted(r.ru_maxrss / 1024 for r in rss.values()),
        "rows": table.num_rows, "rows_lost": n - len(set(points)), "rows_doubled": len(points) - len(set(points)),
        "failed": so.failed, "load_average": os.getloadavg(),
        "parquet_MiB": sum(p.stat().st_size for p in (out / "results" / "bk_scale" / "sweep.parquet").glob("*"))
        / 2**20,
    }
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
