"""Kim & Singh (2005) in co-simulation: PulseSequencer -> FloatingOscillator through the master (issue 4).

Every expected value comes from the independent Python designs and the exact Python simulator
(``frictionfmu.analytic.kim_singh``: three_pulse, stiction) or from the paper's equations; the co-simulation
goes through :mod:`frictionfmu.analyses.ks_runs` (the fmpy master, or the bit-identical native loop where
speed matters). Run with ``-s`` to see the numbers the report quotes.
"""

from __future__ import annotations

import functools
import itertools
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from frictionfmu import bundle
from frictionfmu.analyses import AnalysisContext, AnalysisResult
from frictionfmu.analyses import kim_singh as study
from frictionfmu.analyses.ks_runs import cosim_point, settle
from frictionfmu.analytic import kim_singh as ks
from frictionfmu.scenario import load
from frictionfmu.simulation import resolve_engine
from frictionfmu.simulation import simulate as cosimulate
from frictionfmu.tables import read_rows
from ks_exact import three_pulse_end
from pngcheck import assert_plotted

SCEN = Path(__file__).resolve().parents[1] / "scenarios" / "kim_singh_2005"
ENGINE = resolve_engine("auto")[0]
PLANT = ks.TABLE1  # Table 1: m1 = 80 kg, m2 = 100 kg, omega = 50 rad/s, fc = 111 N, fs = 137 N, u_p = 1000 N
MU = PLANT.m1 * PLANT.m2 / PLANT.total_mass


def _all_pass(result: AnalysisResult) -> None:
    failed = [c.row() for c in result.checks if not c.passed]
    assert not failed, "\n".join(failed)


def _got(result: AnalysisResult, fragment: str) -> float:
    """The measured value of the one check whose name contains ``fragment``."""
    hits = [c for c in result.checks if fragment in c.name]
    assert len(hits) == 1, [c.name for c in result.checks]
    return float(hits[0].got)


def _reason(run_refused: str) -> str:
    return run_refused.split("failed: ")[-1]


# --------------------------------------------------------------------------------------------------
# (a) Figs. 3-5: the three-pulse move, FMI 2.0 and 3.0
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("version", [2, 3])
def test_three_pulse_move_is_exact_in_cosimulation(version: int) -> None:
    sc = load(SCEN / "fig3_5.toml")
    run = cosimulate(sc, version, "fmpy")
    assert not run.refused, run.refused
    res, t = run.res, run.res["time"]
    d = 0.1
    tf = float(res["ctrl.t_final"][-1])
    after = t >= tf
    st = settle(res, d, PLANT.k, PLANT.m2, PLANT.fs)
    e1 = float(np.max(np.abs(res["plant.x1"][after] - d)))
    e2 = float(np.max(np.abs(res["plant.x2"][after] - d)))
    print(f"\nFMI {version}: A = {[float(res[f'ctrl.A{j}'][-1]) for j in range(4)]} N, Tf = {tf:.12f} s, "
          f"stop event at {st.t_rest:.12f} s; max |x1 - d| = {e1:.2e} m, max |x2 - d| = {e2:.2e} m from Tf on, "
          f"residual vibration {st.residual_vibration:.2e} m, least sampled v1 on (0, Tf) = "
          f"{float(np.min(res['plant.v1'][(t > 0) & (t < tf)])):.4g} m/s")
    assert e1 <= 1e-9 and e2 <= 1e-9
    assert st.residual_vibration <= 1e-9
    # v1 > 0 on (0, Tf): the plant locates every zero of v1 itself (events); only breakaway at 0 and rest at Tf
    assert st.events == 2 and abs(st.t_rest - tf) <= 1e-9
    assert np.all(res["plant.v1"][(t > 0) & (t < tf)] > 0.0)
    # stuck from Tf on
    assert np.all(res["plant.mode"][after] == 0.0) and np.all(res["plant.v1"][after] == 0.0)
    assert st.stuck_for_good
    # the independent Python design agrees (Tf to 1e-9 s)
    des = ks.design_three_pulse(ks.TABLE1, d, ks.MAIN_TIMES)
    assert abs(des.Tf - tf) <= 1e-9


def test_fmi2_fmi3_and_native_loop_agree_bit_for_bit() -> None:
    sc = load(SCEN / "fig3_5.toml")
    r2, r3 = cosimulate(sc, 2, "fmpy").res, cosimulate(sc, 3, "fmpy").res
    names = [n for n in r2.dtype.names or () if n != "time"]
    assert max(float(np.max(np.abs(r2[n] - r3[n]))) for n in names) == 0.0
    if ENGINE == "native":
        rn = cosimulate(sc, 2, "native").res
        assert max(float(np.max(np.abs(r2[n] - rn[n]))) for n in names) == 0.0


def test_fig3_5_study_checks_pass(tmp_path: Path) -> None:
    out = study.fig3_5(load(SCEN / "fig3_5.toml"), AnalysisContext(out_dir=tmp_path, engine=ENGINE))
    _all_pass(out)
    # key numbers against an independent formulation: the FMU's own design, driven through the plant by the
    # matrix exponential (tests/ks_exact.py), ends at rest at d at its Tf with mass 1 sliding forward
    fmu = next(r for r in read_rows(tmp_path / "fig3_5_design.csv") if r["source"].startswith("FMU"))
    z, v1_min = three_pulse_end(PLANT.m1, PLANT.m2, PLANT.k, PLANT.fc, [fmu[f"A{j}"] for j in range(4)],
                                ks.MAIN_TIMES, fmu["Tf"])
    assert np.max(np.abs(z - [0.1, 0.0, 0.1, 0.0])) <= 1e-9 and v1_min > 0.0
    assert {p.name for p in out.plots} == {"fig3_input.png", "fig4_response.png", "fig5_decoupled.png"}
    for p in out.plots:
        assert_plotted(p)
    print("\n" + "\n".join(out.notes))


# --------------------------------------------------------------------------------------------------
# (b) refused designs: ill-conditioned Eq. 26 (Eq. 43), v1 reaching zero, amplitude above u_max
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("version", [2, 3])
def test_refuses_ill_conditioned_eq26_naming_eq43(version: int) -> None:
    sc = load(SCEN / "fig7.toml")  # T = 0.04, 0.08, 0.12 s: Eq. 26 singular at omega (T3 - T1) = 2 pi
    w = 2.0 * math.pi / 0.08 * (1.0 + 1e-9)
    over = {"ctrl.k": w * w * MU, "plant.k": w * w * MU}
    cond = ks.eq26_condition(ks.TABLE1.with_omega(w), ks.FIG6_TIMES)
    run = cosimulate(sc, version, "fmpy", over, stop=2 * sc.step)
    msg = _reason(run.refused)
    print(f"\nFMI {version}, omega = {w:.9f} rad/s, Python cond(Eq. 26) = {cond:.4e}: {msg[:240]}")
    assert "Eq. 43" in msg and "Eq. 26" in msg and "PD_ILL_CONDITIONED" in msg
    m = re.search(r"cond = ([0-9.e+-]+) > cond_max = ([0-9.e+-]+)", msg)
    assert m is not None, msg
    assert abs(float(m.group(1)) / cond - 1.0) < 1e-3 and float(m.group(2)) == 1e8
    # the threshold is the parameter cond_max: above cond the design search runs (paper, secant, scan; issue 16)
    # and keeps the feasible design that the independent Python formulation finds (Tf = 0.64 s here)
    run2 = cosimulate(sc, version, "fmpy", {**over, "ctrl.cond_max": 10.0 * cond}, stop=2 * sc.step)
    assert "PD_ILL_CONDITIONED" not in run2.refused
    py = ks.design_three_pulse(ks.TABLE1.with_omega(w), 0.1, ks.FIG6_TIMES, feasible_only=True)
    assert not run2.refused, run2.refused
    assert abs(float(run2.res["ctrl.Tf"][-1]) - py.Tf) <= 1e-9 * py.Tf
    assert max(abs(float(run2.res[f"ctrl.A{j}"][-1]) - py.A[j]) for j in range(4)) <= 1e-6 * max(map(abs, py.A))


@pytest.mark.parametrize("version", [2, 3])
def test_refuses_velocity_reversal_naming_the_condition(version: int) -> None:
    sc = load(SCEN / "fig6.toml")  # T = 0.04, 0.08, 0.12 s: lower displacement bound 0.0038 m (paper 0.0039)
    run = cosimulate(sc, version, "fmpy", {"ctrl.d": 0.001}, stop=2 * sc.step)
    msg = _reason(run.refused)
    v_py, t_py = ks.mass1_velocity_minimum(ks.design_three_pulse(ks.TABLE1, 0.001, ks.FIG6_TIMES))
    print(f"\nFMI {version}, d = 0.001 m: {msg[:200]}; Python: v1_min = {v_py:.6g} m/s at {t_py:.6g} s")
    assert "PD_VELOCITY_NOT_POSITIVE" in msg and "Eq. 28-41" in msg
    m = re.search(r"v1 = ([-0-9.e+]+) m/s <= 0 at t = ([0-9.e+-]+) s", msg)
    assert m is not None, msg
    assert abs(float(m.group(1)) - v_py) <= 5e-4 * abs(v_py) and abs(float(m.group(2)) - t_py) <= 1e-3


@pytest.mark.parametrize("version", [2, 3])
def test_refuses_amplitude_above_u_max_naming_the_condition(version: int) -> None:
    sc = load(SCEN / "fig6.toml")
    run = cosimulate(sc, version, "fmpy", {"ctrl.d": 0.5}, stop=2 * sc.step)
    msg = _reason(run.refused)
    peak = ks.design_three_pulse(ks.TABLE1, 0.5, ks.FIG6_TIMES).peak_input
    print(f"\nFMI {version}, d = 0.5 m: {msg[:200]}; Python peak |u| = {peak:.6g} N")
    assert "PD_AMPLITUDE_ABOVE_MAX" in msg and "Eq. 27" in msg
    m = re.search(r"\|u\| = ([0-9.e+]+) N .*> u_max = ([0-9.e+]+) N", msg)
    assert m is not None, msg
    assert abs(float(m.group(1)) - peak) <= 1e-4 * peak and float(m.group(2)) == 1000.0
    # a lower peak limit refuses the main design (A0 = 571.55 N) and names the limit
    run2 = cosimulate(load(SCEN / "fig3_5.toml"), version, "fmpy", {"ctrl.u_max": 500.0}, stop=2e-3)
    assert "u_max = 500 N" in run2.refused


# --------------------------------------------------------------------------------------------------
# (c) Sec. 8: stiction-aware profile, Figs. 13-19
# --------------------------------------------------------------------------------------------------
def test_sec8_d10mm_without_compensation_reverses_and_leaves_vibration() -> None:
    """compensation = 0 although Eq. 44 fails: the FMU plays the design with a warning (the paper's Fig. 13/15
    case), and its input is the compensated run's input with zero on [tau, T3) (the signal table)."""
    sc = load(SCEN / "sec8_d10mm.toml")
    comp = cosimulate(sc, 2, ENGINE)
    assert not comp.refused
    run = cosimulate(sc, 2, ENGINE, {"ctrl.compensation": 0.0})
    assert not run.refused, run.refused
    warn = [m for m in run.messages["ctrl"] if "Eq. 44" in m]
    assert len(warn) == 1 and warn[0].startswith("WARNING") and "fs = 137 N" in warn[0]
    assert "will not stay stuck" in warn[0]
    assert np.all(run.res["ctrl.status"] == 7.0)  # SD_EQ44_VIOLATED, played
    table = cosimulate(study.uncompensated_scenario(sc, comp.res), 2, ENGINE)
    same = max(float(np.max(np.abs(run.res[f"plant.{n}"] - table.res[f"plant.{n}"]))) for n in ("x1", "v1", "x2", "v2"))
    assert same == 0.0
    st = settle(run.res, 0.01, PLANT.k, PLANT.m2, PLANT.fs)
    back = run.res["time"][run.res["plant.mode"] < 0]
    des = ks.design_stiction_profile(PLANT, 0.01, 0.01, 0.02, 0.06, 0.08)
    ref = ks.evaluate_profile(des, ks.stiction_profile(des, "none"))
    print(f"\nSec. 8, d = 0.01 m, no compensation (Figs. 13, 15): mass 1 slides backward from {back[0]:.3f} to "
          f"{back[-1]:.3f} s (sampled), least v1 = {st.v1_min:.4g} m/s (exact {ref.v1_min:.4g}); final x1 - d = "
          f"{st.error1:.4g} m, residual vibration of mass 2 = {st.residual_vibration:.4g} m "
          f"(Python exact: {ref.x1_error:.4g} m, {ref.residual_vibration:.4g} m); FMU on compensation = 0: "
          f"{warn[0][:160]}")
    assert st.v1_min < 0.0 and ref.velocity_reversal
    assert abs(st.error1 - ref.x1_error) <= 1e-12 and abs(st.residual_vibration - ref.residual_vibration) <= 1e-12
    assert st.residual_vibration > 1e-6 and abs(st.error1) > 1e-6  # the paper: "small residual vibration"
    assert st.stuck_for_good


def test_sec8_d10mm_with_compensation_reversal_is_only_the_grid_onset() -> None:
    """With compensation (Eq. 68, sampled every 1 ms) mass 1 stays put once the compensation acts; the only
    backward slip is while the compensation waits for the first communication point after tau, and it and
    the final error vanish with the step (the error ~ delay^2)."""
    sc = load(SCEN / "sec8_d10mm.toml")
    des = ks.design_stiction_profile(PLANT, 0.01, 0.01, 0.02, 0.06, 0.08)
    a_back = (PLANT.k * abs(des.psi0) - PLANT.fc) / PLANT.m1  # deceleration into reverse while u = 0 at rest
    steps = [1e-3, 1e-4, 1e-5] + ([1e-6] if ENGINE == "native" else [])
    rows = []
    for h in steps:
        run = cosimulate(sc, 2, ENGINE, step=h)
        assert not run.refused
        st = settle(run.res, 0.01, PLANT.k, PLANT.m2, PLANT.fs)
        tau = float(run.res["ctrl.tau"][-1])
        delay = math.ceil((tau - 1e-12) / h) * h - tau
        rows.append((h, delay, st))
        print(f"\nSec. 8, d = 0.01 m, compensated, step {h:g} s: onset delay {delay:.3e} s, least v1 = "
              f"{st.v1_min:.3e} m/s (bound a delay = {a_back * delay:.3e}), x1 - d = {st.error1:.3e} m, "
              f"residual vibration {st.residual_vibration:.3e} m")
        assert -st.v1_min <= a_back * delay
        assert int(np.sum(run.res["plant.mode"] < 0)) <= 1
        assert st.stuck_for_good
    order = np.polyfit(np.log([r[1] for r in rows]), np.log([abs(r[2].error1) for r in rows]), 1)[0]
    print(f"order of |x1 - d| in the onset delay: {order:.4f}")
    assert abs(order - 2.0) < 0.1
    assert abs(rows[-1][2].error1) < (1e-12 if ENGINE == "native" else 1e-10)


def test_sec8_d1mm_sticks_near_half_and_needs_no_compensation() -> None:
    sc = load(SCEN / "sec8_d1mm.toml")
    assert sc.fmus["ctrl"].parameters["compensation"] == 0.0
    run = cosimulate(sc, 2, ENGINE)
    assert not run.refused, run.refused
    res, t = run.res, run.res["time"]
    tau, T3 = float(res["ctrl.tau"][-1]), 0.09
    stuck = (t > tau) & (t < T3)
    x1s = float(np.median(res["plant.x1"][stuck]))
    st = settle(res, 0.001, PLANT.k, PLANT.m2, PLANT.fs)
    des = ks.design_stiction_profile(PLANT, 0.001, 0.005, 0.01, 0.09, 0.1)
    f_max = max(abs(des.spring_force_min), abs(des.spring_force_max))
    print(f"\nSec. 8, d = 0.001 m (Figs. 17-19): tau = {tau:.6f} s, mass 1 stuck at {x1s:.6g} m = {x1s / 0.001:.4f} d; "
          f"|k (x2 - x1)| <= {f_max:.2f} N < fs = 137 N while stuck; x1 - d = {st.error1:.2e} m, residual "
          f"vibration {st.residual_vibration:.2e} m, least v1 = {st.v1_min:g} m/s")
    assert np.all(res["plant.mode"][stuck] == 0.0) and np.all(res["plant.x1"][stuck] == x1s)
    assert abs(x1s - des.x1s) <= 1e-12 and abs(x1s / 0.001 - 0.5) < 0.05
    assert f_max < PLANT.fs
    assert st.v1_min >= 0.0 and st.events == 4
    assert abs(st.error1) <= 1e-9 and st.residual_vibration <= 1e-9


@pytest.mark.parametrize("name", ["sec8_d10mm", "sec8_d1mm"])
def test_sec8_study_checks_pass(name: str, tmp_path: Path) -> None:
    sc = load(SCEN / f"{name}.toml")
    out = study.sec8(sc, AnalysisContext(out_dir=tmp_path, engine=ENGINE))
    _all_pass(out)
    # key numbers, tighter than the study's own tolerances, against independent values: the Python
    # shooting design (tau), the exact event-driven Python simulation, and the paper's d/2 remark
    assert _got(out, "tau: FMU design vs Python design") <= 1e-13
    if name == "sec8_d10mm":
        assert _got(out, "no compensation: final error, co-simulation vs Python") <= 1e-14
        assert _got(out, "no compensation: residual vibration") <= 1e-14
        assert _got(out, "final error shrinks with the onset delay squared") <= 0.01
    else:
        assert _got(out, "stuck position vs Python design") <= 1e-15
        assert _got(out, "mass 1 sticks close to d/2") <= 0.005
        assert _got(out, "no compensation needed") == 4.0  # breakaway, rest at tau, breakaway at T3, rest
    expected = ({"fig13_input.png", "fig14_input_compensated.png", "fig15_response.png",
                 "fig16_response_compensated.png"} if name == "sec8_d10mm" else
                {"fig17_input.png", "fig18_response.png", "fig19_decoupled.png"})
    assert {p.name for p in out.plots} == expected
    for p in out.plots:
        assert_plotted(p)


# --------------------------------------------------------------------------------------------------
# (d) successive application: each later move designed from the measured state of both masses
# --------------------------------------------------------------------------------------------------
def _move_starts(res: np.ndarray) -> list[int]:
    mv = res["ctrl.moves"]
    return [int(np.argmax(mv == k)) for k in np.unique(mv)]


def _replay(res: np.ndarray, i0: int, i1: int, plant: ks.FloatingOscillator, t_end: float) -> tuple:
    """The recorded input of samples i0..i1 - 1 (each held over its step; zero from sample i1 on) from the
    recorded state at i0, on the exact Python stick/slip simulator: the state t_end after the move start."""
    t = np.r_[res["time"][i0:i1 + 1] - res["time"][i0]]
    u = np.r_[res["ctrl.u"][i0:i1], 0.0]
    keep = np.r_[True, np.diff(u) != 0.0]
    x0 = tuple(float(res[f"plant.{n}"][i0]) for n in ("x1", "v1", "x2", "v2"))
    prof = ks.PiecewiseConstantInput(tuple(float(x) for x in t[keep]), tuple(float(x) for x in u[keep]))
    return ks.simulate(plant, prof, t_end, x0).state(t_end)


def _vibration(x1: float, x2: float, v2: float) -> float:
    return math.hypot(x2 - x1, v2 / PLANT.omega_s)


@pytest.mark.parametrize("version", [2, 3])
def test_successive_move_from_a_vibrating_state_is_exact(version: int) -> None:
    """Plant started with mass 2 displaced and moving, controller model exact: move 1 (designed from rest)
    misses; move 2, designed from the measured x1, x2, v2, lands on the target with no residual vibration,
    whichever way it has to go (a negative error is mirrored)."""
    sc = load(SCEN / "successive.toml")
    signs = set()
    for x20, v20 in ((2e-4, 0.02), (2e-4, -0.02)):
        run = cosimulate(sc, version, "fmpy", {"ctrl.fc": PLANT.fc, "plant.x2_0": x20, "plant.v2_0": v20}, stop=2.0)
        assert not run.refused, run.refused
        res = run.res
        starts = _move_starts(res)
        e2 = float(res["ctrl.error"][starts[1]])
        st = settle(res, 0.1, PLANT.k, PLANT.m2, PLANT.fs)
        vib2 = _vibration(*(float(res[f"plant.{n}"][starts[1]]) for n in ("x1", "x2", "v2")))
        print(f"\nFMI {version}, x2(0) = {x20} m, v2(0) = {v20} m/s: error after move 1 {e2:.6g} m with vibration "
              f"{vib2:.3g} m; after move 2: x1 - target = {st.error1:.2e} m, residual vibration "
              f"{st.residual_vibration:.2e} m")
        assert len(starts) == 2
        t_move = float(res["ctrl.t_final"][starts[1]] - res["ctrl.Tf"][starts[1]])
        if abs(t_move - float(res["time"][starts[1]])) < 1e-12:  # began on a communication point: at rest there
            assert float(res["plant.v1"][starts[1]]) == 0.0
        else:  # FMI 3 event mode: it began at the end of move 1 (a time event), where mass 1, stuck, broke away
            assert version == 3 and float(res["time"][starts[1] - 1]) < t_move < float(res["time"][starts[1]])
            assert float(res["plant.t_event"][starts[1]]) == pytest.approx(t_move, abs=1e-12)
            assert float(res["plant.v1"][starts[1] - 1]) == 0.0
        assert abs(e2) > 1e-3 and vib2 > 1e-4  # move 1 misses: it assumed rest
        assert abs(st.error1) <= 1e-12 and st.residual_vibration <= 1e-12
        assert float(res["ctrl.done"][-1]) == 1.0 and float(res["ctrl.status"][-1]) == 0.0
        assert not [m for m in run.messages["ctrl"] if m.startswith("WARNING")]
        signs.add(np.sign(e2))
    assert signs == {-1.0, 1.0}


def test_successive_stops_naming_the_vibration_bound() -> None:
    """Mass 2 started 0.5 mm behind: move 1 (designed from rest) leaves less error than vibration, and no move
    with mass 1 sliding one way can remove more vibration than it travels; the warning says so, with the
    measured numbers."""
    sc = load(SCEN / "successive.toml")
    run = cosimulate(sc, 2, "fmpy", {"ctrl.fc": PLANT.fc, "plant.x2_0": -5e-4}, stop=1.5)
    assert not run.refused, run.refused
    res = run.res
    starts = _move_starts(res)
    i = int(np.argmax((res["time"] >= float(res["ctrl.t_final"][starts[0]])) & (res["plant.v1"] == 0.0)))
    err = 0.1 - float(res["plant.x1"][i])
    vib = _vibration(*(float(res[f"plant.{n}"][i]) for n in ("x1", "x2", "v2")))
    warn = [m for m in run.messages["ctrl"] if "no feasible move" in m]
    print(f"\nx2(0) = -0.5 mm: after move 1 error {err:.4g} m, vibration {vib:.4g} m; FMU: {warn[0][:300]}")
    assert len(starts) == 1 and abs(err) < vib
    assert len(warn) == 1 and "necessary condition violated" in warn[0]
    assert f"|error| = {abs(err):.4g} m < hypot(x2 - x1, v2/omega_s) = {vib:.4g} m" in warn[0]
    assert float(res["ctrl.done"][-1]) == 1.0 and float(res["ctrl.status"][-1]) != 0.0


@functools.cache
def _successive(e: float) -> tuple[np.ndarray, list[str]]:
    sc = load(SCEN / "successive.toml")
    run = cosimulate(sc, 2, "fmpy", {"ctrl.fc": PLANT.fc * (1.0 + e)})
    assert not run.refused, run.refused
    return run.res, run.messages["ctrl"]


@pytest.mark.parametrize("e", [-0.1, 0.1])
def test_successive_application_reduces_the_error_until_no_move_is_feasible(e: float) -> None:
    res, log = _successive(e)
    starts = _move_starts(res)
    errors = [float(res["ctrl.error"][i]) for i in starts]
    final = 0.1 - float(res["plant.x1"][-1])
    tol = 1e-6
    model = replace(PLANT, fc=PLANT.fc * (1.0 + e))  # the controller's plant model
    # move 1 exactly: the FMU's amplitudes on the exact Python simulator, up to the start of move 2
    A0, A1, A2 = (float(res[f"ctrl.A{j}"][0]) for j in range(3))
    u = ks.PiecewiseConstantInput((0.0, 0.1, 0.2, 0.3), (A0, A0 - A1, A0 - A1 + A2, 0.0))
    t2 = float(res["time"][starts[1]])
    e_ref = 0.1 - ks.simulate(PLANT, u, t2).state(t2)[0]
    vib = [_vibration(*(float(res[f"plant.{n}"][i]) for n in ("x1", "x2", "v2"))) for i in starts[1:]]
    # each later move, replayed exactly from its measured start state: on the controller's model it ends
    # at the target with no vibration (the move was designed from that state), on the plant it gives the
    # state the co-simulation measured at the next move
    ends = [*starts[1:], len(res) - 1]
    model_miss, plant_dev = [], []
    for i0, i1 in zip(starts[1:], ends[1:], strict=True):
        span = float(res["time"][i1] - res["time"][i0])
        xm = _replay(res, i0, i1, model, span + 1.0)
        model_miss.append(max(abs(xm[0] - 0.1), abs(xm[2] - 0.1), abs(xm[1]), abs(xm[3])))
        xp = _replay(res, i0, i1, PLANT, span)
        plant_dev.append(max(abs(xp[j] - float(res[f"plant.{n}"][i1])) for j, n in enumerate(("x1", "v1", "x2", "v2"))))
    stop = [m for m in log if "no feasible move" in m]
    print(f"\nsuccessive, fc estimate {100 * e:+.0f}%: {len(starts)} moves, error before each "
          f"{[f'{x:.3g}' for x in errors]} m, final {final:.3g} m; residual vibration of mass 2 at the start of "
          f"moves 2.. {[f'{x:.2g}' for x in vib]} m; moves 2.. replayed on the controller's model miss the "
          f"target by {[f'{x:.1e}' for x in model_miss]}, on the plant reproduce the co-simulation to "
          f"{max(plant_dev):.1e}; FMU: {stop[-1][:260] if stop else '-'}")
    assert abs(errors[1] - e_ref) <= 1e-12
    assert all(float(res["plant.v1"][i]) == 0.0 for i in starts[1:])  # every later move starts at rest
    assert max(model_miss) <= 1e-9 and max(plant_dev) <= 1e-12
    assert all(abs(b) < abs(a) for a, b in itertools.pairwise([*errors, final]))
    # what we get: the sequencer stops above tol, with a logged reason, before max_moves
    assert abs(final) > tol and stop and float(res["ctrl.done"][-1]) == 1.0 and float(res["ctrl.status"][-1]) != 0
    assert "no feasible move" in stop[-1] and ("PD_" in stop[-1] or "necessary condition" in stop[-1])
    assert len(starts) < 10


@pytest.mark.xfail(strict=True, reason=(
    "not reproduced: successive three-pulse moves, each designed from the measured state of both masses (the "
    "residual vibration of mass 2 included), stall near 1 mm (fc -10% and +10%, 3 moves each), where no feasible "
    "three-pulse move exists at the sequencer's switch times (Sec. 6 times x 2^-n, paper iteration, secant and "
    "global scan). Physics, not the design: a three-pulse move keeps mass 1 sliding for all of Tf, and from rest "
    "Tf > pi/omega_s (mass 1 moving one way must cancel the swing of mass 2: a positive input shaper spans half a "
    "period), so a friction error D acts for at least that long: with fc 10% high every move overshoots by at "
    "least D pi^2 m2/(2 M k) = 0.27 mm whatever its switch times, and with fc 10% low a move of d < ~0.5 mm has "
    "less net force than D and stops short by most of d (tests/test_pulse_design_initial_state.py). A move from "
    "a vibrating state must also travel at least hypot(x2 - x1, v2/omega_s). Removing the error to 1e-6 m needs "
    "moves with stick phases (the Sec. 7 profile designed from the measured state, stiction_design_from, in an "
    "instance with profile = 1) or an adapted fc (Sec. 6: 'enhanced if the uncertain parameters are adapted')."))
@pytest.mark.parametrize("e", [-0.1, 0.1])
def test_successive_application_reaches_one_micrometre(e: float) -> None:
    res, _ = _successive(e)
    assert abs(0.1 - float(res["plant.x1"][-1])) <= 1e-6


# --------------------------------------------------------------------------------------------------
# (e) Figs. 8-9 map (quick grid) on Dask, consistent with direct checks
# --------------------------------------------------------------------------------------------------
def test_fig8_9_quick_map_is_consistent(tmp_path: Path) -> None:
    sc = load(SCEN / "fig8_9.toml")
    out = study.fig8_9(sc, AnalysisContext(out_dir=tmp_path, engine=ENGINE, quick=True))
    _all_pass(out)
    rows = read_rows(tmp_path / "fig8_9_map.csv")
    ek, ef = study.map_grid(sc, quick=True)
    assert len(rows) == len(ek) * len(ef) == 25
    by = {(round(float(r["e_k"]), 12), round(float(r["e_fc"]), 12)): r for r in rows}
    centre = by[(0.0, 0.0)]
    assert abs(centre["error1"]) <= 1e-9 and centre["residual_vibration"] <= 1e-9
    for b in ef:  # along e_k = 0: overestimated friction overshoots, underestimated stops short
        if b != 0.0:
            assert np.sign(by[(0.0, round(float(b), 12))]["error1"]) == np.sign(b)
    # friction matters more than the spring constant (Fig. 8)
    e_fc = max(abs(by[(0.0, round(float(b), 12))]["error1"]) for b in ef)
    e_k = max(abs(by[(round(float(a), 12), 0.0)]["error1"]) for a in ek)
    assert e_fc > 5.0 * e_k
    # a map point recomputed directly in this process (fmpy master) equals the Dask/native value
    a, b = float(ek[1]), float(ef[3])
    direct = cosim_point({"bundle": bundle.shipped(sc, 2)[0], "fmi_version": 2, "engine": "fmpy",
                          "parameters": {"ctrl.k": PLANT.k * (1 + a), "ctrl.fc": PLANT.fc * (1 + b)}})
    r = by[(round(a, 12), round(b, 12))]
    assert direct["error1"] == r["error1"] and direct["residual_vibration"] == r["residual_vibration"]
    over, under = by[(0.0, round(float(ef[-1]), 12))], by[(0.0, round(float(ef[0]), 12))]
    print(f"\nFigs. 8-9 quick map: max |x1 - d| {e_fc * 1e3:.3f} mm along fc, {e_k * 1e3:.3f} mm along k; "
          f"fc +20%: x1 - d = {over['error1'] * 1e3:+.3f} mm, residual energy {over['residual_energy']:.3g} J "
          f"(vibration {over['vibration_energy']:.3g} J); fc -20%: {under['error1'] * 1e3:+.3f} mm, "
          f"{under['residual_energy']:.3g} J (vibration {under['vibration_energy']:.3g} J)")
    assert {p.name for p in out.plots} == {"fig8_error.png", "fig9_residual_energy.png", "fig9_vibration_energy.png"}
    for p in out.plots:
        assert_plotted(p, min_colours=3)  # colour maps


# --------------------------------------------------------------------------------------------------
# Figs. 6-7 (quick), serial
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["fig6", "fig7"])
def test_fig6_fig7_quick_studies_pass(name: str, tmp_path: Path) -> None:
    sc = load(SCEN / f"{name}.toml")
    sc = replace(sc, analysis={**sc.analysis, "workers": 0})
    out = getattr(study, name)(sc, AnalysisContext(out_dir=tmp_path, engine=ENGINE, quick=True))
    _all_pass(out)
    if name == "fig6":  # every accepted design ends exactly at d (closed form), inside the Eq. 27-41 bounds
        assert _got(out, "accepted designs: |x1 - d| at rest") <= 1e-12
        assert _got(out, "no accepted design outside the analytic bounds") == 0.0
    print("\n" + "\n".join(out.notes))
