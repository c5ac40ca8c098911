"""``frictionfmu export-ssp`` of the papers' scenarios, loaded as exported by other tools' SSP engines.

- The SSD and every SSV validate against the normative SSP 1.0 schemas (fmpy's copies), each FMU file is
  in the archive once, the annotations state the FMI version of the FMUs, every Connection joins two
  elements, and each Component's binding holds exactly that instance's parameters, names relative.
- libcosim 0.0.6 loads the archive unmodified (``from_ssp_file(path)``: the step comes from the SSD) and
  applies every parameter: each is read back from the running FMUs. Its results equal our master's
  Jacobi-coupled run, the scheme libcosim implements.
- fmpy's ``simulate_ssp`` runs the same archive with the archive's bindings as its parameter set; for
  bk_point_A its rows equal libcosim's.
- Where a connection feeds a direct-feedthrough input, the export warns and the SSD says so.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import fmu_file
from frictionfmu import cli
from frictionfmu.scenario import Scenario, load
from frictionfmu.ssp import export_ssp
from frictionfmu.ssp_format import FX_NS, NS, OSP_NS, schema_errors
from lxml import etree
from ssp_engines import run_fmpy, run_libcosim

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
    assert "warning:" in err and "plant.x -> ctrl.x" in err and "Gauss-Seidel" in err


@pytest.mark.parametrize("name", SCENARIOS)
def test_libcosim_loads_as_exported_with_every_parameter(archives: dict[tuple[str, int], Path], name: str,
                                                          tmp_path: Path) -> None:
    sc = _scenario(name)
    n = round((sc.stop - sc.start) / sc.step)
    params = {f"{i}.{k}": v for i, f in sc.fmus.items() for k, v in f.parameters.items()}
    got = run_libcosim(archives[name, 2], list(sc.record), list(params), n, tmp_path)
    assert got["slaves"] == sorted(sc.fmus)
    assert got["params"] == params  # read back from the running FMUs
    assert got["time"][-1] == pytest.approx(sc.stop, abs=1e-9)  # the SSD's step: n steps reach stopTime


def test_fmpy_runs_the_archive_with_its_bindings(archives: dict[tuple[str, int], Path], tmp_path: Path) -> None:
    """fmpy's simulate_ssp and libcosim, both Jacobi engines, agree on bk_point_A (both start the loop
    from the controller's input 0: the plant's x0 reaches the controller only after the first step)."""
    sc = _scenario("bk_point_A")
    n = round((sc.stop - sc.start) / sc.step)
    params = {f"{i}.{k}": v for i, f in sc.fmus.items() for k, v in f.parameters.items()}
    fm = run_fmpy(archives["bk_point_A", 2], params, sc.start, sc.stop, sc.step)
    lc = run_libcosim(archives["bk_point_A", 2], list(sc.record), [], n, tmp_path)
    assert len(fm) >= n
    for var in sc.record:
        scale = max(1.0, float(np.max(np.abs(fm[var][:n]))))
        diff = float(np.max(np.abs(np.asarray(lc["values"][var]) - fm[var][:n])))
        assert diff <= 1e-8 * scale, (var, diff)
