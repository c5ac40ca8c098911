"""Stiction-aware four-switch pulse profile, Kim & Singh (2005) Sec. 7-8: C core against Python.

The C core (src_c/control/stiction_design.c) runs the paper's Fig. 11 algorithm; the Python module
(frictionfmu.analytic.kim_singh.stiction) solves the same boundary conditions by a global shooting
search and simulates any profile exactly with stick/slip. Run with ``-s`` to see the reported numbers.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from ccore import load_headers, pulse_plant
from frictionfmu.analytic.kim_singh import (
    TABLE1,
    Mode,
    PiecewiseConstantInput,
    design_stiction_profile,
    evaluate_profile,
    simulate,
    stiction_profile,
)
from scipy.integrate import solve_ivp

# Sec. 8 cases: d [m] and switch times T1..T4 [s]
CASE_10MM = (0.01, (0.01, 0.02, 0.06, 0.08))
CASE_1MM = (0.001, (0.005, 0.01, 0.09, 0.1))

SD_OK, SD_BAD_INPUT, SD_NO_CONVERGENCE, SD_TAU_OUT_OF_RANGE = 0, 1, 2, 3
SD_AMPLITUDE_LIMIT, SD_SINGULAR, SD_INFEASIBLE, SD_EQ44_VIOLATED, SD_COMPENSATION_INFEASIBLE = 4, 5, 6, 7, 8
SC_NONE, SC_SAMPLED_EQ68, SC_CONSTANT_EQ69, SC_AUTO = 0, 1, 2, 3

# Agreement of the two designs. Both satisfy the boundary conditions to ~1e-13 (scaled residuals); the
# C outer iteration stops at |x1(tau) - x1s| <= 1e-12 d and, with a fixed-point slope near -1 (d = 1 mm,
# K = 1), that leaves ~1e-12 relative in the amplitudes. 1e-9 of u_max [N] and 1e-11 s are ample margins
# and still far below anything that changes the simulated response (final errors stay ~1e-16 m).
A_TOL = 1e-9 * TABLE1.u_max
T_TOL = 1e-11


@pytest.fixture(scope="module")
def core():
    """(ffi, lib) with the declarations of the real header (ccore.header_cdef)."""
    return load_headers("stiction_design.h")


def c_design(core, d, T, K=0.0, comp=SC_AUTO, Ts=1e-3, plant=None, **plant_kw):
    ffi, lib = core
    out = ffi.new("StictionDesign *")
    pl = plant if plant is not None else pulse_plant(ffi, TABLE1, **plant_kw)
    st = lib.stiction_design(pl, d, *T, K, comp, Ts, out)
    assert st == out.status
    return out


def message(core, out) -> str:
    return core[0].string(out.message).decode()


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.3f}" for v in values) + "]"


def c_profile_input(core, out) -> PiecewiseConstantInput:
    """The C profile as a piecewise-constant signal: levels read back through stiction_profile_u."""
    _, lib = core
    T1, T2, T3, T4 = out.T
    breaks = [0.0, T1, T2, out.tau]
    if out.compensation == SC_SAMPLED_EQ68:
        n = 1
        while (tn := out.tau + n * out.Ts) < T3:
            breaks.append(tn)
            n += 1
    breaks += [T3, T4]
    # level of each piece read at the instant itself (t_n = tau + n Ts, as stiction_profile_u defines it)
    levels = [lib.stiction_profile_u(out, t) for t in breaks]
    return PiecewiseConstantInput(tuple(breaks), tuple(levels))


# ----------------------------------------------------------------------------------------------------------
# C and Python designs agree
# ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", [CASE_10MM, CASE_1MM], ids=["d=10mm", "d=1mm"])
@pytest.mark.parametrize("K", [0.0, 0.5, 1.0], ids=["K=secant", "K=0.5", "K=1"])
def test_c_and_python_designs_agree(core, case, K):
    d, T = case
    out = c_design(core, d, T, K=K)
    assert out.status in (SD_OK, SD_EQ44_VIOLATED), message(core, out)
    py = design_stiction_profile(TABLE1, d, *T)
    assert py.n_valid == 1, "the global search should find exactly one valid profile"
    for i in range(4):
        assert abs(out.A[i] - py.A[i]) <= A_TOL, (i, out.A[i], py.A[i])
    assert abs(out.tau - py.tau) <= T_TOL
    assert abs(out.Tc - py.Tc) <= T_TOL
    assert abs(out.Tf - py.Tf) <= T_TOL
    assert abs(out.x1s - py.x1s) <= 1e-9 * d
    for name in ("psi0", "eta0"):
        assert abs(getattr(out, name) - getattr(py, name)) <= 1e-9 * d, name
    for name in ("dpsi0", "deta0"):
        assert abs(getattr(out, name) - getattr(py, name)) <= 1e-9 * d / T[3], name
    assert abs(out.spring_force_max - py.peak_spring_force) <= 1e-6
    assert out.A[0] - out.A[1] - out.A[2] == 0.0  # Eq. 59 exactly: zero input on [T2, tau)
    print(
        f"\n[{d * 1e3:g} mm, K={K}] C: {out.outer_iterations} Eq. 67 steps, {out.tau_iterations} Newton "
        f"steps; max |A_C - A_py| = {max(abs(out.A[i] - py.A[i]) for i in range(4)):.2e} N"
    )


def test_random_designs_agree_and_simulate_exactly(core):
    """Random switch times and displacements: C (Fig. 11) and Python (global shooting) agree on which
    cases are feasible and, where feasible, on the profile; the Python simulation of the C profile
    reaches d exactly (the design is exact when mass 1 really sticks)."""
    rng = random.Random(7)
    n_ok = n = 0
    while n_ok < 6 and n < 400:
        n += 1
        d = 10 ** rng.uniform(-3.7, -1.5)
        T1 = rng.choice([0.005, 0.01, 0.02])
        T2 = T1 + rng.choice([0.005, 0.01, 0.02])
        T3 = T2 + rng.choice([0.02, 0.04, 0.06, 0.08])
        T4 = T3 + rng.choice([0.005, 0.01, 0.02])
        T = (T1, T2, T3, T4)
        out = c_design(core, d, T, comp=SC_AUTO, Ts=0.0)
        if out.status in (SD_BAD_INPUT, SD_AMPLITUDE_LIMIT, SD_COMPENSATION_INFEASIBLE):
            continue  # amplitude / compensation limits are not part of the Python design
        try:
            py = design_stiction_profile(TABLE1, d, *T)
        except ValueError:
            py = None
        assert (out.status == SD_OK) == (py is not None), (d, T, message(core, out))
        if py is None:
            continue
        n_ok += 1
        for i in range(4):
            assert abs(out.A[i] - py.A[i]) <= A_TOL, (d, T, i)
        assert abs(out.tau - py.tau) <= T_TOL
        if out.compensation == SC_NONE:
            ev = evaluate_profile(py, c_profile_input(core, out))
            assert not ev.velocity_reversal
            assert abs(ev.x1_error) <= 1e-9 * d and ev.residual_vibration <= 1e-9 * d
    assert n_ok >= 3, f"only {n_ok} feasible random cases in {n}"


# ----------------------------------------------------------------------------------------------------------
# Sec. 8, d = 1 mm: no compensation needed
# ----------------------------------------------------------------------------------------------------------
def test_d1mm_sticks_near_half_without_compensation(core):
    d, T = CASE_1MM
    out = c_design(core, d, T, comp=SC_AUTO)
    assert out.status == SD_OK, message(core, out)
    assert out.needs_compensation == 0 and out.compensation == SC_NONE
    assert out.spring_force_max < TABLE1.fs  # Eq. 44 holds
    ratio = out.x1s / d
    assert abs(ratio - 0.5) < 0.01, ratio  # paper: "very close to the halfway point"
    ev = evaluate_profile(design_stiction_profile(TABLE1, d, *T), c_profile_input(core, out))
    modes = [m for _, m in ev.trajectory.modes()]
    assert modes == [Mode.SLIDING_FORWARD, Mode.STUCK, Mode.SLIDING_FORWARD, Mode.STUCK]
    t_stick = ev.trajectory.modes()[1][0]
    assert abs(t_stick - out.tau) <= 1e-9  # mass 1 stops where the design says
    assert abs(ev.t_rest - out.Tf) <= 1e-9
    assert not ev.velocity_reversal and ev.v1_min > -1e-12
    assert abs(ev.x1_error) <= 1e-9 * d
    assert ev.residual_vibration <= 1e-9 * d
    assert ev.spring_force_max_tau_T3 <= TABLE1.fs
    print(
        f"\n[1 mm] A = {_fmt(out.A)} N, tau = {out.tau:.6f} s, x1s/d = {ratio:.5f}, "
        f"Tc = {out.Tc:.6f} s, Tf = {out.Tf:.6f} s, max|k(x2-x1)| = {out.spring_force_max:.2f} N < fs; "
        f"simulated x1 error = {ev.x1_error:.2e} m, residual vibration = {ev.residual_vibration:.2e} m"
    )


# ----------------------------------------------------------------------------------------------------------
# Sec. 8, d = 10 mm: Eq. 44 violated
# ----------------------------------------------------------------------------------------------------------
def test_d10mm_without_compensation_reverses(core):
    """Paper (Fig. 15): mass 1's velocity becomes negative and a small residual vibration remains."""
    d, T = CASE_10MM
    out = c_design(core, d, T, comp=SC_NONE)
    assert out.status == SD_EQ44_VIOLATED
    msg = message(core, out)
    assert "Eq. 44" in msg and f"{out.spring_force_max:.6g}" in msg
    assert out.needs_compensation == 1 and out.spring_force_max > TABLE1.fs
    py = design_stiction_profile(TABLE1, d, *T)
    ev = evaluate_profile(py, c_profile_input(core, out))
    assert ev.velocity_reversal and ev.v1_min < 0.0
    # no stuck phase right after tau: |k psi0| > fs already at tau, so mass 1 slides back at once
    assert abs(TABLE1.k * out.psi0) > TABLE1.fs
    assert ev.trajectory.modes()[1][1] == Mode.SLIDING_BACKWARD
    assert ev.residual_vibration > 1e-6 * d  # a residual vibration remains...
    assert ev.residual_vibration < 0.05 * d  # ...and it is small, as the paper says
    assert abs(ev.x1_error) > 1e-6 * d
    print(
        f"\n[10 mm, no compensation] max|k(x2-x1)| = {out.spring_force_max:.2f} N > fs: min v1 = "
        f"{ev.v1_min * 1e3:.3f} mm/s, x1 error = {ev.x1_error * 1e3:.4f} mm ({ev.x1_error / d:.2%}), "
        f"residual vibration of mass 2 = {ev.residual_vibration * 1e6:.1f} um "
        f"({ev.residual_vibration / d:.2%})"
    )


@pytest.mark.parametrize("comp", [SC_SAMPLED_EQ68, SC_CONSTANT_EQ69], ids=["Eq68-sampled", "Eq69-constant"])
def test_d10mm_with_compensation_no_reversal(core, comp):
    """Paper (Fig. 14, 16): with the spring force compensated there is no velocity reversal."""
    d, T = CASE_10MM
    Ts = 1e-3
    out = c_design(core, d, T, comp=comp, Ts=Ts)
    assert out.status == SD_OK, message(core, out)
    assert out.compensation == comp
    assert out.holding_force_max <= TABLE1.fs
    py = design_stiction_profile(TABLE1, d, *T)
    ev = evaluate_profile(py, c_profile_input(core, out))
    assert not ev.velocity_reversal and ev.v1_min > -1e-12
    assert [m for _, m in ev.trajectory.modes()] == [
        Mode.SLIDING_FORWARD,
        Mode.STUCK,
        Mode.SLIDING_FORWARD,
        Mode.STUCK,
    ]
    assert abs(ev.x1_error) <= 1e-9 * d and ev.residual_vibration <= 1e-9 * d
    assert abs(ev.t_rest - out.Tf) <= 1e-9
    # the simulated holding force equals the design's exact maximum
    assert abs(ev.holding_force_max - out.holding_force_max) <= 1e-6
    lo, hi = out.spring_force_range
    print(
        f"\n[10 mm, {'Eq. 68 sampled Ts=1 ms' if comp == SC_SAMPLED_EQ68 else 'Eq. 69 constant'}] "
        f"A = {_fmt(out.A)} N, tau = {out.tau:.6f} s, x1s/d = {out.x1s / d:.5f}, "
        f"Tf = {out.Tf:.6f} s; k(x2-x1) in [{lo:.2f}, {hi:.2f}] N; u_const = {out.u_const:.2f} N; "
        f"max holding force = {out.holding_force_max:.2f} N; x1 error = {ev.x1_error:.1e} m, "
        f"residual = {ev.residual_vibration:.1e} m"
    )


def test_d10mm_eq69_paper_criterion(core):
    """Eq. 69 as printed asks u_max - u_min < fs of the Eq. 68 input and then applies u_max. Here the
    spring-force range over [tau, T3] is 137.12 N, just above fs = 137 N: the paper's level
    -min(k psi) would give holding forces in [0, 137.12] N and fail by 0.12 N. Every constant c in
    [-fs - min(k psi), fs - max(k psi)] holds mass 1; that interval is non-empty when the range is
    <= 2 fs, and its centre (our u_const) holds with half the range, 68.6 N."""
    d, T = CASE_10MM
    out = c_design(core, d, T, comp=SC_CONSTANT_EQ69)
    lo, hi = out.spring_force_range
    rng, fs = hi - lo, TABLE1.fs
    assert rng > fs  # the paper's criterion rejects the constant compensation (marginally)
    assert rng <= 2 * fs and out.status == SD_OK
    assert out.u_const == pytest.approx(-(lo + hi) / 2)
    assert out.holding_force_max == pytest.approx(rng / 2)
    assert -fs - lo <= out.u_const <= fs - hi
    print(
        f"\n[10 mm, Eq. 69] spring-force range {rng:.3f} N vs fs = {fs} N (paper's test fails by "
        f"{rng - fs:.3f} N); centred level {out.u_const:.2f} N holds with {out.holding_force_max:.2f} N"
    )


def test_auto_chooses_smaller_holding_force(core):
    d, T = CASE_10MM
    auto = c_design(core, d, T, comp=SC_AUTO, Ts=1e-3)
    samp = c_design(core, d, T, comp=SC_SAMPLED_EQ68, Ts=1e-3)
    const = c_design(core, d, T, comp=SC_CONSTANT_EQ69, Ts=1e-3)
    assert auto.status == SD_OK
    best = SC_SAMPLED_EQ68 if samp.holding_force_max <= const.holding_force_max else SC_CONSTANT_EQ69
    assert auto.compensation == best
    big = c_design(core, d, T, comp=SC_AUTO, Ts=0.05)  # one hold for the whole stuck phase
    assert big.compensation == SC_CONSTANT_EQ69 and big.status == SD_OK


# ----------------------------------------------------------------------------------------------------------
# Eq. 44 / Eq. 68 details
# ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", [CASE_10MM, CASE_1MM], ids=["d=10mm", "d=1mm"])
def test_eq44_uses_true_maximum(core, case):
    """spring_force_max is the exact maximum of the sinusoid on [tau, T3], not a sample."""
    _, lib = core
    d, T = case
    out = c_design(core, d, T, comp=SC_NONE)
    t = np.linspace(out.tau, T[2], 200001)
    dense = np.array([abs(TABLE1.k * lib.stiction_stuck_psi(out, ti)) for ti in t[::50]])
    fine = max(dense.max(), abs(TABLE1.k * lib.stiction_stuck_psi(out, T[2])))
    assert out.spring_force_max >= fine - 1e-9
    assert out.spring_force_max - fine < 1e-3


def test_sampled_compensation_converges_to_continuous(core):
    d, T = CASE_10MM
    h = [c_design(core, d, T, comp=SC_SAMPLED_EQ68, Ts=Ts).holding_force_max for Ts in (2e-3, 1e-3, 5e-4)]
    assert h[0] > h[1] > h[2] > 0.0
    assert h[0] / h[1] == pytest.approx(2.0, rel=0.15) and h[1] / h[2] == pytest.approx(2.0, rel=0.15)
    cont = c_design(core, d, T, comp=SC_SAMPLED_EQ68, Ts=0.0)
    assert cont.status == SD_OK and cont.holding_force_max == 0.0


def test_profile_u_matches_python_profile(core):
    _, lib = core
    d, T = CASE_10MM
    for comp, name in ((SC_NONE, "none"), (SC_SAMPLED_EQ68, "sampled"), (SC_CONSTANT_EQ69, "constant")):
        out = c_design(core, d, T, comp=comp, Ts=1e-3)
        py = design_stiction_profile(TABLE1, d, *T)
        u_py = stiction_profile(py, name, Ts=1e-3)
        for t in np.linspace(-0.01, out.Tf + 0.05, 4001):
            # skip instants within 1e-9 s of a switch, where the two tau's (equal to ~1e-14 s) may
            # fall on either side
            if min(abs(t - b) for b in u_py.breaks) < 1e-9:
                continue
            assert lib.stiction_profile_u(out, t) == pytest.approx(u_py(t), abs=1e-7), (name, t)
        assert lib.stiction_profile_u(out, 0.5 * (T[1] + out.tau)) == 0.0  # Eq. 59
        assert lib.stiction_profile_u(out, T[3]) == 0.0
        assert math.isnan(lib.stiction_profile_u(out, math.nan))


# ----------------------------------------------------------------------------------------------------------
# The Python simulator against an independent integrator
# ----------------------------------------------------------------------------------------------------------
def test_simulator_matches_solve_ivp_on_sliding_phases():
    """The closed-form phases and the v1 = 0 event agree with DOP853 (rtol 1e-12) and event location."""
    p = TABLE1
    d, T = CASE_1MM
    py = design_stiction_profile(p, d, *T)
    u = stiction_profile(py, "none")
    tr = simulate(p, u, py.Tf + 0.1)

    def rhs(t, y, level):
        x1, v1, x2, v2 = y
        fk = p.k * (x2 - x1)
        return [v1, (level - p.fc + fk) / p.m1, v2, -fk / p.m2]

    def stop(t, y, level):
        return y[1]

    stop.terminal, stop.direction = True, -1
    y = np.zeros(4)
    y[1] = 0.0
    for ta, tb in ((0.0, T[0]), (T[0], T[1]), (T[1], T[2])):
        sol = solve_ivp(
            rhs,
            (ta, tb),
            y,
            method="DOP853",
            rtol=1e-12,
            atol=1e-15,
            args=(u(ta),),
            events=stop if ta >= T[1] else None,
        )
        y = sol.y[:, -1]
        if sol.t_events is not None and len(sol.t_events[0]):
            t_ev = sol.t_events[0][0]
            assert abs(t_ev - py.tau) < 1e-8
            break
        assert np.allclose(y, tr.state(tb), rtol=0, atol=1e-10)
    assert abs(tr.state(py.tau)[0] - py.x1s) < 1e-10


def test_simulator_holds_below_static_friction():
    """A force below fs never moves mass 1 from rest; one above it does (Eq. 3)."""
    p = TABLE1
    tr = simulate(p, PiecewiseConstantInput((0.0,), (0.99 * p.fs,)), 0.5)
    assert [m for _, m in tr.modes()] == [Mode.STUCK]
    assert tr.state(0.5)[0] == 0.0
    tr = simulate(p, PiecewiseConstantInput((0.0, 0.01), (1.01 * p.fs, 0.0)), 1.0)
    assert tr.modes()[0][1] == Mode.SLIDING_FORWARD and tr.state(1.0)[0] > 0.0


# ----------------------------------------------------------------------------------------------------------
# Errors
# ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "plant_kw", "status", "needle"),
    [
        ((math.nan, CASE_10MM[1]), {}, SD_BAD_INPUT, "d = nan"),
        ((-0.01, CASE_10MM[1]), {}, SD_BAD_INPUT, "d = -0.01"),
        ((0.01, (0.01, math.nan, 0.06, 0.08)), {}, SD_BAD_INPUT, "T2 = nan"),
        ((0.01, (0.01, 0.02, 0.02, 0.08)), {}, SD_BAD_INPUT, "0 < T1 < T2 < T3 < T4"),
        ((0.01, (0.0, 0.02, 0.06, 0.08)), {}, SD_BAD_INPUT, "0 < T1 < T2 < T3 < T4"),
        ((0.01, CASE_10MM[1]), {"fs": 100.0}, SD_BAD_INPUT, "fs = 100"),
        ((0.01, CASE_10MM[1]), {"m1": math.nan}, SD_BAD_INPUT, "m1 = nan"),
        ((0.01, CASE_10MM[1]), {"k": -1.0}, SD_BAD_INPUT, "k = -1"),
        ((0.01, CASE_10MM[1]), {"u_max": 500.0}, SD_AMPLITUDE_LIMIT, "A0 = 980.657 N exceeds u_max = 500"),
        ((0.002, CASE_10MM[1]), {}, SD_TAU_OUT_OF_RANGE, "(T2, T3) = (0.02, 0.06) s"),
        ((0.0113396, (0.01, 0.03, 0.09, 0.1)), {}, SD_INFEASIBLE, "A0 = -330.389 N <= fs = 137 N"),
        ((0.0041315, (0.01, 0.02, 0.06, 0.1)), {}, SD_INFEASIBLE, "does not break away at T3"),
    ],
)
def test_errors_name_condition_and_values(core, args, plant_kw, status, needle):
    d, T = args
    out = c_design(core, d, T, **plant_kw)
    msg = message(core, out)
    assert out.status == status, msg
    assert needle in msg, msg


def test_error_gain_and_sampling(core):
    d, T = CASE_10MM
    for K in (2.0, -0.1, math.nan):
        out = c_design(core, d, T, K=K)
        assert out.status == SD_BAD_INPUT and "gain K" in message(core, out)
    for Ts in (-1e-3, math.inf):
        out = c_design(core, d, T, Ts=Ts)
        assert out.status == SD_BAD_INPUT and "Ts" in message(core, out)
    out = c_design(core, d, T, comp=SC_SAMPLED_EQ68, Ts=0.02)  # one sample for the whole stuck phase
    assert out.status == SD_COMPENSATION_INFEASIBLE and "holding force" in message(core, out)
    # constant compensation infeasible: spring-force range above 2 fs
    out = c_design(core, 0.014901860008075562, (0.02, 0.03, 0.07, 0.08), comp=SC_CONSTANT_EQ69)
    lo, hi = out.spring_force_range
    assert hi - lo > 2 * TABLE1.fs
    assert out.status == SD_COMPENSATION_INFEASIBLE and "Eq. 69" in message(core, out)
    ffi, lib = core
    o = ffi.new("StictionDesign *")
    assert lib.stiction_design(ffi.NULL, d, *T, 0.0, SC_AUTO, 1e-3, o) == SD_BAD_INPUT


def test_python_design_rejects_bad_inputs():
    with pytest.raises(ValueError, match="d = "):
        design_stiction_profile(TABLE1, math.nan, *CASE_10MM[1])
    with pytest.raises(ValueError, match="T1 < T2"):
        design_stiction_profile(TABLE1, 0.01, 0.01, 0.03, 0.02, 0.08)
    with pytest.raises(ValueError, match="no valid"):
        design_stiction_profile(TABLE1, 0.002, *CASE_10MM[1])
