"""Sweeps: the [sweep] points, the Dask map against a serial run point for point, failed runs kept with
their errors, the worker-side FMU cache, and ``frictionfmu sweep``."""

from __future__ import annotations

import functools
import math
import pickle
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from bk_loop import loop_scenario, write_loop
from frictionfmu import bundle, cli, parallel, streaming, sweep
from frictionfmu.scenario import load
from frictionfmu.tables import read_rows

# the Budai & Kovacs loop (Table 1 disk with Coulomb friction under sampled P control), 0.2 s; kp = -1 is
# rejected by the controller (kp >= 0), so two grid points fail on purpose
SCENARIO = loop_scenario('name = "sweep_loop"\nstop = 0.2\nstep = 1e-3', """
[record]
variables = ["plant.x", "ctrl.u"]
[[checks]]
name = "inside the start amplitude"
kind = "max_abs"
variable = "plant.x"
reference = 0.0
bound = 0.4000001
[sweep]
mode = "grid"
metrics = ["final(plant.x)", "max_abs(plant.v)", "at(plant.x, 0.1)", "mean(ctrl.u)", "rms(plant.x)",
           "checks_failed", "final(ctrl.samples)"]
[sweep.parameters."ctrl.kp"]
values = [-1.0, 0.1, 0.5, 1.5]
[sweep.parameters."ctrl.tau"]
start = 1e-3
stop = 2e-3
num = 2
""")


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_loop(tmp_path_factory.mktemp("sweep") / "loop.toml", SCENARIO)


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    """A local Dask cluster of 2 single-threaded worker processes, shared by the tests of this module."""
    c = parallel.local_cluster(2, fail_fast=True)
    try:
        yield c.scheduler_address
    finally:
        c.close()


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def test_grid_points_are_the_cartesian_product_first_parameter_slowest(scenario_file: Path) -> None:
    spec = load(scenario_file).sweep_spec
    assert spec is not None and spec.size() == 8
    pts = sweep.sweep_points(spec)
    assert [(p["ctrl.kp"], p["ctrl.tau"]) for p in pts] == [
        (kp, tau) for kp in (-1.0, 0.1, 0.5, 1.5) for tau in (1e-3, 2e-3)]


def test_a_resumed_sweeps_batches_skip_the_done_points_and_stay_a_few_bytes(scenario_file: Path) -> None:
    spec = load(scenario_file).sweep_spec
    assert spec is not None
    src = sweep.PointSource(spec)
    got = list(src.batches(3, sweep.done_mask(src.n, [1, 2, 5])))  # ranges [0, 3) [3, 6) [6, 8)
    assert [b.index().tolist() for b in got] == [[0], [3, 4], [6, 7]] and [len(b) for b in got] == [1, 2, 2]
    assert next(src.batches(3, sweep.done_mask(src.n, [0, 1, 2]))).index().tolist() == [3, 4, 5]  # none empty
    assert all(len(pickle.dumps(b)) < 200 for b in got)  # what a task carries, whatever the batch's size
    assert [s.index().tolist() for s in got[1].singles()] == [[3], [4]]
    want = [(kp, tau) for kp in (-1.0, 0.1, 0.5, 1.5) for tau in (1e-3, 2e-3)]
    cols = src.columns(np.array([3, 4, 7]))
    assert list(zip(cols["ctrl.kp"].tolist(), cols["ctrl.tau"].tolist(), strict=True)) == [want[3], want[4], want[7]]


def test_monte_carlo_points_follow_the_seed(tmp_path: Path) -> None:
    text = SCENARIO.split("[sweep]")[0] + """[sweep]
mode = "monte_carlo"
samples = 500
seed = 7
metrics = ["final(plant.x)"]
[sweep.parameters."ctrl.kp"]
distribution = "uniform"
low = 0.2
high = 0.6
[sweep.parameters."plant.fc"]
distribution = "normal"
mean = 1e-2
std = 1e-3
[sweep.parameters."ctrl.tau"]
distribution = "loguniform"
low = 1e-4
high = 1e-2
"""
    f = tmp_path / "mc.toml"
    f.write_text(text)
    spec = load(f).sweep_spec
    assert spec is not None
    a, b = sweep.sweep_points(spec), sweep.sweep_points(spec)
    assert a == b and len(a) == 500
    kp = np.array([p["ctrl.kp"] for p in a])
    fc = np.array([p["plant.fc"] for p in a])
    tau = np.array([p["ctrl.tau"] for p in a])
    assert kp.min() >= 0.2 and kp.max() < 0.6 and abs(kp.mean() - 0.4) < 0.02
    assert abs(fc.mean() - 1e-2) < 3e-4 and abs(fc.std() - 1e-3) < 2e-4
    assert tau.min() >= 1e-4 and tau.max() < 1e-2
    assert abs(np.log(tau).mean() - 0.5 * (np.log(1e-4) + np.log(1e-2))) < 0.2  # uniform in log
    f.write_text(text.replace("seed = 7", "seed = 8"))
    other = load(f).sweep_spec
    assert other is not None and sweep.sweep_points(other) != a


def test_dask_sweep_equals_serial_point_for_point(scenario_file: Path, cluster: str) -> None:
    sc = load(scenario_file)
    serial = sweep.scenario_sweep(sc, workers=0, progress=False)
    dask = sweep.scenario_sweep(sc, scheduler=cluster, progress=False)
    assert len(serial) == len(dask) == 8
    for s, d in zip(serial, dask, strict=True):
        assert s.keys() == d.keys()
        assert all(_same(s[k], d[k]) for k in s), (s, d)
    failed = [r for r in serial if r["error"]]
    assert [r["ctrl.kp"] for r in failed] == [-1.0, -1.0]
    assert all("kp" in r["error"] and math.isnan(r["final(plant.x)"]) for r in failed)
    ok = [r for r in serial if not r["error"]]
    assert len(ok) == 6 and all(math.isfinite(r["rms(plant.x)"]) for r in ok)
    # an unrecorded Integer output is recorded for its metric: samples at t_j = j tau over 0.2 s
    assert [r["final(ctrl.samples)"] for r in ok] == [201.0, 101.0] * 3
    # the metrics measure something: the gain changes the trajectory
    assert len({round(r["at(plant.x, 0.1)"], 12) for r in ok}) == 6


def test_workers_get_content_once_extract_once_and_reuse_instances(scenario_file: Path, cluster: str) -> None:
    sc = load(scenario_file)
    b = bundle.pack(sc, 2)
    assert b.fmus.keys() == {"plant", "ctrl"} and len(b.blobs) == 2  # the FMU files' bytes travel
    one_per_task = [sweep.PointBatch(i, i + 1) for i in range(8)]  # each point its own task
    rows: list = []
    fn = functools.partial(sweep.scenario_batch, b.digest, "fmpy", with_cache_info=True)
    streaming.stream_map(one_per_task, fn, lambda cols: rows.extend(sweep.row_dicts(cols)), scheduler=cluster,
                         payloads=[bundle.payload(b)])
    rows.sort(key=lambda r: r["point"])
    assert [r["point"] for r in rows] == list(range(8))  # one row per point, none doubled
    good = [r for r in rows if not r["error"]]
    assert len(good) == 6 and rows[0]["error"] and rows[1]["error"]  # kp = -1 (the slowest axis) refused
    assert len({r["worker_pid"] for r in good}) <= 2
    # two FMU files per worker however many points and bundles it ran (content-addressed: the same
    # bytes are the same file), instances reused via reset
    assert {r["worker_extracted"] for r in good} == {2}
    assert {r["worker_instances"] for r in good} == {2}
    assert all(r["worker_bundles"] >= 1 for r in good)


def _square_or_fail(p: dict) -> dict:
    if p["x"] == 3:
        raise ValueError("three is not allowed")
    return {"y": p["x"] ** 2}


def test_generic_run_sweep_keeps_order_and_errors(cluster: str) -> None:
    pts = [{"x": i} for i in range(7)]
    for rows in (parallel.run_sweep(pts, _square_or_fail, scheduler=cluster, progress=False),
                 parallel.run_sweep(pts, _square_or_fail, workers=0, progress=False)):
        assert [r["x"] for r in rows] == list(range(7))
        assert [r.get("y") for r in rows] == [0, 1, 4, None, 16, 25, 36]
        assert rows[3]["error"] == "ValueError: three is not allowed"
        assert all(r["error"] == "" for i, r in enumerate(rows) if i != 3)


def test_cli_sweep_writes_table_and_map_and_fails_on_failed_runs(scenario_file: Path, tmp_path: Path) -> None:
    rc = cli.main(["sweep", str(scenario_file), "--workers", "0", "--out", str(tmp_path), "--no-progress"])
    assert rc == cli.EXIT_FAIL  # two runs failed; they are in the table, not lost
    folder = tmp_path / "sweep_loop"
    rows = read_rows(folder / "sweep.csv")
    assert len(rows) == 8
    assert sum(bool(r["error"]) for r in rows) == 2
    assert (folder / "sweep_map.png").stat().st_size > 10_000
    assert (folder / "sweep.json").exists()
