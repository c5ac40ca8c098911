"""Running Kim & Singh (2005) co-simulations: PulseSequencer ``ctrl`` -> FloatingOscillator ``plant``.

A loop is the pair of instances of the scenarios in ``scenarios/kim_singh_2005/`` (``ctrl.u -> plant.u``,
``plant.x1 -> ctrl.x1``, ``plant.v1 -> ctrl.v1``); runs go through :func:`frictionfmu.simulation.simulate`
(either engine, pooled instances, what the FMUs logged). :func:`settle` measures the state the plant comes
to rest in; :func:`cosim_point` is one run as a plain function of plain values, so a Dask sweep can ship it
to worker processes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import bundle
from ..scenario import Scenario
from ..simulation import simulate

__all__ = ["Settled", "cosim_point", "parameter", "settle"]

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


def cosim_point(task: dict[str, Any]) -> dict[str, Any]:
    """One point of a Kim & Singh sweep, as plain values (runs in a Dask worker or in this process).

    Parameters
    ----------
    task : dict
        ``bundle`` (the digest of the scenario's :class:`frictionfmu.bundle.Bundle`, sent to the workers as a
        payload: content, not a path), ``fmi_version``, ``engine``, ``parameters`` (``{"inst.var": value}``),
        optionally ``stop`` [s].

    Returns
    -------
    dict
        ``refused`` (the FMI error text, ``""`` if the design was accepted); for accepted designs
        ``A0..A3`` [N], ``Tf`` [s], ``cond``, the :class:`Settled` fields of the plant's final state, and
        ``x2_dev_max``, the largest ``|x2 - target|`` sampled from ``t_final`` on [m].
    """
    sc = bundle.scenario_of(str(task["bundle"]))
    params = {str(k): float(v) for k, v in dict(task.get("parameters", {})).items()}
    run = simulate(sc, int(task.get("fmi_version") or sc.fmi_version), str(task.get("engine", "fmpy")),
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
