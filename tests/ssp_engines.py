"""Other tools' SSP engines, driven as a user would, for the SSP tests.

- :func:`run_libcosim`: libcosim 0.0.6 (libcosimpy) loads the archive with ``CosimExecution.from_ssp_file(path)``
  (no step argument: the SSD's OSP annotation gives the algorithm and its step), steps it ``n`` times and
  reads the recorded variables and the parameters back from the running FMUs with a last-value observer
  (``fmi2GetReal`` / ``fmi2GetInteger`` on the instances). It runs in a child process (``python
  ssp_engines.py ARCHIVE SPEC.json OUT.json``): libcosim can take the process down with it.
- :func:`run_fmpy`: fmpy 0.3.32's ``simulate_ssp``. It applies no ParameterBinding of the archive; it takes one
  ``parameter_set`` of ``instance.variable`` names, and matches it to a component by the bare prefix of the
  name (``name.startswith(component)``), so component ``plant`` also claims ``plant_eff.m`` and fails with a
  KeyError on ``eff.m``. The parameter set passed here is the archive's own bindings (read by our importer),
  and fmpy's matcher is replaced, for that call only, by the same rule with the dot (``component.``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np


def run_libcosim(archive: Path, record: list[str], read_back: list[str], n_steps: int, work: Path,
                 timeout: float = 300) -> dict[str, Any]:
    """``{"time": [t1..tn], "values": {ref: [..]}, "params": {ref: value}, "step_ns": int}``; rows are
    the communication points after each step (libcosim has no observation at t0 before its first step)."""
    spec = work / "libcosim_spec.json"
    out = work / "libcosim_out.json"
    spec.write_text(json.dumps({"record": record, "read_back": read_back, "n": n_steps}))
    proc = subprocess.run([sys.executable, __file__, str(archive), str(spec), str(out)], capture_output=True,
                          text=True, timeout=timeout)
    if proc.returncode != 0 or not out.exists():
        raise AssertionError(f"libcosim run failed (exit {proc.returncode}): {proc.stdout[-3000:]} "
                             f"{proc.stderr[-3000:]}")
    return dict(json.loads(out.read_text()))


def _libcosim_child(archive: str, spec_file: str, out_file: str) -> None:
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    spec = json.loads(Path(spec_file).read_text())
    ex = CosimExecution.from_ssp_file(archive)
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    variables = {i: {v.name.decode(): (v.reference, v.type) for v in ex.slave_variables(i)} for i in index.values()}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)

    def read(refs: list[str]) -> list[float]:
        got = []
        for ref in refs:
            inst, var = ref.split(".")
            i = index[inst]
            vr, t = variables[i][var]
            if t == CosimVariableType.REAL.value:
                got.append(float(obs.last_real_values(i, [vr])[0]))
            elif t == CosimVariableType.INTEGER.value:
                got.append(float(obs.last_integer_values(i, [vr])[0]))
            else:
                got.append(float(obs.last_boolean_values(i, [vr])[0]))
        return got

    times, rows = [], []
    for _ in range(int(spec["n"])):
        if not ex.step(1):
            raise SystemExit(f"libcosim step failed at {ex.status().current_time} ns")
        times.append(ex.status().current_time * 1e-9)
        rows.append(read(spec["record"]))
    cols = list(zip(*rows, strict=True)) if rows else [[] for _ in spec["record"]]
    params = dict(zip(spec["read_back"], read(spec["read_back"]), strict=True))
    Path(out_file).write_text(json.dumps({
        "time": times, "values": {r: list(c) for r, c in zip(spec["record"], cols, strict=True)},
        "params": params, "slaves": sorted(index)}))


def run_fmpy(archive: Path, parameters: dict[str, float], start: float, stop: float, step: float) -> np.ndarray:
    """fmpy's ``simulate_ssp`` on the archive with ``parameters`` (``instance.variable``) as its parameter set."""
    import fmpy.ssp.simulation as sim
    from fmpy.ssp.ssd import Parameter, ParameterSet

    ps = ParameterSet(name="archive bindings",
                      parameters=[Parameter(name=k, type="Real", value=v) for k, v in parameters.items()])
    original = sim.set_parameters

    def set_parameters(component: Any, parameter_set: Any) -> None:
        own = ParameterSet(parameters=[p for p in parameter_set.parameters
                                       if p.name.startswith(component.name + ".")])
        original(component, own)

    sim.set_parameters = set_parameters
    try:
        return sim.simulate_ssp(str(archive), start_time=start, stop_time=stop, step_size=step, parameter_set=ps)
    finally:
        sim.set_parameters = original


if __name__ == "__main__":
    _libcosim_child(*sys.argv[1:4])
