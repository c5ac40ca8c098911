"""The FMUs of the commit before issue 18 (5dea460), built beside ours for the floor's "now / before" rows.

Issue 18's targets are ratios against the floor of that commit measured in the same run. :func:`before_build`
exports the commit's tree from this checkout's git history (``git archive``) into
``build/bench/before-<commit>/src``, configures and builds there only the FMUs the benchmarks load
(``build/bench/before-<commit>/build``, no documentation plots) and returns that build directory. The build is
cached: a second run finds the stamp (the full commit hash) and reuses it. Without git, without this history
(a shallow clone, an sdist) or if the build fails, it returns ``None`` with the reason, and the rows say "not
measured".
"""

from __future__ import annotations

import io
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

from common import ROOT

BEFORE_COMMIT = "5dea460"  # "before issue 18": the baseline of its targets
#: the FMUs the floor (e) and the event benchmark (f) load, by build folder
FMUS = {"fmus": ("FrictionMass", "SampledPController", "FloatingOscillator"), "bench-fmus": ("Integrator",)}


class BeforeUnavailableError(RuntimeError):
    """The earlier commit cannot be built here (the message says why)."""


def _git(*args: str) -> subprocess.CompletedProcess[bytes]:
    git = shutil.which("git")
    if git is None:
        raise BeforeUnavailableError("git is not installed")
    return subprocess.run([git, "-C", str(ROOT), *args], capture_output=True, check=False)


def _resolve(commit: str) -> str:
    top = _git("rev-parse", "--show-toplevel")
    if top.returncode != 0 or Path(top.stdout.decode().strip()).resolve() != ROOT.resolve():
        raise BeforeUnavailableError(f"commit {commit} is unavailable: {ROOT} is not a git checkout (an sdist or an "
                                     "export)")
    res = _git("rev-parse", "--verify", "--quiet", f"{commit}^{{commit}}")
    if res.returncode != 0:
        shallow = _git("rev-parse", "--is-shallow-repository").stdout.strip() == b"true"
        why = "this is a shallow clone (git fetch --unshallow gets the history)" if shallow else \
            "not in this checkout's git history"
        raise BeforeUnavailableError(f"commit {commit} is unavailable: {why}")
    return res.stdout.decode().strip()


def _built(build: Path) -> bool:
    return all((build / folder / f"fmi{v}" / f"{n}.fmu").exists() for folder, names in FMUS.items()
               for n in names for v in (2, 3))


def _run(cmd: list[str], log: Path) -> None:
    with log.open("ab") as f:
        f.write(("$ " + " ".join(cmd) + "\n").encode())
        f.flush()
        res = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, check=False)
    if res.returncode != 0:
        raise BeforeUnavailableError(f"building {cmd[-1] if cmd else ''} failed (exit {res.returncode}); see {log}")


def before_build(commit: str = BEFORE_COMMIT, out: Path | None = None) -> Path:
    """The build directory of ``commit``'s FMUs, built if not cached; raises :class:`BeforeUnavailableError`."""
    full = _resolve(commit)
    base = out or ROOT / "build" / "bench" / f"before-{commit}"
    src, build, stamp, log = base / "src", base / "build", base / "commit", base / "build.log"
    if stamp.exists() and stamp.read_text().strip() == full and _built(build):
        return build
    print(f"building the FMUs of commit {commit} (before issue 18) into {build} (once; log: {log})", flush=True)
    if base.exists():
        shutil.rmtree(base)
    src.mkdir(parents=True)
    tar = _git("archive", "--format=tar", full)
    if tar.returncode != 0:
        raise BeforeUnavailableError(f"git archive {commit} failed: {tar.stderr.decode().strip()}")
    with tarfile.open(fileobj=io.BytesIO(tar.stdout)) as t:
        t.extractall(src, filter="data")
    cmake = shutil.which("cmake")
    if cmake is None:
        raise BeforeUnavailableError("cmake is not installed")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run([cmake, "-S", str(src), "-B", str(build), *gen, f"-DPython3_EXECUTABLE={sys.executable}",
          "-DCMAKE_BUILD_TYPE=Release", "-DFRICTIONFMU_DOC_PLOTS=OFF"], log)
    targets = [f"{n}_fmi{v}_fmu" for names in FMUS.values() for n in names for v in (2, 3)]
    _run([cmake, "--build", str(build), "-j", "2", "--target", *targets], log)
    if not _built(build):
        raise BeforeUnavailableError(f"the build of {commit} did not produce every FMU the benchmarks need; see {log}")
    stamp.write_text(full + "\n")
    return build
