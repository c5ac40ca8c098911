"""Shared pieces of the benchmarks: the Budai & Kovacs (2017) closed loop as a scenario, and timers."""

from __future__ import annotations

import copy
import time
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from frictionfmu.scenario import Scenario, parse

ROOT = Path(__file__).resolve().parents[1]
BENCH_FMUS = ROOT / "build" / "bench-fmus"

_POINT_A_FMUS = tomllib.loads((ROOT / "scenarios" / "budai_kovacs_2017" / "point_A.toml").read_text())["fmus"]
#: Budai & Kovacs (2017) Table 1 plant (SI: kg m^2, N m s, N m, rad, rad/s), as the point A scenario gives it.
TABLE1 = {k: float(_POINT_A_FMUS["plant"]["parameters"][k]) for k in ("m", "b", "fc", "x0", "v0")}
#: Table 2 point A: tau = 2 ms, kp = 0.5 N m/rad (the scenario's controller).
POINT_A = {k: float(_POINT_A_FMUS["ctrl"]["parameters"][k]) for k in ("tau", "kp")}


def budai_loop(fmi_version: int = 2, tau: float = POINT_A["tau"], kp: float = POINT_A["kp"],
               step: float | None = None, stop: float = 2.0, record: list[str] | None = None,
               build: Path | None = None, name: str = "bench", sweep: dict[str, Any] | None = None) -> Scenario:
    """FrictionMass (Table 1) under the sampled P law u = -kp x(t_j) (SampledPController), Eq. 1.

    ``build``: the FMUs of that build directory (e.g. an earlier commit's, for a before/after figure) instead
    of ours. ``sweep``: a ``[sweep]`` table (as a dict) for the scenario named ``name``."""
    def fmu(name: str) -> str:
        return name if build is None else str((build / "fmus" / f"fmi{fmi_version}" / f"{name}.fmu").resolve())

    d: dict[str, Any] = {
        "scenario": {"name": name, "start": 0.0, "stop": stop, "step": tau if step is None else step,
                     "fmi_version": fmi_version},
        "fmus": {"plant": {"fmu": fmu("FrictionMass"), "parameters": dict(TABLE1)},
                 "ctrl": {"fmu": fmu("SampledPController"), "parameters": {"kp": kp, "tau": tau}}},
        "connections": [{"from": "plant.x", "to": "ctrl.x"}, {"from": "ctrl.u", "to": "plant.u"}],
        "record": {"variables": record or ["plant.x", "plant.v", "ctrl.u"]},
    }
    if sweep is not None:
        d["sweep"] = sweep
    return parse(copy.deepcopy(d), ROOT / "benchmarks" / "budai_loop.toml")


def best_time(fn: Callable[[], object], repeat: int = 5, number: int = 1) -> float:
    """Smallest wall-clock time [s] of ``number`` calls of ``fn`` over ``repeat`` repetitions, per call."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t) / number)
    return best


def rss_kib() -> int:
    """Resident set size of this process [KiB] (Linux /proc)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")
