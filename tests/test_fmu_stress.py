"""Reliability of the FMU binaries under load (issue 8), through the C driver tests/c/fmu_stress.c (compiled
here with gcc -Wall -Wextra -Wpedantic -Werror, dlopen-ing each FMU's shared library):

* 10,000 instantiate / initialise / step / state save-restore / free cycles in one process: the resident
  set grows by less than 1 MB after a warm-up; and LeakSanitizer finds no leak in 1,000 cycles;
* 8 threads, each with two instances of its own, give bit-identical outputs to a serial run (and
  ThreadSanitizer, with the FMU compiled from its own sources/, reports no race);
* 10^7 steps keep the FMU's time exactly start + n h, every output finite.

``STRESS_DRIFT_STEPS`` (default 10^7) and ``STRESS_CYCLES`` (default 10,000) change the sizes.
"""

from __future__ import annotations

import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from robustness import FMI_HEADERS, SANITIZE, TARGET_IDS, TARGETS, Binary, child_env, sanitizer_report, unpack

DRIVER = Path(__file__).parent / "c" / "fmu_stress.c"
CYCLES = int(os.environ.get("STRESS_CYCLES", "10000"))
DRIFT_STEPS = int(os.environ.get("STRESS_DRIFT_STEPS", str(10**7)))
WARN = ["-std=c11", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
ASAN = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=undefined"]


def gcc(*args: str | Path) -> None:
    res = subprocess.run(["gcc", *map(str, args)], capture_output=True, text=True)
    assert res.returncode == 0, f"gcc {' '.join(map(str, args))}\n{res.stderr}"


@pytest.fixture(scope="session")
def drivers(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The driver built plain (optimised), with ASan+UBSan (leaks) and with TSan."""
    d = tmp_path_factory.mktemp("fmu_stress")
    out = {"plain": d / "fmu_stress", "asan": d / "fmu_stress_asan", "tsan": d / "fmu_stress_tsan"}
    libs = ["-ldl", "-lm", "-pthread"]
    # an ASan FMU needs the ASan runtime first in the process: the "plain" driver links it too then
    gcc(*WARN, "-O2", *(ASAN if SANITIZE else []), f"-I{FMI_HEADERS}", DRIVER, "-o", out["plain"], *libs)
    gcc(*WARN, "-O1", "-g", *ASAN, f"-I{FMI_HEADERS}", DRIVER, "-o", out["asan"], *libs)
    gcc(*WARN, "-O1", "-g", "-fsanitize=thread", f"-I{FMI_HEADERS}", DRIVER, "-o", out["tsan"], *libs)
    return out


@pytest.fixture(params=TARGETS, ids=TARGET_IDS)
def binary(request: pytest.FixtureRequest, tmp_path: Path) -> Binary:
    name, version = request.param
    return unpack(name, version, tmp_path)


def stress(driver: Path, b: Binary, lib: Path | None, mode: str, *args: object, start: float = 0.0,
           env: dict[str, str] | None = None, timeout: float = 900) -> str:
    """Run the driver; fail with its output unless it exits 0 without a sanitizer report."""
    cmd = [str(driver), str(lib or b.lib), str(b.version), b.token, repr(b.step), repr(start), str(b.input_vr),
           repr(b.amp), ",".join(map(str, b.outputs)), b.param, mode, *map(str, args)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env or child_env(leaks=True))
    report = sanitizer_report(res.stderr)
    assert res.returncode == 0 and report is None, (
        f"{b.name} FMI {b.version}: {' '.join(cmd)}\nexit {res.returncode}\n{res.stdout[-3000:]}\n"
        f"{report or res.stderr[-3000:]}")
    return res.stdout


def number(text: str, key: str) -> float:
    m = re.search(rf"\b{key} (\S+)", text)
    assert m, f"{key} missing in {text!r}"
    return float(m.group(1))


def test_cycles_do_not_grow_memory(drivers: dict[str, Path], binary: Binary) -> None:
    if SANITIZE:
        pytest.skip("ASan's quarantine makes RSS meaningless; the LeakSanitizer test covers this build")
    out = stress(drivers["plain"], binary, None, "cycles", CYCLES)
    growth = number(out, "growth_kb")
    assert number(out, "cycles") == CYCLES
    assert growth < 1024, f"resident set grew by {growth} kB over {CYCLES} cycles after warm-up: {out}"


def test_cycles_leak_free_under_leak_sanitizer(drivers: dict[str, Path], binary: Binary) -> None:
    """LeakSanitizer intercepts every malloc of the process, the uninstrumented FMU's too."""
    out = stress(drivers["asan"], binary, None, "cycles", 1000)
    assert number(out, "cycles") == 1000


def test_eight_threads_equal_a_serial_run(drivers: dict[str, Path], binary: Binary) -> None:
    out = stress(drivers["plain"], binary, None, "threads", 8, 5000)
    assert "threads 8 steps 5000 all identical" in out, out
    assert "jobs_distinct 1" in out, out  # different inputs per job: agreement is not trivial
    assert out.count(" identical") == 16 + 1


def _compile_fmu_with_tsan(b: Binary, out: Path) -> Path:
    """The FMU's shared library built from its own sources/ (as the archive declares them) with TSan."""
    src = b.lib.parents[2] / "sources"
    defs: list[str] = []
    if b.version == 3:
        bd = ET.parse(src / "buildDescription.xml").getroot()
        files = [f.get("name", "") for f in bd.iter("SourceFile")]
        defs = [f"-D{d.get('name')}={d.get('value', '1')}" for d in bd.iter("PreprocessorDefinition")]
    else:
        md = ET.parse(b.lib.parents[2] / "modelDescription.xml").getroot()
        files = [f.get("name", "") for f in md.iter("File")]
    lib = out / f"{b.name}-fmi{b.version}-tsan.so"
    gcc("-std=c11", "-O1", "-g", "-fPIC", "-shared", "-fsanitize=thread", "-fvisibility=hidden", *defs,
        f"-I{src}", f"-I{FMI_HEADERS}", *[src / f for f in files], "-o", lib, "-lm")
    return lib


def test_threads_race_free_under_thread_sanitizer(drivers: dict[str, Path], binary: Binary, tmp_path: Path) -> None:
    if SANITIZE:
        pytest.skip("TSan and ASan do not mix; the plain build runs this test")
    lib = _compile_fmu_with_tsan(binary, tmp_path)
    env = child_env()
    env["TSAN_OPTIONS"] = "halt_on_error=1:exitcode=66"
    out = stress(drivers["tsan"], binary, lib, "threads", 8, 300, env=env)
    assert "all identical" in out, out


def test_ten_million_steps_without_drift(drivers: dict[str, Path], binary: Binary) -> None:
    """After step n the FMU's time is start + n h exactly (a naive t += h would be off), outputs finite."""
    start = 0.125
    out = stress(drivers["plain"], binary, None, "drift", DRIFT_STEPS, start=start, timeout=1800)
    assert number(out, "steps") == DRIFT_STEPS
    assert number(out, "mismatches") == 0 and number(out, "nonfinite") == 0, out
    assert number(out, "final_time") == start + DRIFT_STEPS * binary.step
    assert number(out, "naive_accumulation_err") > 0, "the check would not see an accumulating clock"
