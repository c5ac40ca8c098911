"""The package as a user (or a cluster worker) gets it: a wheel built once per test run, installed into its
own venv outside the checkout, and commands run with the checkout hidden.

The wheel is built by pip through the project's build backend (scikit-build-core: CMake builds every FMU
into the package), without build isolation (the test venv holds the pinned build requirements) and with a
persistent CMake tree (``build/wheel``), so a second test run only checks it. xdist workers share one
build per run (a file lock, keyed by the run's id); the run's end removes it (conftest.wheel_dir).

The venv is fresh and holds only the installed wheel; the third-party dependencies come read-only from the
test venv's site-packages through a ``.pth`` line (installing numpy, scipy, matplotlib, dask... again would
cost a minute and test pip, not us). ``pip check`` in that venv proves the wheel's requirements are met.

:func:`hidden_checkout` runs a command in its own mount namespace (``unshare -m``, root only) where a tmpfs
covers the checkout: its sources, ``build/`` and the test venv are gone; the dependencies stay visible
through a bind mount made before the tmpfs. The wheel's venv lives under ``/tmp``, outside the checkout.
"""

from __future__ import annotations

import fcntl
import os
import shlex
import subprocess
import sys
import sysconfig
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from conftest import missing_tool, wheel_dir

ROOT = Path(__file__).resolve().parents[1]
HIDDEN = ROOT  # what a worker on another machine would not have: the checkout (with its build/ and .venv/)


@dataclass(frozen=True)
class Installed:
    wheel: Path
    venv: Path
    deps: Path  # where the bind-mounted dependencies appear
    build_seconds: float

    @property
    def python(self) -> Path:
        return self.venv / "bin" / "python"

    def bin(self, name: str) -> Path:
        return self.venv / "bin" / name


def need_root() -> None:
    if os.geteuid() != 0:
        missing_tool("needs root for 'unshare -m' (a mount namespace hiding the checkout); CI runs as root")


def _build(out: Path) -> float:
    t0 = time.perf_counter()
    env = {**os.environ, "CMAKE_BUILD_PARALLEL_LEVEL": "2"}
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--disable-pip-version-check", "--no-deps",
                    "--no-build-isolation", "-w", str(out), "-C", f"build-dir={ROOT / 'build' / 'wheel'}",
                    str(ROOT)], check=True, env=env, cwd=ROOT)
    return time.perf_counter() - t0


def installed(run_id: str) -> Installed:
    """The wheel of this checkout and a venv holding it (built by the first caller of this test run)."""
    base = wheel_dir(run_id)  # outside the checkout: visible with it hidden
    base.mkdir(parents=True, exist_ok=True)
    with open(base / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = base / "done"
        if not done.exists():
            seconds = _build(base / "dist")
            venv = base / "venv"
            subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
            site = Path(subprocess.run([str(venv / "bin" / "python"), "-c",
                                        "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                       check=True, capture_output=True, text=True).stdout.strip())
            (base / "deps").mkdir(exist_ok=True)
            (site / "_frictionfmu_test_deps.pth").write_text(f"{base / 'deps'}\n")
            wheel = next((base / "dist").glob("frictionfmu-*.whl"))
            subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install",
                            "-q", "--disable-pip-version-check", "--no-deps", str(wheel)], check=True)
            done.write_text(f"{seconds:.1f}\n")
        return Installed(next((base / "dist").glob("frictionfmu-*.whl")), base / "venv", base / "deps",
                         float(done.read_text()))


def hidden_checkout(inst: Installed, command: list[str], cwd: Path, timeout: float,
                    env: dict[str, str] | None = None, popen: bool = False) -> Any:
    """Run ``command`` in a mount namespace where the checkout is an empty tmpfs (see the module docstring): the
    finished process (``subprocess.CompletedProcess``), or with ``popen`` the running one (``Popen``)."""
    site = sysconfig.get_paths()["purelib"]  # the test venv's third-party packages
    q = shlex.quote
    script = (f"mount --make-rprivate / && mount --bind {q(site)} {q(str(inst.deps))} && "
              f"mount -t tmpfs tmpfs {q(str(HIDDEN))} && cd {q(str(cwd))} && exec {shlex.join(command)}")
    full_env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "PYTHON"))}
    full_env.update(env or {})
    args = ["unshare", "-m", "sh", "-c", script]
    if popen:
        return subprocess.Popen(args, env=full_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return subprocess.run(args, env=full_env, capture_output=True, text=True, timeout=timeout)
