"""Running Kim & Singh (2005) co-simulations: PulseSequencer ``ctrl`` -> FloatingOscillator ``plant``.

A loop is the pair of instances of the scenarios in ``scenarios/kim_singh_2005/`` (``ctrl.u -> plant.u``,
``plant.x1 -> ctrl.x1``, ``plant.v1 -> ctrl.v1``). :func:`cosimulate` runs one scenario (optionally with
parameter overrides, another communication step or stop time) with either engine and keeps what the FMUs
logged; :func:`settle` measures the state the plant comes to rest in; :func:`cosim_point` is the same as a
plain function of plain values, so a Dask sweep can ship it to worker processes (each process extracts an
FMU archive once and creates fresh instances per point).

Engines: ``"fmpy"`` (:class:`frictionfmu.master.Master`) and ``"native"``
(:class:`frictionfmu.native.NativeMaster`, the same loop in C, bit-identical results).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import fmu as _fmu
from ..fmu import FmuError, Slave
from ..master import Master
from ..scenario import Scenario, load

__all__ = [
    "ENGINES",
    "Run",
    "Settled",
    "cosim_point",
    "cosimulate",
    "native_available",
    "parameter",
    "resolve_engine",
    "settle",
]

ENGINES = ("fmpy", "native")
_UNZIPPED: dict[str, str] = {}
_SCENARIOS: dict[tuple[str, float], Scenario] = {}


def native_available() -> bool:
    """True if :mod:`frictionfmu.native` imports and its C loop compiles here."""
    try:
        from .. import native

        native.native_library()
    except Exception:  # no compiler, or no cffi: the fmpy master does the same work, slower
        return False
    return True


def resolve_engine(requested: str) -> str:
    """``requested`` if it can run here, else ``"fmpy"`` (the native engine needs a C compiler)."""
    if requested not in ENGINES:
        raise ValueError(f"engine = {requested!r}, allowed: {', '.join(ENGINES)}")
    if requested == "native" and not native_available():
        return "fmpy"
    return requested


def parameter(sc: Scenario, ref: str, overrides: dict[str, float] | None = None) -> float:
    """Start value ``"instance.name"`` as a run sets it: the override, else the scenario's value.

    Raises
    ------
    ScenarioError
        If neither gives it (the studies read the plant and design parameters from the scenario).
    """
    if overrides and ref in overrides:
        return float(overrides[ref])
    inst, name = ref.split(".")
    if inst not in sc.fmus:
        raise sc.error("fmus", f"the study needs an FMU instance {inst!r}; instances: {', '.join(sorted(sc.fmus))}")
    p = sc.fmus[inst].parameters
    if name not in p:
        raise sc.error(f"fmus.{inst}.parameters.{name}", "must be given (the study reads it)")
    return float(p[name])


@dataclass
class Run:
    """One co-simulation: the recorded array and the warnings/errors each FMU logged.

    Attributes
    ----------
    res : numpy structured array
        ``time`` [s] and one field per recorded ``"instance.variable"``; empty if ``refused``.
    messages : dict
        Instance -> list of ``"STATUS: message"`` (warnings and errors only).
    refused : str
        The FMI error text if initialization or a step failed (e.g. an infeasible design), else ``""``.
    """

    res: np.ndarray
    messages: dict[str, list[str]]
    refused: str = ""


def _unzipdir(path: Path) -> str:
    from fmpy import extract

    key = str(path)
    if key not in _UNZIPPED:
        _UNZIPPED[key] = extract(key)
    return _UNZIPPED[key]


def _slaves(sc: Scenario, fmi_version: int) -> dict[str, Slave]:
    out: dict[str, Slave] = {}
    for inst, spec in sc.fmus.items():
        path = _fmu.fmu_path(spec.fmu, fmi_version)
        if not path.exists():
            raise FileNotFoundError(f"{path} is missing: run 'make fmus'")
        out[inst] = Slave(path, instance_name=inst, unzipdir=_unzipdir(path))
    return out


def cosimulate(sc: Scenario, fmi_version: int | None = None, engine: str = "fmpy",
               parameters: dict[str, float] | None = None, step: float | None = None,
               stop: float | None = None, record: list[str] | None = None) -> Run:
    """Co-simulate ``sc`` once; an FMI error (a refused design) is returned, not raised.

    Parameters
    ----------
    sc : Scenario
    fmi_version : 2 or 3 (default: the scenario's)
    engine : ``"fmpy"`` or ``"native"`` (falls back to ``"fmpy"`` if the C loop cannot be built)
    parameters : start-value overrides ``{"instance.name": value}``
    step, stop : communication step and stop time [s] (default: the scenario's)
    record : variables to record (default: the scenario's ``[record]``)
    """
    v = int(fmi_version or sc.fmi_version)
    run_sc = replace(sc, step=step or sc.step, stop=stop or sc.stop,
                     record=list(record) if record is not None else list(sc.record), checks=[])
    slaves = _slaves(run_sc, v)
    eng = resolve_engine(engine)
    master: Master
    try:
        if eng == "native":
            from ..native import NativeMaster

            master = NativeMaster(run_sc, fmi_version=v, parameters=parameters, slaves=slaves)
        else:
            master = Master(run_sc, fmi_version=v, parameters=parameters, slaves=slaves)
    except Exception:
        for s in slaves.values():
            s.free()
        raise
    refused = ""
    res = np.zeros(0, dtype=[("time", "f8")])
    try:
        res = master.run()
    except FmuError as exc:
        refused = str(exc)
    finally:
        messages = {i: [f"{st}: {m}" for st, _, m in s.log if st in ("WARNING", "ERROR", "FATAL")]
                    for i, s in slaves.items()}
        master.close()
    return Run(res, messages, refused)


@dataclass(frozen=True)
class Settled:
    """Where the plant came to rest at the end of a run (mass 1 stuck, mass 2 swinging about it).

    Attributes
    ----------
    x1, v1, x2, v2 : float
        Final state [m], [m/s].
    error1 : float
        ``x1 - target`` [m]: the steady-state error of mass 1 (Fig. 8).
    residual_vibration : float
        Amplitude of ``x2 - x1`` while mass 1 stays stuck, ``sqrt((x2 - x1)^2 + (v2/omega_s)^2)``,
        ``omega_s = sqrt(k/m2)`` [m] (exact for ``c = 0``: mass 2 is then an undamped oscillator).
    vibration_energy : float
        ``k (x2 - x1)^2 / 2 + m2 v2^2 / 2`` [J], conserved while mass 1 is stuck (``c = 0``).
    residual_energy : float
        ``vibration_energy + k error1^2 / 2`` [J]: our reading of the paper's "total residual energy"
        (Fig. 9: the vibration energy of mass 2 plus the norm of the error of mass 1, here weighted as
        the energy of the spring stretched by that error, so the two terms share a unit).
    stuck_for_good : bool
        Mass 1 is stuck at the end and the spring force amplitude ``k R`` stays within ``fs``.
    v1_min : float
        Least recorded velocity of mass 1 [m/s] (negative: it slid backward).
    t_rest : float
        Time of the plant's last stick/slip event [s] (its own event location, ``plant.t_event``).
    events : int
        Number of stick/slip mode changes.
    """

    x1: float
    v1: float
    x2: float
    v2: float
    error1: float
    residual_vibration: float
    vibration_energy: float
    residual_energy: float
    stuck_for_good: bool
    v1_min: float
    t_rest: float
    events: int


def settle(res: np.ndarray, target: float, k: float, m2: float, fs: float, plant: str = "plant") -> Settled:
    """Measure the final rest state of a recorded run (see :class:`Settled`)."""
    x1, v1 = float(res[f"{plant}.x1"][-1]), float(res[f"{plant}.v1"][-1])
    x2, v2 = float(res[f"{plant}.x2"][-1]), float(res[f"{plant}.v2"][-1])
    ws = math.sqrt(k / m2)
    R = math.hypot(x2 - x1, v2 / ws)
    e1 = x1 - target
    ev = 0.5 * k * (x2 - x1) ** 2 + 0.5 * m2 * v2 * v2
    mode = float(res[f"{plant}.mode"][-1]) if f"{plant}.mode" in (res.dtype.names or ()) else math.nan
    stuck = bool(v1 == 0.0 and mode == 0.0 and k * R <= fs)
    t_ev = float(res[f"{plant}.t_event"][-1]) if f"{plant}.t_event" in (res.dtype.names or ()) else math.nan
    n_ev = int(res[f"{plant}.events"][-1]) if f"{plant}.events" in (res.dtype.names or ()) else -1
    return Settled(x1, v1, x2, v2, e1, R, ev, ev + 0.5 * k * e1 * e1, stuck, float(np.min(res[f"{plant}.v1"])),
                   t_ev, n_ev)


#: What :func:`cosim_point` records: the design outputs and the plant's state and events.
POINT_RECORD = ["ctrl.A0", "ctrl.A1", "ctrl.A2", "ctrl.A3", "ctrl.Tf", "ctrl.t_final", "ctrl.target", "ctrl.cond",
                "ctrl.status", "ctrl.moves", "plant.x1", "plant.v1", "plant.x2", "plant.v2", "plant.mode",
                "plant.events", "plant.t_event"]


def _scenario(path: str) -> Scenario:
    import os

    key = (path, os.path.getmtime(path))
    if key not in _SCENARIOS:
        _SCENARIOS[key] = load(path)
    return _SCENARIOS[key]


def cosim_point(task: dict[str, Any]) -> dict[str, Any]:
    """One point of a Kim & Singh sweep, as plain values (runs in a Dask worker or in this process).

    Parameters
    ----------
    task : dict
        ``scenario`` (file path), ``fmi_version``, ``engine``, ``parameters`` (``{"inst.var": value}``),
        optionally ``stop`` [s].

    Returns
    -------
    dict
        ``refused`` (the FMI error text, ``""`` if the design was accepted); for accepted designs
        ``A0..A3`` [N], ``Tf`` [s], ``cond``, the :class:`Settled` fields of the plant's final state, and
        ``x2_dev_max``, the largest ``|x2 - target|`` sampled from ``t_final`` on [m].
    """
    sc = _scenario(str(task["scenario"]))
    params = {str(k): float(v) for k, v in dict(task.get("parameters", {})).items()}
    run = cosimulate(sc, int(task.get("fmi_version") or sc.fmi_version), str(task.get("engine", "fmpy")),
                     params, stop=task.get("stop"), record=POINT_RECORD)
    if run.refused:
        return {"refused": run.refused}
    res = run.res
    k = parameter(sc, "plant.k", params)
    m2 = parameter(sc, "plant.m2", params)
    fs = parameter(sc, "plant.fs", params)
    target = float(res["ctrl.target"][-1])
    st = settle(res, target, k, m2, fs)
    after = res["time"] >= float(res["ctrl.t_final"][-1])
    out: dict[str, Any] = {"refused": ""}
    out.update({n: float(res[f"ctrl.{n}"][-1]) for n in ("A0", "A1", "A2", "A3", "Tf", "cond")})
    out.update({f: getattr(st, f) for f in Settled.__dataclass_fields__})
    out["stuck_for_good"] = float(st.stuck_for_good)
    out["x2_dev_max"] = float(np.max(np.abs(res["plant.x2"][after] - target))) if after.any() else math.nan
    return out
