"""Kim & Singh (2005) Figs. 8 and 9 (``kim_singh_fig8_9``): the final error of mass 1 and the residual energy
over the errors of the controller's spring constant and Coulomb friction estimates."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analytic import kim_singh as ks
from ..scenario import Scenario
from ..tables import write_rows
from . import AnalysisContext, AnalysisResult, register
from . import ks_plots as plots
from .ks_common import WORKERS, at_most, failure, holds, oscillator, refusal_reason, sweep, switching_times
from .ks_runs import parameter
from .options import Opt, Options, Spec, at_least

ESTIMATE_ERROR = Opt(float, 0.2, lo=0.0, hi=1.0, lo_open=True, hi_open=True)  # largest |relative error|
OPTIONS: Spec = {"k_error": ESTIMATE_ERROR, "fc_error": ESTIMATE_ERROR, "n": at_least(3, 17),
                 "n_quick": at_least(3, 5), "workers": WORKERS}


def map_grid(sc: Scenario, quick: bool) -> tuple[np.ndarray, np.ndarray]:
    """The relative estimate errors of k and fc swept by ``kim_singh_fig8_9``; both contain 0.

    Options ``k_error``, ``fc_error`` (largest |error|, default 0.2) and ``n`` (odd; ``n_quick`` in quick
    mode) give ``linspace(-e, e, n)``.
    """
    o = Options(sc, OPTIONS)
    n = o["n_quick"] if quick else o["n"]
    n += 1 - n % 2
    ek, ef = o["k_error"], o["fc_error"]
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


@register("kim_singh_fig8_9", OPTIONS)
def fig8_9(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Final error of mass 1 (Fig. 8) and residual energy (Fig. 9) over the estimate errors of k and fc.

    The controller designs with ``k (1 + e_k)`` and ``fc (1 + e_fc)``; the plant keeps ``k`` and ``fc``.
    One co-simulation per grid point (Dask). Checks: at zero error the move is exact (1e-9 m); every run
    ends with mass 1 stuck for good; ``sign(x1 - d) = sign(e_fc)`` along ``e_k = 0`` (an overestimated
    friction pushes too hard); a corner point agrees with the exact Python simulator fed the FMU's own
    amplitudes (1e-12 m).
    """
    out = AnalysisResult()
    plant = oscillator(sc, "plant")
    T, d = switching_times(sc), parameter(sc, "ctrl.d")
    ek, ef = map_grid(sc, ctx.quick)
    k0, fc0 = parameter(sc, "ctrl.k"), parameter(sc, "ctrl.fc")
    tasks = [{"fmi_version": ctx.fmi_version, "engine": ctx.engine,
              "parameters": {"ctrl.k": k0 * (1.0 + a), "ctrl.fc": fc0 * (1.0 + b)}, "e_k": float(a), "e_fc": float(b)}
             for a in ek for b in ef]
    rows = sweep(sc, tasks, ctx, Options(sc, OPTIONS)["workers"])
    shape = (len(ek), len(ef))

    def grid(key: str) -> np.ndarray:
        return np.array([r.get(key, math.nan) if not failure(r) else math.nan for r in rows],
                        dtype=float).reshape(shape)

    e1, R, Ev, Er, stuck = grid("error1"), grid("residual_vibration"), grid("vibration_energy"), \
        grid("residual_energy"), grid("stuck_for_good")
    i0, j0 = len(ek) // 2, len(ef) // 2
    refused = [r for r in rows if failure(r)]
    out.checks.append(at_most("no refused or failed point", float(len(refused)), 0.0, "count"))
    out.checks.append(at_most("zero estimate error: |x1 - d|", abs(e1[i0, j0]), 1e-9, "|x1 - d| [m]"))
    out.checks.append(at_most("zero estimate error: residual vibration", R[i0, j0], 1e-9, "R [m]"))
    out.checks.append(holds("mass 1 stuck for good at the end of every run", bool(np.all(stuck == 1.0)),
                            "all stuck, k R <= fs", float(np.nansum(stuck != 1.0))))
    sign_ok = all(np.sign(e1[i0, j]) == np.sign(ef[j]) for j in range(len(ef)) if j != j0)
    out.checks.append(holds("sign(x1 - d) = sign(fc estimate error) at e_k = 0", sign_ok,
                            "overestimated fc overshoots, underestimated stops short"))
    corner = rows[0]
    if not failure(corner):
        e_ref, R_ref = _exact_reference(plant, corner, T, d, sc.stop)
        out.checks.append(at_most(f"point e_k = {ek[0]:+g}, e_fc = {ef[0]:+g}: co-simulation vs exact Python "
                                  "simulation of the FMU's amplitudes",
                                  max(abs(corner["error1"] - e_ref), abs(corner["residual_vibration"] - R_ref)), 1e-12,
                                  "max(|d e1|, |d R|) [m]"))
    rows_out = [{"e_k": r["e_k"], "e_fc": r["e_fc"], "error1": r.get("error1", math.nan),
                 "residual_vibration": r.get("residual_vibration", math.nan),
                 "vibration_energy": r.get("vibration_energy", math.nan),
                 "residual_energy": r.get("residual_energy", math.nan), "t_rest": r.get("t_rest", math.nan),
                 "A0": r.get("A0", math.nan), "A1": r.get("A1", math.nan), "A2": r.get("A2", math.nan),
                 "A3": r.get("A3", math.nan), "Tf": r.get("Tf", math.nan),
                 "refused": refusal_reason(failure(r))} for r in rows]
    out.tables += write_rows(rows_out, list(rows_out[0]), ctx.out_dir / "fig8_9_map.csv")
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
