"""SSP round trip: ``frictionfmu export-ssp`` of an FMI 2.0 scenario, run by fmpy's SSP simulator and, as a
container FMU made by fmu-manipulation-toolbox's ``fmucontainer``, by fmpy's FMU simulator.

The scenario is the open-loop Kim & Singh move (PulseSequencer -> FloatingOscillator) with a displacement
d = 0.12 m that differs from the FMU's default (0.1 m), so a parameter value that did not reach the FMU
would show.

What fmpy's ``simulate_ssp`` computes (fmpy 0.3.32, ``fmpy/ssp/simulation.py``) is a Jacobi scheme: every
connector starts at 0.0; at each step every component gets its inputs from the connector values, all
components step, and only then are outputs copied along the connections; the row labelled ``t_n`` holds
the values *after* the step from ``t_n``, i.e. at ``t_n + h``. Our master instead gives each input the
source's output at the same communication point. For an open chain the two differ by exactly one step
of delay at the start: the plant's input on the first step ``[t0, t0 + h)`` is the connector's 0.0 where
our master gives it ``u(t0) = A0``; from the second step on the sequencer's output after stepping to
``t_n`` is ``u(t_n)`` in both. So the test drives the plant alone with our master's own input record,
delayed by that one step (0 on the first step), and compares row ``n`` of fmpy's result with row
``n + 1`` of ours (the one-step shift of the labels): both are exact, so they agree to round-off. It also
bounds the plain difference to our unmodified master by the effect of the missing impulse ``A0 h``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import fmu_file, missing_tool
from frictionfmu import cli
from frictionfmu.master import run_scenario
from frictionfmu.scenario import FmuSpec, Signal, load

H = 1e-3
TABLE1_PLANT = ("m1 = 80.0, m2 = 100.0, k = 111111.11111111111, c = 0.0, fc = 111.0, fs = 137.0, "
                "x1_0 = 0.0, v1_0 = 0.0, x2_0 = 0.0, v2_0 = 0.0")
TABLE1_MODEL = "m1 = 80.0, m2 = 100.0, k = 111111.11111111111, fc = 111.0, fs = 137.0, u_max = 1000.0"
SCENARIO = f"""
[scenario]
name = "ssp_open_loop"
description = "open-loop three-pulse move, d = 0.12 m"
stop = 1.0
step = {H}
fmi_version = 2

[fmus.ctrl]
fmu = "PulseSequencer"
parameters = {{ {TABLE1_MODEL}, d = 0.12, T1 = 0.1, T2 = 0.2, T3 = 0.3 }}

[fmus.plant]
fmu = "FloatingOscillator"
parameters = {{ {TABLE1_PLANT} }}

[[connections]]
from = "ctrl.u"
to = "plant.u"

[record]
variables = ["ctrl.u", "plant.x1", "plant.v1", "plant.x2"]
"""


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    for name in ("PulseSequencer", "FloatingOscillator"):
        fmu_file(name, 2)
    d = tmp_path_factory.mktemp("ssp")
    toml = d / "open_loop.toml"
    toml.write_text(SCENARIO)
    ssp = d / "open_loop.ssp"
    assert cli.main(["export-ssp", str(toml), "--out", str(ssp)]) == 0
    return toml, ssp


def _fmpy_parameter_set(ssp: Path) -> object:
    """The archive's Component bindings, read by fmpy's own SSD reader, as the one ``instance.variable``
    parameter set fmpy's ``simulate_ssp`` takes (it applies no binding itself)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(str(ssp))  # validates against the SSP 1.0 schema
    params = [Parameter(name=f"{c.name}.{p.name}", type=p.type, value=p.value)
              for c in ssd.system.elements for b in c.parameterBindings for ps in b.parameterValues
              for p in ps.parameters]
    return ParameterSet(name="bindings", parameters=params)


def test_archive_layout_and_parameters(exported: tuple[Path, Path]) -> None:
    toml, ssp = exported
    sc = load(toml)
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
    assert names == {"SystemStructure.ssd", "resources/ctrl.ssv", "resources/plant.ssv",
                     "resources/PulseSequencer.fmu", "resources/FloatingOscillator.fmu"}
    ps = _fmpy_parameter_set(ssp)
    got = {p.name: float(p.value) for p in ps.parameters}  # type: ignore[attr-defined]
    want = {f"{i}.{k}": v for i, f in sc.fmus.items() for k, v in f.parameters.items()}
    assert got == want


def _one_step_delayed_input(sc_file: Path, res: np.ndarray) -> np.ndarray:
    """Our master on the plant alone, driven by the recorded ``ctrl.u`` with 0 on the first step."""
    sc = load(sc_file)
    t, u = res["time"], res["ctrl.u"].copy()
    u[0] = 0.0
    keep = [0, *[n for n in range(1, len(u)) if u[n] != u[n - 1]]]
    plant_only = replace(sc, fmus={"plant": sc.fmus["plant"]}, connections=[],
                         signals=[Signal("plant.u", tuple(float(t[n]) for n in keep),
                                         tuple(float(u[n]) for n in keep))],
                         record=["plant.x1", "plant.v1", "plant.x2"])
    return run_scenario(plant_only)


def test_fmpy_simulate_ssp_matches_master_within_the_jacobi_delay(exported: tuple[Path, Path]) -> None:
    from fmpy.ssp.simulation import simulate_ssp

    toml, ssp = exported
    sc = load(toml)
    ours = run_scenario(sc)
    assert abs(ours["plant.x1"][-1] - 0.12) < 1e-9  # the move itself is right (d from the scenario)
    ps = _fmpy_parameter_set(ssp)  # simulate_ssp applies only what it is given
    theirs = simulate_ssp(str(ssp), start_time=sc.start, stop_time=sc.stop, step_size=sc.step, parameter_set=ps)
    n = min(len(theirs), len(ours) - 1)
    assert n >= len(ours) - 2
    delayed = _one_step_delayed_input(toml, ours)
    for var in ("plant.x1", "plant.v1", "plant.x2"):
        err = np.max(np.abs(theirs[var][:n] - delayed[var][1:n + 1]))
        assert err <= 1e-9 * max(1.0, float(np.max(np.abs(delayed[var])))), (var, err)
    # against our unmodified master: the only difference is the impulse P = A0 h missing on the first step.
    # While both motions slide forward under the same friction it shifts the rigid mode theta by
    # P (t - h/2) / M and excites the flexible mode with |dq| <= P / (M omega) (x1 = theta - (m2/m1) q); once
    # the slower motion sticks, the other slides on for at most P/fc with a relative speed <= P/M.
    m1, m2, k, fc = 80.0, 100.0, 111111.11111111111, 111.0
    M = m1 + m2
    omega = (k * M / (m1 * m2)) ** 0.5
    P = float(ours["ctrl.u"][0]) * sc.step
    bound = P * sc.stop / M + (m2 / m1) * P / (M * omega) + P * P / (M * fc)
    plain = float(np.max(np.abs(theirs["plant.x1"][:n] - ours["plant.x1"][1:n + 1])))
    assert 0.0 < plain <= bound, (plain, bound)


def _fmucontainer() -> str:
    exe = Path(sys.executable).with_name("fmucontainer")
    found = str(exe) if exe.exists() else shutil.which("fmucontainer")
    if not found:
        missing_tool("fmu-manipulation-toolbox is not installed (pip install fmu-manipulation-toolbox==2.0): "
                    "no 'fmucontainer' command")
    return found


def test_fmucontainer_turns_the_ssp_into_a_container_fmu_that_runs_in_fmpy(
        exported: tuple[Path, Path], tmp_path: Path) -> None:
    """fmu-manipulation-toolbox 2.0 reads an SSP's components and connections (its SSD reader handles System,
    Component and Connection elements only): the ParameterBindings are not applied, so the container runs
    its FMUs with their default start values and is compared with our master on the same system with the
    defaults. Unlike fmpy's SSP simulator, the container hands the sequencer's initial output to the plant
    before the first step, so for this open chain its results are our master's to round-off (measured:
    identical, in the default mode as with -sequential)."""
    import fmpy

    exe = _fmucontainer()
    toml, _ = exported
    work = tmp_path / "container"
    work.mkdir()
    # its container exposes the System's connectors: the export's option for tools that read them
    assert cli.main(["export-ssp", str(toml), "--out", str(work / "system.ssp"), "--system-connectors"]) == 0
    proc = subprocess.run([exe, "-container", f"system.ssp:{H}", "-fmu-directory", str(work)],
                          capture_output=True, text=True, timeout=120)
    container = work / "system.fmu"
    if proc.returncode != 0 or not container.exists():
        pytest.fail(f"fmucontainer failed ({proc.returncode}): {proc.stdout[-2000:]} {proc.stderr[-2000:]}")
    sc = load(toml)
    res = fmpy.simulate_fmu(str(container), start_time=sc.start, stop_time=sc.stop, step_size=H,
                            output_interval=H, output=["ctrl_u", "plant_x1", "plant_x2"])
    defaults = replace(sc, fmus={i: FmuSpec(i, f.fmu, {}) for i, f in sc.fmus.items()})
    ours = run_scenario(defaults)
    assert len(res) == len(ours)
    assert np.max(np.abs(res["ctrl_u"] - ours["ctrl.u"])) <= 1e-9 * max(1.0, float(np.max(np.abs(ours["ctrl.u"]))))
    for a, b in (("plant_x1", "plant.x1"), ("plant_x2", "plant.x2")):
        assert np.max(np.abs(res[a] - ours[b])) <= 1e-9, (a, np.max(np.abs(res[a] - ours[b])))
    with_params = run_scenario(sc)  # proves the comparison can tell: the scenario's d moves elsewhere
    assert abs(with_params["plant.x1"][-1] - res["plant_x1"][-1]) > 1e-3
