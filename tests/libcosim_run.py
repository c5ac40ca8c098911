"""Run FMI 2.0 co-simulation FMUs in libcosim (the Open Simulation Platform engine, through libcosimpy) and print
what it recorded, as JSON. Run as a subprocess (libcosim aborts the process on some inputs, e.g. FMI 3 FMUs).

    python tests/libcosim_run.py SPEC.json OUT.json  ->  OUT.json: {"time": [...], "inst.var": [...], ...}

SPEC: {"step": h [s], "stop": t_end [s], "fmus": {inst: {"path": "...fmu", "parameters": {name: value}}},
"connections": [["src.out", "dst.in"], ...], "record": ["inst.var", ...]}. libcosim steps every FMU with the
fixed step h (integer nanoseconds) and then exchanges the outputs (Jacobi); parameters are its initial values.
Every communication point after the first step is recorded (the observer's last values after each step).
libcosim logs to stdout, hence the output file.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np


def run_in_subprocess(spec: dict[str, Any], tmp: Path) -> dict[str, np.ndarray]:
    """:func:`run` in a child process (files in ``tmp``); its failure fails with libcosim's output."""
    (tmp / "spec.json").write_text(json.dumps(spec))
    here = Path(__file__).resolve()
    p = subprocess.run([sys.executable, str(here), str(tmp / "spec.json"), str(tmp / "out.json")],
                       capture_output=True, text=True, timeout=300,
                       env={**os.environ, "PYTHONPATH": str(here.parents[1] / "tools")})
    if p.returncode != 0:
        raise AssertionError(f"libcosim run failed: {p.stdout[-2000:]} {p.stderr[-2000:]}")
    return {k: np.asarray(v) for k, v in json.loads((tmp / "out.json").read_text()).items()}


def run(spec: dict[str, Any]) -> dict[str, list[float]]:
    """libcosim's run of SPEC (in this process: call it in the child only)."""
    # lazy: libcosim's C++ engine is loaded only in the child process, never in the test process
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    h_ns = round(float(spec["step"]) * 1e9)
    n_steps = round(float(spec["stop"]) * 1e9 / h_ns)
    ex = CosimExecution.from_step_size(h_ns)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index: dict[str, int] = {}
    variables: dict[str, dict[str, tuple[int, CosimVariableType]]] = {}
    for inst, f in spec["fmus"].items():
        i = ex.add_local_slave(CosimLocalSlave(fmu_path=str(Path(f["path"]).resolve()), instance_name=inst))
        index[inst] = i
        variables[inst] = {v.name.decode(): (v.reference, CosimVariableType(v.type)) for v in ex.slave_variables(i)}
        for name, value in f.get("parameters", {}).items():
            vr, t = variables[inst][name]
            if t == CosimVariableType.REAL:
                ok = ex.real_initial_value(i, vr, float(value))
            elif t == CosimVariableType.INTEGER:
                ok = ex.integer_initial_value(i, vr, int(value))
            else:
                ok = ex.boolean_initial_value(i, vr, bool(value))
            if not ok:
                raise RuntimeError(f"libcosim refused the initial value {inst}.{name} = {value}")
    for src, dst in spec["connections"]:
        (si, sv), (di, dv) = (s.split(".", 1) for s in (src, dst))
        (svr, t), (dvr, _) = variables[si][sv], variables[di][dv]
        if t != CosimVariableType.REAL:  # libcosimpy 0.0.6's connect_integer_variables is broken (AttributeError)
            raise ValueError(f"{src} -> {dst}: only Real connections are supported here")
        if ex.connect_real_variables(index[si], svr, index[di], dvr) != 0:  # returns a status, 0 = success
            raise RuntimeError(f"libcosim refused the connection {src} -> {dst}")
    refs = [(r, *r.split(".", 1)) for r in spec["record"]]  # "instance.variable" (the variable may hold dots)
    rec = [(r, index[inst], *variables[inst][var]) for r, inst, var in refs]
    out: dict[str, list[float]] = {"time": [], **{r: [] for r, *_ in rec}}

    def sample(t: float) -> None:
        out["time"].append(t)
        for r, i, vr, t_ in rec:
            get = obs.last_real_values if t_ == CosimVariableType.REAL else obs.last_integer_values
            out[r].append(float(get(i, [vr])[0]))

    if not ex.step(1):  # initialization, then the first step [0, h]
        raise RuntimeError("libcosim: the first step failed")
    for n in range(1, n_steps):
        sample(n * h_ns * 1e-9)
        if not ex.step(1):
            raise RuntimeError(f"libcosim: the step from t = {n * h_ns * 1e-9} s failed")
    sample(n_steps * h_ns * 1e-9)
    return out


if __name__ == "__main__":
    Path(sys.argv[2]).write_text(json.dumps(run(json.loads(Path(sys.argv[1]).read_text()))))
