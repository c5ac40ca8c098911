"""Kim & Singh (2005) Sec. 8 (``kim_singh_sec8``): the stiction-aware profile of Sec. 7 in co-simulation,
with and without the spring-force compensation (Figs. 13-19)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analytic import kim_singh as ks
from ..plan import lands_on_time_events
from ..scenario import Scenario, parse
from ..simulation import resolve_engine, simulate
from ..tables import write_array_csv, write_rows
from . import AnalysisContext, AnalysisResult, register, scenario_run
from . import ks_plots as plots
from .ks_common import at_most, final, holds, need, oscillator, switching_times
from .ks_runs import parameter, settle
from .options import Opt, Options, Spec

STEPS = Opt(list, [], lo=0.0, lo_open=True, item=float)  # communication steps [s]
OPTIONS: Spec = {"steps": STEPS, "steps_native": STEPS, "halfway": Opt(bool, False)}


def uncompensated_scenario(sc: Scenario, res: np.ndarray) -> Scenario:
    """The plant alone, driven by the co-simulated input of ``res`` with the spring-force compensation on
    ``[tau, T3)`` replaced by zero: the profile of Fig. 10 / Fig. 13 as a signal table.

    The PulseSequencer plays ``compensation = 0`` itself when Eq. 44 fails (with a warning that mass 1 will
    not stay stuck); this signal table is the independent way to the uncompensated case of Figs. 13 and 15.
    """
    t, u = res["time"], res["ctrl.u"].copy()
    tau, T3 = final(res, "ctrl.tau"), parameter(sc, "ctrl.T3")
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


@register("kim_singh_sec8", OPTIONS)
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
    o = Options(sc, OPTIONS)
    out = AnalysisResult()
    model, plant = oscillator(sc, "ctrl"), oscillator(sc, "plant")
    d, T = parameter(sc, "ctrl.d"), switching_times(sc, 4)
    comp = int(parameter(sc, "ctrl.compensation"))
    res = need(scenario_run(sc, ctx), "Sec. 8")
    tau, tf = final(res, "ctrl.tau"), final(res, "ctrl.t_final")
    des = ks.design_stiction_profile(model, d, *T)
    out.checks.append(at_most("tau: FMU design vs Python design", abs(tau - des.tau), 1e-9, "|d tau| [s]"))
    main = _sec8_case(f"co-simulation, compensation = {comp}, step {sc.step:g} s", res, d, plant, tau, T[2])
    cases: list[dict[str, Any]] = []
    tag = f"d = {d:g} m, T = {', '.join(f'{x:g}' for x in T)} s"
    if comp != 0:
        unc_sc = uncompensated_scenario(sc, res)
        r_unc = need(simulate(unc_sc, ctx.fmi_version, ctx.engine), "Sec. 8 without compensation")
        unc = _sec8_case("co-simulation, no compensation (signal table)", r_unc, d, plant, tau, T[2])
        ref = ks.evaluate_profile(des, ks.stiction_profile(des, "none"))
        cases += [unc, {"case": "Python exact simulation, no compensation", "error1": ref.x1_error,
                        "residual_vibration": ref.residual_vibration, "v1_min": ref.v1_min, "t_rest": ref.t_rest,
                        "spring_force_max_stuck": ref.spring_force_max_tau_T3}]
        out.checks.append(at_most("no compensation: final error, co-simulation vs Python exact simulation",
                                  abs(unc["error1"] - ref.x1_error), 1e-12, "|d e1| [m]"))
        out.checks.append(at_most("no compensation: residual vibration, co-simulation vs Python",
                                  abs(unc["residual_vibration"] - ref.residual_vibration), 1e-12, "|d R| [m]"))
        out.checks.append(holds("no compensation: mass 1 slides backward (Fig. 15)", unc["v1_min"] < 0.0,
                                "v1_min < 0", unc["v1_min"]))
        own = simulate(sc, ctx.fmi_version, ctx.engine, {"ctrl.compensation": 0.0})
        warn = [m for m in own.messages.get("ctrl", []) if "Eq. 44" in m and m.startswith("WARNING")]
        out.checks.append(holds("the FMU plays compensation = 0 here with a warning naming Eq. 44 and fs",
                                not own.refused and bool(warn) and "fs" in warn[0], "FMI warning naming Eq. 44"))
        if not own.refused:
            dev = max(float(np.max(np.abs(own.res[f"plant.{n}"] - r_unc[f"plant.{n}"]))) for n in ("x1", "x2"))
            out.checks.append(at_most("compensation = 0 in the FMU vs the signal table", dev, 0.0, "max |d x| [m]"))
        out.notes.append("Sec. 8: compensation = 0: " + (warn[0][9:300] if warn else own.refused[:300]))
        # FMI 2: the compensation waits for the first communication point after tau; FMI 3 event mode: the
        # sequencer announces tau and the engines stop there, so there is no onset delay on any step
        exact = lands_on_time_events(sc, ctx.fmi_version)
        delay = 0.0 if exact else math.ceil((tau - 1e-12) / sc.step) * sc.step - tau
        a_back = max(0.0, (plant.k * abs(des.psi0) - plant.fc) / plant.m1)
        main["onset_delay"] = delay
        out.checks.append(at_most("compensated: backward velocity only while the compensation waits for the grid",
                                  -main["v1_min"], a_back * delay, f"-v1_min [m/s] (a delay, delay = {delay:.4g} s)"))
        out.checks.append(at_most("compensated: backward sliding seen at one communication point at most",
                                  main["backward_samples"], 1.0, "samples with mode = -1"))
        runs = [main]
        steps = list(o["steps"])
        if resolve_engine(ctx.engine)[0] == "native":
            steps += o["steps_native"]
        for hs in ([] if ctx.quick else steps):
            stop = hs * math.ceil((tf + 0.01) / hs)  # at rest for good shortly after Tf
            rs = need(simulate(sc, ctx.fmi_version, ctx.engine, step=hs, stop=stop), f"Sec. 8, step {hs}")
            c = _sec8_case(f"co-simulation, compensation = {comp}, step {hs:g} s", rs, d, plant, tau, T[2])
            c["onset_delay"] = 0.0 if exact else math.ceil((tau - 1e-12) / hs) * hs - tau
            cases.append(c)
            runs.append(c)
        if exact:
            worst = max(abs(r["error1"]) for r in runs)
            out.checks.append(at_most("compensated, FMI 3 event mode: final error at round-off on every step (the "
                                      "compensation starts at tau itself)", worst, 1e-12, "max |x1 - d| [m]"))
            out.notes.append("Sec. 8: FMI 3 event mode lands on tau and on every compensation sample, so the "
                             "onset-delay study (error ~ delay^2, FMI 2) does not apply: |x1 - d| = "
                             + ", ".join(f"{abs(r['error1']):.2g}" for r in runs) + " m")
        elif len(runs) >= 3:
            x = np.log([r["onset_delay"] for r in runs])
            y = np.log([abs(r["error1"]) for r in runs])
            slope = float(np.polyfit(x, y, 1)[0])
            out.checks.append(at_most("compensated: final error shrinks with the onset delay squared",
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
        out.checks.append(holds("no compensation needed: mass 1 stays stuck on (tau, T3) (Eq. 44 holds)",
                                bool(np.all(res["plant.mode"][w] == 0.0)) and main["events"] == 4.0,
                                "mode 0 on (tau, T3), 4 events", main["events"]))
        out.notes.append(f"Sec. 8: Eq. 44 margin of the design: spring force on [tau, T3] in "
                         f"[{des.spring_force_min:.2f}, {des.spring_force_max:.2f}] N, fs = {plant.fs:g} N")
        out.checks.append(holds("mass 1 never slides backward", main["v1_min"] >= 0.0, "v1 >= 0", main["v1_min"]))
        out.checks.append(at_most("stuck position vs Python design", abs(main["x1_stuck"] - des.x1s), 1e-12,
                                  "|x1s - x1s(design)| [m]"))
        out.plots.append(plots.input_profile(ctx.out_dir / "fig17_input.png", f"Control input, {tag} (Fig. 17)",
                                             [(res["time"], res["ctrl.u"], "u")], [(tau, "tau"), (tf, "Tf")]))
        out.plots.append(plots.response(ctx.out_dir / "fig18_response.png", f"Response, {tag} (Fig. 18)", res, d,
                                        tf))
        out.plots.append(plots.decoupled_states(ctx.out_dir / "fig19_decoupled.png",
                                                f"Decoupled states, {tag} (Fig. 19)", res, tf))
    cases.insert(0, main)
    if comp == 0:
        out.checks.append(at_most("|x1 - d| at rest", abs(main["error1"]), 1e-9, "|x1 - d| [m]"))
        out.checks.append(at_most("residual vibration of mass 2", main["residual_vibration"], 1e-9, "R [m]"))
    if o["halfway"]:
        out.checks.append(at_most("mass 1 sticks close to d/2 (Sec. 8)", abs(main["x1_stuck"] / d - 0.5), 0.05,
                                  "|x1s/d - 1/2|"))
    cols = ["case", "error1", "residual_vibration", "v1_min", "backward_samples", "x1_stuck",
            "spring_force_max_stuck", "t_rest", "events", "stuck_for_good", "onset_delay"]
    out.tables += write_rows(cases, cols, ctx.out_dir / "sec8_cases.csv")
    out.tables.append(write_array_csv(res, ctx.out_dir / "sec8_timeseries.csv"))
    x1s = main["x1_stuck"]
    out.notes.append(f"Sec. 8, {tag}: tau = {tau:.6f} s, x1s = {x1s:.6g} m = {x1s / d:.4f} d, max |k (x2 - x1)| "
                     f"while stuck = {main['spring_force_max_stuck']:.1f} N (fs = {plant.fs:g} N).")
    for c in cases:
        out.notes.append("Sec. 8 case: " + ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k}: {v}"
                                                       for k, v in c.items()))
    return out
