"""Three-pulse design from a known initial state (``pulse_design_three_from``): the move that successive
application (Kim & Singh 2005, Sec. 6) makes after a move with mis-estimated friction, when mass 1 is stuck
and mass 2 still vibrates.

Every design is checked against an independent propagation of Eq. 1 (matrix exponential of the physical
state equations, constant input per interval, friction fc while mass 1 slides forward) and, from rest,
against the independent Python design (``frictionfmu.analytic.kim_singh``). Run with ``-s`` for numbers.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from ccore import load_headers, pulse_plant
from frictionfmu.analytic import kim_singh as ks
from scipy.linalg import expm
from scipy.optimize import minimize_scalar

PLANT = ks.TABLE1  # m1 = 80 kg, m2 = 100 kg, omega = 50 rad/s, fc = 111 N, fs = 137 N, u_p = 1000 N
M = PLANT.m1 + PLANT.m2
WS = PLANT.omega_s  # mass 2 alone on the spring while mass 1 is stuck, sqrt(k/m2)
COND_MAX = 1e8
PAPER, SECANT, SCAN = 0, 1, 2
CONVERGED = {"PD_OK", "PD_A0_BELOW_STATIC", "PD_AMPLITUDE_ABOVE_MAX", "PD_VELOCITY_NOT_POSITIVE"}
FIELDS = ("Tc", "Tf", "cond", "det", "q_T3", "dq_T3", "v1_min", "t_v1_min", "contraction", "iterations", "status")


@pytest.fixture(scope="module")
def core():
    """(ffi, lib) with the declarations of the real header (ccore.header_cdef)."""
    return load_headers("pulse_design.h")


def _opts(ffi, lib, method: int):
    o = ffi.new("PulseIterOptions *")
    o[0] = lib.pulse_default_options()
    o.method = method
    return o


def design_from(core, d: float, times, x0, method: int = SCAN, plant: ks.FloatingOscillator = PLANT):
    """C design from the state x0 = (x1, v1, x2, v2); x0 = None passes NULL."""
    ffi, lib = core
    out = ffi.new("PulseDesign *")
    x = ffi.NULL if x0 is None else ffi.new("double[4]", list(x0))
    lib.pulse_design_three_from(pulse_plant(ffi, plant), d, *times, COND_MAX, x, _opts(ffi, lib, method), out)
    return out


def status(core, out) -> str:
    ffi, lib = core
    return ffi.string(lib.pulse_status_name(out.status)).decode()


def message(core, out) -> str:
    return core[0].string(out.message).decode()


def levels(out) -> list[float]:
    A = list(out.A)
    return [A[0], A[0] - A[1], A[0] - A[1] + A[2], 0.0]


# ---------------------------------------------------------------------------------------------------
# independent reference: matrix exponential of Eq. 1, mass 1 sliding forward (friction fc)
# ---------------------------------------------------------------------------------------------------
def _system(p: ks.FloatingOscillator) -> np.ndarray:
    """Augmented 5x5 matrix of [x1, v1, x2, v2, 1]: m1 x1'' = u - fc + k (x2 - x1), m2 x2'' = k (x1 - x2)."""
    A = np.zeros((5, 5))
    A[0, 1] = A[2, 3] = 1.0
    A[1, 0], A[1, 2] = -p.k / p.m1, p.k / p.m1
    A[3, 0], A[3, 2] = p.k / p.m2, -p.k / p.m2
    return A


def expm_state(p: ks.FloatingOscillator, out, times, x0, t: float) -> np.ndarray:
    """(x1, v1, x2, v2) at t in [0, Tf] under the designed input, sliding forward throughout."""
    breaks = [0.0, *times, out.Tf]
    s = np.array([*x0, 1.0])
    for (ta, tb), u in zip(itertools.pairwise(breaks), levels(out), strict=True):
        if t <= ta:
            break
        A = _system(p)
        A[1, 4] = (u - p.fc) / p.m1
        s = expm(A * (min(t, tb) - ta)) @ s
    return s[:4]


def expm_trajectory(p, out, times, x0, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Times and states on a grid of about n points over [0, Tf], the grid aligned with the switches: one
    matrix exponential per interval, applied step by step."""
    breaks = [0.0, *times, out.Tf]
    ts, xs = [0.0], [np.array([*x0, 1.0])]
    for (ta, tb), u in zip(itertools.pairwise(breaks), levels(out), strict=True):
        m = max(2, math.ceil(n * (tb - ta) / out.Tf))
        A = _system(p)
        A[1, 4] = (u - p.fc) / p.m1
        phi = expm(A * ((tb - ta) / m))
        for j in range(1, m + 1):
            xs.append(phi @ xs[-1])
            ts.append(ta + (tb - ta) * j / m)
    return np.array(ts), np.array(xs)[:, :4]


def expm_v1_minimum(p, out, times, x0, n: int = 4000) -> tuple[float, float]:
    """Least v1 over the interior of (0, Tf) as the C core defines it (v1 -> 0 at both ends): the values at
    T1, T2, T3 and the local minima of a dense sampling, the three lowest refined by bounded minimisation."""
    def v1(x: float) -> float:
        return float(expm_state(p, out, times, x0, x)[1])

    t, x = expm_trajectory(p, out, times, x0, n)
    v = x[:, 1]
    cands = [(v1(float(tk)), float(tk)) for tk in times]
    loc = [i for i in range(1, len(t) - 1) if v[i] <= v[i - 1] and v[i] <= v[i + 1]]
    for i in sorted(loc, key=lambda k: v[k])[:3]:
        r = minimize_scalar(v1, bounds=(t[i - 1], t[i + 1]), method="bounded", options={"xatol": 1e-13})
        cands.append((float(r.fun), float(r.x)))
    return min(cands)


def vibration(x0) -> float:
    """|z| = hypot(x2 - x1, v2/omega_s): the vibration of mass 2 about a stuck mass 1."""
    return math.hypot(x0[2] - x0[0], x0[3] / WS)


# states after a move with mis-estimated friction look like these: mass 1 stuck, mass 2 off by up to ~1 mm
# with up to ~3 cm/s (|k (x2 - x1)| <= 111 N < fs, so mass 1 is indeed stuck before the move)
STATES = [(0.0, 0.0, 8e-4, 0.0), (0.0, 0.0, -5e-4, 0.02), (0.05, 0.0, 0.0502, -0.01), (-0.03, 0.0, -0.0301, 0.025)]
MOVES = [(0.02, (0.1, 0.2, 0.3)), (0.005, (0.05, 0.1, 0.15)), (0.0166, (0.05, 0.1, 0.15))]


# ---------------------------------------------------------------------------------------------------
# the rest case is the paper's design, bit for bit
# ---------------------------------------------------------------------------------------------------
def test_rest_state_reproduces_the_paper_design_bit_for_bit(core) -> None:
    ffi, lib = core
    n = 0
    for fc, d, scale, method in itertools.product((99.9, 111.0, 122.1), np.geomspace(1e-4, 0.3, 12),
                                                  (1.0, 0.5, 0.25, 0.4), (PAPER, SECANT)):
        p = ks.FloatingOscillator(PLANT.m1, PLANT.m2, PLANT.k, fc, PLANT.fs, PLANT.u_max)
        times = tuple(scale * x for x in (0.1, 0.2, 0.3))
        ref = ffi.new("PulseDesign *")
        lib.pulse_design_three_opts(pulse_plant(ffi, p), float(d), *times, COND_MAX, _opts(ffi, lib, method), ref)
        for x0 in ((0.0, 0.0, 0.0, 0.0), (0.0731, 0.0, 0.0731, 0.0), None):
            got = design_from(core, float(d), times, x0, method, p)
            pairs = [*zip(ref.A, got.A, strict=True), *((getattr(ref, f), getattr(got, f)) for f in FIELDS)]
            same = [a == b or (a != a and b != b) for a, b in pairs]  # NaN fields: NaN in both
            assert all(same), (fc, d, scale, method, x0, list(ref.A), list(got.A))
            if x0 is None:
                assert message(core, got) == message(core, ref)
            n += 1
    print(f"\n{n} designs from a rest state (x2 = x1, v2 = 0, also with x1(0) != 0, and NULL) equal "
          "pulse_design_three_opts in every field")


# ---------------------------------------------------------------------------------------------------
# designs from an initial state land exactly, and the response and the velocity bound are exact
# ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("x0", STATES)
@pytest.mark.parametrize("d,times", MOVES)
def test_design_from_state_brings_both_masses_to_rest_at_the_target(core, x0, d, times) -> None:
    ffi, lib = core
    out = design_from(core, d, times, x0, SCAN)
    st = status(core, out)
    assert st in CONVERGED, message(core, out)
    target = x0[0] + d
    xf = expm_state(PLANT, out, times, x0, out.Tf)
    scale = max(abs(target), d)
    err = np.abs(xf - [target, 0.0, target, 0.0]) / [scale, d / out.Tf, scale, d / out.Tf]
    # the closed form of the C core agrees with the matrix exponential over the whole move
    resp = ffi.new("double[4]")
    dev = 0.0
    for t in np.linspace(0.0, out.Tf, 41):
        lib.pulse_response_from(pulse_plant(ffi, PLANT), out, *times, ffi.new("double[4]", list(x0)), float(t), resp)
        dev = max(dev, float(np.max(np.abs(np.array(list(resp)) - expm_state(PLANT, out, times, x0, float(t))))))
    v_ref, t_ref = expm_v1_minimum(PLANT, out, times, x0)
    print(f"\nx0 = {x0}, d = {d} m, T = {times} s: {st}, A = {[round(a, 4) for a in out.A]} N, Tf = {out.Tf:.9f} s; "
          f"expm at Tf - target = {xf - [target, 0, target, 0]}; |closed form - expm| <= {dev:.2e}; v1_min = "
          f"{out.v1_min:.9g} m/s at {out.t_v1_min:.6f} s (expm: {v_ref:.9g} at {t_ref:.6f}); "
          f"|z0| = {vibration(x0):.3g} m")
    assert float(np.max(err)) <= 1e-11
    assert dev <= 1e-12 * max(1.0, abs(target))
    # the exact minimum of v1 over (0, Tf), including the free response of the initial state
    assert abs(out.v1_min - v_ref) <= 1e-14
    if st == "PD_OK":
        assert out.v1_min > 0.0
        # breakaway at t = 0 in its general form (Eq. 3-4): A0 + k (x2 - x1)(0) > fs
        assert out.A[0] + PLANT.k * (x0[2] - x0[0]) > PLANT.fs
        assert d >= vibration(x0)


def test_velocity_check_names_the_exact_minimum_when_it_fails(core) -> None:
    """Designs refused for v1 <= 0 name the true minimum of v1 (free response included) and its time."""
    failed = 0
    for x0, (d, times) in itertools.product(STATES, [(0.002, (0.05, 0.1, 0.15)), (0.004, (0.1, 0.2, 0.3))]):
        out = design_from(core, d, times, x0, SCAN)
        if status(core, out) != "PD_VELOCITY_NOT_POSITIVE":
            continue
        m = message(core, out)
        if "least Tc" not in m:
            continue
        failed += 1
        v_ref, t_ref = expm_v1_minimum(PLANT, out, times, x0)
        print(f"\nx0 = {x0}, d = {d} m: {m[:160]}; expm: v1 = {v_ref:.6g} m/s at {t_ref:.6f} s")
        assert v_ref <= 0.0
        assert abs(out.v1_min - v_ref) <= 1e-14
        assert abs(out.t_v1_min - t_ref) <= 1e-7  # a quadratic minimum fixes its time to ~sqrt(eps)
        assert f"{out.v1_min:.4g}" in m
    assert failed >= 2


def test_breakaway_uses_the_spring_force_at_the_start(core) -> None:
    """Eq. 27's A0 > fs becomes A0 + k (x2 - x1)(0) > fs: mass 2 ahead helps the first pulse, behind hinders."""
    helped = hindered = 0
    for times, d, psi, v2 in itertools.product([(0.05, 0.1, 0.15), (0.1, 0.2, 0.3)], np.geomspace(2e-4, 3e-2, 13),
                                               np.linspace(-1e-3, 1e-3, 5), np.linspace(-0.03, 0.03, 5)):
        x0 = (0.0, 0.0, float(psi), float(v2))
        out = design_from(core, float(d), times, x0, SCAN)
        st, f0 = status(core, out), PLANT.k * psi
        if st == "PD_OK":
            assert out.A[0] + f0 > PLANT.fs
            helped += out.A[0] <= PLANT.fs
        elif st == "PD_A0_BELOW_STATIC":
            assert out.A[0] + f0 <= PLANT.fs and "breakaway at t = 0" in message(core, out)
            hindered += out.A[0] > PLANT.fs
    print(f"\naccepted with A0 <= fs (mass 2 ahead): {helped}; refused with A0 > fs (mass 2 behind): {hindered}")
    assert helped >= 1 and hindered >= 1


# ---------------------------------------------------------------------------------------------------
# iterations and scan
# ---------------------------------------------------------------------------------------------------
def test_scan_finds_the_design_where_the_paper_iteration_cycles(core) -> None:
    x0, d, times = STATES[0], 0.02, (0.1, 0.2, 0.3)
    paper, secant, scan = (design_from(core, d, times, x0, m) for m in (PAPER, SECANT, SCAN))
    print(f"\nx0 = {x0}, d = {d}: paper {status(core, paper)} ({message(core, paper)[:90]}); secant "
          f"{status(core, secant)} Tf = {secant.Tf:.12f}; scan {status(core, scan)} Tf = {scan.Tf:.12f}")
    assert status(core, paper) == "PD_NO_CONVERGENCE"
    assert status(core, scan) == "PD_OK"
    if status(core, secant) == "PD_OK":
        assert abs(secant.Tf - scan.Tf) <= 1e-9


@pytest.mark.parametrize("fc,d,scale", [(99.9, 0.0026, 0.5), (111.0, 0.1, 1.0), (122.1, 0.0086, 0.5),
                                        (99.9, 0.0172, 1.0), (111.0, 0.004, 0.4)])
def test_scan_from_rest_agrees_with_the_independent_python_design(core, fc, d, scale) -> None:
    """From rest the scan's least-Tc feasible design is the Python design's (direct formulation, Brent)."""
    p = ks.FloatingOscillator(PLANT.m1, PLANT.m2, PLANT.k, fc, PLANT.fs, PLANT.u_max)
    times = tuple(scale * x for x in (0.1, 0.2, 0.3))
    out = design_from(core, d, times, (0.0, 0.0, 0.0, 0.0), SCAN, p)
    py = ks.FloatingOscillator(p.m1, p.m2, p.k, fc, p.fs, p.u_max)
    try:
        ref = ks.design_three_pulse(py, d, times, feasible_only=True)
    except ks.DesignError:
        ref = None
    print(f"\nfc = {fc}, d = {d}, T = {times}: scan {status(core, out)} Tf = {out.Tf:.12f}; Python "
          f"{'none' if ref is None else f'{ref.Tf:.12f}'}; paper iteration "
          f"{status(core, design_from(core, d, times, None, PAPER, p))}")
    assert (ref is None) == (status(core, out) != "PD_OK")
    if ref is not None:
        assert abs(out.Tf - ref.Tf) <= 1e-9
        assert np.max(np.abs(np.array(list(out.A)) - ref.A)) <= 1e-7 * np.max(np.abs(ref.A))


def test_bad_initial_state_is_refused(core) -> None:
    for x0 in ((0.0, 1e-3, 0.0, 0.0), (0.0, 0.0, math.nan, 0.0), (0.0, 0.0, 0.0, math.inf)):
        out = design_from(core, 0.01, (0.1, 0.2, 0.3), x0, PAPER)
        assert status(core, out) == "PD_BAD_INPUT" and "initial state" in message(core, out)


# ---------------------------------------------------------------------------------------------------
# the physics that bounds successive application (the reasons in tests/test_kim_singh_cosim.py)
# ---------------------------------------------------------------------------------------------------
def test_no_move_with_mass1_sliding_one_way_travels_less_than_the_vibration(core) -> None:
    """Necessary condition d >= |z0| = hypot(x2 - x1, v2/omega_s): while m2 x2'' = k (x1 - x2), the complex
    amplitude z = (x2 - x1) + i x2'/omega_s obeys z' = -i omega_s z - x1', so |z| falls at most as fast as
    x1 travels; z(Tf) = 0 then needs d >= |z(0)| whenever v1 >= 0. The design never claims otherwise."""
    rng = np.random.default_rng(2005)
    tried = below_ok = above_ok = 0
    for _ in range(120):
        amp, ph = rng.uniform(2e-4, 1e-3), rng.uniform(0.0, 2.0 * math.pi)
        x0 = (0.0, 0.0, amp * math.cos(ph), amp * WS * math.sin(ph))
        times = [(0.1, 0.2, 0.3), (0.05, 0.1, 0.15), (0.025, 0.05, 0.075)][tried % 3]
        for ratio in (0.5, 0.95, 1.5, 4.0):
            out = design_from(core, ratio * amp, times, x0, SCAN)
            ok = status(core, out) == "PD_OK"
            below_ok += ok and ratio < 1.0
            above_ok += ok and ratio > 1.0
        tried += 1
    print(f"\n{tried} vibrating states: feasible designs with d < |z0|: {below_ok}, with d > |z0|: {above_ok}")
    assert below_ok == 0
    assert above_ok > 0


def _grid_outcomes(core, model: ks.FloatingOscillator, ds) -> list[tuple[float, float, float]]:
    """(d, Tf, x1 - d at rest) of every feasible rest-to-rest design for ``model`` on an 8^3 grid of pulse
    widths 2 ms .. 0.3 s, played on the true plant (Table 1) by the exact stick/slip simulation."""
    widths = np.geomspace(2e-3, 0.3, 8)
    rows = []
    for d in ds:
        for a, b, c in itertools.product(widths, widths, widths):
            times = (float(a), float(a + b), float(a + b + c))
            out = design_from(core, d, times, (0.0, 0.0, 0.0, 0.0), SCAN, model)
            if status(core, out) != "PD_OK":
                continue
            u = ks.PiecewiseConstantInput((0.0, *times), tuple(levels(out)))
            t_end = out.Tf + 2.0
            rows.append((d, out.Tf, ks.simulate(PLANT, u, t_end).state(t_end)[0] - d))
    return rows


def test_overestimated_friction_overshoot_floor(core) -> None:
    """With fc over-estimated by D, mass 1 slides at least as long as designed (v1 gains D g(t)/M > 0), so the
    plant is linear until Tf and x1 ends at least D Tf^2/(2M) beyond the target; from rest Tf > pi/omega_s
    (x1' >= 0 must cancel the oscillation of mass 2: a positive input shaper spans half a period). Hence
    no such move ends closer than D pi^2 m2/(2 M k) = 0.27 mm (Table 1, D = 11.1 N), whatever the switch
    times: checked on the exact stick/slip simulation of every feasible design on a grid of pulse widths."""
    model = replace(PLANT, fc=1.1 * PLANT.fc)
    D = model.fc - PLANT.fc
    floor = D * math.pi**2 * PLANT.m2 / (2.0 * M * PLANT.k)
    rows = _grid_outcomes(core, model, (3e-3, 1e-3, 3e-4))
    for _, tf, over in rows:
        assert tf > math.pi / WS
        assert over >= D * tf**2 / (2.0 * M)
    least = min(r[2] for r in rows)
    print(f"\n{len(rows)} feasible rest-to-rest designs (d = 3, 1, 0.3 mm) with fc 10% high: least overshoot "
          f"{least * 1e3:.4f} mm >= floor D pi^2 m2/(2 M k) = {floor * 1e3:.4f} mm; least Tf "
          f"{min(r[1] for r in rows):.4f} s > pi/omega_s = {math.pi / WS:.4f} s")
    assert len(rows) >= 10
    assert least >= floor


def test_underestimated_friction_small_moves_stop_short(core) -> None:
    """With fc under-estimated by D = 11.1 N the designed net force of a small move, about M d/Tf^2 with
    Tf > pi/omega_s, is below D once d < D pi^2 m2/(M k) = 0.55 mm: mass 1 stops early and a move removes
    little of the error (measured on the exact simulation of every feasible design on the grid)."""
    model = replace(PLANT, fc=0.9 * PLANT.fc)
    rows = _grid_outcomes(core, model, (3e-3, 3e-4, 1e-4))
    best = {d: min(-e / d for dd, _, e in rows if dd == d) for d in {r[0] for r in rows}}
    print("\nfc 10% low, least remaining error / d over the feasible designs: "
          + ", ".join(f"d = {d * 1e3:g} mm: {best[d]:.3f}" for d in sorted(best)))
    assert all(e < 0.0 for _, _, e in rows)  # every move stops short
    assert best[3e-4] > 0.5 and best[1e-4] > best[3e-4]
    assert best[3e-3] < best[3e-4]
