"""Kim & Singh (2005) Figs. 3-5 (``kim_singh_fig3_5``): the three-pulse move of Sec. 6, co-simulated and
compared with the closed form."""

from __future__ import annotations

import numpy as np

from ..analytic import kim_singh as ks
from ..scenario import Scenario
from ..tables import write_array_csv, write_rows
from . import AnalysisContext, AnalysisResult, register, scenario_run
from . import ks_plots as plots
from .ks_common import at_most, final, holds, need, oscillator, switching_times
from .ks_runs import parameter, settle
from .options import Options, Spec

OPTIONS: Spec = {}  # the study has no options


@register("kim_singh_fig3_5", OPTIONS)
def fig3_5(sc: Scenario, ctx: AnalysisContext) -> AnalysisResult:
    """Three-pulse move of Sec. 6 (Figs. 3-5), co-simulated and compared with the closed form.

    Checks: amplitudes and final time against the independent Python design (relative 1e-9); the plant's
    own stop event against the designed Tf (1e-9 s); the co-simulated response against the closed form of
    Eq. 7, 11 at every communication point (1e-12 m, 1e-12 m/s); x1, x2 within 1e-9 m of d from Tf on; two
    stick/slip events only (breakaway at 0, rest at Tf: v1 never reaches zero in between).
    """
    Options(sc, OPTIONS)
    out = AnalysisResult()
    res = need(scenario_run(sc, ctx), "Figs. 3-5")
    model, plant = oscillator(sc, "ctrl"), oscillator(sc, "plant")
    d, T = parameter(sc, "ctrl.d"), switching_times(sc)
    des = ks.design_three_pulse(model, d, T)
    A_fmu = np.array([final(res, f"ctrl.A{j}") for j in range(4)])
    tf_fmu = final(res, "ctrl.t_final")
    rel = float(np.max(np.abs(A_fmu - np.array(des.A)) / np.abs(np.array(des.A))))
    out.checks.append(at_most("amplitudes A0..A3: FMU design vs independent Python design", rel, 1e-9,
                              "max relative difference"))
    out.checks.append(at_most("final time: FMU design vs Python design", abs(tf_fmu - des.Tf), 1e-9, "|dTf| [s]"))
    out.checks.append(at_most("plant's own stop event at the designed Tf", abs(final(res, "plant.t_event") - tf_fmu),
                              1e-9, "|t_event - Tf| [s]"))
    t = res["time"]
    before = t <= tf_fmu
    ref = ks.response(des, t[before])
    dx = max(float(np.max(np.abs(res["plant.x1"][before] - ref.x1))),
             float(np.max(np.abs(res["plant.x2"][before] - ref.x2))))
    dv = max(float(np.max(np.abs(res["plant.v1"][before] - ref.v1))),
             float(np.max(np.abs(res["plant.v2"][before] - ref.v2))))
    out.checks.append(at_most("co-simulated positions vs closed form (Eq. 7, 11) on [0, Tf]", dx, 1e-12,
                              "max |dx| [m]"))
    out.checks.append(at_most("co-simulated velocities vs closed form on [0, Tf]", dv, 1e-12, "max |dv| [m/s]"))
    st = settle(res, d, plant.k, plant.m2, plant.fs)
    after = t >= tf_fmu
    x2dev = float(np.max(np.abs(res["plant.x2"][after] - d)))
    out.checks.append(at_most("|x1 - d| at rest", abs(st.error1), 1e-9, "|x1 - d| [m]"))
    out.checks.append(at_most("|x2 - d| from Tf on (residual vibration)", x2dev, 1e-9, "max |x2 - d| [m]"))
    out.checks.append(holds("two stick/slip events only: v1 > 0 on (0, Tf)", st.events == 2,
                            "events == 2", st.events))
    out.tables.append(write_array_csv(res, ctx.out_dir / "fig3_5_timeseries.csv"))
    out.tables += write_rows([{"source": "FMU (paper's iteration)", **{f"A{j}": A_fmu[j] for j in range(4)},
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
