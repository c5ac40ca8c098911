"""Exact closed loops and signals on any communication grid (issues 17, 19): both engines cut the steps at
the FMUs' FMI 3 time events and at signal breakpoints, the user's grid stays the recorded grid.

References are independent of the FMUs: the exact sampled-friction simulation of Budai & Kovacs
(analytic/budai_kovacs/simulation.py, states at every t_j, propagated here to the recorded points with its own
closed-form slide), the commanded displacement d of Kim & Singh Sec. 8, and polynomial closed forms of a
Coulomb mass under straight-segment forces (tests/test_signals.py).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from frictionfmu import scenario as scn
from frictionfmu.analytic.budai_kovacs.simulation import simulate_sampled_p_control, slide_propagate, time_to_rest
from frictionfmu.master import Master
from frictionfmu.native import NativeMaster
from frictionfmu.runner import run_to_dir
from test_signals import RAMP, T_TRACE, U_TRACE, coulomb_reference

BK = ROOT / "scenarios" / "budai_kovacs_2017"
KS = ROOT / "scenarios" / "kim_singh_2005"
ENGINES = {"fmpy": Master, "native": NativeMaster}


def _run(sc: scn.Scenario, engine: str, version: int, **kw: float) -> tuple[np.ndarray, dict[str, list[str]]]:
    m = ENGINES[engine](sc, fmi_version=version)
    try:
        res = m.run(**kw)
        return res, {i: [t for st, _, t in s.log if st == "WARNING"] for i, s in m.slaves.items()}
    finally:
        m.close()


def _reference_at(m: float, b: float, fc: float, kp: float, tau: float, x0: float, t: np.ndarray) -> np.ndarray:
    """x(t) of the exact sampled P loop (fc = fs): the reference's states at t_j, then its closed-form slide
    from t_j over t - t_j under u_j = -kp x_j (stop, stick or reversal as in the reference)."""
    run = simulate_sampled_p_control(m, b, fc, kp, tau, x0, 0.0, math.ceil(t[-1] / tau) + 1)
    out = np.empty_like(t)
    for i, ti in enumerate(t):
        j = min(math.floor(ti / tau + 1e-9), len(run.x) - 1)
        x, v, dt = float(run.x[j]), float(run.v[j]), ti - j * tau
        u = -kp * x
        while dt > 0.0:
            if v == 0.0 and abs(u) <= fc:
                break
            s = (1 if v > 0 else -1) if v != 0.0 else (1 if u > 0 else -1)
            force = u - fc * s
            tr = time_to_rest(v, force, m, b) if v != 0.0 else math.inf
            if tr >= dt:
                x, v = slide_propagate(x, v, force, m, b, dt)
                break
            x, _ = slide_propagate(x, v, force, m, b, tr)
            v, dt = 0.0, dt - tr
        out[i] = x
    return out


@pytest.mark.parametrize(("point", "tau", "h_of", "stop", "engine"), [
    ("D", 0.33e-3, lambda tau: 1e-3, 0.99, "fmpy"),
    ("D", 0.33e-3, lambda tau: 1e-3, 1.98, "native"),
    ("A", 2e-3, lambda tau: 0.7 * tau, 1.4, "fmpy"),
    ("A", 2e-3, lambda tau: 0.7 * tau, 1.4, "native"),
])
def test_budai_point_on_a_grid_not_dividing_tau_is_exact_with_fmi3(point: str, tau: float, h_of: object,
                                                                  stop: float, engine: str) -> None:
    sc = scn.load(BK / f"point_{point}.toml")
    h = h_of(tau)  # type: ignore[operator]
    res, warnings = _run(sc, engine, 3, stop=stop, step=h)
    p, c = sc.fmus["plant"].parameters, sc.fmus["ctrl"].parameters
    ref = _reference_at(p["m"], p["b"], p["fc"], c["kp"], c["tau"], p["x0"], res["time"])
    assert np.max(np.abs(res["plant.x"] - ref)) < 1e-10
    assert res["ctrl.samples"][-1] == math.floor(stop / tau + 1e-9) + 1  # every t_j, none skipped
    assert np.allclose(np.diff(res["time"]), h, rtol=1e-9, atol=0)  # the recorded grid is the user's
    assert not warnings["ctrl"]  # no sample fell between communication points


def test_budai_point_d_fmi2_keeps_todays_warning_and_approximation() -> None:
    sc = scn.load(BK / "point_D.toml")
    res, warnings = _run(sc, "native", 2, stop=0.99, step=1e-3)
    assert any("longer than the sampling period" in w for w in warnings["ctrl"])
    assert res["ctrl.samples"][-1] == 991  # one sample per communication point, not per tau


def test_closed_loop_is_the_same_on_every_grid_with_fmi3() -> None:
    """Point A (tau = 2 ms) at h = tau/5, 0.7 tau, 3.3 tau: equal at the common recorded times (k 92.4 ms) to
    1e-12 rad and N m (positions, controls), velocities to 1e-12 of their amplitude (about 30 rad/s)."""
    sc = scn.load(BK / "point_A.toml")
    tau, stop = 2e-3, 1.386
    runs = [_run(sc, "native", 3, stop=stop, step=f * tau)[0] for f in (0.2, 0.7, 3.3)]
    common = np.arange(16) * 0.0924
    rows = [[int(np.argmin(np.abs(r["time"] - tc))) for tc in common] for r in runs]
    for r, ix in zip(runs, rows, strict=True):
        assert np.max(np.abs(r["time"][ix] - common)) < 1e-12
    for name in ("plant.x", "plant.v", "ctrl.u", "plant_eff.x", "plant_eff.v", "ctrl_eff.u"):
        base = runs[0][name][rows[0]]
        scale = 1.0 if name.endswith(".x") or name.endswith(".u") else float(np.max(np.abs(base)))  # v ~ 30 rad/s
        for r, ix in zip(runs[1:], rows[1:], strict=True):
            assert np.max(np.abs(r[name][ix] - base)) <= 1e-12 * scale, name


def test_engines_are_bit_identical_with_event_cuts() -> None:
    sc = scn.load(BK / "point_D.toml")
    a, _ = _run(sc, "fmpy", 3, stop=0.2, step=1e-3)
    b, _ = _run(sc, "native", 3, stop=0.2, step=1e-3)
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name]), name


@pytest.mark.parametrize("engine", ["fmpy", "native"])
def test_kim_singh_sec8_compensation_at_1ms_ends_on_d_with_fmi3(engine: str) -> None:
    """The compensation starts at the design's tau (0.0428 s, off the 1 ms grid) and is sampled every Ts
    from there: with FMI 2 the onset waits for the next point (4.2e-8 m error), with FMI 3 it does not."""
    sc = scn.load(KS / "sec8_d10mm.toml")
    d = sc.fmus["ctrl"].parameters["d"]
    res, warnings = _run(sc, engine, 3)
    after = res["time"] >= res["ctrl.t_final"][-1]
    assert np.max(np.abs(res["plant.x1"][after] - d)) < 1e-10
    assert np.all(res["plant.mode"][after] == 0)
    assert not warnings["ctrl"]
    res2, _ = _run(sc, "native", 2)
    assert np.max(np.abs(res2["plant.x1"][res2["time"] >= res2["ctrl.t_final"][-1]] - d)) > 1e-8  # today's


def _ramp_scenario(tmp_path: Path, version: int, step: float, times: tuple[float, ...],
                   values: tuple[float, ...], stop: float) -> Path:
    f = tmp_path / f"ramp{version}.toml"
    params = ", ".join(f"{k} = {v!r}" for k, v in RAMP.items())
    f.write_text(f'[scenario]\nname = "ramp{version}"\nstop = {stop!r}\nstep = {step!r}\nfmi_version = {version}\n'
                 f'[fmus.plant]\nfmu = "FrictionMass"\nparameters = {{ {params} }}\n'
                 f'[[signals]]\nto = "plant.u"\ntimes = {list(times)!r}\nvalues = {list(values)!r}\n'
                 'interpolation = "linear"\n'
                 '[record]\nvariables = ["plant.x", "plant.v", "plant.t_event", "plant.events"]\n'
                 '[[checks]]\nname = "breakaway at fs / rate = 0.75 s"\nkind = "final"\nvariable = "plant.t_event"\n'
                 'expected = 0.75\ntol = 1e-14\n'
                 '[[checks]]\nname = "v(1) = 0.1875 m/s"\nkind = "final"\nvariable = "plant.v"\nexpected = 0.1875\n'
                 'tol = 1e-14\n'
                 '[[checks]]\nname = "x(1) = 1/48 m"\nkind = "final"\nvariable = "plant.x"\n'
                 'expected = 0.020833333333333332\ntol = 1e-14\n')
    return f


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("engine", ["fmpy", "native"])
def test_ramp_through_the_runner_is_exact(tmp_path: Path, version: int, engine: str) -> None:
    """u = 2 t on a 0.1 s grid (0.75 s is not a point): breakaway 0.75 s, v(1) = 0.1875, x(1) = 1/48."""
    f = _ramp_scenario(tmp_path, version, 0.1, (0.0, 1.0), (0.0, 2.0), 1.0)
    oc = run_to_dir(scn.load(f), tmp_path / "out", engine=engine)
    assert oc.status == "PASS", [c for c in oc.checks if not c["passed"]]


@pytest.mark.parametrize("version", [2, 3])
def test_trace_with_several_breakpoints_through_both_engines(version: int, tmp_path: Path) -> None:
    f = _ramp_scenario(tmp_path, version, 0.1, T_TRACE, U_TRACE, 1.5)
    sc = scn.load(f)
    a, _ = _run(sc, "fmpy", version)
    b, _ = _run(sc, "native", version)
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name]), name
    x, v, ev = coulomb_reference(T_TRACE, U_TRACE, 1.0, 1.0, 1.5, a["time"])
    assert len(a) == 16 and a["plant.events"][-1] == len(ev) >= 4
    np.testing.assert_allclose(a["plant.x"], x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a["plant.v"], v, rtol=0, atol=1e-13)


def test_event_points_recorded_on_request_in_both_engines() -> None:
    """[record] events = true: a row also at every sampling instant between the 1 ms grid points; the grid
    rows are those of the run without it, and both engines write the same rows."""
    sc = scn.load(BK / "point_D.toml")
    raw = {**sc.raw, "record": {**sc.raw["record"], "events": True}}
    sce = scn.parse(raw, sc.file)
    grid, _ = _run(sc, "native", 3, stop=0.1, step=1e-3)
    a, _ = _run(sce, "fmpy", 3, stop=0.1, step=1e-3)
    b, _ = _run(sce, "native", 3, stop=0.1, step=1e-3)
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name]), name
    on_grid = np.isin(a["time"], grid["time"])
    assert on_grid.sum() == len(grid)
    for name in grid.dtype.names:
        assert np.array_equal(a[name][on_grid], grid[name]), name
    tj = np.arange(304) * 0.33e-3
    tj = tj[tj <= 0.1]
    assert np.all(np.diff(a["time"]) > 0)
    assert max(float(np.min(np.abs(a["time"] - t))) for t in tj) < 1e-15  # every t_j is a row
    assert len(a) == len(grid) + len(tj) - int(np.sum(np.min(np.abs(tj[:, None] - grid["time"][None, :]), 1) < 1e-14))
