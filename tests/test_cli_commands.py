"""``frictionfmu`` subcommands end to end: files written, checks printed, exit codes."""

from __future__ import annotations

import json
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from bk_loop import loop_scenario, write_loop
from conftest import fmu_file
from frictionfmu import cli
from frictionfmu.analyses import AnalysisResult, register
from frictionfmu.checks import CheckResult
from frictionfmu.tables import read_array_csv
from ks_exact import three_pulse_end
from pngcheck import assert_plotted

# Budai & Kovacs point A loop for 0.1 s; sample count and the start value checked exactly
LOOP_CHECKS = """
[record]
variables = ["plant.x", "plant.v", "ctrl.u", "ctrl.samples"]
[[checks]]
name = "one sample per tau"
kind = "final"
variable = "ctrl.samples"
expected = {samples}
tol = 0
[[checks]]
name = "starts at x0"
kind = "at_time"
variable = "plant.x"
time = 0.0
expected = 0.4
tol = 0
"""


def _loop(tmp_path: Path, name: str = "cli_loop", samples: int = 51) -> Path:
    return write_loop(tmp_path / f"{name}.toml",
                      loop_scenario(f'name = "{name}"\npaper = "cli_test"\ndescription = "sampled P loop, 0.1 s"\n'
                                    "stop = 0.1\nstep = 1e-3", LOOP_CHECKS.format(samples=samples)))


def test_every_command_has_help_with_an_example(capsys: pytest.CaptureFixture[str]) -> None:
    for cmd in ("run", "sweep", "design", "chart", "validate", "report", "export-ssp", "export-fmu", "demo"):
        with pytest.raises(SystemExit) as ei:
            cli.main([cmd, "--help"])
        assert ei.value.code == 0
        out = capsys.readouterr().out
        assert f"usage: frictionfmu {cmd}" in out and "example:" in out and f"frictionfmu {cmd}" in out.split(
            "example:")[1], cmd


def test_run_writes_csv_plots_checks_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _loop(tmp_path)
    rc = cli.main(["run", str(f), "--out", str(tmp_path / "res")])
    out = capsys.readouterr().out
    assert rc == 0
    folder = tmp_path / "res" / "cli_loop"
    res = read_array_csv(folder / "results.csv")
    assert res.dtype.names == ("time", "plant.x", "plant.v", "ctrl.u", "ctrl.samples")
    assert len(res) == 101 and res["ctrl.samples"][-1] == 51 and res["plant.x"][0] == 0.4
    np.testing.assert_allclose(res["time"], np.arange(101) * 1e-3, rtol=0, atol=1e-15)
    for png in ("plant.png", "ctrl.png"):
        assert_plotted(folder / png)
    rec = json.loads((folder / "checks.json").read_text())
    assert rec["status"] == "PASS" and rec["simulated"] and len(rec["checks"]) == 2
    assert rec["checks"][0]["got"] == 51.0 and rec["checks"][0]["passed"] is True
    assert "[PASS] one sample per tau: expected 51, got 51" in out


def test_run_exits_nonzero_when_a_check_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _loop(tmp_path, samples=50)
    rc = cli.main(["run", str(f), "--out", str(tmp_path / "res"), "--fmi", "3"])
    out = capsys.readouterr().out
    assert rc == cli.EXIT_FAIL
    assert "[FAIL] one sample per tau: expected 50, got 51" in out and "FMI 3" in out
    rec = json.loads((tmp_path / "res" / "cli_loop" / "checks.json").read_text())
    assert rec["status"] == "FAIL" and rec["fmi_version"] == 3


def test_native_engine_falls_back_with_a_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from frictionfmu.simulation import resolve_engine

    name, msg = resolve_engine("native")
    f = _loop(tmp_path)
    rc = cli.main(["run", str(f), "--out", str(tmp_path / "res"), "--engine", "native"])
    out = capsys.readouterr().out
    assert rc == 0
    if name == "fmpy":
        assert "falling back to the fmpy master" in out and msg in out
    else:
        assert "engine native" in out


@register("cli_test_study")
def _study(sc, ctx) -> AnalysisResult:  # type: ignore[no-untyped-def]
    """A study with no time run of its own: one check and one table of its own."""
    table = ctx.out_dir / "study.csv"
    table.write_text("a,b\n1,2\n")
    want = float(sc.analysis["expect"])
    return AnalysisResult(checks=[CheckResult("study value", "study", f"{want:g}", 2.0, "exact", want == 2.0)],
                          tables=[table], notes=["made by the test"])


@pytest.mark.parametrize("expect", [2.0, 3.0])
def test_analysis_only_scenario_has_no_time_run(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                expect: float) -> None:
    f = _loop(tmp_path)
    text = f.read_text()
    text = text[:text.index("[record]")] + f'[analysis]\nkind = "cli_test_study"\nexpect = {expect}\n'
    f.write_text(text)
    rc = cli.main(["run", str(f), "--out", str(tmp_path / "res")])
    out = capsys.readouterr().out
    folder = tmp_path / "res" / "cli_loop"
    assert not (folder / "results.csv").exists()
    rec = json.loads((folder / "checks.json").read_text())
    assert rec["simulated"] is False and rec["tables"] == ["study.csv"] and rec["notes"] == ["made by the test"]
    assert [c["source"] for c in rec["checks"]] == ["analysis"]
    assert "study only" in out
    assert rc == (0 if expect == 2.0 else cli.EXIT_FAIL)


def test_design_prints_amplitudes_and_checks(capsys: pytest.CaptureFixture[str]) -> None:
    """The printed design, checked by an independent formulation: the floating oscillator (Eq. 1-2) driven by
    the printed amplitudes, integrated exactly (matrix exponential of the linear system, friction fc on the
    sliding mass 1), must end at rest at d at the printed Tf with mass 1 sliding forward all the way."""
    m1, m2, omega, fc, d, T = 80.0, 100.0, 50.0, 111.0, 0.1, (0.1, 0.2, 0.3)
    rc = cli.main(["design", "--m1", "80", "--m2", "100", "--omega", "50", "--fc", "111", "--fs", "137",
                   "--u-max", "1000", "--d", "0.1", "--T", "0.1", "0.2", "0.3"])
    out = capsys.readouterr().out
    assert rc == 0
    A = [float(re.search(rf"A{j} = ([-0-9.e+]+) N", out).group(1)) for j in range(4)]  # type: ignore[union-attr]
    tf = float(re.search(r"final time Tf = ([0-9.e+-]+) s", out).group(1))  # type: ignore[union-attr]
    k = omega**2 * m1 * m2 / (m1 + m2)  # Eq. 8
    assert abs(A[0] - A[1] + A[2] - A[3]) < 1e-5  # the input is off after T3
    z, v1_min = three_pulse_end(m1, m2, k, fc, A, T, tf)
    assert z[0] == pytest.approx(d, abs=1e-6) and z[2] == pytest.approx(d, abs=1e-6)  # both masses at d
    assert abs(z[1]) < 1e-6 and abs(z[3]) < 1e-6  # at rest at Tf
    assert v1_min > 0.0  # mass 1 slides forward on (0, Tf): the friction force was fc throughout
    assert max(abs(A[0]), abs(A[0] - A[1]), abs(A[0] - A[1] + A[2])) <= 1000.0 and A[0] > 137.0  # Eq. 27
    assert out.count("[PASS]") >= 5 and "[FAIL]" not in out and "feasible: yes" in out


def test_design_reports_an_infeasible_move(capsys: pytest.CaptureFixture[str]) -> None:
    # a peak input below the static friction: no three-pulse design can break away (A0 > fs fails)
    rc = cli.main(["design", "--omega", "50", "--u-max", "120", "--d", "0.1", "--T", "0.1", "0.2", "0.3"])
    out = capsys.readouterr().out
    assert rc == cli.EXIT_FAIL
    assert "[FAIL]" in out and "feasible: no" in out


def test_design_searches_past_the_paper_iteration_in_the_fig7_band(capsys: pytest.CaptureFixture[str]) -> None:
    """At 80 rad/s the paper's iteration cycles (issue 16); the command reports the PulseSequencer's own search,
    whose design is the least-Tc feasible one of the independent Python formulation."""
    from frictionfmu.analytic import kim_singh as ks

    rc = cli.main(["design", "--d", "0.1", "--T", "0.04", "0.08", "0.12", "--omega", "80"])
    out = capsys.readouterr().out
    py = ks.design_three_pulse(ks.TABLE1.with_omega(80.0), 0.1, ks.FIG6_TIMES, feasible_only=True)
    assert rc == 0 and f"final time {py.Tf:.9g} s (status 0)" in out and f"A0 = {py.A[0]:.6g}"[:12] in out


def test_design_usage_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["design", "--k", "1e5", "--omega", "50", "--d", "0.1", "--T", "0.1", "0.2", "0.3"]) == 2
    assert cli.main(["design", "--d", "0.1", "--T", "0.1", "0.2"]) == 2
    err = capsys.readouterr().err
    assert "usage: frictionfmu design" in err and "three switching times" in err


def test_design_stiction_profile(capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli.main(["design", "--omega", "50", "--d", "0.001", "--T", "0.005", "0.01", "0.09", "--T4", "0.1"])
    out = capsys.readouterr().out
    assert rc == 0 and "stiction-aware" in out and "mass 1 at rest at tau" in out and "[FAIL]" not in out


def test_validate_passes_built_fmus_and_flags_a_broken_one(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    good = fmu_file("SampledPController", 2)
    assert cli.main(["validate", str(good)]) == 0
    broken = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(broken, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'causality="output"', b'causality="outptu"', 1)
            zout.writestr(item, data)
    capsys.readouterr()
    assert cli.main(["validate", str(good), str(broken)]) == cli.EXIT_FAIL
    out = capsys.readouterr().out
    assert f"[PASS] {good}" in out and f"[FAIL] {broken}" in out and "1 of 2 FMUs valid" in out


def test_chart_draws_three_figures(tmp_path: Path) -> None:
    assert cli.main(["chart", "--out", str(tmp_path)]) == 0
    pngs = sorted((tmp_path / "charts").glob("*.png"))
    assert [p.name for p in pngs] == ["budai_kovacs_fig1.png", "budai_kovacs_fig3.png", "budai_kovacs_fig4.png"]
    for p in pngs:
        assert_plotted(p, min_colours=2)


def test_report_and_demo(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scen = tmp_path / "scenarios" / "cli_test"
    scen.mkdir(parents=True)
    ok = _loop(scen, "demo_ok")
    ok.write_text(ok.read_text() + '[sweep]\nmode = "grid"\nmetrics = ["final(plant.x)"]\n'
                  '[sweep.parameters."ctrl.kp"]\nvalues = [0.2, 0.4]\n')
    _loop(scen, "demo_fail", samples=7)
    (scen / "demo_broken.toml").write_text("[scenario]\nname = 'x'\nstpo = 1\n")
    (scen / "zz_same_name.toml").write_text(ok.read_text())  # a second file named demo_ok: not run over it
    out_dir = tmp_path / "results"
    rc = cli.main(["demo", "--scenarios", str(tmp_path / "scenarios"), "--out", str(out_dir), "--workers", "0"])
    out = capsys.readouterr().out
    assert rc == cli.EXIT_FAIL
    assert "summary: 1 of 4 scenarios pass" in out
    assert "FAIL: demo_fail" in out and "ERROR: demo_broken" in out and "ERROR: zz_same_name" in out
    assert "'demo_ok' is already the name of" in out
    page = (out_dir / "index.html").read_text()
    for name in ("demo_ok", "demo_fail", "demo_broken"):
        assert f'id="scenario-{name}"' in page
    assert 'data-status="FAIL"' in page and "scenario.stpo: unknown key" in page
    assert "http://" not in page and "https://" not in page
    assert 'src="demo_ok/plant.png"' in page and 'src="charts/budai_kovacs_fig4.png"' in page
    assert "Sweep (grid): 2 runs" in page and 'src="demo_ok/sweep_map.png"' in page
    assert "sweep 2/2 runs" in out
    shutil.rmtree(out_dir / "demo_fail")
    assert cli.main(["report", "--out", str(out_dir)]) == 0
    assert 'id="scenario-demo_fail"' not in (out_dir / "index.html").read_text()


def test_checked_variables_are_recorded_without_a_record_table(tmp_path: Path) -> None:
    f = _loop(tmp_path)
    text = f.read_text()
    f.write_text(text.replace('[record]\nvariables = ["plant.x", "plant.v", "ctrl.u", "ctrl.samples"]\n', ""))
    assert cli.main(["run", str(f), "--out", str(tmp_path / "res")]) == 0
    res = read_array_csv(tmp_path / "res" / "cli_loop" / "results.csv")
    names = set(res.dtype.names or ())
    assert "ctrl.samples" in names  # an Integer output: recorded because a check names it
    assert {"plant.x", "plant.v", "plant.a", "ctrl.u", "ctrl.x_sampled"} <= names  # the default: Real outputs
