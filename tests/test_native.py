"""The C stepping loop (frictionfmu.native) against the fmpy master: equal results, equal errors, reuse."""

from __future__ import annotations

import copy
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import BUILD, fmu_file
from frictionfmu import native
from frictionfmu.fmu import FmuError, Slave
from frictionfmu.master import Master
from frictionfmu.native import NativeMaster, step_only
from frictionfmu.scenario import Scenario, load, parse

VERSIONS = (2, 3)
TABLE1 = {"m": 7.58e-5, "b": 1e-4, "fc": 1.05e-2, "x0": 0.4, "v0": 0.0}  # Budai & Kovacs (2017) Table 1


def integrator(version: int) -> str:
    p = BUILD / "bench-fmus" / f"fmi{version}" / "Integrator.fmu"
    if not p.exists():
        pytest.fail(f"{p} is missing: run 'make fmus'")
    return str(p)


def budai_loop(version: int, tau: float = 2e-3, kp: float = 0.5, step: float = 2e-3, stop: float = 0.4,
               record: list[str] | None = None) -> dict[str, Any]:
    """FrictionMass under the sampled P law (Budai & Kovacs 2017 Eq. 1), point A by default."""
    fmu_file("FrictionMass", version)
    d: dict[str, Any] = {
        "scenario": {"name": "budai", "start": 0.0, "stop": stop, "step": step, "fmi_version": version},
        "fmus": {"plant": {"fmu": "FrictionMass", "parameters": dict(TABLE1)},
                 "ctrl": {"fmu": "SampledPController", "parameters": {"kp": kp, "tau": tau}}},
        "connections": [{"from": "plant.x", "to": "ctrl.x"}, {"from": "plant.v", "to": "ctrl.v"},
                        {"from": "ctrl.u", "to": "plant.u"}],
    }
    if record is not None:
        d["record"] = {"variables": record}
    return d


def integrator_loop(version: int) -> dict[str, Any]:
    """Integrator x' = u under the sampled P law, a signal on the controller's velocity input (kd > 0)."""
    fmu_file("SampledPController", version)
    return {
        "scenario": {"name": "integ", "start": 0.1, "stop": 0.35, "step": 5e-4, "fmi_version": version},
        "fmus": {"plant": {"fmu": integrator(version), "parameters": {"x0": 0.4}},
                 "ctrl": {"fmu": "SampledPController", "parameters": {"kp": 3.0, "kd": 0.01, "tau": 2e-3}}},
        "connections": [{"from": "plant.x", "to": "ctrl.x"}, {"from": "ctrl.u", "to": "plant.u"}],
        "signals": [{"to": "ctrl.v", "times": [0.0, 0.15, 0.2], "values": [0.0, 2.0, -1.5]}],
        "record": {"variables": ["plant.x", "ctrl.u", "ctrl.x_sampled", "ctrl.samples"]},
    }


def scenario(d: dict[str, Any]) -> Scenario:
    return parse(copy.deepcopy(d), Path("test_native.toml"))


def both(sc: Scenario, version: int,
         parameters: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    ref = Master(sc, fmi_version=version, parameters=parameters)
    nat = NativeMaster(sc, fmi_version=version, parameters=parameters)
    try:
        return ref.run(), nat.run()
    finally:
        ref.close()
        nat.close()


def assert_same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype == b.dtype
    assert a.shape == b.shape
    for name in a.dtype.names or ():
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)  # the same calls: bit-identical


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize(("tau", "kp", "step"),
                         [(2e-3, 0.5, 2e-3), (2e-3, 0.5, 5e-4), (1.25e-3, 0.75, 1.25e-3),
                          (4e-3, 0.285, 1e-3)],
                         ids=["A-h=tau", "A-h=tau/4", "B", "C"])
def test_budai_closed_loop_equals_fmpy_master(version: int, tau: float, kp: float, step: float) -> None:
    rec = ["plant.x", "plant.v", "plant.a", "plant.f", "plant.mode", "plant.events", "plant.t_event",
           "ctrl.u", "ctrl.samples"]
    a, b = both(scenario(budai_loop(version, tau, kp, step, record=rec)), version)
    assert a.size == round(0.4 / step) + 1
    assert np.ptp(a["plant.x"]) > 0.1  # the loop does move
    assert a["plant.events"][-1] >= 1  # and has stick/slip events
    assert_same(a, b)


@pytest.mark.parametrize("version", VERSIONS)
def test_default_record_signals_and_start_time(version: int) -> None:
    d = integrator_loop(version)
    a, b = both(scenario(d), version)
    assert a["time"][0] == 0.1
    assert len(set(np.round(a["ctrl.u"], 12))) > 10
    assert_same(a, b)
    del d["record"]  # every Real output
    a, b = both(scenario(d), version)
    assert set(a.dtype.names or ()) == {"time", "plant.x", "ctrl.u", "ctrl.x_sampled"}
    assert_same(a, b)


def test_mixed_fmi_versions_and_paths() -> None:
    """An FMI 3.0 plant given by path beside an FMI 2.0 controller: both kinds of entry points in one loop."""
    d = integrator_loop(2)
    d["fmus"]["plant"]["fmu"] = integrator(3)
    sc = scenario(d)
    a, b = both(sc, 2)
    nat = NativeMaster(sc, fmi_version=2)
    assert {s.fmi_version for s in nat.slaves.values()} == {2, 3}
    nat.close()
    assert_same(a, b)


@pytest.mark.parametrize("version", VERSIONS)
def test_error_in_loop_is_the_fmpy_masters_error(version: int) -> None:
    """x overflows at the first doStep: the FMU says so; both masters raise the same FmuError."""
    d = {"scenario": {"name": "ovf", "start": 0.0, "stop": 3.0, "step": 1.0, "fmi_version": version},
         "fmus": {"plant": {"fmu": integrator(version), "parameters": {"x0": 1e308}}},
         "signals": [{"to": "plant.u", "times": [0.0, 1.0], "values": [1.0, 1e308]}]}
    sc = scenario(d)
    msgs = []
    for cls in (Master, NativeMaster):
        m = cls(sc, fmi_version=version)
        with pytest.raises(FmuError) as exc:
            m.run()
        msgs.append(str(exc.value))
        m.close()
    assert msgs[0] == msgs[1]
    assert "doStep(t = 1, h = 1) failed" in msgs[1]
    assert "non-finite" in msgs[1] and " x " in msgs[1]  # the FMU's own logged reason, naming the variable


@pytest.mark.parametrize("version", VERSIONS)
def test_error_in_closed_loop_then_reuse(version: int) -> None:
    """An invalid parameter fails at initialisation; the master is then reset and reused."""
    sc = scenario(budai_loop(version))
    nat = NativeMaster(sc, fmi_version=version)
    ref = Master(sc, fmi_version=version, parameters={"ctrl.kp": 0.3})
    try:
        with pytest.raises(FmuError, match="tau"):
            nat.rerun({"ctrl.tau": 0.0})
        assert_same(ref.run(), nat.rerun({"ctrl.kp": 0.3}))
    finally:
        nat.close()
        ref.close()


def test_error_at_a_later_step_names_the_time() -> None:
    """A plant that diverges: the doStep that overflows is reported with its communication point."""
    d = {"scenario": {"name": "ovf", "start": 0.0, "stop": 10.0, "step": 1.0, "fmi_version": 2},
         "fmus": {"plant": {"fmu": integrator(2), "parameters": {"x0": 0.0}}},
         "signals": [{"to": "plant.u", "times": [0.0], "values": [1e308]}]}
    nat = NativeMaster(scenario(d))
    with pytest.raises(FmuError, match=r"doStep\(t = 1, h = 1\)"):
        nat.run()
    nat.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_reuse_after_reset_with_new_parameters(version: int) -> None:
    sc = scenario(budai_loop(version, step=1e-3))
    nat = NativeMaster(sc, fmi_version=version)
    try:
        first = nat.run()
        assert_same(first, nat.run())  # a second run resets first and repeats the first exactly
        for kp, tau in [(0.3, 1.6e-3), (0.1, 5e-4), (0.5, 2e-3)]:
            pars = {"ctrl.kp": kp, "ctrl.tau": tau, "plant.x0": 0.3}
            got = nat.rerun(pars, step=tau / 2)
            ref_sc = scenario(budai_loop(version, tau, kp, step=tau / 2))
            ref = Master(ref_sc, fmi_version=version, parameters={"plant.x0": 0.3})
            assert_same(ref.run(), got)
            ref.close()
        nat.reset({})  # back to the scenario's parameters
        assert_same(first, nat.run())
    finally:
        nat.close()


def test_reuse_keeps_the_instances() -> None:
    sc = scenario(budai_loop(2))
    nat = NativeMaster(sc)
    comps = {i: s.raw.component for i, s in nat.slaves.items()}
    dirs = {i: s.unzipdir for i, s in nat.slaves.items()}
    nat.run()
    nat.rerun({"ctrl.kp": 0.2})
    assert comps == {i: s.raw.component for i, s in nat.slaves.items()}
    assert dirs == {i: s.unzipdir for i, s in nat.slaves.items()}
    other = NativeMaster(sc, slaves=nat.slaves)  # the sweep form: instances cached per worker
    assert_same(Master(sc, parameters={"ctrl.kp": 0.2}).run(), other.rerun({"ctrl.kp": 0.2}))
    nat.close()


def test_unknown_override_is_rejected() -> None:
    nat = NativeMaster(scenario(budai_loop(2)))
    with pytest.raises(ValueError, match="no variable 'gain'"):
        nat.rerun({"ctrl.gain": 1.0})
    nat.close()


@pytest.mark.parametrize("every", [1, 3, 7, 200, 10_000])
def test_every_records_a_decimated_subset(every: int) -> None:
    sc = scenario(budai_loop(2, step=5e-4))
    nat = NativeMaster(sc)
    full = nat.run()
    dec = nat.run(every=every)
    idx = sorted({*range(0, full.size, every), full.size - 1})
    assert_same(full[idx], dec)
    with pytest.raises(ValueError, match="every"):
        nat.run(every=0)
    nat.close()


def test_step_must_divide_the_horizon() -> None:
    nat = NativeMaster(scenario(budai_loop(2)))
    with pytest.raises(ValueError, match="does not divide"):
        nat.run(step=3e-3)
    nat.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_step_only_equals_python_steps(version: int) -> None:
    ss = [Slave(integrator(version), instance_name=f"i{k}") for k in range(2)]
    for s in ss:
        s.setup(0.0, None, {"x0": 0.25})
        s.set("u", 1.5)
        s.exit_init()
    for n in range(100):
        ss[0].do_step(n * 1e-3, 1e-3)
    step_only(ss[1], 0.0, 1e-3, 100)
    assert ss[0].get("x") == ss[1].get("x") == pytest.approx(0.25 + 0.15, rel=1e-12)
    with pytest.raises(FmuError, match=r"doStep\(t = 0\.5"):  # not contiguous: the FMU refuses
        step_only(ss[1], 0.5, 1e-3, 3)
    for s in ss:
        s.free()


def test_library_builds_into_a_fresh_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FRICTIONFMU_NATIVE_CACHE", str(tmp_path))
    native.native_library.cache_clear()
    try:
        lib = native.native_library()
        assert lib.path.is_relative_to(tmp_path) and lib.path.exists()
        assert lib.lib.FMX_JACOBI == 1 and lib.lib.FMX_NOT_INTEGER == 3  # the header's constants, as cffi reads them
        assert native.native_library() is lib  # compiled once per process
    finally:
        native.native_library.cache_clear()


def test_broken_compiler_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FRICTIONFMU_NATIVE_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "cc -DFMX_WARNING=oops")  # a redefinition the compiler rejects
    native.native_library.cache_clear()
    try:
        with pytest.raises(native.NativeBuildError, match="compiling"):
            native.native_library()
    finally:
        native.native_library.cache_clear()


def test_run_scenario_is_the_engine_of_the_cli() -> None:
    from frictionfmu.master import run_scenario as fmpy_run
    from frictionfmu.simulation import resolve_engine, simulate

    sc = scenario(budai_loop(3))
    name, note = resolve_engine("native")
    assert (name, note) == ("native", "")
    run = simulate(sc, 3, name, {"ctrl.kp": 0.4})
    assert run.engine == "native"
    assert_same(fmpy_run(sc, fmi_version=3, parameters={"ctrl.kp": 0.4}), run.res)
    assert_same(fmpy_run(sc, fmi_version=3), simulate(sc, 3, "native").res)


SCENARIOS = sorted((Path(__file__).resolve().parents[1] / "scenarios").rglob("*.toml"))


def _assert_engines_agree(sc: Scenario, version: int, points: float, **master: Any) -> None:
    """Master and NativeMaster over the first ``points`` communication points of ``sc``: the same rows, or the
    same error (its type and message)."""
    stop = min(sc.stop, sc.start + points * sc.step)
    stop = sc.start + round((stop - sc.start) / sc.step) * sc.step
    out: list[Any] = []
    for cls in (Master, NativeMaster):
        m = cls(sc, fmi_version=version, **master)
        try:
            out.append(m.run(stop=stop))
        except (FmuError, ValueError) as exc:
            out.append(f"{type(exc).__name__}: {exc}")
        finally:
            m.close()
    if isinstance(out[0], str):
        assert out[0] == out[1]
    else:
        assert_same(out[0], out[1])


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("path", SCENARIOS, ids=[f"{p.parent.name}/{p.stem}" for p in SCENARIOS])
def test_every_scenario_file_agrees(path: Path, version: int) -> None:
    """The project's own scenarios in both FMI versions (first 2000 points; whole length: set
    FRICTIONFMU_FULL_SCENARIOS=1, about 2.5 min): same rows, or the same error."""
    points = math.inf if os.environ.get("FRICTIONFMU_FULL_SCENARIOS") else 2000
    _assert_engines_agree(load(path), version, points)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("path", SCENARIOS, ids=[f"{p.parent.name}/{p.stem}" for p in SCENARIOS])
def test_every_scenario_file_agrees_in_jacobi_coupling(path: Path, version: int) -> None:
    """The Jacobi reference (for libcosim): both engines agree on every scenario (first 300 points)."""
    _assert_engines_agree(load(path), version, 300, coupling="jacobi")


@pytest.mark.parametrize("version", VERSIONS)
def test_jacobi_and_gauss_seidel_against_their_recurrences(version: int) -> None:
    """Integrator x' = u under u = -kp x sampled every step (tau = h): Gauss-Seidel sets the controller's
    input before reading its output, x_{n+1} = (1 - kp h) x_n; Jacobi reads every output first, so the
    plant steps on the controller's previous output, x_{n+1} = x_n - kp h x_{n-1} (x_{-1} = x_0)."""
    h, kp, x0, n = 1e-2, 3.0, 0.4, 60
    d = {"scenario": {"name": "jac", "start": 0.0, "stop": n * h, "step": h, "fmi_version": version},
         "fmus": {"plant": {"fmu": integrator(version), "parameters": {"x0": x0}},
                  "ctrl": {"fmu": "SampledPController", "parameters": {"kp": kp, "tau": h}}},
         "connections": [{"from": "plant.x", "to": "ctrl.x"}, {"from": "ctrl.u", "to": "plant.u"}],
         "record": {"variables": ["plant.x"]}}
    fmu_file("SampledPController", version)
    sc = scenario(d)
    gs = np.array([x0 * (1 - kp * h) ** k for k in range(n + 1)])
    jac = [x0, x0 * (1 - kp * h)]
    for _ in range(n - 1):
        jac.append(jac[-1] - kp * h * jac[-2])
    for coupling, expected in (("gauss-seidel", gs), ("jacobi", np.array(jac))):
        for cls in (Master, NativeMaster):
            m = cls(sc, coupling=coupling)
            got = m.run()["plant.x"]
            m.close()
            np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15, err_msg=f"{coupling} {cls.__name__}")
    assert np.max(np.abs(gs - np.array(jac))) > 1e-3  # the two couplings are told apart


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("bad", [{"ctrl.tau": 0.0}, {"ctrl.tau": -1e-3}, {"plant.x0": float("nan")},
                                 {"ctrl.delay": 0.5}, {"ctrl.delay": 3}, {"plant.fs": 0.005}],
                         ids=["tau=0", "tau<0", "x0=nan", "delay=0.5", "delay=3", "fs<fc"])
def test_initialisation_errors_are_the_fmpy_masters(version: int, bad: dict[str, float]) -> None:
    """Start values refused at set, at exitInitializationMode, or before any call: the same exception."""
    sc = scenario(budai_loop(version))
    got = []
    for cls in (Master, NativeMaster):
        m = cls(sc, fmi_version=version, parameters=bad)
        with pytest.raises((FmuError, ValueError)) as exc:
            m.run()
        got.append((type(exc.value), str(exc.value)))
        m.close()
    assert got[0] == got[1]
    name = next(iter(bad)).split(".")[1]
    assert name in got[1][1]


@pytest.mark.parametrize("version", VERSIONS)
def test_rerun_after_a_failed_initialisation(version: int) -> None:
    sc = scenario(budai_loop(version))
    nat = NativeMaster(sc, fmi_version=version)
    ref = Master(sc, fmi_version=version)
    try:
        expected = ref.run()
        for bad in ({"plant.fs": 0.005}, {"ctrl.tau": 0.0}):
            with pytest.raises(FmuError):
                nat.rerun(bad)
            assert_same(expected, nat.rerun({}))
    finally:
        nat.close()
        ref.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_boolean_and_integer_conversions_in_c(version: int) -> None:
    """The C loop on a stand-in FMU (cffi callbacks as its FMI functions): Real -> Boolean is value != 0,
    Boolean -> Real is 0/1, Integer <- Real must be integral (none of our FMUs has a Boolean variable)."""
    nat = native.native_library()
    ffi, lib = nat.ffi, nat.lib
    state = {1: 0.0, 2: 0.0, 3: 0.0, "n": 0}  # vr 1: Real output, vr 2: Boolean input, vr 3: Integer input

    def getter(kind: type) -> Any:
        def get(c: Any, vr: Any, nvr: int, out: Any, *rest: Any) -> int:
            out[0] = kind(state[vr[0]])
            return 0
        return get

    def setter(c: Any, vr: Any, nvr: int, val: Any, *rest: Any) -> int:
        state[vr[0]] = float(val[0])
        return 0

    def step(c: Any, t: float, h: float, *rest: Any) -> int:
        state["n"] += 1
        state[1] = [0.0, 2.0, -1.0, 3.0, 0.25][state["n"] % 5]
        return 0

    keep: list[Any] = []
    s = ffi.new("fmx_slave *")
    s.fmi_version, s.component = version, ffi.cast("void *", 1)
    if version == 2:
        fields = {"get_real2": ("fmx2_get_real_fn", getter(float)), "set_real2": ("fmx2_set_real_fn", setter),
                  "get_bool2": ("fmx2_get_int_fn", getter(int)), "set_bool2": ("fmx2_set_int_fn", setter),
                  "get_int2": ("fmx2_get_int_fn", getter(int)), "set_int2": ("fmx2_set_int_fn", setter),
                  "do_step2": ("fmx2_do_step_fn", step)}
    else:
        fields = {"get_f64": ("fmx3_get_f64_fn", getter(float)), "set_f64": ("fmx3_set_f64_fn", setter),
                  "get_bool3": ("fmx3_get_bool_fn", getter(bool)), "set_bool3": ("fmx3_set_bool_fn", setter),
                  "get_i32": ("fmx3_get_i32_fn", getter(int)), "set_i32": ("fmx3_set_i32_fn", setter),
                  "do_step3": ("fmx3_do_step_fn", step)}
    for name, (ctype, fn) in fields.items():
        cb = ffi.callback(ctype, fn)
        keep.append(cb)
        setattr(s, name, cb)
    links = ffi.new("fmx_link[]", 2)
    for i, (dst, typ) in enumerate([(2, 2), (3, 1)]):
        links[i].signal = -1
        links[i].src.slave, links[i].src.vr, links[i].src.type = 0, 1, 0
        links[i].dst.slave, links[i].dst.vr, links[i].dst.type = 0, dst, typ
    rec = ffi.new("fmx_var[]", 2)
    rec[0].slave, rec[0].vr, rec[0].type = 0, 2, 2
    rec[1].slave, rec[1].vr, rec[1].type = 0, 1, 0
    order = ffi.new("int[]", [0])
    times = np.arange(5) * 0.1
    steps = np.full(4, 0.1)
    record_at = np.arange(5, dtype=np.int64)
    p = ffi.new("fmx_plan *")
    p.n_slaves, p.slaves, p.n_links, p.links, p.n_record, p.record = 1, s, 1, links, 2, rec
    p.n_step, p.step_order, p.n_steps, p.n_rows = 1, order, 4, 5
    keep += [ffi.from_buffer("double[]", times), ffi.from_buffer("double[]", steps),
             ffi.from_buffer("int64_t[]", record_at)]
    p.times, p.steps, p.record_at = keep[-3:]
    out = np.zeros((5, 3))
    err = ffi.new("fmx_error *")
    assert lib.fmx_run(p, ffi.from_buffer("double[]", out), err) == 5
    np.testing.assert_array_equal(out[:, 2], [0.0, 2.0, -1.0, 3.0, 0.25])
    np.testing.assert_array_equal(out[:, 1], [0.0, 1.0, 1.0, 1.0, 1.0])  # bool(x), read back as 0/1
    p.n_links = 2  # now also into the Integer input: 0.25 is refused at t = 0.4 before any call
    state.update({1: 0.0, 2: 0.0, 3: 0.0, "n": 0})
    assert lib.fmx_run(p, ffi.from_buffer("double[]", out), err) == -1
    assert (err.kind, err.where, err.index, err.n, err.value) == (3, 2, 1, 4, 0.25)
    assert state[3] == 3.0


_INF = float("inf")
# value -> refused as (Real, Integer, Boolean): the rule written out, independent of both implementations
_SET_RULE = {0.0: (False, False, False), 0.5: (False, True, False), 2147483647.0: (False, False, False),
             2147483648.0: (False, True, False), -2147483648.0: (False, False, False),
             -2147483649.0: (False, True, False), 1e300: (False, True, False), _INF: (True, True, False),
             -_INF: (True, True, False), float("nan"): (True, True, False)}


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("value", list(_SET_RULE), ids=[repr(v) for v in _SET_RULE])
def test_set_checks_are_one_rule_in_both_engines(version: int, value: float) -> None:
    """What a master refuses to set (before any FMI call): fmu.refusal and the C loop's set_value."""
    from frictionfmu.fmu import refusal

    nat = native.native_library()
    ffi, lib = nat.ffi, nat.lib
    calls: list[float] = []

    def setter(c: Any, vr: Any, nvr: int, val: Any, *rest: Any) -> int:
        calls.append(float(val[0]))
        return 0

    s = ffi.new("fmx_slave *")
    s.fmi_version, s.component = version, ffi.cast("void *", 1)
    keep: list[Any] = []
    names = (("set_real2", "fmx2_set_real_fn"), ("set_int2", "fmx2_set_int_fn"), ("set_bool2", "fmx2_set_int_fn"))
    if version == 3:
        names = (("set_f64", "fmx3_set_f64_fn"), ("set_i32", "fmx3_set_i32_fn"), ("set_bool3", "fmx3_set_bool_fn"))
    for field, ctype in names:
        keep.append(ffi.callback(ctype, setter))
        setattr(s, field, keep[-1])
    for k, typ in enumerate(("Real", "Integer", "Boolean")):
        link = ffi.new("fmx_link *")
        link.signal, link.dst.slave, link.dst.vr = 0, 0, 1
        link.dst.type = (lib.FMX_REAL, lib.FMX_INTEGER, lib.FMX_BOOLEAN)[k]
        table, times, rec_at = np.array([value]), np.array([0.0]), np.zeros(1, dtype=np.int64)
        p = ffi.new("fmx_plan *")
        p.n_slaves, p.slaves, p.n_links, p.links, p.n_signals, p.n_steps, p.n_rows = 1, s, 1, link, 1, 0, 1
        bufs = [ffi.from_buffer("double[]", table), ffi.from_buffer("double[]", times),
                ffi.from_buffer("int64_t[]", rec_at)]
        p.signal_values, p.times, p.record_at = bufs
        out = np.zeros((1, 1))
        err = ffi.new("fmx_error *")
        calls.clear()
        c_refused = lib.fmx_run(p, ffi.from_buffer("double[]", out), err) == -1
        assert c_refused == _SET_RULE[value][k], typ
        assert bool(refusal(typ, value)) == _SET_RULE[value][k], typ
        assert (not calls) == c_refused  # refused before any FMI call
        if c_refused:
            assert err.kind == (lib.FMX_NOT_FINITE if typ == "Real" else lib.FMX_NOT_INTEGER)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_real_only_loop_stops_where_the_header_says(version: int, coupling: str) -> None:
    """The common plan shape (Real links, no signals, no events: the C loop's precompiled path) on a stand-in
    FMU: a NaN output is refused at the set of its link (kind NOT_FINITE, where LINK_SET, the link's index,
    the point n and the value), a doStep above Warning stops with its status, the slave and h, a failing
    record get with the record's index; a Warning passes, and nothing is called after the failure."""
    nat = native.native_library()
    ffi, lib = nat.ffi, nat.lib
    h = 0.1
    fail: dict[str, Any] = {}
    calls: list[tuple[str, int]] = []
    state = {"n": 0, "u": 0.0}

    def get(c: Any, vr: Any, nvr: int, out: Any, *rest: Any) -> int:
        calls.append(("get", vr[0]))
        n = state["n"]
        out[0] = float("nan") if fail.get("nan") == n and vr[0] == 1 else 0.5 * n
        return 3 if fail.get("record") == n and vr[0] == 3 else 1 if n == 1 else 0

    def set_(c: Any, vr: Any, nvr: int, val: Any, *rest: Any) -> int:
        calls.append(("set", vr[0]))
        state["u"] = float(val[0])
        return 0

    def step(c: Any, t: float, hh: float, *rest: Any) -> int:
        calls.append(("step", 0))
        state["n"] += 1
        return 4 if fail.get("step") == state["n"] else 0

    keep: list[Any] = []
    s = ffi.new("fmx_slave *")
    s.fmi_version, s.component = version, ffi.cast("void *", 1)
    names = (("get_real2", "fmx2_get_real_fn", get), ("set_real2", "fmx2_set_real_fn", set_),
             ("do_step2", "fmx2_do_step_fn", step))
    if version == 3:
        names = (("get_f64", "fmx3_get_f64_fn", get), ("set_f64", "fmx3_set_f64_fn", set_),
                 ("do_step3", "fmx3_do_step_fn", step))
    for field, ctype, fn in names:
        keep.append(ffi.callback(ctype, fn))
        setattr(s, field, keep[-1])
    links = ffi.new("fmx_link[]", 2)  # vr 1 -> vr 10, vr 2 -> vr 11; recorded: vr 3
    for i in range(2):
        links[i].signal = -1
        links[i].src.slave, links[i].src.vr, links[i].src.type = 0, 1 + i, lib.FMX_REAL
        links[i].dst.slave, links[i].dst.vr, links[i].dst.type = 0, 10 + i, lib.FMX_REAL
    rec = ffi.new("fmx_var[]", 1)
    rec[0].slave, rec[0].vr, rec[0].type = 0, 3, lib.FMX_REAL
    order, scratch = ffi.new("int[]", [0]), ffi.new("double[]", 2)
    times, steps, record_at = np.arange(6) * h, np.full(5, h), np.arange(6, dtype=np.int64)
    p = ffi.new("fmx_plan *")
    p.n_slaves, p.slaves, p.n_links, p.links, p.n_record, p.record = 1, s, 2, links, 1, rec
    p.coupling = lib.FMX_JACOBI if coupling == "jacobi" else lib.FMX_GAUSS_SEIDEL
    p.scratch, p.n_step, p.step_order, p.n_steps, p.n_rows = scratch, 1, order, 5, 6
    keep += [ffi.from_buffer("double[]", times), ffi.from_buffer("double[]", steps),
             ffi.from_buffer("int64_t[]", record_at)]
    p.times, p.steps, p.record_at = keep[-3:]
    err = ffi.new("fmx_error *")

    def run(**f: int) -> int:
        fail.clear()
        fail.update(f)
        calls.clear()
        state.update(n=0, u=0.0)
        out = np.zeros((6, 2))
        got = lib.fmx_run(p, ffi.from_buffer("double[]", out), err)
        if got == 6:
            np.testing.assert_array_equal(out[:, 0], times)
            np.testing.assert_array_equal(out[:, 1], 0.5 * np.arange(6))
        return int(got)

    assert run() == 6 and err.kind == lib.FMX_OK  # the Warning at n = 1 passes
    assert len(calls) == 6 * 5 + 5  # per point: 2 gets, 2 sets, 1 record get; 5 doSteps
    assert run(nan=3) == -1
    assert (err.kind, err.where, err.index, err.n, err.t) == (lib.FMX_NOT_FINITE, lib.FMX_AT_LINK_SET, 0, 3, 3 * h)
    assert np.isnan(err.value)
    # Gauss-Seidel: refused after the first get; Jacobi: after both gets; never set
    assert calls[-1] == ("get", 1 if coupling == "gauss-seidel" else 2)
    assert run(step=2) == -1
    assert (err.kind, err.status, err.where, err.index, err.n, err.t, err.value) == (
        lib.FMX_FMI_STATUS, 4, lib.FMX_AT_DO_STEP, 0, 1, 1 * h, h)
    assert calls[-1] == ("step", 0)
    assert run(record=4) == -1
    assert (err.kind, err.status, err.where, err.index, err.n) == (lib.FMX_FMI_STATUS, 3, lib.FMX_AT_RECORD, 0, 4)
    assert calls[-1] == ("get", 3)


class _Unsettled:
    """A stand-in event-mode slave whose discrete states always need another update."""

    label = "stub (Never)"

    def __init__(self) -> None:
        self.updates = self.step_modes = 0
        self.next_event = math.inf

    def update_discrete_states(self) -> tuple[bool, float]:
        self.updates += 1
        return True, math.inf

    def enter_step_mode(self) -> None:
        self.step_modes += 1


def test_settling_gives_up_after_100_rounds_in_both_engines() -> None:
    """Discrete states that never settle: 100 updateDiscreteStates rounds (FMI 3 gives no bound; ours is 100),
    the links set again between rounds (99 times), no Step Mode, and one message, in Python (fmu.settle) and
    in C (fmx_initialise's settle on a stand-in FMU, where EVENT, value 4)."""
    from frictionfmu.fmu import settle, unsettled

    a, b = _Unsettled(), _Unsettled()
    relinks: list[int] = []
    with pytest.raises(FmuError) as e:
        settle([a, b], 0.25, lambda: relinks.append(1), relink_after=True)  # type: ignore[list-item]
    assert (a.updates, b.updates, len(relinks), a.step_modes) == (100, 100, 99, 0)
    assert str(e.value) == "event mode: discrete states still need an update after 100 rounds at t = 0.25 s"
    assert unsettled("stub (Never)", 0.0).startswith("stub (Never): discrete states still need an update")

    nat = native.native_library()
    ffi, lib = nat.ffi, nat.lib
    count = {"update": 0, "step": 0}

    def ok(c: Any, *rest: Any) -> int:
        return 0

    def update(c: Any, need: Any, term: Any, nom: Any, val: Any, defined: Any, te: Any) -> int:
        count["update"] += 1
        need[0], term[0], defined[0] = True, False, False
        return 0

    def step_mode(c: Any) -> int:
        count["step"] += 1
        return 0

    s = ffi.new("fmx_slave *")
    s.fmi_version, s.component, s.event_mode = 3, ffi.cast("void *", 1), 1
    keep = [ffi.callback("fmx3_enter_init_fn", ok), ffi.callback("fmx_instance_fn", ok),
            ffi.callback("fmx3_update_fn", update), ffi.callback("fmx_instance_fn", step_mode)]
    s.enter_init3, s.exit_init, s.update3, s.enter_step3 = keep
    times = np.zeros(1)
    p = ffi.new("fmx_plan *")
    next_event = ffi.new("double[]", 1)
    t_buf = ffi.from_buffer("double[]", times)
    p.n_slaves, p.slaves, p.times, p.next_event = 1, s, t_buf, next_event
    ip = ffi.new("fmx_init_plan *")
    order, first = ffi.new("int[]", [0]), ffi.new("int[]", [0, 0])
    ip.n_order, ip.order, ip.start_first, ip.link_first = 1, order, first, first
    err = ffi.new("fmx_error *")
    assert lib.fmx_initialise(p, ip, err) == -1
    assert (count["update"], count["step"]) == (100, 0)
    assert (err.kind, err.where, err.index, err.value) == (lib.FMX_BAD_PLAN, lib.FMX_AT_EVENT, 0, 4.0)
