"""A sweep on a Dask worker that has only the installed wheel: its own venv, the checkout hidden from it in
its own mount namespace (``installed.hidden_checkout``), the scenario and a user's own FMU file in a folder
under the checkout that the worker cannot see. Tasks carry content, so the sweep runs there, and its rows
equal a serial run in this process bit for bit."""

from __future__ import annotations

import math
import os
import shutil
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cloudpickle
import pytest
from bk_loop import loop_scenario
from conftest import fmu_file
from distributed import Client, LocalCluster
from frictionfmu import sweep
from frictionfmu.scenario import load
from installed import HIDDEN, ROOT, Installed, hidden_checkout, installed, need_root

# the plant is a user's own FMU file, by path (it travels as bytes); the controller one of ours
SWEEP = """
[sweep]
mode = "grid"
metrics = ["final(plant.x)", "max_abs(plant.v)", "rms(plant.x)", "final(ctrl.samples)"]
[sweep.parameters."ctrl.kp"]
values = [-1.0, 0.1, 0.3, 0.5, 1.0, 2.0]
[sweep.parameters."ctrl.tau"]
values = [1e-3, 2e-3, 4e-3]
"""


@pytest.fixture(scope="module")
def inst(testrun_id: str) -> Installed:
    need_root()
    return installed(testrun_id)


@pytest.fixture(scope="module")
def hidden_scenario() -> Iterator[Path]:
    """The scenario and the user's FMU in a folder under the checkout (invisible to the worker)."""
    folder = ROOT / "build" / f"isolated-{os.getpid()}"
    folder.mkdir(parents=True, exist_ok=True)
    user_fmu = folder / "MyPlant.fmu"
    shutil.copy(fmu_file("FrictionMass", 2), user_fmu)
    fmu_file("SampledPController", 2)
    p = folder / "isolated.toml"
    p.write_text(loop_scenario('name = "isolated_loop"\nstop = 0.2\nstep = 1e-3\nfmi_version = 2', SWEEP,
                               plant_fmu=str(user_fmu)))
    try:
        yield p
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture()
def isolated_worker(inst: Installed, tmp_path: Path) -> Iterator[tuple[str, Any]]:
    """A scheduler here and one worker from the wheel's venv with the checkout hidden; yields (address, worker)."""
    cluster = LocalCluster(n_workers=0, scheduler_port=0, dashboard_address=":0", processes=True,
                           silence_logs=40)
    addr = cluster.scheduler_address
    store = tmp_path / "worker-fmu-store"  # the worker's own content-addressed FMU store
    worker = hidden_checkout(inst, [str(inst.python), "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1",
                                    "--nworkers", "1", "--no-dashboard", "--no-nanny"],
                             tmp_path, timeout=0, env={"FRICTIONFMU_FMU_STORE": str(store)}, popen=True)
    try:
        with Client(addr) as c:
            c.wait_for_workers(1, timeout=180)
        yield addr, (worker, store)
    finally:
        worker.terminate()
        try:
            worker.wait(timeout=30)
        except Exception:
            worker.kill()
        cluster.close()


cloudpickle.register_pickle_by_value(sys.modules[__name__])  # _probe runs where this file is not


def _probe() -> dict[str, Any]:
    import frictionfmu
    import frictionfmu.resources

    return {"package": frictionfmu.__file__, "kind": frictionfmu.resources.layout().kind,
            "checkout": sorted(os.listdir(HIDDEN)), "pid": os.getpid()}


def test_sweep_on_a_worker_with_only_the_wheel_equals_the_serial_run(inst: Installed, hidden_scenario: Path,
                                                                     isolated_worker: tuple[str, Any]) -> None:
    addr, (_, store) = isolated_worker
    with Client(addr) as c:
        (info,) = c.run(_probe).values()
    assert info["package"].startswith(str(inst.venv)) and info["kind"] == "installed", info
    assert info["checkout"] == [], f"the worker sees the checkout: {info}"
    sc = load(hidden_scenario)
    t0 = time.perf_counter()
    dist: list[dict[str, Any]] = []
    sweep.stream_scenario_sweep(sc, dist.extend, scheduler=addr, points_per_task=3)
    seconds = time.perf_counter() - t0
    serial: list[dict[str, Any]] = []
    sweep.stream_scenario_sweep(sc, serial.extend, workers=0)
    n = 18
    assert sorted(r["point"] for r in dist) == list(range(n)), "a row is lost or doubled"
    by_point = {r["point"]: r for r in serial}
    for r in dist:
        s = by_point[r["point"]]
        assert r.keys() == s.keys()
        for k in s:  # bit for bit: == on floats, NaN where the serial run has NaN
            assert (isinstance(s[k], float) and math.isnan(s[k]) and math.isnan(r[k])) or r[k] == s[k], (k, r, s)
    failed = sorted(r["point"] for r in dist if r["error"])
    assert failed == [0, 1, 2] and all("kp" in r["error"] for r in dist if r["error"])  # kp = -1 refused
    assert len({r["final(plant.x)"] for r in dist if not r["error"]}) == n - 3  # the points differ
    # the FMU files arrived as bytes into the worker's own store, once, under their content's hash
    assert len(list(store.glob("*.fmu"))) == 2
    print(f"\nisolated worker: {n} points in {seconds:.1f} s")


def test_a_study_under_a_scheduler_sends_its_scenario_as_content(isolated_worker: tuple[str, Any],
                                                                tmp_path: Path) -> None:
    """The Budai & Kovacs map's points (``frictionfmu run ... --scheduler``) on the worker that cannot see the
    checkout: the map scenario travels as a bundle, so every point runs there, equal to this process's run."""
    from frictionfmu.analyses import AnalysisContext
    from frictionfmu.analyses.bk_map_study import _run_points
    from frictionfmu.analyses.bk_runs import MAP_SCENARIO

    addr, _ = isolated_worker
    sc = load(MAP_SCENARIO)  # under the checkout: hidden from the worker
    points = [{"tau": tau, "kp": kp, "fmi_version": 2, "engine": "fmpy", "horizon": 0.05, "steps_per_sample": 1}
              for tau in (1e-3, 4e-3) for kp in (0.05, 0.5)]
    dist, how = _run_points(sc, points, AnalysisContext(tmp_path, scheduler=addr))
    here, how_here = _run_points(sc, points, AnalysisContext(tmp_path, quick=True))
    assert "Dask" in how and "this process" in how_here
    assert [r["error"] for r in dist] == [""] * 4, dist
    for d, h in zip(dist, here, strict=True):  # bit for bit: the same verdicts and numbers
        assert d.keys() == h.keys() and all(d[k] == h[k] or (d[k] != d[k] and h[k] != h[k]) for k in h), (d, h)
    assert dist[1]["sim_growth"] != dist[3]["sim_growth"] and dist[0]["sim_extrema"] == 1  # the points differ
