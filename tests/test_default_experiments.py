"""The FMUs' default experiments (and the documentation plot's second run) show what their documentation says
(issue 12): FrictionMass slides to rest and, under the documented ramp, breaks away; FloatingOscillator goes
through a stick-slip episode; PulseSequencer's run covers the paper's whole move. Expected values from closed
forms and the model.toml's own documented input, not from the C code."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from conftest import ROOT, VERSIONS, fmu_file
from fmpy import read_model_description, simulate_fmu
from frictionfmu.inputs import piecewise_linear


def _run(model: str, version: int, outputs: list[str], **kw: object) -> tuple[np.ndarray, dict[str, float]]:
    path = fmu_file(model, version)
    md = read_model_description(str(path))
    starts = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.type != "Boolean"}
    res = simulate_fmu(str(path), output=outputs, output_interval=float(md.defaultExperiment.stepSize), **kw)
    assert res["time"][-1] == pytest.approx(float(md.defaultExperiment.stopTime))
    return res, starts


@pytest.mark.parametrize("version", VERSIONS)
def test_frictionmass_default_experiment_slides_to_rest_and_the_documented_ramp_breaks_it_away(version: int) -> None:
    outs = ["x", "v", "mode", "events", "t_event"]
    res, p = _run("FrictionMass", version, outs)
    m, b, fc, v0 = p["m"], p["b"], p["fc"], p["v0"]
    fs = fc if p["fs"] < 0 else p["fs"]
    t_stop = m / b * math.log1p(v0 * b / fc)  # m v' = -b v - fc from v0 > 0
    assert res["t_event"][-1] == pytest.approx(t_stop, rel=1e-12) and t_stop < res["time"][-1] / 2
    assert (res["v"][-1], res["mode"][-1], res["events"][-1]) == (0.0, 0, 1)
    spec = tomllib.loads((ROOT / "fmus" / "FrictionMass" / "model.toml").read_text())["documentation_plot"]["input"]
    t, u = spec["t"], spec["values"]
    ramped, _ = _run("FrictionMass", version, outs, input=piecewise_linear(t, u))
    t_break = float(np.interp(fs, u[1:], t[1:]))  # at rest from t_stop < t[1] on; u reaches fs on the ramp
    assert t_stop < t[1] < t_break < ramped["time"][-1]
    assert ramped["t_event"][-1] == pytest.approx(t_break, rel=1e-9)
    assert ramped["events"][-1] == 2 and ramped["mode"][-1] == 1 and ramped["v"][-1] > 0.0
    before = ramped["time"] < t_break
    assert np.array_equal(ramped["x"][before], res["x"][before])  # the same slide to rest before it


def test_floating_oscillator_default_experiment_has_a_stick_slip_episode() -> None:
    res, p = _run("FloatingOscillator", 2, ["v1", "spring_force", "mode", "events"])
    mode, t = res["mode"], res["time"]
    stuck = mode == 0
    first = int(np.argmax(stuck))
    assert 0 < first and np.any(mode[:first] == 1) and np.any(mode[:first] == -1)  # slides with reversals
    again = first + int(np.argmax(~stuck[first:]))  # breakaway after the stick
    last = again + int(np.argmax(stuck[again:]))
    assert first < again < last and np.all(stuck[last:]), "stick, slip, stick for good"
    assert np.all(res["v1"][stuck] == 0.0)
    assert np.all(np.abs(res["spring_force"][last:]) <= p["fs"])  # held by static friction at the end
    print(f"\nFloatingOscillator default: stick at {t[first]:.3f} s, slip at {t[again]:.3f} s, "
          f"stick at {t[last]:.3f} s; {int(res['events'][-1])} events")


def test_pulse_sequencer_default_experiment_covers_the_move() -> None:
    res, p = _run("PulseSequencer", 2, ["u", "t_final"])
    assert 0.0 < res["t_final"][0] < res["time"][-1]  # the whole move: the pulses and the coast to d
    switches = res["time"][1:][np.diff(res["u"]) != 0]
    assert np.allclose(switches, [p["T1"], p["T2"], p["T3"]], rtol=0, atol=1e-9)
    assert res["u"][-1] == 0.0


@pytest.mark.parametrize("version", VERSIONS)
def test_sampled_p_controller_documented_ramp_shows_the_zero_order_hold(version: int) -> None:
    """Default experiment: x = 0, so u = 0. The documentation plot's ramp of x (set at every communication
    point): the controller samples at t_j = j tau and holds u = -kp (x(t_j) - x_ref); a point read at t_k,
    before the sample taken there, holds the sample of the last t_j < t_k."""
    outs = ["u", "x_sampled", "samples"]
    res, p = _run("SampledPController", version, outs)
    assert np.all(res["u"] == 0.0)
    spec = tomllib.loads((ROOT / "fmus" / "SampledPController" / "model.toml").read_text())["documentation_plot"]
    t, x = spec["input"]["t"], spec["input"]["values"]
    assert spec["input"]["name"] == "x" and set(outs) <= set(spec["outputs"])
    ramped, _ = _run("SampledPController", version, outs,
                     input=np.array(list(zip(t, x, strict=True)), dtype=[("time", float), ("x", float)]))
    tk = ramped["time"][1:]
    j = np.ceil(tk / p["tau"] - 1e-9) - 1  # the last sample before t_k
    x_j = np.interp(j * p["tau"], t, x)
    np.testing.assert_allclose(ramped["x_sampled"][1:], x_j, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ramped["u"][1:], -p["kp"] * (x_j - p["x_ref"]), rtol=1e-12, atol=1e-15)
    assert np.array_equal(ramped["samples"][1:], j + 1)
    assert len(np.unique(ramped["u"])) >= 10  # a staircase: one level per sample over the run
