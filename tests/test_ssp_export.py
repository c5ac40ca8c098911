"""``frictionfmu export-ssp`` of the papers' scenarios, loaded as exported by other tools' SSP engines.

- The SSD and every SSV validate against the normative SSP 1.0 schemas (fmpy's copies), each FMU file is
  in the archive once, the annotations state the FMI version of the FMUs, every Connection joins two
  elements, and each Component's binding holds exactly that instance's parameters, names relative.
- libcosim 0.0.6 loads the archive unmodified (``from_ssp_file(path)``: the step comes from the SSD) and
  applies every parameter: each is read back from the running FMUs. Its run is, to the bit, what its
  fixed-step algorithm computes (written out in ssp_engines), and its motion equals our master's
  Jacobi-coupled run (the scheme libcosim implements) on libcosim's time grid, to the bit.
- fmpy's ``simulate_ssp`` runs the same archive with the archive's bindings (read by fmpy) as its parameter
  set, every one read back from its FMUs; its results equal our Jacobi master on fmpy's grid (bk_point_A:
  bit for bit; ks_fig3_5: up to the first step's input, which fmpy leaves at 0.0).
- Where a connection feeds a direct-feedthrough input, the export warns and the SSD says so.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import fmu_file
from frictionfmu import cli
from frictionfmu.scenario import Scenario, load
from frictionfmu.ssp import export_ssp
from frictionfmu.ssp_format import FX_NS, NS, OSP_NS, schema_errors
from lxml import etree
from ssp_engines import (
    archive_parameters,
    compared,
    fmpy_algorithm,
    fmpy_grid,
    jacobi_master,
    libcosim_algorithm,
    libcosim_grid,
    run_fmpy,
    run_libcosim,
)

SCENARIOS = ("bk_point_A", "ks_fig3_5")
MODELS = ("FrictionMass", "SampledPController", "PulseSequencer", "FloatingOscillator")


def _scenario(name: str) -> Scenario:
    return load(cli.resolve_scenario(name))


@pytest.fixture(scope="module")
def archives(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, int], Path]:
    for m in MODELS:
        for v in (2, 3):
            fmu_file(m, v)
    d = tmp_path_factory.mktemp("ssp_export")
    out = {}
    for name in SCENARIOS:
        for v in (2, 3):
            out[name, v] = export_ssp(_scenario(name), d / f"{name}_fmi{v}.ssp", fmi_version=v).path
    return out


def _ssd(path: Path) -> etree._Element:
    with zipfile.ZipFile(path) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("name", SCENARIOS)
def test_archive_validates_and_says_what_engines_read(archives: dict[tuple[str, int], Path], name: str,
                                                      version: int) -> None:
    sc = _scenario(name)
    path = archives[name, version]
    with zipfile.ZipFile(path) as z:
        entries = z.namelist()
        ssd_bytes = z.read("SystemStructure.ssd")
        ssvs = {n: z.read(n) for n in entries if n.endswith(".ssv")}
        fmus = sorted(n for n in entries if n.endswith(".fmu"))
    assert schema_errors(ssd_bytes, "ssd") == []
    for n, doc in ssvs.items():
        assert schema_errors(doc, "ssv") == [], n
    assert fmus == sorted({f"resources/{f.fmu}.fmu" for f in sc.fmus.values()})  # one file per FMU
    ssd = etree.fromstring(ssd_bytes)
    fx = ssd.find(f".//{{{FX_NS}}}Scenario")
    assert fx is not None and fx.get("fmiVersion") == str(version)
    alg = ssd.find(f"{{{NS['ssd']}}}DefaultExperiment//{{{OSP_NS}}}FixedStepAlgorithm")
    assert alg is not None and float(alg.get("baseStepSize")) == sc.step
    de = ssd.find(f"{{{NS['ssd']}}}DefaultExperiment")
    assert (float(de.get("startTime")), float(de.get("stopTime"))) == (sc.start, sc.stop)
    conns = ssd.findall(f".//{{{NS['ssd']}}}Connection")
    assert {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
            for c in conns} == {(*c.src.split("."), *c.dst.split(".")) for c in sc.connections}
    ssd_ns = NS["ssd"]
    for comp in ssd.iter(f"{{{ssd_ns}}}Component"):
        inst = comp.get("name")
        (binding,) = comp.findall(f"{{{ssd_ns}}}ParameterBindings/{{{ssd_ns}}}ParameterBinding")
        ps = etree.fromstring(ssvs[binding.get("source")])
        got = {p.get("name"): float(p[0].get("value").replace("true", "1").replace("false", "0"))
               for p in ps.iter(f"{{{NS['ssv']}}}Parameter")}
        assert got == sc.fmus[inst].parameters, inst


def test_gauss_seidel_connections_are_reported(archives: dict[tuple[str, int], Path],
                                               capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """ctrl.u depends directly on ctrl.x (SampledPController) and on x1, v1 (PulseSequencer): the
    connections into those inputs need the source stepped first."""
    want = {"bk_point_A": {("plant.x", "ctrl.x"), ("plant_eff.x", "ctrl_eff.x")},
            "ks_fig3_5": {("plant.x1", "ctrl.x1"), ("plant.v1", "ctrl.v1")}}
    for name, pairs in want.items():
        ssd = _ssd(archives[name, 2])
        got = {(e.get("from"), e.get("to")) for e in ssd.iter(f"{{{FX_NS}}}NeedsGaussSeidel")}
        assert got == pairs, name
    assert cli.main(["export-ssp", "bk_point_A", "--out", str(tmp_path / "a.ssp")]) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "plant.x -> ctrl.x" in err and "Gauss-Seidel" in err and "export-fmu" in err


def _params(sc: Scenario) -> dict[str, float]:
    return {f"{i}.{k}": v for i, f in sc.fmus.items() for k, v in f.parameters.items()}


@pytest.fixture(scope="module")
def libcosim_runs(archives: dict[tuple[str, int], Path],
                  tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, object]]:
    """Each scenario's archive as libcosim runs it (a child process), every recorded variable, every
    connected input and every parameter read back."""
    out = {}
    for name in SCENARIOS:
        sc = _scenario(name)
        cols = list(dict.fromkeys([*sc.record, *(c.dst for c in sc.connections)]))
        n = round((sc.stop - sc.start) / sc.step)
        out[name] = run_libcosim(archives[name, 2], cols, list(_params(sc)), n, tmp_path_factory.mktemp(name))
    return out


@pytest.mark.parametrize("name", SCENARIOS)
def test_libcosim_loads_as_exported_and_applies_every_parameter(libcosim_runs: dict[str, dict[str, Any]],
                                                                 name: str) -> None:
    """Read back from the running FMUs, every parameter has the scenario's value; the run is what libcosim's
    fixed-step algorithm computes for the scenario (its source, written out in ssp_engines), to the bit."""
    sc = _scenario(name)
    got = libcosim_runs[name]
    assert got["slaves"] == sorted(sc.fmus)
    assert got["params"] == _params(sc)
    assert got["time"][-1] == pytest.approx(sc.stop, abs=1e-9)  # the SSD's step: n steps reach stopTime
    ref = libcosim_algorithm(sc, list(got["values"]))
    for var, col in got["values"].items():
        assert np.array_equal(np.asarray(col), ref[var]), var


@pytest.mark.parametrize("name", SCENARIOS)
def test_libcosim_equals_our_jacobi_master(libcosim_runs: dict[str, dict[str, Any]], name: str) -> None:
    """libcosim's rows are the points after each step: an input holds what it used during that step (our
    master's row before), an output what it gave after it (our master's row after). The reference is our
    master with coupling = "jacobi" on libcosim's grid (integer nanoseconds), initial values propagated
    (libcosim iterates Initialization Mode N times; our master makes one ordered pass)."""
    sc = _scenario(name)
    got = libcosim_runs[name]
    cols = compared(sc)
    ref = jacobi_master(sc, libcosim_grid(sc.start, sc.stop, sc.step), cols, propagate_init=True)
    inputs = {c.dst for c in sc.connections}
    for var in cols:
        want = ref[var][:-1] if var in inputs else ref[var][1:]
        diff = float(np.max(np.abs(np.asarray(got["values"][var]) - want)))
        assert diff == 0.0, (var, diff)


@pytest.mark.parametrize("name", SCENARIOS)
def test_fmpy_runs_the_archive_with_its_bindings(archives: dict[tuple[str, int], Path], name: str) -> None:
    """fmpy's rows are its points t_k with the values after the step from t_k; every connector starts at
    0.0 and nothing reaches an input before the first step. For bk_point_A the reference is fmpy's algorithm
    written out over our FMUs (ssp_engines.fmpy_algorithm): ctrl.x is 0.0 at t0, so the controller's first
    sample is u = -kp (0 - x_ref), where our master's Jacobi loop gives it x(t0) = x0 at t0. In ks_fig3_5 the
    reference is our Jacobi master on fmpy's grid without initial propagation: the plant's first step gets
    the connector's 0.0 where our master's loop gives it u(t0) = A0, the impulse P = A0 h missing (bound as
    in test_ssp.py)."""
    sc = _scenario(name)
    params = archive_parameters(archives[name, 2])
    assert params == _params(sc)
    res, read_back = run_fmpy(archives[name, 2], params, sc.start, sc.stop, sc.step)
    assert read_back == params  # every parameter, read back from fmpy's FMU instances
    cols = [c for c in compared(sc) if c in res.dtype.names]  # fmpy records the connectors
    if name == "bk_point_A":
        want = fmpy_algorithm(sc, cols)
        assert {v: float(np.max(np.abs(res[v] - want[v]))) for v in cols} == dict.fromkeys(cols, 0.0)
        return
    ref = jacobi_master(sc, fmpy_grid(sc.start, sc.stop, sc.step), cols, propagate_init=False)
    assert len(ref) == len(res) + 1
    diffs = {v: float(np.max(np.abs(res[v] - ref[v][1:]))) for v in cols}
    inputs = {c.dst for c in sc.connections}
    exact = [v for v in cols if v.startswith("ctrl.") and v not in inputs] + ["plant.u"]  # design, input
    assert {v: diffs[v] for v in exact} == dict.fromkeys(exact, 0.0)
    m1, m2, k, fc = (sc.fmus["plant"].parameters[x] for x in ("m1", "m2", "k", "fc"))
    mass, omega = m1 + m2, (k * (m1 + m2) / (m1 * m2)) ** 0.5
    impulse = float(res["ctrl.A0"][0]) * sc.step
    bound = impulse * sc.stop / mass + (m2 / m1) * impulse / (mass * omega) + impulse**2 / (mass * fc)
    assert 0.0 < diffs["plant.x1"] <= bound, (diffs["plant.x1"], bound)
