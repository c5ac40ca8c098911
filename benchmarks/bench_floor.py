"""(e) The floor: what the FMUs' own FMI layer costs, measured by a minimal plain-C importer (``floor.c``).

``floor.c`` dlopens the built binaries and drives the Budai & Kovacs point-A loop with nothing but the FMI
calls (see its header for every figure). This module compiles it, unpacks the FMUs' binaries, runs it for
FMI 2 and 3 and, for the per-call instruction counts, once under callgrind (valgrind). With ``before`` (the
build directory of an earlier commit, e.g. ``git archive <commit> | tar -x -C /tmp/b && cmake ... -B
/tmp/b/build``) the same program runs on those binaries too, alternately with ours, so both are measured
side by side and the loop's final state is compared bit for bit. The program also runs the native loop's C
source on the same instances (``native_rec``: ``fmx_run`` called from C, no Python), so the cost of the loop
itself is measured beside the hand-written one, in time and in instructions.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import time
import zipfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import fmpy
from common import POINT_A, ROOT, TABLE1, budai_loop
from fmpy import read_model_description
from frictionfmu.native import NativeMaster, native_cflags

SOURCE = Path(__file__).with_name("floor.c")
LOADER_DIR = Path(__file__).resolve().parents[1] / "tests" / "c"  # fmi_load.h, the C drivers' FMI loading
NATIVE_DIR = Path(__file__).resolve().parents[1] / "tools" / "frictionfmu"  # native_loop.c, the native C loop
PLATFORM = {2: "linux64", 3: "x86_64-linux"}
#: instance role -> (FMU name, folder under the build directory, start values)
INSTANCES: dict[str, tuple[str, str, dict[str, float]]] = {
    "plant": ("FrictionMass", "fmus", dict(TABLE1)),
    # x = the plant's x0, as a master's initialization passes it on: the sample at t0 is then u(x0) whether or
    # not the controller retakes it when x is set again at t0 (it does since issue 12), so the loop's result
    # is comparable bit for bit with earlier builds
    "ctrl": ("SampledPController", "fmus", {**POINT_A, "x": TABLE1["x0"]}),
    # sliding forward under u > fc from v0 > 0: accelerates towards (u - fc)/b, never reaches v = 0
    "slide": ("FrictionMass", "fmus", {"m": 7.58e-5, "b": 1e-4, "fc": 1.05e-2, "x0": 0.0, "v0": 1.0, "u": 0.02}),
    "integ": ("Integrator", "bench-fmus", {"u": 1.0}),
    # both masses sliding at 10 m/s under a large force: mass 1 never comes near v1 = 0
    "osc": ("FloatingOscillator", "fmus", {"v1_0": 10.0, "v2_0": 10.0, "u": 1000.0}),
}
VRS = {"plant": ("x", "v", "u", "events"), "ctrl": ("x", "u"), "slide": ("events",), "osc": ("events",)}
CG_FUNCS = ("w_get_plant_x", "w_set_ctrl_x", "w_get_ctrl_u", "w_set_plant_u", "w_step_ctrl", "w_step_plant",
            "w_step_slide", "w_step_integ", "w_step_osc", "w_copy", "w_macro_rec", "w_native_rec")


def compile_floor(out_dir: Path) -> Path:
    """Compile floor.c against fmpy's FMI headers and tests/c/fmi_load.h, with the native loop's
    native_loop.c (its flags as frictionfmu.native builds it, without -shared), into ``out_dir/floor``."""
    exe = out_dir / "floor"
    out_dir.mkdir(parents=True, exist_ok=True)
    headers = Path(fmpy.__file__).parent / "c-code"
    cc = os.environ.get("CC", "cc")
    warn = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
    objs = []
    for src, flags in ((SOURCE, ["-O2", "-std=c11"]),
                       (NATIVE_DIR / "native_loop.c", [f for f in native_cflags() if f not in ("-shared", "-fPIC")])):
        obj = out_dir / f"{src.stem}.o"
        subprocess.run([cc, *flags, *warn, f"-I{headers}", f"-I{LOADER_DIR}", f"-I{NATIVE_DIR}", "-c", str(src), "-o",
                        str(obj)], check=True)
        objs.append(str(obj))
    subprocess.run([cc, *objs, "-o", str(exe), "-ldl", "-lm"], check=True)
    return exe


def _unpack(build: Path, folder: str, name: str, fmi: int, dest: Path) -> tuple[Path, Any]:
    fmu = build / folder / f"fmi{fmi}" / f"{name}.fmu"
    if not fmu.exists():
        raise FileNotFoundError(f"{fmu} is missing: build the FMUs first (make fmus)")
    d = dest / f"fmi{fmi}" / name
    if d.exists():
        shutil.rmtree(d)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    return d / "binaries" / PLATFORM[fmi] / f"{name}.so", read_model_description(str(fmu))


def floor_args(build: Path, fmi: int, dest: Path) -> list[str]:
    """The floor program's key=value arguments for the FMUs of one build directory."""
    args = [f"fmi={fmi}"]
    for role, (name, folder, starts) in INSTANCES.items():
        lib, md = _unpack(build, folder, name, fmi, dest)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        token = md.guid if fmi == 2 else md.instantiationToken
        args += [f"{role}={lib}", f"{role}.token={token}",
                 f"{role}.start={','.join(f'{vr[k]}:{v!r}' for k, v in starts.items())}"]
        args += [f"vr.{role}.{k}={vr[k]}" for k in VRS.get(role, ())]
    return args


def _run(exe: Path, args: list[str], steps: int, repeat: int) -> dict[str, Any]:
    out = subprocess.run([str(exe), *args, f"steps={steps}", f"repeat={repeat}"], check=True, capture_output=True,
                         text=True)
    res = json.loads(out.stdout)
    if res["slide_events"] != 0 or res["osc_events"] != 0:
        raise RuntimeError(f"the doStep benchmarks had stick/slip events ({res['slide_events']}, "
                           f"{res['osc_events']}; meant to have none)")
    return res


def callgrind_counts(exe: Path, args: list[str], out_dir: Path, steps: int) -> dict[str, float]:
    """Instructions per call of each FMI call kind (inclusive, through the floor's w_* wrappers)."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        raise RuntimeError("valgrind is not installed: the per-call instruction counts need callgrind")
    prof = out_dir / f"callgrind.{args[0].replace('=', '')}.out"
    subprocess.run([valgrind, "--tool=callgrind", f"--callgrind-out-file={prof}", str(exe), *args, "mode=cg",
                    f"steps={steps}", "repeat=1"], check=True, capture_output=True)
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(prof)], check=True,
                          capture_output=True, text=True).stdout
    counts: dict[str, float] = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+)\s.*:(w_\w+)\b", line)
        if m and m.group(2) in CG_FUNCS:
            counts[m.group(2)[2:]] = int(m.group(1).replace(",", "")) / steps
    missing = [f for f in CG_FUNCS if f[2:] not in counts]
    if missing:
        raise RuntimeError(f"callgrind_annotate gave no count for {missing} ({prof})")
    return counts


H, N_SHORT = 1e-4, 1000  # the floor's step and the native loop's short run (steps)


class _TimedLoop:
    """The native library with its loop call (fmx_run) timed in CPU time: what the C loop costs apart from the
    run's Python side (the plan's arrays for the run, the output buffer, the rows returned). Wraps the master's
    private library handle (a benchmark's view inside; the master itself is unchanged)."""

    def __init__(self, lib: Any) -> None:
        self._lib = lib
        self.seconds = 0.0

    def __getattr__(self, name: str) -> Any:
        fn = getattr(self._lib, name)
        if name != "fmx_run":
            return fn

        def timed(*args: Any) -> Any:
            t0 = time.process_time()
            try:
                return fn(*args)
            finally:
                self.seconds += time.process_time() - t0
        return timed


def native_master(fmi: int, steps: int) -> tuple[NativeMaster, _TimedLoop]:
    """The native loop on the floor's terms: the Budai loop at h = 1e-4 s recording plant x, plant v, ctrl u;
    and the timer of its C loop alone."""
    nat = NativeMaster(budai_loop(fmi, step=H, stop=(N_SHORT + steps) * H), fmi_version=fmi)
    timed = _TimedLoop(nat._nat.lib)
    nat._nat = replace(nat._nat, lib=timed)
    return nat, timed


def native_ns(nat: NativeMaster, timed: _TimedLoop, steps: int, repeat: int) -> tuple[float, float]:
    """The native loop's cost per macro step [ns], of the whole run and of its C loop alone: CPU time, best of
    ``repeat``; the difference of two run lengths (N_SHORT and N_SHORT + steps) cancels initialisation."""
    def best(n: int) -> tuple[float, float]:
        t, c = float("inf"), float("inf")
        for _ in range(repeat):
            timed.seconds = 0.0
            t0 = time.process_time()
            nat.run(stop=n * H)
            t = min(t, time.process_time() - t0)
            c = min(c, timed.seconds)
        return t, c
    (t1, c1), (t2, c2) = best(N_SHORT), best(N_SHORT + steps)
    return (t2 - t1) / steps * 1e9, (c2 - c1) / steps * 1e9


def _best(runs: list[dict[str, Any]]) -> dict[str, float]:
    return {k: min(r["ns"][k] for r in runs) for k in runs[0]["ns"]}


def run(fmi_version: int = 2, quick: bool = False, before: Path | None = None,
        before_missing: str = "") -> dict[str, Any]:
    """``before``: the build directory of an earlier commit, measured beside ours; without it,
    ``before_missing`` says why (the "now / before" rows then say "not measured" and why)."""
    steps, repeat, rounds = (5000, 3, 1) if quick else (20000, 7, 5)
    out_dir = ROOT / "build" / "bench" / "floor"
    exe = compile_floor(out_dir)
    res: dict[str, Any] = {"name": "e. floor: the FMI layer from a plain-C importer", "steps": steps, "repeat": repeat,
                           "rounds": rounds, "before_missing": "" if before else before_missing or "no --before"}
    for fmi in (2, 3):
        ours = floor_args(ROOT / "build", fmi, out_dir / "now")
        theirs = floor_args(before, fmi, out_dir / "before") if before else None
        runs_now, runs_before, natives, loops = [], [], [], []
        nat, timed = native_master(fmi, steps)
        try:
            for k in range(rounds):  # interleaved, so all meet the same load; the order turns every round
                if theirs and k % 2 == 1:
                    runs_before.append(_run(exe, theirs, steps, repeat))
                runs_now.append(_run(exe, ours, steps, repeat))
                whole, loop = native_ns(nat, timed, steps, repeat)
                natives.append(whole)
                loops.append(loop)
                if theirs and k % 2 == 0:
                    runs_before.append(_run(exe, theirs, steps, repeat))
        finally:
            nat.close()
        per_round = sorted(n / r["ns"]["macro_rec"] for n, r in zip(natives, runs_now, strict=True))
        r: dict[str, Any] = {"ns": _best(runs_now), "x_end": runs_now[0]["x_end_bits"], "native_ns": min(natives),
                             "native_loop_ns": min(loops), "native_over_floor_rounds": per_round,
                             "ir": callgrind_counts(exe, ours, out_dir, steps)}
        if theirs:
            r["macro_over_before_rounds"] = sorted(a["ns"]["macro"] / b["ns"]["macro"]
                                                   for a, b in zip(runs_now, runs_before, strict=True))
            r["before"] = {"ns": _best(runs_before), "x_end": runs_before[0]["x_end_bits"],
                           "ir": callgrind_counts(exe, theirs, out_dir / "before", steps)}
            if r["before"]["x_end"] != r["x_end"]:
                raise RuntimeError(f"FMI {fmi}: the loop's final x differs from the earlier build's "
                                   f"({r['x_end']} vs {r['before']['x_end']}): results are not bit-identical")
        res[f"fmi{fmi}"] = r
    ns = res[f"fmi{fmi_version}"]["ns"]
    res["detail"] = (f"FMI {fmi_version}: macro step {ns['macro']:.0f} ns ({ns['macro_rec']:.0f} ns with the native "
                     f"loop's 3 recorded values); steps {steps}, best of {repeat} x {rounds} rounds, floor and "
                     "native loop interleaved" + (f"; before: {before}" if before else ""))
    return res


MACRO_CALLS = ("get_plant_x", "set_ctrl_x", "get_ctrl_u", "set_plant_u", "step_ctrl", "step_plant")


def macro_ir(ir: dict[str, float]) -> float:
    """Instructions of one coupled macro step: its six calls as made in the loop."""
    return sum(ir[k] for k in MACRO_CALLS)


def rows(res: dict[str, Any], fmi_version: int) -> list[tuple[str, str, str, str, str, bool | None]]:
    """Table rows: (benchmark, measured, baseline, ratio, target, met) for the FMI version of the run; met is
    None for a row without a target."""
    r = res[f"fmi{fmi_version}"]
    ns, ir = r["ns"], r["ir"]
    q = r["native_ns"] / ns["macro_rec"]
    spread = r.get("native_over_floor_rounds", [q])
    out: list[tuple[str, str, str, str, str, bool | None]] = [
        ("e. native loop / floor (3 recorded)", f"{r['native_ns']:.0f} ns", f"{ns['macro_rec']:.0f} ns",
         f"{q:.2f}x (rounds {spread[0]:.2f}-{spread[-1]:.2f})", "<= 1.1x", q <= 1.1)]
    if "native_loop_ns" in r:
        out.append(("   of it the C loop alone (fmx_run)", f"{r['native_loop_ns']:.0f} ns", f"{ns['macro_rec']:.0f} ns",
                    f"{r['native_loop_ns'] / ns['macro_rec']:.2f}x", "", None))
    if "native_rec" in ns:
        out.append(("   the C loop driven from C (floor.c)", f"{ns['native_rec']:.0f} ns", f"{ns['macro_rec']:.0f} ns",
                    f"{ns['native_rec'] / ns['macro_rec']:.2f}x (Ir {ir['native_rec']:.0f} / {ir['macro_rec']:.0f})",
                    "", None))
    if "before" in r:
        b = r["before"]["ns"]
        q = ns["macro"] / b["macro"]
        mr = r.get("macro_over_before_rounds", [q])
        out.append(("   floor macro step, now / before", f"{ns['macro']:.0f} ns", f"{b['macro']:.0f} ns before",
                    f"{q:.2f}x (rounds {mr[0]:.2f}-{mr[-1]:.2f})", "<= 0.5x", q <= 0.5))
    else:
        out.append(("   floor macro step, now / before", f"{ns['macro']:.0f} ns", "before: not measured",
                    f"not measured ({res.get('before_missing') or 'no --before'})", "<= 0.5x", None))
    for key, label in (("get_plant_x", "scalar get (plant x)"), ("set_ctrl_x", "scalar set (ctrl x)"),
                       ("set_plant_u", "scalar set (plant u)")):
        q = ns[key] / ns["copy"]
        out.append((f"   {label} / pointer copy", f"{ns[key]:.1f} ns", f"{ns['copy']:.1f} ns", f"{q:.1f}x",
                    "<= 4x", q <= 4))
    for key, label, target in (("step_slide", "FrictionMass doStep", 2.0), ("step_osc", "FloatingOscillator doStep",
                                                                            3.0)):
        q = ns[key] / ns["step_integ"]
        qi = ir[key] / ir["step_integ"]
        out.append((f"   {label} / Integrator", f"{ns[key]:.0f} ns", f"{ns['step_integ']:.0f} ns",
                    f"{q:.2f}x (Ir {qi:.2f}x)", f"<= {target:g}x", q <= target))
    bir = r["before"]["ir"] if "before" in r else None
    m_now, m_before = macro_ir(ir), macro_ir(bir) if bir else None
    out.append(("   Ir per macro step (callgrind)", f"{m_now:.0f}",
                f"{m_before:.0f} before" if m_before else "before: not measured",
                f"{m_now / m_before:.2f}x" if m_before else "not measured", "<= 0.5x",
                m_now <= 0.5 * m_before if m_before else None))
    for key, label in IR_ROWS:
        out.append((f"   Ir per {label} (callgrind)", f"{ir[key]:.0f}", f"{bir[key]:.0f} before" if bir else "",
                    f"{ir[key] / bir[key]:.2f}x" if bir else "", "", None))
    return out


#: the per-call instruction counts the table shows: (floor key, label)
IR_ROWS = (("get_plant_x", "get"), ("set_plant_u", "set"), ("step_plant", "doStep FrictionMass (loop)"),
           ("step_slide", "doStep FrictionMass (sliding)"), ("step_osc", "doStep FloatingOscillator"),
           ("step_ctrl", "doStep SampledPController"), ("step_integ", "doStep Integrator"))


def breakdown(res: dict[str, Any]) -> str:
    """The floor's per-call figures for FMI 2 and 3 (ns and callgrind Ir), now and before if measured."""
    keys = list(res["fmi2"]["ns"])
    head = ["call", *[f"FMI {v} {w}" for v in (2, 3) for w in ("ns", "Ir")]]
    cols = [("fmi2", None), ("fmi3", None)]
    if "before" in res["fmi2"]:
        head += [f"FMI {v} before {w}" for v in (2, 3) for w in ("ns", "Ir")]
        cols += [("fmi2", "before"), ("fmi3", "before")]
    irkey = {"get_plant_x": "get_plant_x", "set_ctrl_x": "set_ctrl_x", "set_get_ctrl": "get_ctrl_u",
             "set_plant_u": "set_plant_u", "step_ctrl": "step_ctrl", "step_slide": "step_slide",
             "step_integ": "step_integ", "step_osc": "step_osc", "copy": "copy", "macro_rec": "macro_rec",
             "native_rec": "native_rec"}
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for k in keys:
        cells = [k]
        for v, b in cols:
            r = res[v][b] if b else res[v]
            cells.append(f"{r['ns'][k]:.1f}")
            cells.append(f"{macro_ir(r['ir']):.0f}" if k == "macro" else f"{r['ir'][irkey[k]]:.0f}" if k in irkey
                         else "")
        lines.append("| " + " | ".join(cells) + " |")
    cells = ["step_plant (in the loop)"]
    for v, b in cols:
        r = res[v][b] if b else res[v]
        cells += ["", f"{r['ir']['step_plant']:.0f}"]
    lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
