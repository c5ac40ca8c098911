"""FMI 3.0 co-simulation Event Mode of our FMUs (issue 17), called directly through fmpy's FMU3Slave.

The controllers announce their time events through fmi3UpdateDiscreteStates (nextEventTime) and, with
earlyReturnAllowed, stop fmi3DoStep on them. Expected instants come from the parameters (t_j = j tau; the
stiction profile's T1..T4, its published stop time tau and the Eq. 68 samples tau + n Ts), not from the FMU.
fmi-sim (Rust, its own strict XML parser and event loop) runs a controller alone as an outside importer.
"""

from __future__ import annotations

import csv
import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path
from typing import Any

import pytest
from conftest import MODELS, fmi_sim, fmu_file
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from frictionfmu import scratch

SEC8 = dict(m1=80.0, m2=100.0, k=111111.11111111111, fc=111.0, fs=137.0, u_max=1000.0, d=0.01, T1=0.01, T2=0.02,
            T3=0.06, T4=0.08, profile=1, compensation=1, Ts=1e-3)


class Raw:
    """One FMI 3 instance of ours, by variable name."""

    def __init__(self, name: str, event_mode: bool, early_return: bool = False) -> None:
        path = fmu_file(name, 3)
        md = read_model_description(str(path))
        self.vars = {v.name: v for v in md.modelVariables}
        self.log: list[str] = []
        self.f = FMU3Slave(guid=md.guid, unzipDirectory=str(scratch.unzip(path, "fmu")), modelIdentifier=name,
                           instanceName=name)
        self.f.instantiate(eventModeUsed=event_mode, earlyReturnAllowed=early_return,
                           logMessage=lambda env, st, cat, msg: self.log.append(msg.decode()))

    def set(self, **values: float) -> None:
        for k, x in values.items():
            v = self.vars[k]
            if v.type == "Float64":
                self.f.setFloat64([v.valueReference], [float(x)])
            else:
                self.f.setInt32([v.valueReference], [int(x)])

    def get(self, k: str) -> float:
        v = self.vars[k]
        return float((self.f.getFloat64 if v.type == "Float64" else self.f.getInt32)([v.valueReference])[0])

    def init(self, start: float, stop: float, **params: float) -> None:
        self.set(**params)
        self.f.enterInitializationMode(startTime=start, stopTime=stop)
        self.f.exitInitializationMode()

    def update(self) -> tuple[bool, float]:
        need, term, _, _, defined, te = self.f.updateDiscreteStates()
        assert not need and not term
        return bool(defined), float(te)


@pytest.mark.parametrize("name", MODELS)
def test_fmi3_xml_declares_event_mode_and_early_return(name: str) -> None:
    with zipfile.ZipFile(fmu_file(name, 3)) as z:
        xml = z.read("modelDescription.xml").decode()
    cs = re.search(r"<CoSimulation\b[^>]*>", xml)
    assert cs is not None
    assert 'hasEventMode="true"' in cs.group(0)
    assert 'mightReturnEarlyFromDoStep="true"' in cs.group(0)


def test_event_mode_is_refused_without_event_mode_used() -> None:
    c = Raw("SampledPController", event_mode=False)
    c.init(0.0, 0.01)
    with pytest.raises(FMICallException):
        c.f.enterEventMode()
    assert any("eventModeUsed = false" in m for m in c.log)
    with pytest.raises(FMICallException):
        c.f.updateDiscreteStates()
    c.f.freeInstance()


def test_sampled_controller_announces_and_returns_early_at_every_sampling_instant() -> None:
    """Grid 1 ms, tau = 0.33 ms: the steps stop at t_j = j tau, each sample uses the x set in Event Mode."""
    tau, kp, grid = 0.33e-3, 0.5, 1e-3
    c = Raw("SampledPController", event_mode=True, early_return=True)
    c.init(0.0, 0.01, tau=tau, kp=kp, x=0.0)
    defined, te = c.update()  # Event Mode after initialization
    assert defined and te == pytest.approx(tau, rel=1e-15)
    c.f.enterStepMode()
    t, stops = 0.0, []
    while t < 0.0099 - 1e-12:
        end = (math.floor(t / grid + 1e-9) + 1) * grid
        event, _, early, t_last = c.f.doStep(t, end - t)
        t = t_last
        if early:
            assert event
            stops.append(t)
            c.f.enterEventMode()
            c.set(x=t)  # a ramp measurement, set at the event
            defined, te = c.update()
            assert c.get("u") == -kp * t
            assert defined and te > t
            c.f.enterStepMode()
    j = [round(s / tau) for s in stops]
    assert j == list(range(1, len(j) + 1)) and len(j) >= 29
    assert max(abs(s - k * tau) for s, k in zip(stops, j, strict=True)) < 1e-15
    assert c.get("samples") == len(stops) + 1
    assert not any("skipped" in m for m in c.log)  # no sample was missed, so no warning
    c.f.freeInstance()


def _stiction_events() -> tuple[list[float], float, float]:
    c = Raw("PulseSequencer", event_mode=True)
    c.init(0.0, 0.5, **SEC8, x1=0.0, v1=0.0)
    tau, tf = c.get("tau"), c.get("Tf")
    events = []
    defined, te = c.update()
    c.f.enterStepMode()
    t = 0.0
    while defined and te < 1.0:
        events.append(te)
        c.f.doStep(t, te - t)
        t = te
        c.f.enterEventMode()
        defined, te = c.update()
        c.f.enterStepMode()
    c.f.freeInstance()
    return events, tau, tf


def test_stiction_sequencer_announces_edges_compensation_onset_and_samples() -> None:
    events, tau, _ = _stiction_events()
    ts = SEC8["Ts"]
    n_samples = math.floor((SEC8["T3"] - tau) / ts - 1e-12)  # tau + n Ts < T3, n >= 1
    expected = sorted([SEC8["T1"], SEC8["T2"], tau, SEC8["T3"], SEC8["T4"],
                       *[tau + n * ts for n in range(1, n_samples + 1)]])
    assert 0.02 < tau < 0.06
    assert len(events) == len(expected)
    assert max(abs(a - b) for a, b in zip(events, expected, strict=True)) < 1e-15


def _fmi_sim(fmu: Path, out: Path, stop: float, step: float, inputs: Path | None, *args: str) -> list[dict[str, float]]:
    cmd = [fmi_sim(), "--model", str(fmu), "-o", str(out)]
    if inputs is not None:
        cmd += ["-i", str(inputs)]
    cmd += ["co-simulation", "-f", str(stop), "--step", str(step), *args]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert res.returncode == 0, res.stderr
    with out.open() as fh:
        num = {"true": 1.0, "false": 0.0}
        return [{k: num[v] if v in num else float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _col(rows: list[dict[str, Any]], name: str) -> list[float]:
    key = next(k for k in rows[0] if k.strip().strip('"') == name)
    return [r[key] for r in rows]


def test_fmi_sim_runs_the_sampled_controller_with_event_mode_and_early_return(tmp_path: Path) -> None:
    """Outside check: fmi-sim on a 1 ms grid with tau = 0.33 ms stops at every t_j (early return), enters Event
    Mode there, and the controller takes all 31 samples t_j <= 10 ms; without event mode one per step (10)."""
    fmu = tmp_path / "SampledPController.fmu"
    shutil.copy(fmu_file("SampledPController", 3), fmu)
    inputs = tmp_path / "in.csv"
    inputs.write_text("time,x\n0.0,0.1\n0.01,0.1\n")
    common = ("--init-values", "tau=0.00033", "--init-values", "kp=0.5")
    rows = _fmi_sim(fmu, tmp_path / "ev.csv", 0.01, 1e-3, inputs, *common, "--event-mode-used",
                    "--early-return-allowed")
    times = _col(rows, "time")
    for j in range(1, 31):
        assert min(abs(t - j * 0.33e-3) for t in times) < 1e-15, j
    assert _col(rows, "samples")[-1] == 31
    assert _col(rows, "u")[-1] == -0.05
    plain = _fmi_sim(fmu, tmp_path / "plain.csv", 0.01, 1e-3, inputs, *common)
    assert _col(plain, "samples")[-1] == 10


def test_fmi_sim_runs_the_stiction_sequencer_with_event_mode_and_early_return(tmp_path: Path) -> None:
    """Outside check: fmi-sim on a 1 ms grid stops at the compensation onset tau (a design output, off the grid)
    and at each Eq. 68 sample tau + n Ts before T3, and nowhere else off the grid."""
    fmu = tmp_path / "PulseSequencer.fmu"
    shutil.copy(fmu_file("PulseSequencer", 3), fmu)
    inputs = tmp_path / "in.csv"
    inputs.write_text("time,x1,v1\n0.0,0.0,0.0\n0.1,0.0,0.0\n")
    init = [a for k, v in SEC8.items() for a in ("--init-values", f"{k}={v!r}")]
    rows = _fmi_sim(fmu, tmp_path / "ps.csv", 0.1, 1e-3, inputs, *init, "--event-mode-used", "--early-return-allowed")
    tau = _col(rows, "tau")[-1]
    off = sorted({t for t in _col(rows, "time") if abs(t * 1e3 - round(t * 1e3)) > 1e-9})
    n = math.floor((SEC8["T3"] - tau) / SEC8["Ts"] - 1e-12)
    expected = [tau + k * SEC8["Ts"] for k in range(n + 1)]
    assert 0.02 < tau < 0.06 and len(off) == len(expected)
    assert max(abs(a - b) for a, b in zip(off, expected, strict=True)) < 1e-15
