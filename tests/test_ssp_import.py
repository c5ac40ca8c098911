"""``frictionfmu run model.ssp``: SSP archives through our master.

- export -> import: the papers' scenarios come back as the same Scenario and give bit-identical results;
- an archive written by hand, not shaped by our exporter (one Component binding from an .ssv file, one
  System binding with ``prefix``, inline ParameterValues at both levels, a System binding overriding a
  Component's value, the OSP step annotation only), runs like the equivalent TOML scenario written by hand;
- broken archives fail with an error naming the element and the attribute.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import fmu_file
from frictionfmu import cli
from frictionfmu.master import run_scenario
from frictionfmu.scenario import ScenarioError, load
from frictionfmu.ssp import export_ssp
from frictionfmu.ssp_import import load_ssp


@pytest.mark.parametrize(("name", "version"), [("bk_point_A", 2), ("ks_fig3_5", 2), ("ks_fig3_5", 3)])
def test_export_then_import_gives_identical_results(name: str, version: int, tmp_path: Path) -> None:
    sc = load(cli.resolve_scenario(name))
    path = export_ssp(sc, tmp_path / f"{name}.ssp", fmi_version=version).path
    back = load_ssp(path)
    assert (back.start, back.stop, back.step, back.fmi_version) == (sc.start, sc.stop, sc.step, version)
    assert {i: f.parameters for i, f in back.fmus.items()} == {i: f.parameters for i, f in sc.fmus.items()}
    assert back.connections == sc.connections and back.record == sc.record and back.checks == sc.checks
    ours = run_scenario(sc, fmi_version=version)
    theirs = run_scenario(back)
    assert ours.dtype.names == theirs.dtype.names
    for var in ours.dtype.names:
        assert np.array_equal(ours[var], theirs[var]), var


SIGNALS = """
[scenario]
name = "ramp"
stop = 0.2
step = 0.001

[fmus.plant]
fmu = "FrictionMass"
parameters = {{ m = 1e-4, b = 1e-4, fc = 0.004, fs = 0.006 }}

[[signals]]
to = "plant.u"
times = [0.0, 0.05, 0.15]
values = [0.0, 0.02, -0.01]
interpolation = "{interp}"
{rate}
"""


@pytest.mark.parametrize(("interp", "rate"), [("hold", ""), ("linear", 'rate_to = "plant.du"')])
def test_signal_tables_travel_in_our_annotation(tmp_path: Path, interp: str, rate: str) -> None:
    toml = tmp_path / "ramp.toml"
    toml.write_text(SIGNALS.format(interp=interp, rate=rate))
    sc = load(toml)
    ex = export_ssp(sc, tmp_path / "ramp.ssp")
    assert any("SSP 1.0 cannot hold time tables" in n for n in ex.notes)
    back = load_ssp(ex.path)
    assert back.signals == sc.signals
    ours, theirs = run_scenario(sc), run_scenario(back)
    assert abs(ours["plant.x"][-1]) > 1e-6  # the table moved the mass
    for var in ours.dtype.names:
        assert np.array_equal(ours[var], theirs[var]), var


def test_system_level_bindings_with_prefix_come_back_the_same(tmp_path: Path) -> None:
    sc = load(cli.resolve_scenario("bk_point_A"))
    ex = export_ssp(sc, tmp_path / "sys.ssp", bindings="system")
    assert any("libcosim reads only Component-level bindings" in n for n in ex.notes)
    back = load_ssp(ex.path)
    assert {i: f.parameters for i, f in back.fmus.items()} == {i: f.parameters for i, f in sc.fmus.items()}


SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="hand written">
  <ssd:System name="loop">
    <ssd:ParameterBindings>
      <ssd:ParameterBinding source="params/motor.ssv" prefix="motor."/>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="sys">
            <ssv:Parameters>
              <ssv:Parameter name="pi.kp"><ssv:Real value="0.3"/></ssv:Parameter>
              <ssv:Parameter name="motor.v0"><ssv:Real value="1.5"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="motor" source="fmus/mass.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="v" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="motor inline">
                <ssv:Parameters>
                  <ssv:Parameter name="x0"><ssv:Real value="0.25"/></ssv:Parameter>
                  <ssv:Parameter name="v0"><ssv:Real value="-7"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="pi" source="fmus/controller.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="u" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="params/pi.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="motor" startConnector="x" endElement="pi" endConnector="x"/>
      <ssd:Connection startElement="pi" startConnector="u" endElement="motor" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.5">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.001"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""
MOTOR_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="m">
  <ssv:Parameters>
    <ssv:Parameter name="m"><ssv:Real value="2e-4"/></ssv:Parameter>
    <ssv:Parameter name="b"><ssv:Real value="3e-4"/></ssv:Parameter>
    <ssv:Parameter name="fc"><ssv:Real value="0.008"/></ssv:Parameter>
    <ssv:Parameter name="fs"><ssv:Real value="0.012"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""
PI_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="c">
  <ssv:Parameters>
    <ssv:Parameter name="kp"><ssv:Real value="0.9"/></ssv:Parameter>
    <ssv:Parameter name="tau"><ssv:Real value="0.004"/></ssv:Parameter>
    <ssv:Parameter name="x_ref"><ssv:Real value="0.05"/></ssv:Parameter>
    <ssv:Parameter name="delay"><ssv:Integer value="1"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""
# the same system as a scenario file, by hand: the System's pi.kp = 0.3 and motor.v0 = 1.5 win over the
# Component's kp = 0.9 and v0 = -7 (a higher level takes precedence, SSP 1.0 ParameterBinding)
TOML = """
[scenario]
name = "hand_written"
stop = 0.5
step = 0.001

[fmus.motor]
fmu = "{mass}"
parameters = {{ m = 2e-4, b = 3e-4, fc = 0.008, fs = 0.012, x0 = 0.25, v0 = 1.5 }}

[fmus.pi]
fmu = "{ctrl}"
parameters = {{ kp = 0.3, tau = 0.004, x_ref = 0.05, delay = 1 }}

[[connections]]
from = "motor.x"
to = "pi.x"

[[connections]]
from = "pi.u"
to = "motor.u"

[record]
variables = ["motor.x", "motor.v", "pi.u"]
"""


def _archive(path: Path, ssd: str = SSD, extra: dict[str, str] | None = None, skip: tuple[str, ...] = ()) -> Path:
    files = {"params/motor.ssv": MOTOR_SSV, "params/pi.ssv": PI_SSV, **(extra or {})}
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ssd)
        for n, text in files.items():
            if n not in skip:
                z.writestr(n, text)
        for n, src in (("fmus/mass.fmu", fmu_file("FrictionMass", 2)),
                       ("fmus/controller.fmu", fmu_file("SampledPController", 2))):
            if n not in skip:
                z.write(src, n)
    return path


def test_a_hand_written_archive_runs_like_its_scenario_file(tmp_path: Path) -> None:
    ssp = _archive(tmp_path / "hand.ssp")
    toml = tmp_path / "hand.toml"
    toml.write_text(TOML.format(mass=fmu_file("FrictionMass", 2), ctrl=fmu_file("SampledPController", 2)))
    sc = load_ssp(ssp)
    assert sc.fmus["motor"].parameters == {"m": 2e-4, "b": 3e-4, "fc": 0.008, "fs": 0.012, "x0": 0.25, "v0": 1.5}
    assert sc.fmus["pi"].parameters == {"kp": 0.3, "tau": 0.004, "x_ref": 0.05, "delay": 1.0}
    assert sc.step == 0.001 and sc.stop == 0.5
    want = run_scenario(load(toml))
    got = run_scenario(sc)
    for var in ("motor.x", "motor.v", "pi.u"):
        assert np.array_equal(got[var], want[var]), var
    assert abs(want["motor.x"][-1] - 0.25) > 1e-3  # the loop moved: the parameters matter
    out = tmp_path / "results"
    assert cli.main(["run", str(ssp), "--out", str(out)]) == 0
    assert (out / "hand_written" / "results.csv").exists()


def _broken(tmp_path: Path, old: str, new: str, **kw: object) -> Path:
    assert old in SSD
    return _archive(tmp_path / "broken.ssp", ssd=SSD.replace(old, new, 1), **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize(("old", "new", "skip", "words"), [
    ("", "", ("fmus/mass.fmu",), ["Component[motor]@source", "'fmus/mass.fmu' is not in the archive"]),
    ('<ssd:Connector name="v" kind="output">', '<ssd:Connector name="speed" kind="output">', (),
     ["Connector[speed]@name", "unknown connector", "no variable 'speed'"]),
    ('<ssd:Connector name="x" kind="output"><ssc:Real/>', '<ssd:Connector name="x" kind="output"><ssc:Integer/>', (),
     ["Connector[x]/Integer", "type mismatch", "motor.x is Real"]),
    ('endElement="pi" endConnector="x"', 'endElement="pi" endConnector="v"', (),
     ["Connection[0]@endConnector", "unknown connector", "pi declares no connector 'v'"]),
    ('<ssv:Parameter name="delay"><ssv:Integer value="1"/>', '<ssv:Parameter name="delay"><ssv:Real value="1"/>', (),
     ["params/pi.ssv: Parameter[delay]/Real", "type mismatch", "pi.delay is Integer"]),
    ('<ssv:Parameter name="pi.kp">', '<ssv:Parameter name="pi.gain">', (),
     ["Parameter[pi.gain]@name", "has no variable 'gain'"]),
    ('endElement="pi" endConnector="x"/>', 'endElement="pi" endConnector="x"><ssc:LinearTransformation '
                                           'factor="2"/></ssd:Connection>', (),
     ["Connection[0]/LinearTransformation", "unsupported feature"]),
    ('<ssd:ParameterBinding source="params/pi.ssv"/>',
     '<ssd:ParameterBinding source="params/pi.ssv"><ssd:ParameterMapping source="m.ssm"/></ssd:ParameterBinding>', (),
     ["ParameterBinding[0]/ParameterMapping", "unsupported feature"]),
    ('baseStepSize="0.001"', 'numWorkerThreads="1"', (), ["DefaultExperiment", "no communication step size"]),
    ('<ssd:Connector name="v" kind="output"><ssc:Real/>', '<ssd:Connector name="v" kind="output"><ssc:String/>', (),
     ["Connector[v]/String", "unsupported feature"]),
])
def test_errors_name_the_element_and_attribute(tmp_path: Path, old: str, new: str, skip: tuple[str, ...],
                                               words: list[str]) -> None:
    if old == "" and skip:
        path = _archive(tmp_path / "broken.ssp", skip=skip)
    elif old.startswith("<ssv:Parameter name=\"delay\""):
        path = _archive(tmp_path / "broken.ssp", extra={"params/pi.ssv": PI_SSV.replace(old, new)})
    else:
        path = _broken(tmp_path, old, new)
    with pytest.raises(ScenarioError) as e:
        load_ssp(path)
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    assert str(path) in str(e.value)


def test_nested_system_is_refused_as_unsupported(tmp_path: Path) -> None:
    nested = '<ssd:System name="sub"/>\n      <ssd:Component name="pi"'
    path = _broken(tmp_path, '<ssd:Component name="pi"', nested)
    with pytest.raises(ScenarioError, match=r"Elements/System\[sub\].*unsupported feature"):
        load_ssp(path)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
