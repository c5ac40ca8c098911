"""Pulse designs of Kim & Singh (2005) as text: amplitudes, times and every feasibility check.

Three switching times give the three-pulse design of Sec. 3-5 (:mod:`frictionfmu.analytic.kim_singh`);
a fourth gives the stiction-aware profile of Sec. 7 (:mod:`frictionfmu.analytic.kim_singh.stiction`).
Each function returns the lines to print and whether every check passed.
"""

from __future__ import annotations

import math
from typing import Any

from .analytic import kim_singh as ks
from .fmu_design import SequencerDesign, sequencer_design


def _mark(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def _plant_line(p: Any) -> str:
    return (f"  plant: m1 = {p.m1:g} kg, m2 = {p.m2:g} kg, k = {p.k:.9g} N/m, omega = {p.omega:.9g} rad/s, "
            f"fc = {p.fc:g} N, fs = {p.fs:g} N, u_max = {p.u_max:g} N")


def _fmu_plant(p: Any) -> dict[str, float]:
    return {"m1": p.m1, "m2": p.m2, "k": p.k, "fc": p.fc, "fs": p.fs, "u_max": p.u_max}


def _fmu_lines(fmu: SequencerDesign) -> list[str]:
    """The PulseSequencer's own design: one procedure for every move (paper, secant, scan; least Tf)."""
    head = "  PulseSequencer FMU design (the search of every move: paper's iteration, secant, scan; least Tf):"
    if not fmu.accepted:
        return [head, f"    [FAIL] refused: {fmu.refusal}"]
    A0, A1, A2, A3 = fmu.A
    lines = [head, f"    amplitudes A0 = {A0:.9g} N, A1 = {A1:.9g} N, A2 = {A2:.9g} N, A3 = {A3:.9g} N; "
                   f"coast {fmu.Tc:.9g} s, final time {fmu.Tf:.9g} s (status {fmu.status})"]
    lines += [f"    {m.split(': ', 1)[-1]}" for m in fmu.events if "alternatives" in m]
    return lines


def three_pulse(m1: float, m2: float, k: float | None, omega: float | None, fc: float, fs: float,
                u_max: float, d: float, times: tuple[float, float, float],
                feasible_only: bool = False) -> tuple[list[str], bool]:
    """The least-coast-time three-pulse design for the move ``0 -> d`` [m]."""

    w = float(omega or 0.0)
    plant = (ks.FloatingOscillator(m1, m2, k, fc, fs, u_max) if k is not None
             else ks.FloatingOscillator.from_omega(w, m1, m2, fc, fs, u_max))
    des = ks.design_three_pulse(plant, d, times, feasible_only=feasible_only)
    b = ks.pulse_bounds(des)
    all_designs = ks.three_pulse_designs(plant, d, times)
    A0, A1, A2, A3 = des.A
    lv = des.levels
    lines = [
        "Kim & Singh (2005) three-pulse design (Sec. 3-5)",
        _plant_line(plant),
        f"  move: d = {d:g} m; switching times T1, T2, T3 = {times[0]:g}, {times[1]:g}, {times[2]:g} s",
        f"  amplitudes (Eq. 11): A0 = {A0:.9g} N, A1 = {A1:.9g} N, A2 = {A2:.9g} N, A3 = {A3:.9g} N",
        f"  input levels: u = {lv[0]:.9g} N on [0, T1), {lv[1]:.9g} N on [T1, T2), {lv[2]:.9g} N on [T2, T3)",
        f"  coast time Tc = {des.Tc:.9g} s, final time Tf = {des.Tf:.9g} s",
        f"  rigid-body final position theta(Tf) = "
        f"{ks.rigid_final_position(plant, times, des.A, des.Tf):.12g} m",
        f"  designs in the search window: {len(all_designs)} (the least Tc is shown"
        + (", among the feasible)" if feasible_only else ")"),
        "  checks:",
        f"    [{_mark(b.a0_above_static)}] A0 > fs (Eq. 27): A0 = {A0:.6g} N, fs = {plant.fs:g} N",
        f"    [{_mark(b.within_peak)}] max |u| <= u_max (Eq. 27): {b.peak_input:.6g} N <= {plant.u_max:g} N",
        f"    [{_mark(b.velocity_positive)}] v1 > 0 on (0, Tf) (Eq. 28-41): min v1 = {b.v1_min:.6g} m/s "
        f"at t = {b.t_v1_min:.6g} s",
        f"    [{_mark(b.mass_ratio_ok)}] m1/m2 > {ks.mass_ratio_bound():.4f} (Eq. 32): "
        f"m1/m2 = {plant.m1 / plant.m2:.4g}",
        f"    [{'PASS' if b.g_monotone else 'INFO'}] m1/m2 >= 1 (Eq. 34, coast velocity monotone)",
    ]
    det = ks.eq26_determinant(plant, times)
    cond = ks.eq26_condition(plant, times)
    lines.append(f"    [{_mark(abs(det) > 1e-9)}] Eq. 26 matrix regular (Eq. 43): det = {det:.6g}, "
                 f"cond = {cond:.4g}")
    lines.append(f"  feasible: {'yes' if b.feasible else 'no'}"
                 + ("" if b.feasible else " (" + "; ".join(b.violations) + ")"))
    fmu = sequencer_design({**_fmu_plant(plant), "d": d, "T1": times[0], "T2": times[1], "T3": times[2],
                            "profile": 0})
    feasible = [x for x in all_designs if ks.pulse_bounds(x).feasible]
    agree = bool(fmu.accepted and feasible and abs(fmu.Tf - feasible[0].Tf) <= 1e-9 * feasible[0].Tf)
    lines += _fmu_lines(fmu)
    if fmu.accepted:
        lines.append(f"    [{_mark(agree)}] the least-Tc feasible design of the direct formulation above has the "
                     "same Tf" + (f" ({feasible[0].Tf:.9g} s)" if feasible else " (none)"))
    else:
        lines.append(f"    [{_mark(not feasible)}] the direct formulation above has no feasible design either")
    return lines, fmu.accepted and agree


def stiction(m1: float, m2: float, k: float | None, omega: float | None, fc: float, fs: float,
             u_max: float, d: float, times: tuple[float, float, float, float]) -> tuple[list[str], bool]:
    """The stiction-aware four-switch-time profile (Sec. 7) for the move ``0 -> d`` [m]."""

    w = float(omega or 0.0)
    plant = (ks.FloatingOscillator(m1, m2, k, fc, fs, u_max) if k is not None
             else ks.FloatingOscillator.from_omega(w, m1, m2, fc, fs, u_max))
    des = ks.design_stiction_profile(plant, d, *times)
    A0, A1, A2, A3 = des.A
    T1, T2, T3, T4 = des.T
    comp_ok = (not des.needs_compensation) or des.constant_compensation_feasible
    lines = [
        "Kim & Singh (2005) stiction-aware profile (Sec. 7, Fig. 10)",
        _plant_line(plant),
        f"  move: d = {d:g} m; switching times T1..T4 = {T1:g}, {T2:g}, {T3:g}, {T4:g} s",
        f"  amplitudes: A0 = {A0:.9g} N, A1 = {A1:.9g} N, A2 = {A2:.9g} N (A0 - A1 - A2 = 0, Eq. 59), "
        f"A3 = {A3:.9g} N",
        f"  mass 1 at rest at tau = {des.tau:.9g} s, stuck at x1s = {des.x1s:.9g} m until T3",
        f"  coast time Tc = {des.Tc:.9g} s, final time Tf = {des.Tf:.9g} s",
        f"  solutions found: {des.n_solutions}, valid: {des.n_valid}; residual {des.residual_norm:.3g}",
        "  checks:",
        f"    [{_mark(A0 > plant.fs)}] A0 > fs (breakaway): A0 = {A0:.6g} N",
        f"    [{_mark(max(abs(A0), abs(A0 - A1), abs(A3)) <= plant.u_max)}] levels within u_max = "
        f"{plant.u_max:g} N",
        f"    [{_mark(T2 < des.tau < T3)}] T2 < tau < T3",
        f"    [{'PASS' if not des.needs_compensation else 'INFO'}] |k (x2 - x1)| <= fs while stuck (Eq. 44): "
        f"peak {des.peak_spring_force:.6g} N",
        f"    [{_mark(comp_ok)}] holding possible"
        + ("" if not des.needs_compensation else
           f" with constant compensation {des.constant_compensation:.6g} N (Eq. 69)"),
        f"    [{_mark(des.residual_norm < 1e-8)}] boundary conditions met (Eq. 49-54, 63)",
    ]
    ok = (A0 > plant.fs and T2 < des.tau < T3 and comp_ok and des.residual_norm < 1e-8
          and math.isfinite(des.Tf))
    fmu = sequencer_design({**_fmu_plant(plant), "d": d, "T1": T1, "T2": T2, "T3": T3, "T4": T4, "profile": 1})
    lines += _fmu_lines(fmu)
    same_tf = abs(fmu.Tf - des.Tf) <= 1e-9 * des.Tf  # False when refused (Tf NaN)
    if fmu.accepted:
        lines.append(f"    [{_mark(same_tf)}] the Python design above has the same Tf")
    return lines, ok and fmu.accepted and same_tf
