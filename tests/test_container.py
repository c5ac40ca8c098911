"""`frictionfmu export-fmu`: the Budai point A loops as ONE FMU (FMU Container of our FMUs) that a Jacobi importer
runs exactly. In libcosim (Jacobi: the plain loop there turns unstable, test_importers.py) the container's loop
sticks as in our Gauss-Seidel master and the paper: x = -0.0196698444 rad, v = 0 at 2 s (the exact sampled
simulation of analytic/budai_kovacs, independent of the FMUs, gives the stuck position)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bk_loop import loop_scenario, write_loop
from conftest import ROOT, fmu_file
from frictionfmu import cli
from frictionfmu import container as container_mod
from frictionfmu.analytic.budai_kovacs.simulation import simulate_sampled_p_control
from frictionfmu.container import stepping_order
from frictionfmu.simulation import load_scenario, simulate
from libcosim_run import run_in_subprocess

POINT_A = ROOT / "scenarios" / "budai_kovacs_2017" / "point_A.toml"


@pytest.fixture(scope="module")
def container(tmp_path_factory: pytest.TempPathFactory) -> Path:
    for m in ("FrictionMass", "SampledPController"):
        fmu_file(m, 2)
    out = tmp_path_factory.mktemp("container") / "loop.fmu"
    rc = cli.main(["export-fmu", str(POINT_A), "--out", str(out)])
    assert rc == 0 and out.is_file()
    return out


def test_the_sampled_controllers_step_before_their_plants() -> None:
    assert stepping_order(load_scenario(POINT_A)) == ["ctrl", "ctrl_eff", "plant", "plant_eff"]


def test_libcosim_runs_the_container_loop_as_our_master(container: Path, tmp_path: Path) -> None:
    sc = load_scenario(POINT_A)
    rec = ["loop.plant.x", "loop.plant.v", "loop.plant_eff.x"]
    spec = {"step": sc.step, "stop": sc.stop, "connections": [], "record": rec,
            "fmus": {"loop": {"path": str(container), "parameters": {}}}}
    r = run_in_subprocess(spec, tmp_path)
    ref = simulate(sc, 2, "fmpy", record=["plant.x", "plant.v", "plant_eff.x"]).res
    n = len(r["time"])
    p, c = sc.fmus["plant"].parameters, sc.fmus["ctrl"].parameters
    exact = simulate_sampled_p_control(p["m"], p["b"], p["fc"], c["kp"], c["tau"], p["x0"], p["v0"],
                                       round((sc.stop - sc.start) / c["tau"]))
    x_stuck = float(exact.x[-1])  # the exact loop is at rest from before its last sample on
    assert float(exact.v[-1]) == 0.0 and abs(x_stuck - -0.0196698444) <= 1e-10  # the value
    print(f"\nlibcosim, container: x(2 s) = {r['loop.plant.x'][-1]:.12g} rad, v = {r['loop.plant.v'][-1]!r}")
    assert abs(r["loop.plant.x"][-1] - x_stuck) <= 1e-9 and r["loop.plant.v"][-1] == 0.0
    for v in ("plant.x", "plant.v", "plant_eff.x"):
        got, want = r[f"loop.{v}"], ref[v][1:n + 1]
        rel = float(np.max(np.abs(got - want))) / float(np.max(np.abs(want)))
        print(f"  {v}: max |libcosim container - our master| / max |ours| = {rel:.3g}")
        assert rel <= 1e-9, v


def test_the_export_checks_the_order_against_our_master(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """Offered the plants first, the export finds that order off our master and keeps the other one."""
    sc = load_scenario(POINT_A)
    monkeypatch.setattr(container_mod, "stepping_order", lambda sc, v=2: ["plant", "plant_eff", "ctrl", "ctrl_eff"])
    ex = container_mod.export_fmu(sc, tmp_path / "loop.fmu")
    (first, d_first), (second, d_second) = ex.tried
    assert first[0] == "plant" and d_first > 1e-3, ex.tried
    assert ex.order == second and second[0] == "ctrl_eff" and d_second == ex.max_rel_diff <= 1e-9, ex.tried


def test_a_scenario_with_signals_is_refused_naming_the_key(capsys: pytest.CaptureFixture[str],
                                                           tmp_path: Path) -> None:
    chirp = ROOT / "scenarios" / "signals" / "chirp_floating_oscillator.toml"
    assert cli.main(["export-fmu", str(chirp), "--out", str(tmp_path / "loop.fmu")]) == 2
    err = capsys.readouterr().err
    assert "signals" in err and str(chirp.name) in err and not (tmp_path / "loop.fmu").exists(), err


def test_the_export_prints_its_result_and_no_toolbox_or_container_chatter(capfd: pytest.CaptureFixture[str],
                                                                         tmp_path: Path) -> None:
    """fmu-manipulation-toolbox logs every unconnected input (a plant's du) as an error, and the container logs
    "[ERROR] Solver configure...." when fmpy runs it: neither is a problem, so neither reaches the user."""
    f = write_loop(tmp_path / "loop.toml", loop_scenario('name = "quiet"\nstop = 0.02\nstep = 4e-4',
                                                         '[record]\nvariables = ["plant.x", "ctrl.u"]'))
    capfd.readouterr()
    assert cli.main(["export-fmu", str(f), "--out", str(tmp_path / "loop.fmu")]) == 0
    out, err = capfd.readouterr()
    assert err == "" and out.splitlines()[0].startswith(f"{tmp_path / 'loop.fmu'}: 2 FMUs stepped in the order ctrl"), (
        out, err)
    assert len(out.splitlines()) == 2 and "max relative difference of the plants' outputs" in out, out


def test_after_an_export_an_fmu_logging_through_fmpys_defaults_does_not_crash_the_process(tmp_path: Path) -> None:
    """fmpy keeps one process-wide logger proxy: had the export passed its own logger to simulate_fmu, the proxy
    would point at a freed callback afterwards and the next FMU logging through fmpy's defaults (here: a wrong
    GUID at instantiate) would take the process down (SIGSEGV). In a child process, so a crash is seen as one."""
    f = write_loop(tmp_path / "loop.toml", loop_scenario('name = "proxy"\nstop = 0.02\nstep = 4e-4',
                                                         '[record]\nvariables = ["plant.x", "ctrl.u"]'))
    script = f"""
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from frictionfmu import cli, scratch
assert cli.main(["export-fmu", {str(f)!r}, "--out", {str(tmp_path / "loop.fmu")!r}]) == 0
path = {str(fmu_file("FrictionMass", 2))!r}
md = read_model_description(path)
raw = FMU2Slave(guid="{{00000000-0000-0000-0000-000000000000}}", unzipDirectory=str(scratch.unzip(path, "fmu")),
                modelIdentifier=md.coSimulation.modelIdentifier, instanceName="raw")
try:
    raw.instantiate()
except Exception as exc:
    print("refused:", exc)
"""
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "refused: Failed to instantiate model" in r.stdout, (r.returncode, r.stdout,
                                                                                      r.stderr[-2000:])
