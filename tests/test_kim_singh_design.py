"""Kim & Singh (2005) three-pulse design: the C core (paper's iteration) against the Python analytic module
(independent direct formulation), and both against the paper (Sec. 3-6, Fig. 6, Fig. 7).

C: src_c/control/pulse_design.c follows Sec. 4 (Eq. 25 -> 26 -> 16 -> 19, fixed point on Tc).
Python: frictionfmu.analytic.kim_singh solves Eq. 13, 14, 15, 19 (linear in A for a given Tf) and the
scalar Eq. 16 in Tf by bracketing + Brent. Run with ``pytest -s`` to see the numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ccore import load_headers, pulse_plant
from frictionfmu.analytic import kim_singh as ks
from scipy.linalg import expm
from scipy.optimize import brentq

COND_MAX = 1e8
CONVERGED = {"PD_OK", "PD_A0_BELOW_STATIC", "PD_AMPLITUDE_ABOVE_MAX", "PD_VELOCITY_NOT_POSITIVE"}
D_MAIN = 0.1
PAPER_D_MIN, PAPER_D_MAX = 0.0039, 0.278  # Sec. 6, Fig. 6
PAPER_BAND = (76.0, 79.0)  # Sec. 6, Fig. 7


@pytest.fixture(scope="module")
def core():
    """(ffi, lib) with the declarations of the real header (ccore.header_cdef)."""
    return load_headers("pulse_design.h")


class CDesign:
    """Result of the C design as Python values."""

    def __init__(self, ffi, lib, out, plant_c):
        self.ffi, self.lib, self.raw, self.plant_c = ffi, lib, out, plant_c
        self.status = ffi.string(lib.pulse_status_name(out.status)).decode()
        self.message = ffi.string(out.message).decode()
        self.A = np.array(list(out.A))
        self.Tf, self.Tc, self.cond, self.det = out.Tf, out.Tc, out.cond, out.det
        self.v1_min, self.t_v1_min, self.iterations = out.v1_min, out.t_v1_min, out.iterations
        self.contraction = out.contraction

    @property
    def converged(self) -> bool:
        return self.status in CONVERGED


def c_design(core, plant, d, times, cond_max=COND_MAX, method=0, max_iter=1000):
    ffi, lib = core
    p = pulse_plant(ffi, plant)
    opt = ffi.new("PulseIterOptions *")
    opt[0] = lib.pulse_default_options()
    opt.method, opt.max_iter = method, max_iter
    out = ffi.new("PulseDesign *")
    lib.pulse_design_three_opts(p, d, *times, cond_max, opt, out)
    return CDesign(ffi, lib, out, p)


def rel_err(c: CDesign, x: ks.ThreePulseDesign) -> float:
    """Largest relative difference in A0..A3 (scaled by max |A|) and Tf."""
    a = np.asarray(x.A)
    return max(float(np.max(np.abs(c.A - a)) / np.max(np.abs(a))), abs(c.Tf - x.Tf) / x.Tf)


def matching(c: CDesign, designs: list[ks.ThreePulseDesign]) -> tuple[float, ks.ThreePulseDesign | None]:
    if not designs:
        return math.inf, None
    errs = [rel_err(c, x) for x in designs]
    i = int(np.argmin(errs))
    return errs[i], designs[i]


def expm_final_state(x: ks.ThreePulseDesign) -> np.ndarray:
    """[x1, x2, v1, v2] at Tf by exact matrix-exponential propagation of Eq. 1 in physical coordinates."""
    p = x.plant
    T1, T2, T3 = x.times
    A = np.zeros((5, 5))
    A[0, 2] = A[1, 3] = 1.0
    A[2, :2] = [-p.k / p.m1, p.k / p.m1]
    A[3, :2] = [p.k / p.m2, -p.k / p.m2]
    state = np.zeros(5)
    state[4] = 1.0
    levels = [*x.levels, 0.0]
    for (ta, tb), u in zip([(0.0, T1), (T1, T2), (T2, T3), (T3, x.Tf)], levels, strict=True):
        A[2, 4] = (u - p.fc) / p.m1  # sliding forward: friction fc opposes
        state = expm(A * (tb - ta)) @ state
    return state[:4]


# ------------------------------------------------------------------------------------------------
# main case, Sec. 6 (Eq. 42, Fig. 3-5)


def test_main_design_c_and_python_agree(core):
    c = c_design(core, ks.TABLE1, D_MAIN, ks.MAIN_TIMES)
    x = ks.design_three_pulse(ks.TABLE1, D_MAIN, ks.MAIN_TIMES)
    print(f"\nmain design d = {D_MAIN} m, T = {tuple(ks.MAIN_TIMES)} s (C, paper's iteration, "
          f"{c.iterations} iterations):")
    print("  A0..A3 = " + ", ".join(f"{a:.9f}" for a in c.A) + " N")
    print(f"  Tf = {c.Tf:.12f} s, Tc = {c.Tc:.12f} s, cond(Eq. 26) = {c.cond:.6f}")
    print(f"  input levels = {[round(v, 6) for v in x.levels]} N, v1_min = {c.v1_min:.9f} m/s at "
          f"t = {c.t_v1_min:.9f} s")
    print(f"  Python direct: A = {[f'{a:.9f}' for a in x.A]}, Tf = {x.Tf:.12f}; rel diff {rel_err(c, x):.2e}")
    assert c.status == "PD_OK", c.message
    assert rel_err(c, x) <= 1e-9
    assert len(ks.three_pulse_designs(ks.TABLE1, D_MAIN, ks.MAIN_TIMES)) == 1
    # the secant-accelerated iteration of the same map gives the same design
    cs = c_design(core, ks.TABLE1, D_MAIN, ks.MAIN_TIMES, method=1)
    assert cs.status == "PD_OK" and rel_err(cs, x) <= 1e-9 and cs.iterations < c.iterations
    # Eq. 26 conditioning: C (invariants of E^T E, closed-form det) against numpy
    assert c.cond == pytest.approx(ks.eq26_condition(ks.TABLE1, ks.MAIN_TIMES), rel=1e-12)
    assert c.det == pytest.approx(np.linalg.det(ks.eq26_matrix(ks.TABLE1, ks.MAIN_TIMES)), rel=1e-12)


def test_main_design_is_rest_to_rest_without_residual_vibration(core):
    ffi, lib = core
    x = ks.design_three_pulse(ks.TABLE1, D_MAIN, ks.MAIN_TIMES)
    c = c_design(core, ks.TABLE1, D_MAIN, ks.MAIN_TIMES)
    w = ks.TABLE1.omega
    t_after = x.Tf + np.linspace(0.0, 2.0, 41)
    r = ks.response(x, t_after)
    residual = np.hypot(r.q, r.dq / w)  # flexible amplitude [m]
    print(f"\nat Tf: x1 - d = {r.x1[0] - D_MAIN:.2e} m, x2 - d = {r.x2[0] - D_MAIN:.2e} m, "
          f"v1 = {r.v1[0]:.2e}, v2 = {r.v2[0]:.2e} m/s, max residual flexible amplitude after Tf = "
          f"{residual.max():.2e} m")
    for arr in (r.x1, r.x2):
        assert np.max(np.abs(arr - D_MAIN)) <= 1e-9
    for arr in (r.v1, r.v2):
        assert np.max(np.abs(arr)) <= 1e-9
    assert residual.max() <= 1e-9
    # spring force at rest is zero, so mass 1 stays stuck after Tf (|k (x2 - x1)| << fs)
    assert abs(ks.TABLE1.k * (r.x2[0] - r.x1[0])) < 1e-6 * ks.TABLE1.fs
    # independent propagation of Eq. 1 in physical coordinates (matrix exponential per segment)
    xf = expm_final_state(x)
    print(f"  expm of Eq. 1: [x1, x2, v1, v2](Tf) - [d, d, 0, 0] = {xf - [D_MAIN, D_MAIN, 0, 0]}")
    assert np.max(np.abs(xf - [D_MAIN, D_MAIN, 0.0, 0.0])) <= 1e-9
    # C closed form and profile agree with Python's
    ts = np.linspace(-0.05, x.Tf + 0.3, 157)
    r = ks.response(x, ts)
    out4 = ffi.new("double[4]")
    for i, t in enumerate(ts):
        lib.pulse_response(c.plant_c, c.raw, *ks.MAIN_TIMES, float(t), out4)
        assert np.allclose(list(out4), [r.x1[i], r.v1[i], r.x2[i], r.v2[i]], rtol=0, atol=1e-10)
        assert lib.pulse_profile_u(c.raw, *ks.MAIN_TIMES, float(t)) == pytest.approx(float(x.u(t)), abs=1e-9)


def test_main_design_mass1_velocity_positive(core):
    x = ks.design_three_pulse(ks.TABLE1, D_MAIN, ks.MAIN_TIMES)
    c = c_design(core, ks.TABLE1, D_MAIN, ks.MAIN_TIMES)
    b = ks.pulse_bounds(x)
    print(f"\nv1_min: C {c.v1_min:.12f} m/s at {c.t_v1_min:.12f} s; "
          f"Python {b.v1_min:.12f} at {b.t_v1_min:.12f}")
    assert b.feasible and b.velocity_positive and b.mass_ratio_ok and not b.g_monotone
    assert c.v1_min > 0.0
    assert c.v1_min == pytest.approx(b.v1_min, rel=1e-9)
    assert c.t_v1_min == pytest.approx(b.t_v1_min, rel=1e-9)
    # dense sampling: v1 > 0 on (0, Tf), and never below the located minimum between T1 and the last
    # extremum of the coast, v1 = fc g(Tf - t)/M, whose final rise of g ends at omega s = acos(-m1/m2)
    t = np.linspace(0.0, x.Tf, 20001)[1:-1]
    v = ks.response(x, t).v1
    assert np.all(v > 0.0)
    p = ks.TABLE1
    inner = (t >= x.times.T1) & (t <= x.Tf - math.acos(-p.m1 / p.m2) / p.omega)
    assert v[inner].min() >= c.v1_min - 1e-12
    assert v[inner].min() <= c.v1_min + 1e-8
    # Eq. 32: the mass-ratio bound of the paper
    assert ks.mass_ratio_bound() == pytest.approx(0.2172, abs=5e-5)


# ------------------------------------------------------------------------------------------------
# Fig. 6: amplitudes versus displacement, T = 0.04, 0.08, 0.12 s


def test_fig6_sweep_c_and_python_agree(core):
    d_grid = np.geomspace(0.002, 0.35, 30)
    worst = 0.0
    statuses = {}
    for d in d_grid:
        x = ks.three_pulse_designs(ks.TABLE1, float(d), ks.FIG6_TIMES)
        assert len(x) == 1, f"d = {d}: {len(x)} designs"
        c = c_design(core, ks.TABLE1, float(d), ks.FIG6_TIMES)
        assert c.converged, c.message
        worst = max(worst, rel_err(c, x[0]))
        b = ks.pulse_bounds(x[0])
        assert c.v1_min == pytest.approx(b.v1_min, rel=1e-8, abs=1e-11)
        expected = ("PD_OK" if b.feasible else "PD_A0_BELOW_STATIC" if not b.a0_above_static
                    else "PD_AMPLITUDE_ABOVE_MAX" if not b.within_peak else "PD_VELOCITY_NOT_POSITIVE")
        assert c.status == expected, (d, c.message, b.violations)
        statuses[c.status] = statuses.get(c.status, 0) + 1
        cs = c_design(core, ks.TABLE1, float(d), ks.FIG6_TIMES, method=1)
        assert cs.converged and rel_err(cs, x[0]) <= 1e-9
    print(f"\nFig. 6 sweep ({d_grid.size} displacements): worst C/Python relative difference {worst:.2e}; "
          f"statuses {statuses}")
    assert worst <= 1e-9


def test_fig6_displacement_bounds_reproduce_paper(core):
    bounds = ks.displacement_bounds(ks.TABLE1, ks.FIG6_TIMES)

    def c_v1(d):
        return c_design(core, ks.TABLE1, d, ks.FIG6_TIMES).v1_min

    def c_peak(d):
        c = c_design(core, ks.TABLE1, d, ks.FIG6_TIMES)
        return max(abs(c.A[0]), abs(c.A[0] - c.A[1]), abs(c.A[0] - c.A[1] + c.A[2])) - ks.TABLE1.u_max

    c_d_min = brentq(c_v1, 0.5 * bounds.d_min, 1.5 * bounds.d_min, xtol=1e-14, rtol=1e-13)
    c_d_max = brentq(c_peak, 0.8 * bounds.d_max, 1.2 * bounds.d_max, xtol=1e-14, rtol=1e-13)
    x_lo = ks.design_three_pulse(ks.TABLE1, bounds.d_min, ks.FIG6_TIMES)
    x_hi = ks.design_three_pulse(ks.TABLE1, bounds.d_max, ks.FIG6_TIMES)
    t_lo = ks.mass1_velocity_minimum(x_lo)[1]
    d_a2 = brentq(lambda d: ks.design_three_pulse(ks.TABLE1, d, ks.FIG6_TIMES).A[2], 0.003, 0.005)
    print("\nFig. 6 bounds (T = 0.04, 0.08, 0.12 s):")
    print(f"  lower: v1_min = 0 at d = {bounds.d_min:.6f} m (C: {c_d_min:.6f}); paper {PAPER_D_MIN} m, "
          f"{100 * (bounds.d_min / PAPER_D_MIN - 1):+.2f}%; velocity zero at t = {t_lo:.5f} s, "
          f"A = {np.round(x_lo.A, 3)}")
    print(f"  upper: max|u| = u_max at d = {bounds.d_max:.6f} m (C: {c_d_max:.6f}); paper {PAPER_D_MAX} m, "
          f"{100 * (bounds.d_max / PAPER_D_MAX - 1):+.2f}%; saturating level A0 = {x_hi.A[0]:.3f} N")
    print(f"  (A0 = fs at d = {bounds.d_a0_static:.6f} m; A2 changes sign at d = {d_a2:.6f} m, i.e. the "
          f"paper's 0.0039 m is within 3% of the exact velocity bound and also where A2 ~ 0)")
    assert c_d_min == pytest.approx(bounds.d_min, rel=1e-8)
    assert c_d_max == pytest.approx(bounds.d_max, rel=1e-8)
    assert bounds.d_min == pytest.approx(PAPER_D_MIN, rel=0.03)
    assert bounds.d_max == pytest.approx(PAPER_D_MAX, rel=0.03)
    assert x_hi.peak_input == pytest.approx(x_hi.A[0])  # the first pulse saturates first
    # just inside the bounds the C design is feasible, just outside it names the violated condition
    inside = [c_design(core, ks.TABLE1, f * b, ks.FIG6_TIMES) for f, b in
              ((1.01, bounds.d_min), (0.99, bounds.d_max))]
    assert all(c.status == "PD_OK" for c in inside), [c.message for c in inside]
    low = c_design(core, ks.TABLE1, 0.99 * bounds.d_min, ks.FIG6_TIMES)
    high = c_design(core, ks.TABLE1, 1.01 * bounds.d_max, ks.FIG6_TIMES)
    assert low.status == "PD_VELOCITY_NOT_POSITIVE" and "Eq. 28-41" in low.message
    assert high.status == "PD_AMPLITUDE_ABOVE_MAX" and "Eq. 27" in high.message and "u_max" in high.message
    # the reasons are joined by "; ", with no separator left after the last one
    assert not any(c.message.endswith(";") or c.message.endswith("; ") for c in (low, high)), (low.message,
                                                                                           high.message)


# ------------------------------------------------------------------------------------------------
# Fig. 7: amplitudes versus natural frequency, d = 0.1 m, T = 0.04, 0.08, 0.12 s


def test_fig7_sweep_and_the_band_where_the_paper_iteration_fails(core):
    times = ks.FIG6_TIMES
    w_sing = 2.0 * math.pi / (times.T3 - times.T1)  # Eq. 43: omega (T3 - T1) = 2 pi
    band = ks.iteration_failure_band(ks.TABLE1, times, D_MAIN, w_sing)
    omegas = np.arange(30.0, 130.0 + 1e-9, 0.5)
    worst, n_cmp, n_sec = 0.0, 0, 0
    failed, feasible = [], []
    for w in omegas:
        plant = ks.TABLE1.with_omega(float(w))
        designs = ks.three_pulse_designs(plant, D_MAIN, times)
        assert designs, f"omega = {w}: no design"
        if any(ks.pulse_bounds(x).feasible for x in designs):
            feasible.append(float(w))
        c = c_design(core, plant, D_MAIN, times)
        if c.converged:
            err, x = matching(c, designs)
            assert err <= 1e-9, (w, c.A, c.Tf, [(y.A, y.Tf) for y in designs])
            if len(designs) == 1:
                assert x is designs[0]
            assert abs(ks.paper_contraction(x)) < 1.0  # the paper's iteration only finds attracting points
            worst, n_cmp = max(worst, err), n_cmp + 1
        else:
            failed.append(float(w))
            assert c.status in ("PD_NO_CONVERGENCE", "PD_NO_COAST_SOLUTION"), c.message
            with np.errstate(all="ignore"):
                contr = [abs(ks.paper_contraction(x)) for x in designs]
            assert all(not (k < 0.97) for k in contr), (w, contr)
        cs = c_design(core, plant, D_MAIN, times, method=1)
        if cs.converged:
            err, _ = matching(cs, designs)
            assert err <= 1e-9, (w, cs.A, cs.Tf)
            n_sec += 1
        elif c.converged or c.cond < 100.0:
            raise AssertionError(f"omega = {w}: secant failed: {cs.message}")
    failed_arr = np.array(failed)

    # edges of the feasible frequency range of the least-Tc design (Sec. 5 bounds), by Brent
    def v1_min(w):
        return ks.mass1_velocity_minimum(ks.design_three_pulse(ks.TABLE1.with_omega(w), D_MAIN, times))[0]

    def peak(w):
        return ks.design_three_pulse(ks.TABLE1.with_omega(w), D_MAIN, times).peak_input - ks.TABLE1.u_max

    w_feas_lo = brentq(v1_min, 35.0, 45.0, xtol=1e-10)
    w_feas_hi = brentq(peak, 115.0, 125.0, xtol=1e-10)
    print(f"\nFig. 7 sweep omega = 30..130 rad/s ({omegas.size} points): C (paper's iteration) converged at "
          f"{n_cmp}, worst C/Python relative difference {worst:.2e}; secant variant converged at {n_sec}")
    print(f"  paper's iteration fails at omega = {failed_arr.min():.1f} .. {failed_arr.max():.1f} rad/s "
          "on the grid")
    print(f"  band where the fixed point repels, |Phi'(Tc)| > 1: {band.omega_lo:.4f} .. {band.omega_hi:.4f} "
          "rad/s "
          f"(paper: {PAPER_BAND[0]} .. {PAPER_BAND[1]}); cond(Eq. 26) at the edges {band.cond_lo:.1f}, "
          f"{band.cond_hi:.1f}")
    print(f"  Eq. 43 singularity omega (T3 - T1) = 2 pi at {w_sing:.4f} rad/s lies inside the band; the "
          f"direct formulation has a feasible design at every grid frequency in {min(feasible):.1f} .. "
          f"{max(feasible):.1f} rad/s, the band included")
    print(f"  feasible range of the least-Tc design: v1_min = 0 at omega = {w_feas_lo:.4f}, max|u| = u_max "
          f"at omega = {w_feas_hi:.4f} rad/s")
    assert worst <= 1e-9
    assert set(omegas[(omegas > w_feas_lo) & (omegas < w_feas_hi)].tolist()) <= set(feasible)
    assert not [w for w in feasible if w < w_feas_lo - 0.5 or w > w_feas_hi + 0.5]
    assert band.omega_lo < w_sing < band.omega_hi
    assert np.all((failed_arr > band.omega_lo - 0.5) & (failed_arr < band.omega_hi + 0.5))
    inside = omegas[(omegas > band.omega_lo + 0.3) & (omegas < band.omega_hi - 0.3)]
    assert set(inside.tolist()) <= set(failed)
    # the paper's band starts where ours does; its upper end (79) lies inside ours (81.2)
    assert band.omega_lo == pytest.approx(PAPER_BAND[0], abs=0.5)
    assert band.omega_hi >= PAPER_BAND[1]
    # the iteration fails from |Phi'| > 1, not from a singular matrix: Eq. 26 is well conditioned at the edges
    assert band.cond_lo < 20.0 and band.cond_hi < 20.0


def test_fig7_exact_singularity_eq43(core):
    """At omega (T3 - T1) = 2 pi the Eq. 26 matrix is singular: the C design refuses by Eq. 43, but the
    direct formulation still has designs (B of Eq. 13-15, 19 is singular too; its null space is fixed
    by Eq. 16), and a feasible one brings the plant to rest without residual vibration."""
    times = ks.FIG6_TIMES
    w_sing = 2.0 * math.pi / (times.T3 - times.T1)
    plant = ks.TABLE1.with_omega(w_sing)
    c = c_design(core, plant, D_MAIN, times)
    print(f"\nomega = {w_sing:.6f}: C -> {c.status}: {c.message}")
    assert c.status == "PD_ILL_CONDITIONED"
    assert "Eq. 43" in c.message and "cond" in c.message and "1.00000" in c.message
    assert abs(ks.eq26_determinant(plant, times)) < 1e-14
    x = ks.design_three_pulse(plant, D_MAIN, times, feasible_only=True)
    r = ks.response(x, [x.Tf])
    print(f"  direct formulation: least-Tc feasible design A = {np.round(x.A, 6)}, Tf = {x.Tf:.9f} s, "
          f"levels {np.round(x.levels, 3)}")
    assert abs(r.x1[0] - D_MAIN) <= 1e-9 and abs(r.x2[0] - D_MAIN) <= 1e-9
    assert np.hypot(r.q[0], r.dq[0] / plant.omega) <= 1e-9 and abs(r.v1[0]) <= 1e-9
    assert np.max(np.abs(expm_final_state(x) - [D_MAIN, D_MAIN, 0.0, 0.0])) <= 1e-9
    assert ks.pulse_bounds(x).feasible


def test_eq43_completed_third_singularity(core):
    """det(Eq. 26) = -4 sin(a1/2) sin(a2/2) sin((a1-a2)/2): omega (T2 - T1) = 2 pi is singular too."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        times = np.sort(rng.uniform(0.01, 0.5, 3))
        plant = ks.TABLE1.with_omega(float(rng.uniform(5.0, 200.0)))
        E = ks.eq26_matrix(plant, times)
        assert ks.eq26_determinant(plant, times) == pytest.approx(np.linalg.det(E), abs=1e-12)
    times = ks.PulseTimes(0.1, 0.3, 0.35)  # unequal widths: omega (T2 - T1) = 2 pi at 31.4159 rad/s
    plant = ks.TABLE1.with_omega(2.0 * math.pi / (times.T2 - times.T1))
    assert ks.eq26_condition(plant, times) > 1e14
    c = c_design(core, plant, D_MAIN, times)
    assert c.status == "PD_ILL_CONDITIONED" and "omega(T2-T1)" in c.message, c.message
    assert 2.0 * math.pi / 0.2 == pytest.approx(ks.singular_frequencies(times, 40.0)[-1])


# ------------------------------------------------------------------------------------------------
# statuses and messages


def test_infeasible_and_failing_cases_name_the_condition(core):
    t6 = ks.FIG6_TIMES
    cases = [
        (ks.TABLE1, 0.003, t6, COND_MAX, "PD_VELOCITY_NOT_POSITIVE", ["Eq. 28-41", "v1 ="]),
        (ks.TABLE1, 0.3, t6, COND_MAX, "PD_AMPLITUDE_ABOVE_MAX", ["Eq. 27", "u_max = 1000", "[0,T1)"]),
        (ks.TABLE1, 1e-4, t6, COND_MAX, "PD_A0_BELOW_STATIC", ["Eq. 27", "fs = 137"]),
        (ks.TABLE1.with_omega(80.0), D_MAIN, t6, COND_MAX, "PD_NO_CONVERGENCE",
         ["not converged", "contraction", "Eq. 43"]),
        (ks.TABLE1.with_omega(78.5), D_MAIN, t6, COND_MAX, "PD_NO_COAST_SOLUTION",
         ["Eq. 16", "diverging", "Eq. 43"]),
        (ks.TABLE1.with_omega(78.0), D_MAIN, t6, 30.0, "PD_ILL_CONDITIONED",
         ["Eq. 26", "Eq. 43", "cond_max = 30"]),
    ]
    for plant, d, times, cond_max, status, words in cases:
        c = c_design(core, plant, d, times, cond_max=cond_max)
        print(f"\n{status}: {c.message}")
        assert c.status == status, c.message
        for w in words:
            assert w in c.message, (w, c.message)
        if c.converged:  # Python's bounds see the same violation
            x = ks.design_three_pulse(plant, d, times)
            assert rel_err(c, x) <= 1e-9
            assert not ks.pulse_bounds(x).feasible and words[0] in " ".join(ks.pulse_bounds(x).violations)
    # the 2-norm condition number is the one numpy reports
    c = c_design(core, ks.TABLE1.with_omega(78.0), D_MAIN, t6, cond_max=30.0)
    assert c.cond == pytest.approx(ks.eq26_condition(ks.TABLE1.with_omega(78.0), t6), rel=1e-10)


BAD = [
    ("m1", 0.0, "m1 = 0"), ("m2", -1.0, "m2 = -1"), ("k", 0.0, "k = 0"), ("fc", 0.0, "fc = 0"),
    ("fs", 100.0, "fs = 100"), ("u_max", 0.0, "u_max = 0"), ("m1", math.nan, "m1 = nan"), ("c", 1.0, "c = 1"),
    ("d", 0.0, "d = 0"), ("d", math.nan, "d = nan"), ("T", (0.0, 0.1, 0.2), "T1 = 0"),
    ("T", (0.1, 0.05, 0.2), "T2 = 0.05"), ("T", (0.1, 0.2, 0.2), "T3 = 0.2"),
    ("T", (0.1, math.nan, 0.3), "T2 = nan"), ("cond_max", 0.5, "cond_max = 0.5"),
    ("cond_max", math.nan, "cond_max = nan"),
]


@pytest.mark.parametrize(("name", "value", "text"), BAD)
def test_bad_input_is_refused_with_the_parameter_and_range(core, name, value, text):
    ffi, lib = core
    p = pulse_plant(ffi, ks.TABLE1)
    d, times, cond_max = D_MAIN, tuple(ks.MAIN_TIMES), COND_MAX
    if name == "d":
        d = value
    elif name == "T":
        times = value
    elif name == "cond_max":
        cond_max = value
    elif name == "u_max":
        p.u_max = value
    else:
        setattr(p.osc, name, value)
    out = ffi.new("PulseDesign *")
    st = lib.pulse_design_three(p, d, *times, cond_max, out)
    msg = ffi.string(out.message).decode()
    assert ffi.string(lib.pulse_status_name(st)).decode() == "PD_BAD_INPUT"
    assert text in msg and "allowed" in msg, msg
    assert math.isnan(out.A[0]) and math.isnan(out.Tf)


def test_bad_input_null_and_python_validation(core):
    ffi, lib = core
    out = ffi.new("PulseDesign *")
    assert lib.pulse_design_three(ffi.NULL, D_MAIN, *ks.MAIN_TIMES, COND_MAX, out) == lib.PD_BAD_INPUT
    assert lib.pulse_design_three(pulse_plant(ffi, ks.TABLE1), D_MAIN, *ks.MAIN_TIMES, COND_MAX, ffi.NULL) == \
        lib.PD_BAD_INPUT
    with pytest.raises(ValueError, match="m1"):
        ks.FloatingOscillator(0.0, 100.0, 1.0, 111.0, 137.0, 1000.0)
    with pytest.raises(ValueError, match="fs"):
        ks.FloatingOscillator(80.0, 100.0, 1.0, 111.0, 100.0, 1000.0)
    with pytest.raises(ValueError, match="T1"):
        ks.three_pulse_designs(ks.TABLE1, D_MAIN, (0.2, 0.1, 0.3))
    with pytest.raises(ValueError, match="d = "):
        ks.three_pulse_designs(ks.TABLE1, -0.1, ks.MAIN_TIMES)
