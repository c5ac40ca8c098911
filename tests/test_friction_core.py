"""The exact friction core (src_c/friction): closed-form stepping, stick/slip events, parameter checks.

Plants: FrictionMass, m x'' + b x' + f = u (Budai & Kovacs 2017, Eq. 1), and the FloatingOscillator,
friction on mass 1 (Kim & Singh 2005, Eq. 1-8). Every check asserts numbers; run with ``-s`` to see the
measured errors and the cost of a step.
"""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
from plant_backends import (
    FRICTION_DIR,
    SLIDING_BACKWARD,
    SLIDING_FORWARD,
    STUCK,
    CoreBackend,
    core,
    run_plant,
    zoh_on_grid,
)
from scipy.integrate import solve_ivp
from scipy.linalg import expm

# Kim & Singh (2005) Table 1 (omega = 50 rad/s), with a light damper between the masses
M1, M2, OMEGA = 80.0, 100.0, 50.0
K_SPRING = OMEGA**2 * M1 * M2 / (M1 + M2)
KS = {"m1": M1, "m2": M2, "k": K_SPRING, "c": 20.0, "fc": 111.0, "fs": 137.0}
MASS = {"m": 1.0, "b": 0.5, "fc": 1.0, "fs": 1.5}


def rel_err(a, b, scale=None):
    """max |a - b| / max(|b|, scale) over arrays."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    s = np.max(np.abs(b)) if scale is None else scale
    return float(np.max(np.abs(a - b)) / max(s, 1e-300))


# ---------------------------------------------------------------------------------------------------------
# building blocks: one mode in closed form, the decision rule
# ---------------------------------------------------------------------------------------------------------


def _expm_longdouble(B: np.ndarray) -> np.ndarray:
    """Matrix exponential in extended precision (scaling and squaring of a 40-term Taylor series)."""
    B = np.asarray(B, dtype=np.longdouble)
    nrm = float(np.max(np.sum(np.abs(B), axis=1)))
    s = max(0, math.ceil(math.log2(nrm / 0.25))) if nrm > 0 else 0
    A = B / np.longdouble(2) ** s
    E = np.eye(len(B), dtype=np.longdouble)
    T = np.eye(len(B), dtype=np.longdouble)
    for j in range(1, 40):
        T = T @ A / j
        E = E + T
    for _ in range(s):
        E = E @ E
    return E


def _modal_reference(alpha, kappa, v0, a0, f1, t):
    """y(t) - y(0), y'(t) - y'(0), y''(t) of y'' + alpha y' + kappa y = f0 + f1 t, y(0) = 0, by expm."""
    f0 = a0 + alpha * v0
    B = np.array([[0, 1, 0, 0], [-kappa, -alpha, f0, f1], [0, 0, 0, 0], [0, 0, 1, 0]], dtype=np.longdouble)
    w = _expm_longdouble(B * np.longdouble(t)) @ np.array([0, v0, 1, 0], dtype=np.longdouble)
    return float(w[0]), float(w[1] - v0), float(f0 + f1 * np.longdouble(t) - alpha * w[1] - kappa * w[0])


@pytest.mark.parametrize(
    "alpha,kappa",
    [
        (0.0, 0.0),  # rigid mode: polynomial
        (0.3, 0.0),  # viscous mass: exponential (expm1)
        (40.0, 0.0),
        (0.0, 2500.0),  # undamped oscillator (Kim & Singh omega = 50 rad/s)
        (0.7, 2500.0),  # under-damped
        (2.0, 1.0),  # critically damped
        (2.0, 1.0001),  # near-critical, complex
        (2.0, 0.9999),  # near-critical, real
        (100.0, 2500.0),  # over-damped, separated
        (1000.0, 1.0),  # strongly over-damped (slow mode -1e-3)
    ],
)
def test_modal_closed_form_matches_extended_precision_expm(alpha, kappa):
    """fr_modal_increment vs an extended-precision matrix exponential: errors at round-off of the trajectory.

    The tolerance grows like (1 + omega t) eps: the phase omega t itself carries that round-off.
    """
    ffi, lib = core()
    r = ffi.new("FrModalIncrement *")
    worst = 0.0
    for inputs in [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.3, -2.0, 5.0)]:
        times = np.concatenate([[1e-12, 1e-9, 1e-6], np.geomspace(1e-4, 300.0, 40)])
        ref = np.array([_modal_reference(alpha, kappa, *inputs, t) for t in times])
        got = []
        for t in times:
            lib.fr_modal_increment(alpha, kappa, *inputs, t, r)
            got.append((r.dy, r.dv, r.a))
            if r.small:  # the remainder form is exact near t = 0
                assert abs(r.rv - (r.dv - t * inputs[1])) <= 1e-15 * (abs(r.dv) + abs(t * inputs[1]))
        got = np.array(got)
        phase = 1.0 + math.sqrt(kappa) * times
        # errors relative to the magnitude of the trajectory up to t (the round-off of the state)
        mag = np.maximum.accumulate(np.abs(ref), axis=0)
        v0, a0, f1 = inputs
        scales = [
            mag[:, 0],
            mag[:, 1] + abs(v0),
            mag[:, 2] + abs(a0) + alpha * (abs(v0) + mag[:, 1]) + kappa * mag[:, 0] + abs(f1) * times,
        ]
        for j in range(3):
            err = np.abs(got[:, j] - ref[:, j]) / (phase * np.maximum(scales[j], 1e-300))
            worst = max(worst, float(np.max(err)))
    print(f"\nmodal alpha={alpha} kappa={kappa}: max error {worst:.2e} x (1 + omega t) x trajectory scale")
    assert worst < 2e-14


def test_mode_at_rest_decision_rule():
    """Kim & Singh (2005) Eq. 3 with the round-off band: stuck inside fs, slide sgn(hold) outside."""
    _, lib = core()
    fs, tol = 2.0, 1e-12
    assert lib.fr_mode_at_rest(1.9, 0.0, fs, tol) == STUCK
    assert lib.fr_mode_at_rest(-2.0, 0.0, fs, tol) == STUCK  # |hold| == fs: still stuck (Eq. 3, <=)
    assert lib.fr_mode_at_rest(2.0 + 2e-12, -5.0, fs, tol) == SLIDING_FORWARD
    assert lib.fr_mode_at_rest(-2.1, 5.0, fs, tol) == SLIDING_BACKWARD
    # inside the band the trend decides: growing beyond fs -> break away now
    assert lib.fr_mode_at_rest(2.0 - 0.5e-12, 1.0, fs, tol) == SLIDING_FORWARD
    assert lib.fr_mode_at_rest(-2.0 + 0.5e-12, -1.0, fs, tol) == SLIDING_BACKWARD
    assert lib.fr_mode_at_rest(2.0 - 0.5e-12, -1.0, fs, tol) == STUCK
    assert lib.fr_mode_at_rest(2.0 - 2e-12, 1.0, fs, tol) == STUCK


# ---------------------------------------------------------------------------------------------------------
# 1. results do not depend on the communication step
# ---------------------------------------------------------------------------------------------------------


def _grid_input(plant: str, n: int, h_grid: float) -> np.ndarray:
    t = np.arange(n) * h_grid
    if plant == "FrictionMass":
        return 1.6 * np.sin(2 * np.pi * 0.7 * t) + 0.8 * np.sin(2 * np.pi * 3.1 * t)
    return 150.0 * np.sin(2 * np.pi * 1.5 * t) + 60.0 * np.sin(2 * np.pi * 7.3 * t)


@pytest.mark.parametrize(
    "plant,params,initial,T",
    [
        ("FrictionMass", MASS, {"x": 0.0, "v": 0.0}, 3.0),
        ("FloatingOscillator", KS, {"x2": 1e-3}, 2.0),
    ],
)
def test_step_size_independence(plant, params, initial, T):
    """Same stick-slip run with h = 1e-2, 1e-3, 1e-4 s (input held on the 1e-2 grid): same events and states."""
    h_grid = 1e-2
    ug = _grid_input(plant, round(T / h_grid), h_grid)
    runs = {}
    for h in (1e-2, 1e-3, 1e-4):
        u0, du = zoh_on_grid(ug, h_grid, h)
        runs[h] = run_plant(plant, params, initial, u0, du, h)
    ref = runs[1e-2]
    assert len(ref.events) >= (8 if plant == "FrictionMass" else 30)
    for h in (1e-3, 1e-4):
        run = runs[h]
        assert [e[1:] for e in run.events] == [e[1:] for e in ref.events]
        ev_err = rel_err(run.event_times, ref.event_times)
        stride = round(h_grid / h)
        state_err = max(rel_err(run[k][::stride], ref[k]) for k in ref.states)
        n_ev = len(run.events)
        print(f"\n{plant} h={h:g}: {n_ev} events, event-time error {ev_err:.1e}, state error {state_err:.1e}")
        assert ev_err <= 1e-10
        assert state_err <= 1e-10
        assert np.array_equal(run.mode[::stride], ref.mode)


# ---------------------------------------------------------------------------------------------------------
# 2. closed-form results of the papers
# ---------------------------------------------------------------------------------------------------------


def test_coulomb_stop_time_and_distance():
    """Sliding to rest under Coulomb friction (b = 0, u = 0): t = m v0/fc, x = m v0^2/(2 fc) (Budai Eq. 1)."""
    p = {"m": 2.0, "b": 0.0, "fc": 3.0, "fs": 4.0}
    v0 = 1.3
    for h in (0.1, 0.37, 5.0):
        n = math.ceil(3.0 / h)
        run = run_plant("FrictionMass", p, {"x": 0.0, "v": v0}, np.zeros(n), np.zeros(n), h)
        t_stop, x_stop = p["m"] * v0 / p["fc"], p["m"] * v0**2 / (2 * p["fc"])
        assert run.events == [(pytest.approx(t_stop, abs=1e-12), SLIDING_FORWARD, STUCK)]
        assert abs(run.event_times[0] - t_stop) <= 1e-12
        assert abs(run["x"][-1] - x_stop) <= 1e-12
        assert run["v"][-1] == 0.0 and run.mode[-1] == STUCK and run.f[-1] == 0.0
        # before the stop: x = v0 t - fc t^2/(2m) exactly
        t = run.t[run.t < t_stop]
        assert np.max(np.abs(run["x"][: len(t)] - (v0 * t - p["fc"] * t**2 / (2 * p["m"])))) <= 1e-14
    # backward sliding mirrors it
    run = run_plant("FrictionMass", p, {"x": 0.0, "v": -v0}, np.zeros(10), np.zeros(10), 0.1)
    assert abs(run.event_times[0] - t_stop) <= 1e-12 and abs(run["x"][-1] + x_stop) <= 1e-12
    print(f"\nCoulomb stop: |t - m v0/fc| = {abs(run.event_times[0] - t_stop):.1e} s")


def test_force_below_static_friction_never_moves():
    """A constant force below fs never moves the mass: stuck, x constant, friction = the force."""
    p = {"m": 1.0, "b": 0.2, "fc": 1.0, "fs": 1.5}
    for u in (1.4999999, -1.5, 0.7):
        run = run_plant("FrictionMass", p, {"x": 0.25}, np.full(1000, u), np.zeros(1000), 0.01)
        assert run.events == []
        assert np.all(run["x"] == 0.25) and np.all(run["v"] == 0.0) and np.all(run.mode == STUCK)
        assert np.all(run.f == u)
    # and the oscillator held by static friction: mass 2 rings, mass 1 stays put while |u + k eta| <= fs
    run = run_plant("FloatingOscillator", KS, {"x2": 2e-4}, np.full(2000, 100.0), np.zeros(2000), 1e-3)
    hold = 100.0 + KS["k"] * (run["x2"] - run["x1"]) + KS["c"] * run["v2"]
    assert np.max(np.abs(hold)) <= KS["fs"]
    assert run.events == [] and np.all(run["x1"] == 0.0) and np.all(run["v1"] == 0.0)
    assert np.max(np.abs(run.f - hold)) <= 1e-12 * KS["fs"]


def test_ramp_breaks_away_when_force_reaches_fs():
    """u = du t from rest breaks the mass away exactly at t = fs/du; afterwards Eq. 1 with f = fc."""
    p = {"m": 2.0, "b": 0.3, "fc": 3.0, "fs": 4.3}
    du = 1.7
    for h in (0.1, 0.013, 7.0):
        n = math.ceil(4.0 / h)
        t = np.arange(n) * h
        run = run_plant("FrictionMass", p, {"x": 0.0}, du * t, np.full(n, du), h)
        assert [e[1:] for e in run.events] == [(STUCK, SLIDING_FORWARD)]
        err = abs(run.event_times[0] - p["fs"] / du)
        assert err <= 1e-12
    print(f"\nramp break-away: |t - fs/du| = {err:.1e} s")
    # b = 0: after break-away at t_b, m v' = du t - fc, so v = (du (t^2 - t_b^2)/2 - fc (t - t_b))/m
    p0 = dict(p, b=0.0)
    n = 40
    t = np.arange(n) * 0.1
    run = run_plant("FrictionMass", p0, {}, du * t, np.full(n, du), 0.1)
    tb = p0["fs"] / du
    tt = run.t[run.t > tb]
    v_exact = (du * (tt**2 - tb**2) / 2 - p0["fc"] * (tt - tb)) / p0["m"]
    assert rel_err(run["v"][run.t > tb], v_exact) <= 1e-12


def _energy(run, p):
    return 0.5 * (p["m1"] * run["v1"] ** 2 + p["m2"] * run["v2"] ** 2 + p["k"] * (run["x2"] - run["x1"]) ** 2)


def test_frictionless_oscillator_conserves_energy_over_a_million_steps():
    """fc = fs = 0, c = 0: energy constant to 1e-12 relative over 10^6 steps; no events; theta constant."""
    p = dict(KS, c=0.0, fc=0.0, fs=0.0)
    n = 1_000_000
    v1 = 0.05
    v2 = -p["m1"] * v1 / p["m2"]  # zero total momentum
    run = run_plant("FloatingOscillator", p, {"x2": 1e-3, "v1": v1, "v2": v2}, np.zeros(n), np.zeros(n), 1e-3)
    E = _energy(run, p)
    drift = float(np.max(np.abs(E / E[0] - 1.0)))
    print(f"\nfrictionless oscillator, 1e6 steps: max relative energy error {drift:.1e}")
    assert drift <= 1e-12
    assert run.events == [] and np.all(run.f == 0.0)
    theta0 = p["m2"] * 1e-3 / (p["m1"] + p["m2"])
    assert np.max(np.abs(run["theta"] - theta0)) <= 1e-15 and np.max(np.abs(run["dtheta"])) <= 1e-17


def test_theta_follows_rigid_body_equation():
    """Kim & Singh Eq. 7: theta'' = (u - f)/(m1 + m2) and q'' + omega^2 q = -(u - f)/M, in closed form."""
    M = M1 + M2
    p = dict(KS, c=0.0)
    u = 400.0  # above fs; with m1/m2 > 0.2172 (Eq. 32) v1 stays positive: f = fc throughout
    n = 3000
    run = run_plant("FloatingOscillator", p, {}, np.full(n, u), np.zeros(n), 1e-3)
    assert [e[1:] for e in run.events] == [] and np.all(run.mode == SLIDING_FORWARD)
    t = run.t
    F = u - p["fc"]
    assert rel_err(run["theta"], F * t**2 / (2 * M)) <= 1e-12
    assert rel_err(run["dtheta"], F * t / M) <= 1e-12
    q_exact = -F / (M * OMEGA**2) * (1 - np.cos(OMEGA * t))
    assert rel_err(run["q"], q_exact) <= 1e-11
    assert rel_err(run["dq"], -F / (M * OMEGA) * np.sin(OMEGA * t)) <= 1e-11
    # and through stick/slip: M theta'' = m1 a1 + m2 a2 = u - f at every communication point
    ug = _grid_input("FloatingOscillator", 200, 1e-2)
    u0, du = zoh_on_grid(ug, 1e-2, 1e-3)
    run = run_plant("FloatingOscillator", KS, {}, u0, du, 1e-3)
    assert len(run.events) > 5
    lhs = KS["m1"] * run["a1"] + KS["m2"] * run["a2"]
    u_rows = np.concatenate([u0[:1], u0])  # the input over the step that ends at each point
    rhs = u_rows - run.f
    assert np.max(np.abs(lhs - rhs)) <= 1e-12 * np.max(np.abs(u0))


# ---------------------------------------------------------------------------------------------------------
# 3. an independent reference: scipy solve_ivp with event location, restarted per phase
# ---------------------------------------------------------------------------------------------------------


def _oscillator_reference(p, x0, u_pieces, h_piece, t_out):
    """Floating oscillator with stick/slip by solve_ivp (DOP853, rtol 1e-12), one call per phase.

    The decision rule is Kim & Singh Eq. 3-4: at rest, stuck if |u + k (x2 - x1) + c x2'| <= fs, else
    slide in its direction; slip -> rest where v1 crosses zero; stuck -> slip where |hold| crosses fs.
    Written independently of the core: physical coordinates, no modal decomposition, no closed forms.
    """
    m1, m2, k, c, fc, fs = (p[n] for n in ("m1", "m2", "k", "c", "fc", "fs"))
    b1 = p.get("b1", 0.0)  # viscous friction on mass 1
    y = np.array([x0.get("x1", 0.0), x0.get("v1", 0.0), x0.get("x2", 0.0), x0.get("v2", 0.0)])

    def hold(u, y):
        return u + k * (y[2] - y[0]) + c * y[3]

    def at_rest(u, y):
        H = hold(u, y)
        return 0 if abs(H) <= fs else int(np.sign(H))

    mode = int(np.sign(y[1])) if y[1] != 0 else at_rest(u_pieces[0], y)
    out = np.full((len(t_out), 4), np.nan)
    events = []
    t = 0.0
    for j, u in enumerate(u_pieces):
        t_end = (j + 1) * h_piece
        if mode == 0 or y[1] == 0.0:
            new = at_rest(u, y)
            if new != mode:
                events.append((t, mode, new))
            mode = new
        while t < t_end:
            if mode != 0:
                s = mode

                def rhs(_, z, s=s, u=u):
                    spring = k * (z[2] - z[0]) + c * (z[3] - z[1])
                    return [z[1], (u - s * fc - b1 * z[1] + spring) / m1, z[3], -spring / m2]

                # from rest with fs == fc the net force starts at ~0: let round-off not stop it at once
                margin = 1e-14 if y[1] == 0.0 else 0.0

                def stop(_, z, s=s, margin=margin):
                    return s * z[1] + margin

                stop.terminal, stop.direction = True, -1
                evs = [stop]
            else:
                x1 = y[0]

                def rhs(_, z, u=u, x1=x1):
                    return [0.0, 0.0, z[3], -(k * (z[2] - x1) + c * z[3]) / m2]

                def up(_, z, u=u):
                    return fs - hold(u, z)

                def down(_, z, u=u):
                    return fs + hold(u, z)

                up.terminal = down.terminal = True
                up.direction = down.direction = -1
                evs = [up, down]
            sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=1e-12, atol=1e-15, events=evs, dense_output=True)
            t_stop = sol.t[-1]
            sel = (t_out >= t - 1e-12) & (t_out <= t_stop + 1e-12)
            if sel.any():
                out[sel] = sol.sol(t_out[sel]).T
            y = sol.y[:, -1].copy()
            if sol.status == 1:  # an event
                if mode != 0:
                    y[1] = 0.0
                new = at_rest(u, y)
                if new == 0 and mode == 0:  # grazed the limit: the core's tie-break would keep it stuck
                    new = int(np.sign(hold(u, y)))
                events.append((t_stop, mode, new))
                mode = new
            t = t_stop
    return out, events


@pytest.mark.parametrize(
    "case,params",
    [
        ("Kim & Singh Table 1, light damper", KS),
        ("fs == fc", dict(KS, fs=KS["fc"])),
        ("over-damped spring", dict(KS, c=6.0 * math.sqrt(K_SPRING * M1 * M2 / (M1 + M2)))),
        ("no spring, damper only", dict(KS, k=0.0, c=50.0)),
        ("light mass 1 (m1/m2 < 0.2172, Eq. 32)", dict(KS, m1=10.0)),
        ("viscous friction on mass 1", dict(KS, b1=400.0)),
        ("viscous friction on mass 1 and a damper", dict(KS, b1=2500.0, c=300.0)),
    ],
)
def test_oscillator_against_solve_ivp_reference(case, params):
    """>= 20 stick/slip events; every state at every communication point agrees with solve_ivp to 1e-8."""
    h_piece, h, T = 1e-2, 2e-3, 2.5
    tg = np.arange(round(T / h_piece)) * h_piece
    ug = 150.0 * np.sin(2 * np.pi * 2.0 * tg) + 60.0 * np.sin(2 * np.pi * 7.3 * tg)
    x0 = {"x2": 2e-3}
    u0, du = zoh_on_grid(ug, h_piece, h)
    run = run_plant("FloatingOscillator", params, x0, u0, du, h)
    ref, ref_events = _oscillator_reference(params, x0, ug, h_piece, run.t)
    assert len(run.events) >= 20 and {e[1:] for e in run.events} >= {(1, 0), (0, 1), (-1, 0), (0, -1)}
    assert [e[1:] for e in run.events] == [e[1:] for e in ref_events]
    ev_err = float(np.max(np.abs(run.event_times - np.array([e[0] for e in ref_events]))))
    errs = {k: float(np.max(np.abs(run[k] - ref[:, j]))) for j, k in enumerate(("x1", "v1", "x2", "v2"))}
    print(f"\nvs solve_ivp, {case}: {len(run.events)} events, event times within {ev_err:.1e} s, states within", errs)
    assert ev_err <= 1e-8
    assert max(errs.values()) <= 1e-8


VISCOUS = dict(KS, b1=400.0)  # viscous friction on mass 1 beside the Coulomb friction [N s/m]


def test_viscous_mass_1_is_step_size_independent():
    """b1 > 0 (no modal decoupling): h = 1e-2, 1e-3, 1e-4 s give the same events and states to 1e-12."""
    h_grid, T = 1e-2, 2.0
    ug = _grid_input("FloatingOscillator", round(T / h_grid), h_grid)
    runs = {h: run_plant("FloatingOscillator", VISCOUS, {"x2": 1e-3}, *zoh_on_grid(ug, h_grid, h), h)
            for h in (1e-2, 1e-3, 1e-4)}
    ref = runs[1e-2]
    assert len(ref.events) >= 20
    for h in (1e-3, 1e-4):
        run, stride = runs[h], round(h_grid / h)
        assert [e[1:] for e in run.events] == [e[1:] for e in ref.events]
        ev_err = rel_err(run.event_times, ref.event_times)
        state_err = max(rel_err(run[k][::stride], ref[k]) for k in ("x1", "v1", "x2", "v2"))
        n_ev = len(run.events)
        print(f"\nb1 > 0, h={h:g}: {n_ev} events, event-time error {ev_err:.1e}, state error {state_err:.1e}")
        assert ev_err <= 1e-12
        assert state_err <= 1e-12


def test_viscous_mass_1_frictionless_matches_the_matrix_exponential():
    """fs = fc = 0, b1 > 0, a ramp input: the 4-state linear system solved by scipy's expm (independent)."""
    p = dict(KS, fc=0.0, fs=0.0, b1=700.0, c=40.0)
    m1, m2, k, c, b1 = p["m1"], p["m2"], p["k"], p["c"], p["b1"]
    # z = (x1, v1, x2, v2, u, u'): augmented with the input's level and slope
    A = np.zeros((6, 6))
    A[0, 1] = A[2, 3] = A[4, 5] = 1.0
    A[1, :5] = [-k / m1, -(b1 + c) / m1, k / m1, c / m1, 1.0 / m1]
    A[3, :4] = [k / m2, c / m2, -k / m2, -c / m2]
    h, n, u_rate = 1e-3, 1500, 300.0
    run = run_plant("FloatingOscillator", p, {"v1": 0.2, "x2": 2e-3}, u_rate * h * np.arange(n), np.full(n, u_rate), h)
    z0 = np.array([0.0, 0.2, 2e-3, 0.0, 0.0, u_rate])
    for i in (1, 10, 333, n):
        z = expm(A * (i * h)) @ z0
        for j, name in enumerate(("x1", "v1", "x2", "v2")):
            assert abs(run[name][i] - z[j]) <= 1e-12 * (1.0 + abs(z[j])), (i, name, run[name][i], z[j])
    assert run.events == []


def test_mass_against_solve_ivp_reference():
    """FrictionMass with viscous damping (b > 0) under a held sinusoid vs solve_ivp with event location."""
    m, b, fc, fs = (MASS[n] for n in ("m", "b", "fc", "fs"))
    h = 1e-2
    ug = _grid_input("FrictionMass", 400, h)
    run = run_plant("FrictionMass", MASS, {"v": 0.5}, ug, np.zeros_like(ug), h)
    y, mode, t, events = np.array([0.0, 0.5]), SLIDING_FORWARD, 0.0, []
    x_ref = np.full(run.t.size, np.nan)
    x_ref[0] = 0.0
    for j, u in enumerate(ug):
        t_end = (j + 1) * h
        if mode == STUCK:
            new = STUCK if abs(u) <= fs else int(np.sign(u))
            if new != mode:
                events.append((t, mode, new))
            mode = new
        while t < t_end:
            if mode == STUCK:
                t = t_end  # nothing moves; the input is constant on the piece
                break
            margin = 1e-14 if y[1] == 0.0 else 0.0

            def stop(_, z, s=mode, margin=margin):
                return s * z[1] + margin

            stop.terminal, stop.direction = True, -1
            sol = solve_ivp(
                lambda _, z, s=mode, u=u: [z[1], (u - b * z[1] - s * fc) / m],
                (t, t_end),
                y,
                method="DOP853",
                rtol=1e-12,
                atol=1e-15,
                events=[stop],
            )
            y, t = sol.y[:, -1].copy(), sol.t[-1]
            if sol.status == 1:
                y[1] = 0.0
                new = STUCK if abs(u) <= fs else int(np.sign(u))
                events.append((t, mode, new))
                mode = new
        x_ref[j + 1] = y[0]
    assert len(run.events) >= 8 and [e[1:] for e in run.events] == [e[1:] for e in events]
    ev_err = float(np.max(np.abs(run.event_times - [e[0] for e in events])))
    x_err = float(np.max(np.abs(run["x"] - x_ref)))
    print(f"\nmass vs solve_ivp: {len(events)} events within {ev_err:.1e} s, positions within {x_err:.1e} m")
    assert ev_err <= 1e-8 and x_err <= 1e-8


# ---------------------------------------------------------------------------------------------------------
# 4. invalid parameters
# ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "plant,name,value,expected",
    [
        ("FrictionMass", "m", 0.0, "parameter m = 0 is out of range: must be > 0 (kg)"),
        ("FrictionMass", "m", -1.0, "parameter m = -1 is out of range: must be > 0 (kg)"),
        ("FrictionMass", "b", -0.5, "parameter b = -0.5 is out of range: must be >= 0 (N s/m)"),
        ("FrictionMass", "fc", -2.0, "parameter fc = -2 is out of range: must be >= 0 (N)"),
        ("FrictionMass", "fs", 0.5, "parameter fs = 0.5 is out of range: must be >= fc = 1 (N)"),
        ("FrictionMass", "m", math.nan, "parameter m = nan is out of range: must be finite and > 0 (kg)"),
        ("FrictionMass", "fs", math.inf, "parameter fs = inf is out of range: must be finite and >= 0 (N)"),
        ("FrictionMass", "b", -math.inf, "parameter b = -inf is out of range: must be finite and >= 0 (N s/m)"),
        ("FloatingOscillator", "m1", 0.0, "parameter m1 = 0 is out of range: must be > 0 (kg)"),
        ("FloatingOscillator", "m2", -3.0, "parameter m2 = -3 is out of range: must be > 0 (kg)"),
        ("FloatingOscillator", "k", -1.0, "parameter k = -1 is out of range: must be >= 0 (N/m)"),
        ("FloatingOscillator", "c", -0.1, "parameter c = -0.1 is out of range: must be >= 0 (N s/m)"),
        ("FloatingOscillator", "fc", -111.0, "parameter fc = -111 is out of range: must be >= 0 (N)"),
        ("FloatingOscillator", "fs", 100.0, "parameter fs = 100 is out of range: must be >= fc = 111 (N)"),
        ("FloatingOscillator", "k", math.nan, "parameter k = nan is out of range: must be finite and >= 0 (N/m)"),
        ("FloatingOscillator", "m2", math.inf, "parameter m2 = inf is out of range: must be finite and > 0 (kg)"),
        ("FloatingOscillator", "b1", -2.0, "parameter b1 = -2 is out of range: must be >= 0 (N s/m)"),
        ("FloatingOscillator", "b1", math.nan, "parameter b1 = nan is out of range: must be finite and >= 0 (N s/m)"),
    ],
)
def test_bad_parameters_are_rejected_with_a_message(plant, name, value, expected):
    ffi, lib = core()
    good = MASS if plant == "FrictionMass" else KS
    ptype, check = {
        "FrictionMass": ("FrictionMassParams *", lib.frmass_check_params),
        "FloatingOscillator": ("FloatingOscillatorParams *", lib.fosc_check_params),
    }[plant]
    msg = ffi.new("char[200]")
    assert check(ffi.new(ptype, good), msg, 200) == 0 and ffi.string(msg) == b""
    assert check(ffi.new(ptype, dict(good, **{name: value})), msg, 200) != 0
    assert ffi.string(msg).decode() == expected
    # a short buffer is truncated, never overrun; NULL is allowed
    small = ffi.new("char[12]")
    assert check(ffi.new(ptype, dict(good, **{name: value})), small, 12) != 0
    assert ffi.string(small).decode() == expected[:11]
    assert check(ffi.new(ptype, dict(good, **{name: value})), ffi.NULL, 0) != 0
    with pytest.raises(ValueError, match=f"parameter {name} ="):
        run_plant(plant, dict(good, **{name: value}), {}, np.zeros(1), np.zeros(1), 0.1)


def test_bad_step_inputs_are_rejected():
    ffi, lib = core()
    p = ffi.new("FrictionMassParams *", MASS)
    s = ffi.new("FrictionMassState *")
    lib.frmass_init(s, p, 0.0, 0.0, 0.0, 0.0)
    for args in [(0.0, 0.0, 0.0, 0.0), (0.0, -1.0, 0.0, 0.0), (0.0, 0.1, math.nan, 0.0), (0.0, 0.1, 0.0, math.inf)]:
        assert lib.frmass_step(s, p, *args) == lib.FR_ERR_INPUT
    assert s.t == 0.0 and s.x == 0.0
    po = ffi.new("FloatingOscillatorParams *", KS)
    so = ffi.new("FloatingOscillatorState *")
    lib.fosc_init(so, po, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert lib.fosc_step(so, po, math.nan, 0.1, 0.0, 0.0) == lib.FR_ERR_INPUT
    assert lib.fosc_step(so, po, 0.0, 0.1, 0.0, 0.0) == lib.FR_OK


# ---------------------------------------------------------------------------------------------------------
# 5. affine inputs (du != 0) and many events in one step
# ---------------------------------------------------------------------------------------------------------


def test_ramp_input_stop_and_reversal_in_closed_form():
    """b = 0, sliding at v0 under u = -3 t: v = v0 - (fc t + 1.5 t^2)/m = 0, then |u| > fs: reversal."""
    p = {"m": 1.0, "b": 0.0, "fc": 1.0, "fs": 1.5}
    v0, du = 2.0, -3.0
    t_stop = (-p["fc"] + math.sqrt(p["fc"] ** 2 + 2 * (-du) * v0)) / (-du)
    x_stop = v0 * t_stop - p["fc"] * t_stop**2 / 2 + du * t_stop**3 / 6
    for h in (0.1, 0.25, 3.0):
        n = math.ceil(1.2 / h)
        t = np.arange(n) * h
        run = run_plant("FrictionMass", p, {"v": v0}, du * t, np.full(n, du), h)
        assert [e[1:] for e in run.events] == [(SLIDING_FORWARD, SLIDING_BACKWARD)]
        assert abs(run.event_times[0] - t_stop) <= 1e-12
        # after the reversal: v = (du (t^2 - ts^2)/2 + fc (t - ts))/m, x = x_stop + integral
        te = run.t[-1] - t_stop
        v_end = (du * (run.t[-1] ** 2 - t_stop**2) / 2 + p["fc"] * te) / p["m"]
        x_end = x_stop + (du * ((run.t[-1] ** 3 - t_stop**3) / 6 - t_stop**2 * te / 2) + p["fc"] * te**2 / 2) / p["m"]
        assert abs(run["v"][-1] - v_end) <= 1e-12 and abs(run["x"][-1] - x_end) <= 1e-12


@pytest.mark.parametrize("plant,params,initial", [("FrictionMass", MASS, {}), ("FloatingOscillator", KS, {"x2": 1e-3})])
def test_first_order_hold_input_is_step_size_independent(plant, params, initial):
    """Input linear between the points of a 0.05 s grid (du != 0), stepped at 0.05, 0.005, 0.0005 s."""
    h_grid, T = 0.05, 4.0
    tg = np.arange(round(T / h_grid) + 1) * h_grid
    ug = _grid_input(plant, len(tg), h_grid)
    runs = {}
    for h in (0.05, 0.005, 0.0005):
        r = round(h_grid / h)
        t = np.arange(round(T / h)) * h
        u0 = np.interp(t, tg, ug)
        du = np.repeat(np.diff(ug) / h_grid, r)
        runs[h] = run_plant(plant, params, initial, u0, du, h)
    ref = runs[0.0005]
    assert len(ref.events) >= 6
    for h in (0.05, 0.005):
        run = runs[h]
        stride = round(h / 0.0005)
        assert [e[1:] for e in run.events] == [e[1:] for e in ref.events]
        ev_err = rel_err(run.event_times, ref.event_times)
        st_err = max(rel_err(run[k], ref[k][::stride]) for k in ref.states)
        print(f"\n{plant} FOH h={h}: {len(run.events)} events, event-time error {ev_err:.1e}, state error {st_err:.1e}")
        assert ev_err <= 1e-10 and st_err <= 1e-10


def test_many_events_within_one_large_step():
    """Mass 2 released far from mass 1 (u = 0): a long stick-slip sequence, all inside one 3 s step."""
    x0 = {"x2": 2e-2}
    p = dict(KS, c=2.0)
    big = run_plant("FloatingOscillator", p, x0, np.zeros(1), np.zeros(1), 3.0)
    fine = run_plant("FloatingOscillator", p, x0, np.zeros(3000), np.zeros(3000), 1e-3)
    assert len(big.events) >= 15
    assert [e[1:] for e in big.events] == [e[1:] for e in fine.events]
    ev_err = rel_err(big.event_times, fine.event_times)
    st_err = max(rel_err(big[k][-1], fine[k][-1], scale=np.max(np.abs(fine[k]))) for k in fine.states)
    print(f"\none 3 s step: {len(big.events)} events, event-time error {ev_err:.1e}, final-state error {st_err:.1e}")
    assert ev_err <= 1e-10 and st_err <= 1e-10
    assert big.mode[-1] == STUCK  # the energy is gone; the holding force is finally within fs
    # and with a ramp on top (du != 0) inside one step
    ramp = run_plant("FloatingOscillator", p, x0, np.zeros(1), np.full(1, 40.0), 3.0)
    fine = run_plant("FloatingOscillator", p, x0, np.arange(3000) * 1e-3 * 40.0, np.full(3000, 40.0), 1e-3)
    assert len(ramp.events) >= 25
    assert [e[1:] for e in ramp.events] == [e[1:] for e in fine.events]
    assert rel_err(ramp.event_times, fine.event_times) <= 1e-10


def test_exact_limits_and_ties_do_not_chatter():
    """|hold| == fs exactly stays stuck (Eq. 3 is <=); fs == fc break-away on a step boundary slides off."""
    for p in ({"m": 1.0, "b": 0.0, "fc": 1.0, "fs": 1.5}, {"m": 1.0, "b": 0.0, "fc": 1.5, "fs": 1.5}):
        run = run_plant("FrictionMass", p, {}, np.full(100, 1.5), np.zeros(100), 0.01)
        assert run.events == [] and np.all(run["x"] == 0.0) and np.all(run.f == 1.5)
    run = run_plant("FloatingOscillator", KS, {}, np.full(100, KS["fs"]), np.zeros(100), 0.01)
    assert run.events == [] and np.all(run["x1"] == 0.0)
    # ramp u = t reaches fs == fc = 1.5 exactly at the end of the third 0.5 s step
    p = {"m": 1.0, "b": 0.0, "fc": 1.5, "fs": 1.5}
    run = run_plant("FrictionMass", p, {}, np.arange(10) * 0.5, np.ones(10), 0.5)
    assert [e[1:] for e in run.events] == [(STUCK, SLIDING_FORWARD)] and abs(run.event_times[0] - 1.5) <= 1e-12
    tt = run.t[run.t > 1.5]
    assert rel_err(run["v"][run.t > 1.5], (tt - 1.5) ** 2 / 2) <= 1e-12  # m v' = t - fc from zero
    # the oscillator with fs == fc, stepped finely and coarsely
    runs = [
        run_plant("FloatingOscillator", dict(KS, fs=KS["fc"]), {"x2": 1e-3}, *zoh_on_grid(ug, 1e-2, h), h)
        for ug in [_grid_input("FloatingOscillator", 200, 1e-2)]
        for h in (1e-2, 1e-4)
    ]
    assert len(runs[0].events) > 20 and [e[1:] for e in runs[0].events] == [e[1:] for e in runs[1].events]
    assert rel_err(runs[0].event_times, runs[1].event_times) <= 1e-10


def test_frictionless_plants_have_no_events():
    run = run_plant("FrictionMass", {"m": 2.0, "b": 0.1, "fc": 0.0, "fs": 0.0}, {}, np.sin(np.arange(500)), 0, 0.1)
    assert run.events == [] and np.all(run.mode == SLIDING_FORWARD) and np.all(run.f == 0.0)
    assert np.any(run["v"] < 0) and np.any(run["v"] > 0)


def test_too_many_events_in_one_step_is_an_error():
    """Nearly frictionless ringing: 16 reversals per second; a 1000 s step hits the cap of 10000 events."""
    ffi, lib = core()
    p = ffi.new("FloatingOscillatorParams *", dict(KS, c=0.0, fc=1e-3, fs=1e-3))
    s = ffi.new("FloatingOscillatorState *")
    lib.fosc_init(s, p, 0.0, 0.0, 0.0, 1e-3, 0.0, 0.0)
    at_init = s.events  # 1: the spring force k x2 = 111 N > fs breaks mass 1 away at t = 0
    assert at_init == 1 and s.t_last_event == 0.0
    assert lib.fosc_step(s, p, 0.0, 1000.0, 0.0, 0.0) == lib.FR_ERR_TOO_MANY_EVENTS
    assert s.events - at_init == lib.FR_MAX_EVENTS_PER_STEP and s.t == s.t_last_event < 1000.0
    assert lib.fosc_step(s, p, s.t, 1.0, 0.0, 0.0) == lib.FR_OK  # and it can go on from there


def test_stiff_viscous_friction_step_is_bounded():
    """b1 = 9e15 N s/m (fuzzer case): a step over the sample budget is refused, one just under it completes."""
    ffi, lib = core()
    p = ffi.new("FloatingOscillatorParams *", dict(KS, c=0.0, b1=9e15))
    s = ffi.new("FloatingOscillatorState *")
    lib.fosc_init(s, p, 0.0, 0.0, 20.0, 0.0, 0.0, 500.0)
    budget = lib.FOSC_MAX_SAMPLES_PER_STEP_VISCOUS * s.consts.dt_w
    assert lib.fosc_step(s, p, 0.0, 1e-3, 500.0, 0.0) == lib.FR_ERR_STEP_TOO_LONG
    for i in range(4):  # the force flips every step: the mass reverses, one event per step
        assert lib.fosc_step(s, p, s.t, 0.9 * budget, 1e18 if i % 2 == 0 else -1e18, 0.0) == lib.FR_OK
    assert s.events >= 3


def test_event_callback_and_counters():
    """on_event is called at every mode change with (t, old, new); events/t_last_event follow."""
    ffi, lib = core()
    p = ffi.new("FrictionMassParams *", {"m": 1.0, "b": 0.0, "fc": 1.0, "fs": 1.0})  # fs == fc (Budai)
    s = ffi.new("FrictionMassState *")
    lib.frmass_init(s, p, 0.0, 0.0, 1.0, 0.0)
    assert s.mode == SLIDING_FORWARD and s.events == 0 and math.isnan(s.t_last_event)
    seen = []
    cb = ffi.callback("FrEventFn", lambda ctx, t, old, new: seen.append((t, old, new)))
    s.on_event = cb
    assert lib.frmass_step(s, p, 0.0, 2.0, 0.0, 0.0) == 0
    assert [e[1:] for e in seen] == [(SLIDING_FORWARD, STUCK)] and s.events == 1
    assert abs(seen[0][0] - 1.0) <= 1e-15 and s.t_last_event == seen[0][0]
    # fs == fc with a ramp: stuck until u = fs, then slides off from zero acceleration without chatter
    assert lib.frmass_step(s, p, 2.0, 2.0, 0.0, 1.0) == 0
    assert [e[1:] for e in seen] == [(SLIDING_FORWARD, STUCK), (STUCK, SLIDING_FORWARD)]
    assert abs(seen[1][0] - 3.0) <= 1e-12 and s.v > 0 and abs(s.v - 0.5) <= 1e-12  # v = (t - 3)^2 / 2


# ---------------------------------------------------------------------------------------------------------
# cost of a step (printed, not asserted)
# ---------------------------------------------------------------------------------------------------------

BENCH_C = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "friction_mass.h"
#include "floating_oscillator.h"
static double now(void) {
    struct timespec t; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); return t.tv_sec + 1e-9 * t.tv_nsec;
}
int main(void) {
    const long n = 500000; volatile double jitter = 0.0; double t0; long i; /* t_start = the state's time */
    FrictionMassParams mp = {1.0, 0.1, 1.0, 1.5}; FrictionMassState ms;
    FloatingOscillatorParams op = {80.0, 100.0, %(k)r, 20.0, 111.0, 137.0, 0.0}; FloatingOscillatorState os;
    frmass_init(&ms, &mp, 0, 0, 1, 5); t0 = now();
    for (i = 0; i < n; ++i) frmass_step(&ms, &mp, ms.t, 1e-3, 5.0 + jitter, 0.0);
    printf("frmass_step sliding, same input:      %%6.1f ns\n", (now() - t0) / n * 1e9);
    frmass_init(&ms, &mp, 0, 0, 1, 5); t0 = now();
    for (i = 0; i < n; ++i) frmass_step(&ms, &mp, ms.t, 1e-3, 5.0 + (i & 1) * 1e-3 + jitter, 0.0);
    printf("frmass_step sliding, new input:       %%6.1f ns\n", (now() - t0) / n * 1e9);
    frmass_init(&ms, &mp, 0, 0, 0, 0.5); t0 = now();
    for (i = 0; i < n; ++i) frmass_step(&ms, &mp, ms.t, 1e-3, 0.5 + (i & 1) * 1e-3 + jitter, 0.0);
    printf("frmass_step stuck, new input:         %%6.1f ns\n", (now() - t0) / n * 1e9);
    fosc_init(&os, &op, 0, 0, 0, 0, 0, 400); t0 = now();
    for (i = 0; i < n; ++i) fosc_step(&os, &op, os.t, 1e-3, 400.0 + jitter, 0.0);
    printf("fosc_step sliding, same input:        %%6.1f ns\n", (now() - t0) / n * 1e9);
    fosc_init(&os, &op, 0, 0, 0, 0, 0, 400); t0 = now();
    for (i = 0; i < n; ++i) fosc_step(&os, &op, os.t, 1e-3, 400.0 + (i & 1) + jitter, 0.0);
    printf("fosc_step sliding, new input:         %%6.1f ns\n", (now() - t0) / n * 1e9);
    fosc_init(&os, &op, 0, 0, 0, 1e-4, 0, 0); t0 = now();
    for (i = 0; i < n; ++i) fosc_step(&os, &op, os.t, 1e-3, (i & 1) + jitter, 0.0);
    printf("fosc_step stuck (mass 2 ringing):     %%6.1f ns\n", (now() - t0) / n * 1e9);
    printf("(events: %%ld %%ld)\n", ms.events, os.events);
    return 0;
}
"""


def test_step_cost_is_reported(tmp_path):
    """Measures CPU ns per step without events (compiled C loop, -O2); prints, does not assert the timing."""
    src = tmp_path / "bench.c"
    src.write_text(BENCH_C % {"k": K_SPRING})
    exe = tmp_path / "bench"
    sources = sorted(str(p) for p in FRICTION_DIR.glob("*.c"))
    cmd = ["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", f"-I{FRICTION_DIR}"]
    subprocess.run([*cmd, str(src), *sources, "-o", str(exe), "-lm"], check=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    print("\n" + out)
    assert "(events: 0 0)" in out


def test_backend_protocol_shape():
    """CoreBackend returns one row per communication point and the events collected by the callback."""
    run = CoreBackend().run("FrictionMass", MASS, {"v": 1.0}, np.zeros(5), np.zeros(5), 0.5)
    assert run.t.shape == (6,) and run["x"].shape == (6,) and run.mode.shape == (6,)
    assert np.allclose(run.t, np.arange(6) * 0.5, rtol=0, atol=1e-15)
    assert [e[1:] for e in run.events] == [(SLIDING_FORWARD, STUCK)]
