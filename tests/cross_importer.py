"""Run our C importer (tests/c/fmi_importer.c) on the binaries of each platform in the archives (issue 14).

One target per platform: the importer is compiled with that platform's compiler and run natively (Linux
x86_64), under wine (Windows x86_64) or under qemu-aarch64 with the Debian cross sysroot (Linux aarch64), on the
library the archive carries for it. Every job of :func:`jobs` runs in one importer process per target (wine and
qemu start once); :func:`results` returns ``{job key: (exit status, output lines)}``.

``python tests/cross_importer.py`` prints the cross-platform comparison against the Linux x86_64 build: the
number of values not bit-identical and, per output that differs, the largest relative difference.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import fmpy
from fmpy import read_model_description

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "tests" / "c" / "fmi_importer.c"
WARN = ["-std=c11", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]


@dataclass(frozen=True)
class Target:
    name: str
    cc: list[str]          # compiler and its target-specific flags
    libs: list[str]        # link libraries
    runner: list[str]      # emulator prefix ([] for native)
    folders: dict[int, str]  # binaries/ folder per FMI version
    ext: str
    windows_paths: bool = False


def fmi_headers() -> Path:
    """The FMI headers of the installed fmpy, the ones CMakeLists.txt builds the FMUs with."""
    return Path(fmpy.__file__).parent / "c-code"


def wine_prefix(build: Path) -> Path:
    return build / "wine"


TARGETS = {
    "linux-x86_64": Target("linux-x86_64", ["gcc"], ["-ldl", "-lm"], [], {2: "linux64", 3: "x86_64-linux"}, ".so"),
    "windows-x86_64": Target("windows-x86_64", ["x86_64-w64-mingw32-gcc", "-D__USE_MINGW_ANSI_STDIO=1", "-static"], [],
                             ["wine"], {2: "win64", 3: "x86_64-windows"}, ".dll", windows_paths=True),
    "linux-aarch64": Target("linux-aarch64", ["aarch64-linux-gnu-gcc"], ["-ldl", "-lm"],
                            ["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu"], {2: "aarch64-linux", 3: "aarch64-linux"},
                            ".so"),
}
REFERENCE = "linux-x86_64"


@dataclass(frozen=True)
class Job:
    key: str            # e.g. "FrictionMass-fmi3-conform"
    model: str
    version: int
    args: tuple[str, ...]  # after LIB VER TOKEN
    columns: tuple[str, ...] = ()  # output names of a run (after t)


# closed-form cases: parameters by name; a ramp input (u = rate t) where "ramp" is given
CASES: dict[str, dict] = {
    "FrictionMass-slide_to_rest": {"model": "FrictionMass", "h": 0.01, "n": 200, "ramp": None,
                                   "set": {"m": 1.0, "b": 0.5, "fc": 2.0, "fs": -1.0, "x0": 0.1, "v0": 3.0}},
    "FrictionMass-breakaway": {"model": "FrictionMass", "h": 0.01, "n": 300, "ramp": 1.7,
                               "set": {"m": 1.0, "b": 0.5, "fc": 2.0, "fs": 3.0, "x0": 0.0, "v0": 0.0}},
    "FloatingOscillator-mass1_stuck": {"model": "FloatingOscillator", "h": 1e-3, "n": 500, "ramp": None,
                                       "set": {"m1": 80.0, "m2": 100.0, "k": 1e7 / 90, "c": 0.0, "fc": 111.0,
                                               "fs": 137.0, "x1_0": 0.0, "v1_0": 0.0, "x2_0": 1e-3, "v2_0": 0.0}},
    "FloatingOscillator-frictionless": {"model": "FloatingOscillator", "h": 1e-3, "n": 500, "ramp": None,
                                        "set": {"m1": 80.0, "m2": 100.0, "k": 1e5, "c": 0.0, "fc": 0.0, "fs": 0.0,
                                                "x1_0": 0.0, "v1_0": 0.5, "x2_0": 0.0, "v2_0": -0.2}},
}


def _md(build: Path, model: str, version: int):  # type: ignore[no-untyped-def]
    return read_model_description(str(build / "fmus" / f"fmi{version}" / f"{model}.fmu"))


def _outputs(md) -> list[tuple[str, str]]:  # type: ignore[no-untyped-def]
    """(kind, name) of every output: 'r' Real / Float64, 'i' Integer / Int32."""
    return [("r" if v.type in ("Real", "Float64") else "i", v.name) for v in md.modelVariables
            if v.causality == "output" and v.type in ("Real", "Float64", "Integer", "Int32")]


def jobs(build: Path, models: list[str]) -> list[Job]:
    out: list[Job] = []
    for model in models:
        for ver in (2, 3):
            md = _md(build, model, ver)
            vr = {v.name: v.valueReference for v in md.modelVariables}
            fixed = next(v for v in md.modelVariables if v.causality == "parameter" and v.variability == "fixed"
                         and v.type in ("Real", "Float64"))
            outs = _outputs(md)
            reals = [n for k, n in outs if k == "r"]
            out.append(Job(f"{model}-fmi{ver}-conform", model, ver,
                           ("conform", str(fixed.valueReference), str(vr[reals[0]]),
                            ",".join(str(vr[n]) for n in reals))))
            de = md.defaultExperiment
            n = round((float(de.stopTime) - float(de.startTime)) / float(de.stepSize))
            spec = ",".join(f"{k}{vr[name]}" for k, name in outs)
            names = tuple(name for _, name in outs)
            out.append(Job(f"{model}-fmi{ver}-default", model, ver,
                           ("run", repr(float(de.stepSize)), str(n), "-", spec), names))
            for case, c in CASES.items():
                if c["model"] != model:
                    continue
                sets = ",".join(f"{vr[k]}={v!r}" for k, v in c["set"].items())
                ramp = (str(vr["u"]), str(vr["du"]), repr(c["ramp"])) if c["ramp"] is not None else ()
                out.append(Job(f"{case}-fmi{ver}", model, ver,
                               ("run", repr(c["h"]), str(c["n"]), sets, spec, *ramp), names))
    return out


def _token(md) -> str:  # type: ignore[no-untyped-def]
    return md.guid if md.fmiVersion.startswith("2") else md.instantiationToken


def _host_path(target: Target, p: Path) -> str:
    return "Z:" + str(p).replace("/", "\\") if target.windows_paths else str(p)


def compile_importer(target: Target, fmi_headers: Path, out_dir: Path) -> Path:
    exe = out_dir / f"fmi_importer-{target.name}{'.exe' if target.windows_paths else ''}"
    cmd = [*target.cc, *WARN, f"-I{fmi_headers}", str(SOURCE), "-o", str(exe), *target.libs]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{res.stderr}")
    return exe


def run_target(target: Target, build: Path, models: list[str], fmi_headers: Path, work: Path,
               timeout: float = 600.0) -> dict[str, tuple[int, list[str]]]:
    """Compile the importer for `target`, run every job on the target's binaries from the archives."""
    build, work = build.resolve(), work.resolve()
    work.mkdir(parents=True, exist_ok=True)
    exe = compile_importer(target, fmi_headers, work)
    todo = jobs(build, models)
    lines = []
    for j in todo:
        md = _md(build, j.model, j.version)
        member = f"binaries/{target.folders[j.version]}/{j.model}{target.ext}"
        with zipfile.ZipFile(build / "fmus" / f"fmi{j.version}" / f"{j.model}.fmu") as z:
            lib = Path(z.extract(member, work / f"fmi{j.version}" / j.model))
        lines.append(" ".join([_host_path(target, lib), str(j.version), _token(md), *j.args]))
    batch = work / "jobs.txt"
    batch.write_text("\n".join(lines) + "\n")
    env = dict(os.environ)
    if target.windows_paths:
        env.update(WINEPREFIX=str(wine_prefix(build)), WINEDEBUG="-all", WINEDLLOVERRIDES="mscoree,mshtml=")
    cmd = [*target.runner, str(exe), "batch", _host_path(target, batch)]
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    out: dict[str, tuple[int, list[str]]] = {}
    current: list[str] | None = None
    k = 0
    for line in res.stdout.splitlines():
        if line.startswith("== job "):
            current = []
        elif line.startswith("== rc ") and current is not None:
            out[todo[k].key] = (int(line[6:]), current)
            k += 1
            current = None
        elif current is not None:
            current.append(line)
    if k != len(todo):
        raise AssertionError(f"{' '.join(cmd)}: {k} of {len(todo)} jobs reported (exit {res.returncode})\n"
                             f"{res.stderr[-2000:]}")
    return out


def table(lines: list[str]) -> list[list[float]]:
    return [[float(x) for x in line.split()] for line in lines]


def compare(ref: list[list[float]], got: list[list[float]]) -> tuple[list[float], int, int]:
    """Per column: max |a - b| / max(|a|, |b|) over the values (the relative difference the tests bound);
    values not bit-identical; values compared."""
    worst = [0.0] * len(ref[0])
    differ = 0
    for r, g in zip(ref, got, strict=True):
        for j, (a, b) in enumerate(zip(r, g, strict=True)):
            if a != b:
                differ += 1
                worst[j] = max(worst[j], abs(a - b) / max(abs(a), abs(b)))
    return worst, differ, len(ref[0]) * len(ref)


def main() -> int:
    build = ROOT / os.environ.get("FRICTIONFMU_BUILD", "build")
    headers = fmi_headers()
    models = sorted(p.parent.name for p in (ROOT / "fmus").glob("*/model.toml"))
    res = {}
    for name, t in TARGETS.items():
        t0 = time.perf_counter()
        res[name] = run_target(t, build, models, headers, build / "importer" / name)
        print(f"{name}: {len(res[name])} jobs in {time.perf_counter() - t0:.1f} s")
    for j in jobs(build, models):
        if not j.columns:
            continue
        ref = table(res[REFERENCE][j.key][1])
        for name in TARGETS:
            if name == REFERENCE:
                continue
            worst, differ, total = compare(ref, table(res[name][j.key][1]))
            cols = ", ".join(f"{c} {w:.1e}" for c, w in zip(("t", *j.columns), worst, strict=True) if w > 0)
            print(f"{j.key:42s} {name:15s} {differ:5d}/{total:5d} differ{'; ' + cols if cols else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
