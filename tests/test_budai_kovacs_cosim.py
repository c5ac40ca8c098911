"""Budai & Kovács (2017) by co-simulation: SampledPController -> FrictionMass against the paper and against
the exact reference simulator.

Run with ``pytest -s`` to see the envelope sequences (Coulomb differences, viscous ratios) and the map's
agreement fractions printed for the report.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import fmu_file, missing_tool
from frictionfmu import scenario
from frictionfmu.analyses import AnalysisContext, run_analysis
from frictionfmu.analyses.bk_events import reconstruct
from frictionfmu.analyses.bk_runs import (
    MAP_SCENARIO,
    classify_point,
    loop_parameters,
)
from frictionfmu.analytic import budai_kovacs as bk
from frictionfmu.scenario import ScenarioError
from frictionfmu.simulation import resolve_engine
from frictionfmu.simulation import simulate_array as run_scenario_with
from frictionfmu.tables import read_rows
from pngcheck import assert_plotted
from scipy.linalg import expm
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios" / "budai_kovacs_2017"
P, EFF = bk.TABLE1, bk.TABLE1_EFFECTIVE

# Sec. 4 and Figs. 5-6 (see also tests/test_budai_kovacs_analytic.py): the effective-viscous model's false
# predictions are B (stable by DF, unstable with Coulomb friction) and C (the reverse).
PAPER_COULOMB = {"A": "stable", "B": "unstable", "C": "stable", "D": "stable", "E": "stable", "F": "stable"}
PAPER_VISCOUS = {"A": "stable", "B": "stable", "C": "unstable", "D": "stable", "E": "stable", "F": "stable"}
LOOPS = {"coulomb": ("plant", "ctrl"), "viscous": ("plant_eff", "ctrl_eff")}
ENGINE = resolve_engine("auto")[0]  # the C loop when it compiles here, else the fmpy master


@pytest.fixture(scope="module", autouse=True)
def _fmus_built() -> None:
    for v in (2, 3):
        fmu_file("FrictionMass", v)
        fmu_file("SampledPController", v)


def got(checks: list, fragment: str) -> float:
    """The measured value of the one check whose name contains ``fragment``."""
    hits = [c for c in checks if fragment in c.name]
    assert len(hits) == 1, [c.name for c in checks]
    return float(hits[0].got)


def frictionless_limit(tau: float, m: float, b: float) -> float:
    """The gain at which the sampled loop m x'' + b x' = -kp x(t_j) (zero-order hold) loses stability, by an
    independent formulation: the ZOH discretisation by the matrix exponential of the augmented system, its
    spectral radius, and a root in kp (no closed form of the paper's)."""
    def radius(kp: float) -> float:
        M = np.array([[0.0, 1.0, 0.0], [0.0, -b / m, 1.0 / m], [0.0, 0.0, 0.0]])
        E = expm(M * tau)  # (x, v) and the held force u
        Phi = E[:2, :2] + np.outer(E[:2, 2], [-kp, 0.0])  # u = -kp x_j
        return float(np.max(np.abs(np.linalg.eigvals(Phi)))) - 1.0

    return brentq(radius, 1e-6, 50.0, xtol=1e-14)


def point_scenario(name: str) -> scenario.Scenario:
    return scenario.load(SCEN / f"point_{name}.toml")


def fmt(a: np.ndarray, n: int = 8, digits: int = 5) -> str:
    f = f"{{:.{digits}f}}"
    body = " ".join(f.format(v) for v in a[:n])
    return body + (f" ... {' '.join(f.format(v) for v in a[-3:])}" if a.size > n else "")


# --------------------------------------------------------------------------------------------------
# (a) the co-simulation is the map of Eq. 3
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("version", [2, 3])
def test_cosim_between_reversals_equals_iterated_map(version: int) -> None:
    """At the sampling instants, the co-simulated Coulomb loop is Eq. 3 iterated from the same state over
    every stretch without plant events (1e-12 relative); the communication step is tau/4."""
    sc = point_scenario("B")
    lp = loop_parameters(sc)
    k, n = 4, 400  # 400 samples of point B: 0.5 s, the amplitude growing
    res = run_scenario_with(sc, version, "fmpy", step=lp.tau / k, stop=n * lp.tau)
    beta = lp.b / lp.m
    theta = float(bk.dimensionless_time(lp.tau, lp.b, lp.m))
    p = float(bk.dimensionless_gain(lp.kp, lp.b, lp.m))
    sigma = float(bk.dimensionless_friction(lp.fc, lp.b, lp.m))
    idx = np.arange(n + 1) * k
    assert np.allclose(res["time"][idx], np.arange(n + 1) * lp.tau, rtol=0, atol=1e-12)
    x, v = res["plant.x"][idx], res["plant.v"][idx]
    events, mode = res["plant.events"][idx], res["plant.mode"][idx]
    assert np.all(res["ctrl.u"][idx] == -lp.kp * x)  # u_j = -kp x(t_j), held over the sample
    scale = np.array([np.max(np.abs(x)), np.max(np.abs(v)) / beta])
    checked, worst, j = 0, 0.0, 0
    while j < n:
        if events[j + 1] != events[j] or mode[j] == 0:
            j += 1
            continue
        i = j
        state = np.array([x[j], v[j] / beta])
        while i < n and events[i + 1] == events[i] and mode[i] == mode[j]:
            state = bk.sampled_map(state, p, theta, sigma, float(mode[j]))
            err = np.abs(state - [x[i + 1], v[i + 1] / beta]) / scale
            worst = max(worst, float(err.max()))
            assert np.all(err <= 1e-12), (i, state, x[i + 1], v[i + 1] / beta)
            checked += 1
            i += 1
        j = i
    print(f"\nFMI {version}: {checked} of {n} samples checked against Eq. 3, max relative error {worst:.2e}")
    assert checked > 0.8 * n
    # the plant counted the reference simulator's events (a breakaway, then reversals), no more, no less
    ref = bk.simulate_sampled_p_control(lp.m, lp.b, lp.fc, lp.kp, lp.tau, lp.x0, lp.v0, n)
    assert events[-1] == len(ref.event_kind) and ref.event_kind.count(bk.EventKind.REVERSAL) >= 10

    # the effective-viscous loop (fc = 0) is the linear map x_{j+1} = A x_j over the whole run
    lv = loop_parameters(sc, *LOOPS["viscous"])
    beta_v = lv.b / lv.m
    A = bk.transition_matrix(float(bk.dimensionless_gain(lv.kp, lv.b, lv.m)),
                             float(bk.dimensionless_time(lv.tau, lv.b, lv.m)))
    xv, vv = res["plant_eff.x"][idx], res["plant_eff.v"][idx] / beta_v
    state = np.array([lv.x0, lv.v0 / beta_v])
    scale_v = np.array([np.max(np.abs(xv)), np.max(np.abs(vv))])
    for i in range(1, n + 1):
        state = A @ state
        assert np.all(np.abs(state - [xv[i], vv[i]]) <= 1e-12 * scale_v), i


def test_step_size_only_sets_the_output_resolution() -> None:
    """tau/1 and tau/5 give the same states at the sampling instants (the plant is exact)."""
    sc = point_scenario("A")
    lp = loop_parameters(sc)
    n = 300
    a = run_scenario_with(sc, 2, "fmpy", step=lp.tau, stop=n * lp.tau)
    b = run_scenario_with(sc, 2, "fmpy", step=lp.tau / 5, stop=n * lp.tau)
    for var in ("plant.x", "plant.v", "plant_eff.x", "plant_eff.v"):
        ya, yb = a[var], b[var][::5]
        assert np.max(np.abs(ya - yb)) <= 1e-12 * np.max(np.abs(ya)), var


# --------------------------------------------------------------------------------------------------
# (b), (c) points A-F, both models
# --------------------------------------------------------------------------------------------------


def loop_runs(name: str, engine: str, version: int = 2, k: int | None = None) -> dict[str, tuple]:
    """Co-simulated and reference runs of both loops of a point (step tau/k; default the scenario's)."""
    sc = point_scenario(name)
    lp0 = loop_parameters(sc)
    res = run_scenario_with(sc, version, engine, step=None if k is None else lp0.tau / k)
    out = {}
    for model, (plant, ctrl) in LOOPS.items():
        lp = loop_parameters(sc, plant, ctrl)
        loop = reconstruct(res, lp.m, lp.b, lp.fc, lp.kp, lp.tau, plant, ctrl)
        ref = bk.simulate_sampled_p_control(lp.m, lp.b, lp.fc, lp.kp, lp.tau, lp.x0, lp.v0, loop.run.t.size - 1)
        out[model] = (loop, ref, lp)
    return out


@pytest.mark.parametrize("name", list("ABCDEF"))
def test_points_classified_as_the_paper_says(name: str) -> None:
    runs = loop_runs(name, ENGINE)
    pt = bk.TABLE2_POINTS[name]
    print(f"\n{name}: tau = {pt.tau * 1e3:g} ms, kp = {pt.kp:g} N m/rad ({ENGINE} engine)")
    for model, paper in (("coulomb", PAPER_COULOMB), ("viscous", PAPER_VISCOUS)):
        loop, ref, _ = runs[model]
        got, want = bk.classify_run(loop.run), bk.classify_run(ref)
        env, env_ref = got.envelope, want.envelope
        print(f"  {model:8s}: {got.verdict.value:8s} {got.reason}; envelope {env.shape()}")
        assert got.verdict.value == paper[name]
        assert want.verdict == got.verdict
        # the co-simulated peaks are the exact reference simulator's
        assert env.peaks.size == env_ref.peaks.size
        np.testing.assert_allclose(env.t, env_ref.t, rtol=0, atol=1e-12)
        np.testing.assert_allclose(env.peaks, env_ref.peaks, rtol=0, atol=1e-10 * np.max(env_ref.amplitudes))
        assert loop.residual <= 1e-12
        if model == "coulomb":  # the plant's own event times are the velocity zeros we locate
            assert loop.event_time_error <= 1e-12 and loop.event_step_mismatch == 0
            assert (loop.run.stuck_forever_at is not None) == (paper[name] == "stable")
        else:
            assert math.isnan(loop.event_time_error)  # fc = fs = 0: the plant has no events


@pytest.mark.parametrize("name", list("ACDE"))
def test_envelopes_coulomb_differences_vs_viscous_ratios(name: str) -> None:
    """Coulomb friction: amplitudes fall by growing steps (concave; linear at D, 2 fc/kp per half cycle);
    effective viscous damping: they fall by a constant ratio (exponential)."""
    runs = loop_runs(name, ENGINE)
    ec = bk.envelope(runs["coulomb"][0].run)
    ev = bk.envelope(runs["viscous"][0].run)
    lp = runs["coulomb"][2]
    print(f"\n{name}: Coulomb amplitudes [rad]  {fmt(ec.amplitudes)}")
    print(f"{name}: Coulomb differences [rad] {fmt(ec.differences)}")
    print(f"{name}: viscous amplitudes [rad]  {fmt(ev.amplitudes)}")
    print(f"{name}: viscous ratios            {fmt(ev.ratios, 6, 6)}")
    d = ec.differences[:-1] if ec.ends_stuck else ec.differences  # the last half cycle is cut by sticking
    if name == "D":
        assert ec.shape() == "linear"
        np.testing.assert_allclose(d, 2 * lp.fc / lp.kp, rtol=5e-3)
    else:
        assert ec.shape() == "concave"
        assert np.all(np.diff(d) > 0)
    assert ev.shape() == "exponential"
    assert np.ptp(ev.ratios[1:]) < 1e-3 * np.mean(ev.ratios[1:])
    lv = runs["viscous"][2]
    z = float(bk.spectral_radius(bk.dimensionless_gain(lv.kp, lv.b, lv.m), bk.dimensionless_time(lv.tau, lv.b, lv.m)))
    # a half cycle of the linear loop multiplies the amplitude by about |z|^(samples per half cycle)
    half = np.mean(np.diff(ev.t)) / lv.tau
    assert np.mean(ev.ratios[1:]) == pytest.approx(z**half, rel=2e-3)


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_master_and_native_loop_agree_on_the_points(version: int) -> None:
    """The fmpy master (step = tau) gives the native loop's trajectories bit for bit."""
    if ENGINE != "native":
        missing_tool("frictionfmu.native is not available here (a C compiler and cffi are needed)")
    for name in "BCE":
        sc = point_scenario(name)
        lp = loop_parameters(sc)
        a = run_scenario_with(sc, version, "fmpy", step=lp.tau)
        b = run_scenario_with(sc, version, "native", step=lp.tau)
        for var in a.dtype.names or ():
            assert np.array_equal(a[var], b[var]), (name, var)


def test_point_study_checks_pass(tmp_path: Path) -> None:
    sc = point_scenario("C")
    r = run_analysis(sc, AnalysisContext(out_dir=tmp_path, fmi_version=3, engine=ENGINE))
    for c in r.checks:
        print(c.row())
    assert r.checks and all(c.passed for c in r.checks)
    # key numbers against independent values: Eq. 10 from the scenario's own fc and v0, and Table 1's print
    fc, v0 = sc.fmus["plant"].parameters["fc"], sc.fmus["plant_eff"].parameters["v0"]
    b_c = got(r.checks, "effective damping")
    assert b_c == pytest.approx(4.0 * fc / (math.pi * v0), rel=1e-6)  # the scenario's b is Table 1's 5 digits
    assert b_c == pytest.approx(0.41187e-3, rel=1e-9)
    assert got(r.checks, "Coulomb friction: co-simulated peaks") <= 1e-12  # the exact reference simulator
    assert got(r.checks, "Coulomb friction: co-simulated states follow") <= 1e-12  # the closed form of Eq. 3
    assert {p.name for p in r.plots} == {"point_C.png"}
    for p in r.plots:
        assert_plotted(p, min_colours=2)  # the Coulomb and the viscous loop
    rows = read_rows(tmp_path / "point_C_peaks.csv")
    assert {r_["model"] for r_ in rows} == {"coulomb", "viscous"}
    # a wrong verdict in the scenario makes the study's check fail
    sc.analysis["coulomb"] = "unstable"
    bad = run_analysis(sc, AnalysisContext(out_dir=tmp_path, fmi_version=2, engine=ENGINE))
    failed = [c for c in bad.checks if not c.passed]
    assert len(failed) == 1 and "verdict" in failed[0].name


# --------------------------------------------------------------------------------------------------
# (d) the map
# --------------------------------------------------------------------------------------------------


def test_quick_map_equals_reference_point_for_point(tmp_path: Path) -> None:
    sc = scenario.load(MAP_SCENARIO)
    r = run_analysis(sc, AnalysisContext(out_dir=tmp_path, fmi_version=2, engine=ENGINE, quick=True))
    for n in r.notes:
        print(n)
    rows = read_rows(tmp_path / "stability_map.csv")
    n_q = int(sc.analysis["quick_n"])
    assert len(rows) == n_q * n_q and not any(row["error"] for row in rows)
    lp = loop_parameters(sc)
    horizon = float(sc.analysis["horizon"])
    sigma_x0 = float(bk.dimensionless_friction(lp.fc, lp.b, lp.m)) / lp.x0
    n_agree = n_decided = 0
    verdicts = set()
    for row in rows:
        tau, kp = row["tau"], row["kp"]
        run = bk.simulate_sampled_p_control(lp.m, lp.b, lp.fc, kp, tau, lp.x0, lp.v0, round(horizon / tau))
        ref = bk.classify_run(run).verdict.value
        assert row["sim_verdict"] == ref, (tau, kp, row["sim_reason"])
        verdicts.add(ref)
        theta = float(bk.dimensionless_time(tau, lp.b, lp.m))
        p = float(bk.dimensionless_gain(kp, lp.b, lp.m))
        eq24 = "stable" if bk.is_stable_with_friction(p, theta, sigma_x0) else "unstable"
        assert row["eq24"] == eq24
        if ref != "undecided":
            n_decided += 1
            n_agree += eq24 == ref
    assert verdicts >= {"stable", "unstable"}  # the grid straddles the boundary
    frac = n_agree / n_decided
    print(f"Eq. 24 agrees with the co-simulated map at {n_agree} of {n_decided} decided points ({100 * frac:.2f} %)")
    assert any(f"Eq. 24 agrees with the co-simulation at {n_agree} of {n_decided}" in n for n in r.notes)
    assert all(c.passed for c in r.checks), [c.row() for c in r.checks if not c.passed]
    assert sum(c.name.startswith("stability limit at tau") for c in r.checks) == 1  # quick: one bisection
    assert_plotted(tmp_path / "stability_map.png", min_colours=2)


@pytest.mark.parametrize("version", [2, 3])
def test_map_point_engines_agree(version: int) -> None:
    """The per-point function gives the same verdict through the fmpy master and the native loop, and the
    reference simulator's."""
    lp = loop_parameters(scenario.load(MAP_SCENARIO))
    engines = ["fmpy", "native"] if ENGINE == "native" else ["fmpy"]
    for tau, kp in ((4.0e-3, 0.3), (3.0e-3, 0.45), (2.5e-3, 0.2)):
        got = {e: classify_point(tau, kp, version, e) for e in engines}
        ref = bk.classify_run(bk.simulate_sampled_p_control(lp.m, lp.b, lp.fc, kp, tau, lp.x0, lp.v0,
                                                               round(2.0 / tau)))
        for e, g in got.items():
            assert g.verdict == ref.verdict.value, (e, tau, kp)
            assert g.extrema == ref.envelope.amplitudes.size


def test_charts_study(tmp_path: Path) -> None:
    sc = scenario.load(SCEN / "charts.toml")
    r = run_analysis(sc, AnalysisContext(out_dir=tmp_path, quick=True))
    for c in r.checks:
        print(c.row())
    assert len(r.checks) == 8 and all(c.passed for c in r.checks)
    # point D (tau = 0.33 ms, kp = 0.6 N m/rad) against the frictionless limit found independently
    kp_lim = frictionless_limit(0.33e-3, P.m, P.b)
    assert kp_lim == pytest.approx(0.6061, abs=5e-5)  # as the study prints it
    assert got(r.checks, "point D lies on the frictionless") == pytest.approx((0.6 - kp_lim) / kp_lim, abs=1e-9)
    assert sorted(p.name for p in r.plots) == ["fig1_frictionless.png", "fig3_dimensionless.png",
                                               "fig4_stability_chart.png"]
    for p in r.plots:
        assert_plotted(p, min_colours=2)
    rows = read_rows(tmp_path / "fig4_boundaries.csv")
    assert all(r_["kp_eq24"] > r_["kp_frictionless"] for r_ in rows if r_["tau_ms"] < 3.0)


# --------------------------------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------------------------------


def test_bad_input_is_named() -> None:
    sc = point_scenario("A")
    sc.fmus["plant"].parameters["fs"] = 0.02
    with pytest.raises(ScenarioError, match=r"fmus\.plant\.parameters\.fs.*must be fc"):
        loop_parameters(sc)
    sc = point_scenario("A")
    with pytest.raises(ScenarioError, match=r"fmus\.nope.*instances"):
        loop_parameters(sc, "nope")
    sc.analysis["point"] = "G"
    with pytest.raises(ScenarioError, match=r"analysis\.point.*one of"):
        run_analysis(sc, AnalysisContext(out_dir=Path("/tmp")))
    sc.analysis["point"] = "B"  # the scenario's tau and kp are point A's
    with pytest.raises(ScenarioError, match=r"not point B"):
        run_analysis(sc, AnalysisContext(out_dir=Path("/tmp")))
    with pytest.raises(ValueError, match=r"kp = -1"):
        classify_point(1e-3, -1.0)
    with pytest.raises(ValueError, match=r"steps_per_sample"):
        classify_point(1e-3, 0.5, steps_per_sample=0)
    m = scenario.load(MAP_SCENARIO)
    m.analysis["kp_max"] = 0.01
    with pytest.raises(ScenarioError, match=r"analysis\.kp_max.*must be > 0\.05"):
        run_analysis(m, AnalysisContext(out_dir=Path("/tmp"), quick=True))
