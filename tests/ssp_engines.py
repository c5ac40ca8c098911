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
  and fmpy's matcher is replaced, for that call only, by the same rule with the dot (``component.``); each
  parameter is read back from fmpy's FMU instance once fmpy has initialised it.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import fmpy.ssp.simulation as sim
import numpy as np
from fmpy import read_model_description
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd
from frictionfmu.fmu import FmuError, Slave, fmu_path, outputs_with_feedthrough
from frictionfmu.master import Master
from frictionfmu.plan import build_plan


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
    # libcosim is loaded only in the child process it may crash (never in the pytest process)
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


def archive_parameters(archive: Path) -> dict[str, float]:
    """Every Component binding of the archive as ``instance.variable`` -> value, read by fmpy's own SSD reader
    (``read_ssd`` validates against the SSP 1.0 schema and loads each binding's .ssv)."""
    words = {"true": 1.0, "false": 0.0}
    ssd = read_ssd(str(archive))
    return {f"{c.name}.{p.name}": words.get(str(p.value), None) or float(p.value)
            for c in ssd.system.elements for b in c.parameterBindings for ps in b.parameterValues
            for p in ps.parameters}


def run_fmpy(archive: Path, parameters: dict[str, float], start: float, stop: float,
             step: float) -> tuple[np.ndarray, dict[str, float]]:
    """fmpy's ``simulate_ssp`` on the archive with ``parameters`` (``instance.variable``) as its parameter set;
    also every parameter read back from the FMU instances right after fmpy set them."""
    ps = ParameterSet(name="archive bindings",
                      parameters=[Parameter(name=k, type="Real", value=v) for k, v in parameters.items()])
    original_set, original_instantiate = sim.set_parameters, sim.instantiate_fmu
    read_back: dict[str, float] = {}

    def set_parameters(component: Any, parameter_set: Any) -> None:
        original_set(component, ParameterSet(parameters=[p for p in parameter_set.parameters
                                                         if p.name.startswith(component.name + ".")]))

    def instantiate_fmu(component: Any, *args: Any, **kwargs: Any) -> None:
        original_instantiate(component, *args, **kwargs)  # ends after exitInitializationMode: values readable
        for p in ps.parameters:
            if p.name.startswith(component.name + "."):
                read_back[p.name] = float(sim.get_value(component, p.name[len(component.name) + 1:]))

    sim.set_parameters, sim.instantiate_fmu = set_parameters, instantiate_fmu
    try:
        res = sim.simulate_ssp(str(archive), start_time=start, stop_time=stop, step_size=step, parameter_set=ps)
    finally:
        sim.set_parameters, sim.instantiate_fmu = original_set, original_instantiate
    return res, read_back


if __name__ == "__main__":
    _libcosim_child(*sys.argv[1:4])


def libcosim_grid(start: float, stop: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    """libcosim's communication points and doStep sizes: integer nanoseconds, ``t_k = k h_ns / 1e9`` and
    ``h_k = t_{k+1} - t_k`` (its ``to_double_duration``), not ``start + k h`` and ``h``."""
    t0, h = round(start * 1e9), round(step * 1e9)
    n = round((stop - start) / step)
    times = (t0 + np.arange(n + 1, dtype=np.int64) * h) / 1e9
    return times, np.diff(times)


def fmpy_grid(start: float, stop: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    """fmpy's ``simulate_ssp`` points and step sizes: ``t += h`` while ``t < stop``, every step ``h``."""
    ts = [start]
    while ts[-1] < stop:
        ts.append(ts[-1] + step)
    return np.array(ts), np.full(len(ts) - 1, step)


def jacobi_master(sc: Any, grid: tuple[np.ndarray, np.ndarray], record: list[str],
                  propagate_init: bool = True) -> np.ndarray:
    """Our master, Jacobi-coupled, on an engine's own time grid (points, step sizes), recording ``record``;
    ``propagate_init=False``: no output reaches an input before the loop (fmpy's connectors start at 0.0)."""
    plan = build_plan(sc, coupling="jacobi", record=record)
    assert not plan.signals, "signals would need their table on the new grid"
    times, steps = grid
    changes: dict[str, Any] = {"times": times, "steps": steps, "stop": float(times[-1]),
                               "record_at": np.arange(len(times), dtype=np.int64)}
    if not propagate_init:
        changes["init_links"] = tuple(() for _ in plan.init_links)
    m = Master(sc, plan=dataclasses.replace(plan, **changes))
    try:
        return m.run()
    finally:
        m.close()


def compared(sc: Any, fmi_version: int = 2) -> list[str]:
    """What an engine's rows and our master's rows can be compared on: every recorded variable except an
    output that depends directly on an input of its FMU, plus every connected input.

    The engines observe outputs right after doStep; our master records at a point after that point's inputs
    are set. An output with direct feedthrough may change when its input is set (SampledPController takes
    the sample due at t_j at the first get after its input changed), so at such rows the two records differ
    while the system does not: that output is compared where it arrives, at the input it is connected to."""
    feed = {}
    for inst, f in sc.fmus.items():
        deps = outputs_with_feedthrough(read_model_description(str(fmu_path(f.fmu, fmi_version))))
        feed[inst] = {o for o, ins in deps.items() if ins}
    keep = [r for r in sc.record if r.split(".")[1] not in feed[r.split(".")[0]]]
    return keep + [c.dst for c in sc.connections if c.dst not in keep]


def libcosim_algorithm(sc: Any, record: list[str]) -> dict[str, np.ndarray]:
    """libcosim's fixed-step algorithm (``fixed_step_algorithm.cpp``) written out over our Slave wrapper, as
    an independent statement of what libcosim should compute from the archive: start values set, every FMU
    in Initialization Mode, N = number of FMUs rounds of (every connection: get the source, set the input),
    exit, one more transfer; then per step k every FMU does doStep(t_k, h_k) on libcosim's grid, the
    observed values are read right after, and every connection transfers. Rows: after each step."""
    sl = {i: Slave(fmu_path(f.fmu, sc.fmi_version), instance_name=i) for i, f in sc.fmus.items()}
    try:
        for i, f in sc.fmus.items():
            sl[i].setup(sc.start, sc.stop, f.parameters)
        conns = [(c.src.split("."), c.dst.split(".")) for c in sc.connections]

        def transfer(in_init: bool) -> None:
            vals: list[float | None] = []
            for (si, sv), _ in conns:
                try:
                    vals.append(sl[si].get(sv))
                except FmuError:
                    if not in_init:
                        raise
                    vals.append(None)
            for (_, (di, dv)), val in zip(conns, vals, strict=True):
                if val is not None:
                    sl[di].set(dv, val)

        for _ in range(len(sl)):
            transfer(True)
        for s in sl.values():
            s.exit_init()
        transfer(False)
        times, steps = libcosim_grid(sc.start, sc.stop, sc.step)
        rows = []
        for t, h in zip(times[:-1], steps, strict=True):
            for s in sl.values():
                s.do_step(float(t), float(h))
            rows.append([sl[r.split(".")[0]].get(r.split(".")[1]) for r in record])
            transfer(False)
        return {r: np.array(col) for r, col in zip(record, zip(*rows, strict=True), strict=True)}
    finally:
        for s in sl.values():
            s.terminate()
            s.free()


def fmpy_algorithm(sc: Any, record: list[str]) -> dict[str, np.ndarray]:
    """fmpy 0.3.32's ``simulate_ssp`` (``fmpy/ssp/simulation.py``) written out over our Slave wrapper, as an
    independent statement of what it should compute from the archive: every connector starts at 0.0; every
    FMU is set up with its parameters and enters and leaves Initialization Mode with nothing else set; at each
    point t_k of fmpy's grid every FMU sets its inputs from their connectors (0.0 at t_0: nothing reaches an
    input before the first step) and does doStep(t_k, h); then every connection copies its source's value to
    the input's connector. Row k: the connectors after step k (an input's: its source's value after it)."""
    sl = {i: Slave(fmu_path(f.fmu, 2), instance_name=i) for i, f in sc.fmus.items()}
    try:
        for i, f in sc.fmus.items():
            sl[i].setup(sc.start, sc.stop, f.parameters)
            sl[i].exit_init()
        conns = [(c.src.split("."), c.dst.split(".")) for c in sc.connections]
        held = {c.dst: 0.0 for c in sc.connections}
        times, steps = fmpy_grid(sc.start, sc.stop, sc.step)
        rows = []
        for t, h in zip(times[:-1], steps, strict=True):
            for i, s in sl.items():
                for _, (di, dv) in conns:
                    if di == i:
                        s.set(dv, held[f"{di}.{dv}"])
                s.do_step(float(t), float(h))
            for (si, sv), (di, dv) in conns:
                held[f"{di}.{dv}"] = sl[si].get(sv)
            rows.append([held[r] if r in held else sl[r.split(".")[0]].get(r.split(".")[1]) for r in record])
        return {r: np.array(col) for r, col in zip(record, zip(*rows, strict=True), strict=True)}
    finally:
        for s in sl.values():
            s.terminate()
            s.free()
