"""Scenario signals (held, linear, CSV) and the fmpy input helper against closed forms (issue 19).

The reference for a piecewise-linear force on a Coulomb-friction mass (b = 0) is solved here independently
of the FMUs: on each segment v is a quadratic in t, so stop and breakaway instants are polynomial roots.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, fmu_file
from fmpy import simulate_fmu
from frictionfmu import scenario as scn
from frictionfmu.inputs import piecewise_linear

RAMP = dict(m=1.0, b=0.0, fc=1.0, fs=1.5, x0=0.0, v0=0.0)  # u = 2 t: breakaway at fs / 2 = 0.75 s
T_TRACE = (0.0, 0.25, 0.45, 0.8, 1.05, 1.3)  # [s] breakpoints off the 0.1 s grid (0.25, 0.45, 1.05)
U_TRACE = (0.0, 2.4, -0.6, 0.3, 2.9, -2.0)  # [N]: breakaway, stop, stuck, breakaway, stop


def coulomb_reference(t_pts: tuple[float, ...], u_pts: tuple[float, ...], m: float, fc: float, fs: float,
                      t_out: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """x, v at ``t_out`` and the stick/slip event times of m x'' = u(t) - f, from rest at 0, u straight
    between the points (held after the last). Exact: polynomial pieces, events as their roots."""
    segs = [(t_pts[i], t_pts[i + 1], u_pts[i], (u_pts[i + 1] - u_pts[i]) / (t_pts[i + 1] - t_pts[i]))
            for i in range(len(t_pts) - 1)] + [(t_pts[-1], np.inf, u_pts[-1], 0.0)]
    pieces: list[tuple[float, float, float, float, float, float, int]] = []  # (a, b, x, v, u_a, r, s)
    events: list[float] = []
    t, x, v, s = 0.0, 0.0, 0.0, 0  # s: slip direction, 0 stuck
    for a, b, ua, r in segs:
        t = max(t, a)
        while t < b:
            u0 = ua + r * (t - a)
            if s == 0:  # stuck until |u| exceeds fs
                if abs(u0) > fs:
                    s = 1 if u0 > 0 else -1
                    events.append(t)
                    continue
                tb = t + ((fs - u0) / r if r > 0 else (-fs - u0) / r if r < 0 else np.inf)
                end = min(tb, b)
                pieces.append((t, end, x, 0.0, u0, 0.0, 0))
                t = end
                if np.isfinite(tb) and tb <= b:
                    s = 1 if r > 0 else -1
                    events.append(t)
                continue
            acc = u0 - s * fc  # m v(t + d) = m v + acc d + r d^2 / 2
            roots = [float(np.real(z)) for z in np.roots([r / (2 * m), acc / m, v])
                     if abs(np.imag(z)) < 1e-12 and np.real(z) > 1e-13]
            ts = t + min(roots, default=np.inf)
            end = min(ts, b)
            pieces.append((t, end, x, v, u0, r, s))
            if not np.isfinite(end):
                break
            d = end - t
            x += v * d + acc * d * d / (2 * m) + r * d ** 3 / (6 * m)
            v += acc * d / m + r * d * d / (2 * m)
            t = end
            if ts <= b:
                v = 0.0
                events.append(t)
                u1 = ua + r * (t - a)
                s = 0 if abs(u1) <= fs else (1 if u1 > 0 else -1)
    xs, vs = np.empty_like(t_out), np.empty_like(t_out)
    for k, tk in enumerate(t_out):
        a, _, x0, v0, u0, r, s = next(p for p in pieces if p[0] <= tk <= p[1])
        d = tk - a
        if s == 0:
            xs[k], vs[k] = x0, 0.0
        else:
            acc = u0 - s * fc
            xs[k] = x0 + v0 * d + acc * d * d / (2 * m) + r * d ** 3 / (6 * m)
            vs[k] = v0 + acc * d / m + r * d * d / (2 * m)
    return xs, vs, events


def test_reference_solver_reproduces_the_ramp_closed_form() -> None:
    x, v, ev = coulomb_reference((0.0, 1.0), (0.0, 2.0), 1.0, 1.0, 1.5, np.array([1.0]))
    assert ev == [pytest.approx(0.75, abs=1e-15)]
    assert v[0] == pytest.approx(0.1875, abs=1e-15) and x[0] == pytest.approx(1 / 48, abs=1e-15)


def test_linear_signal_value_and_rate() -> None:
    sg = scn.Signal("p.u", (0.0, 1.0, 3.0), (0.0, 2.0, -2.0), "linear")
    assert sg.value(-1.0) == 0.0 and sg.value(0.5) == 1.0 and sg.value(2.0) == 0.0 and sg.value(9.0) == -2.0
    assert sg.rate(0.5) == 2.0 and sg.rate(1.0) == -2.0 and sg.rate(3.0) == 0.0 and sg.rate(-1.0) == 0.0
    held = scn.Signal("p.u", (0.0, 1.0), (5.0, 7.0))
    assert held.value(0.999) == 5.0 and held.value(1.0) == 7.0 and held.rate(0.5) == 0.0


def _parse(tmp_path: Path, signal: str, csv_text: str | None = None) -> scn.Scenario:
    if csv_text is not None:
        (tmp_path / "trace.csv").write_text(csv_text)
    f = tmp_path / "s.toml"
    f.write_text('[scenario]\nname = "s"\nstop = 1.0\nstep = 0.1\n[fmus.p]\nfmu = "FrictionMass"\n'
                 f"[[signals]]\n{signal}\n")
    return scn.load(f)


def test_signal_from_csv_file(tmp_path: Path) -> None:
    with pytest.raises(scn.ScenarioError, match="no column 'time'"):
        _parse(tmp_path, 'to = "p.u"\nfile = "trace.csv"\ncolumn = "F"', "t_s, F\n0, 0\n0.5, 1.5\n1.0, 1.0\n")
    sc = _parse(tmp_path, 'to = "p.u"\nfile = "trace.csv"\ncolumn = "F"\ntime_column = "t_s"\n'
                'interpolation = "linear"\nrate_to = "p.du"')
    sg = sc.signals[0]
    assert sg.times == (0.0, 0.5, 1.0) and sg.values == (0.0, 1.5, 1.0) and sg.rate_to == "p.du"
    assert sg.value(0.25) == 0.75


@pytest.mark.parametrize(("signal", "csv_text", "words"), [
    ('to = "p.u"\nfile = "missing.csv"\ncolumn = "F"', None, ["signals[0].file", "missing.csv", "cannot be read"]),
    ('to = "p.u"\nfile = "trace.csv"\ncolumn = "G"', "time,F\n0,1\n", ["signals[0].column", "row 1", "'G'"]),
    ('to = "p.u"\nfile = "trace.csv"\ncolumn = "F"', "time,F\n0,1\n0.5,x\n", ["signals[0].file", "row 3", "'x'"]),
    ('to = "p.u"\nfile = "trace.csv"\ncolumn = "F"', "time,F\n0,1\n0.5,nan\n", ["row 3", "finite"]),
    ('to = "p.u"\nfile = "trace.csv"\ncolumn = "F"', "time,F\n0,1\n0,2\n", ["row 3", "increase"]),
    ('to = "p.u"\nfile = "trace.csv"\ncolumn = "F"', "time,F\n0,1\n0.5\n", ["row 3", "1 fields"]),
    ('to = "p.u"\nfile = "trace.csv"\ncolumn = "F"', "time,F\n", ["no data rows"]),
    ('to = "p.u"\nfile = "trace.csv"\ncolumn = "F"\ntimes = [0.0]', "time,F\n0,1\n", ["signals[0].times",
                                                                                     "either file"]),
    ('to = "p.u"\ntimes = [0.0]\nvalues = [1.0]\ninterpolation = "cubic"', None, ["signals[0].interpolation",
                                                                                   "hold, linear"]),
    ('to = "p.u"\ntimes = [0.0]\nvalues = [1.0]\nrate_to = "p.du"', None, ["signals[0].rate_to", "linear"]),
    ('to = "p.u"\ntimes = [0.0]\nvalues = [1.0]\ncolumn = "F"', None, ["signals[0].column", "file"]),
])
def test_signal_errors_name_file_key_and_row(tmp_path: Path, signal: str, csv_text: str | None,
                                             words: list[str]) -> None:
    with pytest.raises(scn.ScenarioError) as e:
        _parse(tmp_path, signal, csv_text)
    msg = str(e.value)
    assert "s.toml" in msg
    for w in words:
        assert w in msg, (w, msg)


def test_piecewise_linear_rows() -> None:
    a = piecewise_linear([0.0, 1.0, 2.0], [0.0, 2.0, 2.0])
    assert a.dtype.names == ("time", "u", "du")
    assert [tuple(r) for r in a] == [(0.0, 0.0, 2.0), (1.0, 2.0, 2.0), (1.0, 2.0, 0.0), (2.0, 2.0, 0.0)]
    with pytest.raises(ValueError, match=r"t\[2\]"):
        piecewise_linear([0.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match=r"u\[1\]"):
        piecewise_linear([0.0, 1.0], [0.0, np.nan])


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_ramp_with_helper_is_exact_and_u_only_is_late(version: int, capfd: pytest.CaptureFixture[str]) -> None:
    fmu = str(fmu_file("FrictionMass", version))
    out = ["x", "v", "t_event"]
    r = simulate_fmu(fmu, start_values=RAMP, input=piecewise_linear([0.0, 1.0], [0.0, 2.0]), stop_time=1.0,
                     output_interval=1e-3, output=out)
    assert r["t_event"][-1] == pytest.approx(0.75, abs=1e-14)
    assert r["v"][-1] == pytest.approx(0.1875, abs=1e-14)
    assert r["x"][-1] == pytest.approx(1 / 48, abs=1e-14)
    u_only = np.array([(0.0, 0.0), (1.0, 2.0)], dtype=[("time", "f8"), ("u", "f8")])
    capfd.readouterr()
    r = simulate_fmu(fmu, start_values=RAMP, input=u_only, stop_time=1.0, output_interval=1e-3, output=out)
    assert 'missing input for variable "du"' in capfd.readouterr().out  # the README quotes this warning
    assert r["t_event"][-1] == pytest.approx(0.751, abs=1e-12)  # one output step late, as the README says


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_trace_with_several_breakpoints_matches_closed_form(version: int) -> None:
    r = simulate_fmu(str(fmu_file("FrictionMass", version)), start_values=RAMP,
                     input=piecewise_linear(T_TRACE, U_TRACE), stop_time=1.5, output_interval=0.1,
                     output=["x", "v", "events"])
    x, v, ev = coulomb_reference(T_TRACE, U_TRACE, 1.0, 1.0, 1.5, r["time"])
    assert len(ev) >= 4 and r["events"][-1] == len(ev)
    np.testing.assert_allclose(r["x"], x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(r["v"], v, rtol=0, atol=1e-13)
def test_chirp_scenario_checks_are_the_traces_closed_forms() -> None:
    """The numbers in the measured-trace scenario are the integrals of its CSV (straight segments)."""
    f = ROOT / "scenarios" / "signals" / "chirp_floating_oscillator.toml"
    sc = scn.load(f)
    with (f.parent / "chirp_force.csv").open() as fh:
        rows = list(csv.reader(fh))[1:]
    t = np.array([float(a) for a, _ in rows])
    u = np.array([float(b) for _, b in rows])
    big_t, m = sc.stop, 180.0
    seg = np.diff(t)
    impulse = float(np.sum(seg * (u[1:] + u[:-1]) / 2))  # trapezoid: exact for a linear u
    g = lambda s, us: (big_t - s) * us  # noqa: E731  (T - s) u(s) is quadratic per segment: Simpson is exact
    moment = float(np.sum(seg / 6 * (g(t[:-1], u[:-1]) + 4 * g((t[1:] + t[:-1]) / 2, (u[1:] + u[:-1]) / 2)
                                     + g(t[1:], u[1:]))))
    expected = {c.variable: c.options["expected"] for c in sc.checks if c.kind == "final"}
    assert expected["plant_free.dtheta"] == pytest.approx(impulse / m, abs=1e-15)
    assert expected["plant_free.theta"] == pytest.approx(moment / m, abs=1e-15)
