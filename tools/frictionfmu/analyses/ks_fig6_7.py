"""Kim & Singh (2005) Figs. 6 and 7 (``kim_singh_fig6``, ``kim_singh_fig7``): the pulse amplitudes versus the
displacement and versus the flexible frequency, one co-simulation per point, beside the analytic bounds."""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ..analytic import kim_singh as ks
from ..scenario import Scenario
from ..tables import write_rows
from . import AnalysisContext, AnalysisResult, register
from . import ks_plots as plots
from .ks_common import WORKERS, at_most, failure, holds, oscillator, refusal_reason, sweep, switching_times
from .ks_runs import parameter
from .options import Opt, Options, Spec, at_least, positive

FIG6_OPTIONS: Spec = {"d_min": positive(float, 0.002), "d_max": positive(float, 0.32), "n": at_least(3, 40),
                      "n_quick": at_least(3, 8), "workers": WORKERS}
FIG7_OPTIONS: Spec = {"omega_min": positive(float, 20.0), "omega_max": positive(float, 100.0), "n": at_least(2, 81),
                      "omega_quick": Opt(list, [40.0, 50.0, 60.0, 77.0, 78.5, 80.0, 90.0], lo=0.0, lo_open=True,
                                         item=float, min_len=1),
                      "workers": WORKERS}


def _amplitudes(rows: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    A = np.array([[r.get(f"A{j}", math.nan) if not failure(r) else math.nan
                   for j in range(4)] for r in rows], dtype=float)
    refused = np.array([bool(failure(r)) for r in rows])
    return A, refused


def _binding(text: str) -> str:
    """The binding constraint an FMU refusal names (``... (binding constraint: u_max)``), or ``""``."""
    m = re.search(r"\(binding constraint: ([^)]*)\)", text)
    return m.group(1) if m else ""


def _accepted_exact(rows: list[dict[str, Any]]) -> tuple[float, float, float]:
    """Worst |x1 - d|, max |x2 - d| after Tf and least v1 over the accepted designs."""
    ok = [r for r in rows if not failure(r)]
    if not ok:
        return math.nan, math.nan, math.nan
    return (max(abs(r["error1"]) for r in ok), max(r["x2_dev_max"] for r in ok), min(r["v1_min"] for r in ok))


@register("kim_singh_fig6", FIG6_OPTIONS)
def fig6(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Pulse amplitudes versus the commanded displacement (Fig. 6), one co-simulation per displacement.

    Options: ``d_min``, ``d_max`` [m] and ``n`` (log-spaced grid; ``n_quick`` in quick mode), ``workers``.
    Checks: every accepted design brings both masses to d within 1e-9 m without reversal; the FMU never
    accepts a displacement outside the analytic bounds (Eq. 27-41; :func:`ks.displacement_bounds`);
    amplitudes agree with the Python design (relative 1e-9). How many displacements inside the bounds the
    FMU refuses (its fixed-point iteration, Sec. 4) is reported as a check too.
    """
    o = Options(sc, FIG6_OPTIONS)
    o.increasing("d_min", "d_max")
    out = AnalysisResult()
    model, T = oscillator(sc, "ctrl"), switching_times(sc)
    n = o["n_quick"] if ctx.quick else o["n"]
    d_lo, d_hi = o["d_min"], o["d_max"]
    n_log = max(2, n // 5)  # a fifth of the points log-spaced over the first decade, where the lower bound is
    d = np.unique(np.r_[np.geomspace(d_lo, 10 * d_lo, n_log, endpoint=False), np.linspace(10 * d_lo, d_hi, n - n_log)])
    tasks = [{"fmi_version": ctx.fmi_version, "engine": ctx.engine,
              "parameters": {"ctrl.d": float(x)}} for x in d]
    rows = sweep(sc, tasks, ctx, o["workers"])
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
    out.checks.append(at_most("accepted designs: |x1 - d| at rest", e1, 1e-9, "max |x1 - d| [m]"))
    out.checks.append(at_most("accepted designs: |x2 - d| from Tf on", x2dev, 1e-9, "max |x2 - d| [m]"))
    out.checks.append(holds("accepted designs: mass 1 never slides backward", bool(v1min >= 0.0), "v1 >= 0",
                            v1min))
    out.checks.append(holds("no accepted design outside the analytic bounds (Eq. 27-41)",
                            not bool(np.any(~refused & ~inside)), "accepted implies d_min < d < d_max",
                            float(np.sum(~refused & ~inside))))
    out.checks.append(at_most("amplitudes: FMU vs Python design", max(rel) if rel else math.nan, 1e-9,
                              "max relative difference"))
    out.checks.append(at_most("displacements inside the bounds that the FMU refuses", float(np.sum(refused & inside)),
                              0.0, "count"))
    rows_out = [{"d": r["d"], **{f"A{j}": A[i, j] for j in range(4)}, "Tf": r.get("Tf", math.nan),
                 "error1": r.get("error1", math.nan), "x2_dev_max": r.get("x2_dev_max", math.nan),
                 "v1_min": r.get("v1_min", math.nan), "inside_bounds": bool(inside[i]),
                 "refused": refusal_reason(failure(r))} for i, r in enumerate(rows)]
    out.tables += write_rows(rows_out, list(rows_out[0]), ctx.out_dir / "fig6_amplitudes.csv")
    spans = [(d[0], bounds.d_min, "v1 reaches 0"), (bounds.d_max, d[-1], "|u| > u_max")]
    out.plots.append(plots.amplitude_sweep(ctx.out_dir / "fig6_amplitudes.png",
                                           f"Amplitudes vs displacement, T = {', '.join(f'{x:g}' for x in T)} s "
                                           "(Kim & Singh 2005, Fig. 6)", d, A, refused, "d [m]", ref.d, ref.A,
                                           spans))
    refusals = sorted({refusal_reason(r.get("refused", "")) for r in rows if r.get("refused")})
    out.notes.append(f"Fig. 6: analytic bounds d_min = {bounds.d_min:.6f} m (paper 0.0039), d_max = "
                     f"{bounds.d_max:.6f} m (paper 0.278); the FMU accepted {int(np.sum(~refused))} of {n} "
                     f"displacements, refused {int(np.sum(refused & inside))} inside the bounds; refusal reasons: "
                     f"{', '.join(refusals) or 'none'}.")
    return out


@register("kim_singh_fig7", FIG7_OPTIONS)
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
    o = Options(sc, FIG7_OPTIONS)
    o.increasing("omega_min", "omega_max")
    out = AnalysisResult()
    model, T, d = oscillator(sc, "ctrl"), switching_times(sc), parameter(sc, "ctrl.d")
    if ctx.quick:
        omega = np.array(o["omega_quick"], dtype=float)
    else:
        omega = np.linspace(o["omega_min"], o["omega_max"], o["n"])
    mu = model.m1 * model.m2 / model.total_mass
    tasks = [{"fmi_version": ctx.fmi_version, "engine": ctx.engine,
              "parameters": {"ctrl.k": float(w * w * mu), "plant.k": float(w * w * mu)}} for w in omega]
    rows = sweep(sc, tasks, ctx, o["workers"])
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
    out.checks.append(at_most("accepted designs: |x1 - d| at rest", e1, 1e-9, "max |x1 - d| [m]"))
    out.checks.append(at_most("accepted designs: |x2 - d| from Tf on", x2dev, 1e-9, "max |x2 - d| [m]"))
    out.checks.append(holds("accepted designs: mass 1 never slides backward", bool(v1min >= 0.0), "v1 >= 0", v1min))
    binding = [_binding(failure(r)) for r in rows]
    out.checks.append(at_most("the FMU accepts exactly where the independent Python design has a feasible design "
                              "(refusals only where nothing is feasible)",
                              float(np.sum(~refused != py_any_feasible)), 0.0, "mismatches"))
    out.checks.append(holds("every refusal names its binding constraint",
                            all(binding[i] for i in np.flatnonzero(refused)), "named",
                            float(sum(1 for i in np.flatnonzero(refused) if not binding[i]))))
    out.checks.append(at_most("amplitudes: FMU vs Python design", max(rel) if rel else math.nan, 1e-9,
                              "max relative difference"))
    rows_out = [{"omega": float(omega[i]), "k": float(omega[i] ** 2 * mu), **{f"A{j}": A[i, j] for j in range(4)},
                 "Tf": r.get("Tf", math.nan), "cond": r.get("cond", math.nan), "error1": r.get("error1", math.nan),
                 "in_failure_band": bool(in_band[i]), "refused": refusal_reason(failure(r)),
                 "binding": binding[i]}
                for i, r in enumerate(rows)]
    out.tables += write_rows(rows_out, list(rows_out[0]), ctx.out_dir / "fig7_amplitudes.csv")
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
