"""What the reliability tests (issue 8) share: which FMU binaries they attack and how a child process runs.

``FRICTIONFMU_BUILD`` names the build tree whose FMUs are tested (default ``build``; ``make sanitize`` uses
``build-asan``). With ``FRICTIONFMU_SANITIZE=1`` the FMUs are AddressSanitizer/UBSan builds: a Python child
then runs with the ASan runtime preloaded (``gcc -print-file-name=libasan.so``), and C drivers are compiled
with ``-fsanitize=address,undefined``.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from fmpy import read_model_description

ROOT = Path(__file__).resolve().parents[1]
BUILD = Path(os.environ.get("FRICTIONFMU_BUILD", ROOT / "build"))
if not BUILD.is_absolute():
    BUILD = ROOT / BUILD
SANITIZE = os.environ.get("FRICTIONFMU_SANITIZE", "0") == "1"
FMI_HEADERS = Path(__import__("fmpy").__file__).parent / "c-code"
MODELS = sorted(p.parent.name for p in (ROOT / "fmus").glob("*/model.toml"))
BENCH_MODELS = sorted(p.parent.name for p in (ROOT / "benchmarks" / "fmus").glob("*/model.toml"))
VERSIONS = (2, 3)
TARGETS = [(n, v) for n in MODELS + BENCH_MODELS for v in VERSIONS]
TARGET_IDS = [f"{n}-fmi{v}" for n, v in TARGETS]


def fmu_file(name: str, version: int) -> Path:
    sub = "bench-fmus" if name in BENCH_MODELS else "fmus"
    p = BUILD / sub / f"fmi{version}" / f"{name}.fmu"
    if not p.exists():
        pytest.fail(f"{p} is missing: run 'make fmus' (or 'make sanitize' for {BUILD.name})")
    return p


@dataclass(frozen=True)
class Binary:
    """An FMU's shared library unpacked, with what a C driver needs to call it."""

    name: str
    version: int
    fmu: Path
    lib: Path
    token: str
    step: float
    input_vr: int  # first Real input, 0 if none
    amp: float  # input amplitude that moves the model (3 x the friction force where there is one)
    outputs: tuple[int, ...]  # Real outputs
    param: str  # "vr:value" of a positive Real parameter the driver varies per job, or "0"


def unpack(name: str, version: int, into: Path) -> Binary:
    fmu = fmu_file(name, version)
    md = read_model_description(str(fmu))
    plat = "linux64" if version == 2 else "x86_64-linux"
    d = into / f"{name}-fmi{version}"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    reals = [v for v in md.modelVariables if v.type in ("Real", "Float64")]
    inputs = [v for v in reals if v.causality == "input"]
    forces = [float(v.start) for v in reals if v.causality == "parameter" and v.name in ("fs", "fc") and v.start]
    amp = 3.0 * max(forces) if forces and max(forces) > 0 else 1.0
    step = float(md.defaultExperiment.stepSize) if md.defaultExperiment and md.defaultExperiment.stepSize else 1e-3
    positive = [v for v in reals if v.causality == "parameter" and v.start and float(v.start) > 0]
    preferred = sorted(positive, key=lambda v: PREFERRED_PARAMS.index(v.name) if v.name in PREFERRED_PARAMS else 99)
    param = f"{preferred[0].valueReference}:{float(preferred[0].start)!r}" if preferred else "0"
    return Binary(name, version, fmu, d / "binaries" / plat / f"{md.coSimulation.modelIdentifier}.so", md.guid,
                  step, int(inputs[0].valueReference) if inputs else 0, amp,
                  tuple(int(v.valueReference) for v in reals if v.causality == "output"), param)


# parameters whose small change moves every output (varied per thread job so that jobs differ)
PREFERRED_PARAMS = ("d", "x0", "v0", "kp", "m1", "m")


@functools.cache
def asan_runtime() -> str:
    return subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True, text=True,
                          check=True).stdout.strip()


def child_env(leaks: bool = False) -> dict[str, str]:
    """Environment of a child process that loads the FMUs (sanitizer runtime and options when SANITIZE)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "tests"), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    if SANITIZE:
        env["ASAN_OPTIONS"] = f"detect_leaks={int(leaks)}:halt_on_error=1:abort_on_error=0:exitcode=86"
        env["UBSAN_OPTIONS"] = "halt_on_error=1:print_stacktrace=1:exitcode=87"
    return env


def python_child_env() -> dict[str, str]:
    """A Python child: with SANITIZE, the ASan runtime is preloaded (Python's own leaks are not checked)."""
    env = child_env(leaks=False)
    if SANITIZE:
        env["LD_PRELOAD"] = asan_runtime()
    return env


SANITIZER_MARKS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:", "WARNING: ThreadSanitizer",
                   "ERROR: ThreadSanitizer")


def sanitizer_report(text: str) -> str | None:
    """The first sanitizer report in ``text`` (a few lines of it), or None."""
    for mark in SANITIZER_MARKS:
        i = text.find(mark)
        if i >= 0:
            return text[max(0, i - 200): i + 3000]
    return None


def python() -> str:
    return sys.executable
