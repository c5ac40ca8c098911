"""Budai & Kovacs (2017) ``bk_point``: a Table 2 point with Coulomb friction and with the effective viscous
damping (Figs. 5 and 6), each loop classified, compared with Sec. 4 and the exact reference simulator."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analytic import budai_kovacs as bk
from ..checks import CheckResult
from ..fmu import FmuError
from ..scenario import Scenario
from ..simulation import simulate
from ..tables import write_array_csv, write_rows
from . import AnalysisContext, AnalysisResult, register, scenario_run
from .bk_common import EVENT_T_TOL, PEAK_RTOL, RESIDUAL_TOL, SHAPES, VERDICTS, fmt, study_engine
from .bk_events import LoopRun, reconstruct
from .bk_plots import point_figure
from .bk_runs import LoopParameters, loop_parameters
from .options import Opt, Options, Spec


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


OPTIONS: Spec = {"point": Opt(str, choices=tuple(bk.TABLE2_POINTS)), "coulomb": Opt(str, choices=VERDICTS),
                 "viscous": Opt(str, choices=VERDICTS), "envelope": Opt(str, "", choices=SHAPES),
                 "plant": Opt(str, "plant"), "ctrl": Opt(str, "ctrl"), "plant_eff": Opt(str, "plant_eff"),
                 "ctrl_eff": Opt(str, "ctrl_eff")}


@register("bk_point", OPTIONS)
def bk_point(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """A Table 2 point with both models (Figs. 5 and 6).

    Options (``[analysis]``): ``point`` (A-F), ``coulomb`` and ``viscous`` (the paper's verdicts,
    ``"stable"``/``"unstable"``), ``envelope`` (optional: the Coulomb envelope shape the paper describes,
    one of ``exponential``, ``linear``, ``concave``, ``convex``), ``plant``, ``ctrl``, ``plant_eff``,
    ``ctrl_eff`` (instance names; defaults ``plant``, ``ctrl``, ``plant_eff``, ``ctrl_eff``).
    """

    o = Options(sc, OPTIONS)
    point = o["point"]
    expect = {"coulomb": o["coulomb"], "viscous": o["viscous"]}
    shape = o["envelope"]
    loops = {"coulomb": (o["plant"], o["ctrl"]), "viscous": (o["plant_eff"], o["ctrl_eff"])}
    out = AnalysisResult()
    eng, out.notes = study_engine(ctx)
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
            f"{ref_v.envelope.peaks.size} extrema, verdict {ref_v.verdict.value}", peak_err,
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
                         f"peaks co-simulation vs reference: {env.peaks.size} vs {ref_v.envelope.peaks.size}, "
                         f"max relative error {peak_err:.2e}; residual {loop.residual:.2e}")
        out.notes.append(f"  amplitudes [rad]: {fmt(env.amplitudes)}")
        out.notes.append(f"  differences a_i - a_i+1 [rad]: {fmt(env.differences)}")
        out.notes.append(f"  ratios a_i+1 / a_i: {fmt(env.ratios, 6, 6)}")
        rows += _peak_rows(model, env)
    cols = ["model", "index", "t_s", "peak_rad", "amplitude_rad", "difference_rad", "ratio"]
    out.tables += write_rows(rows, cols, ctx.out_dir / f"point_{point}_peaks.csv")[:1]
    out.tables.append(write_array_csv(res, ctx.out_dir / f"point_{point}_time_histories.csv"))
    out.plots.append(point_figure(res, point, loops, params, envs, ctx.out_dir / f"point_{point}.png"))
    return out
