"""Running Budai & Kovács (2017) loops: the plant and controller parameters a scenario gives, the engine,
and one point of the stability map as a plain function.

A loop is a pair of instances ``ctrl -> plant`` (SampledPController -> FrictionMass, ``plant.x -> ctrl.x``,
``ctrl.u -> plant.u``). :func:`classify_point` co-simulates the map scenario at one ``(tau, kp)`` with the
communication step ``tau / steps_per_sample`` for ``round(horizon / tau)`` samples and classifies the
co-simulated trajectory (:func:`frictionfmu.analyses.bk_events.reconstruct` then
:func:`frictionfmu.analytic.sampled_friction_sim.classify_run`); :func:`reference_point` does the same with
the exact reference simulator. Both are module-level functions of plain values, so a sweep (Dask) can
ship them to worker processes; a worker keeps its FMU instances between points (FMI reset).

Engines: ``"fmpy"`` (:class:`frictionfmu.master.Master`, the Python loop) and ``"native"``
(:class:`frictionfmu.native.NativeMaster`, the same loop in C; results agree to the last bit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..analytic import sampled_friction_sim as sim
from ..fmu import REPO, Slave, fmu_path
from ..master import Master
from ..scenario import Scenario, ScenarioError, load
from .bk_events import LoopRun, reconstruct

__all__ = [
    "ENGINES",
    "MAP_SCENARIO",
    "LoopParameters",
    "PointVerdict",
    "classify_point",
    "loop_parameters",
    "map_task",
    "native_available",
    "reference_point",
    "resolve_engine",
    "run_scenario_with",
]

ENGINES = ("fmpy", "native")
MAP_SCENARIO = REPO / "scenarios" / "budai_kovacs_2017" / "stability_map.toml"


@dataclass(frozen=True)
class LoopParameters:
    """Parameters of one loop as the scenario sets them (SI).

    Attributes
    ----------
    m, b, fc : float
        Plant mass (kg m^2), viscous damping (N m s), Coulomb friction (N m); ``fs = fc``.
    x0, v0 : float
        Initial state, rad and rad/s.
    kp, tau : float
        Gain (N m/rad) and sampling time (s) of the controller.
    """

    m: float
    b: float
    fc: float
    x0: float
    v0: float
    kp: float
    tau: float


def loop_parameters(sc: Scenario, plant: str = "plant", ctrl: str = "ctrl",
                    overrides: dict[str, float] | None = None) -> LoopParameters:
    """Read a loop's parameters from a scenario (plus ``{"inst.var": value}`` overrides).

    Raises
    ------
    ScenarioError
        Naming the key, if an instance or a parameter is missing, or if ``fs`` is neither ``fc`` nor
        negative (the paper's friction law has ``fs = fc``), or if the loop is not connected
        ``plant.x -> ctrl.x``, ``ctrl.u -> plant.u``.
    """
    for inst in (plant, ctrl):
        if inst not in sc.fmus:
            raise sc.error(f"fmus.{inst}", f"the study needs an FMU instance {inst!r}; instances: "
                                           f"{', '.join(sorted(sc.fmus))}")
    over = overrides or {}

    def par(inst: str, name: str) -> float:
        ref = f"{inst}.{name}"
        if ref in over:
            return float(over[ref])
        p = sc.fmus[inst].parameters
        if name not in p:
            raise sc.error(f"fmus.{inst}.parameters.{name}", "must be given (the study reads it)")
        return float(p[name])

    lp = LoopParameters(m=par(plant, "m"), b=par(plant, "b"), fc=par(plant, "fc"), x0=par(plant, "x0"),
                        v0=par(plant, "v0"), kp=par(ctrl, "kp"), tau=par(ctrl, "tau"))
    fs = par(plant, "fs")
    if fs >= 0 and fs != lp.fc:
        raise sc.error(f"fmus.{plant}.parameters.fs", f"value {fs} is out of range: must be fc = {lp.fc} "
                                                      "(or negative, meaning fc): Eq. 1 has fs = fc")
    links = {(c.src, c.dst) for c in sc.connections}
    for src, dst in ((f"{plant}.x", f"{ctrl}.x"), (f"{ctrl}.u", f"{plant}.u")):
        if (src, dst) not in links:
            raise sc.error("connections", f"the loop needs a connection from {src!r} to {dst!r}")
    return lp


def native_available() -> bool:
    """True if :mod:`frictionfmu.native` imports and its C loop compiles on this machine."""
    try:
        from .. import native
    except ImportError:
        return False
    try:
        native.native_library()
    except Exception:  # no compiler, or it rejected the source
        return False
    return True


def resolve_engine(requested: str) -> str:
    """``"native"`` if asked for (or ``"auto"``) and available, else ``"fmpy"``.

    Raises
    ------
    ValueError
        If ``requested`` is not one of ``"auto"``, ``"fmpy"``, ``"native"``.
    """
    if requested not in ("auto", *ENGINES):
        raise ValueError(f"engine = {requested!r}: must be 'auto', 'fmpy' or 'native'")
    if requested == "fmpy":
        return "fmpy"
    return "native" if native_available() else "fmpy"


def _new_master(sc: Scenario, fmi_version: int, engine: str, parameters: dict[str, float],
                slaves: dict[str, Slave] | None = None) -> Master:
    if engine == "native":
        from ..native import NativeMaster

        return NativeMaster(sc, fmi_version=fmi_version, parameters=parameters, slaves=slaves)
    if engine != "fmpy":
        raise ValueError(f"engine = {engine!r}: must be 'fmpy' or 'native'")
    return Master(sc, fmi_version=fmi_version, parameters=parameters, slaves=slaves)


def run_scenario_with(sc: Scenario, fmi_version: int | None = None, engine: str = "fmpy",
                      parameters: dict[str, float] | None = None, step: float | None = None,
                      stop: float | None = None) -> np.ndarray:
    """Instantiate, run and free a scenario with the chosen engine, optionally with another step or stop.

    Parameters
    ----------
    sc : Scenario
    fmi_version : 2, 3 or None (the scenario's)
    engine : ``"fmpy"`` or ``"native"``
    parameters : ``{"inst.var": value}`` start-value overrides
    step, stop : communication step and stop time, s (default: the scenario's)

    Returns
    -------
    numpy structured array of :meth:`frictionfmu.master.Master.run`.
    """
    run_sc = replace(sc, step=float(step if step is not None else sc.step),
                     stop=float(stop if stop is not None else sc.stop))
    m = _new_master(run_sc, fmi_version or sc.fmi_version, engine, dict(parameters or {}))
    try:
        return m.run()
    finally:
        m.close()


# --------------------------------------------------------------------------------------------------
# One point of the map
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PointVerdict:
    """The classification of one ``(tau, kp)`` run.

    Attributes
    ----------
    tau, kp : float
        Sampling time (s) and gain (N m/rad).
    verdict : str
        ``"stable"``, ``"unstable"`` or ``"undecided"`` (:class:`~frictionfmu.analytic.sampled_friction_sim.Verdict`).
    reason : str
    extrema : int
        Number of extrema of ``x(t)`` over the horizon.
    growth : float
        Last over first extremum amplitude (NaN with fewer than two extrema).
    t_stuck : float
        When the mass got stuck for good, s (NaN if it did not).
    residual : float
        Co-simulation only: the consistency residual of :class:`~frictionfmu.analyses.bk_events.LoopRun`
        (NaN for the reference simulator).
    """

    tau: float
    kp: float
    verdict: str
    reason: str
    extrema: int
    growth: float
    t_stuck: float
    residual: float = math.nan

    def as_dict(self, prefix: str = "") -> dict[str, Any]:
        return {f"{prefix}{k}": getattr(self, k) for k in ("verdict", "reason", "extrema", "growth",
                                                            "t_stuck", "residual")}


def _verdict(run: sim.SampledRun, residual: float = math.nan) -> PointVerdict:
    c = sim.classify_run(run)
    amp = c.envelope.amplitudes
    growth = float(amp[-1] / amp[0]) if amp.size >= 2 and amp[0] > 0 else math.nan
    t_stuck = run.stuck_forever_at * run.tau if run.stuck_forever_at is not None else math.nan
    return PointVerdict(run.tau, run.kp, c.verdict.value, c.reason, int(amp.size), growth, t_stuck, residual)


def _samples(tau: float, horizon: float) -> int:
    if not (tau > 0 and horizon > 0 and math.isfinite(tau) and math.isfinite(horizon)):
        raise ValueError(f"tau = {tau!r} s and horizon = {horizon!r} s must be finite and > 0")
    return max(1, round(horizon / tau))


_SCENARIOS: dict[str, Scenario] = {}
_MASTERS: dict[tuple[str, int, str], tuple[Master, dict[str, Slave]]] = {}


def _point_master(scenario: str, fmi_version: int, engine: str) -> tuple[Scenario, Master | None,
                                                                           dict[str, Slave]]:
    """This process's cached scenario and FMU instances for a (scenario, FMI version, engine)."""
    if scenario not in _SCENARIOS:
        _SCENARIOS[scenario] = load(scenario)
    sc = _SCENARIOS[scenario]
    key = (scenario, fmi_version, engine)
    if key in _MASTERS:
        m, slaves = _MASTERS[key]
        return sc, m, slaves
    from fmpy import extract

    slaves = {}
    for inst, spec in sc.fmus.items():
        path = fmu_path(spec.fmu, fmi_version)
        if not path.exists():
            raise ScenarioError(sc.file, f"fmus.{inst}.fmu", f"{path} does not exist (build ours with 'make fmus')")
        slaves[inst] = Slave(path, instance_name=inst, unzipdir=extract(str(path)))
    return sc, None, slaves


def classify_point(tau: float, kp: float, fmi_version: int = 2, engine: str = "fmpy", *,
                   scenario: str | Path = MAP_SCENARIO, horizon: float = 2.0, steps_per_sample: int = 1,
                   plant: str = "plant", ctrl: str = "ctrl") -> PointVerdict:
    """Co-simulate the map scenario at one ``(tau, kp)`` and classify the trajectory.

    Parameters
    ----------
    tau : float
        Sampling time, s, ``> 0``.
    kp : float
        Proportional gain, N m/rad, ``> 0``.
    fmi_version : int
        2 or 3.
    engine : str
        ``"fmpy"`` or ``"native"``.
    scenario : path
        Template scenario with the loop ``ctrl -> plant`` (default: ``stability_map.toml``).
    horizon : float
        Simulated time, s; the run has ``round(horizon / tau)`` samples.
    steps_per_sample : int
        Communication steps per sampling period (``h = tau / steps_per_sample``), ``>= 1``.

    Returns
    -------
    PointVerdict
    """
    if not (kp > 0 and math.isfinite(kp)):
        raise ValueError(f"kp = {kp!r} N m/rad must be finite and > 0")
    if int(steps_per_sample) != steps_per_sample or steps_per_sample < 1:
        raise ValueError(f"steps_per_sample = {steps_per_sample!r}: must be an integer >= 1")
    n = _samples(tau, horizon)
    path = str(Path(scenario).resolve())
    sc, master, slaves = _point_master(path, int(fmi_version), engine)
    params = {f"{ctrl}.tau": float(tau), f"{ctrl}.kp": float(kp)}
    lp = loop_parameters(sc, plant, ctrl, params)
    h = tau / steps_per_sample
    stop = n * tau
    if engine == "native":
        if master is None:
            master = _new_master(sc, fmi_version, engine, params, slaves)
            _MASTERS[(path, int(fmi_version), engine)] = (master, slaves)
        res = master.rerun(params, stop=stop, step=h)  # type: ignore[attr-defined]
    else:
        if master is not None:
            for s in slaves.values():
                s.reset()
        run_sc = replace(sc, step=h, stop=stop)
        master = _new_master(run_sc, fmi_version, engine, params, slaves)
        _MASTERS[(path, int(fmi_version), engine)] = (master, slaves)
        res = master.run()
    loop: LoopRun = reconstruct(res, lp.m, lp.b, lp.fc, lp.kp, lp.tau, plant, ctrl)
    return _verdict(loop.run, loop.residual)


def reference_point(tau: float, kp: float, lp: LoopParameters, horizon: float = 2.0) -> PointVerdict:
    """The exact reference simulator's classification of the same run as :func:`classify_point`.

    Parameters
    ----------
    tau, kp : float
        Sampling time (s) and gain (N m/rad).
    lp : LoopParameters
        Plant parameters and initial state (its ``kp`` and ``tau`` are ignored).
    horizon : float
        Simulated time, s (``round(horizon / tau)`` samples, no early stop).
    """
    n = _samples(tau, horizon)
    run = sim.simulate_sampled_p_control(lp.m, lp.b, lp.fc, kp, tau, lp.x0, lp.v0, n)
    return _verdict(run)


def map_task(point: dict[str, Any]) -> dict[str, Any]:
    """One map point for :func:`frictionfmu.parallel.run_sweep`: co-simulation and reference verdicts.

    ``point`` holds ``tau`` (s), ``kp`` (N m/rad), ``fmi_version``, ``engine``, ``scenario`` (file),
    ``horizon`` (s) and ``steps_per_sample``. The result has the :class:`PointVerdict` fields twice,
    prefixed ``sim_`` (co-simulation) and ``ref_`` (exact reference simulator).
    """
    tau, kp = float(point["tau"]), float(point["kp"])
    scenario = str(point.get("scenario", MAP_SCENARIO))
    horizon = float(point.get("horizon", 2.0))
    got = classify_point(tau, kp, int(point.get("fmi_version", 2)), str(point.get("engine", "fmpy")),
                         scenario=scenario, horizon=horizon,
                         steps_per_sample=int(point.get("steps_per_sample", 1)))
    sc = _SCENARIOS[str(Path(scenario).resolve())]
    ref = reference_point(tau, kp, loop_parameters(sc), horizon)
    return {**got.as_dict("sim_"), **ref.as_dict("ref_")}
