"""Speed and memory benchmarks of the native loop (``make bench``); every number beside its baseline.

a. native loop vs the fmpy master, per coupled macro step (target >= 50x);
b. native loop vs an event-driven scipy solve_ivp simulation at equal or better accuracy (>= 200x);
c. FrictionMass doStep vs the trivial Integrator FMU (within 5x), timed through frictionfmu.native.step_only;
d. a 100 x 100 stability-map sweep serially and on Dask with 2 workers (< 60 s), memory per instance;
e. the floor (benchmarks/floor.c, a plain-C importer): native loop / floor (<= 1.1x), scalar get/set against a
   plain pointer copy (<= 4x), FrictionMass / FloatingOscillator doStep against the Integrator (<= 2x, 3x),
   callgrind instructions per call, and against the binaries of the commit before issue 18 (5dea460, built
   once into build/bench/before-5dea460 from this checkout's git history; --before BUILD_DIR or
   FRICTIONFMU_BENCH_BEFORE: another build directory instead; without the history the rows say "not measured");
f. the event-exact loop (FMI 3 event mode) per recorded step, also with the FMUs of --before-events BUILD_DIR.

Every row with a target says PASS or FAIL.

Prints a table and writes build/bench/results.json and build/bench/results.md.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # no idle BLAS threads spinning beside the timed loops

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import before_build
import bench_dostep
import bench_events
import bench_floor
import bench_loop
import bench_scipy
import bench_sweep
from common import ROOT
from frictionfmu.native import native_library


def _rows(res: dict[str, dict[str, Any]], fmi_version: int) -> list[tuple[str, str, str, str, str, str]]:
    a, b, c, d = res["a"], res["b"], res["c"], res["d"]
    sp_all = b["scipy"]
    rows = [
        ("a. macro step, closed loop", f"{a['native_us_per_step']:.3f} us native",
         f"{a['fmpy_us_per_step']:.1f} us fmpy", f"{a['ratio']:.0f}x", ">= 50x", _ok(a["ratio"] >= 50)),
        ("b. closed loop vs solve_ivp", f"{b['native_ms']:.2f} ms, err {b['native_max_err']:.0e}", "", "",
         ">= 200x", _ok(b["ratio"] >= 200)),
        *[(f"   scipy {sp['method']} rtol {sp['rtol']:g}", "", f"{sp['ms']:.0f} ms, err {sp['max_err']:.0e}",
           f"{sp['ratio']:.0f}x", "", "" if sp["native_as_accurate"] else "(less accurate native)")
          for sp in sp_all],
        ("c. doStep FrictionMass/Integrator", f"{c['plant_ns']:.0f} ns", f"{c['integrator_ns']:.0f} ns",
         f"{c['ratio']:.2f}x", "<= 5x", _ok(c["ratio"] <= 5)),
        ("d. 100x100 sweep, Dask 2 workers", f"{d['dask_s']:.1f} s",
         f"{d['serial_s']:.1f} s serial{'' if d['serial_measured'] else ' (extrap.)'}", f"{d['ratio']:.2f}x",
         "< 60 s", _ok(d["dask_s"] < 60)),
        ("   memory per FMU instance", f"{d['kib_per_instance']:.0f} KiB",
         f"{d['kib_per_closed_loop']:.0f} KiB/loop", "", "", ""),
    ]
    rows += [(*r[:5], "" if r[5] is None else _ok(r[5])) for r in bench_floor.rows(res["e"], fmi_version)]
    f = res["f"]
    rows += [("f. event-exact loop per recorded step", f"{f['event_us_per_recorded_step']:.2f} us FMI 3 events",
              f"{f['fixed_us_per_recorded_step']:.2f} us fixed h", f"{f['ratio']:.1f}x", "", ""),
             ("   vs the exact fixed grid (10 us)", "", f"{f['fixed_exact_us_per_recorded_step']:.2f} us",
              f"{f['ratio_vs_exact_fixed']:.2f}x", "", "")]
    if "before_event_us_per_recorded_step" in f:
        rows.append(("   event-exact, now / before", f"{f['event_us_per_recorded_step']:.2f} us",
                     f"{f['before_event_us_per_recorded_step']:.2f} us before", f"{f['ratio_vs_before']:.2f}x", "",
                     ""))
    return rows


def _ok(flag: bool) -> str:
    return "PASS" if flag else "FAIL"


def _table(rows: list[tuple[str, ...]]) -> str:
    head = ("benchmark", "measured", "baseline", "ratio", "target", "")
    w = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    fmt = "| " + " | ".join(f"{{:{n}}}" for n in w) + " |"
    lines = [fmt.format(*head), "|" + "|".join("-" * (n + 2) for n in w) + "|"]
    lines += [fmt.format(*r) for r in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmi-version", type=int, choices=(2, 3), default=2)
    ap.add_argument("--quick", action="store_true", help="shorter runs (a smoke test, not the numbers)")
    ap.add_argument("--only", default="abcdef", help="which benchmarks to run, e.g. 'ab'")
    ap.add_argument("--before", type=Path, default=os.environ.get("FRICTIONFMU_BENCH_BEFORE") or None,
                    help="build directory of an earlier commit: the floor (e) measures its FMUs beside ours "
                         f"(default: commit {before_build.BEFORE_COMMIT}, built once from the git history)")
    ap.add_argument("--before-events", type=Path, default=os.environ.get("FRICTIONFMU_BENCH_BEFORE_EVENTS") or None,
                    help="build directory of an earlier commit with FMI 3 event mode, for f (default: --before)")
    ap.add_argument("--out", type=Path, default=ROOT / "build" / "bench")
    args = ap.parse_args(argv)
    native_library()  # compile before anything is timed
    load0 = os.getloadavg()[0]  # before the earlier commit's build below: the other processes' load
    if load0 > 1.0:
        print(f"note: load average {load0:.1f} on {os.cpu_count()} CPUs before the run: other processes "
              "compete; ratios are measured side by side, absolute times and the Dask speed-up suffer")
    before_missing = ""
    if args.before is None and set(args.only) & set("ef"):
        try:
            args.before = before_build.before_build()
        except before_build.BeforeUnavailableError as e:
            before_missing = str(e)
            print(f"note: the 'now / before' rows are not measured: {e}", flush=True)
    mods = {"a": bench_loop, "b": bench_scipy, "c": bench_dostep, "d": bench_sweep, "e": bench_floor, "f": bench_events}
    res: dict[str, dict[str, Any]] = {}
    t0 = time.perf_counter()
    for key in args.only:
        t = time.perf_counter()
        kw: dict[str, Any] = {}
        if key == "e":
            kw = {"before": args.before, "before_missing": before_missing}
        elif key == "f":
            kw = {"before": args.before_events or args.before}
        res[key] = mods[key].run(fmi_version=args.fmi_version, quick=args.quick, **kw)
        res[key].pop("ratios", None)
        dt = time.perf_counter() - t
        print(f"[{res[key]['name']}: {dt:.1f} s] {res[key].get('detail', '')}", flush=True)
    meta = {"loadavg_before": load0, "python": sys.version.split()[0], "machine": platform.machine(),
            "platform": platform.platform(), "fmi_version": args.fmi_version, "quick": args.quick,
            "before": str(args.before) if args.before else None, "before_missing": before_missing,
            "total_s": time.perf_counter() - t0}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps({"meta": meta, "results": res}, indent=2) + "\n")
    if "e" in res:
        print(f"\nfloor (benchmarks/floor.c), per call:\n{bench_floor.breakdown(res['e'])}")
    if set(args.only) == set("abcdef"):
        table = _table(_rows(res, args.fmi_version))
        print()
        print(table)
        (args.out / "results.md").write_text(f"# make bench ({meta['platform']}, FMI {args.fmi_version})\n\n"
                                             f"{table}\n\nfloor per call:\n\n{bench_floor.breakdown(res['e'])}\n")
    elif "e" in res:
        rows = bench_floor.rows(res["e"], args.fmi_version)
        print()
        print(_table([(*r[:5], "" if r[5] is None else _ok(r[5])) for r in rows]))
    print(f"\nwrote {args.out / 'results.json'} ({meta['total_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
