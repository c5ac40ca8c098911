"""Compile the pure C cores (src_c/friction, src_c/control) into one shared library for tests.

The cores know nothing of FMI, so tests call them directly through cffi (ABI mode). The library is
rebuilt when any core source changes; it is compiled with the project's warning flags (-Werror).

Several test processes (pytest-xdist workers) may ask for the same library at once: each compiles into a
private temporary file and renames it into place (atomic), so a library is visible only once complete and
no process ever loads a half-written one (no retry needed).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import cffi

ROOT = Path(__file__).resolve().parents[1]
CORE_DIRS = [ROOT / "src_c" / "friction", ROOT / "src_c" / "control"]
CFLAGS = ["-std=c11", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]


def _sources() -> list[Path]:
    return sorted(p for d in CORE_DIRS for p in d.glob("*.c"))


def core_library() -> Path:
    """Build (if stale) and return the path of the test build of the C cores."""
    srcs = _sources()
    digest = hashlib.sha256()
    for p in srcs + sorted(p for d in CORE_DIRS for p in d.glob("*.h")):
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


def load_core(cdef: str) -> tuple[cffi.FFI, object]:
    """Return (ffi, lib) for the C cores with the declarations in ``cdef``."""
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    return ffi, ffi.dlopen(str(core_library()))
