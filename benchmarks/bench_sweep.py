"""(d) A 100 x 100 stability-map sweep (tau 0.1-5 ms x kp 0.05-1 N m/rad, >= 2 s simulated each), serially
and on Dask with 2 workers, plus the memory an FMU instance costs.

Every point runs the Budai & Kovacs closed loop with communication step h = tau on a NativeMaster that is
built once per process and reset between points (no extraction or instantiation per point). The
per-point result is a crude amplitude ratio (largest |x| over the last 10 % of the horizon over x0);
classifying stability properly is the study's business, not the benchmark's.
"""

from __future__ import annotations

import functools
import json
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from common import ROOT, TABLE1, budai_loop, rss_kib
from frictionfmu.fmu import FmuError, Slave
from frictionfmu.native import NativeMaster
from frictionfmu.scenario import Scenario
from frictionfmu.simulation import simulate_array

HORIZON = 2.0
TAUS = np.linspace(0.1e-3, 5e-3, 100)
KPS = np.linspace(0.05, 1.0, 100)


@functools.lru_cache(maxsize=2)
def _loop(fmi_version: int) -> Scenario:
    return budai_loop(fmi_version, record=["plant.x"])


def point(tau: float, kp: float, fmi_version: int = 2) -> float:
    """Amplitude ratio max |x| / x0 over the last 10 % of a >= 2 s run (inf if the FMU gave up)."""
    n = math.ceil(HORIZON / tau - 1e-9)
    try:
        # the simulation service: one closed loop per process (and FMI version), re-run for every point
        x = simulate_array(_loop(fmi_version), fmi_version, "native", {"ctrl.tau": tau, "ctrl.kp": kp},
                           stop=n * tau, step=tau)["plant.x"]
    except FmuError:
        return math.inf
    return float(np.max(np.abs(x[int(0.9 * n):])) / TABLE1["x0"])


def chunk(points: list[tuple[float, float]], fmi_version: int = 2) -> list[float]:
    return [point(tau, kp, fmi_version) for tau, kp in points]


def timed_chunk(points: list[tuple[float, float]], fmi_version: int = 2) -> tuple[list[float], float, float]:
    """:func:`chunk` with the wall-clock and CPU time it took in its process [s]."""
    t, c = time.perf_counter(), time.process_time()
    out = chunk(points, fmi_version)
    return out, time.perf_counter() - t, time.process_time() - c


def grid() -> list[tuple[float, float]]:
    return [(float(t), float(k)) for t in TAUS for k in KPS]


def serial(fmi_version: int, budget_s: float = 45.0) -> dict[str, Any]:
    """The whole grid serially if a subset says it fits the budget, else the subset extrapolated."""
    pts = grid()
    chunk(pts[:2], fmi_version)  # warm: instantiate once
    sub = [p for i, p in enumerate(pts) if i % 100 in (3, 31, 62, 97)]  # every tau, 4 kp values
    t = time.perf_counter()
    chunk(sub, fmi_version)
    t_sub = time.perf_counter() - t
    estimate = t_sub * len(pts) / len(sub)
    if estimate > budget_s:
        return {"seconds": estimate, "measured": False, "points_timed": len(sub)}
    ratios, wall, cpu = timed_chunk(pts, fmi_version)
    return {"seconds": wall, "cpu_s": cpu, "measured": True, "points_timed": len(pts),
            "subset_estimate": estimate, "ratios": ratios}


def dask(fmi_version: int, n_workers: int = 2, n_chunks: int = 40) -> dict[str, Any]:
    """The whole grid on a dask.distributed LocalCluster (processes, one thread each)."""
    from distributed import Client, LocalCluster

    pts = grid()
    chunks = [pts[i::n_chunks] for i in range(n_chunks)]  # interleaved: every chunk has every tau
    t0 = time.perf_counter()
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40) as cluster, Client(cluster) as client:
        t1 = time.perf_counter()
        futures = client.map(timed_chunk, chunks, fmi_version=fmi_version, pure=False)
        parts = client.gather(futures)
        t2 = time.perf_counter()
    ratios = [0.0] * len(pts)
    for i, (part, _, _) in enumerate(parts):
        ratios[i::n_chunks] = part
    return {"seconds": t2 - t1, "cluster_start_s": t1 - t0, "workers": n_workers, "chunks": n_chunks,
            "task_wall_s": sum(w for _, w, _ in parts), "task_cpu_s": sum(c for _, _, c in parts),
            "ratios": ratios}


def memory(fmi_version: int, n: int = 200) -> dict[str, float]:
    """RSS growth per FrictionMass instance and per closed loop (NativeMaster), in a fresh process."""
    code = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_sweep, json; "
            f"print(json.dumps(bench_sweep._memory_here({fmi_version}, {n})))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(res.stdout.strip().splitlines()[-1])


def _memory_here(fmi_version: int, n: int) -> dict[str, float]:
    path = ROOT / "build" / "fmus" / f"fmi{fmi_version}" / "FrictionMass.fmu"
    first = Slave(path, "plant0")  # loads the library, unpacks once
    first.setup(0.0, None, {})
    first.exit_init()
    keep: list[Any] = [first]
    r0 = rss_kib()
    for i in range(n):
        s = Slave(path, f"plant{i + 1}", unzipdir=first.unzipdir)
        s.setup(0.0, None, {})
        s.exit_init()
        keep.append(s)
    r1 = rss_kib()
    m0 = NativeMaster(_loop(fmi_version), fmi_version=fmi_version)  # a closed loop: 2 instances + the C plan
    m0.run()
    dirs = {i: s.unzipdir for i, s in m0.slaves.items()}
    r2 = rss_kib()
    loops = []
    for i in range(n // 4):
        slaves = {k: Slave(m0.slaves[k].path, f"{k}{i}", unzipdir=d) for k, d in dirs.items()}
        nm = NativeMaster(m0.sc, fmi_version=fmi_version, slaves=slaves)
        nm.run(stop=0.01)
        loops.append(nm)
    r3 = rss_kib()
    return {"kib_per_instance": (r1 - r0) / n, "kib_per_closed_loop": (r3 - r2) / (n // 4), "instances": n}


def run(fmi_version: int = 2, quick: bool = False) -> dict[str, Any]:
    ser = serial(fmi_version, budget_s=10.0 if quick else 45.0)
    dsk = dask(fmi_version)
    mem = memory(fmi_version, n=50 if quick else 200)
    same = None
    if ser.get("ratios") is not None:
        a, b = np.asarray(ser["ratios"]), np.asarray(dsk["ratios"])
        same = bool(np.array_equal(a, b))
    finite = np.isfinite(np.asarray(dsk["ratios"]))
    decayed = float(np.mean(np.asarray(dsk["ratios"])[finite] < 0.5))
    how = "measured" if ser["measured"] else f"extrapolated from {ser['points_timed']}"
    return {"name": "d. 100x100 stability-map sweep (2 s each)",
            "serial_s": ser["seconds"], "serial_measured": ser["measured"], "dask_s": dsk["seconds"],
            "dask_cluster_start_s": dsk["cluster_start_s"], "ratio": ser["seconds"] / dsk["seconds"],
            "target_s": 60.0, "serial_equals_dask": same, "decayed_fraction": decayed,
            "serial_cpu_s": ser.get("cpu_s"), "dask_task_cpu_s": dsk["task_cpu_s"],
            "dask_task_wall_s": dsk["task_wall_s"], **mem,
            "detail": (f"serial {how} points; Dask {dsk['workers']} workers x 1 thread, "
                       f"{dsk['chunks']} chunks "
                       f"(cluster start {dsk['cluster_start_s']:.1f} s not included), CPU in the tasks "
                       f"{dsk['task_cpu_s']:.1f} s over {dsk['task_wall_s']:.1f} s of task time; FMI {fmi_version}")}
