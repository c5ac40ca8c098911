"""Compile the pure C cores (src_c/friction, src_c/control) into one shared library for tests.

The cores know nothing of FMI, so tests call them directly through cffi (ABI mode). The library is
rebuilt when any core source changes; it is compiled with the project's warning flags (-Werror).

Several test processes (pytest-xdist workers) may ask for the same library at once: each compiles into a
private temporary file and renames it into place (atomic), so a library is visible only once complete and
no process ever loads a half-written one (no retry needed).
The declarations cffi needs are read from the real headers (:func:`header_cdef`: the C preprocessor's
output), never copied into a test, so a changed struct changes the test's view of it too.
"""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import tempfile
from pathlib import Path

import cffi
from frictionfmu.analytic.kim_singh import FloatingOscillator

ROOT = Path(__file__).resolve().parents[1]
CORE_DIRS = [ROOT / "src_c" / "friction", ROOT / "src_c" / "control"]
CFLAGS = ["-std=c11", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
#: System headers the core headers include, replaced by empty stand-ins when preprocessing for cffi
#: (cffi knows size_t; the real headers hold compiler extensions its parser refuses).
SYSTEM_HEADERS = ("stddef.h", "float.h", "math.h")
_INT_DEFINE = re.compile(r"#define\s+(\w+)\s+(\d+)\s*(?:/\*.*)?$")


def _sources() -> list[Path]:
    return sorted(p for d in CORE_DIRS for p in d.glob("*.c"))


def _headers() -> list[Path]:
    return sorted(p for d in CORE_DIRS for p in d.glob("*.h"))


def core_library() -> Path:
    """Build (if stale) and return the path of the test build of the C cores.

    The library is compiled to a temporary name and renamed into place, so concurrent test processes
    (pytest-xdist) never load a half-written file: each either builds its own copy or finds the complete one.
    """
    srcs = _sources()
    digest = hashlib.sha256()
    for p in srcs + _headers():
        digest.update(p.name.encode())
        digest.update(p.read_bytes())
    out_dir = ROOT / "build" / "test-core"
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = out_dir / f"libcore-{digest.hexdigest()[:16]}.so"
    if not lib.exists():
        includes = [f"-I{d}" for d in CORE_DIRS]
        fd, tmp = tempfile.mkstemp(suffix=".so", dir=out_dir)
        os.close(fd)
        try:
            subprocess.run(["gcc", *CFLAGS, *includes, *map(str, srcs), "-o", tmp, "-lm"], check=True)
            os.replace(tmp, lib)  # complete before it is visible under its name
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return lib


def header_cdef(*headers: str) -> str:
    """The declarations of the named core headers (e.g. ``"pulse_design.h"``) as cffi reads them.

    The headers are run through the C preprocessor (``gcc -E -P``, the system headers they include
    replaced by empty files), so every typedef, enum and prototype is the compiler's own view of the
    real header. Integer ``#define`` constants of those headers are appended (cffi understands them).
    """
    with tempfile.TemporaryDirectory() as stub:
        for name in SYSTEM_HEADERS:
            Path(stub, name).write_text("")
        src = "".join(f'#include "{h}"\n' for h in headers)
        cmd = ["gcc", "-E", "-P", "-nostdinc", f"-I{stub}", *(f"-I{d}" for d in CORE_DIRS), "-x", "c", "-"]
        decls = subprocess.run(cmd, input=src, capture_output=True, text=True, check=True).stdout
    defines = []
    for h in headers:
        path = next(d / h for d in CORE_DIRS if (d / h).exists())
        for line in path.read_text().splitlines():
            m = _INT_DEFINE.match(line.strip())
            if m:
                defines.append(f"#define {m.group(1)} {m.group(2)}")
    return decls + "\n" + "\n".join(defines) + "\n"


def load_core(cdef: str) -> tuple[cffi.FFI, object]:
    """Return (ffi, lib) for the C cores with the declarations in ``cdef``."""
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    return ffi, ffi.dlopen(str(core_library()))


def load_headers(*headers: str) -> tuple[cffi.FFI, object]:
    """Return (ffi, lib) for the C cores with the declarations of the named headers (:func:`header_cdef`)."""
    return load_core(header_cdef(*headers))


def pulse_plant(ffi: cffi.FFI, p: FloatingOscillator, **overrides: float) -> object:
    """A C ``PulsePlant`` (the design model of ``pulse_design.h``) of the floating oscillator ``p``, undamped
    (``c = 0``), with any of ``m1, m2, k, c, fc, fs, u_max`` replaced by ``overrides`` (e.g. invalid values)."""
    vals = {"m1": p.m1, "m2": p.m2, "k": p.k, "c": 0.0, "fc": p.fc, "fs": p.fs, "u_max": p.u_max, **overrides}
    u_max = vals.pop("u_max")
    return ffi.new("PulsePlant *", {"osc": vals, "u_max": u_max})
