"""The PulseSequencer's controller core without FMI (src_c/control/sequencer.h, pulse_move.h), in closed loop with
the friction core (src_c/friction/floating_oscillator.h) through cffi.

Expected values are independent of the code under test: the plant's own Coulomb friction (what adapt_fc must
estimate), the target (rest at d with no residual vibration, as the exact stick/slip plant reports it), and the
independent Python design (``frictionfmu.analytic.kim_singh``: the direct formulation, every root of Eq. 16 in
its window) for what the search must find and refuse.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import pytest
from ccore import load_headers
from frictionfmu.analytic import kim_singh as ks

TABLE1 = {"m1": 80.0, "m2": 100.0, "k": 111111.11111111111, "c": 0.0, "fc": 111.0, "fs": 137.0}
U_MAX = 1000.0
FIG7_T = (0.04, 0.08, 0.12)
MU = TABLE1["m1"] * TABLE1["m2"] / (TABLE1["m1"] + TABLE1["m2"])


@pytest.fixture(scope="module")
def core():
    """(ffi, lib) with the declarations of the real headers (ccore.header_cdef)."""
    return load_headers("sequencer.h", "floating_oscillator.h")


@dataclass
class Loop:
    """Result of a closed-loop run: the sequencer's final state, the plant's, and the messages."""

    seq: object
    plant: object
    messages: list[tuple[int, str]]
    started: bool


def closed_loop(core, model: dict, true: dict, move: dict, *, d: float, successive: bool = False,
                adapt_fc: bool = False, max_moves: int = 1, tol: float = 0.0, h: float = 1e-3,
                t_end: float = 2.0, x2_0: float = 0.0, v2_0: float = 0.0) -> Loop:
    """The sequencer core drives the friction core, sampled and held at step h (switch times on the grid)."""
    ffi, lib = core
    plant = ffi.new("PulsePlant *", {"osc": model, "u_max": U_MAX})
    s = ffi.new("SequencerSettings *")
    for key, value in move.items():
        setattr(s.move, key, value)
    s.d, s.successive, s.adapt_fc, s.max_moves, s.tol = d, successive, adapt_fc, max_moves, tol
    q = ffi.new("Sequencer *")
    po = ffi.new("FloatingOscillatorParams *", true)
    st = ffi.new("FloatingOscillatorState *")
    lib.fosc_init(st, po, 0.0, 0.0, 0.0, x2_0, v2_0, 0.0)
    messages: list[tuple[int, str]] = []

    @ffi.callback("SeqLogFn")
    def log(ctx, level, text):
        messages.append((int(level), ffi.string(text).decode()))

    def measured():
        return ffi.new("MeasuredState *", {"x1": st.x1, "v1": st.v1, "x2": st.x2, "v2": st.v2})

    if lib.seq_start(q, plant, s, 0.0, measured(), log, ffi.NULL) != 0:
        return Loop(q, st, messages, False)
    for i in range(round(t_end / h)):
        t = i * h
        lib.seq_update(q, s, t, measured(), log, ffi.NULL)
        assert lib.fosc_step(st, po, t, h, lib.seq_input(q, t), 0.0) == lib.FR_OK
    return Loop(q, st, messages, True)


def three_pulse(T=FIG7_T, cond_max=1e8) -> dict:
    return {"profile": 0, "T": [*T, 0.0], "cond_max": cond_max}


def with_omega(plant: dict, omega: float) -> dict:
    return dict(plant, k=omega * omega * MU)


def py_plant(plant: dict) -> ks.FloatingOscillator:
    return ks.FloatingOscillator(plant["m1"], plant["m2"], plant["k"], plant["fc"], plant["fs"], U_MAX)


# --------------------------------------------------------------------------------------------------
# adaptation and successive application
# --------------------------------------------------------------------------------------------------
def test_adapt_fc_estimates_the_plants_coulomb_friction_and_the_next_move_lands(core):
    """Model fc 10% low: move 1 overshoots; the coast's momentum rate gives the plant's fc = 111 N (to round-off),
    and move 2, designed with it from the measured (vibrating) state, lands both masses on the target."""
    model = dict(TABLE1, fc=99.9)
    r = closed_loop(core, model, TABLE1, three_pulse((0.1, 0.2, 0.3)), d=0.1, successive=True, adapt_fc=True,
                    max_moves=10, tol=1e-9, t_end=2.5)
    q, st = r.seq, r.plant
    adapted = [m for lv, m in r.messages if m.startswith("adapt_fc: fc =")]
    print(f"\nfc_est = {q.plant.osc.fc!r} N after {q.moves} moves; x1 - target = {st.x1 - q.target:.3e} m, "
          f"x2 - target = {st.x2 - q.target:.3e} m; {adapted}")
    assert abs(q.plant.osc.fc - TABLE1["fc"]) <= 1e-9 * TABLE1["fc"]
    assert len(adapted) == 1 and q.moves == 2 and q.done
    assert abs(st.x1 - q.target) <= 1e-9 and abs(st.x2 - q.target) <= 1e-9 and st.v1 == 0.0


def test_without_adaptation_the_estimate_stays_the_models(core):
    model = dict(TABLE1, fc=99.9)
    r = closed_loop(core, model, TABLE1, three_pulse((0.1, 0.2, 0.3)), d=0.1, successive=True, max_moves=3,
                    tol=1e-9, t_end=2.5)
    assert r.seq.plant.osc.fc == 99.9 and not any("adapt_fc" in m for _, m in r.messages)


# --------------------------------------------------------------------------------------------------
# one procedure for every move: the first move searches past the paper's iteration (Fig. 7 band)
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("omega", [76.0, 77.0, 78.0, 79.0, 80.0, 81.0])
def test_first_move_in_the_fig7_band_lands_where_a_feasible_design_exists(core, omega):
    """Where the independent Python formulation has a feasible design the first move is accepted and lands both
    masses at d to 1e-9 m on the exact plant; otherwise it is refused naming the binding constraint."""
    plant = with_omega(TABLE1, omega)
    feasible = [x for x in ks.three_pulse_designs(py_plant(plant), 0.1, FIG7_T) if ks.pulse_bounds(x).feasible]
    r = closed_loop(core, plant, plant, three_pulse(), d=0.1, t_end=1.4)
    print(f"\nomega = {omega}: Python feasible Tf = {[round(x.Tf, 6) for x in feasible]}; "
          + (f"FMU core Tf = {r.seq.move.pd.Tf:.6f} s, x1 - d = {r.plant.x1 - 0.1:.2e} m" if r.started
             else f"refused: {r.messages[-1][1][:160]}"))
    assert r.started == bool(feasible)
    if feasible:
        assert r.seq.move.pd.Tf == pytest.approx(feasible[0].Tf, rel=1e-9)  # least Tf, as the Python least Tc
        assert abs(r.plant.x1 - 0.1) <= 1e-9 and abs(r.plant.x2 - 0.1) <= 1e-9 and r.plant.v1 == 0.0
    else:
        assert "(binding constraint: " in r.messages[-1][1]


# --------------------------------------------------------------------------------------------------
# the search window: the scan cannot miss a feasible design wider than its spacing
# --------------------------------------------------------------------------------------------------
def test_scan_finds_every_feasible_design_isolated_by_more_than_its_spacing(core):
    """The scan brackets sign changes of the residual R(Tc) on a grid of spacing h = min(2 pi/(16 omega),
    Tc_max/64) (after 48 geometric points near 0): a root farther than h from its neighbours always sits in a cell
    of its own and is found. Over the Fig. 7 grid (20-100 rad/s) and three displacements, wherever the
    independent Python formulation (its own, finer-near-0 grid and Brent polishing) has a feasible design isolated
    by more than h, the scan returns a feasible design whose Tc is no larger than the least such one."""
    ffi, lib = core
    opt = ffi.new("PulseIterOptions *")
    opt[0] = lib.pulse_default_options()
    opt.method = lib.PD_ITER_SCAN
    checked = 0
    for d in (0.02, 0.1, 0.2):
        for omega in np.linspace(20.0, 100.0, 81):
            plant = with_omega(TABLE1, float(omega))
            designs = ks.three_pulse_designs(py_plant(plant), d, FIG7_T)
            h = 2.0 * math.pi / (16.0 * omega)
            tcs = [x.Tc for x in designs]
            isolated = [x for i, x in enumerate(designs) if ks.pulse_bounds(x).feasible
                        and (i == 0 or x.Tc - tcs[i - 1] > h) and (i == len(tcs) - 1 or tcs[i + 1] - x.Tc > h)]
            p = ffi.new("PulsePlant *", {"osc": plant, "u_max": U_MAX})
            out = ffi.new("PulseDesign *")
            st = lib.pulse_design_three_from(p, d, *FIG7_T, 1e8, ffi.NULL, opt, out)
            if isolated:
                checked += 1
                assert st == lib.PD_OK, (d, omega, ffi.string(out.message).decode())
                assert out.Tc <= isolated[0].Tc * (1.0 + 1e-9), (d, omega, out.Tc, isolated[0].Tc)
                assert any(abs(out.Tc - t) <= 1e-9 * t for t in tcs), (d, omega, out.Tc)  # a root Python finds
    print(f"\n{checked} (d, omega) with an isolated feasible design: the scan found one no later, every time")
    assert checked >= 120  # of 243 (d, omega) points; the rest have no feasible design, or only close pairs


# --------------------------------------------------------------------------------------------------
# refusals name the binding constraint
# --------------------------------------------------------------------------------------------------
def _move(core, plant: dict, d: float, x0=None, n_scales: int = 1, move: dict | None = None):
    ffi, lib = core
    p = ffi.new("PulsePlant *", {"osc": plant, "u_max": U_MAX})
    s = ffi.new("MoveSettings *")
    for key, value in (move or three_pulse()).items():
        setattr(s, key, value)
    m = ffi.new("Move *")
    x = ffi.NULL if x0 is None else ffi.new("double[4]", list(x0))
    st = lib.move_design(p, s, d, x, n_scales, m)
    return st, m, ffi.string(lib.move_constraint_name(m.binding)).decode(), ffi.string(m.message).decode()


@pytest.mark.parametrize(("d", "binding", "why"), [
    (0.5, "u_max", "Eq. 27: |u|"),  # above d_max = 0.278 m (Fig. 6): the input saturates
    (0.001, "v1 > 0", "Eq. 28-41"),  # below d_min = 0.0038 m: mass 1 stops before Tf
])
def test_refusal_names_the_binding_constraint_and_its_numbers(core, d, binding, why):
    st, _m, name, msg = _move(core, TABLE1, d)
    bounds = ks.pulse_bounds(ks.design_three_pulse(py_plant(TABLE1), d, FIG7_T))
    print(f"\nd = {d} m: {name}: {msg[:200]}; Python: {bounds.violations}")
    assert st != 0 and name == binding and why in msg and not bounds.feasible


def test_conditioning_is_named_at_the_eq43_singularity(core):
    plant = with_omega(TABLE1, 2.0 * math.pi / 0.08)
    st, _m, name, msg = _move(core, plant, 0.1)
    assert st != 0 and name == "conditioning" and "Eq. 43" in msg


def test_mass_ratio_is_named_below_the_eq32_bound(core):
    """m1/m2 = 0.1 < 0.2172 = -min sin(x)/x (Eq. 32, computed independently in Python): the coast velocity
    fc g(Tf - t)/M cannot stay positive, so a v1 refusal names the mass ratio; above the bound it names v1 > 0."""
    low = dict(TABLE1, m1=10.0, k=2500.0 * 10.0 * 100.0 / 110.0)  # omega = 50 rad/s
    st, _m, name, msg = _move(core, low, 0.1)
    assert 10.0 / 100.0 < ks.mass_ratio_bound() and not ks.pulse_bounds(
        ks.design_three_pulse(py_plant(low), 0.1, FIG7_T)).mass_ratio_ok
    assert st != 0 and name == "mass ratio" and "Eq. 28-41" in msg
    st, _m, name, msg = _move(core, TABLE1, 0.001)  # m1/m2 = 0.8
    assert name == "v1 > 0"


def test_vibration_bound_is_named_before_any_search(core):
    ws = math.sqrt(TABLE1["k"] / TABLE1["m2"])
    psi, v2 = 1e-3, 0.02
    st, m, name, msg = _move(core, TABLE1, 0.5 * math.hypot(psi, v2 / ws), x0=(0.0, 0.0, psi, v2), n_scales=16)
    assert st != 0 and name == "vibration bound" and m.candidates == 0 and "necessary condition" in msg


def test_bad_input_is_not_searched_past(core):
    _st, _m, name, msg = _move(core, dict(TABLE1, c=1.0), 0.1, n_scales=16)
    assert name == "bad input" and "c = 1" in msg


def test_alternatives_are_listed_and_the_least_tf_kept(core):
    """A successive move from a vibrating state over 16 switch-time scales: several distinct feasible designs;
    the kept one has the least Tf of all listed."""
    st, m, _name, msg = _move(core, TABLE1, 0.02, x0=(0.0, 0.0, 2e-4, 0.0), n_scales=16,
                             move=three_pulse((0.1, 0.2, 0.3)))
    alts = [float(x) for x in re.findall(r"Tf = ([0-9.e+-]+) s", core[0].string(m.alternatives).decode())]
    print(f"\nkept {msg}; {m.candidates} designs; alternatives Tf = {alts}")
    assert st == 0 and m.candidates >= 2 and len(alts) == m.candidates - 1
    assert all(m.pd.Tf < t for t in alts)


# --------------------------------------------------------------------------------------------------
# the stiction-aware profile (Sec. 7) from a measured state with mass 2 vibrating
# --------------------------------------------------------------------------------------------------
SEC8_T = (0.005, 0.01, 0.09, 0.1)  # scenarios/kim_singh_2005/sec8_d1mm.toml


@pytest.mark.parametrize(("psi", "v2"), [(1e-5, 1e-3), (4e-5, 0.0), (-4e-5, 0.0), (0.0, 1e-4)])
def test_stiction_move_from_a_vibrating_state_lands_and_tests_eq44_on_that_state(core, psi, v2):
    """stiction_design_from: mass 1 stuck, mass 2 at x2 - x1 = psi with velocity v2. Played on the exact plant
    started in that state, both masses come to rest at d = 1 mm within 1e-9 m; mass 1 stays stuck on
    [tau, T3]; and the Eq. 44 spring force the design reports is the one the plant shows there (its sampled
    extremes of k (x2 - x1)), not the rest design's."""
    ffi, lib = core
    d, h = 0.001, 1e-4
    p = ffi.new("PulsePlant *", {"osc": TABLE1, "u_max": U_MAX})
    out, rest = ffi.new("StictionDesign *"), ffi.new("StictionDesign *")
    x0 = ffi.new("double[4]", [0.0, 0.0, psi, v2])
    assert lib.stiction_design_from(p, d, *SEC8_T, 0.0, lib.SC_NONE, 0.0, x0, out) == lib.SD_OK, \
        ffi.string(out.message).decode()
    assert lib.stiction_design(p, d, *SEC8_T, 0.0, lib.SC_NONE, 0.0, rest) == lib.SD_OK
    po = ffi.new("FloatingOscillatorParams *", TABLE1)
    st = ffi.new("FloatingOscillatorState *")
    lib.fosc_init(st, po, 0.0, 0.0, 0.0, psi, v2, 0.0)
    spring, stuck = [], []
    for i in range(round((out.Tf + 0.05) / h)):
        t = i * h
        assert lib.fosc_step(st, po, t, h, lib.stiction_profile_u(out, t + 1e-9), 0.0) == lib.FR_OK
        if out.tau < t + h <= SEC8_T[2] + 1e-12:  # the step ends inside [tau, T3]
            spring.append(TABLE1["k"] * (st.x2 - st.x1))
            stuck.append(st.mode == lib.FR_STUCK)
    lo, hi = out.spring_force_range[0], out.spring_force_range[1]
    print(f"\npsi = {psi} m, v2 = {v2} m/s: x1 - d = {st.x1 - d:.2e} m, x2 - d = {st.x2 - d:.2e} m; Eq. 44 range "
          f"[{lo:.6f}, {hi:.6f}] N (rest design [{rest.spring_force_range[0]:.6f}, {rest.spring_force_range[1]:.6f}]), "
          f"plant [{min(spring):.6f}, {max(spring):.6f}] N")
    assert abs(st.x1 - d) <= 1e-9 and abs(st.x2 - d) <= 1e-9 and st.v1 == 0.0 and abs(st.v2) <= 1e-9
    assert all(stuck) and out.psi_start == psi and out.v2_start == v2
    # the samples lie inside the exact range and reach its ends to within the spring-force change over one step
    ws = math.sqrt(TABLE1["k"] / TABLE1["m2"])
    tol = TABLE1["k"] * math.hypot(out.psi0 * ws, out.dpsi0) * h
    assert lo - 1e-9 <= min(spring) <= lo + tol and hi - tol <= max(spring) <= hi + 1e-9
    # and they tell the actual state's Eq. 44 numbers from the rest design's
    dev_from = abs(max(spring) - hi) + abs(min(spring) - lo)
    dev_rest = abs(max(spring) - rest.spring_force_range[1]) + abs(min(spring) - rest.spring_force_range[0])
    assert dev_rest > 10.0 * dev_from


def test_stiction_move_from_rest_state_is_the_rest_design_bit_for_bit(core):
    ffi, lib = core
    p = ffi.new("PulsePlant *", {"osc": TABLE1, "u_max": U_MAX})
    a, b = ffi.new("StictionDesign *"), ffi.new("StictionDesign *")
    lib.stiction_design(p, 0.001, *SEC8_T, 0.0, lib.SC_AUTO, 1e-3, a)
    lib.stiction_design_from(p, 0.001, *SEC8_T, 0.0, lib.SC_AUTO, 1e-3, ffi.new("double[4]", [0.3, 0.0, 0.3, 0.0]), b)
    assert list(a.A) == list(b.A) and a.tau == b.tau and a.Tf == b.Tf and a.status == b.status == lib.SD_OK
