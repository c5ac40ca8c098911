"""Budai & Kovács (2017) studies: the points of Table 2, the analytic charts, the stability map.

* ``bk_point``: co-simulate a Table 2 point with Coulomb friction and with the effective viscous damping
  (the two loops of one scenario), classify each trajectory (exact extrema from the communication points,
  :mod:`frictionfmu.analyses.bk_events`; rules of :func:`~frictionfmu.analytic.budai_kovacs.classify_run`),
  compare with Sec. 4 / Figs. 5-6 and with the exact reference simulator, measure the envelope
  (successive peak amplitudes, their differences and ratios) and draw it like Figs. 5 and 6.
* ``bk_charts``: Figs. 1, 3 and 4 from :mod:`frictionfmu.analytic.budai_kovacs`.
* ``bk_stability_map``: Fig. 4 by brute force, a co-simulation per ``(tau, kp)`` grid point (Dask), each
  classified, drawn with the analytic boundaries; agreement of Eq. 24 (and of the frictionless and
  describing-function criteria) with the simulation, which the exact reference simulator double-checks.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from ..analytic import budai_kovacs as bk
from ..checks import CheckResult
from ..fmu import FmuError
from ..parallel import run_serial, run_sweep
from ..scenario import Scenario
from ..simulation import resolve_engine, simulate
from ..tables import write_array_csv, write_rows
from . import AnalysisContext, AnalysisResult, register, scenario_run
from .bk_events import LoopRun, reconstruct
from .bk_plots import fig1, fig3, fig4, map_figure, point_figure
from .bk_runs import (
    LoopParameters,
    classify_point,
    loop_parameters,
    map_task,
    reference_point,
)

VERDICTS = ("stable", "unstable")
SHAPES = ("exponential", "linear", "concave", "convex")

# tolerances of the co-simulation against the exact reference (both exact; they differ by round-off only)
PEAK_RTOL = 1e-9  # peaks, relative to the largest amplitude of the run
RESIDUAL_TOL = 1e-12  # closed-form continuation vs the next co-simulated state (relative)
EVENT_T_TOL = 1e-12  # s: event times, plant's own vs reconstructed


class _Options:
    """Typed access to a study's ``[analysis]`` options, errors naming ``analysis.<key>``."""

    def __init__(self, sc: Scenario, allowed: tuple[str, ...]) -> None:
        self.sc, self.t = sc, sc.analysis
        unknown = sorted(set(self.t) - {"kind", *allowed})
        if unknown:
            raise sc.error(f"analysis.{unknown[0]}", f"unknown option; allowed: {', '.join(allowed)}")

    def get(self, key: str, typ: type, default: Any = ..., allowed: tuple[Any, ...] = (),
            positive: bool = False) -> Any:
        if key not in self.t:
            if default is ...:
                raise self.sc.error(f"analysis.{key}", "is required")
            return default
        v = self.t[key]
        if typ is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if not isinstance(v, typ) or (isinstance(v, bool) and typ is not bool):
            raise self.sc.error(f"analysis.{key}", f"must be a {typ.__name__}, got {v!r}")
        if allowed and v not in allowed:
            raise self.sc.error(f"analysis.{key}", f"value {v!r} is out of range: must be one of {allowed}")
        if positive and not (v > 0 and math.isfinite(v)):
            raise self.sc.error(f"analysis.{key}", f"value {v!r} is out of range: must be finite and > 0")
        return v


def _fmt(a: np.ndarray, n: int = 8, digits: int = 5) -> str:
    """A short rendering of a sequence: the first ``n`` and the last 3 entries."""
    f = f"{{:.{digits}f}}"
    head = " ".join(f.format(v) for v in a[:n])
    return head + (f" ... {' '.join(f.format(v) for v in a[-3:])}" if a.size > n + 3 else
                   (" " + " ".join(f.format(v) for v in a[n:]) if a.size > n else ""))


def _engine(ctx: AnalysisContext) -> tuple[str, list[str]]:
    eng, msg = resolve_engine(ctx.engine)
    return eng, [msg] if msg else []


# --------------------------------------------------------------------------------------------------
# bk_point
# --------------------------------------------------------------------------------------------------


def _peak_rows(model: str, env: bk.Envelope) -> list[dict[str, Any]]:
    rows = []
    for i in range(env.amplitudes.size):
        rows.append({
            "model": model, "index": i, "t_s": float(env.t[i]), "peak_rad": float(env.peaks[i]),
            "amplitude_rad": float(env.amplitudes[i]),
            "difference_rad": float(env.differences[i]) if i < env.differences.size else math.nan,
            "ratio": float(env.ratios[i]) if i < env.ratios.size else math.nan,
        })
    return rows


def compare_with_reference(loop: LoopRun, lp: LoopParameters) -> tuple[bk.SampledRun, float, int]:
    """The exact reference run of the same loop and its peak mismatch.

    Returns
    -------
    ref : SampledRun
        :func:`~frictionfmu.analytic.budai_kovacs.simulate_sampled_p_control` over the same samples.
    peak_error : float
        ``max |peak_cosim - peak_ref|`` over the common extrema, relative to the largest amplitude.
    count_difference : int
        Number of extrema of the co-simulation minus the reference's.
    """
    n = loop.run.t.size - 1
    ref = bk.simulate_sampled_p_control(lp.m, lp.b, lp.fc, lp.kp, lp.tau, lp.x0, lp.v0, n)
    a, r = bk.envelope(loop.run), bk.envelope(ref)
    k = min(a.peaks.size, r.peaks.size)
    scale = max(float(np.max(r.amplitudes)) if r.amplitudes.size else 1.0, 1e-300)
    err = float(np.max(np.abs(a.peaks[:k] - r.peaks[:k]))) / scale if k else 0.0
    return ref, err, int(a.peaks.size - r.peaks.size)


@register("bk_point")
def bk_point(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """A Table 2 point with both models (Figs. 5 and 6).

    Options (``[analysis]``): ``point`` (A-F), ``coulomb`` and ``viscous`` (the paper's verdicts,
    ``"stable"``/``"unstable"``), ``envelope`` (optional: the Coulomb envelope shape the paper describes,
    one of ``exponential``, ``linear``, ``concave``, ``convex``), ``plant``, ``ctrl``, ``plant_eff``,
    ``ctrl_eff`` (instance names; defaults ``plant``, ``ctrl``, ``plant_eff``, ``ctrl_eff``).
    """

    o = _Options(sc, ("point", "coulomb", "viscous", "envelope", "plant", "ctrl", "plant_eff", "ctrl_eff"))
    point = o.get("point", str, allowed=tuple(bk.TABLE2_POINTS))
    expect = {"coulomb": o.get("coulomb", str, allowed=VERDICTS), "viscous": o.get("viscous", str, allowed=VERDICTS)}
    shape = o.get("envelope", str, "", allowed=SHAPES)
    loops = {"coulomb": (o.get("plant", str, "plant"), o.get("ctrl", str, "ctrl")),
             "viscous": (o.get("plant_eff", str, "plant_eff"), o.get("ctrl_eff", str, "ctrl_eff"))}
    out = AnalysisResult()
    eng, out.notes = _engine(ctx)
    pt = bk.TABLE2_POINTS[point]
    params = {m: loop_parameters(sc, p, c) for m, (p, c) in loops.items()}
    for m, lp in params.items():
        if not (math.isclose(lp.tau, pt.tau, rel_tol=1e-12) and math.isclose(lp.kp, pt.kp, rel_tol=1e-12)):
            raise sc.error(f"fmus.{loops[m][1]}.parameters", f"tau = {lp.tau} s, kp = {lp.kp} N m/rad are not "
                                                            f"point {point} of Table 2 ({pt.tau} s, {pt.kp} N m/rad)")
    run = scenario_run(sc, ctx) if eng == ctx.engine else simulate(sc, ctx.fmi_version, eng, record_checks=True)
    if run.refused:
        raise FmuError(run.refused)
    res = run.res
    tag = f"point {point} (tau = {pt.tau * 1e3:g} ms, kp = {pt.kp:g} N m/rad)"
    lc, lv = params["coulomb"], params["viscous"]
    b_c = float(bk.coulomb_effective_damping(lc.fc, lv.v0))
    out.checks.append(CheckResult(
        f"{tag}: effective damping of the viscous loop b - b_v = 4 fc/(pi v0) (Eq. 10, Table 1 right)",
        "bk_point", f"{b_c:.6g} N m s (Table 1: 0.41187 mN m s)", lv.b - lc.b,
        "relative 5e-6 (Table 1 prints 5 digits)", abs(lv.b - lc.b - b_c) <= 5e-6 * b_c))
    rows: list[dict[str, Any]] = []
    envs: dict[str, bk.Envelope] = {}
    for model, (plant, ctrl) in loops.items():
        lp = params[model]
        loop = reconstruct(res, lp.m, lp.b, lp.fc, lp.kp, lp.tau, plant, ctrl)
        verdict = bk.classify_run(loop.run)
        env = verdict.envelope
        envs[model] = env
        ref, peak_err, dcount = compare_with_reference(loop, lp)
        ref_v = bk.classify_run(ref)
        growth = float(env.amplitudes[-1] / env.amplitudes[0]) if env.amplitudes.size > 1 else math.nan
        name = "Coulomb friction" if model == "coulomb" else "effective viscous damping"
        out.checks.append(CheckResult(
            f"{tag}, {name}: co-simulated verdict = Sec. 4 / Figs. 5-6", "bk_point", expect[model], growth,
            f"co-simulation: {verdict.verdict.value} ({verdict.reason}); got = last/first amplitude",
            verdict.verdict.value == expect[model]))
        out.checks.append(CheckResult(
            f"{tag}, {name}: co-simulated peaks = exact reference simulator's", "bk_point",
            f"{bk.envelope(ref).peaks.size} extrema, verdict {ref_v.verdict.value}", peak_err,
            f"max |peak error| / max amplitude <= {PEAK_RTOL:g}, extrema count difference {dcount}",
            peak_err <= PEAK_RTOL and dcount == 0 and ref_v.verdict == verdict.verdict))
        out.checks.append(CheckResult(
            f"{tag}, {name}: co-simulated states follow the closed form of Eq. 1 between communication points",
            "bk_point", "round-off", loop.residual, f"relative residual <= {RESIDUAL_TOL:g}",
            loop.residual <= RESIDUAL_TOL))
        if not math.isnan(loop.event_time_error):
            out.checks.append(CheckResult(
                f"{tag}, {name}: plant's event times (t_event) = velocity zeros of the closed form", "bk_point",
                "same events", loop.event_time_error,
                f"max |dt| <= {EVENT_T_TOL:g} s; steps with an event on one side only: {loop.event_step_mismatch}",
                loop.event_time_error <= EVENT_T_TOL and loop.event_step_mismatch == 0))
        theta = float(bk.dimensionless_time(lp.tau, lp.b, lp.m))
        p = float(bk.dimensionless_gain(lp.kp, lp.b, lp.m))
        if model == "coulomb":
            sigma = float(bk.dimensionless_friction(lp.fc, lp.b, lp.m))
            predicted = "stable" if bk.is_stable_with_friction(p, theta, sigma / lp.x0) else "unstable"
            label = "Eq. 24"
            if shape:
                out.checks.append(CheckResult(
                    f"{tag}, Coulomb friction: envelope shape as the paper describes it", "bk_point", shape,
                    float(np.mean(env.differences)) if env.differences.size else math.nan,
                    f"co-simulation: {env.shape()}; got = mean successive difference [rad]",
                    env.shape() == shape))
        else:
            predicted = "stable" if bool(bk.is_stable_frictionless(p, theta)) else "unstable"
            label = "Eq. 4 with b = b_v + b_C (describing function)"
        out.checks.append(CheckResult(
            f"{tag}, {name}: analytic prediction ({label}) = co-simulation", "bk_point", predicted,
            float(bk.spectral_radius(p, theta)), f"co-simulation: {verdict.verdict.value}; got = max |z| of A",
            predicted == verdict.verdict.value))
        out.notes.append(f"{tag}, {name}: {verdict.verdict.value} ({verdict.reason}); envelope {env.shape()}; "
                         f"peaks co-simulation vs reference: {env.peaks.size} vs {bk.envelope(ref).peaks.size}, "
                         f"max relative error {peak_err:.2e}; residual {loop.residual:.2e}")
        out.notes.append(f"  amplitudes [rad]: {_fmt(env.amplitudes)}")
        out.notes.append(f"  differences a_i - a_i+1 [rad]: {_fmt(env.differences)}")
        out.notes.append(f"  ratios a_i+1 / a_i: {_fmt(env.ratios, 6, 6)}")
        rows += _peak_rows(model, env)
    cols = ["model", "index", "t_s", "peak_rad", "amplitude_rad", "difference_rad", "ratio"]
    out.tables += write_rows(rows, cols, ctx.out_dir / f"point_{point}_peaks.csv")[:1]
    out.tables.append(write_array_csv(res, ctx.out_dir / f"point_{point}_time_histories.csv"))
    out.plots.append(point_figure(res, point, loops, params, envs, ctx.out_dir / f"point_{point}.png"))
    return out


# --------------------------------------------------------------------------------------------------
# bk_charts
# --------------------------------------------------------------------------------------------------


def boundary_crossing(tau_lo: float, tau_hi: float) -> tuple[float, float]:
    """``(tau, kp)`` where the Eq. 24 and describing-function limits of Fig. 4 cross (s, N m/rad)."""

    def diff(tau: float) -> float:
        f = bk.fig4_boundaries(np.array([tau * 1e3]))
        return float(f.friction[0] - f.describing_function[0])

    tau = float(brentq(diff, tau_lo, tau_hi, xtol=1e-12))
    return tau, float(bk.fig4_boundaries(np.array([tau * 1e3])).friction[0])


@register("bk_charts")
def bk_charts(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Figs. 1, 3 and 4 (analytic), with the Table 2 points placed on Fig. 4.

    Options: ``theta_max``, ``p_max`` (axes of Figs. 1 and 3), ``sigma_over_x0`` (Fig. 3, default 1),
    ``tau_max_ms``, ``kp_max`` (axes of Fig. 4, ms and N m/rad), ``n`` (samples per curve).
    """

    o = _Options(sc, ("theta_max", "p_max", "sigma_over_x0", "tau_max_ms", "kp_max", "n"))
    theta_max = o.get("theta_max", float, 5.0, positive=True)
    p_max = o.get("p_max", float, 5.0, positive=True)
    s_x0 = o.get("sigma_over_x0", float, 1.0, positive=True)
    tau_max_ms = o.get("tau_max_ms", float, 5.0, positive=True)
    kp_max = o.get("kp_max", float, 1.0, positive=True)
    n = o.get("n", int, 400)
    if n < 10:
        raise sc.error("analysis.n", f"value {n} is out of range: must be >= 10")
    if ctx.quick:
        n = min(n, 60)
    out = AnalysisResult()
    d = ctx.out_dir
    tau_ms = np.linspace(tau_max_ms / n, tau_max_ms, n)
    f4 = bk.fig4_boundaries(tau_ms)
    out.plots += [fig1(theta_max, p_max, n, d / "fig1_frictionless.png"),
                  fig3(theta_max, p_max, s_x0, n, d / "fig3_dimensionless.png"),
                  fig4(f4, tau_max_ms, kp_max, d / "fig4_stability_chart.png")]
    rows = [{"tau_ms": float(t), "kp_frictionless": float(a), "kp_eq24": float(b), "kp_describing_function": float(c)}
            for t, a, b, c in zip(f4.tau_ms, f4.frictionless, f4.friction, f4.describing_function, strict=True)]
    out.tables += write_rows(rows, list(rows[0]), d / "fig4_boundaries.csv")[:1]
    # where the paper places the points (Sec. 4): A near the crossing of Eq. 24 and DF, D on the
    # frictionless boundary, and each point's side of the Eq. 24 / DF boundaries
    tau_x, kp_x = boundary_crossing(1e-3, 3e-3)
    a = bk.TABLE2_POINTS["A"]
    dist = math.hypot((a.tau - tau_x) / tau_max_ms * 1e3, (a.kp - kp_x) / kp_max)
    out.checks.append(CheckResult(
        "Fig. 4: point A lies near the crossing of the Eq. 24 and describing-function boundaries", "bk_charts",
        f"crossing at tau = {tau_x * 1e3:.4f} ms, kp = {kp_x:.4f} N m/rad", dist,
        "distance in axis fractions <= 0.05", dist <= 0.05))
    d_pt = bk.TABLE2_POINTS["D"]
    kp_free = float(bk.frictionless_gain_limit(d_pt.tau, bk.TABLE1.m, bk.TABLE1.b))
    out.checks.append(CheckResult(
        "Fig. 4: point D lies on the frictionless stability boundary", "bk_charts",
        f"kp_limit(0.33 ms) = {kp_free:.4f} N m/rad", d_pt.kp / kp_free - 1.0, "|kp_D / kp_limit - 1| <= 0.02",
        abs(d_pt.kp / kp_free - 1.0) <= 0.02))
    paper_c = {"A": True, "B": False, "C": True, "D": True, "E": True, "F": True}
    paper_v = {"A": True, "B": True, "C": False, "D": True, "E": True, "F": True}
    P, E = bk.TABLE1, bk.TABLE1_EFFECTIVE
    for name, pt in bk.TABLE2_POINTS.items():
        theta = float(bk.dimensionless_time(pt.tau, P.b, P.m))
        p = float(bk.dimensionless_gain(pt.kp, P.b, P.m))
        sigma = float(bk.dimensionless_friction(P.fc, P.b, P.m))
        c = bk.is_stable_with_friction(p, theta, sigma / P.x0)
        v = bool(bk.is_stable_describing_function(pt.tau, pt.kp, E.m, E.b_v, E.b_c))
        out.checks.append(CheckResult(
            f"Fig. 4: point {name} on the side of the Eq. 24 and DF boundaries that Sec. 4 reports", "bk_charts",
            f"Eq. 24 {'stable' if paper_c[name] else 'unstable'}, DF {'stable' if paper_v[name] else 'unstable'}",
            float(bk.spectral_radius(p, theta)), f"got Eq. 24 {'stable' if c else 'unstable'}, "
                                                 f"DF {'stable' if v else 'unstable'}; got = max |z| without friction",
            c == paper_c[name] and v == paper_v[name]))
    out.notes.append(f"Eq. 24 and describing-function boundaries cross at tau = {tau_x * 1e3:.6f} ms, "
                     f"kp = {kp_x:.6f} N m/rad (point A: 2 ms, 0.5 N m/rad)")
    return out


# --------------------------------------------------------------------------------------------------
# bk_stability_map
# --------------------------------------------------------------------------------------------------


def map_grid(sc: Scenario, quick: bool) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """The ``tau`` (s) and ``kp`` (N m/rad) axes of the map and the other options."""
    o = _Options(sc, ("tau_min", "tau_max", "n_tau", "kp_min", "kp_max", "n_kp", "horizon", "steps_per_sample",
                      "quick_n", "verify", "engine", "refine_taus", "refine_horizon", "refine_steps"))
    tau_min = o.get("tau_min", float, positive=True)
    tau_max = o.get("tau_max", float, positive=True)
    kp_min = o.get("kp_min", float, positive=True)
    kp_max = o.get("kp_max", float, positive=True)
    for lo, hi, key in ((tau_min, tau_max, "tau_max"), (kp_min, kp_max, "kp_max")):
        if not hi > lo:
            raise sc.error(f"analysis.{key}", f"value {hi} is out of range: must be > {lo}")
    n_tau, n_kp = o.get("n_tau", int), o.get("n_kp", int)
    quick_n = o.get("quick_n", int, 12)
    for key, val in (("n_tau", n_tau), ("n_kp", n_kp), ("quick_n", quick_n)):
        if val < 2:
            raise sc.error(f"analysis.{key}", f"value {val} is out of range: must be >= 2")
    opts = {"horizon": o.get("horizon", float, 2.0, positive=True),
            "steps_per_sample": o.get("steps_per_sample", int, 1),
            "verify": o.get("verify", int, 8),
            "engine": o.get("engine", str, "auto", allowed=("auto", "fmpy", "native"))}
    refine = o.get("refine_taus", list, [])
    if not all(isinstance(t, int | float) and not isinstance(t, bool) and t > 0 for t in refine):
        raise sc.error("analysis.refine_taus", f"value {refine!r} is out of range: must be sampling times > 0 [s]")
    opts["refine_taus"] = [float(t) for t in refine]
    opts["refine_horizon"] = o.get("refine_horizon", float, 30.0, positive=True)
    opts["refine_steps"] = o.get("refine_steps", int, 14)
    if quick and opts["refine_taus"]:  # the cheapest sampling time (fewest samples), a coarser bisection
        opts["refine_taus"] = [max(opts["refine_taus"])]
        opts["refine_steps"] = min(opts["refine_steps"], 6)
    if opts["steps_per_sample"] < 1:
        raise sc.error("analysis.steps_per_sample", f"value {opts['steps_per_sample']} is out of range: must be >= 1")
    if quick:
        n_tau = n_kp = quick_n
    return np.linspace(tau_min, tau_max, n_tau), np.linspace(kp_min, kp_max, n_kp), opts


def analytic_predictions(tau: float, kp: float, lp: LoopParameters) -> dict[str, str]:
    """Verdicts of the frictionless test (Sec. 3.1), Eq. 24 (Sec. 3.3) and the describing function (Sec. 3.2)."""
    theta = float(bk.dimensionless_time(tau, lp.b, lp.m))
    p = float(bk.dimensionless_gain(kp, lp.b, lp.m))
    sigma = float(bk.dimensionless_friction(lp.fc, lp.b, lp.m))
    e = bk.TABLE1_EFFECTIVE
    b_c = float(bk.coulomb_effective_damping(lp.fc, e.v0))

    def word(ok: bool) -> str:
        return "stable" if ok else "unstable"

    return {"frictionless": word(bool(bk.is_stable_frictionless(p, theta))),
            "eq24": word(bk.is_stable_with_friction(p, theta, sigma / lp.x0)),
            "describing_function": word(bool(bk.is_stable_describing_function(tau, kp, lp.m, lp.b, b_c)))}


def refine_limit(tau: float, lp: LoopParameters, verdict_at: Any, rel: float = 1e-3,
                 steps: int = 14) -> tuple[float, float, float, str]:
    """Bisect the stability limit in ``kp`` at one ``tau`` from Eq. 24's bracket ``kp_cr (1 -+ rel)``.

    Parameters
    ----------
    tau : float
        Sampling time, s.
    lp : LoopParameters
        The plant (from rest at ``x0``).
    verdict_at : callable
        ``kp -> "stable" | "unstable" | "undecided"`` (a co-simulation or the reference simulator).
    rel : float
        Half-width of the starting bracket, relative to ``kp_cr``.
    steps : int
        Bisection steps.

    Returns
    -------
    kp_cr : float
        Eq. 24, N m/rad.
    lo, hi : float
        Largest gain found stable and smallest found unstable, N m/rad.
    status : str
        ``"ok"``, or why the bisection stopped (an undecided run, or a bracket the verdicts do not confirm).
    """
    kp_cr = float(bk.friction_gain_limit(tau, lp.m, lp.b, lp.fc, lp.x0))
    lo, hi = kp_cr * (1.0 - rel), kp_cr * (1.0 + rel)
    v_lo, v_hi = verdict_at(lo), verdict_at(hi)
    if (v_lo, v_hi) != ("stable", "unstable"):
        return kp_cr, lo, hi, f"bracket not confirmed: {v_lo} at kp_cr (1 - {rel:g}), {v_hi} at kp_cr (1 + {rel:g})"
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        v = verdict_at(mid)
        if v == "undecided":
            return kp_cr, lo, hi, f"undecided at kp = {mid:.9g}"
        lo, hi = (mid, hi) if v == "stable" else (lo, mid)
    return kp_cr, lo, hi, "ok"


def _run_points(points: list[dict[str, Any]], ctx: AnalysisContext) -> tuple[list[dict[str, Any]], str]:
    """Run :func:`map_task` over the points, in order: :func:`frictionfmu.parallel.run_sweep` on Dask (the
    scheduler ``ctx.scheduler`` or a local cluster), or in this process for the quick grid without a
    scheduler (a local cluster's start-up would cost more than the runs)."""
    if ctx.quick and not ctx.scheduler:
        return run_serial(points, map_task, progress=False), "this process (quick grid)"
    rows = run_sweep(points, map_task, scheduler=ctx.scheduler, workers=None, progress=False)
    return rows, "frictionfmu.parallel.run_sweep (Dask)"


@register("bk_stability_map")
def bk_stability_map(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Fig. 4 by a sweep of co-simulations over ``(tau, kp)``.

    Options: ``tau_min``, ``tau_max`` (s), ``n_tau``, ``kp_min``, ``kp_max`` (N m/rad), ``n_kp``,
    ``horizon`` (s per point, default 2), ``steps_per_sample`` (default 1), ``quick_n`` (grid of the quick
    mode), ``verify`` (disagreeing points re-simulated by the reference with a 5 times longer horizon),
    ``engine`` (``auto``: native if available, else ``fmpy``).
    """

    taus, kps, opts = map_grid(sc, ctx.quick)
    lp = loop_parameters(sc)
    out = AnalysisResult()
    eng = resolve_engine("native" if ctx.engine == "native" else opts["engine"])[0]
    scenario_file = str(Path(sc.file).resolve())
    points = [{"tau": float(t), "kp": float(k), "fmi_version": ctx.fmi_version, "engine": eng,
               "scenario": scenario_file, "horizon": opts["horizon"], "steps_per_sample": opts["steps_per_sample"]}
              for t in taus for k in kps]
    rows, how = _run_points(points, ctx)
    failed = [r for r in rows if r.get("error")]
    for r in rows:
        r.update(analytic_predictions(r["tau"], r["kp"], lp))
    ok = [r for r in rows if not r.get("error")]
    decided = [r for r in ok if r["sim_verdict"] in VERDICTS]

    def agree(key: str) -> tuple[int, float]:
        k = sum(r[key] == r["sim_verdict"] for r in decided)
        return k, k / len(decided) if decided else math.nan

    same_ref = sum(r["sim_verdict"] == r["ref_verdict"] for r in ok)
    max_res = max((float(r["sim_residual"]) for r in ok), default=math.nan)
    agreement = {k: agree(k) for k in ("eq24", "frictionless", "describing_function")}
    n_pts = len(rows)
    out.notes.append(f"{len(taus)} x {len(kps)} = {n_pts} co-simulations ({eng} engine, FMI {ctx.fmi_version}, "
                     f"{opts['horizon']:g} s each, step tau/{opts['steps_per_sample']}) via {how}; "
                     f"{len(failed)} failed, {len(ok) - len(decided)} undecided")
    for k, label in (("eq24", "Eq. 24"), ("frictionless", "frictionless (Sec. 3.1)"),
                     ("describing_function", "describing function (Sec. 3.2)")):
        n_ok, frac = agreement[k]
        out.notes.append(f"{label} agrees with the co-simulation at {n_ok} of {len(decided)} decided points "
                         f"({100 * frac:.2f} %)")
    out.checks.append(CheckResult(
        "stability map: every co-simulated point classified as the exact reference simulator does", "bk_map",
        f"{n_pts} of {n_pts}", float(same_ref), f"{len(failed)} runs failed", same_ref == n_pts and not failed))
    out.checks.append(CheckResult(
        "stability map: co-simulated states follow the closed form of Eq. 1", "bk_map", "round-off", max_res,
        f"max relative residual <= {RESIDUAL_TOL:g}", max_res <= RESIDUAL_TOL))
    out.checks.append(CheckResult(
        "stability map: Eq. 24 predicts the co-simulated stability at least as well as the frictionless test "
        "(Sec. 3.3: friction extends the stable domain)", "bk_map",
        f">= {100 * agreement['frictionless'][1]:.2f} %", 100 * agreement["eq24"][1], "percent of decided points",
        agreement["eq24"][1] >= agreement["frictionless"][1]))
    out.checks.append(CheckResult(
        "stability map: Eq. 24 predicts the co-simulated stability at least as well as the describing function",
        "bk_map", f">= {100 * agreement['describing_function'][1]:.2f} %", 100 * agreement["eq24"][1],
        "percent of decided points", agreement["eq24"][1] >= agreement["describing_function"][1]))
    # disagreements of Eq. 24: which is right? The simulation; the reference double-checks it, and a few
    # points are re-run by the reference with a longer horizon (a slow growth or decay can hide in 2 s).
    dis = [r for r in decided if r["eq24"] != r["sim_verdict"]]
    dis.sort(key=lambda r: abs(math.log(r["sim_growth"])) if r["sim_growth"] > 0 else math.inf)  # marginal first
    long_h = 5.0 * opts["horizon"]
    for r in dis[: opts["verify"]]:
        longer = reference_point(r["tau"], r["kp"], lp, long_h)
        r["ref_long_verdict"] = longer.verdict
        out.notes.append(
            f"  Eq. 24 {r['eq24']} but co-simulation {r['sim_verdict']} at tau = {r['tau'] * 1e3:.4f} ms, "
            f"kp = {r['kp']:.4f} N m/rad ({r['sim_reason']}); reference {opts['horizon']:g} s: {r['ref_verdict']}, "
            f"{long_h:g} s: {longer.verdict} ({longer.reason})")
    if dis:
        by_side = {"eq24 stable, sim unstable": sum(r["eq24"] == "stable" for r in dis),
                   "eq24 unstable, sim stable": sum(r["eq24"] == "unstable" for r in dis)}
        out.notes.append(f"Eq. 24 disagreements: {len(dis)} ({by_side})")
    dis_df = [r for r in decided if r["describing_function"] != r["sim_verdict"]]
    if dis_df:
        n_opt = sum(r["describing_function"] == "stable" for r in dis_df)
        out.notes.append(f"describing-function disagreements: {len(dis_df)}: {n_opt} predicted stable but unstable "
                         f"(non-conservative, like point B), {len(dis_df) - n_opt} predicted unstable but stable "
                         "(like point C); the co-simulation is confirmed by the reference at every one")
    out.checks += _refinements(opts, lp, ctx, eng, scenario_file, out.notes)
    cols = ["tau", "kp", "sim_verdict", "sim_reason", "sim_extrema", "sim_growth", "sim_t_stuck", "sim_residual",
            "ref_verdict", "ref_extrema", "ref_growth", "frictionless", "eq24", "describing_function",
            "ref_long_verdict", "error"]
    out.tables += write_rows(rows, cols, ctx.out_dir / "stability_map.csv")[:1]
    out.plots.append(map_figure(rows, taus, kps, lp, ctx.out_dir / "stability_map.png",
                                n_curve=60 if ctx.quick else 300))
    return out


def _refinements(opts: dict[str, Any], lp: LoopParameters, ctx: AnalysisContext, eng: str, scenario_file: str,
                 notes: list[str]) -> list[CheckResult]:
    """The co-simulated stability limit bisected at ``refine_taus``, against Eq. 24 and the reference."""

    checks = []
    h, steps = opts["refine_horizon"], opts["refine_steps"]
    for tau in opts["refine_taus"]:
        def cosim(kp: float, tau: float = tau) -> str:
            return classify_point(tau, kp, ctx.fmi_version, eng, scenario=scenario_file, horizon=h).verdict

        def ref(kp: float, tau: float = tau) -> str:
            return reference_point(tau, kp, lp, h).verdict

        kp_cr, lo, hi, status = refine_limit(tau, lp, cosim, steps=steps)
        _, rlo, rhi, rstatus = refine_limit(tau, lp, ref, steps=steps)
        mid = 0.5 * (lo + hi)
        notes.append(f"limit at tau = {tau * 1e3:g} ms ({h:g} s runs, {steps} bisections): co-simulation "
                     f"kp in [{lo:.9f}, {hi:.9f}] ({status}), reference [{rlo:.9f}, {rhi:.9f}], Eq. 24 kp_cr = "
                     f"{kp_cr:.9f}: the simulated limit is {mid / kp_cr - 1:+.2e} relative to Eq. 24")
        checks.append(CheckResult(
            f"stability limit at tau = {tau * 1e3:g} ms: bisected by co-simulation from Eq. 24's kp_cr (1 -+ 1e-3), "
            "the same bracket as the reference simulator's", "bk_map", f"Eq. 24 kp_cr = {kp_cr:.9g} N m/rad", mid,
            f"bracket [{lo:.9g}, {hi:.9g}] ({status}); reference [{rlo:.9g}, {rhi:.9g}] ({rstatus})",
            status == rstatus == "ok" and (lo, hi) == (rlo, rhi)))
    return checks
