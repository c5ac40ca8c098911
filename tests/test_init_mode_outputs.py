"""Every output of every FMU is valid in Initialization Mode (FMI 2.0 / 3.0: calculated outputs are available
there from the parameters and inputs set so far), and equals what exitInitializationMode then establishes.

Values are set IN Initialization Mode, as importers that solve the initial system do (libcosim, fmi-sim). Three
independent views: the same instance after exit; a second instance that never read anything before exit (the
FMU's eager path); and each model's closed-form initial values (x = x0, u = -kp (x - x_ref), the design's A0).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from conftest import MODELS, VERSIONS, fmu_file
from frictionfmu.analytic.kim_singh import FloatingOscillator as KsPlant
from frictionfmu.analytic.kim_singh import design_three_pulse
from frictionfmu.fmu import Slave

# values set in Initialization Mode (all differ from the start values, so a stale output shows)
SETS: dict[str, dict[str, float]] = {
    "FrictionMass": {"x0": 0.7, "v0": -3.0, "u": 0.004},
    "FloatingOscillator": {"x1_0": 0.25, "v1_0": -0.5, "x2_0": 0.26, "v2_0": 0.1, "u": 40.0},
    "PulseSequencer": {"d": 0.12, "x1": 0.05, "x2": 0.05},
    "SampledPController": {"kp": 2.0, "x_ref": 0.1, "x": 0.4, "v": 1.5},
}


def _outputs(s: Slave) -> dict[str, float]:
    return {n: s.get(n) for n, v in s.vars.items() if v.causality == "output"}


def _in_init(path: Path, sets: dict[str, float], name: str) -> Slave:
    s = Slave(path, instance_name=name)
    s.setup(0.0, None, {})  # enters Initialization Mode
    for k, val in sets.items():
        s.set(k, val)
    return s


def _expected(model: str) -> dict[str, float]:
    """Closed-form initial outputs of each model for SETS (independent of the C code)."""
    p = SETS[model]
    if model == "FrictionMass":
        return {"x": p["x0"], "v": p["v0"], "mode": -1.0, "events": 0.0, "t_event": -1.0}
    if model == "FloatingOscillator":
        k = 111111.11111111111
        return {"x1": p["x1_0"], "v1": p["v1_0"], "x2": p["x2_0"], "v2": p["v2_0"], "mode": -1.0,
                "spring_force": k * (p["x2_0"] - p["x1_0"]), "events": 0.0, "t_event": -1.0}
    if model == "PulseSequencer":
        des = design_three_pulse(KsPlant(80.0, 100.0, 111111.11111111111, 111.0, 137.0, 1000.0), p["d"],
                                 (0.1, 0.2, 0.3))
        return {"u": des.A[0], "A0": des.A[0], "A3": des.A[3], "Tf": des.Tf, "target": p["x1"] + p["d"],
                "error": p["d"], "moves": 1.0, "done": 0.0}
    return {"u": -p["kp"] * (p["x"] - p["x_ref"]), "x_sampled": p["x"], "samples": 1.0}


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_every_output_in_initialization_mode_equals_after_exit(model: str, version: int) -> None:
    path = fmu_file(model, version)
    lazy = _in_init(path, SETS[model], "lazy")
    in_init = _outputs(lazy)
    lazy.exit_init()
    after = _outputs(lazy)
    eager = _in_init(path, SETS[model], "eager")
    eager.exit_init()  # nothing read before exit
    after_eager = _outputs(eager)
    for s in (lazy, eager):
        s.terminate()
        s.free()
    assert set(in_init) == set(after) and len(in_init) > 0
    assert in_init == after, {k: (in_init[k], after[k]) for k in in_init if in_init[k] != after[k]}
    assert in_init == after_eager, {k: (in_init[k], after_eager[k]) for k in in_init if in_init[k] != after_eager[k]}
    for k, want in _expected(model).items():
        assert math.isclose(in_init[k], want, rel_tol=1e-9, abs_tol=1e-12), (k, in_init[k], want)


@pytest.mark.parametrize("version", VERSIONS)
def test_a_set_after_a_get_in_initialization_mode_is_honoured(version: int) -> None:
    s = _in_init(fmu_file("FrictionMass", version), {"x0": 0.7}, "reset")
    assert s.get("x") == 0.7
    s.set("x0", 0.9)
    s.set("v0", 0.0)
    s.set("u", 0.0)
    assert (s.get("x"), s.get("v"), s.get("mode")) == (0.9, 0.0, 0.0)  # at rest, u = 0 < fs: stuck
    s.exit_init()
    assert (s.get("x"), s.get("v"), s.get("mode")) == (0.9, 0.0, 0.0)
    s.terminate()
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_invalid_parameters_read_in_initialization_mode_give_an_error_naming_them(version: int) -> None:
    s = _in_init(fmu_file("FrictionMass", version), {"fc": 0.02, "fs": 0.01}, "bad")
    with pytest.raises(Exception) as exc:
        s.get("x")
    assert "fs" in str(exc.value) and "fc" in str(exc.value), str(exc.value)
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_the_sample_at_t0_is_of_the_last_x_set_before_the_first_step(version: int) -> None:
    """FMI: a set in Step Mode sets the input at the current communication point, so x(t0) is the last value
    set before the first doStep (x = 0.4 set in Initialization Mode, then 0.25 or 0.3 at t0 as a Jacobi or a
    Gauss-Seidel importer may do), and a get only observes: u(t0) = -kp (x(t0) - x_ref), held over the step
    whether or not u was read in between. With FMI 3.0 Event Mode the sample is a discrete state, taken in
    the Event Mode that follows exitInitializationMode from the x set there: a set in Step Mode keeps it."""
    kp, x_ref = 2.0, 0.1
    cases = {"no_get": [0.25], "get_between": [0.25, None], "set_again": [0.25, None, 0.3]}
    if version == 3:
        cases["event_mode"] = [0.25, None]
    held = {}
    for name, calls in cases.items():
        s = Slave(fmu_file("SampledPController", version), instance_name=name, event_mode=name == "event_mode")
        s.setup(0.0, None, {})
        for k, val in {"kp": kp, "x_ref": x_ref, "x": 0.4}.items():
            s.set(k, val)
        assert s.get("u") == -kp * (0.4 - x_ref)
        s.exit_init()
        for x in calls:
            if x is None:
                assert s.get("u") == -kp * ((0.4 if name == "event_mode" else 0.25) - x_ref)
            else:
                s.set("x", x)
        s.do_step(0.0, s.get("tau") / 5)
        held[name] = (s.get("u"), s.get("x_sampled"), s.get("samples"))
        s.terminate()
        s.free()
    want = {"no_get": (-kp * (0.25 - x_ref), 0.25, 1.0), "get_between": (-kp * (0.25 - x_ref), 0.25, 1.0),
            "set_again": (-kp * (0.3 - x_ref), 0.3, 1.0)}
    if version == 3:
        want["event_mode"] = (-kp * (0.4 - x_ref), 0.4, 1.0)
    assert held == want


@pytest.mark.parametrize("version", VERSIONS)
def test_a_retaken_sample_is_logged_once_as_taken_then_as_retaken(version: int) -> None:
    """Sample 0 is taken in Initialization Mode from x = 0.4 (a get there computes the initial outputs); each
    later set of x at t0 retakes it (FMI 3.0 without Event Mode too): the log says 'sample 0 at' once, then one
    'retaken' per new x."""
    s = Slave(fmu_file("SampledPController", version), instance_name="retake", logging_on=True, event_mode=False)
    s.setup(0.0, None, {})
    s.set("x", 0.4)
    s.get("u")
    s.exit_init()
    for x in (0.25, 0.3):
        s.set("x", x)
        s.get("u")
    events = [m for _, cat, m in s.log if cat == "logEvents"]
    s.terminate()
    s.free()
    taken = [m for m in events if m.startswith("sample ")]
    assert len(taken) == 1 and taken[0].startswith(f"sample 0 at t = 0 s: x = {0.4:.17g},"), events
    retaken = [m for m in events if "retaken" in m]
    assert [f"x = {x:.17g}," in m for x, m in zip((0.25, 0.3), retaken, strict=True)] == [True, True], events
