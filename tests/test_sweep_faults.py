"""Sweeps that lose nothing: a worker SIGKILLed mid-sweep, a point that kills its worker process, Ctrl-C and
``--resume``. Every row exactly once; values equal to a serial run of the same points bit for bit."""

from __future__ import annotations

import csv
import math
import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import dask.config
import pytest
from bk_loop import loop_scenario, write_loop
from frictionfmu import cli, parallel, sinks, streaming, sweep
from frictionfmu.scenario import load

# the Budai & Kovacs loop, 0.1 s; kp = -1 is refused by the controller (a failed point, kept with its error)
SCENARIO = loop_scenario('name = "faults_loop"\nstop = 0.1\nstep = 1e-3\nfmi_version = 2', """
[sweep]
mode = "grid"
metrics = ["final(plant.x)", "max_abs(plant.v)", "rms(plant.x)"]
[sweep.parameters."ctrl.kp"]
values = [-1.0, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0]
[sweep.parameters."ctrl.tau"]
values = [1e-3, 2e-3, 4e-3]
""")
N = 30


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_loop(tmp_path_factory.mktemp("faults") / "loop.toml", SCENARIO)


@pytest.fixture(scope="module")
def serial(scenario_file: Path) -> dict[int, dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    sweep.stream_scenario_sweep(load(scenario_file), rows.extend, workers=0)
    assert sorted(r["point"] for r in rows) == list(range(N))
    return {r["point"]: r for r in rows}


def _same(a: Any, b: Any) -> bool:
    return (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)) or a == b


def _assert_equal_to_serial(rows: list[dict[str, Any]], serial: dict[int, dict[str, Any]], n: int = N) -> None:
    points = [int(r["point"]) for r in rows]
    assert sorted(points) == list(range(n)), f"lost {set(range(n)) - set(points)}, doubled " \
                                             f"{sorted(p for p in set(points) if points.count(p) > 1)}"
    for r in rows:
        s = serial[int(r["point"])]
        assert all(_same(float(r[k]) if k != "error" else r[k], s[k]) for k in s if k != "point"), (r, s)


@pytest.fixture()
def cluster() -> Iterator[Any]:
    c = parallel.local_cluster(2, fail_fast=True)
    try:
        yield c
    finally:
        c.close()


def test_sigkilled_worker_mid_sweep_loses_no_row_and_doubles_none(scenario_file: Path, cluster: Any,
                                                                 serial: dict[int, dict[str, Any]]) -> None:
    from distributed import Client

    with Client(cluster) as c:
        pids = c.run(os.getpid)
    assert len(pids) == 2
    victim = next(iter(pids.values()))
    rows: list[dict[str, Any]] = []
    killed: list[int] = []

    def on_rows(batch: list[dict[str, Any]]) -> None:
        rows.extend(batch)
        if not killed:  # the first batch is back, the others are queued or running on both workers
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    sweep.stream_scenario_sweep(load(scenario_file), on_rows, scheduler=cluster.scheduler_address,
                                points_per_task=2)
    assert killed
    with Client(cluster) as c:  # the nanny restarted the killed worker: the sweep really lost a process
        assert victim not in c.run(os.getpid).values()
    _assert_equal_to_serial(rows, serial)
    failed = [r for r in rows if r["error"]]
    assert [r["ctrl.kp"] for r in failed] == [-1.0] * 3 and all("kp" in r["error"] for r in failed)


def _dies_at_13(batch: streaming.PointList) -> streaming.Rows:
    """Like an FMU that crashes its process: SIGKILL to itself at point 13."""
    out = []
    for i, p in batch:
        if i == 13:
            os.kill(os.getpid(), signal.SIGKILL)
        out.append((i, {"y": p["x"] * 2.0, "error": ""}))
    return out


def test_point_that_kills_its_worker_is_that_points_error_after_bounded_retries(cluster: Any) -> None:
    points = [(i, {"x": float(i)}) for i in range(16)]
    rows: list[tuple[int, dict[str, Any]]] = []
    streaming.stream_map(streaming.batches(points, 4), _dies_at_13, rows.extend,
                         scheduler=cluster.scheduler_address)
    assert sorted(i for i, _ in rows) == list(range(16))  # its batch's neighbours finished too
    got = dict(rows)
    assert "worker process died each time" in got[13]["error"] and "KilledWorker" in got[13]["error"]
    assert f"({streaming.SINGLE_RUNS} runs on its own" in got[13]["error"]
    assert all(got[i] == {"y": 2.0 * i, "error": ""} for i in range(16) if i != 13)


def test_ctrl_c_leaves_a_consistent_partial_result_and_resume_runs_only_the_missing_points(
        scenario_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        serial: dict[int, dict[str, Any]]) -> None:
    ran: list[float] = []
    real_run_point = sweep._run_point

    def counting(sc: Any, v: int, params: dict[str, float], engine: str) -> dict[str, Any]:
        ran.append(params["ctrl.kp"])
        return real_run_point(sc, v, params, engine)

    monkeypatch.setattr(sweep, "_run_point", counting)
    real_write = sinks.CsvRows.write
    calls = []

    def interrupted_write(self: sinks.CsvRows, rows: list[dict[str, Any]]) -> None:
        real_write(self, rows)
        calls.append(len(rows))
        if len(calls) == 3:
            raise KeyboardInterrupt  # Ctrl-C while the client waits for the fourth batch

    monkeypatch.setattr(sinks.CsvRows, "write", interrupted_write)
    args = ["sweep", str(scenario_file), "--workers", "0", "--out", str(tmp_path), "--no-progress",
            "--points-per-task", "4"]
    assert cli.main(args) == cli.EXIT_INTERRUPTED
    path = tmp_path / "faults_loop" / "sweep.csv"
    with open(path, newline="") as f:
        partial = list(csv.DictReader(f))
    assert [int(r["point"]) for r in partial] == list(range(12))  # 3 whole batches, nothing half-written
    _assert_equal_to_serial(partial, serial, n=12)
    assert len(ran) == 12
    monkeypatch.setattr(sinks.CsvRows, "write", real_write)
    with open(path, "a") as f:
        f.write("12,0.3,0.00")  # a line a killed client cut short: dropped on resume
    ran.clear()
    assert cli.main([*args, "--resume"]) == cli.EXIT_FAIL  # the kp = -1 points failed, as in the serial run
    assert len(ran) == N - 12 and ran == [serial[i]["ctrl.kp"] for i in range(12, N)]
    with open(path, newline="") as f:
        full = list(csv.DictReader(f))
    _assert_equal_to_serial(full, serial)
    assert [int(r["point"]) for r in full] == list(range(N))  # in order once complete


def test_a_cluster_left_without_workers_ends_the_sweep_instead_of_hanging(tmp_path: Path) -> None:
    from distributed import LocalCluster

    with dask.config.set({"temporary-directory": str(tmp_path)}):  # its scheduler's files: not in TMPDIR
        empty = LocalCluster(n_workers=0, dashboard_address=":0", silence_logs=40)
    with empty:
        rows: list[tuple[int, dict[str, Any]]] = []
        t0 = time.perf_counter()
        with pytest.raises(streaming.NoWorkersError, match="no worker in the cluster"):
            streaming.stream_map([[(0, {"x": 1.0})]], _dies_at_13, rows.extend, scheduler=empty.scheduler_address,
                                 no_worker_timeout=2 * streaming.WATCH_S)
        assert time.perf_counter() - t0 < 60 and rows == []
