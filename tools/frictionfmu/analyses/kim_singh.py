"""Kim & Singh (2005) studies: the paper's figures from co-simulations PulseSequencer -> FloatingOscillator.

Every study co-simulates through :mod:`frictionfmu.analyses.ks_runs` (the fmpy master or the native loop;
sweeps on Dask through :func:`frictionfmu.parallel.run_sweep`), compares with the analytic designs and
responses of :mod:`frictionfmu.analytic.kim_singh` (three_pulse, bounds, stiction, simulation),
and writes PNG figures and CSV tables:

``kim_singh_fig3_5``
    Three-pulse move (Sec. 6, d = 0.1 m): input (Fig. 3), response (Fig. 4), decoupled states (Fig. 5).
``kim_singh_fig6`` / ``kim_singh_fig7``
    Amplitudes versus displacement (Fig. 6) and versus the flexible frequency (Fig. 7), one
    co-simulation per point; the FMU's refusals beside the analytic bounds (Eq. 27-41, Eq. 43).
``kim_singh_fig8_9``
    Final error of mass 1 (Fig. 8) and residual energy (Fig. 9) over the errors of the controller's
    spring constant and Coulomb friction estimates (the plant keeps the true values).
``kim_singh_sec8``
    Stiction-aware profile (Sec. 7-8): d = 0.01 m with and without spring-force compensation
    (Figs. 13-16), d = 0.001 m without (Figs. 17-19).
``kim_singh_successive``
    Successive application (Sec. 6) with the Coulomb friction mis-estimated.

Options of each study are the keys of the scenario's ``[analysis]`` table (documented per study).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..analytic import kim_singh as ks
from ..checks import CheckResult
from ..parallel import run_sweep
from ..plan import lands_on_time_events
from ..scenario import Scenario, parse
from ..simulation import Run, resolve_engine, simulate
from ..tables import write_array_csv, write_rows
from . import AnalysisContext, AnalysisResult, register, scenario_run
from . import ks_plots as plots
from .ks_runs import cosim_point, parameter, settle

__all__ = ["fig3_5", "fig6", "fig7", "fig8_9", "map_grid", "sec8", "successive", "uncompensated_scenario"]

PLANT_KEYS = ("m1", "m2", "k", "fc", "fs")


# --------------------------------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------------------------------
def _check(name: str, got: float, bound: float, what: str) -> CheckResult:
    """``got <= bound`` (NaN fails)."""
    return CheckResult(name, "analysis", f"{what} <= {bound:g}", float(got), f"bound {bound:g}",
                       bool(got <= bound))


def _true(name: str, ok: bool, what: str, got: float = math.nan) -> CheckResult:
    return CheckResult(name, "analysis", what, float(got), "condition", bool(ok))


def _model(sc: Scenario, inst: str, overrides: dict[str, float] | None = None) -> ks.FloatingOscillator:
    """The floating oscillator an instance describes: the controller's model (``ctrl``) or the plant."""
    p = {n: parameter(sc, f"{inst}.{n}", overrides) for n in PLANT_KEYS}
    u_max = parameter(sc, "ctrl.u_max", overrides)
    return ks.FloatingOscillator(p["m1"], p["m2"], p["k"], p["fc"], p["fs"], u_max)


def _times(sc: Scenario, n: int = 3) -> tuple[float, ...]:
    return tuple(parameter(sc, f"ctrl.T{i}") for i in range(1, n + 1))


def _option(sc: Scenario, key: str, default: Any) -> Any:
    return sc.analysis.get(key, default)


def _final(res: np.ndarray, name: str) -> float:
    return float(res[name][-1])


def _need(run: Run, what: str) -> np.ndarray:
    if run.refused:
        raise RuntimeError(f"{what}: the co-simulation failed: {run.refused}")
    return run.res


def _sweep(tasks: list[dict[str, Any]], ctx: AnalysisContext, workers: int) -> list[dict[str, Any]]:
    """Run :func:`cosim_point` over ``tasks`` on Dask (``workers`` local processes, or ``ctx.scheduler``)."""
    return run_sweep(tasks, cosim_point, scheduler=ctx.scheduler, workers=workers, progress=False)


def _rows_table(rows: list[dict[str, Any]], columns: list[str], path: Path) -> list[Path]:
    return write_rows(rows, columns, path)


def _array_table(res: np.ndarray, path: Path) -> Path:
    return write_array_csv(res, path)


# --------------------------------------------------------------------------------------------------
# Figs. 3-5: the three-pulse move
# --------------------------------------------------------------------------------------------------
@register("kim_singh_fig3_5")
def fig3_5(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Three-pulse move of Sec. 6 (Figs. 3-5), co-simulated and compared with the closed form.

    Checks: amplitudes and final time against the independent Python design (relative 1e-9); the plant's
    own stop event against the designed Tf (1e-9 s); the co-simulated response against the closed form of
    Eq. 7, 11 at every communication point (1e-12 m, 1e-12 m/s); x1, x2 within 1e-9 m of d from Tf on; two
    stick/slip events only (breakaway at 0, rest at Tf: v1 never reaches zero in between).
    """
    out = AnalysisResult()
    res = _need(scenario_run(sc, ctx), "Figs. 3-5")
    model, plant = _model(sc, "ctrl"), _model(sc, "plant")
    d, T = parameter(sc, "ctrl.d"), _times(sc)
    des = ks.design_three_pulse(model, d, T)
    A_fmu = np.array([_final(res, f"ctrl.A{j}") for j in range(4)])
    tf_fmu = _final(res, "ctrl.t_final")
    rel = float(np.max(np.abs(A_fmu - np.array(des.A)) / np.abs(np.array(des.A))))
    out.checks.append(_check("amplitudes A0..A3: FMU design vs independent Python design", rel, 1e-9,
                             "max relative difference"))
    out.checks.append(_check("final time: FMU design vs Python design", abs(tf_fmu - des.Tf), 1e-9, "|dTf| [s]"))
    out.checks.append(_check("plant's own stop event at the designed Tf", abs(_final(res, "plant.t_event") - tf_fmu),
                             1e-9, "|t_event - Tf| [s]"))
    t = res["time"]
    before = t <= tf_fmu
    ref = ks.response(des, t[before])
    dx = max(float(np.max(np.abs(res["plant.x1"][before] - ref.x1))),
             float(np.max(np.abs(res["plant.x2"][before] - ref.x2))))
    dv = max(float(np.max(np.abs(res["plant.v1"][before] - ref.v1))),
             float(np.max(np.abs(res["plant.v2"][before] - ref.v2))))
    out.checks.append(_check("co-simulated positions vs closed form (Eq. 7, 11) on [0, Tf]", dx, 1e-12, "max |dx| [m]"))
    out.checks.append(_check("co-simulated velocities vs closed form on [0, Tf]", dv, 1e-12, "max |dv| [m/s]"))
    st = settle(res, d, plant.k, plant.m2, plant.fs)
    after = t >= tf_fmu
    x2dev = float(np.max(np.abs(res["plant.x2"][after] - d)))
    out.checks.append(_check("|x1 - d| at rest", abs(st.error1), 1e-9, "|x1 - d| [m]"))
    out.checks.append(_check("|x2 - d| from Tf on (residual vibration)", x2dev, 1e-9, "max |x2 - d| [m]"))
    out.checks.append(_true("two stick/slip events only: v1 > 0 on (0, Tf)", st.events == 2,
                            "events == 2", st.events))
    out.tables.append(_array_table(res, ctx.out_dir / "fig3_5_timeseries.csv"))
    out.tables += _rows_table([{"source": "FMU (paper's iteration)", **{f"A{j}": A_fmu[j] for j in range(4)},
                                "Tf": tf_fmu},
                               {"source": "Python (direct formulation)", **{f"A{j}": des.A[j] for j in range(4)},
                                "Tf": des.Tf}], ["source", "A0", "A1", "A2", "A3", "Tf"],
                              ctx.out_dir / "fig3_5_design.csv")
    title = f"d = {d:g} m, T = {', '.join(f'{x:g}' for x in T)} s (Kim & Singh 2005"
    out.plots.append(plots.input_profile(ctx.out_dir / "fig3_input.png", title + ", Fig. 3)",
                                         [(t, res["ctrl.u"], "u")], [(tf_fmu, "Tf")]))
    out.plots.append(plots.response(ctx.out_dir / "fig4_response.png", title + ", Fig. 4)", res, d, tf_fmu,
                                    (ref.t, ref.x1, ref.v1, ref.x2, ref.v2)))
    out.plots.append(plots.decoupled_states(ctx.out_dir / "fig5_decoupled.png", title + ", Fig. 5)", res, tf_fmu))
    out.notes.append(f"Fig. 3-5: A = {', '.join(f'{a:.4f}' for a in A_fmu)} N, Tf = {tf_fmu:.6f} s; "
                     f"|x1 - d| = {abs(st.error1):.2e} m, max |x2 - d| after Tf = {x2dev:.2e} m, least sampled "
                     f"v1 on (0, Tf) = {float(np.min(res['plant.v1'][(t > 0) & (t < tf_fmu)])):.4g} m/s; "
                     f"closed form agrees to {dx:.1e} m, {dv:.1e} m/s.")
    return out


# --------------------------------------------------------------------------------------------------
# Figs. 6 and 7: amplitude sweeps
# --------------------------------------------------------------------------------------------------
def _amplitudes(rows: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    A = np.array([[r.get(f"A{j}", math.nan) if not r.get("refused") and not r.get("error") else math.nan
                   for j in range(4)] for r in rows], dtype=float)
    refused = np.array([bool(r.get("refused") or r.get("error")) for r in rows])
    return A, refused


def _reason(text: str) -> str:
    """The design status named in an FMU refusal (``PD_...`` / ``stiction design status``)."""
    for tok in ("PD_ILL_CONDITIONED", "PD_NO_COAST_SOLUTION", "PD_NO_CONVERGENCE", "PD_A0_BELOW_STATIC",
                "PD_AMPLITUDE_ABOVE_MAX", "PD_VELOCITY_NOT_POSITIVE", "PD_BAD_INPUT"):
        if tok in text:
            return tok
    return text[:80]


def _binding(text: str) -> str:
    """The binding constraint an FMU refusal names (``... (binding constraint: u_max)``), or ``""``."""
    m = re.search(r"\(binding constraint: ([^)]*)\)", text)
    return m.group(1) if m else ""


def _accepted_exact(rows: list[dict[str, Any]]) -> tuple[float, float, float]:
    """Worst |x1 - d|, max |x2 - d| after Tf and least v1 over the accepted designs."""
    ok = [r for r in rows if not r.get("refused") and not r.get("error")]
    if not ok:
        return math.nan, math.nan, math.nan
    return (max(abs(r["error1"]) for r in ok), max(r["x2_dev_max"] for r in ok), min(r["v1_min"] for r in ok))


@register("kim_singh_fig6")
def fig6(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Pulse amplitudes versus the commanded displacement (Fig. 6), one co-simulation per displacement.

    Options: ``d_min``, ``d_max`` [m] and ``n`` (log-spaced grid; ``n_quick`` in quick mode), ``workers``.
    Checks: every accepted design brings both masses to d within 1e-9 m without reversal; the FMU never
    accepts a displacement outside the analytic bounds (Eq. 27-41; :func:`ks.displacement_bounds`);
    amplitudes agree with the Python design (relative 1e-9). How many displacements inside the bounds the
    FMU refuses (its fixed-point iteration, Sec. 4) is reported as a check too.
    """
    out = AnalysisResult()
    model, T = _model(sc, "ctrl"), _times(sc)
    n = int(_option(sc, "n_quick", 8) if ctx.quick else _option(sc, "n", 40))
    d_lo, d_hi = float(_option(sc, "d_min", 0.002)), float(_option(sc, "d_max", 0.32))
    n_log = max(2, n // 5)  # a fifth of the points log-spaced over the first decade, where the lower bound is
    d = np.unique(np.r_[np.geomspace(d_lo, 10 * d_lo, n_log, endpoint=False), np.linspace(10 * d_lo, d_hi, n - n_log)])
    tasks = [{"scenario": str(sc.file), "fmi_version": ctx.fmi_version, "engine": ctx.engine,
              "parameters": {"ctrl.d": float(x)}} for x in d]
    rows = _sweep(tasks, ctx, int(_option(sc, "workers", 2)))
    for r, x in zip(rows, d, strict=True):
        r["d"] = float(x)
    A, refused = _amplitudes(rows)
    bounds = ks.displacement_bounds(model, T)
    inside = (d > bounds.d_min) & (d < bounds.d_max)
    d_ref = np.r_[np.geomspace(bounds.d_min, 10 * d_lo, 20, endpoint=False), np.linspace(10 * d_lo, bounds.d_max, 100)]
    ref = ks.displacement_map(model, T, d_ref)
    rel = []
    for i in np.flatnonzero(~refused):
        a_py = np.array(ks.design_three_pulse(model, float(d[i]), T).A)
        rel.append(float(np.max(np.abs(A[i] - a_py) / np.abs(a_py))))
    e1, x2dev, v1min = _accepted_exact(rows)
    out.checks.append(_check("accepted designs: |x1 - d| at rest", e1, 1e-9, "max |x1 - d| [m]"))
    out.checks.append(_check("accepted designs: |x2 - d| from Tf on", x2dev, 1e-9, "max |x2 - d| [m]"))
    out.checks.append(_true("accepted designs: mass 1 never slides backward", bool(v1min >= 0.0), "v1 >= 0",
                            v1min))
    out.checks.append(_true("no accepted design outside the analytic bounds (Eq. 27-41)",
                            not bool(np.any(~refused & ~inside)), "accepted implies d_min < d < d_max",
                            float(np.sum(~refused & ~inside))))
    out.checks.append(_check("amplitudes: FMU vs Python design", max(rel) if rel else math.nan, 1e-9,
                             "max relative difference"))
    out.checks.append(_check("displacements inside the bounds that the FMU refuses", float(np.sum(refused & inside)),
                             0.0, "count"))
    rows_out = [{"d": r["d"], **{f"A{j}": A[i, j] for j in range(4)}, "Tf": r.get("Tf", math.nan),
                 "error1": r.get("error1", math.nan), "x2_dev_max": r.get("x2_dev_max", math.nan),
                 "v1_min": r.get("v1_min", math.nan), "inside_bounds": bool(inside[i]),
                 "refused": _reason(r.get("refused") or r.get("error", ""))} for i, r in enumerate(rows)]
    out.tables += _rows_table(rows_out, list(rows_out[0]), ctx.out_dir / "fig6_amplitudes.csv")
    spans = [(d[0], bounds.d_min, "v1 reaches 0"), (bounds.d_max, d[-1], "|u| > u_max")]
    out.plots.append(plots.amplitude_sweep(ctx.out_dir / "fig6_amplitudes.png",
                                           f"Amplitudes vs displacement, T = {', '.join(f'{x:g}' for x in T)} s "
                                           "(Kim & Singh 2005, Fig. 6)", d, A, refused, "d [m]", ref.d, ref.A,
                                           spans))
    refusals = sorted({_reason(r.get("refused", "")) for r in rows if r.get("refused")})
    out.notes.append(f"Fig. 6: analytic bounds d_min = {bounds.d_min:.6f} m (paper 0.0039), d_max = "
                     f"{bounds.d_max:.6f} m (paper 0.278); the FMU accepted {int(np.sum(~refused))} of {n} "
                     f"displacements, refused {int(np.sum(refused & inside))} inside the bounds; refusal reasons: "
                     f"{', '.join(refusals) or 'none'}.")
    return out


@register("kim_singh_fig7")
def fig7(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Pulse amplitudes versus the flexible frequency (Fig. 7); plant and model retuned together.

    ``k = omega^2 m1 m2 / (m1 + m2)`` for both instances. Options: ``omega_min``, ``omega_max`` [rad/s],
    ``n`` (``omega_quick``: an explicit list in quick mode), ``workers``. Checks: accepted designs exact in
    co-simulation; the FMU designs every move by the same search (the paper's iteration, its secant variant,
    the scan over the coast time) and refuses only where the independent Python formulation
    (:func:`ks.three_pulse_designs`, every root in its window) has no feasible design, naming the binding
    constraint (CSV column ``binding``, written beside each refusal in the plot); accepted amplitudes agree with
    the least-Tc feasible Python design. The band where the paper's fixed-point iteration repels
    (:func:`ks.iteration_failure_band`; the paper: no solution for 76-79 rad/s) is shaded.
    """
    out = AnalysisResult()
    model, T, d = _model(sc, "ctrl"), _times(sc), parameter(sc, "ctrl.d")
    if ctx.quick:
        omega = np.array([float(x) for x in _option(sc, "omega_quick", [40.0, 50.0, 60.0, 77.0, 78.5, 80.0, 90.0])])
    else:
        omega = np.linspace(float(_option(sc, "omega_min", 20.0)), float(_option(sc, "omega_max", 100.0)),
                            int(_option(sc, "n", 81)))
    mu = model.m1 * model.m2 / model.total_mass
    tasks = [{"scenario": str(sc.file), "fmi_version": ctx.fmi_version, "engine": ctx.engine,
              "parameters": {"ctrl.k": float(w * w * mu), "plant.k": float(w * w * mu)}} for w in omega]
    rows = _sweep(tasks, ctx, int(_option(sc, "workers", 2)))
    A, refused = _amplitudes(rows)
    w_sing = 2.0 * math.pi / (T[2] - T[0])
    band = ks.iteration_failure_band(model, T, d, w_sing)
    in_band = (omega > band.omega_lo) & (omega < band.omega_hi)
    fmap = ks.frequency_map(model, T, d, np.linspace(omega.min(), omega.max(), 161))
    py_any_feasible = np.isfinite(ks.frequency_map(model, T, d, omega).Tf_feasible)
    rel = []
    for i in np.flatnonzero(~refused):
        try:
            a_py = np.array(ks.design_three_pulse(model.with_omega(float(omega[i])), d, T, feasible_only=True).A)
        except ks.DesignError:
            continue
        rel.append(float(np.max(np.abs(A[i] - a_py) / np.abs(a_py))))
    e1, x2dev, v1min = _accepted_exact(rows)
    out.checks.append(_check("accepted designs: |x1 - d| at rest", e1, 1e-9, "max |x1 - d| [m]"))
    out.checks.append(_check("accepted designs: |x2 - d| from Tf on", x2dev, 1e-9, "max |x2 - d| [m]"))
    out.checks.append(_true("accepted designs: mass 1 never slides backward", bool(v1min >= 0.0), "v1 >= 0", v1min))
    binding = [_binding(r.get("refused") or r.get("error", "")) for r in rows]
    out.checks.append(_check("the FMU accepts exactly where the independent Python design has a feasible design "
                             "(refusals only where nothing is feasible)",
                             float(np.sum(~refused != py_any_feasible)), 0.0, "mismatches"))
    out.checks.append(_true("every refusal names its binding constraint",
                            all(binding[i] for i in np.flatnonzero(refused)), "named",
                            float(sum(1 for i in np.flatnonzero(refused) if not binding[i]))))
    out.checks.append(_check("amplitudes: FMU vs Python design", max(rel) if rel else math.nan, 1e-9,
                             "max relative difference"))
    rows_out = [{"omega": float(omega[i]), "k": float(omega[i] ** 2 * mu), **{f"A{j}": A[i, j] for j in range(4)},
                 "Tf": r.get("Tf", math.nan), "cond": r.get("cond", math.nan), "error1": r.get("error1", math.nan),
                 "in_failure_band": bool(in_band[i]), "refused": _reason(r.get("refused") or r.get("error", "")),
                 "binding": binding[i]}
                for i, r in enumerate(rows)]
    out.tables += _rows_table(rows_out, list(rows_out[0]), ctx.out_dir / "fig7_amplitudes.csv")
    out.plots.append(plots.amplitude_sweep(ctx.out_dir / "fig7_amplitudes.png",
                                           f"Amplitudes vs frequency, d = {d:g} m (Kim & Singh 2005, Fig. 7)", omega, A,
                                           refused, "omega [rad/s]", fmap.omega, fmap.A_feasible,
                                           [(band.omega_lo, band.omega_hi, "iteration repels")],
                                           [binding[i] for i in np.flatnonzero(refused)]))
    out_band = ~in_band & refused
    out.notes.append(f"Fig. 7: Eq. 43 singular at {w_sing:.3f} rad/s; the paper's iteration fails on "
                     f"({band.omega_lo:.2f}, {band.omega_hi:.2f}) rad/s (paper: no solution 76-79 rad/s); the FMU, "
                     f"which searches past the iteration, refused {int(np.sum(refused & in_band))} of "
                     f"{int(np.sum(in_band))} frequencies in the band and {int(np.sum(out_band))} outside it"
                     + (" (" + ", ".join(f"{omega[i]:g} rad/s: {binding[i]}" for i in np.flatnonzero(refused)) + ")"
                        if refused.any() else "") + ".")
    return out


# --------------------------------------------------------------------------------------------------
# Figs. 8-9: mis-estimated spring constant and friction
# --------------------------------------------------------------------------------------------------
def map_grid(sc: Scenario, quick: bool) -> tuple[np.ndarray, np.ndarray]:
    """The relative estimate errors of k and fc swept by ``kim_singh_fig8_9``; both contain 0.

    Options ``k_error``, ``fc_error`` (largest |error|, default 0.2) and ``n`` (odd; ``n_quick`` in quick
    mode) give ``linspace(-e, e, n)``.
    """
    n = int(_option(sc, "n_quick", 5) if quick else _option(sc, "n", 17))
    n += 1 - n % 2
    ek, ef = float(_option(sc, "k_error", 0.2)), float(_option(sc, "fc_error", 0.2))
    return np.linspace(-ek, ek, n), np.linspace(-ef, ef, n)


def _exact_reference(plant: ks.FloatingOscillator, row: dict[str, Any], T: tuple[float, ...], target: float,
                     t_end: float) -> tuple[float, float]:
    """Final error of mass 1 and residual vibration from the exact Python simulator, for the amplitudes
    the FMU designed (a direct check of one map point)."""
    A0, A1, A2, _ = (row[f"A{j}"] for j in range(4))
    u = ks.PiecewiseConstantInput((0.0, *T), (A0, A0 - A1, A0 - A1 + A2, 0.0))
    sp = plant
    x1, _, x2, v2 = ks.simulate(sp, u, t_end).state(t_end)
    return x1 - target, math.hypot(x2 - x1, v2 / sp.omega_s)


@register("kim_singh_fig8_9")
def fig8_9(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Final error of mass 1 (Fig. 8) and residual energy (Fig. 9) over the estimate errors of k and fc.

    The controller designs with ``k (1 + e_k)`` and ``fc (1 + e_fc)``; the plant keeps ``k`` and ``fc``.
    One co-simulation per grid point (Dask). Checks: at zero error the move is exact (1e-9 m); every run
    ends with mass 1 stuck for good; ``sign(x1 - d) = sign(e_fc)`` along ``e_k = 0`` (an overestimated
    friction pushes too hard); a corner point agrees with the exact Python simulator fed the FMU's own
    amplitudes (1e-12 m).
    """
    out = AnalysisResult()
    plant = _model(sc, "plant")
    T, d = _times(sc), parameter(sc, "ctrl.d")
    ek, ef = map_grid(sc, ctx.quick)
    k0, fc0 = parameter(sc, "ctrl.k"), parameter(sc, "ctrl.fc")
    tasks = [{"scenario": str(sc.file), "fmi_version": ctx.fmi_version, "engine": ctx.engine,
              "parameters": {"ctrl.k": k0 * (1.0 + a), "ctrl.fc": fc0 * (1.0 + b)}, "e_k": float(a), "e_fc": float(b)}
             for a in ek for b in ef]
    rows = _sweep(tasks, ctx, int(_option(sc, "workers", 2)))
    shape = (len(ek), len(ef))

    def grid(key: str) -> np.ndarray:
        return np.array([r.get(key, math.nan) if not r.get("refused") else math.nan for r in rows],
                        dtype=float).reshape(shape)

    e1, R, Ev, Er, stuck = grid("error1"), grid("residual_vibration"), grid("vibration_energy"), \
        grid("residual_energy"), grid("stuck_for_good")
    i0, j0 = len(ek) // 2, len(ef) // 2
    refused = [r for r in rows if r.get("refused") or r.get("error")]
    out.checks.append(_check("no refused or failed point", float(len(refused)), 0.0, "count"))
    out.checks.append(_check("zero estimate error: |x1 - d|", abs(e1[i0, j0]), 1e-9, "|x1 - d| [m]"))
    out.checks.append(_check("zero estimate error: residual vibration", R[i0, j0], 1e-9, "R [m]"))
    out.checks.append(_true("mass 1 stuck for good at the end of every run", bool(np.all(stuck == 1.0)),
                            "all stuck, k R <= fs", float(np.nansum(stuck != 1.0))))
    sign_ok = all(np.sign(e1[i0, j]) == np.sign(ef[j]) for j in range(len(ef)) if j != j0)
    out.checks.append(_true("sign(x1 - d) = sign(fc estimate error) at e_k = 0", sign_ok,
                            "overestimated fc overshoots, underestimated stops short"))
    corner = rows[0]
    if not corner.get("refused"):
        e_ref, R_ref = _exact_reference(plant, corner, T, d, sc.stop)
        out.checks.append(_check(f"point e_k = {ek[0]:+g}, e_fc = {ef[0]:+g}: co-simulation vs exact Python "
                                 "simulation of the FMU's amplitudes",
                                 max(abs(corner["error1"] - e_ref), abs(corner["residual_vibration"] - R_ref)), 1e-12,
                                 "max(|d e1|, |d R|) [m]"))
    rows_out = [{"e_k": r["e_k"], "e_fc": r["e_fc"], "error1": r.get("error1", math.nan),
                 "residual_vibration": r.get("residual_vibration", math.nan),
                 "vibration_energy": r.get("vibration_energy", math.nan),
                 "residual_energy": r.get("residual_energy", math.nan), "t_rest": r.get("t_rest", math.nan),
                 "A0": r.get("A0", math.nan), "A1": r.get("A1", math.nan), "A2": r.get("A2", math.nan),
                 "A3": r.get("A3", math.nan), "Tf": r.get("Tf", math.nan),
                 "refused": _reason(r.get("refused") or r.get("error", ""))} for r in rows]
    out.tables += _rows_table(rows_out, list(rows_out[0]), ctx.out_dir / "fig8_9_map.csv")
    out.plots.append(plots.error_map(ctx.out_dir / "fig8_error.png", "Final error of mass 1, x1 - d "
                                     "(Kim & Singh 2005, Fig. 8)", ek, ef, 1e3 * e1, "x1 - d [mm]"))
    out.plots.append(plots.error_map(ctx.out_dir / "fig9_residual_energy.png", "Residual energy "
                                     "(Kim & Singh 2005, Fig. 9)", ek, ef, Er, "residual energy [J]"))
    out.plots.append(plots.error_map(ctx.out_dir / "fig9_vibration_energy.png", "Residual vibration energy of mass 2",
                                     ek, ef, Ev, "vibration energy [J]"))
    sens_fc = float(np.nanmax(np.abs(e1[i0, :])))
    sens_k = float(np.nanmax(np.abs(e1[:, j0])))
    out.notes.append(f"Figs. 8-9 ({len(ek)}x{len(ef)} grid, errors up to {100 * ek[-1]:.0f}% in k and "
                     f"{100 * ef[-1]:.0f}% in fc): |x1 - d| up to {sens_fc * 1e3:.3f} mm along the fc axis vs "
                     f"{sens_k * 1e3:.3f} mm along the k axis (paper: more sensitive to friction); at e_k = 0, "
                     f"fc +{100 * ef[-1]:.0f}%: x1 - d = {e1[i0, -1] * 1e3:+.3f} mm, residual energy "
                     f"{Er[i0, -1]:.4g} J; fc -{100 * ef[-1]:.0f}%: x1 - d = {e1[i0, 0] * 1e3:+.3f} mm, "
                     f"{Er[i0, 0]:.4g} J (paper: overestimated friction raises the residual energy faster). "
                     "Residual energy = k (x2 - x1)^2/2 + m2 v2^2/2 + k (x1 - d)^2/2 (our reading of Fig. 9).")
    return out


# --------------------------------------------------------------------------------------------------
# Sec. 8: stiction-aware profile
# --------------------------------------------------------------------------------------------------
def uncompensated_scenario(sc: Scenario, res: np.ndarray) -> Scenario:
    """The plant alone, driven by the co-simulated input of ``res`` with the spring-force compensation on
    ``[tau, T3)`` replaced by zero: the profile of Fig. 10 / Fig. 13 as a signal table.

    The PulseSequencer plays ``compensation = 0`` itself when Eq. 44 fails (with a warning that mass 1 will
    not stay stuck); this signal table is the independent way to the uncompensated case of Figs. 13 and 15.
    """
    t, u = res["time"], res["ctrl.u"].copy()
    tau, T3 = _final(res, "ctrl.tau"), parameter(sc, "ctrl.T3")
    u[(t >= tau) & (t < T3 - 1e-9)] = 0.0
    keep = np.r_[True, np.diff(u) != 0.0]
    data = {k: v for k, v in sc.raw.items() if k not in ("fmus", "connections", "record", "checks", "analysis")}
    data["scenario"] = {**sc.raw["scenario"], "name": f"{sc.name}_uncompensated"}
    data["fmus"] = {"plant": sc.raw["fmus"]["plant"]}
    data["signals"] = [{"to": "plant.u", "times": [float(x) for x in t[keep]], "values": [float(x) for x in u[keep]]}]
    data["record"] = {"variables": [v for v in sc.record if v.startswith("plant.")]}
    return parse(data, sc.file)


def _stuck_window(res: np.ndarray, tau: float, T3: float) -> np.ndarray:
    t = res["time"]
    return (t > tau) & (t < T3)


def _sec8_case(label: str, res: np.ndarray, d: float, plant: ks.FloatingOscillator, tau: float,
               T3: float) -> dict[str, float]:
    st = settle(res, d, plant.k, plant.m2, plant.fs)
    w = _stuck_window(res, tau, T3)
    back = res["plant.mode"] < 0
    return {"case": label, "error1": st.error1, "residual_vibration": st.residual_vibration,
            "v1_min": st.v1_min, "backward_samples": float(np.sum(back)),
            "x1_stuck": float(np.median(res["plant.x1"][w])) if w.any() else math.nan,
            "spring_force_max_stuck": float(np.max(np.abs(res["plant.spring_force"][w]))) if w.any() else math.nan,
            "t_rest": st.t_rest, "events": float(st.events), "stuck_for_good": float(st.stuck_for_good)}


@register("kim_singh_sec8")
def sec8(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Stiction-aware profile of Sec. 7 in co-simulation (Sec. 8, Figs. 13-19).

    Runs the scenario with its ``compensation``; compares tau and the stuck position with the independent
    Python design and the final state with the exact Python simulation of the same profile. If the
    scenario compensates, it also plays the uncompensated profile (:func:`uncompensated_scenario`; the FMU
    plays ``compensation = 0`` there with a warning naming Eq. 44, and the same response, which is checked)
    and bounds the backward slip that
    the communication grid causes: the compensation starts at the first communication point after tau,
    so for ``delay`` seconds mass 1 slides back under at most ``a = (|k psi(tau)| - fc) / m1``:
    ``|v1| <= a delay``. Options ``steps`` and, with the native engine, ``steps_native`` (communication
    steps [s], skipped in quick mode) repeat the compensated run to show the artefact vanish with the step
    (the final error goes as ``delay^2``); option ``halfway = true`` checks the paper's remark that mass 1
    sticks very close to d/2 (within 5% of d).
    """
    out = AnalysisResult()
    model, plant = _model(sc, "ctrl"), _model(sc, "plant")
    d, T = parameter(sc, "ctrl.d"), _times(sc, 4)
    comp = int(parameter(sc, "ctrl.compensation"))
    res = _need(scenario_run(sc, ctx), "Sec. 8")
    tau, tf = _final(res, "ctrl.tau"), _final(res, "ctrl.t_final")
    des = ks.design_stiction_profile(model, d, *T)
    out.checks.append(_check("tau: FMU design vs Python design", abs(tau - des.tau), 1e-9, "|d tau| [s]"))
    main = _sec8_case(f"co-simulation, compensation = {comp}, step {sc.step:g} s", res, d, plant, tau, T[2])
    cases: list[dict[str, Any]] = []
    tag = f"d = {d:g} m, T = {', '.join(f'{x:g}' for x in T)} s"
    if comp != 0:
        unc_sc = uncompensated_scenario(sc, res)
        r_unc = _need(simulate(unc_sc, ctx.fmi_version, ctx.engine), "Sec. 8 without compensation")
        unc = _sec8_case("co-simulation, no compensation (signal table)", r_unc, d, plant, tau, T[2])
        ref = ks.evaluate_profile(des, ks.stiction_profile(des, "none"))
        cases += [unc, {"case": "Python exact simulation, no compensation", "error1": ref.x1_error,
                        "residual_vibration": ref.residual_vibration, "v1_min": ref.v1_min, "t_rest": ref.t_rest,
                        "spring_force_max_stuck": ref.spring_force_max_tau_T3}]
        out.checks.append(_check("no compensation: final error, co-simulation vs Python exact simulation",
                                 abs(unc["error1"] - ref.x1_error), 1e-12, "|d e1| [m]"))
        out.checks.append(_check("no compensation: residual vibration, co-simulation vs Python",
                                 abs(unc["residual_vibration"] - ref.residual_vibration), 1e-12, "|d R| [m]"))
        out.checks.append(_true("no compensation: mass 1 slides backward (Fig. 15)", unc["v1_min"] < 0.0,
                                "v1_min < 0", unc["v1_min"]))
        own = simulate(sc, ctx.fmi_version, ctx.engine, {"ctrl.compensation": 0.0})
        warn = [m for m in own.messages.get("ctrl", []) if "Eq. 44" in m and m.startswith("WARNING")]
        out.checks.append(_true("the FMU plays compensation = 0 here with a warning naming Eq. 44 and fs",
                                not own.refused and bool(warn) and "fs" in warn[0], "FMI warning naming Eq. 44"))
        if not own.refused:
            dev = max(float(np.max(np.abs(own.res[f"plant.{n}"] - r_unc[f"plant.{n}"]))) for n in ("x1", "x2"))
            out.checks.append(_check("compensation = 0 in the FMU vs the signal table", dev, 0.0, "max |d x| [m]"))
        out.notes.append("Sec. 8: compensation = 0: " + (warn[0][9:300] if warn else own.refused[:300]))
        # FMI 2: the compensation waits for the first communication point after tau; FMI 3 event mode: the
        # sequencer announces tau and the engines stop there, so there is no onset delay on any step
        exact = lands_on_time_events(sc, ctx.fmi_version)
        delay = 0.0 if exact else math.ceil((tau - 1e-12) / sc.step) * sc.step - tau
        a_back = max(0.0, (plant.k * abs(des.psi0) - plant.fc) / plant.m1)
        main["onset_delay"] = delay
        out.checks.append(_check("compensated: backward velocity only while the compensation waits for the grid",
                                 -main["v1_min"], a_back * delay, f"-v1_min [m/s] (a delay, delay = {delay:.4g} s)"))
        out.checks.append(_check("compensated: backward sliding seen at one communication point at most",
                                 main["backward_samples"], 1.0, "samples with mode = -1"))
        runs = [main]
        steps = [float(x) for x in _option(sc, "steps", [])]
        if resolve_engine(ctx.engine)[0] == "native":
            steps += [float(x) for x in _option(sc, "steps_native", [])]
        for hs in ([] if ctx.quick else steps):
            stop = hs * math.ceil((tf + 0.01) / hs)  # at rest for good shortly after Tf
            rs = _need(simulate(sc, ctx.fmi_version, ctx.engine, step=hs, stop=stop), f"Sec. 8, step {hs}")
            c = _sec8_case(f"co-simulation, compensation = {comp}, step {hs:g} s", rs, d, plant, tau, T[2])
            c["onset_delay"] = 0.0 if exact else math.ceil((tau - 1e-12) / hs) * hs - tau
            cases.append(c)
            runs.append(c)
        if exact:
            worst = max(abs(r["error1"]) for r in runs)
            out.checks.append(_check("compensated, FMI 3 event mode: final error at round-off on every step (the "
                                     "compensation starts at tau itself)", worst, 1e-12, "max |x1 - d| [m]"))
            out.notes.append("Sec. 8: FMI 3 event mode lands on tau and on every compensation sample, so the "
                             "onset-delay study (error ~ delay^2, FMI 2) does not apply: |x1 - d| = "
                             + ", ".join(f"{abs(r['error1']):.2g}" for r in runs) + " m")
        elif len(runs) >= 3:
            x = np.log([r["onset_delay"] for r in runs])
            y = np.log([abs(r["error1"]) for r in runs])
            slope = float(np.polyfit(x, y, 1)[0])
            out.checks.append(_check("compensated: final error shrinks with the onset delay squared",
                                     abs(slope - 2.0), 0.1, "|order - 2| of |x1 - d| vs delay"))
            ratios = ", ".join(f"{abs(r['error1']) / r['onset_delay'] ** 2:.3g}" for r in runs)
            hs_all = ", ".join(str(r["case"]).split("step ")[-1] for r in runs)
            out.notes.append(f"Sec. 8: |x1 - d| / delay^2 = {ratios} m/s^2 for steps {hs_all} (order {slope:.3f})")
        u_unc = np.array([unc_sc.signals[0].value(float(x)) for x in r_unc["time"]])
        out.plots.append(plots.input_profile(ctx.out_dir / "fig13_input.png", f"Control input, {tag} (Fig. 13)",
                                             [(r_unc["time"], u_unc, "u")], [(tau, "tau"), (tf, "Tf")]))
        out.plots.append(plots.input_profile(ctx.out_dir / "fig14_input_compensated.png",
                                             f"Control input with spring-force compensation, {tag} (Fig. 14)",
                                             [(res["time"], res["ctrl.u"], "u")], [(tau, "tau"), (tf, "Tf")]))
        out.plots.append(plots.response(ctx.out_dir / "fig15_response.png",
                                        f"Response without compensation, {tag} (Fig. 15)", r_unc, d, tf))
        out.plots.append(plots.response(ctx.out_dir / "fig16_response_compensated.png",
                                        f"Response with compensation, {tag} (Fig. 16)", res, d, tf))
    else:
        ev = ks.evaluate_profile(des, ks.stiction_profile(des, "none"))
        cases.append({"case": "Python exact simulation, no compensation", "error1": ev.x1_error,
                      "residual_vibration": ev.residual_vibration, "v1_min": ev.v1_min, "t_rest": ev.t_rest,
                      "spring_force_max_stuck": ev.spring_force_max_tau_T3})
        w = _stuck_window(res, tau, T[2])
        out.checks.append(_true("no compensation needed: mass 1 stays stuck on (tau, T3) (Eq. 44 holds)",
                                bool(np.all(res["plant.mode"][w] == 0.0)) and main["events"] == 4.0,
                                "mode 0 on (tau, T3), 4 events", main["events"]))
        out.notes.append(f"Sec. 8: Eq. 44 margin of the design: spring force on [tau, T3] in "
                         f"[{des.spring_force_min:.2f}, {des.spring_force_max:.2f}] N, fs = {plant.fs:g} N")
        out.checks.append(_true("mass 1 never slides backward", main["v1_min"] >= 0.0, "v1 >= 0", main["v1_min"]))
        out.checks.append(_check("stuck position vs Python design", abs(main["x1_stuck"] - des.x1s), 1e-12,
                                 "|x1s - x1s(design)| [m]"))
        out.plots.append(plots.input_profile(ctx.out_dir / "fig17_input.png", f"Control input, {tag} (Fig. 17)",
                                             [(res["time"], res["ctrl.u"], "u")], [(tau, "tau"), (tf, "Tf")]))
        out.plots.append(plots.response(ctx.out_dir / "fig18_response.png", f"Response, {tag} (Fig. 18)", res, d,
                                        tf))
        out.plots.append(plots.decoupled_states(ctx.out_dir / "fig19_decoupled.png",
                                                f"Decoupled states, {tag} (Fig. 19)", res, tf))
    cases.insert(0, main)
    if comp == 0:
        out.checks.append(_check("|x1 - d| at rest", abs(main["error1"]), 1e-9, "|x1 - d| [m]"))
        out.checks.append(_check("residual vibration of mass 2", main["residual_vibration"], 1e-9, "R [m]"))
    if _option(sc, "halfway", False):
        out.checks.append(_check("mass 1 sticks close to d/2 (Sec. 8)", abs(main["x1_stuck"] / d - 0.5), 0.05,
                                 "|x1s/d - 1/2|"))
    cols = ["case", "error1", "residual_vibration", "v1_min", "backward_samples", "x1_stuck",
            "spring_force_max_stuck", "t_rest", "events", "stuck_for_good", "onset_delay"]
    out.tables += _rows_table(cases, cols, ctx.out_dir / "sec8_cases.csv")
    out.tables.append(_array_table(res, ctx.out_dir / "sec8_timeseries.csv"))
    x1s = main["x1_stuck"]
    out.notes.append(f"Sec. 8, {tag}: tau = {tau:.6f} s, x1s = {x1s:.6g} m = {x1s / d:.4f} d, max |k (x2 - x1)| "
                     f"while stuck = {main['spring_force_max_stuck']:.1f} N (fs = {plant.fs:g} N).")
    for c in cases:
        out.notes.append("Sec. 8 case: " + ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k}: {v}"
                                                       for k, v in c.items()))
    return out


# --------------------------------------------------------------------------------------------------
# Successive application
# --------------------------------------------------------------------------------------------------
def _moves(res: np.ndarray, k: float, m2: float) -> list[dict[str, float]]:
    """Every move the sequencer made: start time, error and design at the start, and the residual vibration
    of mass 2 it starts with (``sqrt((x2 - x1)^2 + (v2/omega_s)^2)``, mass 1 at rest) [m]."""
    mv = res["ctrl.moves"]
    ws = math.sqrt(k / m2)
    out = []
    for n in np.unique(mv):
        i = int(np.argmax(mv == n))
        x1, x2, v2 = (float(res[f"plant.{v}"][i]) for v in ("x1", "x2", "v2"))
        out.append({"move": float(n), "t_start": float(res["time"][i]), "error": float(res["ctrl.error"][i]),
                    "Tf": float(res["ctrl.Tf"][i]), "A0": float(res["ctrl.A0"][i]),
                    "vibration_at_start": math.hypot(x2 - x1, v2 / ws)})
    return out


def _replay_move(res: np.ndarray, i0: int, i1: int, plant: ks.FloatingOscillator, t_end: float) -> tuple:
    """State ``t_end`` after sample ``i0`` when the recorded input of samples ``i0 .. i1 - 1`` (each held over
    its step, zero from sample ``i1`` on) drives ``plant`` from the recorded state at ``i0`` (exact
    stick/slip simulation)."""
    t = res["time"][i0:i1 + 1] - res["time"][i0]
    u = np.r_[res["ctrl.u"][i0:i1], 0.0]
    keep = np.r_[True, np.diff(u) != 0.0]
    x0 = tuple(float(res[f"plant.{n}"][i0]) for n in ("x1", "v1", "x2", "v2"))
    prof = ks.PiecewiseConstantInput(tuple(float(x) for x in t[keep]), tuple(float(x) for x in u[keep]))
    return ks.simulate(plant, prof, t_end, x0).state(t_end)


@register("kim_singh_successive")
def successive(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Successive application of the three-pulse move (Sec. 6) with a mis-estimated Coulomb friction.

    Option ``fc_errors`` (list of relative errors of the controller's fc; default the scenario's own).
    For each: the moves the sequencer made, the error and the vibration of mass 2 before each, why it
    stopped. Checks: the first move's error equals the exact Python simulation of the FMU's amplitudes
    (1e-12 m); every later move starts from rest and was designed from the measured state (its recorded
    input, replayed from that state on the controller's own plant model, ends at the target with no
    vibration, 1e-9); the error shrinks; the outcome against ``tol``.
    """
    out = AnalysisResult()
    plant = _model(sc, "plant")
    fc_true = plant.fc
    errs = [float(x) for x in _option(sc, "fc_errors", [parameter(sc, "ctrl.fc") / fc_true - 1.0])]
    tol = parameter(sc, "ctrl.tol")
    T = _times(sc)
    rows: list[dict[str, Any]] = []
    for e in errs:
        run = simulate(sc, ctx.fmi_version, ctx.engine, {"ctrl.fc": fc_true * (1.0 + e)})
        res = _need(run, f"successive application, fc error {e:+g}")
        target = _final(res, "ctrl.target")
        mv = _moves(res, plant.k, plant.m2)
        # first move, exactly: the FMU's first-move amplitudes on the exact Python simulator
        A0, A1, A2 = mv[0]["A0"], float(res["ctrl.A1"][0]), float(res["ctrl.A2"][0])
        u = ks.PiecewiseConstantInput((0.0, *T), (A0, A0 - A1, A0 - A1 + A2, 0.0))
        t1 = mv[1]["t_start"] if len(mv) > 1 else sc.stop
        x1_ref = ks.simulate(plant, u, t1).state(t1)[0]
        first_err = target - x1_ref
        final_err = target - _final(res, "plant.x1")
        label = f"fc estimate {100 * e:+.0f}%"
        if len(mv) > 1:
            out.checks.append(_check(f"{label}: error after move 1, co-simulation vs exact Python simulation",
                                     abs(mv[1]["error"] - first_err), 1e-12, "|d error| [m]"))
            at_rest = all(float(res["plant.v1"][int(np.argmax(res["time"] >= m["t_start"]))]) == 0.0 for m in mv[1:])
            out.checks.append(_true(f"{label}: every later move starts with mass 1 at rest", at_rest, "v1 == 0"))
            model = _model(sc, "ctrl", {"ctrl.fc": fc_true * (1.0 + e)})
            starts = [int(np.argmax(res["time"] >= m["t_start"])) for m in mv]
            miss = 0.0
            for i0, i1 in zip(starts[1:], [*starts[2:], len(res) - 1], strict=True):
                xm = _replay_move(res, i0, i1, model, float(res["time"][i1] - res["time"][i0]) + 1.0)
                miss = max(miss, abs(xm[0] - target), abs(xm[2] - target), abs(xm[1]), abs(xm[3]))
            out.checks.append(_check(f"{label}: moves 2.. designed from the measured state (replayed on the "
                                     "controller's model they end at the target, at rest)", miss, 1e-9,
                                     "max |x - target|, |v| [m, m/s]"))
        out.checks.append(_true(f"{label}: successive application reduces the error", abs(final_err) < abs(first_err),
                                "|final error| < |error after move 1|", abs(final_err)))
        status = int(_final(res, "ctrl.status"))
        warn = [m for m in run.messages.get("ctrl", []) if "no feasible move" in m]
        # The paper's claim is met only with the adaptation it suggests (adapt_fc, below); without it the moves
        # stall near 1 mm for the reasons in the notes (tests/test_kim_singh_cosim.py keeps a strict xfail).
        out.notes.append(f"{label}, no adaptation: the paper's |error| <= {tol:g} m is NOT reached: final error "
                         f"{abs(final_err):.3g} m")
        adapt = simulate(sc, ctx.fmi_version, ctx.engine, {"ctrl.fc": fc_true * (1.0 + e), "ctrl.adapt_fc": 1.0})
        ares = _need(adapt, f"successive application with adapt_fc, fc error {e:+g}")
        a_err = target - _final(ares, "plant.x1")
        a_moves = int(_final(ares, "ctrl.moves"))
        out.checks.append(_true(f"{label}, with adapt_fc: paper (Sec. 6): successive application removes the error, "
                                f"|error| <= tol = {tol:g} m", abs(a_err) <= tol, "|target - x1| <= tol", abs(a_err)))
        out.checks.append(_true(f"{label}, with adapt_fc: within a few moves", a_moves <= 3, "moves <= 3", a_moves))
        out.notes.append(f"{label}, with adapt_fc (fc re-estimated from each coast's momentum rate): {a_moves} moves, "
                         f"final error {a_err:.3g} m")
        if status != 0:
            out.checks.append(_true(f"{label}: the sequencer stopped with a logged reason (no feasible move from the "
                                    f"measured state for the remaining {abs(final_err):.3g} m)", bool(warn),
                                    "warning logged", abs(final_err)))
        for m in mv:
            rows.append({"fc_error": e, **m})
        rows.append({"fc_error": e, "move": math.nan, "t_start": sc.stop, "error": final_err, "Tf": math.nan,
                     "A0": math.nan, "vibration_at_start": settle(res, target, plant.k, plant.m2,
                                                                  plant.fs).residual_vibration})
        out.plots.append(plots.moves(ctx.out_dir / f"successive_fc{100 * e:+.0f}.png",
                                     f"Successive application, {label}", res, target,
                                     [m["error"] for m in mv] + [final_err], tol))
        before = ", ".join(f"{m['error']:.3g}" for m in mv)
        vib = ", ".join(f"{m['vibration_at_start']:.3g}" for m in mv[1:])
        out.notes.append(f"Successive application, {label}: {len(mv)} moves, errors before each {before} m, "
                         f"final {final_err:.3g} m, status {status}; residual vibration of mass 2 at the start of "
                         f"moves 2.. = {vib or '-'} m (undamped, c = 0; each move is designed from it)"
                         + (f"; stopped: {warn[-1][9:300]}" if warn else ""))
    out.tables += _rows_table(rows, ["fc_error", "move", "t_start", "error", "Tf", "A0", "vibration_at_start"],
                              ctx.out_dir / "successive_moves.csv")
    return out
