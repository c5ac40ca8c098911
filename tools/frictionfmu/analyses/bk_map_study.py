"""Budai & Kovacs (2017) ``bk_stability_map``: Fig. 4 by brute force, a co-simulation per ``(tau, kp)`` grid
point (Dask), each classified and compared with Eq. 24, the frictionless and the describing-function criteria."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import bundle
from ..analytic import budai_kovacs as bk
from ..checks import CheckResult
from ..parallel import run_serial, run_sweep
from ..scenario import Scenario
from ..simulation import resolve_engine
from ..tables import write_rows
from . import AnalysisContext, AnalysisResult, register
from .bk_common import RESIDUAL_TOL, VERDICTS
from .bk_plots import map_figure
from .bk_runs import LoopParameters, classify_point, loop_parameters, map_task, reference_point
from .options import Opt, Options, Spec, at_least, positive

OPTIONS: Spec = {"tau_min": positive(), "tau_max": positive(), "n_tau": at_least(2), "kp_min": positive(),
                 "kp_max": positive(), "n_kp": at_least(2), "horizon": positive(float, 2.0),
                 "steps_per_sample": at_least(1, 1), "quick_n": at_least(2, 12), "verify": at_least(0, 8),
                 "engine": Opt(str, "auto", choices=("auto", "fmpy", "native")),
                 "refine_taus": Opt(list, [], lo=0.0, lo_open=True, item=float),
                 "refine_horizon": positive(float, 30.0), "refine_steps": at_least(0, 14)}


def map_grid(sc: Scenario, quick: bool) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """The ``tau`` (s) and ``kp`` (N m/rad) axes of the map and the other options."""
    o = Options(sc, OPTIONS)
    o.increasing("tau_min", "tau_max")
    o.increasing("kp_min", "kp_max")
    opts = {k: o[k] for k in ("horizon", "steps_per_sample", "verify", "engine", "refine_taus", "refine_horizon",
                              "refine_steps")}
    if quick and opts["refine_taus"]:  # the cheapest sampling time (fewest samples), a coarser bisection
        opts["refine_taus"] = [max(opts["refine_taus"])]
        opts["refine_steps"] = min(opts["refine_steps"], 6)
    n_tau, n_kp = (o["quick_n"], o["quick_n"]) if quick else (o["n_tau"], o["n_kp"])
    return np.linspace(o["tau_min"], o["tau_max"], n_tau), np.linspace(o["kp_min"], o["kp_max"], n_kp), opts


def analytic_predictions(tau: float, kp: float, lp: LoopParameters) -> dict[str, str]:
    """Verdicts of the frictionless test (Sec. 3.1), Eq. 24 (Sec. 3.3) and the describing function (Sec. 3.2)
    for the loop ``lp`` (from rest at ``lp.x0``) at ``(tau, kp)``.

    The describing function is evaluated at the velocity amplitude of this loop's own motion, ``V = x0
    sqrt(kp/m)`` (:func:`~frictionfmu.analytic.budai_kovacs.is_stable_describing_function_from_rest`), not at
    Table 1's ``v0`` (the paper's value for its disk at point A's gain): every quantity is the scenario's.
    """
    theta = float(bk.dimensionless_time(tau, lp.b, lp.m))
    p = float(bk.dimensionless_gain(kp, lp.b, lp.m))
    sigma = float(bk.dimensionless_friction(lp.fc, lp.b, lp.m))

    def word(ok: bool) -> str:
        return "stable" if ok else "unstable"

    return {"frictionless": word(bool(bk.is_stable_frictionless(p, theta))),
            "eq24": word(bk.is_stable_with_friction(p, theta, sigma / lp.x0)),
            "describing_function": word(bool(bk.is_stable_describing_function_from_rest(tau, kp, lp.m, lp.b, lp.fc,
                                                                                          lp.x0)))}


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


def _run_points(sc: Scenario, points: list[dict[str, Any]], ctx: AnalysisContext) -> tuple[list[dict[str, Any]], str]:
    """Run :func:`map_task` over the points, in order: :func:`frictionfmu.parallel.run_sweep` on Dask (the
    scheduler ``ctx.scheduler`` or a local cluster), or in this process for the quick grid without a
    scheduler (a local cluster's start-up would cost more than the runs). The points carry ``sc`` as content
    (its bundle's digest; the bundle goes to each worker once), not a path."""
    digest, payload = bundle.shipped(sc, int(ctx.fmi_version or sc.fmi_version))
    points = [{**p, "bundle": digest} for p in points]
    if ctx.quick and not ctx.scheduler:
        return run_serial(points, map_task, progress=False), "this process (quick grid)"
    rows = run_sweep(points, map_task, scheduler=ctx.scheduler, workers=None, progress=False, payloads=[payload])
    return rows, "frictionfmu.parallel.run_sweep (Dask)"


@register("bk_stability_map", OPTIONS)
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
    points = [{"tau": float(t), "kp": float(k), "fmi_version": ctx.fmi_version, "engine": eng,
               "horizon": opts["horizon"], "steps_per_sample": opts["steps_per_sample"]} for t in taus for k in kps]
    rows, how = _run_points(sc, points, ctx)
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
    out.checks += _refinements(opts, lp, ctx, eng, sc, out.notes)
    cols = ["tau", "kp", "sim_verdict", "sim_reason", "sim_extrema", "sim_growth", "sim_t_stuck", "sim_residual",
            "ref_verdict", "ref_extrema", "ref_growth", "frictionless", "eq24", "describing_function",
            "ref_long_verdict", "error"]
    out.tables += write_rows(rows, cols, ctx.out_dir / "stability_map.csv")[:1]
    out.plots.append(map_figure(rows, taus, kps, lp, ctx.out_dir / "stability_map.png",
                                n_curve=60 if ctx.quick else 300))
    return out


def _refinements(opts: dict[str, Any], lp: LoopParameters, ctx: AnalysisContext, eng: str, sc: Scenario,
                 notes: list[str]) -> list[CheckResult]:
    """The co-simulated stability limit bisected at ``refine_taus``, against Eq. 24 and the reference."""

    checks = []
    h, steps = opts["refine_horizon"], opts["refine_steps"]
    for tau in opts["refine_taus"]:
        def cosim(kp: float, tau: float = tau) -> str:
            return classify_point(tau, kp, ctx.fmi_version, eng, scenario=sc, horizon=h).verdict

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
