"""Running Budai & Kovács (2017) loops: the plant and controller parameters a scenario gives, the engine,
and one point of the stability map as a plain function.

A loop is a pair of instances ``ctrl -> plant`` (SampledPController -> FrictionMass, ``plant.x -> ctrl.x``,
``ctrl.u -> plant.u``). :func:`classify_point` co-simulates the map scenario at one ``(tau, kp)`` with the
communication step ``tau / steps_per_sample`` for ``round(horizon / tau)`` samples and classifies the
co-simulated trajectory (:func:`frictionfmu.analyses.bk_events.reconstruct` then
:func:`frictionfmu.analytic.budai_kovacs.classify_run`); :func:`reference_point` does the same with
the exact reference simulator. Both are module-level functions of plain values, so a sweep (Dask) can
ship them to worker processes; a worker keeps its FMU instances between points (FMI reset).

Runs go through :func:`frictionfmu.simulation.simulate` (either engine; a worker keeps one master and its
instances per scenario and re-runs it, FMI reset, for each point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import bundle
from ..analytic import budai_kovacs as bk
from ..resources import layout
from ..scenario import Scenario
from ..simulation import load_scenario, simulate_array
from .bk_events import LoopRun, reconstruct

__all__ = [
    "MAP_SCENARIO",
    "LoopParameters",
    "PointVerdict",
    "classify_point",
    "loop_parameters",
    "map_task",
    "reference_point",
]

MAP_SCENARIO = layout().scenarios / "budai_kovacs_2017" / "stability_map.toml"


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
        ``"stable"``, ``"unstable"`` or ``"undecided"`` (:class:`~frictionfmu.analytic.budai_kovacs.Verdict`).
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


def _verdict(run: bk.SampledRun, residual: float = math.nan) -> PointVerdict:
    c = bk.classify_run(run)
    amp = c.envelope.amplitudes
    growth = float(amp[-1] / amp[0]) if amp.size >= 2 and amp[0] > 0 else math.nan
    t_stuck = run.stuck_forever_at * run.tau if run.stuck_forever_at is not None else math.nan
    return PointVerdict(run.tau, run.kp, c.verdict.value, c.reason, int(amp.size), growth, t_stuck, residual)


def _samples(tau: float, horizon: float) -> int:
    if not (tau > 0 and horizon > 0 and math.isfinite(tau) and math.isfinite(horizon)):
        raise ValueError(f"tau = {tau!r} s and horizon = {horizon!r} s must be finite and > 0")
    return max(1, round(horizon / tau))


def classify_point(tau: float, kp: float, fmi_version: int = 2, engine: str = "fmpy", *,
                   scenario: str | Path | Scenario = MAP_SCENARIO, horizon: float = 2.0, steps_per_sample: int = 1,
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
    scenario : path or Scenario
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
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    params = {f"{ctrl}.tau": float(tau), f"{ctrl}.kp": float(kp)}
    lp = loop_parameters(sc, plant, ctrl, params)
    res = simulate_array(sc, int(fmi_version), engine, params, step=tau / steps_per_sample, stop=n * tau)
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
    run = bk.simulate_sampled_p_control(lp.m, lp.b, lp.fc, kp, tau, lp.x0, lp.v0, n)
    return _verdict(run)


def map_task(point: dict[str, Any]) -> dict[str, Any]:
    """One map point for :func:`frictionfmu.parallel.run_sweep`: co-simulation and reference verdicts.

    ``point`` holds ``tau`` (s), ``kp`` (N m/rad), ``fmi_version``, ``engine``, ``bundle`` (the digest of the
    map scenario's :class:`frictionfmu.bundle.Bundle`, sent to the workers as a payload: content, not a
    path), ``horizon`` (s) and ``steps_per_sample``. The result has the :class:`PointVerdict` fields twice,
    prefixed ``sim_`` (co-simulation) and ``ref_`` (exact reference simulator).
    """
    tau, kp = float(point["tau"]), float(point["kp"])
    sc = bundle.scenario_of(str(point["bundle"]))
    horizon = float(point.get("horizon", 2.0))
    got = classify_point(tau, kp, int(point.get("fmi_version", 2)), str(point.get("engine", "fmpy")),
                         scenario=sc, horizon=horizon, steps_per_sample=int(point.get("steps_per_sample", 1)))
    ref = reference_point(tau, kp, loop_parameters(sc), horizon)
    return {**got.as_dict("sim_"), **ref.as_dict("ref_")}
