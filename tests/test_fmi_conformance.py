"""FMI conformance of every FMU in both versions (build issue): validation, start values, source round
trip, fmpy's own master, illegal call sequences, FMU state save/restore and serialization."""

from __future__ import annotations

import ctypes
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmi_raw import default_run, slave
from fmpy import read_model_description, simulate_fmu
from fmpy.build import build_platform_binary
from fmpy.validation import validate_fmu
from frictionfmu.fmu import FmuError, unit_of


def test_fmpy_validate_finds_no_problem(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    problems = validate_fmu(str(path))
    assert problems == [], problems


def test_archive_is_complete(any_fmu: tuple[str, int, Path]) -> None:
    name, version, path = any_fmu
    names = set(zipfile.ZipFile(path).namelist())
    plat = "linux64" if version == 2 else "x86_64-linux"
    assert f"binaries/{plat}/{name}.so" in names
    assert "documentation/index.html" in names and "documentation/result.png" in names
    assert "sources/model.c" in names and "sources/model_vars.h" in names
    if version == 3:
        assert "sources/buildDescription.xml" in names
    md = read_model_description(str(path))
    # every Real variable declares a unit, and every unit is defined
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        if v.type in ("Real", "Float64"):
            assert unit_of(v) in units, f"{v.name} has no declared unit"
    html = zipfile.ZipFile(path).read("documentation/index.html").decode()
    for v in md.modelVariables:
        assert f"<code>{v.name}</code>" in html or v.name == "time"


def test_start_values_in_binary_equal_xml(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    s = slave(path)
    s.setup(0.0, None, {})  # now in initialization mode, nothing changed
    md = s.md
    checked = 0
    for v in md.modelVariables:
        if v.start is None or v.name == "time":
            continue
        xml = float(v.start) if v.type not in ("Boolean",) else float(v.start in ("true", "1", True))
        assert s.get(v.name) == xml, f"{v.name}: binary {s.get(v.name)} != XML {xml}"
        checked += 1
    assert checked > 0
    s.free()


def test_runs_under_fmpy_simulate_fmu(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    res = simulate_fmu(str(path), fmi_type="CoSimulation")
    assert len(res) > 2
    for name in res.dtype.names:
        assert np.all(np.isfinite(res[name])), name


def test_source_round_trip(any_fmu: tuple[str, int, Path], tmp_path: Path) -> None:
    """Delete binaries/, compile sources/ with fmpy and no extra options: same results as the shipped binary."""
    _, _, path = any_fmu
    unz = tmp_path / "fmu"
    zipfile.ZipFile(path).extractall(unz)
    shutil.rmtree(unz / "binaries")
    (tmp_path / "b").mkdir()
    build_platform_binary(str(unz), build_dir=str(tmp_path / "b"))
    shipped = simulate_fmu(str(path), fmi_type="CoSimulation")
    rebuilt = simulate_fmu(str(unz), fmi_type="CoSimulation")
    for name in shipped.dtype.names:
        np.testing.assert_array_equal(rebuilt[name], shipped[name], err_msg=name)


# --- illegal call sequences: an error status and a logged reason, never a crash ---


def _errors(s) -> str:  # type: ignore[no-untyped-def]
    return " ".join(m for st, _, m in s.log if st == "ERROR")


def test_do_step_before_initialization(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    s = slave(path)
    with pytest.raises(FmuError, match="not allowed in state Instantiated"):
        s.do_step(0.0, 1e-3)
    s.free()


def test_fixed_parameter_after_initialization(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    s = slave(path)
    s.setup(0.0, None, {})
    s.exit_init()
    fixed = [v for v in s.vars.values() if v.causality == "parameter" and v.variability == "fixed"]
    assert fixed
    with pytest.raises(FmuError, match="fixed parameter may be set only before exitInitializationMode"):
        s.set(fixed[0].name, s.get(fixed[0].name))
    outputs = [v for v in s.vars.values() if v.causality == "output"]
    with pytest.raises(FmuError, match="only parameters and inputs can be set"):
        s.set(outputs[0].name, 0.0)
    s.free()


def test_double_terminate_and_calls_after_terminate(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    s = slave(path)
    s.setup(0.0, None, {})
    s.exit_init()
    s.terminate()
    with pytest.raises(FmuError, match="terminate: not allowed in state Terminated"):
        s.terminate()
    with pytest.raises(FmuError, match="doStep: not allowed in state Terminated"):
        s.do_step(0.0, 1e-3)
    s.reset()  # back to Instantiated: usable again
    s.setup(0.0, None, {})
    s.exit_init()
    s.do_step(0.0, 1e-3)
    s.free()


def test_bad_step_arguments(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    for h in (0.0, -1e-3, float("nan"), float("inf")):
        s = slave(path)
        s.setup(0.0, None, {})
        s.exit_init()
        with pytest.raises(FmuError, match="step size > 0"):
            s.do_step(0.0, h)
        s.free()
    s = slave(path)
    s.setup(0.0, None, {})
    s.exit_init()
    with pytest.raises(FmuError, match="does not match the FMU's time"):
        s.do_step(0.5, 1e-3)
    s.free()


def test_null_pointers_return_error(any_fmu: tuple[str, int, Path]) -> None:
    _, version, path = any_fmu
    s = slave(path)
    s.setup(0.0, None, {})
    raw = s.raw
    lib = raw.dll
    comp = raw.component
    if version == 2:
        f = lib.fmi2GetReal
        f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        f.restype = ctypes.c_int
        assert f(comp, None, 1, None) == 3
        g = lib.fmi2DoStep
        g.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        g.restype = ctypes.c_int
        assert g(None, 0.0, 1e-3, 1) == 3  # NULL instance: error, no crash
        st = lib.fmi2GetFMUstate
        st.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        st.restype = ctypes.c_int
        assert st(comp, None) == 3
    else:
        f = lib.fmi3GetFloat64
        f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
        f.restype = ctypes.c_int
        assert f(comp, None, 1, None, 1) == 3
        g = lib.fmi3DoStep
        g.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_void_p,
                      ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
        g.restype = ctypes.c_int
        assert g(None, 0.0, 1e-3, 1, None, None, None, None) == 3
        s.exit_init()
        assert g(comp, 0.0, 1e-3, 1, None, None, None, None) == 3
        u = lib.fmi3GetClock
        u.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        u.restype = ctypes.c_int
        assert u(comp, None, 0, None) == 3
    assert "NULL" in _errors(s) or "not supported" in _errors(s)
    s.free()


def test_unknown_value_reference_and_wrong_type(any_fmu: tuple[str, int, Path]) -> None:
    _, version, path = any_fmu
    s = slave(path)
    s.setup(0.0, None, {})
    getter = s.raw.getReal if version == 2 else s.raw.getFloat64
    with pytest.raises(Exception):  # noqa: B017 - fmpy raises its FMICallException
        getter([9999])
    assert "unknown value reference 9999" in _errors(s)
    s.free()


def test_wrong_token_fails_instantiation(any_fmu: tuple[str, int, Path]) -> None:
    _, _, path = any_fmu
    from fmi_raw import raw_slave

    _, raw = raw_slave(path)
    raw.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="nstantiate"):
        raw.instantiate()


# --- FMU state ---


def test_state_save_restore_and_serialize(any_fmu: tuple[str, int, Path]) -> None:
    _, version, path = any_fmu
    h = 1e-4
    s = slave(path)
    default_run(s, 50, h)  # to t1
    raw = s.raw
    t1 = 50 * h
    state = raw.getFMUstate() if version == 2 else raw.getFMUState()
    outs = [v for v in s.vars.values() if v.causality == "output" and v.type == "Real"]

    def run_from(t: float, n: int) -> list[list[float]]:
        rows = []
        for i in range(n):
            s.do_step(t + i * h, h)
            rows.append(s.get_many(outs))
        return rows

    first = run_from(t1, 80)
    if version == 2:
        raw.setFMUstate(state)
    else:
        raw.setFMUState(state)
    second = run_from(t1, 80)
    assert first == second
    blob = raw.serializeFMUstate(state) if version == 2 else raw.serializeFMUState(state)
    # restore into a fresh instance
    s2 = slave(path, "copy")
    s2.setup(0.0, None, {})
    st2 = s2.raw.deSerializeFMUstate(blob) if version == 2 else s2.raw.deserializeFMUState(blob)
    if version == 2:
        s2.raw.setFMUstate(st2)
    else:
        s2.raw.setFMUState(st2)
    third = []
    for i in range(80):
        s2.do_step(t1 + i * h, h)
        third.append(s2.get_many(outs))
    assert third == first
    # a corrupted blob is rejected with a reason
    bad = bytes(len(blob))
    with pytest.raises(Exception):  # noqa: B017
        s2.raw.deSerializeFMUstate(bad) if version == 2 else s2.raw.deserializeFMUState(bad)
    assert "not made by this FMU" in " ".join(m for st, _, m in s2.log)
    s.free()
    s2.free()
