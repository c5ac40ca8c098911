"""The FMUs in importers nobody here wrote give the closed forms: fmi-sim (Rust, strict XML parser; FMI 2.0 and
3.0) and libcosim (the Open Simulation Platform engine, FMI 2.0, fixed-step Jacobi; run in a subprocess).

References are independent of the C code: the slide to rest of FrictionMass from the Python closed forms
(``analytic.budai_kovacs.simulation``), the three-pulse move of FloatingOscillator from Kim & Singh's closed-form
response (``analytic.kim_singh.response``), and for the Jacobi loop in libcosim our master with
coupling = "jacobi" (its exact reference: the same exchange rule, implemented independently).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, fmi_sim, fmu_file
from frictionfmu.analytic import kim_singh as ks
from frictionfmu.analytic.budai_kovacs.simulation import slide_propagate, time_to_rest
from frictionfmu.simulation import load_scenario, simulate
from libcosim_run import run_in_subprocess

# FrictionMass: Budai & Kovacs Table 1 plant, sliding from x0 = 0.7 m at v0 = 20 m/s with u = 0 until it sticks
MASS = {"m": 7.58e-5, "b": 1e-4, "fc": 1.05e-2, "x0": 0.7, "v0": 20.0}
T_REST = time_to_rest(MASS["v0"], -MASS["fc"], MASS["m"], MASS["b"])
X_REST = slide_propagate(MASS["x0"], MASS["v0"], -MASS["fc"], MASS["m"], MASS["b"], T_REST)[0]
REL = 1e-12




def run_fmi_sim(fmu: Path, out: Path, stop: float, step: float, init: dict[str, float],
                inputs: Path | None = None) -> np.ndarray:
    cmd = [fmi_sim(), "--model", str(fmu), "-o", str(out)]
    if inputs is not None:
        cmd += ["-i", str(inputs)]
    cmd += ["co-simulation", "-f", repr(stop), "--step", repr(step), "-n", "0"]
    for k, v in init.items():
        cmd += ["--init-values", f"{k}={v!r}"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    return np.genfromtxt(out, delimiter=",", names=True)


def _assert_slide_to_rest(t: np.ndarray, x: np.ndarray, v: np.ndarray, t_event: float) -> None:
    assert abs(x[-1] - X_REST) <= REL * abs(X_REST), (x[-1], X_REST)
    assert v[-1] == 0.0 and abs(t_event - T_REST) <= REL * T_REST, (t_event, T_REST)
    sliding = t < T_REST
    assert np.all(v[sliding] > 0.0)


@pytest.mark.parametrize("version", (2, 3))
def test_fmi_sim_friction_mass_slides_to_the_closed_form_rest(version: int, tmp_path: Path) -> None:
    r = run_fmi_sim(fmu_file("FrictionMass", version), tmp_path / "out.csv", 0.3, 1e-4, MASS)
    print(f"\nfmi-sim FMI {version}: x_rest = {float(r['x'][-1])!r} (closed form {X_REST!r}), "
          f"t_event = {float(r['t_event'][-1])!r} ({T_REST!r})")
    _assert_slide_to_rest(r["time"], r["x"], r["v"], float(r["t_event"][-1]))
    assert r["mode"][-1] == 0 and r["events"][-1] == 1


@pytest.mark.parametrize("version", (2, 3))
def test_fmi_sim_floating_oscillator_three_pulse_move_from_an_input_csv(version: int, tmp_path: Path) -> None:
    """The move's input u(t) from a CSV (one row per communication point: the value held from it), mass 1
    sliding until Tf and resting at d after: the closed-form response of Kim & Singh Eq. 7, 11."""
    des = ks.design_three_pulse(ks.TABLE1, 0.1, ks.MAIN_TIMES)
    h, stop = 1e-3, 1.0
    t = np.arange(round(stop / h) + 1) * h
    csv = tmp_path / "u.csv"
    rows = zip(t.tolist(), des.u(t).tolist(), strict=True)
    csv.write_text("time,u\n" + "".join(f"{a!r},{b!r}\n" for a, b in rows))
    p = ks.TABLE1
    init = {"m1": p.m1, "m2": p.m2, "k": p.k, "fc": p.fc, "fs": p.fs, "v1_0": 0.0}
    r = run_fmi_sim(fmu_file("FloatingOscillator", version), tmp_path / "out.csv", stop, h, init, csv)
    moving = r["time"] <= des.Tf
    cf = ks.response(des, r["time"][moving])
    e1 = float(np.max(np.abs(r["x1"][moving] - cf.x1)))
    e2 = float(np.max(np.abs(r["x2"][moving] - cf.x2)))
    print(f"\nfmi-sim FMI {version}: max |x1 - closed form| = {e1:.2e} m, |x2 - ...| = {e2:.2e} m (d = 0.1 m); "
          f"rest at {float(r['t_event'][-1])!r} s (Tf = {des.Tf!r} s)")
    assert e1 <= REL * des.d and e2 <= REL * des.d
    assert abs(r["t_event"][-1] - des.Tf) <= REL * des.Tf
    after = ~moving
    assert np.all(np.abs(r["x1"][after] - des.d) <= REL * des.d) and np.all(r["v1"][after] == 0.0)
    assert np.all(np.abs(r["x2"][after] - des.d) <= REL * des.d)


def test_libcosim_friction_mass_alone_slides_to_the_closed_form_rest(tmp_path: Path) -> None:
    rec = ["plant.x", "plant.v", "plant.t_event"]
    spec = {"step": 1e-4, "stop": 0.3, "connections": [], "record": rec,
            "fmus": {"plant": {"path": str(fmu_file("FrictionMass", 2)), "parameters": MASS}}}
    r = run_in_subprocess(spec, tmp_path)
    print(f"\nlibcosim: x_rest = {float(r['plant.x'][-1])!r} (closed form {X_REST!r})")
    _assert_slide_to_rest(r["time"], r["plant.x"], r["plant.v"], float(r["plant.t_event"][-1]))


def test_libcosim_budai_point_a_loop_equals_the_exact_jacobi_reference(tmp_path: Path) -> None:
    """libcosim steps plant and controller, then exchanges (Jacobi): ctrl.u reaches the plant one
    communication step late, which turns point A unstable. Its run equals our master's Jacobi coupling."""
    sc = load_scenario(ROOT / "scenarios" / "budai_kovacs_2017" / "point_A.toml")
    loop = ("plant", "ctrl")
    rec = ["plant.x", "plant.v"]
    spec = {"step": sc.step, "stop": sc.stop, "record": rec,
            "fmus": {i: {"path": str(fmu_file(sc.fmus[i].fmu, 2)), "parameters": dict(sc.fmus[i].parameters)}
                     for i in loop},
            "connections": [[c.src, c.dst] for c in sc.connections if c.dst.split(".")[0] in loop]}
    r = run_in_subprocess(spec, tmp_path)
    ref = simulate(sc, 2, "fmpy", coupling="jacobi", record=rec).res
    n = len(r["time"])
    assert np.allclose(r["time"], ref["time"][1:n + 1], rtol=0, atol=1e-12)
    scale = float(np.max(np.abs(ref["plant.x"])))
    err = float(np.max(np.abs(r["plant.x"] - ref["plant.x"][1:n + 1])))
    print(f"\nlibcosim point A (Jacobi): x(2 s) = {r['plant.x'][-1]:.10g} rad, max |x| = {scale:.6g} rad; "
          f"max |x - Jacobi reference| = {err:.2e} rad")
    assert err <= REL * scale
    assert scale > 100.0  # the one-step delay destabilises the loop (ours, Gauss-Seidel, sticks at 0.4 rad max)
