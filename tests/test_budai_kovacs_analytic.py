"""Budai & Kovács (2017): analytic results and the exact sampled-loop reference simulator.

Run with ``pytest -s`` to see the peak sequences and the boundary values printed for the report.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from frictionfmu.analyses.bk_runs import LoopParameters
from frictionfmu.analyses.budai_kovacs import analytic_predictions
from frictionfmu.analytic import budai_kovacs as bk
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

P = bk.TABLE1
EFF = bk.TABLE1_EFFECTIVE
SIGMA = float(bk.dimensionless_friction(P.fc, P.b, P.m))  # 79.59 rad
HORIZON = 10.0  # s of simulated time for the classification runs


def dimensionless(point: bk.ControlPoint, b: float = P.b) -> tuple[float, float]:
    return float(bk.dimensionless_time(point.tau, b, P.m)), float(bk.dimensionless_gain(point.kp, b, P.m))


# --------------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------------


def test_table1_in_si_and_dimensionless_round_trip() -> None:
    assert (P.m, P.b, P.fc, P.x0, P.v0) == (7.58e-5, 1e-4, 1.05e-2, 0.4, 0.0)
    assert P.beta == pytest.approx(1.3192612137203166, rel=1e-15)
    assert SIGMA == pytest.approx(79.59, rel=1e-13)  # m fc / b^2 in rad
    theta, p = dimensionless(bk.TABLE2_POINTS["A"])
    assert theta == pytest.approx(2e-3 * P.b / P.m, rel=1e-15)
    assert p == pytest.approx(3790.0, rel=1e-13)
    assert float(bk.sampling_time(theta, P.b, P.m)) == pytest.approx(2e-3, rel=1e-15)
    assert float(bk.proportional_gain(p, P.b, P.m)) == pytest.approx(0.5, rel=1e-15)
    assert float(bk.friction_magnitude(SIGMA, P.b, P.m)) == pytest.approx(P.fc, rel=1e-15)


def test_table1_effective_damping_reproduced() -> None:
    """Eq. 10: b_C = 4 fc/(pi V) at V = v0 = 32.4593 rad/s gives 0.41187 mNm s (all 5 printed digits)."""
    b_c = float(bk.coulomb_effective_damping(P.fc, EFF.v0))
    print(f"\nb_C = 4 fc/(pi v0) = {b_c * 1e3:.8f} mNm s (Table 1: 0.41187)")
    assert round(b_c * 1e3, 5) == 0.41187
    assert b_c == pytest.approx(EFF.b_c, rel=5e-7)  # 0.41187010 vs 0.41187: 2.5e-7 relative
    assert EFF.b == pytest.approx(5.1187e-4, rel=1e-15)


# --------------------------------------------------------------------------------------------------
# The map of Eq. 3
# --------------------------------------------------------------------------------------------------

MAP_CASES = [
    # p, theta, sigma, direction, [x_j, x'_j]  (x' keeps its sign over the period in every case)
    (3790.0, 2e-3 * P.beta, SIGMA, -1.0, [0.4, -5.0]),
    (5685.0, 1.25e-3 * P.beta, SIGMA, 1.0, [-0.3, 30.0 / P.beta]),
    (2.0, 0.5, 1.0, 1.0, [-1.0, 3.0]),
    (1.2, 3.0, 0.5, -1.0, [2.0, -8.0]),
    (0.7, 6.0, 0.0, 1.0, [-1.0, 40.0]),
]


@pytest.mark.parametrize(("p", "theta", "sigma", "s", "state"), MAP_CASES)
def test_map_equals_numerical_integration(
    p: float, theta: float, sigma: float, s: float, state: list[float]
) -> None:
    """Eq. 3 (derived in closed form) against solve_ivp of Eq. 2 over one period, rtol 1e-12."""
    x_j = state[0]

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], -y[1] - sigma * s - p * x_j]

    sol = solve_ivp(rhs, (0.0, theta), state, method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    assert sol.success
    velocity = sol.sol(np.linspace(0.0, theta, 201))[1]
    assert np.all(np.sign(velocity) == s) or sigma == 0.0  # no reversal: Eq. 3 applies
    mapped = bk.sampled_map(state, p, theta, sigma, s)
    np.testing.assert_allclose(mapped, sol.y[:, -1], rtol=1e-10, atol=1e-10 * np.max(np.abs(sol.y[:, -1])))


def test_map_entries_as_printed() -> None:
    """The round-off safe entries equal the printed Eq. 3 with epsilon = e^{-theta} - 1."""
    for theta in (1e-3, 0.3, 2.0, 7.0):
        eps = math.exp(-theta) - 1.0
        p, sigma = 3.7, 0.9
        printed = np.array([[1 - p * (eps + theta), -eps], [p * eps, eps + 1]])
        np.testing.assert_allclose(bk.transition_matrix(p, theta), printed, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(
            bk.friction_vector(sigma, theta), [sigma * (eps + theta), -sigma * eps], rtol=1e-9
        )


# --------------------------------------------------------------------------------------------------
# Eigenvalues (Eqs. 14-16) and the frictionless chart (Fig. 1)
# --------------------------------------------------------------------------------------------------


def test_multipliers_equal_eig_of_A() -> None:
    rng = np.random.default_rng(1)
    theta = 10 ** rng.uniform(-3, 1, 400)
    p = 10 ** rng.uniform(-2, 4, 400)
    A = bk.transition_matrix(p, theta)
    a1, a0 = bk.characteristic_coefficients(p, theta)
    np.testing.assert_allclose(-a1, np.trace(A, axis1=-2, axis2=-1), rtol=1e-12)
    np.testing.assert_allclose(a0, np.linalg.det(A), rtol=1e-9)
    delta = bk.discriminant(p, theta)
    assert np.all(np.abs(delta - (a1**2 - 4 * a0)) <= 1e-12 * a1**2)
    z1, z2 = bk.characteristic_multipliers(p, theta)
    eig = np.linalg.eigvals(A)
    ours = np.sort_complex(np.stack([z1, z2], axis=-1))
    ref = np.sort_complex(eig)
    scale = np.max(np.abs(ref), axis=-1, keepdims=True)
    far_from_double = (
        np.abs(delta) > 1e-6 * np.abs(a1) ** 2
    )  # eig is only sqrt(eps)-accurate at a double root
    np.testing.assert_allclose(ours[far_from_double], ref[far_from_double], rtol=0, atol=1e-9 * scale.max())
    assert np.all(np.abs(ours - ref) <= 1e-6 * scale)


def test_printed_eq16_needs_the_epsilon_squared_reading() -> None:
    """Eq. 16 read literally (epsilon redefined as e^{-2 theta} - 2 e^{-theta} + 1 everywhere) is wrong;
    with that expression as epsilon^2 and the Eq. 3 epsilon elsewhere it equals a1^2 - 4 a0."""
    theta, p = 0.7, 3.0
    a1, a0 = bk.characteristic_coefficients(p, theta)
    exact = float(a1**2 - 4 * a0)
    e = math.exp(-theta) - 1
    e_sq = math.exp(-2 * theta) - 2 * math.exp(-theta) + 1
    literal = p**2 * (e_sq + 2 * theta * e_sq + theta**2) + p * (2 * theta * e_sq - 2 * e_sq) + e_sq
    corrected = p**2 * (e_sq + 2 * theta * e + theta**2) + p * (2 * theta * e - 2 * e_sq) + e_sq
    assert abs(literal - exact) > 0.1 * abs(exact)
    assert corrected == pytest.approx(exact, rel=1e-12)
    assert float(bk.discriminant(p, theta)) == pytest.approx(exact, rel=1e-12)


def test_neimark_sacker_boundary_has_unit_modulus() -> None:
    theta_star = bk.neimark_sacker_flip_crossover()
    theta = np.concatenate([np.geomspace(1e-4, 1.0, 20), np.linspace(1.0, theta_star - 1e-3, 10)])
    p_ns = bk.neimark_sacker_gain(theta)
    z1, z2 = bk.characteristic_multipliers(p_ns, theta)
    assert np.all(bk.discriminant(p_ns, theta) < 0)  # a complex pair crosses
    np.testing.assert_allclose(np.abs(z1), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.abs(z2), 1.0, rtol=0, atol=1e-12)
    assert np.all(bk.spectral_radius(p_ns * (1 - 1e-6), theta) < 1)
    assert np.all(bk.spectral_radius(p_ns * (1 + 1e-6), theta) > 1)
    # small theta: kp tau ~ 2 b
    np.testing.assert_allclose(p_ns[:3], 2 / theta[:3] + 1 / 3, rtol=1e-7)


def test_flip_boundary_has_multiplier_minus_one() -> None:
    theta_star = bk.neimark_sacker_flip_crossover()
    theta = np.linspace(theta_star + 1e-3, 12.0, 25)
    p_fl = bk.flip_gain(theta)
    z1, z2 = bk.characteristic_multipliers(p_fl, theta)
    assert np.all(bk.discriminant(p_fl, theta) > 0)
    np.testing.assert_allclose(np.minimum(z1.real, z2.real), -1.0, rtol=0, atol=1e-11)
    np.testing.assert_allclose(bk.spectral_radius(p_fl, theta), 1.0, rtol=0, atol=1e-11)
    assert np.all(bk.spectral_radius(p_fl * (1 - 1e-6), theta) < 1)
    assert np.all(bk.spectral_radius(p_fl * (1 + 1e-6), theta) > 1)
    # small-theta series of the flip gain (24/theta^3) is evaluated without cancellation
    assert float(bk.flip_gain(1e-3)) == pytest.approx(24e9 * (1 + 1e-3**2 / 10), rel=1e-9)


def test_crossover_is_a_double_multiplier_minus_one() -> None:
    theta_star = bk.neimark_sacker_flip_crossover()
    p_star = float(bk.neimark_sacker_gain(theta_star))
    _, p_high = bk.real_eigenvalue_gains(theta_star)
    print(f"\nNS/flip crossover theta* = {theta_star:.10f}, p* = {p_star:.10f}")
    assert float(bk.flip_gain(theta_star)) == pytest.approx(p_star, rel=1e-12)
    assert float(p_high) == pytest.approx(p_star, rel=1e-6)
    z1, z2 = bk.characteristic_multipliers(p_star, theta_star)
    assert abs(complex(z1) + 1) < 1e-6 and abs(complex(z2) + 1) < 1e-6


def test_stability_classification_matches_spectral_radius_on_a_grid() -> None:
    theta, p = np.meshgrid(np.geomspace(1e-3, 10, 120), np.geomspace(1e-2, 1e5, 140))
    stable = bk.is_stable_frictionless(p, theta)
    rho = bk.spectral_radius(p, theta)
    clear = np.abs(rho - 1) > 1e-9
    assert np.array_equal(stable[clear], rho[clear] < 1)
    limit = bk.frictionless_stability_boundary(theta[0]).stable_limit
    assert np.array_equal(stable, (p > 0) & (p < limit[None, :]))


def test_fig1_subregions() -> None:
    theta = np.geomspace(1e-3, 10, 60)
    fb = bk.frictionless_stability_boundary(theta)
    np.testing.assert_allclose(bk.discriminant(fb.real_low, theta), 0, atol=1e-12)
    np.testing.assert_allclose(bk.discriminant(fb.real_high, theta) / fb.real_high**2, 0, atol=1e-10)
    theta_star = bk.neimark_sacker_flip_crossover()
    for t, lo, hi, lim in zip(theta, fb.real_low, fb.real_high, fb.stable_limit, strict=True):
        assert bk.eigenvalue_regime(0.5 * lo, t) is bk.EigenvalueRegime.FIRST_ORDER
        z1, z2 = bk.characteristic_multipliers(0.5 * lo, t)
        assert 0 < z2.real <= z1.real < 1
        mid = math.sqrt(lo * min(hi, lim))
        assert bk.eigenvalue_regime(mid, t) is bk.EigenvalueRegime.OSCILLATORY
        if t > theta_star:  # the narrow red region between p_high and the flip boundary
            assert hi < lim
            q = 0.5 * (hi + lim)
            assert bk.eigenvalue_regime(q, t) is bk.EigenvalueRegime.ALTERNATING
            z1, z2 = bk.characteristic_multipliers(q, t)
            assert -1 < z1.real < 0 and -1 < z2.real < 0
        else:
            assert hi > lim  # no real-multiplier region inside the NS-bounded domain
        assert bk.eigenvalue_regime(1.01 * lim, t) is bk.EigenvalueRegime.UNSTABLE


# --------------------------------------------------------------------------------------------------
# Effective oscillator, critical amplitude and gain (Eqs. 17-24)
# --------------------------------------------------------------------------------------------------


def test_effective_oscillator_reconstructs_multipliers() -> None:
    for name in "ABCDEF":
        theta, p = dimensionless(bk.TABLE2_POINTS[name])
        rho, vt, wn, zeta = (float(v) for v in bk.effective_oscillator(p, theta))
        z1, _ = bk.characteristic_multipliers(p, theta)
        assert rho * np.exp(1j * vt) == pytest.approx(complex(z1), rel=1e-12)
        s = np.log(complex(z1)) / theta  # z = exp(s theta)
        assert wn == pytest.approx(abs(s), rel=1e-10)
        assert zeta == pytest.approx(s.real / abs(s), rel=1e-8, abs=1e-14)


def test_critical_amplitude_is_the_limit_cycle_of_eq18() -> None:
    """Eq. 22/23: from rest at x_cr the oscillator of Eq. 18 reaches -x_cr after half a cycle."""
    theta, p = dimensionless(bk.TABLE2_POINTS["A"])
    _, _, wn, zeta = (float(v) for v in bk.effective_oscillator(p, theta))
    delta = SIGMA / p
    x_cr = float(bk.critical_amplitude(p, theta, SIGMA))
    wd = wn * math.sqrt(1 - zeta**2)

    def rhs(_t: float, y: np.ndarray) -> list[float]:  # Eq. 18 while x' < 0 (sgn = -1)
        return [y[1], delta * wn**2 - wn**2 * y[0] + 2 * zeta * wn * y[1]]

    sol = solve_ivp(rhs, (0, math.pi / wd), [x_cr, 0.0], rtol=1e-12, atol=1e-14, method="DOP853")
    assert sol.y[0, -1] == pytest.approx(-x_cr, rel=1e-9)
    assert sol.y[1, -1] == pytest.approx(0.0, abs=1e-9 * wn * x_cr)


def test_critical_gain_solves_eq24() -> None:
    cases = [(1e-3, 1.0), (1e-3, 10.0), (1e-3, SIGMA / P.x0), (1e-2, 1.0), (1e-2, SIGMA / P.x0)]
    cases += [(2.64e-3, SIGMA / P.x0), (0.3, 1.0), (0.3, 10.0), (1.0, 1.0), (1.8, 1.0)]
    for theta, s_x0 in cases:
        p_cr = bk.critical_gain(theta, s_x0)
        assert p_cr > float(bk.neimark_sacker_gain(theta))
        assert float(bk.critical_amplitude(p_cr, theta, s_x0)) == pytest.approx(1.0, rel=1e-9)
        assert bk.is_stable_with_friction(p_cr * (1 - 1e-6), theta, s_x0)
        assert not bk.is_stable_with_friction(p_cr * (1 + 1e-6), theta, s_x0)
    assert math.isnan(bk.critical_gain(5.0, 1.0))  # beyond theta*: flip, Eq. 24 does not apply
    # no root below delta = 0: every complex-multiplier gain satisfies Eq. 24
    _, p_high = bk.real_eigenvalue_gains(0.3)
    assert math.isnan(bk.critical_gain(0.3, SIGMA / P.x0))
    assert bk.critical_gain(0.3, SIGMA / P.x0, saturate=True) == float(p_high)


def test_critical_gain_is_a_value_or_nan_never_an_error() -> None:
    """Eq. 24 over sampling times from 1e-12 to past the NS/flip crossover: a gain above p_NS, or NaN where it
    has no value (at and above theta*, always); the same for the stability test next to p_NS, and for Fig. 4
    down to tau = 1 ns (the chart draws it as is, with no point-by-point retry)."""
    theta_star = bk.neimark_sacker_flip_crossover()
    for theta in np.geomspace(1e-12, 10.0, 40):
        for s_x0 in (1e-3, 1.0, SIGMA / P.x0):
            p_cr = bk.critical_gain(float(theta), s_x0)
            assert isinstance(p_cr, float)
            assert p_cr > float(bk.neimark_sacker_gain(theta)) if math.isfinite(p_cr) else math.isnan(p_cr)
            if theta >= theta_star:
                assert math.isnan(p_cr)
            p_ns = float(bk.neimark_sacker_gain(theta))
            assert isinstance(bk.is_stable_with_friction(p_ns * (1 + 1e-15), float(theta), s_x0), bool)
    f4 = bk.fig4_boundaries(np.geomspace(1e-6, 5.0, 30))
    assert np.all(np.isfinite(f4.frictionless)) and np.all(np.isfinite(f4.friction))


def test_fig3_boundaries() -> None:
    theta = np.array([0.05, 0.1, 0.5, 1.0, 1.5, 2.5, 4.0])
    f3 = bk.fig3_boundaries(theta, 1.0)
    print("\nFig. 3 (sigma/x0 = 1): theta, p frictionless, p Eq. 24 region edge")
    for row in zip(theta, f3.frictionless, f3.friction, strict=True):
        print("  {:.2f}  {:.6f}  {:.6f}".format(*row))
    assert np.all(f3.friction[:5] > f3.frictionless[:5])  # friction extends the stable domain
    assert f3.friction[5] == pytest.approx(f3.real_high[5], rel=1e-12)  # saturated at delta = 0
    assert math.isnan(f3.friction[6])
    assert f3.friction[3] == pytest.approx(4.679671795700, rel=1e-9)


# --------------------------------------------------------------------------------------------------
# Fig. 4 (Table 1, dimensional)
# --------------------------------------------------------------------------------------------------


def test_fig4_boundaries() -> None:
    tau_ms = np.array([0.33, 0.5, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 5.0])
    f4 = bk.fig4_boundaries(tau_ms)
    print("\nFig. 4: tau [ms], kp limit [Nm/rad]: frictionless, Eq. 24 (Coulomb), describing function")
    for row in zip(tau_ms, f4.frictionless, f4.friction, f4.describing_function, strict=True):
        print("  {:5.2f}  {:.6f}  {:.6f}  {:.6f}".format(*row))
    # |z| = 1 on the frictionless and DF curves (NS branch: theta << theta*)
    for b, curve in ((P.b, f4.frictionless), (EFF.b, f4.describing_function)):
        th = bk.dimensionless_time(tau_ms * 1e-3, b, P.m)
        np.testing.assert_allclose(
            bk.spectral_radius(bk.dimensionless_gain(curve, b, P.m), th), 1, atol=1e-12
        )
    # Eq. 24 curve: the critical amplitude equals x0
    th = bk.dimensionless_time(tau_ms * 1e-3, P.b, P.m)
    x_cr = bk.critical_amplitude(bk.dimensionless_gain(f4.friction, P.b, P.m), th, SIGMA)
    np.testing.assert_allclose(x_cr, P.x0, rtol=1e-9)
    # D lies on the frictionless boundary; kp tau ~ 2 b
    assert f4.frictionless[0] == pytest.approx(0.6, rel=0.011)
    np.testing.assert_allclose(f4.frictionless * tau_ms * 1e-3, 2 * P.b, rtol=2e-3)
    # DF is not conservative at small tau, conservative at large tau; the curves cross near tau = 2 ms
    assert np.all(f4.describing_function[:6] > f4.friction[:6])
    assert np.all(f4.describing_function[6:] < f4.friction[6:])

    def gap(t_ms: float) -> float:
        g = bk.fig4_boundaries([t_ms])
        return float(g.describing_function[0] - g.friction[0])

    tau_x = brentq(gap, 1.5, 3.0, xtol=1e-10)
    kp_x = float(bk.fig4_boundaries([tau_x]).friction[0])
    print(f"  Eq. 24 and DF boundaries cross at tau = {tau_x:.6f} ms, kp = {kp_x:.6f} Nm/rad (near point A)")
    assert 2.0 < tau_x < 2.3


def test_map_describing_function_prediction_is_the_scenario_plants_own() -> None:
    """The map's DF verdict for a plant other than Table 1: b_C = 4 fc / (pi V) (Eq. 10) at the velocity
    amplitude of the loop's own motion from rest at x0, V = x0 sqrt(kp/m) (Sec. 3.2: V = A omega), added to b in
    the Neimark-Sacker limit, which Eq. 14's constant term = 1 gives in closed form:
    p_NS = (1 - e^-theta) / (1 - e^-theta - theta e^-theta) (small theta, where NS binds)."""
    m, b, fc, x0, tau = 2.0e-4, 3.0e-4, 2.0e-2, 0.25, 1.0e-3

    def excess(kp: float) -> float:
        b_tot = b + 4.0 * fc / (math.pi * x0 * math.sqrt(kp / m))
        th = b_tot * tau / m
        p_ns = -math.expm1(-th) / (-math.expm1(-th) - th * math.exp(-th))
        return p_ns * b_tot**2 / m - kp

    lo, hi = 1e-3, 1e3  # bisection of the closed form (excess falls with kp)
    for _ in range(200):
        lo, hi = ((lo + hi) / 2, hi) if excess((lo + hi) / 2) > 0 else (lo, (lo + hi) / 2)
    kp_df = 0.5 * (lo + hi)
    lp = LoopParameters(m=m, b=b, fc=fc, x0=x0, v0=0.0, kp=kp_df, tau=tau)
    assert analytic_predictions(tau, kp_df * (1 - 1e-6), lp)["describing_function"] == "stable"
    assert analytic_predictions(tau, kp_df * (1 + 1e-6), lp)["describing_function"] == "unstable"
    # the curve the map draws is the same limit
    assert float(bk.describing_function_gain_limit_from_rest(tau, m, b, fc, x0)[0]) == pytest.approx(kp_df, rel=1e-9)
    # Table 1 (right)'s v0 is this V of Table 1's disk at point A's gain, to 0.09 %
    assert float(bk.describing_function_velocity(0.5, P.m, P.x0)) == pytest.approx(EFF.v0, rel=1e-3)


def test_eq24_matches_the_exact_simulation_boundary() -> None:
    """Eq. 24 neglects the sampling harmonics, yet the exact simulation's limit agrees with it to ~1e-5.

    Between reversals the sampled system is exactly the linear map about the shifted centre
    ``-/+ fc/kp``, so the half-cycle growth is that of Eq. 20 up to the phase of the reversal inside a
    sample; the measured exact limit lies slightly above Eq. 24 (Eq. 24 is conservative by
    3e-7, 1.6e-6, 1e-5 at tau = 1, 2, 4 ms).
    """
    print("\nEq. 24 vs exact-simulation stability limit (from rest at x0 = 0.4 rad):")
    for tau_ms in (1.0, 2.0, 4.0):
        tau = tau_ms * 1e-3
        kp_cr = float(bk.friction_gain_limit(tau, P.m, P.b, P.fc, P.x0))
        lo, hi = kp_cr * (1 - 1e-4), kp_cr * (1 + 1e-4)
        for kp, expected in ((lo, bk.Verdict.STABLE), (hi, bk.Verdict.UNSTABLE)):
            run = bk.simulate_sampled_p_control(P.m, P.b, P.fc, kp, tau, P.x0, 0.0, int(30 / tau), 4.0)
            assert bk.classify_run(run).verdict is expected, (tau_ms, kp)
        for _ in range(14):
            mid = 0.5 * (lo + hi)
            run = bk.simulate_sampled_p_control(P.m, P.b, P.fc, mid, tau, P.x0, 0.0, int(30 / tau), 4.0)
            verdict = bk.classify_run(run).verdict
            assert verdict is not bk.Verdict.UNDECIDED
            lo, hi = (mid, hi) if verdict is bk.Verdict.STABLE else (lo, mid)
        rel = 0.5 * (lo + hi) / kp_cr - 1
        print(
            f"  tau = {tau_ms:g} ms: Eq. 24 kp = {kp_cr:.9f}, exact kp = {0.5 * (lo + hi):.9f} ({rel:+.2e})"
        )
        assert 0 < rel < 3e-5


# --------------------------------------------------------------------------------------------------
# The reference simulator
# --------------------------------------------------------------------------------------------------


def coulomb_run(name: str, horizon: float = HORIZON) -> bk.SampledRun:
    pt = bk.TABLE2_POINTS[name]
    return bk.simulate_sampled_p_control(
        P.m, P.b, P.fc, pt.kp, pt.tau, P.x0, P.v0, round(horizon / pt.tau), 100.0
    )


def viscous_run(name: str, horizon: float = HORIZON) -> bk.SampledRun:
    pt = bk.TABLE2_POINTS[name]
    n = round(horizon / pt.tau)
    return bk.simulate_effective_viscous(EFF, pt.kp, pt.tau, n, 100.0)


@pytest.mark.parametrize("name", ["A", "B", "C", "E"])
def test_simulator_between_reversals_equals_iterated_map(name: str) -> None:
    """Over every run of samples without events, the simulator equals Eq. 3 iterated (1e-12 relative)."""
    run = coulomb_run(name, 1.0)
    theta, p = dimensionless(bk.TABLE2_POINTS[name])
    beta = P.beta
    j, checked = 0, 0
    n = run.events_in_sample.size
    while j < n:
        if run.events_in_sample[j] != 0 or run.mode[j] == 0:
            j += 1
            continue
        k = j
        while k < n and run.events_in_sample[k] == 0 and run.mode[k] == run.mode[j]:
            k += 1
        state = np.array([run.x[j], run.v[j] / beta])
        for i in range(j, k):
            state = bk.sampled_map(state, p, theta, SIGMA, float(run.mode[j]))
            ref = np.array([run.x[i + 1], run.v[i + 1] / beta])
            scale = np.array([np.max(np.abs(run.x)), np.max(np.abs(run.v)) / beta])
            assert np.all(np.abs(state - ref) <= 1e-12 * scale), (i, state, ref)
            checked += 1
        j = k
    active = n if run.stuck_forever_at is None else run.stuck_forever_at
    assert checked > 0.8 * active


def independent_reference(
    m: float, b: float, fc: float, kp: float, tau: float, x0: float, n: int
) -> np.ndarray:
    """Sample states from solve_ivp with v = 0 event location and the same stick/slip rule."""
    x, v = x0, 0.0
    out = [(x, v)]
    for _ in range(n):
        u = -kp * x
        t, stuck = 0.0, False
        while t < tau and not stuck:
            if v == 0.0:
                if abs(u) <= fc:
                    stuck = True
                    break
                s = math.copysign(1.0, u)
            else:
                s = math.copysign(1.0, v)

            def rest(_t: float, y: np.ndarray) -> float:
                return y[1]

            rest.terminal = True  # type: ignore[attr-defined]
            rest.direction = -s  # type: ignore[attr-defined]
            sol = solve_ivp(
                lambda _t, y, s=s, u=u: [y[1], (u - b * y[1] - fc * s) / m],
                (t, tau),
                [x, v],
                method="DOP853",
                rtol=1e-12,
                atol=1e-15,
                events=rest,
            )
            x, v = sol.y[0, -1], sol.y[1, -1]
            if sol.status == 1:  # velocity zero inside the sample
                t, v = float(sol.t_events[0][0]), 0.0
                x = float(sol.y_events[0][0][0])
            else:
                t = tau
        out.append((x, v))
    return np.array(out)


@pytest.mark.parametrize(("name", "n"), [("F", 400), ("E", 260)])
def test_simulator_against_event_located_numerical_integration(name: str, n: int) -> None:
    pt = bk.TABLE2_POINTS[name]
    run = bk.simulate_sampled_p_control(P.m, P.b, P.fc, pt.kp, pt.tau, P.x0, 0.0, n)
    ref = independent_reference(P.m, P.b, P.fc, pt.kp, pt.tau, P.x0, n)
    assert {bk.EventKind.REVERSAL, bk.EventKind.STICK} <= set(run.event_kind[:40])
    assert run.stuck_forever_at is not None and run.stuck_forever_at < n
    err_x = np.max(np.abs(run.x[: n + 1] - ref[:, 0])) / P.x0
    err_v = np.max(np.abs(run.v[: n + 1] - ref[:, 1])) / np.max(np.abs(ref[:, 1]))
    print(
        f"\n{name}: closed form vs solve_ivp with events: max error x {err_x:.2e}, v {err_v:.2e} (relative)"
    )
    assert err_x < 1e-9 and err_v < 1e-9


def test_simulator_event_times_are_velocity_zeros() -> None:
    run = coulomb_run("A", 1.5)
    for t_ev, x_ev, kind in zip(run.event_t, run.event_x, run.event_kind, strict=True):
        j = math.floor(t_ev / run.tau + 1e-9)
        if kind is bk.EventKind.BREAKAWAY or math.isclose(t_ev, j * run.tau, rel_tol=0, abs_tol=1e-15):
            continue
        s = float(run.mode[j])
        force = -run.kp * run.x[j] - run.fc * s
        x, v = bk.slide_propagate(run.x[j], run.v[j], force, run.m, run.b, t_ev - j * run.tau)
        assert x == pytest.approx(x_ev, rel=1e-13)
        assert abs(v) < 1e-10 * np.max(np.abs(run.v))


def test_stuck_inside_the_sticking_zone() -> None:
    pt = bk.TABLE2_POINTS["A"]
    delta = P.fc / pt.kp
    run = bk.simulate_sampled_p_control(P.m, P.b, P.fc, pt.kp, pt.tau, 0.9 * delta, 0.0, 50)
    assert run.stuck_forever_at == 0 and np.all(run.x == 0.9 * delta) and np.all(run.v == 0)
    run = coulomb_run("A")
    assert run.stuck_forever_at is not None
    assert abs(run.x[-1]) <= delta and run.v[-1] == 0.0
    assert run.event_kind[0] is bk.EventKind.BREAKAWAY and run.event_kind[-1] is bk.EventKind.STICK


def test_viscous_loop_equals_matrix_power() -> None:
    pt = bk.TABLE2_POINTS["C"]
    run = viscous_run("C", 0.5)
    theta, p = dimensionless(pt, EFF.b)
    beta = EFF.b / EFF.m
    A = bk.transition_matrix(p, theta)
    state = np.array([EFF.x0, EFF.v0 / beta])
    for j in range(1, run.x.size):
        state = A @ state
        np.testing.assert_allclose([run.x[j], run.v[j] / beta], state, rtol=0, atol=1e-12 * EFF.v0 / beta)


# --------------------------------------------------------------------------------------------------
# Points A-F (Table 2) as in Figs. 5 and 6
# --------------------------------------------------------------------------------------------------

# What Sec. 4 reports: A stable under both models (qualitatively different); B and C are the false
# predictions of the effective-viscous (describing-function) model near the stability limit: B lies
# inside the DF region but is unstable with Coulomb friction (small tau: DF not conservative), C lies
# outside the DF region but Coulomb friction stabilises it (concave envelope, like A and E). D, E, F are
# stable (Fig. 6). Our exact simulation reproduces all twelve verdicts.
PAPER_COULOMB = {"A": "stable", "B": "unstable", "C": "stable", "D": "stable", "E": "stable", "F": "stable"}
PAPER_VISCOUS = {"A": "stable", "B": "stable", "C": "unstable", "D": "stable", "E": "stable", "F": "stable"}


def fmt(a: np.ndarray, n: int = 8) -> str:
    head = " ".join(f"{v:.5f}" for v in a[:n])
    return head + (f" ... {' '.join(f'{v:.5f}' for v in a[-3:])}" if a.size > n else "")


@pytest.mark.parametrize("name", list("ABCDEF"))
def test_points_A_to_F(name: str) -> None:
    pt = bk.TABLE2_POINTS[name]
    c = bk.classify_run(coulomb_run(name))
    v = bk.classify_run(viscous_run(name))
    ec, ev = c.envelope, v.envelope
    print(f"\n{name}: tau = {pt.tau * 1e3:g} ms, kp = {pt.kp:g} Nm/rad")
    print(f"  Coulomb : {c.verdict.value:8s} {c.reason}; envelope {ec.shape()}")
    print(f"    peaks |x| [rad]: {fmt(ec.amplitudes)}")
    print(f"    differences    : {fmt(ec.differences)}")
    print(f"  viscous : {v.verdict.value:8s} {v.reason}; envelope {ev.shape()}")
    print(f"    peaks |x| [rad]: {fmt(ev.amplitudes)}")
    print(f"    ratios         : {fmt(ev.ratios, 4)}")
    assert c.verdict.value == PAPER_COULOMB[name]
    assert v.verdict.value == PAPER_VISCOUS[name]
    # the analytic predictions agree with the simulations at every point
    theta, p = dimensionless(pt)
    assert bk.is_stable_with_friction(p, theta, SIGMA / P.x0) == (PAPER_COULOMB[name] == "stable")
    theta_v, p_v = dimensionless(pt, EFF.b)
    df_stable = bool(bk.is_stable_describing_function(pt.tau, pt.kp, EFF.m, EFF.b_v, EFF.b_c))
    assert df_stable == (PAPER_VISCOUS[name] == "stable")
    # envelopes: viscous -> constant ratio; Coulomb -> constant (D) or growing (A, C, E) decrements
    assert ev.shape() == "exponential"
    z_v = bk.spectral_radius(p_v, theta_v)
    assert np.all(np.abs(ev.ratios[1:] - ev.ratios[1]) < 1e-3)
    if name in "ACE":
        assert ec.shape() == "concave"
        d = ec.differences[:-1] if ec.ends_stuck else ec.differences
        assert np.all(np.diff(d) > 0)  # each half cycle loses more amplitude than the previous one
    if name == "D":
        assert ec.shape() == "linear"
        np.testing.assert_allclose(ec.differences[:-1], 2 * P.fc / pt.kp, rtol=5e-3)  # 2 fc/kp per half cycle
    if name == "B":
        assert ec.shape() == "convex" and np.all(ec.differences < 0)  # growing, ever faster
    assert float(z_v) < 1 if PAPER_VISCOUS[name] == "stable" else float(z_v) > 1
